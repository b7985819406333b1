"""Tests of cvtsim.analysis."""
