"""Finding the run in a logged file: where the car starts and where the
driver lifts.

The run starts where the wheel speed (else the speed, else the distance)
leaves zero, and ends at its top speed before the driver lifts (the speed
falls :data:`END_DROP` below its highest, or its samples stop
:data:`STOPPED` before the log does), or where the caller says
(``window=(start, end)`` in the log's own time, s; either may be ``None``).
"""

from __future__ import annotations

import numpy as np

from cvtsim.constants import LOG_CHANNEL_UNITS
from cvtsim.errors import LogError
from cvtsim.io.logclean import threshold_speed

#: The run ends at the top speed before the speed falls this far below its
#: highest (a GPS scatters by 0.1 m/s; the model's wheels never fall while
#: the car accelerates, not even after a slide) [m/s].
END_DROP = 1.5

#: A speed channel whose samples stop this long before the end of the log
#: ends the run at its last sample [s] (longer than the gaps of a slow
#: channel, or of a logger).
STOPPED = 1.0

#: The run starts where the moving channel first reaches this speed [m/s],
#: back to its last sample at rest: zero for a wheel sensor, at most
#: :data:`REST_SPEED` for a speed (a GPS scatters about zero at rest).
START_SPEED = 0.5
REST_SPEED = 0.15
#: ... or where the distance first passes this [m], back to its last sample
#: within a fifth of it of where it stood at the log's start.
START_DISTANCE = 0.5


def find_run(source, times, data, window, t_first, t_last):
    """``(start, end, where the start was found)`` of the run [s, the log's
    clock], from the cleaned channels and the caller's ``window``."""
    start, end = (None, None) if window is None else window
    if start is not None and end is not None and not end > start:
        raise LogError(source, "window", f"{start}:{end}", "the end must come after the start")
    if end is None:
        end = t_last
    elif not t_first < end <= t_last + 1e-9:
        raise LogError(source, "window", end,
                       f"the end must lie within the log, {t_first:g} to {t_last:g} s")
    end_given = window is not None and window[1] is not None
    if start is not None:
        if not t_first <= start < t_last:
            raise LogError(source, "window", start,
                           f"the start must lie within the log, {t_first:g} to {t_last:g} s")
        found_in = "window"
    else:
        found_in = next((c for c in ("wheel_speed_rpm", "speed", "distance") if c in data), None)
        if found_in is None:
            raise LogError(source, None, None,
                           "has no wheel_speed_rpm, speed or distance to find the run's start in; "
                           "give the run's window (--window START:END)")
        start = _start_from(source, found_in, times[found_in], data[found_in], end)
    if not end_given:
        end = _end_from(times, data, start, end)
    return float(start), float(end), found_in


def _end_from(times, data, start, end) -> float:
    """Where the run ends: the top of the speed (else the wheel speed)
    before it first falls :data:`END_DROP` below its highest so far (the
    driver lifted or braked), else ``end``."""
    channel = next((c for c in ("speed", "wheel_speed_rpm") if c in data), None)
    if channel is None:
        return end
    t, v = times[channel], threshold_speed(channel, data[channel])
    inside = (t >= start) & (t <= end)
    t, v = t[inside], v[inside]
    if len(v) < 2:
        return end
    highest = np.maximum.accumulate(v)
    dropped = np.flatnonzero(v < highest - END_DROP)
    if len(dropped) == 0:
        # the channel's samples stop before the log does (every channel
        # dropped to zero at once, a jump cleaning took out): the run ends
        # at its last sample, not where the engine idles on
        return float(t[-1]) if t[-1] < end - STOPPED else end
    return float(t[int(np.argmax(v[:dropped[0]]))])


def _start_from(source, channel, t, v, end) -> float:
    """Where the channel leaves zero for good (its last zero sample before
    it first reaches :data:`START_SPEED`)."""
    speed = threshold_speed(channel, v)
    if channel == "distance":
        at_start = float(np.median(v[:5]))  # a noisy distance: its level at the log's start
        moving = (v - at_start) >= START_DISTANCE
    else:
        moving = speed >= START_SPEED
    moving &= t <= end
    if not moving.any():
        top = float(np.max(v)) if len(v) else 0.0
        raise LogError(source, channel, f"at most {top:.4g} {LOG_CHANNEL_UNITS[channel]}",
                       "no run in the log: it never leaves zero (give a --window)")
    first = int(np.argmax(moving))
    if channel == "distance":
        rest = np.flatnonzero(np.abs(v[:first + 1] - at_start) <= 0.2 * START_DISTANCE)
    else:
        at_rest = v <= 0 if channel == "wheel_speed_rpm" else speed <= REST_SPEED
        rest = np.flatnonzero(at_rest[:first + 1])
    if len(rest) == 0:
        raise LogError(source, channel, f"{v[0]:.4g} {LOG_CHANNEL_UNITS[channel]} at {t[0]:g} s",
                       "no run in the log: the car is already moving when it starts "
                       "(give the run's start with --window START:END)")
    return float(t[rest[-1]])
