"""The gearbox ratio of least traversal time, slip or no slip
(:func:`min_time_ratio`, :class:`MinimumTime`): a coarse sweep about the
traction-limited ratio, with the exact solver a dense sweep of the slip
region, then a grid search narrowed to the ratio tolerance. It may lie past
the slip onset (the paper's slip model is crude, its own words), so it is
shown beside the paper's answer, not instead of it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from cvtsim.analysis.sweep import SweepResult
from cvtsim.analysis.traction_limit import TractionLimit, ratio_tolerance, traction_limited_ratio
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import json_ready
from cvtsim.results.run import BatchSummary
from cvtsim.simulate import default_solver, simulate, simulate_batch

#: The coarse sweep of :func:`min_time_ratio`: this many ratios spaced
#: geometrically over [centre / span, centre * span]. With 33 points over a
#: factor of 9 neighbours are 7 % apart, fine enough to see the one minimum a
#: traversal time has in practice, coarse enough to run in seconds.
COARSE_POINTS = 33
COARSE_SPAN = 3.0
#: If the coarse minimum lies at an end of the bracket, the bracket is moved by
#: a factor of ``COARSE_SPAN`` that way, at most this many times.
COARSE_EXTENSIONS = 3

#: The exact solver's dense sweep of the slip region before the refinement:
#: this many ratios spaced geometrically from the first slipping ratio to the
#: coarse sweep's upper end. Past the onset the traversal time is not smooth
#: (it jumps where the slide ends in another phase), so a minimum there can
#: sit between coarse points that are all slower (issue 10, item 5: a
#: 400-point sweep of the whole range beat the refined coarse minimum by up
#: to 1.4 %). A batch's cost is in its slides: a car whose runs slide for
#: tens of seconds takes seconds for these 400.
DENSE_POINTS = 400

#: Points of each level of the refinement around the coarse minimum: every
#: level narrows the bracket to the best point's neighbours, a fifth of its
#: width, until neighbours are at most the ratio tolerance apart.
ZOOM_POINTS = 11

#: Runs slower than this multiple of the best time known before the coarse
#: sweep cannot be the minimum, so they are cut off there (their traversal
#: time is then "not covered", i.e. worse); this keeps very mild ratios, which
#: take long to reach their top speed, from dominating the search time.
SEARCH_TIME_FACTOR = 2.0


@dataclass(frozen=True)
class MinimumTime:
    """The gearbox ratio of least traversal time, and how it was found.

    ``sweep`` is the coarse sweep the search began with (its slower runs are
    cut off once they exceed ``SEARCH_TIME_FACTOR`` times the best time known
    beforehand, so their other figures may be missing); ``evaluations`` counts
    every run.
    """

    ratio: float | None
    traversal_time: float | None
    wheel_slip: bool | None
    bracket: tuple[float, float]
    evaluations: int
    sweep: SweepResult = field(repr=False, compare=False)
    message: str = ""

    def summary(self) -> dict:
        return json_ready({"min_time_ratio": self.ratio, "traversal_time": self.traversal_time,
                       "wheel_slip": self.wheel_slip, "bracket": list(self.bracket),
                       "evaluations": self.evaluations, "message": self.message})


def min_time_ratio(vehicle: Vehicle, settings: RunSettings | None = None,
                   solver: str | None = None, *, traction: TractionLimit | None = None,
                   tolerance: float | None = None, progress=None) -> MinimumTime:
    """The gearbox ratio of least traversal time, slip or no slip.

    A coarse sweep of :data:`COARSE_POINTS` ratios spaced geometrically over a
    factor of :data:`COARSE_SPAN` either side of the traction-limited ratio
    (eq 8's if traction never limits), moved outward while its best point is at
    an end; with the exact solver, a dense sweep of :data:`DENSE_POINTS`
    ratios over the slip region (from the first slipping ratio to the coarse
    sweep's end); then a grid search between the best point's neighbours, narrowed
    level by level (:data:`ZOOM_POINTS` a level) to ``tolerance`` in ratio.
    The time is piecewise smooth in the ratio but may jump (at the slip onset,
    and inside the slip region where the slip ends in another phase), which
    is why sampled grids are used rather than a bracketing minimiser. When the
    slip onset falls between the neighbours, each side of it is searched on
    its own, and the grip side's end, the traction-limited ratio itself, is a
    candidate too. The least time over every run made wins.

    A solver that samples the run (the paper's time stepping) can step over a
    slip that lasts less than a step, so just above the onset it may report a
    run without slip, and a least-time ratio a little above the
    traction-limited one without slip.

    ``traction`` is a :class:`TractionLimit` already found for the same
    vehicle (else it is found here); ``progress`` is called with the number of
    runs of the search finished so far, after every run of the stepping solver
    and after every batch of the exact one (the total is not known in
    advance: about :data:`COARSE_POINTS` plus :data:`ZOOM_POINTS` per level
    of the zoom).
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    if traction is None:
        traction = traction_limited_ratio(vehicle, settings, solver, tolerance=tolerance)
    centre = traction.ratio if traction.found else traction.start_ratio
    if tolerance is None:
        tolerance = ratio_tolerance(centre)
    known = []  # (ratio, traversal_time, wheel_slip)
    if traction.run is not None and traction.run.traversal_time is not None:
        known.append((traction.ratio, traction.run.traversal_time, False))
    if not known:
        run = simulate(vehicle, centre, settings, solver)
        if run.traversal_time is not None:
            known.append((centre, run.traversal_time, run.wheel_slip))
    search = settings
    if known:
        cutoff = SEARCH_TIME_FACTOR * min(t for _, t, _ in known)
        if cutoff < settings.max_time:
            search = replace(settings, max_time=max(cutoff, 10 * settings.time_step))
    evaluations = len(known)

    def batch(ratios):
        nonlocal evaluations
        done = evaluations
        prog = None if progress is None else (lambda count: progress(done + count))
        evaluations += len(ratios)
        return simulate_batch(vehicle, ratios, search, solver, progress=prog)

    lo_edge, hi_edge = centre / COARSE_SPAN, centre * COARSE_SPAN
    grid = np.geomspace(lo_edge, hi_edge, COARSE_POINTS)
    coarse = batch(grid)
    for _ in range(COARSE_EXTENSIONS):
        times = _times(coarse.traversal_time)
        k = int(np.argmin(times))
        if not np.isfinite(times[k]):
            break
        if k == 0:
            extra = np.geomspace(lo_edge / COARSE_SPAN, lo_edge, COARSE_POINTS)[:-1]
            lo_edge = extra[0]
        elif k == len(grid) - 1:
            extra = np.geomspace(hi_edge, hi_edge * COARSE_SPAN, COARSE_POINTS)[1:]
            hi_edge = extra[-1]
        else:
            break
        more = batch(extra)
        coarse = _merge(coarse, more)
        grid = coarse.gearbox_ratio
    sweep_result = SweepResult.from_batch(coarse, vehicle, search, solver)
    if solver == "exact":
        # The slip region, searched globally (see DENSE_POINTS); the
        # refinement then starts from the best point of both sweeps.
        start_dense = traction.slipping_ratio if traction.found else float(grid[0])
        if start_dense < float(grid[-1]):
            dense = batch(np.geomspace(start_dense, float(grid[-1]), DENSE_POINTS))
            coarse = _merge(coarse, dense)
            grid = coarse.gearbox_ratio

    candidates = list(known)
    candidates += [(float(g), float(t), bool(s)) for g, t, s in
                   zip(coarse.gearbox_ratio, _times(coarse.traversal_time), coarse.wheel_slip)]
    times = _times(coarse.traversal_time)
    k = int(np.argmin(times))
    if not np.isfinite(times[k]) and not known:
        return MinimumTime(None, None, None, (float(grid[0]), float(grid[-1])), evaluations,
                           sweep_result, "no run covered the distance at any ratio searched")
    lo = float(grid[max(k - 1, 0)])
    hi = float(grid[min(k + 1, len(grid) - 1)])

    pieces = [(lo, hi)]
    if traction.found and lo < traction.ratio < hi:
        # The grip side ends at the traction-limited ratio, the slip side
        # begins at the first slipping ratio: each is smooth on its own.
        pieces = [(lo, traction.ratio), (traction.slipping_ratio, hi)]

    def zoom(a, b):
        """Grid search narrowing on the best point until the grid's spacing
        is at most ``tolerance``. Unlike a bracketing minimiser it compares
        sampled times only, so a jump in the time (the slip ending before or
        after a phase change, say) cannot lead it astray by more than one
        grid cell per level."""
        while True:
            grid = np.linspace(a, b, ZOOM_POINTS)
            summary = batch(grid)
            times = _times(summary.traversal_time)
            candidates.extend((float(g), float(t), bool(s))
                              for g, t, s in zip(grid, times, summary.wheel_slip))
            if not np.any(np.isfinite(times)):
                return
            k = int(np.argmin(times))
            if grid[1] - grid[0] <= tolerance:
                return
            a, b = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, len(grid) - 1)])

    for a, b in pieces:
        if b - a > tolerance:
            zoom(a, b)

    finite = [c for c in candidates if math.isfinite(c[1])]
    if not finite:
        return MinimumTime(None, None, None, (lo, hi), evaluations, sweep_result,
                           "no run covered the distance at any ratio searched")
    # Ties (equal times, e.g. a flat optimum) go to the smaller ratio.
    best = min(finite, key=lambda c: (c[1], c[0]))
    return MinimumTime(best[0], best[1], best[2], (lo, hi), evaluations, sweep_result,
                       "least traversal time found" + (" (with wheel slip)" if best[2] else ""))


def _times(values):
    values = np.asarray(values, dtype=float)
    return np.where(np.isfinite(values), values, np.inf)


def _merge(a: BatchSummary, b: BatchSummary) -> BatchSummary:
    cols = {name: np.concatenate([va, b.columns()[name]]) for name, va in a.columns().items()}
    order = np.argsort(cols["gearbox_ratio"], kind="stable")
    return BatchSummary(**{name: value[order] for name, value in cols.items()})

