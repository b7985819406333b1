"""Tests of cvtsim.params."""
