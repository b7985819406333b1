"""The log channels a fit compares with the model, and their noise.

Residuals are taken on every channel a log has, each sample weighted by the
channel's noise: estimated from the scatter of the channel about its
neighbours (second differences), at least the rounding noise of its
quantisation step (``step / sqrt(12)``) and :data:`NOISE_FLOOR`; or given by
the caller.

A logged distance may start anywhere (an odometer): its zero is fitted too
(see :class:`PreparedChannel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtsim.errors import FitError
from cvtsim.io.logs import Log

#: Residual channels, in order.
FIT_CHANNELS = ("speed", "distance", "wheel_speed_rpm", "engine_speed_rpm", "acceleration")

#: Smallest noise assumed for a channel (a noise-free or over-smoothed log
#: must not get an infinite weight), in the channel's unit.
NOISE_FLOOR = {"speed": 0.01, "distance": 0.01, "wheel_speed_rpm": 0.5,
               "engine_speed_rpm": 1.0, "acceleration": 0.01}

#: Residuals start this long before the found start (the car at rest), so
#: that a start fitted earlier than the found one is still held to the data [s].
PRE_START = 0.25


@dataclass(frozen=True)
class PreparedChannel:
    """One channel of a log, cut to its run, with its noise."""

    name: str
    time: np.ndarray  #: log clock [s]
    values: np.ndarray  #: measured, in LOG_CHANNEL_UNITS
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


def prepare_channels(log: Log, channels, noise: dict) -> list[PreparedChannel]:
    """The log's ``channels`` that have samples in its run, each with its
    noise (``noise[channel]`` where given, else :func:`estimate_noise`)."""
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
        out.append(PreparedChannel(name, t[keep], v[keep], float(sigma), zero_t, zero_v))
    return out


def check_channels(channels) -> tuple[str, ...]:
    """The channels to fit to (default :data:`FIT_CHANNELS`), each a known one."""
    channels = tuple(FIT_CHANNELS if channels is None else channels)
    for c in channels:
        if c not in FIT_CHANNELS:
            raise FitError("channels", c, f"unknown channel; the channels are {', '.join(FIT_CHANNELS)}")
    return channels
