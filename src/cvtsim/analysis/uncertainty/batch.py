"""Every design run on every sample of the uncertain inputs, as one batch
shared out through the executor (:mod:`cvtsim.solvers.executor`: local
processes, or a ``dask.distributed`` cluster), each chunk of designs reduced
to its per-design statistics where it ran (:func:`cvtsim.analysis.uncertainty.stats.reduce_rows`):
no table of samples x designs is kept beyond one chunk.

An event is an :class:`EventCase`: the vehicle on the event's road, its run
settings and its metric. A chunk's runs are those of
:func:`cvtsim.simulate.simulate_batch` (or of the sled pull's batch), row by
row the figures of single runs with the design's and the sample's inputs set.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from cvtsim.analysis.uncertainty.stats import reduce_rows
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings, Vehicle

#: The most runs (designs x samples) of one chunk: its tables' memory.
CHUNK_RUNS = 20_000


@dataclass(frozen=True)
class EventCase:
    """An event for the batch: the vehicle on its road, the settings, the
    metric (``traversal_time``, ``top_speed`` or, for the sled, the
    ``distance_pulled``), whether more is better, and whether a run that
    ends without reaching the distance still finished it (top speed)."""

    kind: str
    vehicle: Vehicle
    settings: RunSettings
    metric: str = "traversal_time"
    larger_is_better: bool = False
    sled: bool = False
    fixed: dict = field(default_factory=dict)  #: inputs set on every row (the sled's hitch)


@dataclass(frozen=True)
class DesignStats:
    """The designs' statistics over the samples: ``designs`` (input ->
    array), ``columns`` (statistic -> array, one entry a design; see
    :func:`cvtsim.analysis.uncertainty.stats.reduce_rows`) and, when asked
    for (a few designs only), ``runs``: every sample's figures (``metric``,
    ``slip``, ``completed``, ``cannot_start`` by event, ``score``, ``valid``;
    designs x samples)."""

    designs: dict
    columns: dict
    runs: dict | None = None

    def __len__(self):
        return len(next(iter(self.columns.values())))

    def row(self, k: int) -> dict:
        return {name: float(v[k]) for name, v in self.columns.items()}

    @classmethod
    def concatenate(cls, parts) -> "DesignStats":
        def join(dicts):
            return {k: np.concatenate([d[k] for d in dicts]) for k in dicts[0]}

        runs = None
        if parts[0].runs is not None:
            runs = {}
            for key, value in parts[0].runs.items():
                runs[key] = (join([p.runs[key] for p in parts]) if isinstance(value, dict)
                             else np.concatenate([p.runs[key] for p in parts]))
        return cls(join([p.designs for p in parts]), join([p.columns for p in parts]), runs)


def run_chunk(cases, samples: dict, scorer, options: dict, keep: bool, piece) -> DesignStats:
    """One chunk: ``piece`` is ``(designs, valid)``, ``c`` designs (input ->
    array) and which of their samples are vehicles (c x n); every design
    runs on every sample in each event, in this process."""
    from cvtsim.analysis.events.sled_batch import sled_pull_batch  # noqa: PLC0415
    from cvtsim.results.run import CANNOT_START, COMPLETED  # noqa: PLC0415
    from cvtsim.simulate import simulate_batch  # noqa: PLC0415
    from cvtsim.solvers.executor import SerialExecutor  # noqa: PLC0415

    designs, valid = piece
    c = len(next(iter(designs.values())))
    n = len(next(iter(samples.values())))
    rows = {k: np.repeat(np.asarray(v, dtype=float), n) for k, v in designs.items()}
    rows.update({k: np.tile(np.asarray(v, dtype=float), c) for k, v in samples.items()})
    ok = np.nonzero(valid.reshape(-1))[0]
    took = {k: v[ok] for k, v in rows.items()}
    metrics, slips, completed, cannot = {}, {}, {}, {}
    for case in cases:
        metric, slip = np.full(c * n, np.nan), np.zeros(c * n, bool)
        done, stuck = np.zeros(c * n, bool), np.zeros(c * n, bool)
        if ok.size and case.sled:
            pull = sled_pull_batch(case.vehicle, dict(took, **{
                k: np.full(ok.size, v) for k, v in case.fixed.items()}), case.settings)
            metric[ok], slip[ok] = pull.distance_pulled, pull.wheel_slip
            stuck[ok] = pull.cannot_start
            done[ok] = ~np.asarray(pull.cannot_start)
        elif ok.size:
            batch = simulate_batch(case.vehicle, took, case.settings,
                                   executor=SerialExecutor(), checked=True)
            status = np.asarray(batch.status)
            metric[ok] = getattr(batch, case.metric)
            slip[ok], stuck[ok] = batch.wheel_slip, status == CANNOT_START
            done[ok] = (status != CANNOT_START) if case.metric == "top_speed" \
                else status == COMPLETED
        shape = (c, n)
        metrics[case.kind], slips[case.kind] = metric.reshape(shape), slip.reshape(shape)
        completed[case.kind], cannot[case.kind] = done.reshape(shape), stuck.reshape(shape)
    score = None if scorer is None else scorer(metrics, completed)
    if score is not None:
        score = np.where(valid, score, np.nan)
    larger = {case.kind: case.larger_is_better for case in cases}
    columns = reduce_rows(metrics, slips, completed, cannot, valid, larger, score, **options)
    runs = None
    if keep:
        runs = {"metric": metrics, "slip": slips, "completed": completed,
                "cannot_start": cannot, "valid": valid}
        runs["score"] = np.full((c, n), np.nan) if score is None else score
    return DesignStats(dict(designs), columns, runs)


def sample_validity(cases, designs: dict, samples: dict, executor=None, workers=None):
    """Which samples make a vehicle with each design (designs x samples,
    bool): each distinct combination of the design inputs other than the
    gearbox ratio, with every sample, on every event's road, checked as a
    vehicle (the others cannot be run, and are left out of the statistics)."""
    n_d = len(next(iter(designs.values())))
    n_s = len(next(iter(samples.values())))
    others = [k for k in designs if k != "gearbox_ratio"]
    if others:
        table = np.stack([np.asarray(designs[k], dtype=float) for k in others], axis=1)
        unique, inverse = np.unique(table, axis=0, return_inverse=True)
        inverse = np.asarray(inverse).reshape(-1)
    else:
        unique, inverse = np.zeros((1, 0)), np.zeros(n_d, dtype=int)
    cars = []
    for case in cases:
        if not any(case.vehicle == car for car in cars):
            cars.append(case.vehicle)
    check = functools.partial(_valid_share, tuple(cars), tuple(others), samples)
    if len(unique) * n_s * len(cars) >= 8192 or executor is not None:
        from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

        pool = get_executor(executor, workers=workers)
        step = max(1, -(-len(unique) // max(1, pool.parallelism)))
        table = np.concatenate(pool.map(check, [unique[i:i + step] for i in
                                                range(0, len(unique), step)]))
    else:
        table = check(unique)
    return table[inverse]


def _valid_share(cars, names, samples, rows) -> np.ndarray:
    """For each row of design values of ``names``, which samples make a
    vehicle of every one of ``cars``."""
    n_s = len(next(iter(samples.values())))
    out = np.ones((len(rows), n_s), dtype=bool)
    for r, row in enumerate(rows):
        design = dict(zip(names, (float(x) for x in row)))
        for j in range(n_s):
            values = dict(design, **{k: float(v[j]) for k, v in samples.items()})
            for car in cars:
                try:
                    car.replace(**values)
                except ParameterError:
                    out[r, j] = False
                    break
    return out


def run_designs(cases, designs: dict, samples: dict, *, scorer=None, levels=(10.0, 50.0, 90.0),
                confidence: float = 0.95, method: str = "wilson", executor=None,
                workers: int | None = None, keep: bool = False, progress=None,
                chunk_runs: int = CHUNK_RUNS) -> DesignStats:
    """Every design (input -> array) on every sample (input -> array) in each
    event of ``cases``: the per-design statistics (:class:`DesignStats`),
    reduced chunk by chunk where each chunk runs. ``scorer(metrics,
    completed)`` (picklable), if given, turns a chunk's metrics (event ->
    designs x samples) into each run's score. ``keep`` keeps every sample's
    figures too (for a few designs). ``progress(done, total)`` follows the
    designs. A chunk holds at most ``chunk_runs`` runs (at least one design)."""
    from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

    designs = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in designs.items()}
    samples = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in samples.items()}
    n_d = len(next(iter(designs.values())))
    n_s = len(next(iter(samples.values())))
    pool = get_executor(executor, workers=workers)
    try:
        shared = executor is not None or n_d * n_s > chunk_runs
        valid = sample_validity(cases, designs, samples, pool if shared else None)
        width = max(1, pool.parallelism) if shared else 1
        per = max(1, min(chunk_runs // max(n_s, 1), -(-n_d // width)))
        options = {"levels": tuple(levels), "confidence": confidence, "method": method}
        fn = functools.partial(run_chunk, tuple(cases), samples, scorer, options, keep)
        pieces = [({k: v[s:s + per] for k, v in designs.items()}, valid[s:s + per])
                  for s in range(0, n_d, per)]
        parts, group = [], 4 * width
        for start in range(0, len(pieces), group):
            batch = pieces[start:start + group]
            parts += pool.map(fn, batch) if shared else [fn(p) for p in batch]
            if progress is not None:
                progress(min(n_d, (start + len(batch)) * per), n_d)
    finally:
        if pool is not executor:
            pool.close()
    return DesignStats.concatenate(parts)


__all__ = ["CHUNK_RUNS", "DesignStats", "EventCase", "run_designs", "sample_validity"]
