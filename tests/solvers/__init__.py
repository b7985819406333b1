"""Tests of cvtsim.solvers."""
