"""Calibrating the model to logged runs: the overlay of a log on the
simulated run, and the fit of chosen vehicle inputs to one or more logs.

The simulated run is the public :func:`cvtsim.simulate.simulate` of the
vehicle (exact solver), long enough to cover each log's run; its time series
is interpolated to the log's sample times (speed and distance by cubic
Hermite interpolation with their derivatives, the acceleration and speed,
from the series itself; the engine speed linearly in vehicle speed, which is
exact in the fixed-ratio and shifting phases; the acceleration as the mean
over :data:`ACCELERATION_WINDOW`, which is continuous in the inputs where the
model's acceleration jumps at a phase change). Before the simulated run's
start the car is at rest with the engine at idle; after the series ends (the
governed top speed) it holds its speed.

Each log's start (``Log.start_time``, where the wheels leave zero) is only
known to a sample or so, and a 20 ms error would shift every speed by
0.1 m/s, so the start is fitted too: one offset per log, from :data:`START_SEARCH`
before the found start to :data:`START_LATE` sample intervals after it, in
the overlay as in the fit.

A logged distance may start anywhere (an odometer): its zero is fitted too,
in closed form (the mean residual); the overlay zeroes it at the fitted start.

Residuals are taken on every channel a log has, each sample weighted by the
channel's noise: estimated from the scatter of the channel about its
neighbours (second differences), at least the rounding noise of its
quantisation step (``step / sqrt(12)``) and :data:`NOISE_FLOOR`; or given by
the caller. The fit is scipy's bounded ``least_squares``; standard errors and
correlations come from its Jacobian at the solution, scaled by the reduced
chi-square (so a misjudged noise level does not make them wrong, only the
relative weights of the channels).
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import io
import json
import math
import os
import re
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cvtsim.physics.cvt import PHASES, SHIFTING
from cvtsim.io.logs import CHANNEL_UNITS, Log
from cvtsim.results.run import json_ready as _json_clean
from cvtsim.simulate import simulate
from cvtsim.errors import FitError, ParameterError  # noqa: F401 - re-exported: defined there
from cvtsim.params.vehicle import RunSettings, Vehicle

#: Residual channels, in order.
FIT_CHANNELS = ("speed", "distance", "wheel_speed_rpm", "engine_speed_rpm", "acceleration")

#: Smallest noise assumed for a channel (a noise-free or over-smoothed log
#: must not get an infinite weight), in the channel's unit.
NOISE_FLOOR = {"speed": 0.01, "distance": 0.01, "wheel_speed_rpm": 0.5,
               "engine_speed_rpm": 1.0, "acceleration": 0.01}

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
#: Residuals start this long before the found start (the car at rest), so
#: that a start fitted earlier than the found one is still held to the data [s].
PRE_START = 0.25
_START_SCALE = 0.05  # s per unit of the optimiser's start variable

#: Two inputs whose estimates correlate more than this cannot be told apart.
CORRELATION_LIMIT = 0.95
#: Singular values below this fraction of the largest: a singular Jacobian.
SINGULAR_RCOND = 1e-8

#: Default bounds of the inputs the fit knows best, as factors of the start
#: value (see :func:`default_bounds`).
_BOUND_FACTORS = {
    "tyre_radius": (0.7, 1.3),
    "idle_clutch_torque": (0.2, 3.0),
    "rolling_resistance_coefficient": (0.0, 4.0),
    "mass": (0.5, 2.0),
}
_EFFICIENCIES = ("gearbox_efficiency", "cv_joint_efficiency", "cvt_efficiency_fixed",
                 "cvt_efficiency_shifting")
_MAY_BE_ZERO = ("primary_inertia", "transmission_inertia", "driveshaft_inertia",
                "rolling_resistance_coefficient", "drag_coefficient", "frontal_area",
                "aero_center_height")
#: Inertias that may be far from their start value (the reference car's are
#: a hundredth of a measured Baja pulley's): bounded by this at least [kg m^2].
_INERTIA_UPPER = 0.05

_RAD_S_PER_RPM = 2 * math.pi / 60.0


# -- the simulated run, as functions of time ---------------------------------------

class SimTrace:
    """A simulated run's series as functions of time since its start."""

    def __init__(self, run, max_time: float):
        s = run.series
        keep = s["time"] <= max_time + 1e-9
        self.run = run
        self.t = np.asarray(s["time"], float)[keep]
        self.v = np.asarray(s["speed"], float)[keep]
        self.a = np.asarray(s["acceleration"], float)[keep]
        self.x = np.asarray(s["distance"], float)[keep]
        self.n = np.asarray(s["engine_speed"], float)[keep]
        self.w = np.asarray(s["wheel_speed"], float)[keep]
        self.phase = np.asarray(s["phase"], int)[keep]
        self.tyre_radius = run.vehicle.tyre_radius
        self.idle = run.vehicle.idle_speed

    def _locate(self, tq):
        t = self.t
        i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, max(len(t) - 2, 0))
        h = t[i + 1] - t[i]
        s = np.where(h > 0, (np.clip(tq, t[i], t[i + 1]) - t[i]) / np.where(h > 0, h, 1.0), 0.0)
        return i, h, s

    def _hermite(self, y, dy, i, h, s):
        y0, y1, m0, m1 = y[i], y[i + 1], dy[i] * h, dy[i + 1] * h
        s2, s3 = s * s, s * s * s
        return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * m0
                + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * m1)

    def evaluate(self, tq: np.ndarray) -> dict:
        """Speed, distance, acceleration, engine speed, wheel speed [m/s] and
        phase at times ``tq`` since the run's start."""
        tq = np.asarray(tq, float)
        if len(self.t) < 2:  # the car does not move
            zero = np.zeros_like(tq)
            return {"speed": zero, "distance": zero, "acceleration": zero,
                    "engine_speed": np.full_like(tq, self.idle), "wheel_speed": zero,
                    "phase": np.zeros(tq.shape, int)}
        i, h, s = self._locate(tq)
        v = self._hermite(self.v, self.a, i, h, s)
        x = self._hermite(self.x, self.v, i, h, s)
        a = self.a[i] + (self.a[i + 1] - self.a[i]) * s
        dv = self.v[i + 1] - self.v[i]
        frac = np.where(np.abs(dv) > 1e-12, (v - self.v[i]) / np.where(np.abs(dv) > 1e-12, dv, 1.0), s)
        n = self.n[i] + (self.n[i + 1] - self.n[i]) * np.clip(frac, 0.0, 1.0)
        slip = (self.w[i] - self.v[i]) + ((self.w[i + 1] - self.v[i + 1]) - (self.w[i] - self.v[i])) * s
        w = v + slip
        phase = np.where(s < 1.0, self.phase[i], self.phase[i + 1])
        # before the start: at rest, engine at idle
        before = tq < self.t[0]
        after = tq > self.t[-1]
        v = np.where(before, 0.0, np.where(after, self.v[-1], v))
        w = np.where(before, 0.0, np.where(after, self.w[-1], w))
        x = np.where(before, 0.0, np.where(after, self.x[-1] + self.v[-1] * (tq - self.t[-1]), x))
        a = np.where(before | after, 0.0, a)
        n = np.where(before, self.n[0], np.where(after, self.n[-1], n))
        phase = np.where(before, 0, np.where(after, self.phase[-1], phase))
        return {"speed": v, "distance": x, "acceleration": a, "engine_speed": n,
                "wheel_speed": w, "phase": phase}

    def time_at_distance(self, distance: float) -> float | None:
        """When the run reaches ``distance`` [m] (None if it does not within
        the series): bisection on the interpolated distance."""
        if len(self.x) < 2 or not self.x[-1] >= distance:
            return None
        k = int(np.searchsorted(self.x, distance))
        lo, hi = float(self.t[max(k - 1, 0)]), float(self.t[k])
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.evaluate(np.array([mid]))["distance"][0] < distance:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def channel(self, name: str, tq, tyre_radius: float | None = None) -> np.ndarray:
        """The simulated value of a log channel at times ``tq``."""
        if name == "acceleration":
            # The model's acceleration jumps at each phase change; a sample
            # that a trial input moves across a jump would make the fit's
            # residuals jump too. An accelerometer's reading is filtered
            # anyway: compare the mean over ACCELERATION_WINDOW, from the
            # (continuous) speed.
            tq = np.asarray(tq, float)
            half = 0.5 * ACCELERATION_WINDOW
            ahead = self.evaluate(tq + half)["speed"]
            behind = self.evaluate(tq - half)["speed"]
            return (ahead - behind) / ACCELERATION_WINDOW
        values = self.evaluate(tq)
        if name == "wheel_speed_rpm":
            r = self.tyre_radius if tyre_radius is None else tyre_radius
            return values["wheel_speed"] / r / _RAD_S_PER_RPM
        if name == "engine_speed_rpm":
            return values["engine_speed"]
        return values[name]


#: The simulated acceleration compared with a log's is its mean over this
#: window about each sample (two samples at 50 Hz) [s].
ACCELERATION_WINDOW = 0.04

#: Simulated runs cover no distance limit in practice: they end at max_time.
_OPEN_DISTANCE = 1.0e5  # m


#: Simulated runs go on this long past the time they are needed for: the
#: series' last row may fall a step short of ``max_time`` [s].
_TRACE_MARGIN = 0.25


def simulate_trace(vehicle: Vehicle, duration: float) -> SimTrace:
    """The vehicle's run for at least ``duration`` seconds, as a :class:`SimTrace`."""
    settings = RunSettings(distance=_OPEN_DISTANCE, max_time=max(duration, 0.05) + _TRACE_MARGIN)
    return SimTrace(simulate(vehicle, settings=settings), settings.max_time)


# -- preparing logs -------------------------------------------------------------

@dataclass(frozen=True)
class _Channel:
    name: str
    time: np.ndarray  #: log clock [s]
    values: np.ndarray  #: measured, in CHANNEL_UNITS
    sigma: float
    #: a distance's level over the log, smoothed (a moving mean of
    #: _ZERO_SAMPLES): its value at the fitted start is the run's zero
    zero_time: np.ndarray | None = None
    zero_values: np.ndarray | None = None

    def zero(self, t0: float) -> float:
        """What to subtract from the values for a run starting at ``t0``."""
        if self.zero_time is None:
            return 0.0
        return float(np.interp(t0, self.zero_time, self.zero_values))


_ZERO_SAMPLES = 9  # a distance's noise at rest, averaged over 9 samples


def estimate_noise(times: np.ndarray, values: np.ndarray, quantum: float = 0.0,
                   floor: float = 0.0) -> float:
    """A channel's noise (standard deviation): the robust scatter of each
    sample about the straight line through its neighbours, at least the
    rounding noise of its quantisation step and ``floor``.

    >>> rng = np.random.default_rng(1)
    >>> t = np.arange(0, 10, 0.02)
    >>> round(estimate_noise(t, np.sin(t) + rng.normal(0, 0.1, t.size)), 2)
    0.1
    """
    sigma = 0.0
    if len(values) >= 5:
        t0, t1, t2 = times[:-2], times[1:-1], times[2:]
        span = t2 - t0
        ok = span > 0
        w = np.where(ok, (t1 - t0) / np.where(ok, span, 1.0), 0.5)
        e = values[1:-1] - ((1 - w) * values[:-2] + w * values[2:])
        gain = np.sqrt(1 + (1 - w) ** 2 + w ** 2)
        scaled = (e / gain)[ok]
        if scaled.size:
            sigma = 1.4826 * float(np.median(np.abs(scaled - np.median(scaled))))
    return max(sigma, quantum / math.sqrt(12.0), floor)


def _prepare(log: Log, channels, noise: dict) -> list[_Channel]:
    out = []
    for name in channels:
        if not log.has(name):
            continue
        t, v = log.time(name), log.values(name)
        keep = (t >= log.start_time - PRE_START) & (t <= log.end_time)
        if keep.sum() < 2:
            continue
        zero_t = zero_v = None
        if name == "distance":
            # The log's distance starts anywhere (an odometer): zero it at the
            # fitted start, on its level smoothed over a few samples.
            k = min(_ZERO_SAMPLES, len(v))
            zero_v = np.convolve(np.pad(v, (k // 2, k - 1 - k // 2), mode="edge"),
                                 np.ones(k) / k, mode="valid")
            zero_t = t
        sigma = noise.get(name)
        if sigma is None:
            sigma = estimate_noise(t[keep], v[keep], log.quantum.get(name, 0.0), NOISE_FLOOR[name])
        out.append(_Channel(name, t[keep], v[keep], float(sigma), zero_t, zero_v))
    return out


# -- free inputs and their bounds ------------------------------------------------

_NUMERIC_FIELDS = tuple(f.name for f in dataclasses.fields(Vehicle) if f.name != "torque_polynomial")


def check_free(free) -> tuple[str, ...]:
    """The free inputs' names, each a numeric :class:`Vehicle` field."""
    names = tuple(n.strip() for n in free if n.strip())
    for name in names:
        if name == "torque_polynomial":
            raise FitError("free", name, "the torque curve is not fitted; measure it on a "
                           "dynamometer, or fit the inputs that are single numbers")
        if name not in _NUMERIC_FIELDS:
            close = difflib.get_close_matches(name, _NUMERIC_FIELDS, n=1)
            hint = f"; did you mean {close[0]}?" if close else \
                "; the inputs are the vehicle file's keys, e.g. engagement_speed, tyre_radius"
            raise FitError("free", name, f"unknown vehicle input{hint}")
    seen = set()
    for name in names:
        if name in seen:
            raise FitError("free", name, "given twice")
        seen.add(name)
    return names


def default_bounds(vehicle: Vehicle, name: str, free=()) -> tuple[float, float]:
    """Bounds of a free input that keep every trial vehicle valid: a range
    about its start value (0.5 to 2 times by default; see the module's
    table), cut to what the vehicle allows (engine speeds in their order,
    efficiencies in (0, 1], ...). Two free engine speeds meet half-way."""
    x0 = getattr(vehicle, name)
    lo_f, hi_f = _BOUND_FACTORS.get(name, (0.5, 2.0))
    lo, hi = sorted((x0 * lo_f, x0 * hi_f))  # a negative input (a hitch force) too
    if x0 == 0:
        lo, hi = 0.0, 1.0
    if name in ("primary_inertia", "transmission_inertia", "driveshaft_inertia"):
        lo, hi = 0.0, max(hi, _INERTIA_UPPER)
    elif name in _MAY_BE_ZERO:
        lo = 0.0
    if name == "rolling_resistance_coefficient":
        hi = max(hi, 0.2)
    if name in _EFFICIENCIES:
        hi = min(hi, 1.0)
    speeds = {"idle_speed": vehicle.idle_speed, "engagement_speed": vehicle.engagement_speed,
              "shift_speed": vehicle.shift_speed, "governed_speed": vehicle.governed_speed}
    order = list(speeds)
    if name in speeds:
        k = order.index(name)
        margin = 1.0  # rpm: the order is strict (idle < engagement < shift)
        if k > 0:
            below = order[k - 1]
            limit = speeds[below] if below not in free else 0.5 * (speeds[below] + x0)
            lo = max(lo, limit + margin)
        if k < len(order) - 1:
            above = order[k + 1]
            limit = speeds[above] if above not in free else 0.5 * (speeds[above] + x0)
            if name == "shift_speed" and above not in free:
                hi = min(hi, limit)  # shift_speed may equal governed_speed
            else:
                hi = min(hi, limit - margin)
    if name == "kinetic_friction":
        hi = min(hi, vehicle.static_friction)
    if name == "cvt_high_ratio":
        hi = min(hi, vehicle.cvt_low_ratio * (1 - 1e-6))
    if name == "cvt_low_ratio":
        lo = max(lo, vehicle.cvt_high_ratio * (1 + 1e-6))
    return float(lo), float(hi)


# -- results -----------------------------------------------------------------------

@dataclass(frozen=True)
class LogOverlay:
    """One log against the simulated run, aligned at the run's start.

    ``measured`` maps a channel to ``(time since start [s], values)``; the
    speed is the logged one or, without it, the wheel speed times the tyre
    radius (``speed_source`` says which); the distance the logged one
    (from the start) or the measured speed integrated. ``simulated`` holds the
    simulated series (``time``, ``speed``, ``distance``, ``engine_speed``,
    ``phase``) over the log's run; ``at_samples`` the simulated value of each
    measured channel at its sample times.
    """

    source: str
    start_time: float  #: the run's (fitted) start on the log's clock [s]
    duration: float  #: length of the run [s]
    measured: dict
    speed_source: str  #: "speed", "wheel_speed_rpm" or "none"
    distance_source: str  #: "distance", "integrated speed" or "none"
    simulated: dict
    at_samples: dict
    rms_speed_error: float | None  #: [m/s]
    rms_engine_speed_error: float | None  #: [rpm]
    distance: float  #: the distance of the time-to-distance figures [m]
    measured_time_to_distance: float | None  #: [s]
    simulated_time_to_distance: float | None  #: [s]
    measured_shifting_engine_speed: float | None  #: mean in the model's shifting phase [rpm]
    simulated_shifting_engine_speed: float | None  #: the model's shift speed [rpm]
    phases: tuple  #: the simulated run's PhaseSpans
    #: engine speed [rpm] against vehicle speed [m/s]: ``measured_speed`` and
    #: ``measured_engine_speed`` (the measured speed at each engine sample),
    #: ``simulated_speed``, ``simulated_engine_speed``, ``simulated_phase``
    shift_curve: dict

    def residuals(self) -> dict:
        """Each measured channel's residual, log less model, at its samples:
        ``{channel: (time since the start [s], residual in CHANNEL_UNITS)}``."""
        return {c: (t, v - self.at_samples[c]) for c, (t, v) in self.measured.items()}

    def figures(self) -> dict:
        diff = None
        if self.measured_time_to_distance is not None and self.simulated_time_to_distance is not None:
            diff = self.simulated_time_to_distance - self.measured_time_to_distance
        return {
            "source": self.source,
            "start_time": self.start_time,
            "duration": self.duration,
            "speed_source": self.speed_source,
            "distance_source": self.distance_source,
            "rms_speed_error": self.rms_speed_error,
            "rms_engine_speed_error_rpm": self.rms_engine_speed_error,
            "distance": self.distance,
            "measured_time_to_distance": self.measured_time_to_distance,
            "simulated_time_to_distance": self.simulated_time_to_distance,
            "time_to_distance_error": diff,
            "measured_shifting_engine_speed_rpm": self.measured_shifting_engine_speed,
            "simulated_shifting_engine_speed_rpm": self.simulated_shifting_engine_speed,
            "samples": {c: int(len(v[0])) for c, v in self.measured.items()},
        }


@dataclass(frozen=True)
class LogComparison:
    """Logs against the simulated run of one vehicle (``cvtsim compare-log``)."""

    name: str
    vehicle: Vehicle
    overlays: tuple

    @property
    def rms_speed_error(self) -> float | None:
        """RMS speed error over every log's speed samples [m/s]."""
        return _pooled_rms([(o.measured.get("speed"), o.at_samples.get("speed"))
                            for o in self.overlays])

    def summary(self) -> dict:
        return {"vehicle": self.name, "rms_speed_error": self.rms_speed_error,
                "logs": [o.figures() for o in self.overlays]}

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(_json_clean(self.summary()), indent=indent, allow_nan=False)

    def to_csv(self, path=None) -> str | None:
        """One row a measured sample: ``log, channel, time [s], measured,
        simulated, unit, phase`` (the simulated phase at that time)."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["log", "channel", "time [s]", "measured", "simulated", "unit", "phase"])
        for o in self.overlays:
            phases = o.at_samples.get("_phase", {})
            for channel, (t, values) in o.measured.items():
                sim = o.at_samples[channel]
                unit = CHANNEL_UNITS[channel]
                ph = phases.get(channel)
                for k in range(len(t)):
                    writer.writerow([o.source, channel, f"{t[k]:.6g}", f"{values[k]:.8g}",
                                     f"{sim[k]:.8g}", unit,
                                     PHASES[int(ph[k])] if ph is not None else ""])
        return _write_or_return(buffer.getvalue(), path)

    def plot(self, kind: str = "overview", **kwargs):
        """Forward to :func:`cvtsim.viz.log_plots.plot_comparison`."""
        from cvtsim.viz import log_plots as plots_log  # noqa: PLC0415

        return plots_log.plot_comparison(self, kind=kind, **kwargs)


@dataclass(frozen=True)
class FitResult:
    """Vehicle inputs fitted to logs (``cvtsim fit``).

    ``values`` and ``standard_errors`` are in the vehicle file's plain units
    (SI, engine speeds in rpm); ``correlation`` is between the free inputs,
    in ``free`` order; ``start_times`` is each log's fitted start [s, the
    log's clock]; ``comparison`` the logs against the fitted vehicle.
    """

    free: tuple
    initial: tuple
    values: tuple
    standard_errors: tuple
    bounds: tuple
    correlation: np.ndarray
    start_times: tuple
    vehicle: Vehicle
    comparison: LogComparison
    samples: int
    channels: dict  #: channel -> {"samples", "noise", "rms_residual"} over all logs
    reduced_chi_square: float
    warnings: tuple
    success: bool
    message: str
    evaluations: int
    sources: tuple

    @property
    def rms_speed_error(self) -> float | None:
        return self.comparison.rms_speed_error

    def fitted(self) -> dict:
        return {n: {"value": v, "standard_error": e}
                for n, v, e in zip(self.free, self.values, self.standard_errors)}

    def summary(self) -> dict:
        return {
            "fitted": self.fitted(),
            "rms_speed_error": self.rms_speed_error,
            "samples": self.samples,
            "initial": dict(zip(self.free, self.initial)),
            "bounds": {n: list(b) for n, b in zip(self.free, self.bounds)},
            "units": {n: _unit(n) for n in self.free},
            "correlation": [list(map(float, row)) for row in self.correlation],
            "start_times": dict(zip(self.sources, self.start_times)),
            "channels": self.channels,
            "reduced_chi_square": self.reduced_chi_square,
            "warnings": list(self.warnings),
            "success": self.success,
            "message": self.message,
            "evaluations": self.evaluations,
            "logs": [o.figures() for o in self.comparison.overlays],
        }

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(_json_clean(self.summary()), indent=indent, allow_nan=False)

    def to_csv(self, path=None) -> str | None:
        """One row a free input: name, unit, initial, value, standard error, bounds."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["input", "unit", "initial", "value", "standard_error", "lower", "upper"])
        for n, x0, v, e, (lo, hi) in zip(self.free, self.initial, self.values,
                                         self.standard_errors, self.bounds):
            writer.writerow([n, _unit(n), f"{x0:.8g}", f"{v:.8g}", f"{e:.4g}", f"{lo:.8g}",
                             f"{hi:.8g}"])
        return _write_or_return(buffer.getvalue(), path)

    def table(self) -> str:
        """The fitted inputs as readable text."""
        width = max([len(n) for n in self.free] + [5])
        lines = [f"{'input':<{width}}  {'start':>12}  {'fitted':>12}  {'std. error':>11}  unit"]
        for n, x0, v, e in zip(self.free, self.initial, self.values, self.standard_errors):
            lines.append(f"{n:<{width}}  {x0:>12.6g}  {v:>12.6g}  {e:>11.3g}  {_unit(n)}")
        if len(self.free) > 1:
            lines += ["", "correlation"]
            for n, row in zip(self.free, self.correlation):
                lines.append(f"  {n:<{width}}  " + "  ".join(f"{c:>6.3f}" for c in row))
        return "\n".join(lines)

    def plot(self, kind: str = "overview", **kwargs):
        """Forward to :func:`cvtsim.viz.log_plots.plot_fit`."""
        from cvtsim.viz import log_plots as plots_log  # noqa: PLC0415

        return plots_log.plot_fit(self, kind=kind, **kwargs)


def _unit(name: str) -> str:
    from cvtsim.io.vehiclefile import field_unit  # noqa: PLC0415

    return field_unit(name)


def _write_or_return(text: str, path):
    if path is None:
        return text
    write_whole(path, text)
    return None


def _pooled_rms(pairs) -> float | None:
    errors = [np.asarray(m[1]) - np.asarray(s) for m, s in pairs if m is not None and len(m[1])]
    if not errors:
        return None
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(e * e)))


# -- the problem: residuals of inputs and starts -------------------------------------

class _Problem:
    def __init__(self, vehicle, logs, free, bounds, channels, noise):
        self.vehicle = vehicle
        self.logs = list(logs)
        self.free = free
        self.bounds = bounds
        self.prepared = [_prepare(log, channels, noise or {}) for log in self.logs]
        for log, prep in zip(self.logs, self.prepared):
            if not prep:
                raise FitError("channels", ",".join(channels),
                               f"{log.source} has no samples of any of them in its run")
        self.initial = [getattr(vehicle, n) for n in free]
        self.scales = [max(abs(x0), (hi - lo) / 10.0) or 1.0
                       for x0, (lo, hi) in zip(self.initial, bounds)]
        self.duration = max(max(float(np.max(c.time)) for c in prep) - log.start_time
                            for log, prep in zip(self.logs, self.prepared)) + START_SEARCH + 0.1
        self._cache = {}
        self.evaluations = 0

    # x = [inputs / scales ..., start offsets / _START_SCALE ...]
    @property
    def n_inputs(self):
        return len(self.free)

    def x0(self):
        x = [min(max(x0, lo), hi) / s for x0, (lo, hi), s in zip(self.initial, self.bounds, self.scales)]
        return np.array(x + [0.0] * len(self.logs))

    def x_bounds(self):
        lo = [b[0] / s for b, s in zip(self.bounds, self.scales)] + \
            [-START_SEARCH / _START_SCALE] * len(self.logs)
        hi = [b[1] / s for b, s in zip(self.bounds, self.scales)] + \
            [_latest_start(log) / _START_SCALE for log in self.logs]
        return np.array(lo), np.array(hi)

    def inputs(self, x) -> dict:
        return {n: float(v * s) for n, v, s in zip(self.free, x[:self.n_inputs], self.scales)}

    def starts(self, x) -> list[float]:
        return [log.start_time + float(d) * _START_SCALE
                for log, d in zip(self.logs, x[self.n_inputs:])]

    def trial_vehicle(self, inputs: dict) -> Vehicle:
        try:
            return self.vehicle.replace(**inputs) if inputs else self.vehicle
        except ParameterError as error:
            value = inputs.get(error.field, error.value)
            raise FitError(error.field, value,
                           f"{error.allowed} (a trial value of the fit; narrow this input's bounds)") from None

    def trace(self, x_inputs) -> SimTrace:
        key = np.asarray(x_inputs, float).tobytes()
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            self.evaluations += 1
            self._cache[key] = simulate_trace(self.trial_vehicle(self.inputs(x_inputs)), self.duration)
        return self._cache[key]

    def residuals(self, x, trace=None) -> np.ndarray:
        trace = trace or self.trace(x[:self.n_inputs])
        radius = self.inputs(x).get("tyre_radius", self.vehicle.tyre_radius)
        parts = []
        for t0, prep in zip(self.starts(x), self.prepared):
            for ch in prep:
                sim = trace.channel(ch.name, ch.time - t0, tyre_radius=radius)
                r = ch.values - sim
                if ch.zero_time is not None:
                    # the distance's zero, fitted (in closed form: the mean residual)
                    r = r - np.mean(r)
                parts.append(r / ch.sigma)
        return np.concatenate(parts)

    def jacobian(self, x) -> np.ndarray:
        lo, hi = self.x_bounds()
        base = self.trace(x[:self.n_inputs])
        r0 = self.residuals(x, base)
        jac = np.empty((len(r0), len(x)))
        for j in range(len(x)):
            if j < self.n_inputs:
                h = 1e-5 * max(1.0, abs(x[j]))
            else:
                h = 1e-3  # 50 us of start time: the trace is not re-simulated
            step = h if x[j] + h <= hi[j] else -h
            xj = x.copy()
            xj[j] += step
            trace = self.trace(xj[:self.n_inputs]) if j < self.n_inputs else base
            jac[:, j] = (self.residuals(xj, trace) - r0) / step
        return jac


def _overlay(problem: _Problem, vehicle: Vehicle, trace: SimTrace, log: Log, start: float,
             prep: list[_Channel], distance: float) -> LogOverlay:
    duration = log.end_time - start
    measured, at_samples, phases_at = {}, {}, {}
    radius = vehicle.tyre_radius
    for ch in prep:
        keep = ch.time >= start
        t = ch.time[keep] - start
        v = ch.values[keep] - ch.zero(start)
        measured[ch.name] = (t, v)
        at_samples[ch.name] = trace.channel(ch.name, t, tyre_radius=radius)
        phases_at[ch.name] = trace.evaluate(t)["phase"]
    speed_source = "none"
    if "speed" in measured:
        speed_source = "speed"
    elif "wheel_speed_rpm" in measured:
        t, rpm = measured["wheel_speed_rpm"]
        measured["speed"] = (t, rpm * _RAD_S_PER_RPM * radius)
        at_samples["speed"] = trace.channel("speed", t)
        phases_at["speed"] = trace.evaluate(t)["phase"]
        speed_source = "wheel_speed_rpm"
    distance_source = "none"
    if "distance" in measured:
        distance_source = "distance"
    elif "speed" in measured:
        t, v = measured["speed"]
        x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))]) if len(t) else t
        distance_source = "integrated speed"
        measured["distance"] = (t, x)
        at_samples["distance"] = trace.channel("distance", t)
        phases_at["distance"] = trace.evaluate(t)["phase"]
    # order the channels as FIT_CHANNELS
    measured = {c: measured[c] for c in FIT_CHANNELS if c in measured}
    at_samples = {c: at_samples[c] for c in measured}
    at_samples["_phase"] = {c: phases_at[c] for c in measured}

    grid_t = np.concatenate([trace.t[trace.t <= duration], [duration]])
    sim_values = trace.evaluate(grid_t)
    simulated = {"time": grid_t, "speed": sim_values["speed"], "distance": sim_values["distance"],
                 "engine_speed": sim_values["engine_speed"], "phase": sim_values["phase"]}

    rms_speed = None
    if "speed" in measured and len(measured["speed"][0]):
        e = measured["speed"][1] - at_samples["speed"]
        rms_speed = float(np.sqrt(np.mean(e * e)))
    rms_engine = None
    shifting_measured = None
    if "engine_speed_rpm" in measured and len(measured["engine_speed_rpm"][0]):
        t, n = measured["engine_speed_rpm"]
        e = n - at_samples["engine_speed_rpm"]
        rms_engine = float(np.sqrt(np.mean(e * e)))
        span = next((p for p in trace.run.phases if p.name == PHASES[SHIFTING]), None)
        if span is not None:
            inside = (t >= span.start_time) & (t <= min(span.end_time, duration))
            if inside.any():
                shifting_measured = float(np.mean(n[inside]))
    shifting_model = vehicle.shift_speed if any(
        p.name == PHASES[SHIFTING] and p.start_time <= duration for p in trace.run.phases) else None

    measured_ttd = _time_at(*measured["distance"], distance) if "distance" in measured else None
    sim_ttd = trace.time_at_distance(distance)
    if sim_ttd is not None and sim_ttd > duration:
        sim_ttd = None  # beyond the log's run: not compared
    shift_curve = {"simulated_speed": simulated["speed"],
                   "simulated_engine_speed": simulated["engine_speed"],
                   "simulated_phase": simulated["phase"]}
    if "engine_speed_rpm" in measured and "speed" in measured and len(measured["speed"][0]) > 1:
        tn, n = measured["engine_speed_rpm"]
        ts, vs = measured["speed"]
        inside = (tn >= ts[0]) & (tn <= ts[-1])
        shift_curve["measured_speed"] = np.interp(tn[inside], ts, vs)
        shift_curve["measured_engine_speed"] = n[inside]
    return LogOverlay(
        shift_curve=shift_curve,
        source=log.source, start_time=start, duration=duration, measured=measured,
        speed_source=speed_source, distance_source=distance_source, simulated=simulated,
        at_samples=at_samples, rms_speed_error=rms_speed, rms_engine_speed_error=rms_engine,
        distance=distance, measured_time_to_distance=measured_ttd,
        simulated_time_to_distance=sim_ttd, measured_shifting_engine_speed=shifting_measured,
        simulated_shifting_engine_speed=shifting_model,
        phases=tuple(p for p in trace.run.phases if p.start_time <= duration))


def _time_at(t, x, distance) -> float | None:
    """When a distance series first reaches ``distance`` (None if it does not)."""
    if t is None or len(t) < 2 or not np.max(x) >= distance:
        return None
    k = int(np.argmax(x >= distance))
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (distance - x[k - 1]) * (t[k] - t[k - 1]) / (x[k] - x[k - 1]))


# -- the public functions ------------------------------------------------------

def _as_logs(logs) -> list[Log]:
    logs = [logs] if isinstance(logs, Log) else list(logs)
    if not logs:
        raise FitError("logs", "[]", "give at least one log")
    return logs


def _check_channels(channels) -> tuple[str, ...]:
    channels = tuple(FIT_CHANNELS if channels is None else channels)
    for c in channels:
        if c not in FIT_CHANNELS:
            raise FitError("channels", c, f"unknown channel; the channels are {', '.join(FIT_CHANNELS)}")
    return channels


def compare_log(vehicle: Vehicle, logs, *, name: str = "vehicle", distance: float = 45.72,
                channels=None, noise: dict | None = None) -> LogComparison:
    """Each log against the vehicle's simulated run, each log's start fitted
    (nothing else): speed, distance and engine speed over time, the shift
    curve, the RMS speed error, the time to ``distance`` [m] (150 ft by
    default) and the engine speed in the shifting phase."""
    logs = _as_logs(logs)
    problem = _Problem(vehicle, logs, (), (), _check_channels(channels), noise)
    x = _solve(problem).x
    return _comparison(problem, x, name, distance)


def _comparison(problem, x, name, distance) -> LogComparison:
    vehicle = problem.trial_vehicle(problem.inputs(x))
    trace = problem.trace(x[:problem.n_inputs])
    overlays = tuple(_overlay(problem, vehicle, trace, log, t0, prep, distance)
                     for log, t0, prep in zip(problem.logs, problem.starts(x), problem.prepared))
    return LogComparison(name=name, vehicle=vehicle, overlays=overlays)


#: Candidate starting points of the fit besides the file's values (a Sobol
#: sequence over the bounds; the best :data:`EXTRA_STARTS` are fitted from too).
CANDIDATES = 16
EXTRA_STARTS = 2
#: Most evaluations of the residuals in one least-squares run (a fit that
#: needs more is ill-posed: its result says it did not converge).
MAX_EVALUATIONS = 100


def _solve(problem: _Problem, multistart: bool = True):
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


def fit(vehicle: Vehicle, logs, free, *, bounds: dict | None = None, channels=None,
        noise: dict | None = None, name: str = "vehicle", distance: float = 45.72,
        multistart: bool = True) -> FitResult:
    """Fit the ``free`` inputs (names of :class:`Vehicle` fields) of
    ``vehicle`` to one or more logs (:class:`cvtsim.io.logs.Log`) of that car.

    ``bounds`` maps an input to ``(lower, upper)`` in plain units (default
    :func:`default_bounds`); ``channels`` limits the residuals to some
    channels (default: all the logs have); ``noise`` gives a channel's noise
    (standard deviation, in its unit) instead of estimating it;
    ``multistart=False`` fits from the vehicle's values only (see
    :func:`_solve`).
    """
    logs = _as_logs(logs)
    free = check_free(free)
    if not free:
        raise FitError("free", "", "name at least one vehicle input to fit")
    all_bounds = []
    for n in free:
        b = (bounds or {}).get(n)
        if b is None:
            b = default_bounds(vehicle, n, free)
        lo, hi = float(b[0]), float(b[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise FitError(f"bounds.{n}", f"{lo:g}:{hi:g}", "must be finite with lower < upper")
        for end in (lo, hi):
            try:
                vehicle.replace(**{n: end})
            except ParameterError as error:
                raise FitError(f"bounds.{n}", f"{lo:g}:{hi:g}",
                               f"the vehicle refuses {n} = {end:g} ({error})") from None
        all_bounds.append((lo, hi))
    for n in (bounds or {}):
        if n not in free:
            raise FitError("bounds", n, "bounds given for an input that is not free")
    problem = _Problem(vehicle, logs, free, tuple(all_bounds), _check_channels(channels), noise)
    solution = _solve(problem, multistart)
    x = solution.x
    jac = problem.jacobian(x)
    r = problem.residuals(x)
    m, n_par = jac.shape
    zeros = sum(ch.zero_time is not None for prep in problem.prepared for ch in prep)
    dof = max(m - n_par - zeros, 1)  # each distance's zero is fitted too
    chi2 = float(r @ r) / dof
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    warnings = []
    singular = sv <= SINGULAR_RCOND * sv[0] if sv.size and sv[0] > 0 else np.ones(sv.shape, bool)
    inv = np.where(singular, 0.0, 1.0 / np.where(singular, 1.0, sv) ** 2)
    cov_x = (vt.T * inv) @ vt * chi2
    k = problem.n_inputs
    scales = np.array(problem.scales)
    se = np.sqrt(np.maximum(np.diag(cov_x)[:k], 0.0)) * scales
    if singular.any():
        for idx in np.flatnonzero(singular):
            weights = np.abs(vt[idx, :k])
            involved = [free[j] for j in np.flatnonzero(weights > 0.1 * max(weights.max(), 1e-300))]
            warnings.append("singular Jacobian: the logs do not determine "
                            + (" and ".join(involved) if involved else "the run's start")
                            + " (their standard errors are not meaningful)")
            for j in np.flatnonzero(weights > 0.1 * max(weights.max(), 1e-300)):
                se[j] = math.inf
    sd = np.sqrt(np.maximum(np.diag(cov_x), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr_all = cov_x / np.outer(sd, sd)
    corr_all = np.where(np.isfinite(corr_all), corr_all, 0.0)
    np.fill_diagonal(corr_all, 1.0)
    corr = corr_all[:k, :k]
    for i in range(k):
        for j in range(i + 1, k):
            if abs(corr[i, j]) > CORRELATION_LIMIT:
                warnings.append(f"{free[i]} and {free[j]} cannot be told apart from these logs "
                                f"(correlation {corr[i, j]:+.3f}): fix one, or add a channel "
                                "or a log that separates them")
        for j in range(k, corr_all.shape[0]):
            if abs(corr_all[i, j]) > CORRELATION_LIMIT:
                warnings.append(f"{free[i]} cannot be told apart from the start of "
                                f"{problem.logs[j - k].source} (correlation {corr_all[i, j]:+.3f})")
    values = problem.inputs(x)
    for n, (lo, hi) in zip(free, all_bounds):
        if min(values[n] - lo, hi - values[n]) <= 1e-6 * (hi - lo):
            warnings.append(f"{n} = {values[n]:.6g} {_unit(n)} is at its bound "
                            f"({lo:.6g} to {hi:.6g}); its standard error is not meaningful")
    channel_stats = {}
    offset = 0
    for prep in problem.prepared:
        for ch in prep:
            part = r[offset:offset + len(ch.values)]
            offset += len(ch.values)
            stat = channel_stats.setdefault(ch.name, {"samples": 0, "sum": 0.0, "noise": []})
            stat["samples"] += len(part)
            stat["sum"] += float(np.sum((part * ch.sigma) ** 2))
            stat["noise"].append(ch.sigma)
    channels_out = {c: {"samples": s["samples"], "unit": CHANNEL_UNITS[c],
                        "noise": float(np.mean(s["noise"])),
                        "rms_residual": math.sqrt(s["sum"] / s["samples"])}
                    for c, s in channel_stats.items()}
    comparison = _comparison(problem, x, name, distance)
    warnings += _slip_warnings(problem.trace(x[:k]).run, free)
    return FitResult(
        free=free, initial=tuple(float(v) for v in problem.initial),
        values=tuple(values[n] for n in free), standard_errors=tuple(float(e) for e in se),
        bounds=tuple(all_bounds), correlation=corr, start_times=tuple(problem.starts(x)),
        vehicle=comparison.vehicle, comparison=comparison, samples=int(m), channels=channels_out,
        reduced_chi_square=chi2, warnings=tuple(warnings), success=bool(solution.success),
        message=str(solution.message), evaluations=problem.evaluations,
        sources=tuple(log.source for log in logs))


#: Inputs that act only through the clutching phase's clutch torque (eqs
#: 17-24), which a slide of the tyres in that phase makes moot.
_CLUTCHING_INPUTS = ("engagement_speed", "idle_clutch_torque")


def _slip_warnings(run, free) -> list[str]:
    """The fitted run slides in the clutching phase: the sliding locks the
    clutch, so the engagement speed and the clutch torque hardly matter."""
    clutching = next((p for p in run.phases if p.name == PHASES[0]), None)
    if clutching is None or not run.slips or run.slips[0].start_time >= clutching.end_time:
        return []
    out = []
    for name in _CLUTCHING_INPUTS:
        if name in free:
            out.append(f"the fitted car's tyres slide from {run.slips[0].start_time:.3f} s, in the "
                       f"clutching phase, which locks the clutch: the logs say little about {name} "
                       "whatever its standard error (a fit from other values may end far from it)")
    return out


# -- writing the calibrated vehicle file -------------------------------------------

def write_whole(path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (a temporary file
    beside it, then renamed into place)."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    handle = tempfile.NamedTemporaryFile("w", encoding="utf-8", newline="", dir=directory,
                                         prefix=f".{path.name}.", suffix=".tmp", delete=False)
    try:
        with handle:
            handle.write(text)
        os.replace(handle.name, path)
    except BaseException:
        try:
            os.unlink(handle.name)
        except OSError:
            pass
        raise


_SECTION = re.compile(r"^\s*\[\s*([A-Za-z0-9_.\- ]+?)\s*\]\s*(#.*)?$")


def calibrated_vehicle_text(result: FitResult, source_text: str, source_name: str) -> str:
    """The vehicle file ``source_text`` with the fitted inputs' values
    replaced (or added to their section), each with a comment giving its
    standard error and the value it replaced, a header naming the logs, and
    ", calibrated" after its ``name``."""
    from cvtsim.io.vehiclefile import FIELD_SECTION, parse_vehicle  # noqa: PLC0415

    lines = source_text.splitlines()
    header = [
        f"# Calibrated with cvtsim fit: {', '.join(result.free)} fitted to the log(s) "
        f"{', '.join(result.sources)}",
        f"# (RMS speed error {_fmt(result.rms_speed_error)} m/s over {result.samples} samples); "
        f"the other inputs are those of {source_name}.",
        "",
    ]
    for name, value, se in zip(result.free, result.values, result.standard_errors):
        section = FIELD_SECTION[name]
        number = f"{value:.9g}"
        comment = f"# fitted, standard error {se:.3g} {_unit(name)}"
        current = None
        found = None
        last_in_section = None
        for k, line in enumerate(lines):
            m = _SECTION.match(line)
            if m:
                current = m.group(1).strip()
                if current == section:
                    last_in_section = k
                continue
            if current == section:
                if line.strip():
                    last_in_section = k
                if re.match(rf"^\s*{name}\s*=", line):
                    found = k
        if found is not None:
            m = re.match(rf'^(\s*{name}\s*=\s*)("[^"]*"|\'[^\']*\'|[^#\s]+)\s*(#.*)?$', lines[found])
            if m is None:
                raise FitError(name, lines[found].strip(), f"cannot rewrite this line of {source_name}")
            was = m.group(2)
            lines[found] = f"{m.group(1)}{number}  {comment} (was {was})"
        elif last_in_section is not None:
            lines.insert(last_in_section + 1, f"{name} = {number}  {comment}")
        else:
            lines += ["", f"[{section}]", f"{name} = {number}  {comment}"]
    for k, line in enumerate(lines):
        if _SECTION.match(line):
            break
        m = re.match(r'^(\s*name\s*=\s*)"([^"\\]*)"(.*)$', line)
        if m and not m.group(2).endswith(", calibrated"):
            lines[k] = f'{m.group(1)}"{m.group(2)}, calibrated"{m.group(3)}'
    text = "\n".join(header + lines) + "\n"
    # The file must read back to the fitted values.
    loaded = parse_vehicle(tomllib.loads(text), source="calibrated vehicle")
    for name, value in zip(result.free, result.values):
        got = getattr(loaded.vehicle, name)
        if not math.isclose(got, value, rel_tol=1e-8, abs_tol=1e-12):  # pragma: no cover
            raise FitError(name, got, f"the calibrated file does not read back to {value:.9g}")
    return text


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def write_calibrated_vehicle(result: FitResult, path, vehicle_path=None, *, force: bool = False) -> None:
    """Write the calibrated vehicle file to ``path``: the vehicle file
    ``vehicle_path`` (None: the packaged reference) with the fitted values.
    Never over an existing file unless ``force``; written whole or not at all."""
    from importlib import resources  # noqa: PLC0415

    path = Path(path)
    if path.is_dir():
        raise FitError("out", str(path), "is a directory; give a file name")
    if path.exists() and not force:
        raise FitError("out", str(path), "file exists; use --force (force=True) to overwrite it")
    if vehicle_path is None:
        source_text = resources.files("cvtsim").joinpath("data", "reference.toml").read_text("utf-8")
        source_name = "the reference vehicle"
    else:
        source_text = Path(vehicle_path).read_text(encoding="utf-8")
        source_name = str(vehicle_path)
    write_whole(path, calibrated_vehicle_text(result, source_text, source_name))


__all__ = ["compare_log", "fit", "default_bounds", "estimate_noise", "write_calibrated_vehicle",
           "calibrated_vehicle_text", "LogComparison", "LogOverlay", "FitResult", "FitError",
           "SimTrace", "simulate_trace", "FIT_CHANNELS"]
