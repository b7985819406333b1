"""Tests of cvtsim.cli."""
