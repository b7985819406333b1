"""Which of a log's channels to trust: a GPS speed only while the GPS has a
fix; an accelerometer read the right way round.

Where the log has the GPS's status (its fix or quality, its satellites:
:data:`STATUS_ALIASES`), a speed sample is kept only while the status says
the GPS has a fix (a quality above 0; at least :data:`MIN_SATELLITES`
satellites), the status holding from its sample to the next. Without a
status, a speed that stays at one value (zero, or frozen) for
:data:`FROZEN_TIME` or more while the wheels turn (faster than
:data:`WHEELS_TURN` on the nominal tyre) is a GPS without a fix: those
samples are dropped. Either way the reader keeps a one-line note of what
it dropped, and a speed with no sample left is not used.
"""

from __future__ import annotations

import numpy as np

from cvtsim.io.logclean import SENTINELS, threshold_speed

#: The GPS status channels, and the column names (lower case, punctuation as
#: underscores) taken to be each.
STATUS_ALIASES = {
    "gps_quality": ("gpsqual", "gps_qual", "gps_quality", "quality", "fix", "gps_fix",
                    "fix_type", "fixtype", "gpsfix", "fix_quality"),
    "gps_satellites": ("gpssats", "gps_sats", "sats", "satellites", "num_sats", "numsats",
                       "gps_satellites", "satellites_used"),
}
STATUS_CHANNELS = tuple(STATUS_ALIASES)

#: A GPS has a fix with at least this many satellites.
MIN_SATELLITES = 4
#: A speed at one value this long or more while the wheels turn is no
#: measurement [s] ...
FROZEN_TIME = 1.0
#: ... when the wheels turn faster than this [m/s, on the nominal tyre].
WHEELS_TURN = 2.0
#: The accelerometer is checked against the speed's rate over this span [s] ...
ACCEL_RATE_SPAN = 0.5
#: ... where the rate is at least this [m/s^2], over at least this many samples ...
ACCEL_CHECK_RATE = 1.0
ACCEL_CHECK_SAMPLES = 25
#: ... and read reversed where the two correlate below this (a lateral axis
#: correlates near 0; a backward one near -1).
ACCEL_REVERSED = -0.5


def clean_status(times: np.ndarray, values: np.ndarray, time_ok: np.ndarray):
    """A status channel's samples (``times``, ``values``): numbers only, no sentinel."""
    ok = np.isfinite(values) & time_ok
    for sentinel in SENTINELS:
        ok &= ~np.isclose(values, sentinel, rtol=1e-9, atol=0.0)
    return times[ok], values[ok]


def trust_speed(times: dict, data: dict, status: dict, labels: dict,
                raw_times: np.ndarray | None = None) -> tuple[list, int]:
    """Drop the speed samples taken without a fix, in place (``times`` and
    ``data``; the speed left out if none is left). ``status`` maps a status
    channel to ``(times, values)``, ``labels`` a channel to its column;
    ``raw_times`` are the speed's sample times before cleaning (which may
    have taken out a GPS's zeros before its fix already: they are counted
    in the note). Returns ``(notes, how many samples were dropped)``."""
    if "speed" not in data:
        return [], 0
    t, v = times["speed"], data["speed"]
    counted = len(v)
    if status:
        keep, why = _with_fix(t, status, labels)
        if raw_times is not None:
            counted = len(raw_times)
            without = int(np.sum(~_with_fix(raw_times, status, labels)[0]))
    elif "wheel_speed_rpm" in data:
        keep, why = _not_frozen(t, v, times["wheel_speed_rpm"], data["wheel_speed_rpm"])
    else:
        return [], 0
    dropped = int(np.sum(~keep))
    if not (status and raw_times is not None):
        without = dropped
    if without == 0:
        return [], 0
    if not keep.any():
        del times["speed"], data["speed"]
        return [f"speed: {why}, not used"], dropped
    times["speed"], data["speed"] = t[keep], v[keep]
    return [f"speed: {without} of {counted} samples dropped ({why}); used from "
            f"{t[keep][0]:g} s"], dropped


def _with_fix(t, status, labels):
    """Keep-mask of the speed samples with a fix, and what says there is none."""
    keep = np.ones(len(t), dtype=bool)
    said = []
    for channel in STATUS_CHANNELS:
        if channel not in status:
            continue
        ts, vs = status[channel]
        if len(ts) == 0:
            continue
        at = vs[np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 1)]
        fix = at > 0 if channel == "gps_quality" else at >= MIN_SATELLITES
        bad = vs[(vs <= 0) if channel == "gps_quality" else (vs < MIN_SATELLITES)]
        if len(bad):
            said.append(f"{labels.get(channel, channel)} {float(np.min(bad)):g}")
        keep &= fix
    return keep, "GPS without a fix (" + ", ".join(said) + ")"


def _not_frozen(t, v, tw, rpm):
    """Keep-mask of the speed samples that are not frozen while the wheels turn."""
    keep = np.ones(len(t), dtype=bool)
    if len(v) < 2 or len(tw) < 2:
        return keep, ""
    wheels = threshold_speed("wheel_speed_rpm", rpm)
    change = np.flatnonzero(np.diff(v) != 0) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, len(v)] - 1
    values = set()
    for first, last in zip(starts, ends):
        if t[last] - t[first] < FROZEN_TIME and not (first == 0 and last == len(v) - 1):
            continue
        inside = (tw >= t[first]) & (tw <= t[last])
        if inside.any() and np.max(wheels[inside]) > WHEELS_TURN:
            keep[first:last + 1] = False
            values.add(float(v[first]))
    shown = ", ".join(f"{x:.3g}" for x in sorted(values))
    return keep, f"reads {shown} m/s while the wheels turn: a GPS without a fix?"


def trust_acceleration(times: dict, data: dict, labels: dict) -> list:
    """Reverse the acceleration's sign, in place, where it reads against the
    rate of the speed (the wheel speed on the nominal tyre, else the speed):
    an accelerometer facing backwards. Returns the note saying so, or []."""
    moving = next((c for c in ("wheel_speed_rpm", "speed") if c in data), None)
    if "acceleration" not in data or moving is None or len(data[moving]) < 3:
        return []
    t, v = times[moving], threshold_speed(moving, data[moving])
    half = ACCEL_RATE_SPAN / 2
    rate = (np.interp(t + half, t, v) - np.interp(t - half, t, v)) / ACCEL_RATE_SPAN
    check = np.abs(rate) >= ACCEL_CHECK_RATE
    if int(np.sum(check)) < ACCEL_CHECK_SAMPLES:
        return []
    # the speed's change over the span against the acceleration's integral
    # over the same span: like with like, however sharp the launch
    ta, xa = times["acceleration"], data["acceleration"]
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (xa[1:] + xa[:-1]) * np.diff(ta))])
    tc = t[check]
    a = (np.interp(tc + half, ta, integral) - np.interp(tc - half, ta, integral)) \
        / ACCEL_RATE_SPAN
    if np.std(a) == 0 or np.std(rate[check]) == 0:
        return []
    r = float(np.corrcoef(a, rate[check])[0, 1])
    if not r < ACCEL_REVERSED:
        return []
    data["acceleration"] = -data["acceleration"]
    return [f"acceleration: {labels.get('acceleration', 'acceleration')} reads against the "
            f"speed's rate (correlation {r:.2f} over {int(np.sum(check))} samples): the "
            "logger faces backwards; its sign reversed"]
