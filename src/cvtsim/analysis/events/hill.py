"""The hill climb: the run up a grade (:func:`hill_run`) and the steepest
grade a car climbs at a gearbox ratio (:func:`steepest_grade`: the batch
pull over many grades at once, to the run's distance, then bisection on the
grade)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.events.pulling import pull
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Exportable, json_ready
from cvtsim.results.run import RunResult
from cvtsim.simulate import check_constant_hitch, simulate

#: Grade resolution of :func:`steepest_grade` [rad] (0.01 deg).
GRADE_TOLERANCE = math.radians(0.01)


def hill_run(vehicle: Vehicle, grade: float, gearbox_ratio: float | None = None,
             settings: RunSettings | None = None, solver: str | None = None) -> RunResult:
    """The run up ``grade`` [rad] to ``settings.distance``."""
    return simulate(vehicle.replace(grade=grade), gearbox_ratio, settings, solver)


@dataclass(frozen=True)
class HillClimb(Exportable):
    """The steepest grade [rad] a car climbs at ``gearbox_ratio``: it starts
    and covers ``distance`` within ``max_time``; ``grade`` is None when it
    cannot climb even level ground (``message`` says why: ``timed_out`` when
    it is still moving there at ``max_time``)."""

    gearbox_ratio: float
    grade: float | None
    tolerance: float
    distance: float
    message: str
    run: RunResult | None = None
    traversal_time: float | None = None  #: [s] up the steepest grade
    #: the car is still moving at ``max_time`` on level ground, short of the distance
    timed_out: bool = False

    def summary(self) -> dict:
        return json_ready({
            "gearbox_ratio": self.gearbox_ratio, "grade": self.grade,
            "grade_deg": None if self.grade is None else math.degrees(self.grade),
            "tolerance": self.tolerance, "distance": self.distance, "message": self.message,
            "traversal_time": self.traversal_time,
        })

    def json_data(self) -> dict:
        return self.summary()


def _climbs(vehicle, ratio, grades, settings):
    """Whether the car covers the distance on each of ``grades``, the grades
    that the vehicle's checks accept, their times and whether each pull
    stalled (else, not covering the distance, it ran out of ``max_time``).

    Integrated as a pull (:func:`cvtsim.analysis.events.pulling.pull`, the hitch's own constant
    pull) to the distance: a car that stalls on the grade ends there, where
    a run (:func:`simulate`) would stand still until ``max_time``."""
    ok = []
    for g in grades:
        try:
            vehicle.replace(grade=float(g))
            ok.append(g)
        except ParameterError:
            break
    if not ok:
        return np.zeros(0, dtype=bool), np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool)
    grades = np.asarray(ok)
    pulled = pull(vehicle, {"gearbox_ratio": np.full(grades.size, ratio), "grade": grades},
                  settings, distance=settings.distance)
    return pulled.reached, grades, pulled.figures["time"], pulled.figures["stalled"]


def _level_ground(vehicle, ratio, settings, tolerance, out_of_time) -> HillClimb:
    """The climb of a car that does not cover the distance on level ground:
    it stalls or cannot start (the run there says why), or it is still
    moving at ``max_time``."""
    if out_of_time:
        return HillClimb(ratio, None, tolerance, settings.distance,
                         f"the car does not cover {settings.distance:.6g} m within max_time = "
                         f"{settings.max_time:.6g} s even on level ground (it is still moving "
                         "then): raise max_time", timed_out=True)
    run = hill_run(vehicle, 0.0, ratio, settings)
    return HillClimb(ratio, None, tolerance, settings.distance,
                     f"the car does not climb even level ground: {run.status}: {run.message}",
                     run)


def bracket(lo: float, hi: float) -> tuple[str, str]:
    """Two grades [rad] in degrees with as many decimals (two at least) as
    tell them apart.

    >>> bracket(math.radians(28.88), math.radians(28.89))
    ('28.88', '28.89')
    >>> bracket(math.radians(62.2031), math.radians(62.2049))
    ('62.203', '62.205')
    """
    lo, hi = math.degrees(lo), math.degrees(hi)
    for digits in range(2, 13):
        shown = f"{lo:.{digits}f}", f"{hi:.{digits}f}"
        if shown[0] != shown[1]:
            break
    return shown


def steepest_grade(vehicle: Vehicle, gearbox_ratio: float | None = None,
                   settings: RunSettings | None = None, *, max_grade: float = math.radians(60.0),
                   tolerance: float = GRADE_TOLERANCE, samples: int = 13,
                   with_run: bool = True) -> HillClimb:
    """The steepest grade (from level ground up to ``max_grade``) on which the
    car at ``gearbox_ratio`` starts and climbs ``settings.distance``.

    ``samples`` grades at once (the batch pull of
    :func:`cvtsim.analysis.events.sled_batch.sled_pull_batch`,
    to the distance), then rounds of 7 grades at once between the last that
    climbs and the first that does not, to ``tolerance``; the run up the
    steepest by :func:`hill_run` (skipped without ``with_run``: the exact
    solver takes seconds over a slow climb with the tyres sliding), its time
    ``traversal_time`` from the pull. Assumes what climbs a grade climbs
    every gentler one.
    """
    settings = settings or RunSettings()
    check_constant_hitch(vehicle)
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    grid = np.linspace(0.0, max_grade, samples)
    climbs, grid, times, stalled = _climbs(vehicle, ratio, grid, settings)
    if climbs.size == 0 or not climbs[0]:
        return _level_ground(vehicle, ratio, settings, tolerance,
                             climbs.size > 0 and not stalled[0])
    last = int(np.nonzero(climbs)[0][-1]) if climbs.all() else int(np.argmin(climbs)) - 1
    lo, time = float(grid[last]), float(times[last])
    if last == grid.size - 1:
        hi = None
    else:
        hi = float(grid[last + 1])
        while hi - lo > tolerance:
            mid = np.linspace(lo, hi, 9)[1:-1]
            ok, checked, mid_times, _ = _climbs(vehicle, ratio, mid, settings)
            ok = np.concatenate([ok, np.zeros(mid.size - checked.size, dtype=bool)])
            k = int(np.argmin(ok)) if not ok.all() else mid.size
            if k > 0:
                lo, time = float(mid[k - 1]), float(mid_times[k - 1])
            hi = float(mid[k]) if k < mid.size else hi
    run = hill_run(vehicle, lo, ratio, settings) if with_run else None
    if run is not None and run.completed:
        time = run.traversal_time
    if hi is None:
        message = (f"climbs every grade up to {math.degrees(lo):.2f} deg, the steepest "
                   "the vehicle's checks accept or max_grade")
    else:
        shown_lo, shown_hi = bracket(lo, hi)
        message = f"climbs {shown_lo} deg in {time:.4g} s; not {shown_hi} deg"
    return HillClimb(ratio, lo, tolerance, settings.distance, message, run, time)


__all__ = ["HillClimb", "hill_run", "steepest_grade", "bracket", "GRADE_TOLERANCE"]
