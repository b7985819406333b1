"""The paper's solver: fixed time steps with constant acceleration within each
(eqs 9 and 10), the phases in sequence and the traction check at every step.

Each step evaluates the model at the state at its start (vehicle speed ``v``,
tyre surface speed ``v_w``), then advances

    v_f = v_i + a t                      (eq 9)
    s   = v_i t + a t^2 / 2              (eq 10)

and, while the tyres slide, ``v_w`` by ``r alpha t`` (eq 29). Events inside a
step (the distance covered, the governed speed reached, the tyres gripping
again) are placed inside it by the same constant-acceleration kinematics.
Each step's state is checked for the front wheels lifting too (eq 1's front
axle load at the step's acceleration at most zero): the run ends there.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.errors import CvtsimWarning, ParameterError
from cvtsim.model import launch as launch_eqs
from cvtsim.model import phases
from cvtsim.model.lift import front_lift_message
from cvtsim.model.limits import batch_of_one, cannot_start_message, top_speed
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.physics.cvt import GOVERNED, PHASES
from cvtsim.results.run import (
    CANNOT_START,
    COMPLETED,
    DISTANCE_NOT_COVERED,
    FRONT_LIFT,
    ClutchLock,
    PhaseSpan,
    RunResult,
    SlipSpan,
)
from cvtsim.solvers.stepping_launch import step_launch


def _time_to_cover(gap, speed, accel):
    """Smallest tau >= 0 with speed tau + accel tau^2 / 2 = gap (eq 10)."""
    if accel == 0.0:
        return gap / speed
    disc = speed * speed + 2.0 * accel * gap
    # The stable root of the quadratic.
    return 2.0 * gap / (speed + math.sqrt(max(disc, 0.0)))


#: The most rows of one stepping run's time series: at about 500 bytes a row
#: while it is recorded and assembled (measured: 350 MB for the reference run
#: at 1e-5 s, 735,000 rows), some 1 GB. A run that would record more is
#: refused before it starts (a summary, ``record=False``, records nothing and
#: has no such limit).
MAX_SERIES_ROWS = 2_000_000


def simulate_stepping(vehicle: Vehicle, gearbox_ratio: float | None = None,
                      settings: RunSettings | None = None, record: bool = True) -> RunResult:
    """Simulate one run with the paper's time stepping.

    Runs until the distance is covered and the top speed reached (or, when
    drag balances the drive, only approached), or ``settings.max_time``.
    With ``record=False`` only the summary is kept: no time series, no phase
    spans (the slips are kept), and memory that does not grow with the run.
    A recorded run whose series would exceed :data:`MAX_SERIES_ROWS` rows
    raises :class:`ParameterError` naming ``time_step`` before it starts.
    """
    settings = settings or RunSettings()
    model = Model.of(vehicle, gearbox_ratio)
    ratio = float(model.gearbox_ratio)
    dt = settings.time_step
    if record and settings.max_time / dt > MAX_SERIES_ROWS:
        _check_series_fits(model, settings)
    distance = settings.distance
    vmax_speed, limit, finite = top_speed(model)
    governed_speed = model.boundaries[3]

    # Each step evaluates the model (cvtsim.model.phases) on floats; the state of
    # each step is recorded here and the other series columns derived from it,
    # vectorised, after the loop.
    phase_at, grip_in, slide_in, hold, front_load = (phases.phase_at, phases.grip, phases.slide,
                                                    phases.governor_hold, phases.front_load)

    def grip(u):
        p = phase_at(model, u)
        return (*grip_in(model, p, u), p)

    def slide(u, uw):
        p = phase_at(model, uw)
        a, rate = slide_in(model, p, u, uw)
        return a, hold(p, rate), p
    rec = tuple([] for _ in range(7))
    rec_t, rec_s, rec_v, rec_vw, rec_a, rec_phase, rec_slip = (col.append for col in rec)
    governed = GOVERNED

    t = s = v = vw = 0.0
    slipping = False
    traversal_time = speed_at_distance = None
    time_to_top = distance_to_top = None
    slips = []
    slip_start = None
    status, message = COMPLETED, ""
    max_steps = int(math.ceil(settings.max_time / dt))
    step = 0
    run_launch = None
    if model.clutch_model == "parts":  # the launch as the clutch does it, to the lock
        run_launch = step_launch(model, dt, max_steps)
        (t, s, v, vw, step, slipping, slip_start, slips, traversal_time, speed_at_distance,
         status, message) = _after_launch(model, run_launch, distance, dt, max_steps, record,
                                          rec)
        vmax_speed, limit, finite = top_speed(model, v_from=v)
    while status == COMPLETED:
        if not slipping:
            a, margin, phase = grip(v)
            if phase == governed:
                a = 0.0
            elif margin > 0.0:
                slipping = True
                slip_start = (t, s, v)
        if slipping:
            a, aw, phase = slide(v, vw)
        else:
            aw = a
        if record:
            rec_t(t)
            rec_s(s)
            rec_v(v)
            rec_vw(vw)
            rec_a(a)
            rec_phase(phase)
            rec_slip(slipping)
        if step == 0 and a <= 0.0:
            status, message = CANNOT_START, cannot_start_message(model)
            break

        done_distance = traversal_time is not None
        done_top = time_to_top is not None or not finite
        if done_distance and done_top:
            break
        if step >= max_steps:
            if not done_distance:
                status = DISTANCE_NOT_COVERED
                message = (f"the run did not cover {distance:.6g} m within max_time = "
                           f"{settings.max_time:.6g} s")
            break
        if front_load(model, v, a) <= 0.0:  # the front wheels lift: the run ends here
            status, message = FRONT_LIFT, front_lift_message(model, v, a, phase, slipping)
            break

        # -- advance one step (eqs 9, 10; eq 29 for the sliding wheels) ---------
        v_new = v + a * dt
        s_new = s + v * dt + 0.5 * a * dt * dt
        governed_at = None  # time into the step at which the governor is reached
        if v < governed_speed <= v_new:
            # The governor is reached inside the step: constant speed after it.
            governed_at = (governed_speed - v) / a
            s_new = (s + v * governed_at + 0.5 * a * governed_at * governed_at
                     + governed_speed * (dt - governed_at))
            v_new = governed_speed
            reached = governed_at
        elif finite and time_to_top is None and v < vmax_speed <= v_new:
            # Held at a phase change where the acceleration turns negative.
            reached = (vmax_speed - v) / a
        else:
            reached = None
        if reached is not None and time_to_top is None:
            time_to_top = t + reached
            distance_to_top = s + v * reached + 0.5 * a * reached * reached
        if traversal_time is None and s_new >= distance:
            tau = _time_to_cover(distance - s, v, a)
            if governed_at is not None and tau > governed_at:
                s_governed = s + v * governed_at + 0.5 * a * governed_at * governed_at
                tau = governed_at + (distance - s_governed) / governed_speed
                speed_at_distance = governed_speed
            else:
                speed_at_distance = v + a * tau
            traversal_time = t + tau
        if slipping:
            vw_new = vw + aw * dt
            if vw < governed_speed < vw_new:
                vw_new = governed_speed
            if vw_new <= v_new:
                # Sliding speed reaches zero inside the step: the tyres grip.
                gap_rate = aw - a
                tau = (v - vw) / gap_rate if gap_rate < 0 else dt
                tau = min(max(tau, 0.0), dt)
                if slip_start[0] == t:
                    # The wheels never ran ahead (the tyres sit at the traction
                    # limit): the step moved at the sliding acceleration all through.
                    tau = dt
                _add_slip(slips, SlipSpan(slip_start[0], t + tau, slip_start[1],
                                          s + v * tau + 0.5 * a * tau * tau, slip_start[2],
                                          v + a * tau))
                slipping = False
                vw_new = v_new
        else:
            vw_new = v_new
        t = (step + 1) * dt
        # max(x, 0.0), without the call: the same value, -0.0 and NaN included.
        s, v, vw = (s_new, 0.0 if 0.0 > v_new else v_new,
                    0.0 if 0.0 > vw_new else vw_new)
        step += 1

    if run_launch is not None and status == CANNOT_START:
        traversal_time = speed_at_distance = None
    if status == FRONT_LIFT:  # (a run that ends there does not complete)
        traversal_time = speed_at_distance = None
    if slipping and slip_start is not None:
        _add_slip(slips, SlipSpan(slip_start[0], t, slip_start[1], s, slip_start[2], v))
    if record:
        n = len(rec[0])
        t_, s_, v_, vw_, a_ = (np.fromiter(x, float, n) for x in rec[:5])
        series = phases.series_columns(model, t_, s_, v_, vw_,
                                       np.fromiter(rec[5], np.int64, n),
                                       np.fromiter(rec[6], bool, n), acceleration=a_)
        if run_launch is not None:
            launch_eqs.launch_columns(model, series, run_launch.time, run_launch.states,
                                      run_launch.modes, run_launch.time[-1])
        spans = _phase_spans(model, series)
        _warn_skipped_phases(model, series["phase"], settings.time_step)
    else:
        series, spans = {}, ()
    return RunResult(
        vehicle=vehicle, gearbox_ratio=ratio, settings=settings, solver="stepping",
        status=status, message=message, traversal_time=traversal_time,
        speed_at_distance=speed_at_distance,
        top_speed=vmax_speed if status != CANNOT_START else 0.0,
        top_speed_limit=limit if status != CANNOT_START else "none",
        time_to_top_speed=time_to_top, distance_to_top_speed=distance_to_top,
        wheel_slip=bool(slips), slip_time=sum(x.end_time - x.start_time for x in slips),
        slips=tuple(slips), phases=spans, series=series,
        clutch_lock=None if run_launch is None or not run_launch.locked else ClutchLock(
            float(run_launch.time[-1]), *(float(run_launch.states[-1, k]) for k in (
                launch_eqs.DISTANCE, launch_eqs.SPEED)),
            float(run_launch.states[-1, launch_eqs.ENGINE]) * RPM_PER_RAD_S,
            float(model.flare_speed), *(float(run_launch.states[-1, k]) for k in (
                launch_eqs.ENGINE_WORK, launch_eqs.SLIP_HEAT))),
    )


def _after_launch(model, run, distance, dt, max_steps, record, rec):
    """Where the stepped launch leaves the run: ``(t, s, v, vw, step,
    slipping, slip_start, slips, traversal_time, speed_at_distance, status,
    message)``; its steps (but the last, the run's next) recorded in
    ``rec``."""
    y = run.states
    if record:
        for k in range(len(run.time) - 1):
            for col, x in zip(rec, (run.time[k], y[k, 2], y[k, 0], y[k, 1], run.acceleration[k],
                                    0, run.modes[k] == launch_eqs.SLIDE)):
                col.append(x)
    traversal = v_dist = None
    past = np.nonzero(y[:, 2] >= distance)[0]
    if past.size:  # (the launch covers the distance: within its step, eq 10)
        k = int(past[0]) - 1
        tau = _time_to_cover(distance - y[k, 2], y[k, 0], run.acceleration[k])
        traversal, v_dist = float(run.time[k] + tau), float(y[k, 0] + run.acceleration[k] * tau)
    status, message = COMPLETED, ""
    if bool(np.ravel(launch_eqs.cannot_start(model)[0])[0]):
        status, message = CANNOT_START, launch_eqs.launch_verdict(model)
    elif not run.locked:
        status = DISTANCE_NOT_COVERED
        message = ("the clutch did not lock within max_time" if run.steps >= max_steps else
                   "the car stopped again while the clutch slipped")
    end = y[-1]
    return (float(run.time[-1]), float(end[2]), float(end[0]), float(end[1]), run.steps,
            run.sliding, run.slide_from, list(run.slides), traversal, v_dist, status, message)


def _warn_skipped_phases(model, phase, dt) -> None:
    """Warn (:class:`CvtsimWarning`, naming time_step) when the steps jump
    over a CVT phase the run passes through: one shorter than a step has no
    step of its own, and its equations are never evaluated. A phase of no
    width (shift speed = governed speed: no overdrive) has none to skip."""
    if phase.size < 2:
        return
    seen = np.unique(phase)
    bounds = (0.0,) + tuple(float(x) for x in model.boundaries)
    missing = sorted(p for p in range(int(seen[0]), int(seen[-1]) + 1)
                     if p not in {int(q) for q in seen} and bounds[p + 1] > bounds[p])
    if missing:
        names = ", ".join(PHASES[p] for p in missing)
        warnings.warn(
            f"time_step = {dt:.6g} s: no step falls in the {names} phase"
            f"{'s' if len(missing) > 1 else ''} (shorter than a step), so the stepping "
            "solver skips its equations; use a shorter time_step", CvtsimWarning, stacklevel=3)


def _check_series_fits(model: Model, settings: RunSettings) -> None:
    """Refuse a run whose time series would exceed :data:`MAX_SERIES_ROWS`
    rows: its length is predicted by the exact solver (the run ends at the
    distance or the top speed, whichever is later, where the front wheels
    lift, or at max_time), with a margin for the step's own error."""
    from cvtsim.model.accuracy import DEFAULT_ACCURACY  # noqa: PLC0415 - only for the longest runs
    from cvtsim.solvers.exact.batch import solve  # noqa: PLC0415

    out = solve(batch_of_one(model), settings, DEFAULT_ACCURACY)
    status = str(out.status[0])
    if status == CANNOT_START:
        return
    # (a run short of the distance steps on to max_time)
    end = settings.max_time if status == DISTANCE_NOT_COVERED else min(
        settings.max_time, 1.05 * float(out.end_time[0]) + 10 * settings.time_step)
    rows = end / settings.time_step
    if rows > MAX_SERIES_ROWS:
        raise ParameterError(
            "time_step", settings.time_step,
            f"makes a time series of {rows:.3g} rows for this {end:.4g} s run, more than "
            f"{MAX_SERIES_ROWS:.0e}: a step of at least {end / MAX_SERIES_ROWS:.3g} s, or a "
            "summary without the series (sweep, optimize)")


def _add_slip(slips, span):
    """Append a slip interval, joining it to the previous one when it starts
    where that one ended (a slide that grips and slips again in the next step
    is one slide)."""
    if slips and span.start_time <= slips[-1].end_time + 1e-12:
        last = slips[-1]
        slips[-1] = SlipSpan(last.start_time, span.end_time, last.start_distance,
                             span.end_distance, last.start_speed, span.end_speed)
    else:
        slips.append(span)


def _phase_spans(model: Model, series) -> tuple[PhaseSpan, ...]:
    """Phase changes from the recorded steps, each placed inside its step where
    the tyre surface speed crosses the phase's boundary speed."""
    phase = series["phase"]
    t, s, v, vw = series["time"], series["distance"], series["speed"], series["wheel_speed"]
    if len(phase) == 0:
        return ()
    bounds = (0.0,) + tuple(float(x) for x in model.boundaries)
    changes = np.nonzero(np.diff(phase))[0]
    starts = [(int(phase[0]), float(t[0]), float(s[0]), float(v[0]))]
    a, sliding = series["acceleration"], series["wheel_slip"]
    for k in changes:
        new = int(phase[k + 1])
        target = bounds[max(new, int(phase[k]))]
        dt = t[k + 1] - t[k]
        if not sliding[k] and a[k] > 0.0 and v[k] <= target:
            # Gripping, the step moved at its acceleration a[k] (eqs 9, 10) up
            # to the boundary (then held there, at the governor): the same
            # crossing as the run's time to its top speed.
            tau = min((target - v[k]) / a[k], dt)
            starts.append((new, float(t[k] + tau), float(s[k] + v[k] * tau + 0.5 * a[k] * tau * tau),
                           float(v[k] + a[k] * tau)))
            continue
        span = vw[k + 1] - vw[k]
        frac = (target - vw[k]) / span if span != 0 else 1.0
        frac = min(max(frac, 0.0), 1.0)
        starts.append((new, float(t[k] + frac * dt),
                       float(s[k] + frac * (s[k + 1] - s[k])),
                       float(v[k] + frac * (v[k + 1] - v[k]))))
    end = (float(t[-1]), float(s[-1]), float(v[-1]))
    spans = []
    for i, (index, t0, s0, v0) in enumerate(starts):
        t1, s1, v1 = starts[i + 1][1:] if i + 1 < len(starts) else end
        spans.append(PhaseSpan(PHASES[index], t0, t1, s0, s1, v0, v1))
    return tuple(spans)

