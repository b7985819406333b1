"""Synthetic logs: a vehicle's simulated run written as a data logger would
write it (noised, quantised, sampled at a logger's rate with gaps, started at
some time after the log's own start), to test the log reader and the fit
against known inputs, or to try them out.

The run is simulated with the stepping solver at a fine step (independent of
the exact solver and of the interpolation the fit uses) and sampled by
linear interpolation.

>>> from cvtsim.io.vehiclefile import reference_vehicle
>>> text = synthetic_log(reference_vehicle(), duration=2.0, seed=1)
>>> text.splitlines()[0]
'time [ms],speed [mph],wheel_speed_rpm [rpm],engine_speed_rpm [rpm]'
"""

from __future__ import annotations

import math

import numpy as np

from cvtsim.constants import STANDARD_GRAVITY, wheel_rpm_from_road_speed
from cvtsim.params.vehicle import RunSettings, Vehicle

#: Noise (standard deviation) of each channel, in its log unit (defaults of
#: :func:`synthetic_log`): a GPS speed to 0.1 m/s, a Hall-effect wheel sensor
#: to 2 rpm, the engine speed's firing-pulse scatter of 40 rpm.
DEFAULT_NOISE = {"speed": 0.1, "wheel_speed_rpm": 2.0, "engine_speed_rpm": 40.0,
                 "distance": 0.05, "acceleration": 0.3}
#: Quantisation step of each channel [its unit]: 60 rpm for the engine's
#: tachometer, 1 rpm for the wheels; 0 for none.
DEFAULT_QUANTUM = {"engine_speed_rpm": 60.0, "wheel_speed_rpm": 1.0}

_MPH = 0.44704

#: Header of each channel in the plain CSV and in a RaceCapture export, and
#: the factor from SI (rpm) to the log's unit.
_COLUMNS = {
    "speed": ("speed [mph]", ('"Speed"', '"mph"', "0.0", "150.0"), 1 / _MPH),
    "distance": ("distance [ft]", ('"Distance"', '"ft"', "0", "10000"), 1 / 0.3048),
    "wheel_speed_rpm": ("wheel_speed_rpm [rpm]", ('"RPM2"', '"rpm"', "0", "5000"), 1.0),
    "engine_speed_rpm": ("engine_speed_rpm [rpm]", ('"RPM"', '""', "0", "10000"), 1.0),
    "acceleration": ("acceleration [g]", ('"AccelX"', '"G"', "-3.0", "3.0"), 1 / STANDARD_GRAVITY),
    "gps_quality": ("GPSQual", ('"GPSQual"', '""', "0", "5"), 1.0),
    "gps_satellites": ("GPSSats", ('"GPSSats"', '""', "0", "20"), 1.0),
}


def synthetic_samples(vehicle: Vehicle, *, duration: float = 6.0, rate: float = 50.0,
                      lead: float | None = None, channels=("speed", "wheel_speed_rpm",
                                                          "engine_speed_rpm"),
                      noise: dict | None = None, quantum: dict | None = None,
                      gaps: int = 3, seed: int = 0) -> dict:
    """The samples of a synthetic log: ``{"time": [s], channel: values in
    LOG_CHANNEL_UNITS, "start_time": the run's true start [s]}``.

    ``lead`` is the time at rest before the run starts (default: random,
    0.5 to 3 s); ``gaps`` stretches of 0.1 to 0.3 s are missing (the logger
    dropped them).
    """
    from cvtsim.simulate import simulate  # noqa: PLC0415

    rng = np.random.default_rng(seed)
    noise = DEFAULT_NOISE if noise is None else noise
    quantum = DEFAULT_QUANTUM if quantum is None else quantum
    if lead is None:
        lead = float(rng.uniform(0.5, 3.0))
    run = simulate(vehicle, settings=RunSettings(distance=1e5, max_time=duration,
                                                 time_step=2.5e-4), solver="stepping")
    s = run.series
    keep = s["time"] <= duration
    st = s["time"][keep]
    t = np.arange(0.0, lead + duration, 1.0 / rate)
    # a random clock offset of the sampling against the run's start
    t = t + float(rng.uniform(0, 1.0 / rate))
    for _ in range(gaps):
        begin = rng.uniform(lead + 0.3, lead + duration - 0.4)
        t = t[(t < begin) | (t > begin + rng.uniform(0.1, 0.3))]
    since = t - lead

    def at(name):
        values = np.interp(since, st, s[name][keep])
        return np.where(since < 0, s[name][0], values)

    truth = {
        "speed": np.where(since < 0, 0.0, at("speed")),
        "distance": np.where(since < 0, 0.0, at("distance")),
        "wheel_speed_rpm": np.where(since < 0, 0.0,
                                    wheel_rpm_from_road_speed(at("wheel_speed"), vehicle.tyre_radius)),
        "engine_speed_rpm": at("engine_speed"),
        # an accelerometer filtered over 40 ms (cvtsim.analysis.calibration.trace.ACCELERATION_WINDOW)
        "acceleration": np.where(since < -0.02, 0.0,
                                 (np.interp(since + 0.02, st, s["speed"][keep], left=0.0)
                                  - np.interp(since - 0.02, st, s["speed"][keep], left=0.0)) / 0.04),
    }
    out = {"time": t, "start_time": lead}
    for name in channels:
        values = truth[name] + rng.normal(0.0, noise.get(name, 0.0), len(t))
        step = quantum.get(name, 0.0)
        if step:
            values = np.round(values / step) * step
        if name in ("speed", "wheel_speed_rpm", "engine_speed_rpm"):
            values = np.maximum(values, 0.0)
        if name == "wheel_speed_rpm":
            values = np.where(since < 0, 0.0, values)  # a wheel sensor reads 0 at rest
        out[name] = values
    return out


def synthetic_log(vehicle: Vehicle, *, format: str = "csv", rates: dict | None = None,
                  **kwargs) -> str:
    """A synthetic log as the text of a plain CSV (``format="csv"``) or a
    RaceCapture export (``"racecapture"``), from :func:`synthetic_samples`
    (``kwargs``). ``rates`` gives slower channels their own rate [Hz] (a
    whole fraction of the log's ``rate``): their cells are empty between
    samples, as a RaceCapture export writes them."""
    samples = synthetic_samples(vehicle, **kwargs)
    return format_log(samples, format=format, rate=kwargs.get("rate", 50.0), rates=rates)


def format_log(samples: dict, *, format: str = "csv", rate: float = 50.0,
               rates: dict | None = None) -> str:
    """Samples (see :func:`synthetic_samples`) as log text."""
    if format not in ("csv", "racecapture"):
        raise ValueError(f"format = {format!r}: must be 'csv' or 'racecapture'")
    rates = rates or {}
    names = [c for c in _COLUMNS if c in samples]
    t = samples["time"]
    if format == "csv":
        header = ["time [ms]"] + [_COLUMNS[c][0] for c in names]
    else:
        header = ['"Interval"|"ms"|0|0|' + f"{rate:g}"]
        header += ["|".join(_COLUMNS[c][1] + (f"{rates.get(c, rate):g}",)) for c in names]
    lines = [",".join(header)]
    # row k of the full-rate clock (gaps keep their row numbers)
    row_number = np.round((t - t[0]) * rate).astype(int)
    for k in range(len(t)):
        cells = [f"{t[k] * 1000:.0f}"]
        for c in names:
            every = int(round(rate / rates.get(c, rate)))
            value = samples[c][k]
            if row_number[k] % every or (isinstance(value, float) and math.isnan(value)):
                cells.append("")
            else:
                cells.append(f"{value * _COLUMNS[c][2]:.6g}")
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"
