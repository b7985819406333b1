"""The calibration problem: the residuals of trial inputs and each log's
start, and their least-squares solution from several starting points.

Each log's start (``Log.start_time``, where the wheels leave zero) is only
known to a sample or so, and a 20 ms error would shift every speed by
0.1 m/s, so the start is fitted too: one offset per log, from :data:`START_SEARCH`
before the found start to :data:`START_LATE` sample intervals after it, in
the overlay as in the fit.

A logged distance may start anywhere (an odometer): its zero is fitted too,
in closed form (the mean residual); the overlay zeroes it at the fitted start.

The coast after each run's lift (:mod:`~cvtsim.analysis.calibration.coast`)
may add its residuals, each coast's initial speed fitted too; a fit of the
coasts alone (a coast-down test) leaves out the pulls and their starts.

The solution is scipy's bounded ``least_squares`` (:func:`solve`).
"""

from __future__ import annotations

import numpy as np

from cvtsim.analysis.calibration.channels import prepare_channels
from cvtsim.analysis.calibration.coast import initial_speed_bounds, prepare_coast
from cvtsim.analysis.calibration.trace import SimTrace, simulate_trace
from cvtsim.errors import FitError, ParameterError
from cvtsim.io.logs import Log
from cvtsim.params.vehicle import Vehicle

#: The fitted start of a run lies at most this before the start found in (or
#: given for) the log [s], ...
START_SEARCH = 0.5
#: ... and at most this many sample intervals after a start found in the
#: log's wheel speed or speed: its last sample at rest, so the car had started
#: by the next sample (1.5 leaves room for a sample's jitter). A start given
#: as a window, or found in a distance (whose noise hides the first
#: centimetres), may be off either way by START_SEARCH.
START_LATE = 1.5
_AT_REST_CHANNELS = ("wheel_speed_rpm", "speed")


def _latest_start(log: Log) -> float:
    """How far after ``log.start_time`` the run may start [s]."""
    if log.start_source not in _AT_REST_CHANNELS:
        return START_SEARCH
    t = log.time(log.start_source)
    interval = float(np.median(np.diff(t))) if len(t) > 1 else START_SEARCH
    return min(START_LATE * interval, START_SEARCH)


_START_SCALE = 0.05  # s per unit of the optimiser's start variable
_SPEED_SCALE = 1.0  # m/s per unit of the optimiser's coast initial speed


class Problem:
    """The residuals of a fit (or an overlay, with no free inputs) as a
    function of ``x``: the free inputs over their scales, then each log's
    start offset over ``_START_SCALE`` (unless ``pull`` is False: the coasts
    alone), then each coast's initial speed over ``_SPEED_SCALE`` (with
    ``coast``: the logs' coasts, :attr:`coasts`)."""

    def __init__(self, vehicle, logs, free, bounds, channels, noise, coast=False, pull=True):
        self.vehicle = vehicle
        self.logs = list(logs)
        self.free = free
        self.bounds = bounds
        self.prepared = [prepare_channels(log, channels, noise or {}) for log in self.logs]
        for log, prep in zip(self.logs, self.prepared):
            if not prep:
                raise FitError("channels", ",".join(channels),
                               f"{log.source} has no samples of any of them in its run")
        self.initial = [vehicle.input_value(n) for n in free]
        self.scales = [max(abs(x0), (hi - lo) / 10.0) or 1.0
                       for x0, (lo, hi) in zip(self.initial, bounds)]
        self.duration = max(max(float(np.max(c.time)) for c in prep) - log.start_time
                            for log, prep in zip(self.logs, self.prepared)) + START_SEARCH + 0.1
        self.pull = pull
        found = [prepare_coast(log, channels, noise or {}, prep, vehicle.tyre_radius)
                 for log, prep in zip(self.logs, self.prepared)] if coast else []
        self.coasts = [c for c in found if c is not None]
        self._cache = {}
        self._vehicles = {}
        self.evaluations = 0

    # x = [inputs / scales ..., start offsets / _START_SCALE ...]
    @property
    def n_inputs(self):
        return len(self.free)

    @property
    def n_starts(self):
        return len(self.logs) if self.pull else 0

    def x0(self):
        x = [min(max(x0, lo), hi) / s for x0, (lo, hi), s in zip(self.initial, self.bounds, self.scales)]
        return np.array(x + [0.0] * self.n_starts + [c.initial_speed / _SPEED_SCALE for c in self.coasts])

    def x_bounds(self):
        lo = [b[0] / s for b, s in zip(self.bounds, self.scales)] + \
            [-START_SEARCH / _START_SCALE] * self.n_starts
        hi = [b[1] / s for b, s in zip(self.bounds, self.scales)] + \
            [_latest_start(log) / _START_SCALE for log in self.logs][:self.n_starts]
        for c in self.coasts:
            b = initial_speed_bounds(c)
            lo.append(b[0] / _SPEED_SCALE)
            hi.append(b[1] / _SPEED_SCALE)
        return np.array(lo), np.array(hi)

    def inputs(self, x) -> dict:
        return {n: float(v * s) for n, v, s in zip(self.free, x[:self.n_inputs], self.scales)}

    def starts(self, x) -> list[float]:
        if not self.pull:
            return [log.start_time for log in self.logs]
        return [log.start_time + float(d) * _START_SCALE
                for log, d in zip(self.logs, x[self.n_inputs:self.n_inputs + self.n_starts])]

    def coast_speeds(self, x) -> list[float]:
        """Each coast's fitted initial speed [m/s]."""
        return [float(v) * _SPEED_SCALE for v in x[self.n_inputs + self.n_starts:]]

    def trial_vehicle(self, inputs: dict) -> Vehicle:
        try:
            return self.vehicle.replace(**inputs) if inputs else self.vehicle
        except ParameterError as error:
            value = inputs.get(error.field, error.value)
            raise FitError(error.field, value,
                           f"{error.allowed} (a trial value of the fit; "
                           "narrow this input's bounds)") from None

    def coast_vehicle(self, x_inputs) -> Vehicle:
        """The trial vehicle of the coasts (cached as the traces are)."""
        key = np.asarray(x_inputs, float).tobytes()
        if key not in self._vehicles:
            if len(self._vehicles) > 64:
                self._vehicles.clear()
            self._vehicles[key] = self.trial_vehicle(self.inputs(x_inputs))
        return self._vehicles[key]

    def trace(self, x_inputs) -> SimTrace:
        key = np.asarray(x_inputs, float).tobytes()
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            self.evaluations += 1
            self._cache[key] = simulate_trace(self.trial_vehicle(self.inputs(x_inputs)), self.duration)
        return self._cache[key]

    def residuals(self, x, trace=None) -> np.ndarray:
        parts = []
        if self.coasts:
            vehicle = self.coast_vehicle(x[:self.n_inputs])
            coasts = [c.residuals(vehicle, v0) for c, v0 in zip(self.coasts, self.coast_speeds(x))]
        if not self.pull:
            return np.concatenate(coasts)
        trace = trace or self.trace(x[:self.n_inputs])
        radius = self.inputs(x).get("tyre_radius", self.vehicle.tyre_radius)
        for t0, prep in zip(self.starts(x), self.prepared):
            for ch in prep:
                sim = trace.channel(ch.name, ch.time - t0, tyre_radius=radius)
                r = ch.values - sim
                if ch.zero_time is not None:
                    # the distance's zero, fitted (in closed form: the mean residual)
                    r = r - np.mean(r)
                parts.append(r / ch.sigma)
        if self.coasts:
            parts += coasts
        return np.concatenate(parts)

    def jacobian(self, x) -> np.ndarray:
        lo, hi = self.x_bounds()
        base = self.trace(x[:self.n_inputs]) if self.pull else None
        r0 = self.residuals(x, base)
        jac = np.empty((len(r0), len(x)))
        for j in range(len(x)):
            if j < self.n_inputs or j >= self.n_inputs + self.n_starts:
                h = 1e-5 * max(1.0, abs(x[j]))
            else:
                h = 1e-3  # 50 us of start time: the trace is not re-simulated
            step = h if x[j] + h <= hi[j] else -h
            xj = x.copy()
            xj[j] += step
            trace = self.trace(xj[:self.n_inputs]) if j < self.n_inputs and self.pull else base
            jac[:, j] = (self.residuals(xj, trace) - r0) / step
        return jac


def as_logs(logs) -> list[Log]:
    """One log or several, as a non-empty list."""
    logs = [logs] if isinstance(logs, Log) else list(logs)
    if not logs:
        raise FitError("logs", "[]", "give at least one log")
    return logs


#: Candidate starting points of the fit besides the file's values (a Sobol
#: sequence over the bounds; the best :data:`EXTRA_STARTS` are fitted from too).
CANDIDATES = 16
EXTRA_STARTS = 2
#: Most evaluations of the residuals in one least-squares run (a fit that
#: needs more is ill-posed: its result says it did not converge).
MAX_EVALUATIONS = 100


def solve(problem: Problem, multistart: bool = True):
    """Least squares from the file's values and, where the logs' cost is
    lower there, from the best of :data:`CANDIDATES` other points in the
    bounds: a slide of the tyres that starts or not as an input changes
    makes the cost jump, and a fit started on the wrong side of that stays
    there."""
    from scipy.optimize import least_squares  # noqa: PLC0415 - scipy is slow to import
    from scipy.stats import qmc  # noqa: PLC0415

    lo, hi = problem.x_bounds()
    x0 = problem.x0()
    starts = [x0]
    k = problem.n_inputs
    if multistart and k:
        points = qmc.Sobol(k, scramble=True, seed=12345).random(CANDIDATES)
        scored = []
        for p in points:
            x = x0.copy()
            x[:k] = lo[:k] + p * (hi[:k] - lo[:k])
            try:
                r = problem.residuals(x)
            except FitError:
                continue
            scored.append((float(r @ r), x))
        r0 = problem.residuals(x0)
        base_cost = float(r0 @ r0)
        scored.sort(key=lambda item: item[0])
        starts += [x for cost, x in scored[:EXTRA_STARTS] if cost < base_cost]
    best = None
    for x in starts:
        solution = least_squares(problem.residuals, x, jac=problem.jacobian, bounds=(lo, hi),
                                 method="trf", x_scale=1.0, xtol=1e-8, ftol=1e-8, gtol=1e-8,
                                 max_nfev=MAX_EVALUATIONS)
        if best is None or solution.cost < best.cost:
            best = solution
    return best
