"""The pulls in a log, found as a person reading it would find them.

A team's log holds more than one run: the car idles for tens of seconds,
rolls a little and stands again, makes a pull, coasts, stops, makes another.
The rule, in words:

- **Motion.** The moving channel (the wheel speed, else the speed) is split
  into stretches of motion: each starts at its last sample at rest (a wheel
  sensor reading 0, a speed at most :data:`REST_SPEED`) before it first
  reaches :data:`START_SPEED`, and ends at its next sample at rest (or the
  end of the log).
- **A pull** is full throttle from (near) rest: the speed rises from
  :data:`START_SPEED` to :data:`PULL_SPEED` (twice a walking pace) within
  :data:`PULL_RISE` (the acceleration holds for more than a moment). A
  stretch that stays below :data:`PULL_SPEED`, or creeps up to it more
  slowly, is a *roll*, not a pull.
- **The lift.** A pull ends where the driver lifts: where the engine speed
  falls :func:`lift_drop` below its highest over the :data:`LIFT_WINDOW`
  before (toward idle, quickly: the engine loses its throttle under load;
  at the last sample before the fall still at its level). A slow fall is
  no lift: a CVT whose shift curve droops as it upshifts (a Gaged GX9 with
  a 28 deg helix falls 400 rpm over 3 s of full throttle) keeps the engine
  below its highest while the car still accelerates; without such a
  fall before it, where the speed falls :data:`END_DROP` below its highest
  (at its top before the fall: the driver braked); or where the moving
  channel's samples stop
  :data:`STOPPED` before the log does (every channel dropping at once). A
  pull that runs into the end of the log with neither is *cut by the end
  of the log*: it is still a run, but not a complete pull.
- **The idle** before a pull is the mean engine speed over the car's rest
  before it (at most :data:`IDLE_SPAN`, the last :data:`IDLE_GUARD` left
  out, and samples beyond three scatters of the median); the log's idle
  that of its run.
- **The coast** after a lift: from :data:`COAST_SETTLE` after it, while the
  engine stays within :data:`COAST_IDLE_MARGIN` of idle (the clutch out),
  the speed stays above :data:`COAST_MIN_SPEED` and falls no faster than
  :data:`COAST_MAX_DECELERATION` (no braking); kept when it lasts
  :data:`COAST_MIN_TIME` or more.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.io.logclean import threshold_speed

#: The speed [m/s] a stretch of motion first reaches (its start is its last
#: sample at rest before it), and the most a GPS speed reads at rest.
START_SPEED = 0.5
REST_SPEED = 0.15
#: A pull reaches this speed [m/s] (twice a walking pace) ...
PULL_SPEED = 3.0
#: ... within this long of first reaching START_SPEED [s].
PULL_RISE = 3.0
#: The pull ends at the top of the speed before it falls this far below its
#: highest (a GPS scatters by 0.1 m/s) [m/s].
END_DROP = 1.5
#: The moving channel's samples stopping this long before the log does end
#: the pull at its last sample [s].
STOPPED = 1.0
#: The engine's fall that says the driver lifted: at least this [rpm] ...
LIFT_DROP = 400.0
#: ... or this fraction of its rise above idle, whichever is larger.
LIFT_FRACTION = 0.3
#: ... held for this many samples (a single low sample is a tachometer's glitch) ...
LIFT_SAMPLES = 3
#: ... below its highest over this long before [s]: a lift drops the engine
#: 400 rpm in a few tenths of a second; a drooping shift curve, over seconds.
LIFT_WINDOW = 1.0
#: The idle before a pull: the engine's mean over at most this long at rest [s] ...
IDLE_SPAN = 10.0
#: ... leaving out the last this long before the start (the driver on the throttle) [s].
IDLE_GUARD = 0.3
#: The coast starts this long after the lift (the engine falling to idle, the clutch out) [s] ...
COAST_SETTLE = 0.5
#: ... lasts while the engine stays within this of idle [rpm], ...
COAST_IDLE_MARGIN = 400.0
#: ... the speed above this [m/s], ...
COAST_MIN_SPEED = 2.0
#: ... falling no faster than this (over the COAST_SMOOTH before; the coast
#: ends that long before the first sample that falls faster) [m/s^2], ...
COAST_MAX_DECELERATION = 1.5
COAST_SMOOTH = 0.5
#: ... and is kept when it lasts this long [s].
COAST_MIN_TIME = 2.0


@dataclass(frozen=True)
class Pull:
    """One pull (or a roll) of a log: its start and end [s, the log's
    clock], whether the driver lifted before the log ends (``complete``),
    its top speed [m/s, from the moving channel on the nominal tyre], the
    distance covered [m], the idle before it [rpm, None without an engine
    speed], the engine's top [rpm, its 95th percentile in the pull], and its
    coast ``(start, end)`` [s] or None."""

    start: float
    end: float
    complete: bool
    top_speed: float
    distance: float
    idle_speed: float | None = None
    engine_top: float | None = None
    coast: tuple | None = None
    ended_by: str = "end of log"  #: "engine", "speed", "samples stop" or "end of log"

    @property
    def duration(self) -> float:
        return self.end - self.start

    def summary(self) -> dict:
        return {"start": self.start, "end": self.end, "duration": self.duration,
                "complete": self.complete, "ended_by": self.ended_by,
                "top_speed": self.top_speed, "distance": self.distance,
                "idle_speed_rpm": self.idle_speed, "engine_top_rpm": self.engine_top,
                "coast": None if self.coast is None else list(self.coast)}


@dataclass(frozen=True)
class Motion:
    """What the log's moving channel did: its ``pulls`` and its ``rolls``
    (stretches of motion that are no pull, as ``(start, end, top speed)``)."""

    pulls: tuple
    rolls: tuple
    channel: str


def find_motion(times: dict, data: dict, t_last: float) -> Motion | None:
    """The pulls and rolls in the cleaned channels (None without a wheel
    speed or a speed to find them in)."""
    channel = next((c for c in ("wheel_speed_rpm", "speed") if c in data), None)
    if channel is None:
        return None
    t, raw = times[channel], data[channel]
    v = threshold_speed(channel, raw)
    at_rest = raw <= 0 if channel == "wheel_speed_rpm" else v <= REST_SPEED
    engine = (times["engine_speed_rpm"], data["engine_speed_rpm"]) if "engine_speed_rpm" in data \
        else None
    speed = (times["speed"], data["speed"]) if "speed" in data else (t, v)
    pulls, rolls = [], []
    k = 0
    while k < len(v):
        ahead = np.flatnonzero(v[k:] >= START_SPEED)
        if len(ahead) == 0:
            break
        first = k + int(ahead[0])
        later_rest = np.flatnonzero(at_rest[first:])
        stop = first + int(later_rest[0]) if len(later_rest) else len(v) - 1
        rest = np.flatnonzero(at_rest[:first + 1])
        if len(rest) == 0:  # moving from the log's start: no pull from rest
            k = stop + 1
            continue
        begin = int(rest[-1])
        top = float(np.max(v[first:stop + 1]))
        reach = np.flatnonzero(v[first:stop + 1] >= PULL_SPEED)
        if len(reach) and t[first + int(reach[0])] - t[first] <= PULL_RISE:
            pulls.append(_pull(t, v, begin, stop, t_last, engine, speed))
        else:
            rolls.append((float(t[begin]), float(t[stop]), top))
        k = stop + 1
    return Motion(tuple(pulls), tuple(rolls), channel)


def lift_drop(highest: np.ndarray, idle: float | None) -> np.ndarray:
    """How far [rpm] the engine must fall below its highest for a lift:
    :data:`LIFT_DROP`, or :data:`LIFT_FRACTION` of its rise above idle."""
    rise = highest - (idle if idle is not None else highest)
    return np.maximum(LIFT_DROP, LIFT_FRACTION * rise)


def _pull(t, v, begin, stop, t_last, engine, speed) -> Pull:
    start = float(t[begin])
    idle = _idle_before(engine, start, t[:begin + 1], v[:begin + 1])
    lift = _engine_lift(engine, start, float(t[stop]), idle)
    top, dropped = speed_top(t[begin:stop + 1], v[begin:stop + 1])
    if lift is not None and lift <= dropped:
        end, ended_by = lift, "engine"
    elif top is not None:
        end, ended_by = top, "speed"
    elif t[stop] < t_last - STOPPED:
        end, ended_by = float(t[stop]), "samples stop"
    else:
        end, ended_by = float(t_last), "end of log"
    inside = (t >= start) & (t <= end)
    top_speed = float(np.max(v[inside])) if inside.any() else 0.0
    ts, vs = speed
    keep = (ts >= start) & (ts <= end)
    if not keep.any() or ts[keep][0] > start + 1.0 or ts[keep][-1] < end - 1.0:
        ts, vs = t, v  # a speed without samples over the pull: the moving channel's
        keep = (ts >= start) & (ts <= end)
    distance = float(np.sum(0.5 * (vs[keep][1:] + vs[keep][:-1]) * np.diff(ts[keep]))) \
        if keep.sum() > 1 else 0.0
    engine_top = None
    if engine is not None:
        te, n = engine
        keep = (te >= start) & (te <= end)
        engine_top = float(np.percentile(n[keep], 95)) if keep.any() else None
    coast = None
    if ended_by != "end of log" and idle is not None:
        coast = _coast(engine, (t, v), end, float(t[stop]), idle)
    return Pull(start=start, end=float(end), complete=ended_by != "end of log",
                top_speed=top_speed, distance=distance, idle_speed=idle, engine_top=engine_top,
                coast=coast, ended_by=ended_by)


def _idle_before(engine, start, t_rest, v_rest) -> float | None:
    """The engine's mean over the car's rest before ``start`` (outliers
    beyond three scatters left out)."""
    if engine is None:
        return None
    te, n = engine
    keep = (te >= start - IDLE_SPAN) & (te <= start - IDLE_GUARD)
    if len(t_rest) and keep.any():
        # only where the car stands: the last stretch of motion ends before
        moving = t_rest[v_rest >= START_SPEED]
        if len(moving):
            keep &= te > moving[-1]
    if keep.sum() < 3:
        keep = (te >= start - IDLE_SPAN) & (te <= start)
        if not keep.any():
            return None
    values = n[keep]
    centre = float(np.median(values))
    scatter = max(1.4826 * float(np.median(np.abs(values - centre))), float(np.std(values)), 1.0)
    values = values[np.abs(values - centre) <= 3 * scatter + 1e-9]
    return float(np.mean(values))


def _engine_lift(engine, start, stop, idle) -> float | None:
    """Where the engine falls toward idle (the driver lifting), or None."""
    if engine is None:
        return None
    te, n = engine
    inside = (te >= start) & (te <= stop)
    te, n = te[inside], n[inside]
    if len(n) < LIFT_SAMPLES + 1:
        return None
    highest = running_max(te, n, LIFT_WINDOW)
    fell = n < highest - lift_drop(highest, idle)
    held = fell.copy()
    for k in range(1, LIFT_SAMPLES):
        held[:-k] &= fell[k:]
    held[len(held) - LIFT_SAMPLES + 1:] = False
    hits = np.flatnonzero(held)
    if len(hits) == 0:
        return None
    k = int(hits[0])
    level = float(np.median(n[max(k - 10, 0):k])) if k else float(n[0])
    before = np.flatnonzero(n[:k] >= level - 0.25 * float(lift_drop(highest[k], idle)))
    return float(te[before[-1]]) if len(before) else float(te[max(k - 1, 0)])


def running_max(t: np.ndarray, x: np.ndarray, window: float) -> np.ndarray:
    """The highest of ``x`` over the ``window`` [s] up to each sample (times
    ``t`` increasing): a sparse table of maxima over 2^k samples, two
    overlapping blocks a query, O(n log n)."""
    n = len(x)
    if n == 0:
        return x.copy()
    start = np.searchsorted(t, t - window, side="left")
    length = np.arange(n) - start + 1
    table = [np.asarray(x, dtype=float)]
    while (1 << len(table)) <= int(length.max()):
        half = 1 << (len(table) - 1)
        prev = table[-1]
        table.append(np.maximum(prev[:-half], prev[half:]) if len(prev) > half else prev[:0])
    level = np.floor(np.log2(length)).astype(int)
    out = np.empty(n)
    for k in np.unique(level):
        rows = np.flatnonzero(level == k)
        block = table[k]
        out[rows] = np.maximum(block[start[rows]], block[rows - (1 << k) + 1])
    return out


def speed_top(t, v) -> tuple:
    """``(the top of the speed, when it has fallen)`` before it falls
    :data:`END_DROP` below its highest (the driver lifted or braked), or
    ``(None, infinity)``. The fall is judged on the median of each three
    samples: a single high sample (a wheel sensor's count caught on a tooth
    edge reads 10 % high) is no top to fall from."""
    if len(v) < 2:
        return None, np.inf
    smooth = median_of_three(v)
    highest = np.maximum.accumulate(smooth)
    dropped = np.flatnonzero(smooth < highest - END_DROP)
    if len(dropped) == 0:
        return None, np.inf
    return float(t[int(np.argmax(v[:dropped[0]]))]), float(t[dropped[0]])


def median_of_three(v: np.ndarray) -> np.ndarray:
    """Each sample's median with its two neighbours (the ends as they are)."""
    out = np.array(v, dtype=float)
    if len(v) >= 3:
        out[1:-1] = np.median(np.stack([v[:-2], v[1:-1], v[2:]]), axis=0)
    return out


def _coast(engine, speed, lift, stop, idle) -> tuple | None:
    """The coast after the lift: ``(start, end)`` [s] or None."""
    te, n = engine
    ts, vs = speed
    begin = lift + COAST_SETTLE
    keep = (ts >= begin) & (ts <= stop)
    if keep.sum() < 3:
        return None
    t, v = ts[keep], vs[keep]
    ok = v >= COAST_MIN_SPEED
    near_idle = np.interp(t, te, n) <= idle + COAST_IDLE_MARGIN
    ok &= near_idle
    # the deceleration over the COAST_SMOOTH before: braking ends the coast
    behind = np.interp(t - COAST_SMOOTH, t, v)
    decel = (behind - v) / COAST_SMOOTH
    braking = (decel > COAST_MAX_DECELERATION) & (t - COAST_SMOOTH >= t[0])
    if not ok[0]:
        return None
    bad = np.flatnonzero(~ok)
    end = float(t[bad[0] - 1]) if len(bad) else float(t[-1])
    brake = np.flatnonzero(braking)
    if len(brake):
        end = min(end, float(t[brake[0]]) - COAST_SMOOTH)
    if end - t[0] < COAST_MIN_TIME:
        return None
    return float(t[0]), end
