"""Solvers of the run: the paper's time stepping and an exact one."""

from cvtsim.solvers.stepping import simulate_stepping

__all__ = ["simulate_stepping"]
