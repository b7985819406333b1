"""Tests of cvtsim.model."""
