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
channel; a GPS speed is used only while the GPS has a fix
(:mod:`cvtsim.io.logtrust`: its status channels, ``GPSQual`` or ``GPSSats``,
where the log has them, else a speed frozen while the wheels turn is
dropped, with a note). A column may be mapped with a ratio,
``channels={"wheel_speed_rpm": "RPM2*0.5"}`` (a sensor counting a secondary
or a gear; ``/`` divides). The pulls in the log are found by
:mod:`cvtsim.io.pulls` and the run among them by :mod:`cvtsim.io.logrun`
(the first complete pull, the ``run``-th, or the caller's ``window``).

>>> from io import StringIO
>>> log = read_log(StringIO("time [ms],speed [mph]\\n0,0\\n500,0\\n1000,2\\n1500,5\\n2000,9\\n"),
...                source="run.csv")
>>> log.channel_names, log.start_time
(('speed',), 0.5)
>>> [round(float(v), 4) for v in log.values("speed")]
[0.0, 0.0, 0.8941, 2.2352, 4.0234]
"""

from __future__ import annotations

import dataclasses
import os
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from cvtsim.constants import LOG_CHANNELS as CHANNELS
from cvtsim.constants import road_speed_from_wheel_rpm
from cvtsim.errors import CvtsimWarning, LogError
from cvtsim.io.logclean import clean_channel, find_quantum
from cvtsim.io.logrows import open_text, read_header, read_rows
from cvtsim.io.logrun import find_run
from cvtsim.io.logtrust import (
    STATUS_ALIASES,
    STATUS_CHANNELS,
    clean_status,
    trust_acceleration,
    trust_speed,
)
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
    #: the log's pulls and rolls (:class:`cvtsim.io.pulls.Pull`, and
    #: ``(start, end, top speed)``), and which pull the run is (0 for the
    #: first; None for a run given by a window's start)
    pulls: tuple = ()
    rolls: tuple = ()
    pull: int | None = None
    #: one line each: the channels or samples not trusted, and why
    notes: tuple = ()
    #: the rate each column's header gives [Hz] (a RaceCapture export's)
    rates: dict = field(default_factory=dict)
    #: the GPS status channels: channel -> (times, values)
    status: dict = field(default_factory=dict)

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

    @property
    def idle_speed(self) -> float | None:
        """The engine's idle before the run [rpm] (before the first pull for a
        run given by a window; None without an engine speed)."""
        if not self.pulls:
            return None
        return self.pulls[self.pull if self.pull is not None else 0].idle_speed

    @property
    def run_pull(self):
        """The :class:`~cvtsim.io.pulls.Pull` the run is (None for a window's)."""
        return None if self.pull is None else self.pulls[self.pull]

    def select(self, k: int, source: str | None = None) -> "Log":
        """The log with its run at pull ``k`` (0 for the first)."""
        pull = self.pulls[k]
        return dataclasses.replace(self, start_time=pull.start, end_time=pull.end, pull=k,
                                   source=self.source if source is None else source)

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
             window: tuple | None = None, source: str | None = None,
             run: int | None = None) -> Log:
    """Read a logged run (plain CSV or a RaceCapture export) from ``path``
    (a file name or a text stream), row by row (a log of any length in
    bounded memory).

    ``channels`` maps a channel name to the column that holds it
    (``{"wheel_speed_rpm": "RPM2"}``), for columns whose names cannot be
    guessed; ``units`` maps a channel to its unit where the header gives
    none or gives a wrong one (``{"speed": "mph"}``); ``window`` is the run's
    ``(start, end)`` in the log's time [s], either end ``None`` to find it;
    ``run`` the pull to take (1 for the first; default the first complete).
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
        mapping, ratios = _map_channels([name for name, _ in columns], channels or {}, source)
        if "time" not in mapping:
            names = ", ".join(repr(name) for name, _ in columns)
            raise LogError(source, "time", None,
                           f"no time column among {names}; map one with "
                           "time=COLUMN (--channel time=COLUMN)")
        log_units = _check_units_option(units or {}, source)
        factors = {channel: ratios.get(channel, 1.0) * (1.0 if channel in STATUS_CHANNELS else
                   unit_factor(channel, log_units.get(channel, columns[i][1]), source,
                               _label(*columns[i])))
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
    data, times, removed, quantum, status = {}, {}, {}, {}, {}
    for channel, index in mapping.items():
        if channel == "time":
            continue
        values = rows.columns.pop(index).numbers() * factors[channel]
        if channel in STATUS_CHANNELS:
            status[channel] = clean_status(times_raw, values, time_ok)
            continue
        if channel == "speed":
            speed_times = times_raw[np.isfinite(values) & time_ok]
        t, v, n_removed = clean_channel(channel, times_raw, values, time_ok)
        if len(v) == 0:
            continue
        times[channel], data[channel] = t, v
        removed[channel] = n_removed
        quantum[channel] = find_quantum(v)
    unmapped = _unmapped_rpm(columns, mapping)
    if not data and not unmapped:
        raise LogError(source, None, None,
                       "has a time column but no channel with a sample; the channels are "
                       + ", ".join(CHANNELS[1:]))
    labels = {c: _label(*columns[i]) + _ratio_label(ratios.get(c)) for c, i in mapping.items()}
    notes, dropped = trust_speed(times, data, status, labels,
                                 speed_times if "speed" in mapping else None)
    if "speed" in removed:
        removed["speed"] += dropped
    notes += trust_acceleration(times, data, labels)
    if not data and not unmapped:
        raise LogError(source, None, None, "has no channel left to read the run from: "
                       + "; ".join(notes))
    if unmapped:
        if not ({"wheel_speed_rpm", "speed", "distance"} & set(data)):
            raise LogError(source, None, None,
                           f"has no wheel_speed_rpm, speed or distance to find the run's start "
                           f"in; {unmapped} mapped to no channel: name them, --channel "
                           "engine_speed_rpm=COLUMN --channel wheel_speed_rpm=COLUMN (which is "
                           "which, only the logger's wiring says)")
        notes.append(f"{unmapped} mapped to no channel (--channel engine_speed_rpm=COLUMN, "
                     "--channel wheel_speed_rpm=COLUMN)")
    t_valid = times_raw[time_ok]
    found = find_run(source, times, data, window, float(t_valid[0]), float(t_valid[-1]), run)
    if found.warning is not None:
        said.append(found.warning)
        warnings.warn(found.warning, CvtsimWarning, stacklevel=2)
    return Log(source=source, times=times, data=data, start_time=found.start,
               end_time=found.end, start_source=found.found_in, pulls=found.pulls,
               rolls=found.rolls, pull=found.pull, notes=tuple(notes), status=status,
               rates={c: header.rates[i] for c, i in mapping.items() if header.rates[i]},
               quantum=quantum, removed=removed, unreadable=unreadable, warnings=tuple(said),
               columns=labels, format=header.format)


def pull_logs(log: Log) -> list[Log]:
    """Every complete pull of ``log`` (else its every pull) as a log of its
    own, named ``SOURCE, pull N`` (``--run all``)."""
    complete = [k for k, p in enumerate(log.pulls) if p.complete] or list(range(len(log.pulls)))
    if not complete:
        return [log]
    return [log.select(k, f"{log.source}, pull {k + 1}") for k in complete]


def _ratio_label(ratio) -> str:
    return "" if ratio is None else f"*{ratio:g}"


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


_RATIO = re.compile(r"^(.*?)\s*([*/])\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*$")


def _find_column(names, column) -> list[int]:
    return [i for i, n in enumerate(names) if n == column] or \
        [i for i, n in enumerate(names) if n.lower() == str(column).lower()]


def _map_channels(names: list[str], given: dict, source: str) -> tuple[dict, dict]:
    """``(channel -> column index, channel -> ratio)``: the caller's mapping
    (a column, or ``COLUMN*RATIO`` / ``COLUMN/DIVISOR``), then guesses by
    name (the GPS status channels too)."""
    mapping, ratios = {}, {}
    known = CHANNELS + STATUS_CHANNELS
    for channel, column in given.items():
        if channel not in known:
            raise LogError(source, "channel", channel,
                           f"unknown channel; the channels are {', '.join(known)}")
        matches = _find_column(names, column)
        ratio = _RATIO.match(str(column)) if not matches else None
        if ratio and _find_column(names, ratio.group(1)):
            matches = _find_column(names, ratio.group(1))
            factor = float(ratio.group(3))
            if not factor > 0:
                raise LogError(source, channel, column, "the ratio must be above 0")
            ratios[channel] = factor if ratio.group(2) == "*" else 1.0 / factor
        if not matches:
            shown = ", ".join(repr(n) for n in names)
            raise LogError(source, channel, column, f"no such column; the columns are {shown}")
        mapping[channel] = matches[0]
    taken = set(mapping.values())
    aliases = {**ALIASES, **STATUS_ALIASES}
    for channel in known:
        if channel in mapping:
            continue
        for i, name in enumerate(names):
            if i not in taken and _normalise(name) in aliases[channel]:
                mapping[channel] = i
                taken.add(i)
                break
    return mapping, ratios


#: The units a column of shaft speeds is written in (lower case).
RPM_UNITS = ("rpm", "1/min", "r/min", "rev/min")


def _unmapped_rpm(columns, mapping) -> str:
    """The columns in rpm that no channel takes (a RaceCapture export's
    ``RPM2``, ``RPM3``), as ``"the columns in rpm 'RPM2' and 'RPM3' are"``,
    or "" if there are none."""
    names = [repr(name) for i, (name, unit) in enumerate(columns)
             if i not in mapping.values() and (unit or "").strip().lower() in RPM_UNITS]
    if not names:
        return ""
    if len(names) == 1:
        return f"the column in rpm {names[0]} is"
    return f"the columns in rpm {', '.join(names[:-1])} and {names[-1]} are"


def _check_units_option(units: dict, source: str) -> dict:
    for channel in units:
        if channel not in CHANNELS:
            raise LogError(source, "unit", channel,
                           f"unknown channel; the channels are {', '.join(CHANNELS)}")
    return {c: (u.strip() if isinstance(u, str) else u) for c, u in units.items()}
