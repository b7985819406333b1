"""Logged runs: reading a team's data logger export into SI arrays, cleaning
it, and finding the run in it.

Two formats are read:

- **plain CSV**: a header row of column names, units in brackets or
  parentheses (``time [ms]``, ``speed (mph)``) or given by the caller; then
  one row a sample, empty cells where a channel has no sample (commas, or
  semicolons or tabs with decimal commas as a spreadsheet writes them; UTF-8
  or Latin-1);
- **RaceCapture export**: header cells ``"Name"|"unit"|min|max|rate``, rows
  at the fastest channel's rate with empty cells for slower channels.

The rows are streamed (:mod:`cvtsim.io.logrows`): each must have a cell for
each column of the header, the last excepted (a logger that lost power cut
it: left out, with a warning); cells that are no number are counted and
warned of, a column mostly of them refused. Units are checked by
:mod:`cvtsim.io.logunits`. The time must increase from row to row.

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

import os
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from cvtsim.constants import LOG_CHANNELS as CHANNELS
from cvtsim.constants import road_speed_from_wheel_rpm
from cvtsim.errors import CvtsimWarning, LogError, ParameterError  # noqa: F401 - re-exported: defined there
from cvtsim.io.logclean import clean_channel, find_quantum
from cvtsim.io.logrows import open_text, read_header, read_rows
from cvtsim.io.logrun import find_run
from cvtsim.io.logunits import unit_factor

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
    cleaning took out of each channel, ``unreadable`` how many of its cells
    were no number (channels with none left out), ``columns`` which column
    each channel came from, ``warnings`` what the reader warned of.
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
    unreadable: dict = field(default_factory=dict)
    warnings: tuple = ()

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
            "unreadable": {c: int(self.unreadable.get(c, 0)) for c in self.channel_names},
            "quantum": {c: float(self.quantum.get(c, 0.0)) for c in self.channel_names},
            "start_time": self.start_time,
            "start_source": self.start_source,
            "end_time": self.end_time,
        }


# -- reading ---------------------------------------------------------------

#: A column with more than this fraction of its non-empty cells no number is
#: refused (a wrong separator, a unit in every cell): read, it would be a
#: channel of the few cells that happen to be numbers.
MAX_UNREADABLE = 0.5


def read_log(path, *, channels: dict | None = None, units: dict | None = None,
             window: tuple | None = None, source: str | None = None) -> Log:
    """Read a logged run (plain CSV or a RaceCapture export) from ``path``
    (a file name or a text stream), row by row (a log of any length in
    bounded memory).

    ``channels`` maps a channel name to the column that holds it
    (``{"wheel_speed_rpm": "RPM2"}``), for columns whose names cannot be
    guessed; ``units`` maps a channel to its unit where the header gives
    none or gives a wrong one (``{"speed": "mph"}``); ``window`` is the run's
    ``(start, end)`` in the log's time [s], either end ``None`` to find it.
    Raises :class:`LogError` (one line naming the file, the column and the
    value, or the line) for anything it cannot read; warns
    (:class:`~cvtsim.errors.CvtsimWarning`, also kept in ``Log.warnings``)
    of cells that are no number and of a last row cut short.
    """
    if source is None:
        source = str(path) if isinstance(path, (str, os.PathLike)) else "<log>"
    with open_text(path, source) as stream:
        header = read_header(stream, source, _plain_cell, _racecapture_cell)
        columns = header.columns
        mapping = _map_channels([name for name, _ in columns], channels or {}, source)
        if "time" not in mapping:
            names = ", ".join(repr(name) for name, _ in columns)
            raise LogError(source, "time", None,
                           f"no time column among {names}; map one with "
                           "time=COLUMN (--channel time=COLUMN)")
        log_units = _check_units_option(units or {}, source)
        factors = {channel: unit_factor(channel, log_units.get(channel, columns[i][1]), source,
                                        _label(*columns[i]))
                   for channel, i in mapping.items()}
        rows = read_rows(stream, header, sorted(set(mapping.values())), source)
    if len(rows.lines) == 0:
        raise LogError(source, None, None, "has a header but no rows of samples")
    if len(rows.lines) == 1:
        raise LogError(source, None, None,
                       f"has one row of samples (line {rows.lines[0]}); a run needs two or more")
    said, unreadable = _unreadable(source, rows, mapping, columns)
    for message in said:
        warnings.warn(message, CvtsimWarning, stacklevel=2)
    raw_times = rows.columns.pop(mapping["time"]).numbers()  # each column let go once read
    times_raw = raw_times * factors["time"]
    time_ok = np.isfinite(times_raw)
    _check_increasing(source, _label(*columns[mapping["time"]]), raw_times[time_ok],
                      rows.lines[time_ok], len(rows.lines))
    data, times, removed, quantum = {}, {}, {}, {}
    for channel, index in mapping.items():
        if channel == "time":
            continue
        values = rows.columns.pop(index).numbers() * factors[channel]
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
    start, end, found_in = find_run(source, times, data, window, float(t_valid[0]),
                                    float(t_valid[-1]))
    return Log(source=source, times=times, data=data, start_time=start, end_time=end,
               start_source=found_in,
               quantum=quantum, removed=removed, unreadable=unreadable, warnings=tuple(said),
               columns={c: _label(*columns[i]) for c, i in mapping.items()},
               format=header.format)


def _unreadable(source, rows, mapping, columns) -> tuple[list, dict]:
    """The reading's warnings (a cut last row, cells that are no number) and
    each channel's count of cells that are no number; a column mostly of
    them is refused."""
    said, unreadable = list(rows.warnings), {}
    for channel, index in mapping.items():
        column = rows.columns[index]
        label = _label(*columns[index])
        if column.unreadable > MAX_UNREADABLE * column.filled:
            raise LogError(source, f"column {label!r} at line {column.first_bad_line}",
                           column.first_bad,
                           f"{column.unreadable} of {column.filled} cells are no number; "
                           "a log's cells are numbers (with a decimal comma where ; or a tab "
                           "separates them), or empty")
        if column.unreadable:
            unreadable[channel] = column.unreadable
            said.append(f"{source}: {label}: {column.unreadable} of {column.filled} cells are "
                        f"no number (the first {column.first_bad!r} at line "
                        f"{column.first_bad_line}); read as no sample")
    return said, unreadable


def _check_increasing(source, label, raw, lines, n_rows) -> None:
    """The time column (in its own unit, the rows that have one) must
    increase from row to row: a repeated time is refused as a backward one."""
    if len(raw) < 2:
        raise LogError(source, label, None,
                       f"{len(raw)} of {n_rows} rows have a time; a run needs two or more")
    bad = np.flatnonzero(np.diff(raw) <= 0)
    if len(bad):
        k = int(bad[0]) + 1
        raise LogError(source, label, f"{raw[k]:.15g} at line {lines[k]}",
                       f"the time column must increase from row to row (line {lines[k - 1]}: "
                       f"{raw[k - 1]:.15g})")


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
