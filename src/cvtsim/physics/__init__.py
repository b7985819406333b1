"""The physics: leaf functions by concern (engine and clutch, CVT, resistances,
traction, dynamics), pure, numpy-vectorised, SI, each citing its equation."""
