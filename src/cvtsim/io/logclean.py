"""Cleaning a logged channel: the samples a logger wrote that are no
measurement of the car, and the step of a quantised channel.

Cleaning: values that are not numbers, sentinels a logger writes for "no
value" (2147483647 and the other integer extremes), values no car can
have (negative speeds, more than 100 m/s, 30,000 rpm, 10 g), drop-outs (a
short stretch of zeros in a channel that reads well above zero on both
sides) and a GPS speed that reads zero while it has no fix (zeros next to
a jump no car can make: all of them, as nothing tells the car at rest from
the GPS without a fix; the start is then found from the wheels) are
removed, each channel keeping its own sample times. The step of a quantised
channel (a tachometer counting 60 rpm steps) is found and kept with it: it
sets the channel's noise floor in a fit.
"""

from __future__ import annotations

import numpy as np

from cvtsim.constants import STANDARD_GRAVITY, road_speed_from_wheel_rpm

#: Values loggers write for "no sample": the extremes of 16- and 32-bit integers.
SENTINELS = (2**31 - 1, -(2**31), 2**32 - 1, 2**16 - 1, 2**15 - 1, -(2**15))

#: Values no car can have, per channel (in the channel's unit): outside, a
#: sample is removed. 100 m/s, 30,000 rpm, 10 g (98.1 m/s^2).
PLAUSIBLE = {
    "speed": (0.0, 100.0),
    "distance": (-1e6, 1e6),
    "wheel_speed_rpm": (0.0, 30000.0),
    "engine_speed_rpm": (0.0, 30000.0),
    "acceleration": (-98.1, 98.1),
}

#: The largest longitudinal acceleration a logged speed may show between two
#: samples (2 g, about twice what the grip of any Baja tyre allows): a jump
#: to or from zero beyond it is a GPS without a fix or a sensor drop-out.
MAX_PLAUSIBLE_ACCELERATION = 2 * STANDARD_GRAVITY  # m/s^2

#: ... beyond this margin, for a speed's noise (five times a GPS's 0.1 m/s) [m/s].
JUMP_MARGIN = 0.5

#: A stretch of zeros at most this long, with the channel well above zero on
#: both sides, is a drop-out [s].
MAX_DROPOUT = 0.5

#: ... and the channel reads above this speed on both sides [m/s] (zeros
#: amid a GPS's scatter at rest are the car at rest).
DROPOUT_SPEED = 1.0

#: A nominal rolling radius [m] that turns a logged wheel speed into a road
#: speed where only its order of magnitude matters: the thresholds that tell
#: drop-outs, and the run's start and end (the fitted tyre radius is not
#: known when the log is read).
THRESHOLD_TYRE_RADIUS = 0.3


def threshold_speed(channel: str, values: np.ndarray) -> np.ndarray:
    """A speed channel's values, or a wheel speed's as a road speed on
    :data:`THRESHOLD_TYRE_RADIUS` [m/s]: for thresholds only."""
    if channel == "wheel_speed_rpm":
        return road_speed_from_wheel_rpm(values, THRESHOLD_TYRE_RADIUS)
    return values


def clean_channel(channel: str, times: np.ndarray, values: np.ndarray, time_ok: np.ndarray):
    """The channel's valid samples: ``(times, values, how many were removed)``."""
    present = np.isfinite(values) & time_ok
    n_present = int(np.sum(present))
    t, v = times[present], values[present]
    # Sentinels are written in the logger's own unit; compare before and after
    # conversion alike by their size: no channel's unit makes one plausible.
    ok = np.ones(len(v), dtype=bool)
    lo, hi = PLAUSIBLE[channel]
    ok &= (v >= lo) & (v <= hi)
    for sentinel in SENTINELS:
        ok &= ~np.isclose(v, sentinel, rtol=1e-9, atol=0.0)
    t, v = t[ok], v[ok]
    if channel in ("speed", "wheel_speed_rpm"):
        keep = _drop_false_zeros(t, v, channel)
        t, v = t[keep], v[keep]
    return t, v, n_present - len(v)


def _drop_false_zeros(t: np.ndarray, v: np.ndarray, channel: str) -> np.ndarray:
    """Keep-mask without the zeros that are not the car at rest: a short
    stretch of zeros with motion on both sides (a drop-out), and zeros next
    to a jump no car can make (a GPS without a fix)."""
    keep = np.ones(len(v), dtype=bool)
    zero = v == 0
    if not zero.any() or zero.all():
        return keep
    speed = threshold_speed(channel, v)  # m/s, for the jump test
    edges = np.flatnonzero(np.diff(np.r_[0, zero.astype(int), 0]))
    for first, last in zip(edges[::2], edges[1::2] - 1):
        before = first - 1
        after = last + 1
        jump_out = after < len(v) and speed[after] > \
            MAX_PLAUSIBLE_ACCELERATION * (t[after] - t[last]) + JUMP_MARGIN
        jump_in = before >= 0 and speed[before] > \
            MAX_PLAUSIBLE_ACCELERATION * (t[first] - t[before]) + JUMP_MARGIN
        short = before >= 0 and after < len(v) and t[after] - t[before] <= MAX_DROPOUT \
            and min(speed[before], speed[after]) > DROPOUT_SPEED
        if jump_out or jump_in or short:
            keep[first:last + 1] = False
    return keep


def find_quantum(v: np.ndarray) -> float:
    """The step of a quantised channel (0 when it is not): the smallest
    difference between its distinct values, if (nearly) every value is a
    whole multiple of it."""
    distinct = np.unique(v)
    if len(distinct) < 3:
        return 0.0
    step = float(np.min(np.diff(distinct)))
    if step <= 0:
        return 0.0
    multiples = (distinct - distinct[0]) / step
    if np.all(np.abs(multiples - np.round(multiples)) < 1e-6) and \
            len(distinct) < 0.9 * len(v):
        return step
    return 0.0
