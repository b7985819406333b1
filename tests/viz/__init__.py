"""Tests of cvtsim.viz."""
