"""Tests of cvtsim.io."""
