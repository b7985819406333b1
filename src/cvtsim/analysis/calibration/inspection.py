"""What a log holds, as read (``cvtsim log``): the columns found and the
channel each maps to, their units and rates, the gaps and the samples
dropped, which channels are trusted (and why not), whether the speed and
the wheel speed agree, the idle speed read from the log, and every pull,
numbered, with its start, end, duration, top speed and distance.

Two channels disagree when the rolling radius they imply (the GPS speed
over the wheel speed's rotation, over the samples where the car moves
faster than :data:`AGREE_SPEED`) lies outside :data:`PLAUSIBLE_RADIUS`
(a wheel sensor counting a secondary or a gear: map it with a ratio,
``--channel wheel_speed_rpm=RPM2*0.5``) or scatters by more than
:data:`AGREE_SCATTER`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtsim.constants import LOG_CHANNEL_UNITS
from cvtsim.io.logs import Log
from cvtsim.results.export import Column, Exportable, flag_cell, significant_cell, text_cell

#: Speeds compared where the car moves faster than this [m/s].
AGREE_SPEED = 3.0
#: A Baja tyre's rolling radius lies in this range [m].
PLAUSIBLE_RADIUS = (0.2, 0.4)
#: The implied radius may scatter by this fraction (interquartile range over median).
AGREE_SCATTER = 0.1
#: A gap is an interval this many times the channel's usual one, or more.
GAP_FACTOR = 3.0


@dataclass(frozen=True)
class LogInspection(Exportable):
    """A log as read: its ``channels`` (one dict each), ``notes`` (one line
    each: what was not trusted, what disagrees), the idle speed [rpm] and
    the pulls (:class:`cvtsim.io.pulls.Pull`)."""

    source: str
    format: str
    channels: tuple
    notes: tuple
    idle_speed: float | None
    pulls: tuple
    rolls: tuple
    run: int | None  #: the pull compare-log and fit take by default (0 for the first)
    implied_radius: float | None

    def json_data(self) -> dict:
        return {"source": self.source, "format": self.format, "channels": list(self.channels),
                "notes": list(self.notes), "idle_speed_rpm": self.idle_speed,
                "implied_tyre_radius": self.implied_radius,
                "pulls": [dict(number=k + 1, **p.summary()) for k, p in enumerate(self.pulls)],
                "rolls": [{"start": a, "end": b, "top_speed": v} for a, b, v in self.rolls],
                "run": None if self.run is None else self.run + 1}

    def table(self) -> list[Column]:
        """One row a pull: number, start, end, duration, top speed, distance, complete."""
        p = self.pulls
        return [Column("pull", None, [k + 1 for k in range(len(p))], text_cell),
                Column("start", "s", [x.start for x in p], significant_cell(8)),
                Column("end", "s", [x.end for x in p], significant_cell(8)),
                Column("duration", "s", [x.duration for x in p], significant_cell(6)),
                Column("top_speed", "m/s", [x.top_speed for x in p], significant_cell(5)),
                Column("distance", "m", [x.distance for x in p], significant_cell(5)),
                Column("complete", None, [x.complete for x in p], flag_cell),
                Column("idle_speed", "rpm", [x.idle_speed for x in p], significant_cell(5))]

    def text(self) -> str:
        """The inspection as readable text."""
        lines = [f"{self.source}: {self.format} log"]
        width = max([len(c["column"]) for c in self.channels] + [6])
        for c in self.channels:
            rate = "-" if c["rate"] is None else f"{c['rate']:.3g} Hz"
            trusted = "trusted" if c["trusted"] else "not used"
            lines.append(f"  {c['column']:<{width}} -> {c['channel']:<17} {c['unit']:<6} "
                         f"{c['samples']:>7} samples at {rate:>8}, {c['gaps']} gaps, "
                         f"{c['removed']} dropped, {trusted}")
        for note in self.notes:
            lines.append(f"note: {note}")
        idle = "-" if self.idle_speed is None else f"{self.idle_speed:.0f} rpm"
        lines.append(f"idle speed before the run {idle}")
        if not self.pulls:
            lines.append("no pull found")
        for k, p in enumerate(self.pulls):
            mark = " (the run)" if k == self.run else ""
            cut = "" if p.complete else ", cut by the end of the log"
            lines.append(f"pull {k + 1}: {p.start:.3f} s to {p.end:.3f} s, {p.duration:.2f} s, top "
                         f"speed {p.top_speed:.3g} m/s, {p.distance:.4g} m{cut}{mark}")
            if p.coast is not None:
                lines.append(f"  coast {p.coast[0]:.3f} s to {p.coast[1]:.3f} s")
        for a, b, v in self.rolls:
            lines.append(f"roll: {a:.3f} s to {b:.3f} s, at most {v:.2g} m/s (not a pull)")
        return "\n".join(lines)


def _rate(log: Log, channel: str, t: np.ndarray) -> tuple[float | None, int]:
    """A channel's rate [Hz] (the header's, else from its usual interval)
    and its count of gaps."""
    if len(t) < 2:
        return log.rates.get(channel), 0
    dt = np.diff(t)
    usual = float(np.median(dt))
    gaps = int(np.sum(dt > GAP_FACTOR * usual))
    rate = log.rates.get(channel) or (1.0 / usual if usual > 0 else None)
    return rate, gaps


def implied_radius(log: Log) -> tuple[float | None, float | None]:
    """``(rolling radius [m], its scatter)`` that the speed and the wheel speed imply."""
    if not (log.has("speed") and log.has("wheel_speed_rpm")):
        return None, None
    ts, v = log.time("speed"), log.values("speed")
    rpm = np.interp(ts, log.time("wheel_speed_rpm"), log.values("wheel_speed_rpm"))
    moving = (v > AGREE_SPEED) & (rpm > 0)
    if moving.sum() < 3:
        return None, None
    radius = v[moving] / (rpm[moving] * 2 * math.pi / 60)
    median = float(np.median(radius))
    q1, q3 = np.percentile(radius, [25, 75])
    return median, float((q3 - q1) / median)


def inspect_log(log: Log) -> LogInspection:
    """What ``log`` holds, as :class:`LogInspection`."""
    untrusted = {note.split(":")[0] for note in log.notes if note.endswith("not used")}
    channels = []
    for channel, column in log.columns.items():
        if channel == "time":
            continue
        t = log.times.get(channel)
        if t is None:
            t = log.status[channel][0] if channel in log.status else np.zeros(0)
        rate, gaps = _rate(log, channel, t)
        channels.append({"column": column, "channel": channel,
                         "unit": LOG_CHANNEL_UNITS.get(channel, "-"), "samples": int(len(t)),
                         "rate": rate, "gaps": gaps, "removed": int(log.removed.get(channel, 0)),
                         "unreadable": int(log.unreadable.get(channel, 0)),
                         "quantum": float(log.quantum.get(channel, 0.0)),
                         "trusted": channel not in untrusted and (channel in log.data
                                                                  or channel in log.status)})
    notes = list(log.notes) + list(log.warnings)
    if log.run_pull is not None and not log.run_pull.complete:
        notes.append(f"the run (pull {log.pull + 1}) is cut by the end of the log: the driver "
                     "had not lifted when the logger stopped")
    radius, scatter = implied_radius(log)
    if radius is not None:
        lo, hi = PLAUSIBLE_RADIUS
        if not lo <= radius <= hi:
            notes.append(f"speed and wheel_speed_rpm disagree: they imply a rolling radius of "
                         f"{radius:.3g} m (a Baja tyre's is {lo:g} to {hi:g} m): does the wheel "
                         "sensor count a secondary or a gear? map it with a ratio, e.g. "
                         "--channel wheel_speed_rpm=RPM2*0.5")
        elif scatter > AGREE_SCATTER:
            notes.append(f"speed and wheel_speed_rpm disagree: the rolling radius they imply "
                         f"scatters by {100 * scatter:.0f} % about {radius:.3g} m")
    return LogInspection(source=log.source, format=log.format, channels=tuple(channels),
                         notes=tuple(notes), idle_speed=log.idle_speed, pulls=log.pulls,
                         rolls=log.rolls, run=log.pull, implied_radius=radius)
