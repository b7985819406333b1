"""The simulation API: one run, or the summary figures of many gearbox ratios,
with a choice of solver.

``solver="stepping"`` is the paper's method (eqs 9-10, ``settings.time_step``);
``solver="exact"`` integrates the same model exactly (see
:mod:`cvtsim.solvers.exact`) and is the default.
"""

from __future__ import annotations

import numpy as np

from .results import BatchSummary, RunResult
from .solvers.exact import simulate_exact, summarize_exact
from .solvers.stepping import simulate_stepping
from .vehicle import RunSettings, Vehicle

SOLVERS = ("exact", "stepping")


def default_solver() -> str:
    """The solver used when none is named."""
    return "exact"


def _check_solver(solver):
    solver = default_solver() if solver is None else solver
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r}: must be one of {', '.join(SOLVERS)}")
    return solver


def simulate(vehicle: Vehicle, gearbox_ratio: float | None = None,
             settings: RunSettings | None = None, solver: str | None = None) -> RunResult:
    """Simulate one straight-line run of ``vehicle`` at ``gearbox_ratio``
    (its own ratio by default)."""
    solver = _check_solver(solver)
    settings = settings or RunSettings()
    if solver == "stepping":
        return simulate_stepping(vehicle, gearbox_ratio, settings)
    return simulate_exact(vehicle, gearbox_ratio, settings)


def simulate_batch(vehicle: Vehicle, gearbox_ratios, settings: RunSettings | None = None,
                   solver: str | None = None, progress=None) -> BatchSummary:
    """Summary figures for every ratio in ``gearbox_ratios``.

    ``progress``, if given, is called with the number of runs finished so far
    (the stepping solver runs one ratio at a time; the exact one does them all
    at once).
    """
    solver = _check_solver(solver)
    settings = settings or RunSettings()
    ratios = np.atleast_1d(np.asarray(gearbox_ratios, dtype=float))
    if solver == "exact":
        summary = summarize_exact(vehicle, ratios, settings)
        if progress is not None:
            progress(len(ratios))
        return summary
    runs = []
    for k, ratio in enumerate(ratios):
        runs.append(simulate_stepping(vehicle, float(ratio), settings))
        if progress is not None:
            progress(k + 1)
    return BatchSummary.from_runs(ratios, runs)
