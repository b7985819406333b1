"""The exact solver: the model of :mod:`cvtsim.model.phases` integrated to rounding
error instead of stepped, for one run or for a batch of designs at once.

While the tyres grip, time and distance are integrals over speed, taken
phase by phase between the exact phase boundaries with Gauss-Legendre
quadrature (:mod:`.quadrature`); the top speed and the slip onset come from
the one root scanner, :mod:`cvtsim.model.limits`. Where the tyres slip, the
two-state system of section IV.D is integrated by a vectorised DOP853 with
located events (:mod:`.sliding`, :mod:`.dop853`); a slide that carries the
car past its top speed is followed by a gripping slowdown (:mod:`.decel`).
:mod:`.batch` runs these in turn for every design of a batch and splits a
large batch over worker processes; :mod:`.series` samples one run's time
series. Every tolerance is in :class:`cvtsim.model.accuracy.Accuracy`.

The reading of the model (the phase and slip rules) is the one in
:mod:`cvtsim.model.phases`; only the integration differs from
:mod:`cvtsim.solvers.stepping`.
"""

from __future__ import annotations

import math

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.model import launch as launch_eqs
from cvtsim.model import phases
from cvtsim.model.accuracy import DEFAULT_ACCURACY, Accuracy
from cvtsim.model.lift import front_lift_message
from cvtsim.model.limits import LIMIT_NAMES, Stop, cannot_start_message
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.run import (
    CANNOT_START,
    DISTANCE_NOT_COVERED,
    FRONT_LIFT,
    BatchSummary,
    ClutchLock,
    PhaseSpan,
    RunResult,
    SlipSpan,
)
from cvtsim.solvers.exact.batch import solve, solve_summary
from cvtsim.solvers.exact.series import build_series

__all__ = ["Accuracy", "DEFAULT_ACCURACY", "simulate_exact", "summarize_exact",
           "summarize_model"]


def _limit_names(kind):
    """What limits each top speed, by name, from the :class:`Stop` numbers."""
    table = np.array([LIMIT_NAMES.get(stop, "none") for stop in Stop], dtype=object)
    return table[np.asarray(kind, dtype=int)]


def summarize_model(model: Model, settings: RunSettings | None = None,
                    accuracy: Accuracy = DEFAULT_ACCURACY, workers: int | None = None,
                    executor=None) -> BatchSummary:
    """Summary figures of every design of ``model`` (a batch). A large batch
    is shared out through ``executor`` (see
    :func:`cvtsim.solvers.executor.get_executor`: None for this process, or
    ``workers`` local worker processes; a dask scheduler's address or
    client; an :class:`cvtsim.solvers.executor.Executor`)."""
    settings = settings or RunSettings()
    if len(model) < accuracy.process_min and executor is None:
        pool = None  # (no worker processes for a small batch)
    else:
        from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

        pool = get_executor(executor, workers=workers)
    (traversal, v_dist, top, top_kind, t_top, s_top, slip_time,
     status) = solve_summary(model, settings, accuracy, pool)
    inputs = {"gearbox_ratio": model.column("gearbox_ratio")}
    inputs.update((name, model.column(name)) for name in model.varying())
    wheel_slip = (slip_time > 0.0) | _spins_at_rest(model, status)
    return BatchSummary(
        gearbox_ratio=model.column("gearbox_ratio"),
        traversal_time=traversal,
        speed_at_distance=v_dist,
        top_speed=top,
        time_to_top_speed=t_top,
        distance_to_top_speed=s_top,
        wheel_slip=wheel_slip,
        slip_time=slip_time,
        status=status,
        top_speed_limit=_limit_names(top_kind),
        inputs=inputs,
    )


def summarize_exact(vehicle: Vehicle, ratios=None, settings: RunSettings | None = None,
                    accuracy: Accuracy = DEFAULT_ACCURACY, workers: int | None = None,
                    designs: dict | None = None, executor=None) -> BatchSummary:
    """Summary figures of many runs at once: one a gearbox ratio of
    ``ratios``, or one a design of ``designs`` (input name -> array; the
    arrays broadcast together), vectorised over the designs.

    A batch of ``accuracy.process_min`` designs or more is shared out to
    ``workers`` processes (default: the CPUs; forked, on Linux) or through
    ``executor`` (see :func:`summarize_model`);
    in each, the first gripping stretch runs in blocks of ``accuracy.block``
    designs, the designs that slip are then integrated together through the
    sliding and vectorised again once they grip.
    """
    if ratios is not None:
        ratios = np.atleast_1d(np.asarray(ratios, dtype=float)).ravel()
    model = Model.of(vehicle, ratios, designs=dict(designs or {}))
    return summarize_model(model, settings, accuracy, workers, executor)


def _spins_at_rest(model, status):
    """Which designs cannot start because their tyres slip at rest (the
    wheels spin, the car stands): a slip of no length, as the stepping
    solver lists it."""
    out = np.zeros(len(model), dtype=bool)
    k = np.nonzero(np.asarray(status) == CANNOT_START)[0]
    if k.size:
        out[k] = phases.grip(model.take(k), 0, np.zeros(k.size))[1] > 0.0
    return out


def _lift_message(model, lift):
    """Where a single run's front wheels lifted (``lift``, the
    :class:`cvtsim.solvers.exact.batch.Lifts` of a batch of one)."""
    v, w, sliding = float(lift.speed[0]), float(lift.surface_speed[0]), bool(lift.sliding[0])
    phase = int(phases.phase_at(model, w))
    a = (phases.slide(model, phase, v, w)[0] if sliding
         else phases.grip(model, phase, v, margin=False))
    return front_lift_message(model, v, float(a), phase, sliding)


def _opt(x):
    x = float(x)
    return None if math.isnan(x) else x


def simulate_exact(vehicle: Vehicle, gearbox_ratio: float | None = None,
                   settings: RunSettings | None = None,
                   accuracy: Accuracy = DEFAULT_ACCURACY, samples: int = 48) -> RunResult:
    """Simulate one run exactly (to rounding and the quadrature's accuracy).

    Same summary as :func:`cvtsim.solvers.stepping.simulate_stepping`; the
    time series is sampled from the exact solution (``samples`` points per
    quadrature panel and per slip piece, plus every phase change, the
    distance and the end of the run).
    """
    settings = settings or RunSettings()
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    batch = Model.of(vehicle, designs={"gearbox_ratio": [ratio]})
    model = batch.row(0)
    out = solve(batch, settings, accuracy, record=True)
    status = str(out.status[0])
    limit = LIMIT_NAMES[Stop(int(out.top_kind[0]))]
    parts = out.parts[0]
    rows, slips, starts = build_series(model, parts, out, settings, accuracy, samples)
    end = float(out.end_time[0])
    within = rows[0] <= end
    if not within.all() and within.any():
        rows = [c[within] for c in rows]
    series = phases.series_columns(model, *rows)
    lock = None
    if out.launch is not None:
        lock = _clutch_lock(model, out.launch, series)
    # Only what happens up to the end of the run (the distance, or the top
    # speed if later) is the run's.
    starts = [st for k, st in enumerate(starts) if k == 0 or st[1] < end]
    slips = [s for s in slips if s.start_time < end]
    if status == CANNOT_START and _spins_at_rest(batch, out.status)[0]:
        slips = [SlipSpan(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]
    if slips and slips[-1].end_time > end:
        last = slips[-1]
        slips[-1] = SlipSpan(last.start_time, end, last.start_distance,
                             float(series["distance"][-1]), last.start_speed,
                             float(series["speed"][-1]))
    spans = []
    for k, (name, t0, s0, v0) in enumerate(starts):
        t1, s1, v1 = starts[k + 1][1:] if k + 1 < len(starts) else (
            end, float(series["distance"][-1]), float(series["speed"][-1]))
        spans.append(PhaseSpan(name, t0, t1, s0, s1, v0, v1))
    return RunResult(
        vehicle=vehicle, gearbox_ratio=ratio, settings=settings, solver="exact",
        status=status,
        message=cannot_start_message(model) if status == CANNOT_START else
        _lift_message(model, out.lift) if status == FRONT_LIFT else (
            f"the tyres slipped and gripped again more than {accuracy.max_slides} times; "
            "the run was stopped there" if out.unresolved[0] else
            f"the run did not cover {settings.distance:.6g} m within max_time = "
            f"{settings.max_time:.6g} s" if status == DISTANCE_NOT_COVERED else ""),
        traversal_time=_opt(out.traversal[0]),
        speed_at_distance=_opt(out.speed_at_distance[0]),
        top_speed=float(out.top_speed[0]),
        top_speed_limit=limit,
        time_to_top_speed=_opt(out.time_to_top[0]),
        distance_to_top_speed=_opt(out.distance_to_top[0]),
        wheel_slip=bool(slips), slip_time=float(out.slip_time[0]), slips=tuple(slips),
        phases=tuple(spans), series=series, clutch_lock=lock,
    )


def _clutch_lock(model, run, series):
    """The launch's columns set in ``series``, and where its clutch locked
    (None: it did not, within the run)."""
    t, z, mode = (np.concatenate(c) for c in zip(*run.samples[0]))
    launch_eqs.launch_columns(model, series, t, z, mode, float(run.t[0]))
    if not run.locked[0]:
        return None
    y = run.y[0]
    return ClutchLock(float(run.t[0]), float(y[launch_eqs.DISTANCE]), float(y[launch_eqs.SPEED]),
                      float(y[launch_eqs.ENGINE]) * RPM_PER_RAD_S, float(model.flare_speed),
                      float(y[launch_eqs.ENGINE_WORK]), float(y[launch_eqs.SLIP_HEAT]))
