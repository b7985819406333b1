"""Finding the run in a logged file: which pull, where it starts and where
the driver lifts.

The pulls are found by :mod:`cvtsim.io.pulls` (its docstring states the
rule); the run is the first complete pull (the driver lifted before the log
ends), else the first pull, or the ``run``-th (1 for the first), or where
the caller says (``window=(start, end)`` in the log's own time, s; either
may be ``None``: a window's end alone ends the pull that starts before it).
A log with only a distance starts where it first passes
:data:`START_DISTANCE`. A log with no motion, and one already moving at
its start, are refused in one line naming the problem; one whose car only
rolls is warned of in one line, and its run is its first stretch of motion
(to the top of its speed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.constants import LOG_CHANNEL_UNITS
from cvtsim.errors import LogError
from cvtsim.io.logclean import threshold_speed
from cvtsim.io.pulls import PULL_RISE, PULL_SPEED, REST_SPEED, START_SPEED, STOPPED, find_motion, speed_top

#: ... or where the distance first passes this [m], back to its last sample
#: within a fifth of it of where it stood at the log's start.
START_DISTANCE = 0.5


@dataclass(frozen=True)
class FoundRun:
    """The run found: its ``start`` and ``end`` [s, the log's clock], the
    channel the start was found in (or "window"), the log's ``pulls`` and
    ``rolls`` (:class:`cvtsim.io.pulls.Motion`'s) and which pull the run is
    (``pull``, 0 for the first; None for a window's start)."""

    start: float
    end: float
    found_in: str
    pulls: tuple = ()
    rolls: tuple = ()
    pull: int | None = None
    warning: str | None = None  #: one line: the log has no pull


def find_run(source, times, data, window, t_first, t_last, run=None) -> FoundRun:
    """The run in the cleaned channels, from the caller's ``window`` and
    ``run`` (the pull's number, 1 for the first; None: the first complete)."""
    start, end = (None, None) if window is None else window
    if start is not None and end is not None and not end > start:
        raise LogError(source, "window", f"{start}:{end}", "the end must come after the start")
    end_given = end is not None
    if end is None:
        end = t_last
    elif not t_first < end <= t_last + 1e-9:
        raise LogError(source, "window", end,
                       f"the end must lie within the log, {t_first:g} to {t_last:g} s")
    motion = find_motion(times, data, t_last)
    pulls, rolls = (motion.pulls, motion.rolls) if motion is not None else ((), ())
    if start is not None:
        if not t_first <= start < t_last:
            raise LogError(source, "window", start,
                           f"the start must lie within the log, {t_first:g} to {t_last:g} s")
        if not end_given:
            end = _end_from(times, data, start, end)
        return FoundRun(float(start), float(end), "window", pulls, rolls)
    found_in = next((c for c in ("wheel_speed_rpm", "speed", "distance") if c in data), None)
    if found_in is None:
        raise LogError(source, None, None,
                       "has no wheel_speed_rpm, speed or distance to find the run's start in; "
                       "give the run's window (--window START:END)")
    if found_in == "distance":
        start = _start_from_distance(source, times[found_in], data[found_in], end)
        if not end_given:
            end = _end_from(times, data, start, end)
        return FoundRun(float(start), float(end), found_in)
    candidates = [k for k, p in enumerate(pulls) if p.start < end]
    if not candidates:
        warning = _no_pull(source, found_in, times[found_in], data[found_in], rolls, end)
        start = next(r[0] for r in rolls if r[0] < end)
        if not end_given:
            end = _end_from(times, data, start, end)
        return FoundRun(float(start), float(end), found_in, pulls, rolls, warning=warning)
    if run is not None:
        if not 1 <= run <= len(pulls) or run - 1 not in candidates:
            raise LogError(source, "run", run, f"the log has {_count(len(candidates), 'pull')}"
                           " (cvtsim log LOG lists them)")
        k = run - 1
    else:
        k = next((j for j in candidates if pulls[j].complete), candidates[0])
    pull = pulls[k]
    return FoundRun(pull.start, float(end) if end_given else pull.end, found_in, pulls, rolls, k)


def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _no_pull(source, channel, t, v, rolls, end) -> str:
    """A log with no pull: refused (no motion, moving at its start), or the
    warning that the car only rolls."""
    speed = threshold_speed(channel, v)
    moving = (speed >= START_SPEED) & (t <= end)
    unit = LOG_CHANNEL_UNITS[channel]
    if not moving.any():
        top = float(np.max(v)) if len(v) else 0.0
        raise LogError(source, channel, f"at most {top:.4g} {unit}",
                       "no run in the log: it never leaves zero (give a --window)")
    first = int(np.argmax(moving))
    at_rest = v <= 0 if channel == "wheel_speed_rpm" else speed <= REST_SPEED
    if not at_rest[:first + 1].any():
        raise LogError(source, channel, f"{v[0]:.4g} {unit} at {t[0]:g} s",
                       "no run in the log: the car is already moving when it starts "
                       "(give the run's start with --window START:END)")
    top = max(r[2] for r in rolls)
    return (f"{source}: no pull in the log, only rolls: no stretch of motion reaches "
            f"{PULL_SPEED:g} m/s within {PULL_RISE:g} s of moving off ({_count(len(rolls), 'roll')}, "
            f"at most {top:.2f} m/s); the run is its first motion (give the run's --window "
            "START:END)")


def _end_from(times, data, start, end) -> float:
    """The end of a run whose start was given (or found in a distance): the
    top of the speed (else the wheel speed) before it first falls
    :data:`~cvtsim.io.pulls.END_DROP` below its highest so far, else where
    its samples stop :data:`~cvtsim.io.pulls.STOPPED` before ``end``, else ``end``."""
    channel = next((c for c in ("speed", "wheel_speed_rpm") if c in data), None)
    if channel is None:
        return end
    t, v = times[channel], threshold_speed(channel, data[channel])
    inside = (t >= start) & (t <= end)
    t, v = t[inside], v[inside]
    if len(v) < 2:
        return end
    top, _ = speed_top(t, v)
    if top is None:
        return float(t[-1]) if t[-1] < end - STOPPED else end
    return top


def _start_from_distance(source, t, v, end) -> float:
    """Where the distance leaves its level at the log's start for good (its
    last sample within a fifth of :data:`START_DISTANCE` of it before it
    first passes :data:`START_DISTANCE`)."""
    at_start = float(np.median(v[:5]))  # a noisy distance: its level at the log's start
    moving = ((v - at_start) >= START_DISTANCE) & (t <= end)
    if not moving.any():
        top = float(np.max(v)) if len(v) else 0.0
        raise LogError(source, "distance", f"at most {top:.4g} {LOG_CHANNEL_UNITS['distance']}",
                       "no run in the log: it never leaves zero (give a --window)")
    first = int(np.argmax(moving))
    rest = np.flatnonzero(np.abs(v[:first + 1] - at_start) <= 0.2 * START_DISTANCE)
    if len(rest) == 0:
        raise LogError(source, "distance", f"{v[0]:.4g} {LOG_CHANNEL_UNITS['distance']} at {t[0]:g} s",
                       "no run in the log: the car is already moving when it starts "
                       "(give the run's start with --window START:END)")
    return float(t[rest[-1]])
