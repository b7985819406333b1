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
  system of :func:`cvtsim.model.phases.grip` and :func:`cvtsim.model.phases.slide`, with
  the hitch force at the current distance.
* :func:`sled_pull_batch`: the sled pull for a batch of designs at once
  (vectorised DOP853, each design with its own step and its own pull).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from cvtsim.model import phases
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.model import INPUTS, Model
from cvtsim.params.vehicle import ParameterError, RunSettings, Vehicle
from cvtsim.physics.cvt import GOVERNED, OVERDRIVE
from cvtsim.results.run import RunResult, json_ready
from cvtsim.simulate import simulate
from cvtsim.solvers.dop853 import dense

#: Below this speed [m/s] a sled pull has stalled (the car's speed back to zero:
#: as the pull grows the car creeps to a stop only asymptotically).
STALL_SPEED = 1e-3
#: Grade resolution of :func:`steepest_grade` [rad] (0.01 deg).
GRADE_TOLERANCE = math.radians(0.01)
#: Eq 15 must be this far back within the traction limit for sliding tyres to
#: grip again [m/s^2] (the exact solver's margin).
DEFAULT_REGRIP = DEFAULT_ACCURACY.regrip_margin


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
    traversal_time: float | None = None  #: [s] up the steepest grade

    def summary(self) -> dict:
        return json_ready({
            "gearbox_ratio": self.gearbox_ratio, "grade": self.grade,
            "grade_deg": None if self.grade is None else math.degrees(self.grade),
            "tolerance": self.tolerance, "distance": self.distance, "message": self.message,
            "traversal_time": self.traversal_time,
        })

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent)


def _climbs(vehicle, ratio, grades, settings):
    """Whether the car covers the distance on each of ``grades``, and the
    grades that the vehicle's checks accept.

    Integrated as a pull (:func:`_pull_batch`, the hitch's own constant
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
        return np.zeros(0, dtype=bool), np.zeros(0)
    grades = np.asarray(ok)
    pulls, reached = _pull_batch(vehicle, {"gearbox_ratio": np.full(grades.size, ratio),
                                           "grade": grades}, settings,
                                 distance=settings.distance)
    return reached, grades, pulls.time


def steepest_grade(vehicle: Vehicle, gearbox_ratio: float | None = None,
                   settings: RunSettings | None = None, *, max_grade: float = math.radians(60.0),
                   tolerance: float = GRADE_TOLERANCE, samples: int = 13,
                   with_run: bool = True) -> HillClimb:
    """The steepest grade (from level ground up to ``max_grade``) on which the
    car at ``gearbox_ratio`` starts and climbs ``settings.distance``.

    ``samples`` grades at once (the batch pull of :func:`sled_pull_batch`,
    to the distance), then rounds of 7 grades at once between the last that
    climbs and the first that does not, to ``tolerance``; the run up the
    steepest by :func:`hill_run` (skipped without ``with_run``: the exact
    solver takes seconds over a slow climb with the tyres sliding), its time
    ``traversal_time`` from the pull. Assumes what climbs a grade climbs
    every gentler one.
    """
    from cvtsim.simulate import _check_constant_hitch  # noqa: PLC0415

    settings = settings or RunSettings()
    _check_constant_hitch(vehicle)
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    grid = np.linspace(0.0, max_grade, samples)
    climbs, grid, times = _climbs(vehicle, ratio, grid, settings)
    if climbs.size == 0 or not climbs[0]:
        run = hill_run(vehicle, 0.0, ratio, settings)
        return HillClimb(ratio, None, tolerance, settings.distance,
                         f"the car does not climb even level ground: {run.status}: "
                         f"{run.message}", run)
    last = int(np.nonzero(climbs)[0][-1]) if climbs.all() else int(np.argmin(climbs)) - 1
    lo, time = float(grid[last]), float(times[last])
    if last == grid.size - 1:
        hi = None
    else:
        hi = float(grid[last + 1])
        while hi - lo > tolerance:
            mid = np.linspace(lo, hi, 9)[1:-1]
            ok, checked, mid_times = _climbs(vehicle, ratio, mid, settings)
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
        message = (f"climbs {math.degrees(lo):.2f} deg in {time:.4g} s; "
                   f"not {math.degrees(hi):.2f} deg")
    return HillClimb(ratio, lo, tolerance, settings.distance, message, run, time)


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
    traction limit), the grip again (surface speed back to the vehicle's),
    the stall and the top speed (the acceleration turning negative) are
    located events. Phase changes are not events: the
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

    # The top speed: where the car's acceleration turns negative (not an end).
    def grip_peak(t, y):
        return grip_rhs(t, y)[0]
    grip_peak.direction = -1

    def slide_peak(t, y):
        return slide_rhs(t, y)[0]
    slide_peak.direction = -1
    peaks = []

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
        events = ([settle if locked[0] else regrip, stall, slide_peak] if sliding
                  else [onset, stall, grip_peak])
        sol = solve_ivp(slide_rhs if sliding else grip_rhs, (t, t_end), y, events=events,
                        rtol=rtol, atol=atol, max_step=0.05)
        peaks.extend(np.asarray(sol.y_events[2]).reshape(-1, 3)[:, 0])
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
    top = float(max(np.max(vs), max(peaks, default=0.0)))
    return SledPull(ratio, s_final, t, top, stalled, bool(slid or any(slipping)),
                    f0 + k * s_final, message, series)



# -- sled pull over a batch of designs --------------------------------------------------

#: The batch sled pull's integration (DOP853, each design with its own step):
#: relative and absolute tolerances on (speed, surface speed, distance), the
#: first and the longest step [s].
BATCH_RTOL = 1e-9
BATCH_ATOL = 1e-10
BATCH_FIRST_STEP = 1e-4
BATCH_MAX_STEP = 0.5
#: A batch stops after this many steps of its slowest design (none has come
#: near it; a design still running then is reported as not stalled).
BATCH_MAX_ITERATIONS = 200_000

#: The tyres of a design in the batch sled pull: gripping, sliding (the surface
#: speed by eq 29), sliding with no sliding speed (the wheels follow the car),
#: sliding with the surface speed held on a CVT phase boundary, gripping with
#: the speed held on one.
_GRIP, _SLIDE, _LOCKED, _HELD, _GRIP_HELD = 0, 1, 2, 3, 4

#: Per-design columns of :class:`SledPullBatch` after the varied inputs.
SLED_COLUMNS = (
    ("distance_pulled", "m"),
    ("time", "s"),
    ("top_speed", "m/s"),
    ("stalled", "-"),
    ("wheel_slip", "-"),
    ("final_hitch_force", "N"),
    ("cannot_start", "-"),
)


@dataclass(frozen=True)
class SledPullBatch:
    """:func:`sled_pull` for every design of a batch, one array entry a
    design: ``distance_pulled`` [m], ``time`` [s] (to the stall, or
    ``max_time``), ``top_speed`` [m/s], ``stalled``, ``wheel_slip``,
    ``final_hitch_force`` [N] and ``cannot_start`` (the car does not move
    off: eq 15 not positive at rest, or spinning tyres that cannot move it);
    ``inputs`` holds the inputs that vary (name -> array), the gearbox ratio
    always among them."""

    distance_pulled: np.ndarray
    time: np.ndarray
    top_speed: np.ndarray
    stalled: np.ndarray
    wheel_slip: np.ndarray
    final_hitch_force: np.ndarray
    cannot_start: np.ndarray
    inputs: dict
    settings: RunSettings

    def __len__(self):
        return len(self.distance_pulled)

    @property
    def gearbox_ratio(self) -> np.ndarray:
        return self.inputs["gearbox_ratio"]

    def headings(self) -> tuple[tuple[str, str], ...]:
        """(name, unit) of each column: the varied inputs, then :data:`SLED_COLUMNS`."""
        from cvtsim.params.fields import field_info  # noqa: PLC0415

        return tuple((k, field_info(k).unit) for k in self.inputs) + SLED_COLUMNS

    def columns(self) -> dict:
        out = dict(self.inputs)
        out.update((name, getattr(self, name)) for name, _ in SLED_COLUMNS)
        return out

    def rows(self) -> list[dict]:
        """One JSON-ready dict a design (engine speeds keyed ``_rpm``)."""
        from cvtsim.params.metadata import ENGINE_SPEED_FIELDS  # noqa: PLC0415

        cols = self.columns()
        keys = [k + "_rpm" if k in ENGINE_SPEED_FIELDS else k for k, _ in self.headings()]
        lists = [np.asarray(cols[k]).tolist() for k, _ in self.headings()]
        return [json_ready(dict(zip(keys, row))) for row in zip(*lists)]

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps({"max_time": self.settings.max_time,
                           "pulls": self.rows()}, indent=indent)

    def to_csv(self, path=None, *, overwrite: bool = False) -> str | None:
        """One row a design, header ``name [unit]``. Returns the text when
        ``path`` is None; else writes the file whole (refusing an existing
        one unless ``overwrite``)."""
        import csv  # noqa: PLC0415
        import io  # noqa: PLC0415

        from cvtsim.results.run import write_or_return  # noqa: PLC0415

        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        heads = self.headings()
        writer.writerow([f"{k} [{u}]" for k, u in heads])
        cols = self.columns()
        lists = [np.asarray(cols[k]).tolist() for k, _ in heads]
        for row in zip(*lists):
            writer.writerow([_cell(x) for x in row])
        return write_or_return(buffer.getvalue(), path, overwrite)


def _cell(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return f"{x:.10g}" if math.isfinite(x) else ""
    return str(x)


class _Pull:
    """The designs still being pulled: their inputs (one entry a design where
    they vary), and their model at any distances, with the hitch's pull
    ``R_hx + k s`` there (:meth:`Model.with_hitch_force`)."""

    def __init__(self, vehicle: Vehicle, columns: dict):
        base = Model.of(vehicle, designs=columns)
        self.base = base
        self.pull0 = base.column("hitch_force_longitudinal").copy()
        self.growth = base.column("hitch_force_growth").copy()

    def keep(self, keep):
        self.pull0, self.growth = self.pull0[keep], self.growth[keep]
        self.base = self.base.take(keep)

    def pull(self, s, rows=None):
        f0, k = ((self.pull0, self.growth) if rows is None
                 else (self.pull0[rows], self.growth[rows]))
        return f0 + k * np.maximum(s, 0.0)

    def model(self, s, rows=None) -> Model:
        base = self.base if rows is None else self.base.take(rows)
        return base.with_hitch_force(self.pull(s, rows))


def _groups(key):
    """(index, key value) of each group of equal ``key``."""
    first = int(key[0]) if key.size else 0
    if key.size == 0 or (key == first).all():
        return [(slice(None), first)] if key.size else []
    return [(np.nonzero(key == p)[0], int(p)) for p in np.unique(key)]


def _rates(m: Model, mode, y, out=None, q=None):
    """The pulled car's rates (vehicle speed, tyre surface speed, distance)
    at states ``y`` (shape (3, k)), each design gripping, sliding, sliding
    with no sliding speed, or sliding with its surface speed held at a phase
    boundary (``mode``; ``q``, the phase below the boundary, for those):
    :func:`phases.grip` (the governor holding the speed) and
    :func:`phases.slide` with the governor's hold, as :func:`sled_pull` has them."""
    out = np.empty_like(y) if out is None else out
    v, u = y[0], y[1]
    x = np.maximum(v, 0.0)
    key = np.where(mode == _GRIP, phases.phase_at(m, x), 10 * mode + phases.phase_at(m, u))
    if q is not None:  # gripping and sliding: the (surface) speed's phase is the step's
        key = np.where(mode == _GRIP, q, np.where(mode == _LOCKED, key, 10 * mode + q))
    for k, p in _groups(np.asarray(key, dtype=int)):
        sub = m if isinstance(k, slice) else m.take(k)
        if p < 10:
            a = phases.grip(sub, OVERDRIVE if p == GOVERNED else p, x[k], margin=False)
            if p == GOVERNED:
                a = np.minimum(a, 0.0)
            out[0, k] = a
            out[1, k] = a
        elif p // 10 == _GRIP_HELD:
            out[0, k] = 0.0
            out[1, k] = 0.0
        else:
            ph = p % 10
            a, rate = phases.slide(sub, ph, v[k], u[k])
            out[0, k] = a
            out[1, k] = (a if p // 10 == _LOCKED else 0.0 if p // 10 == _HELD
                         else phases.governor_hold(ph, rate))
    out[2] = v
    return out


def _side_rate(m: Model, v, u, p, gripping):
    """The rate of the speed a boundary holds, in phase ``p`` (one a design):
    eq 15 where ``gripping`` (the governor holding the speed), else r times
    eq 29 at vehicle speed ``v`` and surface speed ``u`` with the governor's
    hold."""
    mode = np.where(gripping, _GRIP, _SLIDE)
    out = _rates(m, mode, np.stack([v, u, np.zeros_like(v)]), q=np.asarray(p, dtype=int))
    return np.where(gripping, out[0], out[1])


def _margins(m: Model, v):
    """Eq 15 less the traction limit with gripping tyres at vehicle speeds
    ``v`` (the overdrive's at the governed speed), as :func:`sled_pull`'s onset."""
    x = np.maximum(v, 0.0)
    out = np.empty_like(x)
    key = np.minimum(np.asarray(phases.phase_at(m, x), dtype=int), OVERDRIVE)
    for k, p in _groups(key):
        sub = m if isinstance(k, slice) else m.take(k)
        out[k] = phases.grip(sub, p, x[k])[1]
    return out


def _crossed(g0, g1, sense):
    """Sign changes as scipy's solve_ivp reads them (a zero at either end
    counts), rising (sense 1) or falling (-1)."""
    return ((g0 <= 0.0) & (g1 >= 0.0)) if sense > 0 else ((g0 >= 0.0) & (g1 <= 0.0))


def sled_pull_batch(vehicle: Vehicle, designs=None, settings: RunSettings | None = None, *,
                    rtol: float = BATCH_RTOL, atol: float = BATCH_ATOL) -> SledPullBatch:
    """:func:`sled_pull` for a batch of designs at once (``designs`` as in
    :func:`cvtsim.simulate.simulate_batch`: an array of gearbox ratios, or a
    mapping of any inputs, ``hitch_force_longitudinal`` and
    ``hitch_force_growth`` among them, to arrays).

    The same model and the same events as :func:`sled_pull` (gripping,
    sliding and sliding with no sliding speed in turn; the slip onset, the
    grip again, the stall), integrated for every design at once by DOP853
    (:mod:`cvtsim.solvers.dop853`: its tableau, error estimate, step
    control and continuous extension), each design with its own step size,
    the model refolded at every stage with each design's hitch force at its
    own distance. Events are located on the continuous extension, and so is
    each design's top speed (where its acceleration turns negative).

    While the tyres slide, each step keeps the surface speed's CVT phase
    (so that the rates are smooth within it) and a phase boundary ends it.
    Sliding wheels that reach a boundary eq 29 cannot cross (positive below
    it, not above: the CVT's efficiency drops there, or the governor) are
    held on it, as the exact solver holds them, until eq 29 lets them go
    (:func:`sled_pull`'s step control chatters across it instead, to the
    same motion, in many small steps).
    """
    return _pull_batch(vehicle, designs, settings, rtol, atol)[0]


def _pull_batch(vehicle, designs, settings, rtol=BATCH_RTOL, atol=BATCH_ATOL, distance=None):
    """:func:`sled_pull_batch`, and whether each design covered ``distance``
    (a run to it: each design ends there, if it gets there before it stalls)."""
    from cvtsim.model.limits import illinois  # noqa: PLC0415
    from cvtsim.params.checks import check_settings, check_vehicle  # noqa: PLC0415
    from cvtsim.simulate import designs_of  # noqa: PLC0415
    from cvtsim.solvers import dop853 as dop  # noqa: PLC0415

    vehicle = check_vehicle(vehicle)
    settings = RunSettings() if settings is None else check_settings(settings)
    columns = designs_of(vehicle, designs)
    n = len(next(iter(columns.values())))
    inputs = {"gearbox_ratio": np.asarray(columns.get(
        "gearbox_ratio", np.full(n, float(vehicle.gearbox_ratio))), dtype=float)}
    inputs.update((k, np.asarray(v, dtype=float)) for k, v in columns.items())
    if "gearbox_ratio" not in columns:
        columns = {"gearbox_ratio": inputs["gearbox_ratio"], **columns}
    pull = _Pull(vehicle, columns)
    final0 = pull.pull(0.0).copy()
    growth = pull.growth.copy()
    t_end = float(settings.max_time)

    s_out, t_out, top = np.zeros(n), np.zeros(n), np.zeros(n)
    stalled = np.zeros(n, dtype=bool)
    slid = np.zeros(n, dtype=bool)
    reached = np.zeros(n, dtype=bool)
    goal = np.inf if distance is None else float(distance)

    # At rest: eq 15 against the pull; tyres that slip at rest slide.
    y = np.zeros((3, n))
    m0 = pull.model(y[2])
    a0 = _rates(m0, np.full(n, _GRIP), y)[0]
    marg = _margins(m0, y[0])
    mode = np.where(marg > 0.0, _SLIDE, _GRIP)
    f = _rates(m0, mode, y)
    no_start = (a0 <= 0.0) | ((mode == _SLIDE) & (f[0] <= 0.0))
    mode[(mode == _SLIDE) & (f[1] < f[0])] = _LOCKED
    f = _rates(m0, mode, y)
    slid[:] = (mode != _GRIP) & ~no_start
    stalled[:] = no_start

    rows = np.nonzero(~no_start)[0]
    pull.keep(rows)
    y, f, marg, mode = y[:, rows], f[:, rows], marg[rows], mode[rows]
    bounds = Model.of(vehicle, designs=columns).bounds()[rows]  # (k, 5)
    q = np.asarray(phases.phase_at(pull.model(y[2]), y[1]), dtype=int)
    raw_lo = np.zeros(rows.size)  # r eq 29 below and above a held row's boundary
    raw_hi = np.zeros(rows.size)
    t = np.zeros(rows.size)
    h = np.full(rows.size, BATCH_FIRST_STEP)
    rejected = np.zeros(rows.size, dtype=bool)
    A, B = dop.A[:dop.N_STAGES, :dop.N_STAGES], dop.B
    n_stages, n_all = dop.N_STAGES, dop.N_STAGES_EXTENDED
    interior = np.arange(1, 5)  # ve, shifting's start and end, the governed speed in bounds()

    iterations = 0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        while rows.size and iterations < BATCH_MAX_ITERATIONS:
            iterations += 1
            k = rows.size
            hs = np.minimum(np.minimum(h, BATCH_MAX_STEP), t_end - t)
            K = np.empty((n_all, 3, k))
            K[0] = f
            flat = K.reshape(n_all, 3 * k)
            for s in range(1, n_stages):
                z = (A[s, :s] @ flat[:s]).reshape(3, k) * hs + y
                _rates(pull.model(z[2]), mode, z, out=K[s], q=q)
            y1 = (B @ flat[:n_stages]).reshape(3, k) * hs + y
            m1 = pull.model(y1[2])
            _rates(m1, mode, y1, out=K[n_stages], q=q)
            a, grow = dop.accept(flat, y, y1, hs, h, rejected, rtol, atol)
            if a.size == 0:
                continue
            f1 = K[n_stages]
            marg1 = _margins(m1, y1[0])
            ya, y1a, ma, qa, ha = y[:, a], y1[:, a], mode[a], q[a], hs[a]
            held_a = np.nonzero((ma == _HELD) | (ma == _GRIP_HELD))[0]
            lo1, hi1 = raw_lo[a].copy(), raw_hi[a].copy()
            if held_a.size:
                mh = m1.take(a[held_a])
                vb = y1a[0, held_a]
                ub = y1a[1, held_a]
                gh = ma[held_a] == _GRIP_HELD
                lo1[held_a] = _side_rate(mh, vb, ub, qa[held_a], gh)
                hi1[held_a] = _side_rate(mh, vb, ub, qa[held_a] + 1, gh)
            # The boundaries of a sliding surface speed's phase.
            bq = bounds[a]
            up_b = np.where(np.isin(qa + 1, interior), bq[np.arange(a.size), np.minimum(qa + 1, 4)],
                            np.inf)
            down_b = np.where(np.isin(qa, interior), bq[np.arange(a.size), qa], -np.inf)
            sliding = ma == _SLIDE
            moving = sliding | (ma == _GRIP)
            held = (ma == _HELD) | (ma == _GRIP_HELD)
            # (event: g at the start, g at the end, rising or falling, whose)
            g = {
                0: (ya[0] - STALL_SPEED, y1a[0] - STALL_SPEED, -1, None),
                1: (marg[a], marg1[a], 1, (ma == _GRIP) | (ma == _GRIP_HELD)),
                2: (ya[1] - ya[0], y1a[1] - y1a[0], -1, sliding | (ma == _HELD)),
                3: (marg[a] - DEFAULT_REGRIP, marg1[a] - DEFAULT_REGRIP, -1, ma == _LOCKED),
                4: (raw_lo[a], lo1, -1, held),
                5: (raw_hi[a], hi1, 1, held),
                6: (ya[1] - up_b, y1a[1] - up_b, 1, moving),
                7: (ya[1] - down_b, y1a[1] - down_b, -1, moving),
                8: (ya[2] - goal, y1a[2] - goal, 1, None),
            }
            cross = {}
            for e, (g0, g1, sense, whose) in g.items():
                c = _crossed(g0, g1, sense)
                if e == 5:  # released upwards only once eq 29 above turns positive
                    c = (g0 <= 0.0) & (g1 > 0.0)
                elif e == 6:  # from below the boundary
                    c = (g0 < 0.0) & (g1 >= 0.0)
                elif e == 7:  # from above it, to below
                    c = (g0 >= 0.0) & (g1 < 0.0)
                cross[e] = c if whose is None else c & whose
            peak = (f[0, a] > 0.0) & (f1[0, a] <= 0.0)
            need = peak.copy()
            for c in cross.values():
                need |= c
            x_end = np.ones(a.size)
            which = np.full(a.size, -1)
            y_next = y1a.copy()
            if need.any():
                e_ = np.nonzero(need)[0]
                ae = a[e_]
                Kc = K[:, :, ae]
                Ye = ya[:, e_]
                dop.extra_stages(Kc, Ye, ha[e_], lambda z, out: _rates(
                    pull.model(z[2], ae), ma[e_], z, out=out, q=qa[e_]))
                Yt = Ye.T
                Fe = dop.extension(Kc, Yt, y1a[:, e_].T, ha[e_])

                def at(x, r, Yt=Yt, Fe=Fe):
                    """States (3, len(r)) on the extension of rows r (of e_) at x."""
                    return dense(Yt[r], Fe[:, r], x).T

                def locate(ev, x, r, e_=e_, ae=ae):
                    z = at(x, r)
                    if ev == 0:
                        return z[0] - STALL_SPEED
                    if ev == 2:
                        return z[1] - z[0]
                    if ev == 6:
                        return z[1] - up_b[e_[r]]
                    if ev == 7:
                        return z[1] - down_b[e_[r]]
                    if ev == 8:
                        return z[2] - goal
                    mz = pull.model(z[2], ae[r])
                    if ev in (1, 3):
                        return _margins(mz, z[0]) - (0.0 if ev == 1 else DEFAULT_REGRIP)
                    return _side_rate(mz, z[0], z[1], qa[e_[r]] + (ev == 5),
                                      ma[e_[r]] == _GRIP_HELD)

                for ev, c in cross.items():
                    r = np.nonzero(c[e_])[0]
                    if r.size == 0:
                        continue
                    g0, g1 = g[ev][0][e_][r], g[ev][1][e_][r]
                    x = illinois(lambda x, r=r, ev=ev: locate(ev, x, r), g0, g1)
                    first = x < x_end[e_[r]]
                    x_end[e_[r[first]]] = x[first]
                    which[e_[r[first]]] = ev
                # The top speed: where the acceleration turns negative in the step.
                r = np.nonzero(peak[e_])[0]
                if r.size:
                    def accel_at(x, r=r, ae=ae, e_=e_):
                        z = at(x, r)
                        return _rates(pull.model(z[2], ae[r]), ma[e_[r]], z, q=qa[e_[r]])[0]
                    xp = np.minimum(illinois(accel_at, f[0, ae[r]], f1[0, ae[r]]), x_end[e_[r]])
                    rr = rows[ae[r]]
                    top[rr] = np.maximum(top[rr], at(xp, r)[0])
                ev_rows = np.nonzero(which >= 0)[0]
                if ev_rows.size:
                    y_next[:, ev_rows] = at(x_end[ev_rows], np.searchsorted(e_, ev_rows))
            else:
                ev_rows = np.zeros(0, dtype=int)
            t_next = t[a] + x_end * ha
            top[rows[a]] = np.maximum(top[rows[a]], y_next[0])
            mode_next, q_next = ma.copy(), qa.copy()
            done = np.zeros(a.size, dtype=bool)
            f_next = f1[:, a].copy()
            marg_next = marg1[a].copy()
            lo_next, hi_next = lo1, hi1
            if ev_rows.size:
                w = which[ev_rows]
                done[ev_rows[w == 0]] = True
                stalled[rows[a[ev_rows[w == 0]]]] = True
                done[ev_rows[w == 8]] = True
                reached[rows[a[ev_rows[w == 8]]]] = True
                change = ev_rows[(w > 0) & (w < 8)]
                if change.size:
                    wc = which[change]
                    yc = y_next[:, change]
                    mc = pull.model(yc[2], a[change])
                    mg = _margins(mc, yc[0])
                    new, qn = mode_next[change].copy(), qa[change].copy()
                    # Grip events: the wheels at the car's speed.
                    gripping = np.isin(wc, (1, 2, 3))
                    yc[1, gripping] = yc[0, gripping]
                    slide = (wc == 1) | ((wc == 2) & (mg > DEFAULT_REGRIP))
                    new[gripping] = np.where(slide[gripping], _SLIDE, _GRIP)
                    # Boundary events: the (surface) speed on the boundary.
                    bc = bounds[a[change]]
                    on_b = np.isin(wc, (6, 7))
                    idx = np.arange(change.size)
                    yc[1, wc == 6] = bc[idx[wc == 6], qa[change][wc == 6] + 1]
                    yc[1, wc == 7] = bc[idx[wc == 7], qa[change][wc == 7]]
                    grip_b = on_b & (new == _GRIP)
                    yc[0, grip_b] = yc[1, grip_b]
                    below = np.where(wc == 6, qa[change], qa[change] - 1)
                    lo_c = np.zeros(change.size)
                    hi_c = np.zeros(change.size)
                    if on_b.any():
                        r = np.nonzero(on_b)[0]
                        sub = mc.take(r)
                        gr = new[r] == _GRIP
                        lo_c[r] = _side_rate(sub, yc[0, r], yc[1, r], below[r], gr)
                        hi_c[r] = _side_rate(sub, yc[0, r], yc[1, r], below[r] + 1, gr)
                    hold = on_b & (lo_c > 0.0) & (hi_c <= 0.0)
                    new[hold] = np.where(new[hold] == _GRIP, _GRIP_HELD, _HELD)
                    qn[hold] = below[hold]
                    qn[on_b & ~hold] = np.where(wc[on_b & ~hold] == 6, below[on_b & ~hold] + 1,
                                                below[on_b & ~hold])
                    # Released: moving on, below (4) or above (5) the boundary.
                    off = (wc == 4) | (wc == 5)
                    new[off] = np.where(new[off] == _GRIP_HELD, _GRIP, _SLIDE)
                    qn[wc == 5] = qa[change][wc == 5] + 1
                    # Sliding anew: with no sliding speed where eq 29 would
                    # slow the wheels below the car.
                    fresh = gripping & (new == _SLIDE)
                    qn[gripping] = np.asarray(phases.phase_at(mc, yc[1]), dtype=int)[gripping]
                    fs = _rates(mc, new, yc, q=qn)
                    lock = fresh & (fs[1] < fs[0])
                    if lock.any():
                        new[lock] = _LOCKED
                        fs = _rates(mc, new, yc, q=qn)
                    y_next[:, change] = yc
                    mode_next[change], q_next[change] = new, qn
                    f_next[:, change] = fs
                    marg_next[change] = mg
                    lo_next, hi_next = lo_next.copy(), hi_next.copy()
                    lo_next[change], hi_next[change] = lo_c, hi_c
                    slid[rows[a[change]]] |= new != _GRIP
            y[:, a] = y_next
            t[a] = t_next
            mode[a], q[a] = mode_next, q_next
            f[:, a] = f_next
            marg[a] = marg_next
            raw_lo[a], raw_hi[a] = lo_next, hi_next
            h[a] = ha * grow
            done |= t_next >= t_end
            if done.any():
                gone = np.zeros(k, dtype=bool)
                gone[a[done]] = True
                fin = rows[gone]
                s_out[fin], t_out[fin] = y[2, gone], t[gone]
                keep = ~gone
                rows, y, t, mode, q, f = (rows[keep], y[:, keep], t[keep], mode[keep], q[keep],
                                          f[:, keep])
                marg, h, rejected = marg[keep], h[keep], rejected[keep]
                raw_lo, raw_hi, bounds = raw_lo[keep], raw_hi[keep], bounds[keep]
                pull.keep(keep)
    if rows.size:  # out of iterations: where they got to
        s_out[rows], t_out[rows] = y[2], t
    return SledPullBatch(s_out, t_out, top, stalled, slid, final0 + growth * s_out, no_start,
                         inputs, settings), reached


__all__ = ["HillClimb", "SledPull", "SledPullBatch", "hill_run", "steepest_grade", "sled_pull",
           "sled_pull_batch", "STALL_SPEED"]
