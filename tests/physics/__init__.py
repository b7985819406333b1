"""Tests of cvtsim.physics."""
