"""Sweeps: one run per gearbox ratio (or per design), each run's summary
figures tabulated (:func:`sweep`, :class:`SweepResult`), exportable to CSV,
JSON and pandas and plotted through :mod:`cvtsim.viz.plots` (imported only
when ``plot`` is called)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from cvtsim.analysis.ratios import as_ratios
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Column, Exportable, flag_cell, number_cell, text_cell
from cvtsim.results.run import BatchSummary
from cvtsim.simulate import default_solver, simulate_batch

#: Columns of a sweep: nomenclature name and unit, in CSV order.
SWEEP_COLUMNS = (
    ("gearbox_ratio", "-"),
    ("traversal_time", "s"),
    ("speed_at_distance", "m/s"),
    ("top_speed", "m/s"),
    ("time_to_top_speed", "s"),
    ("distance_to_top_speed", "m"),
    ("wheel_slip", "-"),
    ("slip_time", "s"),
    ("status", "-"),
)


@dataclass(frozen=True)
class SweepResult(BatchSummary, Exportable):
    """The summary figures of one run per gearbox ratio (the arrays of
    :class:`~cvtsim.results.run.BatchSummary`, one entry a ratio), with the
    vehicle, run settings and solver they came from. Times [s], distances [m],
    speeds [m/s]; NaN where a figure does not exist (a run that does not cover
    the distance; a top speed only approached)."""

    vehicle: Vehicle = field(default=None, repr=False)
    settings: RunSettings = field(default=None, repr=False)
    solver: str = "stepping"

    json_rows = "runs"  # (not a field: one run a line in to_json)

    @classmethod
    def from_batch(cls, batch: BatchSummary, vehicle, settings, solver) -> "SweepResult":
        values = {f.name: getattr(batch, f.name) for f in fields(BatchSummary)}
        return cls(**values, vehicle=vehicle, settings=settings, solver=solver)

    def __len__(self):
        return len(self.gearbox_ratio)

    def take(self, index) -> "SweepResult":
        """The designs at ``index`` (a position, a slice or positions), as a sweep."""
        rows = np.atleast_1d(np.arange(len(self))[index])
        values = {f.name: None if getattr(self, f.name) is None else
                  np.asarray(getattr(self, f.name))[rows] for f in fields(BatchSummary)
                  if f.name != "inputs"}
        inputs = {k: np.asarray(v)[rows] for k, v in self.inputs.items()}
        return SweepResult(**values, inputs=inputs, vehicle=self.vehicle,
                           settings=self.settings, solver=self.solver)

    def varied(self) -> tuple[str, ...]:
        """The inputs the sweep varied besides the gearbox ratio, in order."""
        return tuple(k for k in self.inputs if k != "gearbox_ratio")

    def headings(self) -> tuple[tuple[str, str], ...]:
        """(name, unit) of each column: the varied inputs (by their vehicle
        file keys), then :data:`SWEEP_COLUMNS`."""
        from cvtsim.params.fields import field_info  # noqa: PLC0415

        return tuple((k, field_info(k).unit) for k in self.varied()) + SWEEP_COLUMNS

    def columns(self) -> dict:
        """Every column by its name (see :meth:`headings`)."""
        out = {name: self.inputs[name] for name in self.varied()}
        out.update((name, getattr(self, name)) for name, _ in SWEEP_COLUMNS)
        return out

    def rows(self) -> list[dict]:
        """One dict a design, JSON-ready (``None`` where a figure does not
        exist; engine speeds keyed ``_rpm``, as in the vehicle's JSON)."""
        from cvtsim.params.metadata import ENGINE_SPEED_FIELDS  # noqa: PLC0415

        cols = self.columns()
        keys = [name + "_rpm" if name in ENGINE_SPEED_FIELDS else name
                for name, _ in self.headings()]
        # Column by column (numpy's tolist, NaN and infinity as None): a
        # sweep of 10,000 designs is written in milliseconds.
        lists = []
        for name, _ in self.headings():
            col = np.asarray(cols[name])
            values = col.tolist()
            if col.dtype.kind == "f":
                bad = ~np.isfinite(col)
                if bad.any():
                    for k in np.nonzero(bad)[0].tolist():
                        values[k] = None
            lists.append(values)
        return [dict(zip(keys, row)) for row in zip(*lists)]

    def json_data(self) -> dict:
        """The solver, distance and time step, then :meth:`rows` as ``runs``
        (:meth:`to_json` writes one run a line, each compactly, which keeps a
        large sweep fast to write)."""
        return {
            "solver": self.solver,
            "distance": self.settings.distance,
            "time_step": self.settings.time_step if self.solver == "stepping" else None,
            "runs": self.rows(),
        }

    def table(self) -> list[Column]:
        """One row a ratio, the columns of :meth:`headings`; empty CSV cells
        (NaN in the DataFrame) where a figure does not exist."""
        cells = {"wheel_slip": flag_cell, "status": text_cell}
        cols = self.columns()
        return [Column(name, unit, np.asarray(cols[name]), cells.get(name, number_cell))
                for name, unit in self.headings()]

    def best(self) -> int | None:
        """Index of the least traversal time, or None if no run covered the distance."""
        times = np.where(np.isfinite(self.traversal_time), self.traversal_time, np.inf)
        if not np.any(np.isfinite(times)):
            return None
        return int(np.argmin(times))

    def plot(self, **kwargs):
        """Draw with :func:`cvtsim.viz.plots.plot_sweep`; returns the Figure."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_sweep(self, **kwargs))


def sweep(vehicle: Vehicle, ratios=None, settings: RunSettings | None = None,
          solver: str | None = None, progress=None, designs: dict | None = None,
          executor=None, scheduler=None) -> SweepResult:
    """Run ``vehicle`` at every gearbox ratio in ``ratios`` (text as for
    :func:`cvtsim.analysis.ratios.parse_ratios`, or numbers), or at every design of ``designs``
    (input name -> array, as :func:`cvtsim.simulate.simulate_batch` takes
    them; ``ratios`` then adds the gearbox ratio to them).

    ``progress``, if given, is called with the number of runs finished so far;
    a large batch runs through ``executor`` (or a dask ``scheduler``'s
    address), see :func:`cvtsim.solvers.executor.get_executor`.
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    designs = dict(designs or {})
    if ratios is not None:
        designs["gearbox_ratio"] = as_ratios(ratios)
    if not designs:
        raise ParameterError("ratios", None, "give the gearbox ratios or the designs to run")
    if scheduler is not None:
        from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

        with get_executor(scheduler=scheduler) as cluster:
            batch = simulate_batch(vehicle, designs, settings, solver, progress=progress,
                                   executor=cluster)
    else:
        batch = simulate_batch(vehicle, designs, settings, solver, progress=progress,
                               executor=executor)
    return SweepResult.from_batch(batch, vehicle, settings, solver)
