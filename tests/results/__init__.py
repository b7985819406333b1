"""Tests of cvtsim.results."""
