"""Analyses built on runs: the analytical estimate, sweeps, the ratio search,
events, tuning and calibration."""
