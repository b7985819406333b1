"""The simulated run, as functions of time: the public
:func:`cvtsim.simulate.simulate` of the vehicle (exact solver), long enough
to cover each log's run; its time series is interpolated to the log's sample
times (speed and distance by cubic Hermite interpolation with their
derivatives, the acceleration and speed, from the series itself; the engine
speed linearly in vehicle speed, which is exact in the fixed-ratio and
shifting phases; the acceleration as the mean over
:data:`ACCELERATION_WINDOW`, which is continuous in the inputs where the
model's acceleration jumps at a phase change). Before the simulated run's
start the car is at rest with the engine at idle; after the series ends (the
governed top speed) it holds its speed.
"""

from __future__ import annotations

import numpy as np

from cvtsim.constants import wheel_rpm_from_road_speed
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.simulate import simulate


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
            return wheel_rpm_from_road_speed(values["wheel_speed"], r)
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


#: The longest simulated run [s]: :class:`RunSettings`' default ``max_time``
#: (the model's run ends sooner, at its top speed). A log's run that lasts
#: longer (a logger left running) is compared past it with the car holding
#: its speed (:meth:`SimTrace.evaluate`): the run is sized to the pull, not
#: to the log.
MAX_TRACE_TIME = RunSettings().max_time


def simulate_trace(vehicle: Vehicle, duration: float) -> SimTrace:
    """The vehicle's run for at least ``duration`` seconds (at most
    :data:`MAX_TRACE_TIME`), as a :class:`SimTrace`."""
    max_time = min(max(duration, 0.05) + _TRACE_MARGIN, MAX_TRACE_TIME)
    settings = RunSettings(distance=_OPEN_DISTANCE, max_time=max_time)
    return SimTrace(simulate(vehicle, settings=settings), settings.max_time)
