"""Tests of cvtsim.report."""
