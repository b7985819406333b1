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

Cleaning (:mod:`cvtsim.io.logclean`) removes what is no measurement
(sentinels, values no car can have, drop-outs, a GPS without a fix), each
channel keeping its own sample times, and finds the step of a quantised
channel; the run in the log is found by :mod:`cvtsim.io.logrun` (from where
the wheels leave zero to the top speed before the driver lifts, or the
caller's ``window``).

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
import os
import re
from dataclasses import dataclass, field

import numpy as np

from cvtsim import units
from cvtsim.constants import LOG_CHANNELS as CHANNELS
from cvtsim.constants import road_speed_from_wheel_rpm
from cvtsim.errors import LogError, ParameterError  # noqa: F401 - re-exported: defined there
from cvtsim.io.logclean import clean_channel, find_quantum
from cvtsim.io.logrun import find_run
from cvtsim.units import parse_quantity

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
    data: dict  #: channel -> values, in LOG_CHANNEL_UNITS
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
                road_speed_from_wheel_rpm(self.data["wheel_speed_rpm"], tyre_radius))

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
        t, v, n_removed = clean_channel(channel, times_raw, values, time_ok)
        if len(v) == 0:
            continue
        times[channel], data[channel] = t, v
        removed[channel] = n_removed
        quantum[channel] = find_quantum(v)
    if not data:
        raise LogError(source, None, None,
                       "has a time column but no channel with a sample; the channels are "
                       + ", ".join(CHANNELS[1:]))
    t_valid = times_raw[time_ok]
    if len(t_valid) < 2 or not np.all(np.diff(t_valid) >= 0):
        raise LogError(source, _label(*columns[mapping["time"]]), None,
                       "the time column must increase from row to row")
    start, end, found_in = find_run(source, times, data, window, float(t_valid[0]),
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
