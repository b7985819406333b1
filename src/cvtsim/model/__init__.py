"""The model: a vehicle's parameters folded once, its phases, and the limits (top
speed, slip onset) found on it."""
