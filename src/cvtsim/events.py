"""The Baja events off level ground: the hill climb and the sled pull.

* :func:`steepest_grade`: for a gearbox ratio, the steepest grade on which the
  car starts and keeps climbing to the run's distance (the exact batch solver
  over many grades at once, then bisection on the grade).
* :func:`hill_run`: the run up a grade to a distance (:func:`simulate` with the
  grade set).
* :func:`sled_pull`: a hitch that pulls ``R_hx + k s`` (``hitch_force_longitudinal``
  and ``hitch_force_growth``), until the car stalls. The exact solver's
  quadrature needs eq 15 to depend on the speed alone, which a pull growing
  with distance breaks, so the pull is integrated by scipy's ``solve_ivp``
  (adaptive Runge-Kutta, tolerances below) over the gripping and sliding
  system of :func:`cvtsim.phases.grip` and :func:`cvtsim.phases.slide`, with
  the hitch force at the current distance.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from . import phases
from .cvt import GOVERNED, OVERDRIVE
from .model import INPUTS, Model
from .results import RunResult, json_ready
from .simulate import simulate, simulate_batch
from .vehicle import ParameterError, RunSettings, Vehicle

#: Below this speed [m/s] a sled pull has stalled (the car's speed back to zero:
#: as the pull grows the car creeps to a stop only asymptotically).
STALL_SPEED = 1e-3
#: Grade resolution of :func:`steepest_grade` [rad] (0.01 deg).
GRADE_TOLERANCE = math.radians(0.01)


def hill_run(vehicle: Vehicle, grade: float, gearbox_ratio: float | None = None,
             settings: RunSettings | None = None, solver: str | None = None) -> RunResult:
    """The run up ``grade`` [rad] to ``settings.distance``."""
    return simulate(vehicle.replace(grade=grade), gearbox_ratio, settings, solver)


@dataclass(frozen=True)
class HillClimb:
    """The steepest grade [rad] a car climbs at ``gearbox_ratio``: it starts
    and covers ``distance`` within ``max_time``; ``grade`` is None when it
    cannot climb even level ground (``message`` says why)."""

    gearbox_ratio: float
    grade: float | None
    tolerance: float
    distance: float
    message: str
    run: RunResult | None = None

    def summary(self) -> dict:
        return json_ready({
            "gearbox_ratio": self.gearbox_ratio, "grade": self.grade,
            "grade_deg": None if self.grade is None else math.degrees(self.grade),
            "tolerance": self.tolerance, "distance": self.distance, "message": self.message,
            "traversal_time": None if self.run is None else self.run.traversal_time,
        })

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent)


def _climbs(vehicle, ratio, grades, settings):
    """Whether the car covers the distance on each of ``grades``, and the
    grades that the vehicle's checks accept."""
    ok = []
    for g in grades:
        try:
            vehicle.replace(grade=float(g))
            ok.append(g)
        except ParameterError:
            break
    if not ok:
        return np.zeros(0, dtype=bool), np.zeros(0)
    grades = np.asarray(ok)
    batch = simulate_batch(vehicle, {"gearbox_ratio": np.full(grades.size, ratio),
                                     "grade": grades}, settings)
    return np.asarray(batch.status) == "completed", grades


def steepest_grade(vehicle: Vehicle, gearbox_ratio: float | None = None,
                   settings: RunSettings | None = None, *, max_grade: float = math.radians(60.0),
                   tolerance: float = GRADE_TOLERANCE, samples: int = 61) -> HillClimb:
    """The steepest grade (from level ground up to ``max_grade``) on which the
    car at ``gearbox_ratio`` starts and climbs ``settings.distance``.

    ``samples`` grades at once by the exact batch solver, then bisection
    between the last that climbs and the first that does not, to
    ``tolerance``. Assumes what climbs a grade climbs every gentler one.
    """
    settings = settings or RunSettings()
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    grid = np.linspace(0.0, max_grade, samples)
    climbs, grid = _climbs(vehicle, ratio, grid, settings)
    if climbs.size == 0 or not climbs[0]:
        run = hill_run(vehicle, 0.0, ratio, settings)
        return HillClimb(ratio, None, tolerance, settings.distance,
                         f"the car does not climb even level ground: {run.status}: "
                         f"{run.message}", run)
    last = int(np.nonzero(climbs)[0][-1]) if climbs.all() else int(np.argmin(climbs)) - 1
    lo = float(grid[last])
    if last == grid.size - 1:
        hi = None
    else:
        hi = float(grid[last + 1])
        while hi - lo > tolerance:
            mid = np.linspace(lo, hi, 9)[1:-1]
            ok, checked = _climbs(vehicle, ratio, mid, settings)
            ok = np.concatenate([ok, np.zeros(mid.size - checked.size, dtype=bool)])
            k = int(np.argmin(ok)) if not ok.all() else mid.size
            lo = float(mid[k - 1]) if k > 0 else lo
            hi = float(mid[k]) if k < mid.size else hi
    run = hill_run(vehicle, lo, ratio, settings)
    if hi is None:
        message = (f"climbs every grade up to {math.degrees(lo):.2f} deg, the steepest "
                   "the vehicle's checks accept or max_grade")
    else:
        message = (f"climbs {math.degrees(lo):.2f} deg in {run.traversal_time:.4g} s; "
                   f"not {math.degrees(hi):.2f} deg")
    return HillClimb(ratio, lo, tolerance, settings.distance, message, run)


# -- sled pull --------------------------------------------------------------------------

@dataclass(frozen=True)
class SledPull:
    """A pull against ``R_hx + k s`` until the car stalls: ``distance_pulled``
    [m] (where the speed fell to :data:`STALL_SPEED`, or 0 if it cannot
    start), the time it took, the highest speed, whether the tyres slid and
    the final pull [N]. ``stalled`` is False when ``max_time`` ran out first."""

    gearbox_ratio: float
    distance_pulled: float
    time: float
    top_speed: float
    stalled: bool
    wheel_slip: bool
    final_hitch_force: float
    message: str
    series: dict

    def summary(self) -> dict:
        return json_ready({
            "gearbox_ratio": self.gearbox_ratio, "distance_pulled": self.distance_pulled,
            "time": self.time, "top_speed": self.top_speed, "stalled": self.stalled,
            "wheel_slip": self.wheel_slip, "final_hitch_force": self.final_hitch_force,
            "message": self.message,
        })

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent)


def _with_hitch(base: Model, pull: float) -> Model:
    """The one-run model ``base`` with the hitch's pull ``pull`` [N]: every
    parameter folded again by the model (grade force, eq 1's moment)."""
    values = {name: getattr(base, name) for name in INPUTS}
    values["hitch_force_longitudinal"] = float(pull)
    return Model(base.vehicle, values, None)


def _grip_accel(m, v):
    """Eq 15 with gripping tyres; in the governed phase the governor holds the
    speed only while eq 15 of overdrive would push beyond it."""
    p = int(phases.phase_at(m, v))
    if p == GOVERNED:
        return min(0.0, float(phases.grip(m, OVERDRIVE, v, margin=False))), p
    return float(phases.grip(m, p, v, margin=False)), p


def sled_pull(vehicle: Vehicle, gearbox_ratio: float | None = None,
              settings: RunSettings | None = None, *, rtol: float = 1e-8,
              atol: float = 1e-10) -> SledPull:
    """Pull a sled whose resistance grows with distance, ``R_hx + k s``, from
    rest until the car stalls (its speed back below :data:`STALL_SPEED`, or
    eq 15 not positive at rest) or ``settings.max_time``.

    Integrated by scipy's ``solve_ivp`` (RK45 at ``rtol``/``atol``), gripping
    (:func:`phases.grip`) and sliding (:func:`phases.slide`, with the
    governor's hold) in turn, the model rebuilt with the hitch force at the
    current distance at every evaluation; the slip onset (eq 15 above the
    traction limit), the grip again (surface speed back to the vehicle's)
    and the stall are located events. Phase changes are not events: the
    step-size control resolves their kinks.
    """
    from scipy.integrate import solve_ivp  # noqa: PLC0415

    settings = settings or RunSettings()
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    base = Model.of(vehicle, ratio)
    f0, k = float(vehicle.hitch_force_longitudinal), float(vehicle.hitch_force_growth)
    t_end = settings.max_time

    def model_at(s):
        return _with_hitch(base, f0 + k * max(s, 0.0))

    def grip_rhs(t, y):
        a, _ = _grip_accel(model_at(y[2]), max(y[0], 0.0))
        return [a, a, y[0]]

    locked = [False]  # sliding with no sliding speed: the wheels follow the car

    def slide_rhs(t, y):
        m = model_at(y[2])
        p = int(phases.phase_at(m, y[1]))
        a, rate = phases.slide(m, p, y[0], y[1])
        rate = float(phases.governor_hold(p, float(rate)))
        return [float(a), float(a) if locked[0] else rate, y[0]]

    def onset(t, y):
        m = model_at(y[2])
        v = max(y[0], 0.0)
        p = int(phases.phase_at(m, v))
        return float(phases.grip(m, min(p, OVERDRIVE), v)[1])
    onset.terminal, onset.direction = True, 1

    def stall(t, y):
        return y[0] - STALL_SPEED
    stall.terminal, stall.direction = True, -1

    def regrip(t, y):
        return y[1] - y[0]
    regrip.terminal, regrip.direction = True, -1

    def settle(t, y):  # locked: eq 15 back within the limit
        return onset(t, y) - DEFAULT_REGRIP
    settle.terminal, settle.direction = True, -1

    ts, ss, vs, ws, slipping = [0.0], [0.0], [0.0], [0.0], [False]
    t, y, sliding, slid, stalled = 0.0, np.zeros(3), False, False, False
    message = ""
    m0 = model_at(0.0)
    if _grip_accel(m0, 0.0)[0] <= 0.0:
        stalled, message = True, "cannot start: eq 15 is not positive at rest against the pull"
    elif onset(0.0, y) > 0.0:
        sliding = True
        if float(phases.slide(m0, 0, 0.0, 0.0)[0]) <= 0.0:
            stalled = True
            message = "cannot start: the tyres spin at rest and their sliding grip cannot move the car"
    for _ in range(10_000):
        if stalled or t >= t_end:
            break
        events = ([settle if locked[0] else regrip, stall] if sliding else [onset, stall])
        sol = solve_ivp(slide_rhs if sliding else grip_rhs, (t, t_end), y, events=events,
                        rtol=rtol, atol=atol, max_step=0.05)
        ts.extend(sol.t[1:])
        ss.extend(sol.y[2, 1:])
        vs.extend(sol.y[0, 1:])
        ws.extend(sol.y[1, 1:])
        slipping.extend([sliding] * (sol.t.size - 1))
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status != 1:  # reached t_end (or failed)
            if sol.status < 0:
                message = f"the integrator failed: {sol.message}"
            break
        if sol.t_events[1].size:  # stall
            stalled = True
            break
        y[1] = y[0]
        if sliding and locked[0]:  # eq 15 back within the limit: grip
            sliding, locked[0] = False, False
        elif sliding:  # the surface speed back at the vehicle's
            sliding = onset(t, y) > DEFAULT_REGRIP
        else:  # slip onset
            sliding = True
        if sliding:
            locked[0] = False
            rhs = slide_rhs(t, y)
            # Eq 29 slowing the wheels below the car (the sliding drive weaker
            # than the gripping one): they slide with no sliding speed.
            locked[0] = rhs[1] < rhs[0]
        slid = slid or sliding
    s_final = float(y[2])
    if not message:
        message = (f"stalled after {s_final:.4g} m against {f0 + k * s_final:.1f} N"
                   if stalled else f"still moving at max_time = {t_end:.6g} s")
    series = {"time": np.asarray(ts), "distance": np.asarray(ss), "speed": np.asarray(vs),
              "wheel_speed": np.asarray(ws), "wheel_slip": np.asarray(slipping),
              "hitch_force": f0 + k * np.asarray(ss)}
    return SledPull(ratio, s_final, t, float(np.max(vs)), stalled, bool(slid or any(slipping)),
                    f0 + k * s_final, message, series)


DEFAULT_REGRIP = 1e-8  # m/s^2: as accuracy.regrip_margin

__all__ = ["HillClimb", "SledPull", "hill_run", "steepest_grade", "sled_pull", "STALL_SPEED"]


# -- sled pull over a batch (the simple version) ------------------------------------------

@dataclass(frozen=True)
class SledPullBatch:
    """:func:`sled_pull` over a batch of designs: one array entry a design."""

    distance_pulled: np.ndarray
    time: np.ndarray
    top_speed: np.ndarray
    stalled: np.ndarray
    wheel_slip: np.ndarray


def sled_pull_batch(vehicle: Vehicle, designs=None,
                    settings: RunSettings | None = None) -> SledPullBatch:
    """:func:`sled_pull` for each design of a batch (``designs`` as for
    :func:`cvtsim.simulate.simulate_batch`: ``{input name: array}``, the hitch
    inputs among them if they vary). The simple version: one :func:`sled_pull`
    a row, each with that row's inputs set by ``vehicle.replace``."""
    from .simulate import designs_of  # noqa: PLC0415

    settings = settings or RunSettings()
    columns = designs_of(vehicle, designs)
    n = len(next(iter(columns.values())))
    out = {name: np.zeros(n) for name in ("distance_pulled", "time", "top_speed")}
    flags = {name: np.zeros(n, dtype=bool) for name in ("stalled", "wheel_slip")}
    for i in range(n):
        changes = {k: float(v[i]) for k, v in columns.items() if k != "gearbox_ratio"}
        car = vehicle.replace(**changes) if changes else vehicle
        ratio = float(columns["gearbox_ratio"][i]) if "gearbox_ratio" in columns else None
        pull = sled_pull(car, ratio, settings)
        for name in out:
            out[name][i] = getattr(pull, name)
        for name in flags:
            flags[name][i] = getattr(pull, name)
    return SledPullBatch(**out, **flags)
