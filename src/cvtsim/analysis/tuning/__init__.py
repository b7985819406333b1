"""Tuning studies: the ratio with the CVT for several events at once."""
