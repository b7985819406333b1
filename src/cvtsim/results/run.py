"""Results of a run: a summary and the time series, exportable to CSV and JSON.

Plotting goes through :mod:`cvtsim.viz.plots`, imported only when ``plot`` is
called, so the model and the solvers never import matplotlib.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Column, Exportable, flag_cell, text_cell

#: Time-series columns: nomenclature name and unit, in CSV order.
SERIES_COLUMNS = (
    ("time", "s"),
    ("distance", "m"),
    ("speed", "m/s"),
    ("wheel_speed", "m/s"),
    ("acceleration", "m/s^2"),
    ("phase", "-"),
    ("engine_speed", "rpm"),
    ("cvt_ratio", "-"),
    ("overall_ratio", "-"),
    ("tractive_force", "N"),
    ("tyre_force", "N"),
    ("drag_force", "N"),
    ("rolling_resistance_force", "N"),
    ("grade_force", "N"),
    ("hitch_force", "N"),
    ("rear_axle_load", "N"),
    ("traction_limit", "m/s^2"),
    ("wheel_slip", "-"),
)

COMPLETED = "completed"
CANNOT_START = "cannot_start"
DISTANCE_NOT_COVERED = "distance_not_covered"
#: The run ended where the front wheels lift (eq 1's front axle load at zero).
FRONT_LIFT = "front_lift"


@dataclass(frozen=True)
class PhaseSpan:
    """When and where a phase began and ended (the vehicle speed at each end)."""

    name: str
    start_time: float
    end_time: float
    start_distance: float
    end_distance: float
    start_speed: float
    end_speed: float


@dataclass(frozen=True)
class SlipSpan:
    """An interval in which the driven tyres slid."""

    start_time: float
    end_time: float
    start_distance: float
    end_distance: float
    start_speed: float
    end_speed: float


@dataclass(frozen=True)
class ClutchLock:
    """Where the clutch locked in a launch from parts (``clutch_model =
    "parts"``, docs/cvt-parts.md): the time [s], distance [m], vehicle speed
    [m/s] and engine speed [rpm] there, the flare speed [rpm] (eq K3), and
    the engine's work and the clutch's slip heat up to there [J]."""

    time: float
    distance: float
    speed: float
    engine_speed: float
    flare_speed: float
    engine_work: float
    slip_heat: float


@dataclass(frozen=True)
class RunResult(Exportable):
    """One simulated run. Times [s], distances [m], speeds [m/s].

    ``traversal_time`` and ``speed_at_distance`` are ``None`` when the run
    did not cover ``settings.distance`` (``status`` and ``message`` say why:
    ``"cannot_start"``, ``"distance_not_covered"`` within ``max_time``, or
    ``"front_lift"``, the run ended where the front wheels lift, even past
    the distance: it does not complete);
    ``time_to_top_speed`` and ``distance_to_top_speed`` are ``None`` when the
    top speed is only approached (the resistances balance the drive there).
    """

    vehicle: Vehicle
    gearbox_ratio: float
    settings: RunSettings
    solver: str
    status: str
    message: str
    traversal_time: float | None
    speed_at_distance: float | None
    top_speed: float
    #: "governor", "resistance" (eq 15 falls to zero: drag, rolling, grade and
    #: hitch balance the drive), "phase_boundary" (held where eq 15 jumps to
    #: zero or below) or "none" (cannot start)
    top_speed_limit: str
    time_to_top_speed: float | None
    distance_to_top_speed: float | None
    wheel_slip: bool
    slip_time: float
    slips: tuple[SlipSpan, ...]
    phases: tuple[PhaseSpan, ...]
    series: dict = field(repr=False, compare=False)
    #: where the clutch locked, in a launch from parts (else None)
    clutch_lock: ClutchLock | None = None

    @property
    def completed(self) -> bool:
        return self.status == COMPLETED

    def __repr__(self) -> str:
        def s(value, unit):
            return "None" if value is None else f"{value:.6g} {unit}"

        return (f"RunResult(gearbox_ratio={self.gearbox_ratio:.6g}, solver={self.solver!r}, "
                f"status={self.status!r}, traversal_time={s(self.traversal_time, 's')}, "
                f"top_speed={s(self.top_speed, 'm/s')} ({self.top_speed_limit}), "
                f"wheel_slip={self.wheel_slip}, phases={len(self.phases)}, "
                f"series={len(self.series.get('time', ()))} rows)")

    def summary(self) -> dict:
        """The run's figures as plain JSON-ready values."""
        return {
            "gearbox_ratio": self.gearbox_ratio,
            "solver": self.solver,
            "status": self.status,
            "message": self.message,
            "distance": self.settings.distance,
            "time_step": self.settings.time_step if self.solver == "stepping" else None,
            "traversal_time": self.traversal_time,
            "speed_at_distance": self.speed_at_distance,
            "top_speed": self.top_speed,
            "top_speed_limit": self.top_speed_limit,
            "time_to_top_speed": self.time_to_top_speed,
            "distance_to_top_speed": self.distance_to_top_speed,
            "wheel_slip": self.wheel_slip,
            "slip_time": self.slip_time,
            "slips": [vars(s) for s in self.slips],
            "phases": [vars(p) for p in self.phases],
        } | ({} if self.clutch_lock is None else {"clutch_lock": vars(self.clutch_lock)})

    def json_data(self) -> dict:
        return self.summary()

    def table(self) -> list[Column]:
        """The time series, one row a step (the CSV's and the DataFrame's
        columns, :data:`SERIES_COLUMNS`), phases by name."""
        from cvtsim.physics.cvt import PHASES  # noqa: PLC0415

        columns = []
        for name, unit in SERIES_COLUMNS:
            values = self.series[name]
            if name == "phase":
                columns.append(Column(name, unit, [PHASES[int(p)] for p in values], text_cell))
            elif name == "wheel_slip":
                columns.append(Column(name, unit, np.asarray(values).astype(bool), flag_cell))
            else:
                columns.append(Column(name, unit, np.asarray(values, dtype=float)))
        return columns

    def plot(self, kind: str = "overview", **kwargs):
        """Draw the run with :func:`cvtsim.viz.plots.plot_run` and return the
        matplotlib Figure (as every result's ``plot`` does): the four paper
        figures for ``"overview"``, else the one ``kind``."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_run(self, kind=kind, **kwargs))








@dataclass(frozen=True)
class BatchSummary:
    """The summary figures of a batch of runs, one array entry a design.

    Times [s], distances [m], speeds [m/s]; NaN where a figure does not
    exist (a run that does not cover the distance, a top speed only
    approached). ``status`` holds each run's status string,
    ``top_speed_limit`` what limits each top speed, and ``inputs`` the
    inputs that vary from design to design (name -> array), the gearbox
    ratio always among them.
    """

    gearbox_ratio: np.ndarray
    traversal_time: np.ndarray
    speed_at_distance: np.ndarray
    top_speed: np.ndarray
    time_to_top_speed: np.ndarray
    distance_to_top_speed: np.ndarray
    wheel_slip: np.ndarray
    slip_time: np.ndarray
    status: np.ndarray
    top_speed_limit: np.ndarray | None = None
    inputs: dict = field(default_factory=dict)

    @classmethod
    def from_runs(cls, ratios, runs, inputs: dict | None = None) -> "BatchSummary":
        """The summary of single runs (one :class:`RunResult` a design)."""
        def col(name):
            return np.array([np.nan if getattr(r, name) is None else getattr(r, name)
                             for r in runs], dtype=float)

        ratios = np.asarray(ratios, dtype=float)
        return cls(
            gearbox_ratio=ratios,
            traversal_time=col("traversal_time"),
            speed_at_distance=col("speed_at_distance"),
            top_speed=col("top_speed"),
            time_to_top_speed=col("time_to_top_speed"),
            distance_to_top_speed=col("distance_to_top_speed"),
            wheel_slip=np.array([r.wheel_slip for r in runs], dtype=bool),
            slip_time=col("slip_time"),
            status=np.array([r.status for r in runs], dtype=object),
            top_speed_limit=np.array([r.top_speed_limit for r in runs], dtype=object),
            inputs=dict(inputs or {"gearbox_ratio": ratios}),
        )

    def __len__(self):
        return len(self.gearbox_ratio)

    @classmethod
    def concatenate(cls, parts) -> "BatchSummary":
        """The batches ``parts`` one after the other."""
        parts = list(parts)
        values = {}
        for f in dataclasses.fields(cls):
            if f.name == "inputs":
                values["inputs"] = {k: np.concatenate([p.inputs[k] for p in parts])
                                    for k in parts[0].inputs}
            elif getattr(parts[0], f.name) is None:
                values[f.name] = None
            else:
                values[f.name] = np.concatenate([getattr(p, f.name) for p in parts])
        return cls(**values)

    def columns(self) -> dict:
        """Every per-design column by name: the varied inputs first, then the
        figures."""
        out = {name: value for name, value in self.inputs.items()}
        for f in dataclasses.fields(self):
            if f.name in ("inputs",) or f.name in out:
                continue
            value = getattr(self, f.name)
            if value is not None:
                out[f.name] = value
        return out

