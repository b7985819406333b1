"""Tuning studies' designs evaluated and scored: every design of a batch run in
each of the study's events, the feasibility rules, the points and the score,
and the Pareto front (the search itself is :mod:`cvtsim.analysis.tuning.tune`).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.io import studyparts
from cvtsim.io.studyfile import Event, Study

# -- evaluating designs -----------------------------------------------------------------

@dataclass
class Evaluation:
    """The designs ``inputs`` (name -> array) through every event of a study."""

    inputs: dict
    metrics: dict
    wheel_slip: dict
    completed: dict
    extras: dict
    feasible: np.ndarray
    violation: np.ndarray

    def __len__(self):
        return len(self.feasible)

    @classmethod
    def concatenate(cls, parts) -> "Evaluation":
        def join(name):
            return {k: np.concatenate([getattr(p, name)[k] for p in parts])
                    for k in getattr(parts[0], name)}
        return cls(join("inputs"), join("metrics"), join("wheel_slip"), join("completed"),
                   join("extras"), np.concatenate([p.feasible for p in parts]),
                   np.concatenate([p.violation for p in parts]))


def metric_name(event: Event) -> str:
    """An event's metric as a column names it: ``acceleration_traversal_time``,
    ``hill_climb_time``, ``sled_pull_distance_pulled``, ``top_speed``."""
    return event.kind if event.metric == event.kind else f"{event.kind}_{event.metric}"


def event_settings(study: Study, event: Event):
    """The run settings of ``event``: the vehicle file's, at the event's distance."""
    if event.distance is None:
        return study.settings
    return dataclasses.replace(study.settings, distance=event.distance)


def _valid_rows(study: Study, columns: dict, n: int, workers=None, executor=None) -> np.ndarray:
    """Why each design is invalid (a message) or "" : a vehicle's own checks
    (one per distinct combination of the inputs other than the ratio, on
    each event's road; shared over the workers when there are many) and the
    study's input constraints."""
    why = np.full(n, "", dtype=object)
    vehicle = study.vehicle
    others = [k for k in columns if k != "gearbox_ratio"]
    if others:
        table = np.stack([columns[k] for k in others], axis=1)
        unique, inverse = np.unique(table, axis=0, return_inverse=True)
        inverse = np.asarray(inverse).reshape(-1)
        roads = list({tuple(sorted(e.road.items())): e.road for e in study.events}.values())
        check = functools.partial(_check_share, vehicle, others, roads)
        if len(unique) * len(roads) >= VALIDATE_PARALLEL:
            from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

            pool = get_executor(executor, workers=workers)
            step = -(-len(unique) // max(1, pool.parallelism))
            messages = [m for part in pool.map(check, [unique[i:i + step] for i in
                                                       range(0, len(unique), step)])
                        for m in part]
        else:
            messages = check(unique)
        for u in np.nonzero(np.asarray(messages, dtype=object) != "")[0]:
            why[inverse == u] = messages[u]
    c = study.constraints

    def col(name):
        return columns.get(name, np.full(n, getattr(vehicle, name)))
    if c.engagement_above_idle is not None:
        bad = col("engagement_speed") < col("idle_speed") + c.engagement_above_idle
        why[bad & (why == "")] = (f"engagement_speed below idle_speed + "
                                  f"{c.engagement_above_idle:g} rpm")
    if c.shift_below_governed is not None:
        bad = col("shift_speed") > col("governed_speed") - c.shift_below_governed
        why[bad & (why == "")] = (f"shift_speed above governed_speed - "
                                  f"{c.shift_below_governed:g} rpm")
    return why


#: Vehicle checks (distinct combinations x roads) from which they are shared
#: over the workers: each takes a few hundred microseconds.
VALIDATE_PARALLEL = 4096


def _check_share(vehicle, names, roads, rows) -> list:
    """For each row of values of ``names``, "" or why no vehicle has them
    (on any of ``roads``)."""
    out = []
    for row in rows:
        values = dict(zip(names, (float(x) for x in row)))
        message = ""
        for road in roads:
            try:
                car = vehicle.replace(**values, **road)
                if studyparts.uses_parts(car):  # this design's shift curve (fold_shift)
                    from cvtsim.model.model import Model  # noqa: PLC0415

                    Model.of(car)
            except ParameterError as error:
                message = f"invalid: {error}"
                break
        out.append(message)
    return out


def slips_from_rest(vehicle, columns: dict, workers=None, executor=None) -> np.ndarray:
    """Whether each design's run from rest spins its tyres (the root
    scanner's slip onset, :func:`cvtsim.model.limits.scan`, as the solvers find it
    before they integrate the slide), without running it; ``columns`` as for
    :func:`evaluate`, every row a valid vehicle."""
    from cvtsim.model.accuracy import DEFAULT_ACCURACY  # noqa: PLC0415

    n = len(next(iter(columns.values())))
    step = DEFAULT_ACCURACY.chunk
    if n >= DEFAULT_ACCURACY.process_min or executor is not None:
        from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

        pool = get_executor(executor, workers=workers)
        # Shares of at most a chunk, at least one a worker.
        step = min(step, -(-n // max(1, pool.parallelism)))
        pieces = [{k: v[s:s + step] for k, v in columns.items()} for s in range(0, n, step)]
        return np.concatenate(pool.map(functools.partial(_slips_share, vehicle), pieces))
    return _slips_share(vehicle, columns)


def _slips_share(vehicle, columns: dict) -> np.ndarray:
    """:func:`slips_from_rest` of some designs, in this process."""
    from cvtsim.model.limits import scan  # noqa: PLC0415
    from cvtsim.model.model import Model  # noqa: PLC0415

    model = Model.of(vehicle, designs=columns)
    return ~np.isnan(scan(model, np.zeros(len(model)))[2])


def evaluate(study: Study, inputs: dict, progress=None, workers=None,
             executor=None, screen: bool = True) -> Evaluation:
    """Every event of ``study`` for the designs ``inputs`` (``{name: 1-d
    array}``, one entry a design; inputs not named keep the vehicle's
    values). One batch an event, every input varying per row; the event's
    road (grade, hitch) set on the vehicle. ``progress(done, total)`` is
    called as pieces of the batches finish.

    With ``screen`` (the default), a design that breaks an input constraint,
    or whose tyres spin in an event the constraints forbid it (found by
    :func:`slips_from_rest`, which needs no run), is infeasible and is run in
    no event: its metrics are NaN, and its slip flags False but in the event
    that ruled it out. ``screen=False`` runs every valid design in every event.
    """
    from cvtsim.analysis.events import sled_batch  # noqa: PLC0415
    from cvtsim.simulate import simulate_batch  # noqa: PLC0415

    columns = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in inputs.items()}
    n = len(next(iter(columns.values())))
    study_columns, columns = columns, studyparts.vehicle_columns(study.vehicle, columns)
    why = _valid_rows(study, columns, n, workers, executor)
    screened = {}
    if screen:
        for kind in study.constraints.no_wheel_slip:
            event = study.event(kind)
            if event is None or event.kind == "sled_pull":
                continue  # (the sled's pull grows with distance: no scan from rest)
            ok = np.nonzero(why == "")[0]
            if ok.size == 0:
                break
            car = study.vehicle.replace(**event.road)
            slips = np.zeros(n, dtype=bool)
            slips[ok] = slips_from_rest(car, {k: v[ok] for k, v in columns.items()},
                                        workers, executor)
            why[slips] = f"wheel slip in {kind}"
            screened[kind] = slips
    ok = np.nonzero(why == "")[0]
    rows = {k: v[ok] for k, v in columns.items()}
    total = n * len(study.events)

    def tick(count, base):
        if progress is not None:
            progress(base + count, total)

    metrics, slips, completed, extras = {}, {}, {}, {}
    for k, event in enumerate(study.events):
        base = k * n + (n - ok.size)
        metric, slip, finished = np.full(n, np.nan), np.zeros(n, bool), np.zeros(n, bool)
        car = study.vehicle.replace(**event.road)
        settings = event_settings(study, event)
        if event.kind == "sled_pull":
            extras["sled_pull_stalled"] = np.zeros(n, bool)
        if event.kind == "hill_climb":
            extras["hill_climb_distance"] = np.full(n, np.nan)
        if ok.size and event.kind == "sled_pull":
            designs = dict(rows)
            designs.update({name: np.full(ok.size, value) for name, value in event.road.items()
                            if name != "grade"})
            pull = sled_batch.sled_pull_batch(car, designs, settings)
            metric[ok] = pull.distance_pulled
            slip[ok] = pull.wheel_slip
            finished[ok] = True
            extras["sled_pull_stalled"][ok] = pull.stalled
        elif ok.size:
            batch = simulate_batch(car, rows or None, settings, progress=(
                None if progress is None else (lambda c, b=base: tick(c, b))),
                workers=workers, executor=executor, checked=True)  # (_valid_rows did)
            status = np.asarray(batch.status)
            slip[ok] = batch.wheel_slip
            if event.kind == "top_speed":
                metric[ok] = batch.top_speed
                finished[ok] = status != "cannot_start"
            else:
                metric[ok] = batch.traversal_time
                finished[ok] = status == "completed"
            if event.kind == "hill_climb":
                extras["hill_climb_distance"][ok] = np.where(
                    status == "completed", settings.distance,
                    np.where(status == "cannot_start", 0.0, np.nan))
        tick(n, k * n)
        if event.kind in screened:
            slip |= screened[event.kind]
        metrics[event.kind], slips[event.kind], completed[event.kind] = metric, slip, finished
    for kind in (k for k in study.constraints.no_wheel_slip if k in slips):
        why[(why == "") & slips[kind]] = f"wheel slip in {kind}"
    return Evaluation(study_columns, metrics, slips, completed, extras, why == "", why)


# -- scoring ------------------------------------------------------------------------------

def references(study: Study, ev: Evaluation) -> dict:
    """Each event's (best, worst) metric over the feasible designs that
    finished it (None, None where none did)."""
    out = {}
    for e in study.events:
        m = ev.metrics[e.kind][ev.feasible & ev.completed[e.kind]]
        m = m[np.isfinite(m)]
        if m.size == 0:
            out[e.kind] = (None, None)
        elif e.larger_is_better:
            out[e.kind] = (float(m.max()), float(m.min()))
        else:
            out[e.kind] = (float(m.min()), float(m.max()))
    return out


def points(event: Event, metric, completed, reference, normalisation: str) -> np.ndarray:
    """An event's points as a fraction of its weight (see :data:`NORMALISATIONS`);
    0 for a design that did not finish it."""
    best, worst = reference
    metric = np.asarray(metric, dtype=float)
    if best is None:
        return np.zeros(metric.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        if normalisation == "range":
            if best == worst:
                p = np.where(metric == best, 1.0, 0.0)
            elif event.larger_is_better:
                p = (metric - worst) / (best - worst)
            else:
                p = (worst - metric) / (worst - best)
        elif event.larger_is_better:
            p = metric / best if best > 0 else np.where(metric >= best, 1.0, 0.0)
        else:
            p = best / metric
    p = np.where(np.asarray(completed, bool) & np.isfinite(p), p, 0.0)
    return np.maximum(p, 0.0)


def above_weight(study: Study, pts: dict, k: int) -> list[str]:
    """The events in which design ``k`` has more points than their weight
    (``pts`` as :func:`score` gives them). The points are relative to the
    best feasible design, so only a design that is not feasible can do
    better than that and score above the weight (it has no score itself)."""
    return [e.kind for e in study.events if pts[e.kind][k] > e.weight]


def score(study: Study, ev: Evaluation, refs: dict) -> tuple[dict, np.ndarray]:
    """Each event's points (times its weight) and the score; NaN score where infeasible."""
    pts = {e.kind: e.weight * points(e, ev.metrics[e.kind], ev.completed[e.kind],
                                     refs[e.kind], study.normalisation)
           for e in study.events}
    total = np.sum([pts[e.kind] for e in study.events], axis=0)
    return pts, np.where(ev.feasible, total, np.nan)


def pareto_front(values: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """Rows of ``values`` (n designs x k objectives, larger better; NaN rows
    left out) that no other row dominates (at least as good in every
    objective and better in one). Duplicates: the first is kept."""
    values = np.asarray(values, dtype=float)
    rows = np.nonzero(np.all(np.isfinite(values), axis=1))[0]
    if rows.size == 0:
        return rows
    v = values[rows]
    _, first = np.unique(v, axis=0, return_index=True)
    rows, v = rows[first], v[first]
    order = np.lexsort(tuple(-v[:, j] for j in reversed(range(v.shape[1]))))
    rows, v = rows[order], v[order]  # no row can dominate one before it
    front = np.zeros((0, v.shape[1]))
    kept = []
    for start in range(0, len(v), chunk):
        c, r = v[start:start + chunk], rows[start:start + chunk]
        if len(front):
            ge = np.all(front[None, :, :] >= c[:, None, :], axis=2)
            alive = ~np.any(ge, axis=1)  # distinct rows: >= everywhere is domination
            c, r = c[alive], r[alive]
        if len(c):
            ge = np.all(c[None, :, :] >= c[:, None, :], axis=2)
            np.fill_diagonal(ge, False)
            alive = ~np.any(ge, axis=1)
            c, r = c[alive], r[alive]
            front = np.concatenate([front, c])
            kept.extend(r.tolist())
    return np.asarray(sorted(kept), dtype=int)


# -- the study ------------------------------------------------------------------------------

def grid_inputs(study: Study) -> dict:
    """Every combination of the inputs' values, one entry a design (the first
    input varying slowest)."""
    axes = np.meshgrid(*[np.asarray(i.values, dtype=float) for i in study.inputs],
                       indexing="ij")
    return {i.name: a.reshape(-1) for i, a in zip(study.inputs, axes)}


def current_inputs(study: Study) -> dict:
    """The vehicle's own values of the design inputs, as one design
    (:func:`~cvtsim.io.studyparts.current_value`)."""
    return {i.name: np.array([studyparts.current_value(i.name, study.vehicle)])
            for i in study.inputs}


