"""A grid of designs, every combination of the values of some vehicle inputs
(:class:`DesignGrid`, at most :data:`MAX_DESIGNS`), checked once and run a
chunk at a time (:func:`sweep_grid`): the memory of a chunk whatever the
size of the grid, and an interruption (Ctrl-C) heard within a chunk's work.
:class:`SweepTally` keeps what the text of a streamed sweep needs."""

from __future__ import annotations

import contextlib
import itertools
import math
from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.sweep import SweepResult
from cvtsim.errors import ParameterError
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.run import CANNOT_START, FRONT_LIFT, BatchSummary
from cvtsim.simulate import default_solver, simulate_batch

#: Most designs one grid may hold, as a tuning study's
#: (:data:`cvtsim.io.studyfile.MAX_DESIGNS`).
MAX_DESIGNS = 10_000_000

#: Why :data:`MAX_DESIGNS`, for the message that refuses a larger grid.
MAX_DESIGNS_REASON = ("a design takes 0.1 ms to 1 ms with the exact solver and more with "
                      "the stepping one: ten million are hours of work")

#: Designs a worker takes at a time (the exact solver's batch threshold,
#: :attr:`cvtsim.model.accuracy.Accuracy.process_min`): a fraction of a second
#: of work, so that Ctrl-C stops a sweep within about that, whatever its size.
SHARE = DEFAULT_ACCURACY.process_min


class DesignGrid:
    """Every combination of ``axes`` (input name -> values, the first key
    varying slowest), one design a combination, numbered in that order.

    >>> grid = DesignGrid({"gearbox_ratio": [7.0, 8.0], "mass": [220.0, 250.0, 280.0]})
    >>> len(grid), grid.designs(slice(2, 4))
    (6, {'gearbox_ratio': array([7., 8.]), 'mass': array([280., 220.])})

    Raises :class:`ParameterError` (field ``designs``) for no axes, an
    empty one, or more than :data:`MAX_DESIGNS` designs.
    """

    def __init__(self, axes: dict):
        self.axes = {name: np.asarray(values, dtype=float).ravel()
                     for name, values in axes.items()}
        if not self.axes or any(v.size == 0 for v in self.axes.values()):
            raise ParameterError("designs", None, "give at least one value of every input "
                                 "that varies")
        self.shape = tuple(v.size for v in self.axes.values())
        self.size = math.prod(self.shape)
        if self.size > MAX_DESIGNS:
            raise ParameterError(
                "designs", f"{self.size:,} designs ("
                + " x ".join(f"{n} {name}" for name, n in zip(self.axes, self.shape)) + ")",
                f"a sweep may hold at most {MAX_DESIGNS:,} designs ({MAX_DESIGNS_REASON}); "
                "take fewer values")

    def __len__(self) -> int:
        return self.size

    def designs(self, rows: slice = slice(None)) -> dict:
        """The designs numbered ``rows`` as ``{input: array}``, as
        :func:`cvtsim.simulate.simulate_batch` takes them."""
        start, stop, step = rows.indices(self.size)
        index = np.unravel_index(np.arange(start, stop, step), self.shape)
        return {name: values[i] for (name, values), i in zip(self.axes.items(), index)}

    def row(self, index: dict) -> int:
        """The number of the first design with the axes' entries ``index``
        (input -> position in its axis; the others at their first value)."""
        return int(np.ravel_multi_index(tuple(index.get(name, 0) for name in self.axes),
                                        self.shape))

    def check(self, vehicle: Vehicle) -> None:
        """Check every design as a vehicle, once a combination of the inputs
        other than the gearbox ratio (as :func:`cvtsim.simulate.designs_of`
        does for a batch): the first bad design raises
        :class:`ParameterError` naming the input, the value and the design's
        row."""
        for name, values in self.axes.items():
            bad = np.nonzero(~np.isfinite(values))[0]
            if bad.size:
                raise ParameterError(name, float(values[bad[0]]), "must be a finite number "
                                     f"(design row {self.row({name: int(bad[0])})})")
        ratios = self.axes.get("gearbox_ratio")
        if ratios is not None and (ratios <= 0).any():
            i = int(np.nonzero(ratios <= 0)[0][0])
            raise ParameterError("gearbox_ratio", float(ratios[i]), "must be greater than "
                                 f"zero (design row {self.row({'gearbox_ratio': i})})")
        others = [name for name in self.axes if name != "gearbox_ratio"]
        positions = itertools.product(*(range(self.axes[name].size) for name in others))
        for index in positions:
            inputs = {name: float(self.axes[name][i]) for name, i in zip(others, index)}
            try:
                vehicle.replace(**inputs)
            except ParameterError as error:
                row = self.row(dict(zip(others, index)))
                raise ParameterError(error.field, error.value,
                                     f"{error.allowed} (design row {row})") from None


def sweep_grid(vehicle: Vehicle, grid: DesignGrid, settings: RunSettings | None = None,
               solver: str | None = None, *, executor=None, scheduler=None, progress=None):
    """Run every design of ``grid`` (checked first, :meth:`DesignGrid.check`),
    yielding a :class:`~cvtsim.analysis.sweep.SweepResult` a chunk, in the
    grid's order: :data:`SHARE` designs a worker of the executor (``executor``,
    or a dask ``scheduler``'s address; default this process, see
    :func:`cvtsim.solvers.executor.get_executor`). ``progress``, if given, is
    called with the number of designs finished so far. A design's figures are
    those of a sweep of the whole grid in one batch, to the last bits."""
    from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

    settings = settings or RunSettings()
    solver = solver or default_solver()
    grid.check(vehicle)
    given = executor is not None and scheduler is None
    with contextlib.nullcontext(executor) if given else get_executor(
            scheduler=scheduler) as pool:
        chunk = SHARE * max(1, pool.parallelism)
        for start in range(0, grid.size, chunk):
            rows = slice(start, min(start + chunk, grid.size))
            batch = simulate_batch(vehicle, grid.designs(rows), settings, solver,
                                   executor=pool, checked=True)
            if progress is not None:
                progress(rows.stop)
            yield SweepResult.from_batch(batch, vehicle, settings, solver)


def collect(parts, vehicle: Vehicle, settings: RunSettings, solver: str) -> SweepResult:
    """The chunks of :func:`sweep_grid` as one :class:`~cvtsim.analysis.sweep.SweepResult`."""
    parts = list(parts)
    if len(parts) == 1:
        return parts[0]
    return SweepResult.from_batch(BatchSummary.concatenate(parts), vehicle, settings, solver)


@dataclass
class SweepTally:
    """What the text of a sweep needs, kept chunk by chunk (:meth:`add`):
    the number of designs, the least-time design (a one-row sweep; the first
    of equal times, as :meth:`SweepResult.best`) and the gearbox ratios at
    which the car cannot start (how many, the least and the greatest)."""

    count: int = 0
    best: SweepResult | None = None
    stuck: int = 0
    stuck_low: float = math.inf
    stuck_high: float = -math.inf
    lifted: int = 0  #: ratios at which the front wheels lift (the run ends there)
    lifted_low: float = math.inf
    lifted_high: float = -math.inf

    def add(self, part: SweepResult) -> None:
        self.count += len(part)
        k = part.best()
        if k is not None and (self.best is None or
                              part.traversal_time[k] < self.best.traversal_time[0]):
            self.best = part.take(k)
        stuck = np.asarray(part.gearbox_ratio)[np.asarray(part.status) == CANNOT_START]
        if stuck.size:
            self.stuck += stuck.size
            self.stuck_low = min(self.stuck_low, float(stuck.min()))
            self.stuck_high = max(self.stuck_high, float(stuck.max()))
        lifted = np.asarray(part.gearbox_ratio)[np.asarray(part.status) == FRONT_LIFT]
        if lifted.size:
            self.lifted += lifted.size
            self.lifted_low = min(self.lifted_low, float(lifted.min()))
            self.lifted_high = max(self.lifted_high, float(lifted.max()))

    @classmethod
    def of(cls, result: SweepResult) -> "SweepTally":
        """The tally of a whole sweep."""
        tally = cls()
        tally.add(result)
        return tally
