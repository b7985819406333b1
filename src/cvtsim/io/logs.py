"""Logged runs: reading a team's data logger export into SI arrays, cleaning
it, and finding the run in it.

Two formats are read:

- **plain CSV**: a header row of column names, units in brackets or
  parentheses (``time [ms]``, ``speed (mph)``) or given by the caller; then
  one row a sample, empty cells where a channel has no sample (commas, or
  semicolons as a spreadsheet writes them; UTF-8 or Latin-1);
- **RaceCapture export**: header cells ``"Name"|"unit"|min|max|rate``, rows
  at the fastest channel's rate with empty cells for slower channels.

Channels (the nomenclature's names; rpm channels say so in their name):

=================== ============================ ==========
channel             what                         held in
=================== ============================ ==========
``time``            time of each row             s
``speed``           vehicle speed (GPS)          m/s
``distance``        distance travelled           m
``wheel_speed_rpm`` driven wheels' rotation      rpm
``engine_speed_rpm`` engine (primary) rotation   rpm
``acceleration``    longitudinal acceleration    m/s^2
=================== ============================ ==========

Columns are found by name (``RPM`` is the engine speed, ``Speed`` the speed,
``Interval`` the time, ...) or mapped by the caller:
``channels={"wheel_speed_rpm": "RPM2"}``. A column without a unit is in the
channel's unit above (time in s).

Cleaning: values that are not numbers, sentinels a logger writes for "no
value" (2147483647 and the other integer extremes), values no car can
have (negative speeds, more than 100 m/s, 30,000 rpm, 10 g), drop-outs (a
short stretch of zeros in a channel that reads well above zero on both
sides) and a GPS speed that reads zero while it has no fix (zeros next to
a jump no car can make: all of them, as nothing tells the car at rest from
the GPS without a fix; the start is then found from the wheels) are removed, each channel keeping its own sample
times. The step of a quantised channel (a tachometer counting 60 rpm steps)
is found and kept with it: it sets the channel's noise floor in a fit.

The run starts where the wheel speed (else the speed, else the distance)
leaves zero, and ends at its top speed before the driver lifts (the speed
falls :data:`END_DROP` below its highest), or where the caller says
(``window=(start, end)`` in the log's own time, s; either may be ``None``).

>>> from io import StringIO
>>> log = read_log(StringIO("time [ms],speed [mph]\\n0,0\\n500,0\\n1000,2\\n1500,5\\n2000,9\\n"),
...                source="run.csv")
>>> log.channel_names, log.start_time
(('speed',), 0.5)
>>> [round(float(v), 4) for v in log.values("speed")]
[0.0, 0.0, 0.8941, 2.2352, 4.0234]
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from dataclasses import dataclass, field

import numpy as np

from cvtsim import units
from cvtsim.constants import LOG_CHANNELS as CHANNELS
from cvtsim.units import parse_quantity
from cvtsim.errors import LogError, ParameterError  # noqa: F401 - re-exported: defined there

#: Channels a log may have, in the order they are listed.

#: The unit each channel is held in (and a unit-less column is taken to be in).
CHANNEL_UNITS = {
    "time": "s",
    "speed": "m/s",
    "distance": "m",
    "wheel_speed_rpm": "rpm",
    "engine_speed_rpm": "rpm",
    "acceleration": "m/s^2",
}

#: The kind of quantity each channel is (for :func:`cvtsim.units.parse_quantity`
#: where it knows the kind; speed and acceleration are converted with pint).
_CHANNEL_KINDS = {
    "time": "time",
    "distance": "length",
    "wheel_speed_rpm": "engine_speed",
    "engine_speed_rpm": "engine_speed",
}
_EXTRA_KINDS = {
    "speed": ("m/s", "a speed, e.g. m/s, km/h or mph"),
    "acceleration": ("m/s**2", "an acceleration, e.g. m/s^2 or g"),
}

#: Column names (lower case, spaces and punctuation as underscores) that are
#: guessed to be each channel when the caller maps none.
ALIASES = {
    "time": ("time", "t", "interval", "elapsed", "elapsed_time", "timestamp", "time_s"),
    "speed": ("speed", "gps_speed", "gpsspeed", "vehicle_speed", "velocity", "v"),
    "distance": ("distance", "dist", "gps_distance", "odometer"),
    "wheel_speed_rpm": ("wheel_speed_rpm", "wheel_rpm", "wheelrpm", "wheel_speed", "rear_wheel_rpm"),
    "engine_speed_rpm": ("engine_speed_rpm", "engine_rpm", "rpm", "engine_speed", "enginespeed"),
    "acceleration": ("acceleration", "accel", "accelx", "longitudinal_acceleration", "ax"),
}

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
MAX_PLAUSIBLE_ACCELERATION = 2 * 9.80665  # m/s^2

#: ... beyond this margin, for a speed's noise (five times a GPS's 0.1 m/s) [m/s].
JUMP_MARGIN = 0.5

#: A stretch of zeros at most this long, with the channel well above zero on
#: both sides, is a drop-out [s].
MAX_DROPOUT = 0.5

#: ... and the channel reads above this speed on both sides [m/s] (zeros
#: amid a GPS's scatter at rest are the car at rest).
DROPOUT_SPEED = 1.0

#: The run ends at the top speed before the speed falls this far below its
#: highest (a GPS scatters by 0.1 m/s; the model's wheels never fall while
#: the car accelerates, not even after a slide) [m/s].
END_DROP = 1.5

#: The run starts where the moving channel first reaches this speed [m/s],
#: back to its last sample at rest: zero for a wheel sensor, at most
#: :data:`REST_SPEED` for a speed (a GPS scatters about zero at rest).
START_SPEED = 0.5
REST_SPEED = 0.15
#: ... or where the distance first passes this [m], back to its last sample
#: within a fifth of it of where it stood at the log's start.
START_DISTANCE = 0.5


@dataclass(frozen=True)
class Log:
    """One logged run, each channel in SI (rpm for the ``_rpm`` channels),
    sampled at its own times [s, the log's own clock].

    ``start_time`` and ``end_time`` bound the run; ``quantum`` is each
    channel's step (0 when it is not quantised), ``removed`` how many samples
    cleaning took out of each channel, ``columns`` which column each channel
    came from.
    """

    source: str
    times: dict  #: channel -> sample times [s]
    data: dict  #: channel -> values, in CHANNEL_UNITS
    start_time: float
    end_time: float
    quantum: dict = field(default_factory=dict)
    removed: dict = field(default_factory=dict)
    columns: dict = field(default_factory=dict)
    format: str = "csv"
    #: where the start came from: the channel it was found in (its last
    #: sample at rest before the car moves, so the car cannot have started
    #: more than a sample later), or "window" (given by the caller)
    start_source: str = "window"

    @property
    def channel_names(self) -> tuple[str, ...]:
        """The channels the log has (besides time), in :data:`CHANNELS` order."""
        return tuple(c for c in CHANNELS if c in self.data)

    def has(self, channel: str) -> bool:
        return channel in self.data

    def time(self, channel: str) -> np.ndarray:
        return self.times[channel]

    def values(self, channel: str) -> np.ndarray:
        return self.data[channel]

    def run(self, channel: str, margin: float = 0.0):
        """``(time since the run's start [s], values)`` of a channel within the
        run, from ``margin`` seconds before its start to its end."""
        t = self.times[channel]
        keep = (t >= self.start_time - margin) & (t <= self.end_time)
        return t[keep] - self.start_time, self.data[channel][keep]

    @property
    def duration(self) -> float:
        """Length of the run [s]."""
        return self.end_time - self.start_time

    def speed_from_wheels(self, tyre_radius: float):
        """``(times, speed [m/s])`` from the wheel speed and a rolling radius [m]."""
        if "wheel_speed_rpm" not in self.data:
            raise LogError(self.source, "wheel_speed_rpm", None,
                           "the log has no wheel speed to compute the speed from")
        return (self.times["wheel_speed_rpm"],
                self.data["wheel_speed_rpm"] * (2 * math.pi / 60.0) * tyre_radius)

    def summary(self) -> dict:
        return {
            "source": self.source,
            "format": self.format,
            "channels": {c: self.columns.get(c, c) for c in self.channel_names},
            "samples": {c: int(len(self.data[c])) for c in self.channel_names},
            "removed": {c: int(self.removed.get(c, 0)) for c in self.channel_names},
            "quantum": {c: float(self.quantum.get(c, 0.0)) for c in self.channel_names},
            "start_time": self.start_time,
            "start_source": self.start_source,
            "end_time": self.end_time,
        }


# -- reading ---------------------------------------------------------------

def read_log(path, *, channels: dict | None = None, units: dict | None = None,
             window: tuple | None = None, source: str | None = None) -> Log:
    """Read a logged run (plain CSV or a RaceCapture export) from ``path``
    (a file name or a text stream).

    ``channels`` maps a channel name to the column that holds it
    (``{"wheel_speed_rpm": "RPM2"}``), for columns whose names cannot be
    guessed; ``units`` maps a channel to its unit where the header gives
    none or gives a wrong one (``{"speed": "mph"}``); ``window`` is the run's
    ``(start, end)`` in the log's time [s], either end ``None`` to find it.
    Raises :class:`LogError` (one line naming the file, the column and the
    value) for anything it cannot read.
    """
    if source is None:
        source = str(path) if isinstance(path, (str, os.PathLike)) else "<log>"
    text = _read_text(path, source)
    first_line = text.split("\n", 1)[0]
    # a spreadsheet in a comma-decimal locale separates with semicolons
    delimiter = ";" if first_line.count(";") > first_line.count(",") else ","
    rows = list(csv.reader(io.StringIO(text), delimiter=delimiter))
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise LogError(source, None, None, "is empty; a log is CSV with a header row")
    header = rows[0]
    racecapture = _is_racecapture(header)
    if racecapture:
        columns = [_racecapture_cell(cell, source) for cell in _split_header(text)]
    else:
        columns = [_plain_cell(cell) for cell in header]
    body = rows[1:]
    if not body:
        raise LogError(source, None, None, "has a header but no rows of samples")
    mapping = _map_channels([name for name, _ in columns], channels or {}, source)
    log_units = _check_units_option(units or {}, source)

    times_raw = None
    parsed = {}
    for channel, index in mapping.items():
        name, unit = columns[index]
        label = _label(name, unit)
        unit = log_units.get(channel, unit)
        factor = _unit_factor(channel, unit, source, label)
        parsed[channel] = _column(body, index) * factor
        if channel == "time":
            times_raw = parsed[channel]
    if times_raw is None:
        names = ", ".join(repr(name) for name, _ in columns)
        raise LogError(source, "time", None,
                       f"no time column among {names}; map one with "
                       "time=COLUMN (--channel time=COLUMN)")
    data, times, removed, quantum = {}, {}, {}, {}
    time_ok = np.isfinite(times_raw)
    for channel, values in parsed.items():
        if channel == "time":
            continue
        t, v, n_removed = _clean(channel, times_raw, values, time_ok)
        if len(v) == 0:
            continue
        times[channel], data[channel] = t, v
        removed[channel] = n_removed
        quantum[channel] = _quantum(v)
    if not data:
        raise LogError(source, None, None,
                       "has a time column but no channel with a sample; the channels are "
                       + ", ".join(CHANNELS[1:]))
    t_valid = times_raw[time_ok]
    if len(t_valid) < 2 or not np.all(np.diff(t_valid) >= 0):
        raise LogError(source, _label(*columns[mapping["time"]]), None,
                       "the time column must increase from row to row")
    start, end, found_in = _find_run(source, times, data, window, float(t_valid[0]),
                                     float(t_valid[-1]))
    return Log(source=source, times=times, data=data, start_time=start, end_time=end,
               start_source=found_in,
               quantum=quantum, removed=removed,
               columns={c: _label(*columns[i]) for c, i in mapping.items()},
               format="racecapture" if racecapture else "csv")


def _read_text(path, source: str) -> str:
    if hasattr(path, "read"):
        raw = path.read()
    else:
        try:
            with open(path, "rb") as handle:
                raw = handle.read()
        except FileNotFoundError:
            raise LogError(source, None, None, "no such file") from None
        except IsADirectoryError:
            raise LogError(source, None, None, "is a directory; give a log file (CSV)") from None
        except OSError as error:
            raise LogError(source, None, None,
                           f"cannot be read ({error.strerror or error})") from None
    if isinstance(raw, str):
        return raw
    if b"\0" in raw[:4096]:
        raise LogError(source, None, None, "is a binary file; export the log as CSV")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        # Loggers on Windows write Latin-1 (a degree sign in a unit); only the
        # header's names and units can hold such a byte.
        return raw.decode("latin-1")


def _label(name: str, unit: str | None) -> str:
    return f"{name} [{unit}]" if unit else name


_UNIT_IN_NAME = re.compile(r"^(.*?)\s*[\[(]([^\])]*)[\])]\s*$")


def _plain_cell(cell: str) -> tuple[str, str | None]:
    """``"speed [mph]"`` -> ``("speed", "mph")``; no unit -> ``(name, None)``."""
    cell = cell.strip()
    match = _UNIT_IN_NAME.match(cell)
    if match:
        return match.group(1).strip(), match.group(2).strip() or None
    return cell, None


def _is_racecapture(header: list[str]) -> bool:
    return bool(header) and header[0].count("|") == 4


def _split_header(text: str) -> list[str]:
    """The first line's cells, split on commas outside double quotes."""
    line = text.splitlines()[0]
    cells, current, quoted = [], [], False
    for char in line:
        if char == '"':
            quoted = not quoted
            current.append(char)
        elif char == "," and not quoted:
            cells.append("".join(current))
            current = []
        else:
            current.append(char)
    cells.append("".join(current))
    return cells


def _racecapture_cell(cell: str, source: str) -> tuple[str, str | None]:
    parts = [p.strip().strip('"').strip() for p in cell.split("|")]
    if len(parts) != 5:
        raise LogError(source, "header", cell.strip(),
                       'a RaceCapture header cell is "Name"|"unit"|min|max|rate')
    return parts[0], parts[1] or None


def _normalise(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")


def _map_channels(names: list[str], given: dict, source: str) -> dict:
    """channel -> column index: the caller's mapping, then guesses by name."""
    mapping = {}
    for channel, column in given.items():
        if channel not in CHANNELS:
            raise LogError(source, "channel", channel,
                           f"unknown channel; the channels are {', '.join(CHANNELS)}")
        matches = [i for i, n in enumerate(names) if n == column] or \
                  [i for i, n in enumerate(names) if n.lower() == str(column).lower()]
        if not matches:
            shown = ", ".join(repr(n) for n in names)
            raise LogError(source, channel, column, f"no such column; the columns are {shown}")
        mapping[channel] = matches[0]
    taken = set(mapping.values())
    for channel in CHANNELS:
        if channel in mapping:
            continue
        for i, name in enumerate(names):
            if i not in taken and _normalise(name) in ALIASES[channel]:
                mapping[channel] = i
                taken.add(i)
                break
    return mapping


def _check_units_option(units: dict, source: str) -> dict:
    for channel in units:
        if channel not in CHANNELS:
            raise LogError(source, "unit", channel,
                           f"unknown channel; the channels are {', '.join(CHANNELS)}")
    return {c: (u.strip() if isinstance(u, str) else u) for c, u in units.items()}


#: Spellings loggers use that pint does not read (or reads as something else:
#: "g" is a gram to pint, a standard gravity to a logger).
_UNIT_SPELLINGS = {
    "g": "g0", "gs": "g0", "g's": "g0", "kph": "km/h", "kmh": "km/h", "km/h": "km/h",
    "mph": "mph", "rpm": "rpm", "sec": "s", "secs": "s", "msec": "ms",
    "meters": "m", "metres": "m", "feet": "ft", "m/s/s": "m/s**2", "m/s2": "m/s**2",
}


def _unit_factor(channel: str, unit: str | None, source: str, label: str) -> float:
    """The factor from the column's unit to the channel's unit."""
    if unit is None or unit == "":
        return 1.0
    spelled = _UNIT_SPELLINGS.get(unit.lower(), unit)
    if channel == "acceleration" and spelled == "G":
        spelled = "g0"
    kind = _CHANNEL_KINDS.get(channel)
    if kind is not None:
        try:
            return parse_quantity(f"1 {spelled}", kind, label)
        except ParameterError as error:
            allowed = error.allowed.split("; it must")[0]
            raise LogError(source, f"column {label!r} unit", unit,
                           f"{channel} {allowed}") from None
    target, description = _EXTRA_KINDS[channel]
    try:
        quantity = units.registry().Quantity(1.0, spelled)
        return float(quantity.to(target).magnitude)
    except Exception:  # noqa: BLE001 - pint raises many kinds on a bad unit
        raise LogError(source, f"column {label!r} unit", unit,
                       f"{channel} must be {description}") from None


def _column(rows: list[list[str]], index: int) -> np.ndarray:
    out = np.full(len(rows), np.nan)
    for k, row in enumerate(rows):
        if index < len(row):
            cell = row[index].strip()
            if cell:
                try:
                    out[k] = float(cell)
                except ValueError:
                    pass  # not a number: no sample
    return out


# -- cleaning ----------------------------------------------------------------

def _clean(channel: str, times: np.ndarray, values: np.ndarray, time_ok: np.ndarray):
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
    # to m/s for the jump test (wheel rpm with a nominal 0.3 m radius: the
    # test only needs the order of magnitude)
    speed = v if channel == "speed" else v * (2 * math.pi / 60) * 0.3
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


def _quantum(v: np.ndarray) -> float:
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


# -- the run -------------------------------------------------------------------

def _find_run(source, times, data, window, t_first, t_last):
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
    t, v = times[channel], data[channel]
    if channel == "wheel_speed_rpm":
        v = v * (2 * math.pi / 60) * 0.3  # nominal radius, for the threshold only
    inside = (t >= start) & (t <= end)
    t, v = t[inside], v[inside]
    if len(v) < 2:
        return end
    highest = np.maximum.accumulate(v)
    dropped = np.flatnonzero(v < highest - END_DROP)
    if len(dropped) == 0:
        return end
    return float(t[int(np.argmax(v[:dropped[0]]))])


def _start_from(source, channel, t, v, end) -> float:
    """Where the channel leaves zero for good (its last zero sample before
    it first reaches :data:`START_SPEED`)."""
    if channel == "wheel_speed_rpm":
        speed = v * (2 * math.pi / 60) * 0.3  # a nominal 0.3 m radius: for the thresholds only
    elif channel == "speed":
        speed = v
    if channel == "distance":
        at_start = float(np.median(v[:5]))  # a noisy distance: its level at the log's start
        moving = (v - at_start) >= START_DISTANCE
    else:
        moving = speed >= START_SPEED
    moving &= t <= end
    if not moving.any():
        top = float(np.max(v)) if len(v) else 0.0
        raise LogError(source, channel, f"at most {top:.4g} {CHANNEL_UNITS[channel]}",
                       "no run in the log: it never leaves zero (give a --window)")
    first = int(np.argmax(moving))
    if channel == "distance":
        rest = np.flatnonzero(np.abs(v[:first + 1] - at_start) <= 0.2 * START_DISTANCE)
    else:
        at_rest = v <= 0 if channel == "wheel_speed_rpm" else speed <= REST_SPEED
        rest = np.flatnonzero(at_rest[:first + 1])
    if len(rest) == 0:
        raise LogError(source, channel, f"{v[0]:.4g} {CHANNEL_UNITS[channel]} at {t[0]:g} s",
                       "no run in the log: the car is already moving when it starts "
                       "(give the run's start with --window START:END)")
    return float(t[rest[-1]])
