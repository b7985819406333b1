"""Timings and accuracy of cvtsim's two solvers (not a test).

    python benchmarks/bench_solvers.py [--repeats 7] [--quick] [--full]

Prints, each time the median of several repeats on this machine:

* one run of the paper's time stepping at 1 ms, and the same equations as a
  plain scalar Python loop (math and floats, no cvtsim call inside the loop)
  at 1 ms, with and without recording the time series;
* one run of the exact solver (with its time series, and the summary alone);
* a sweep of 1,000 gearbox ratios with each solver (the stepping sweep is
  timed on an evenly spread subset and scaled, as printed) and of 10,000 with
  the exact one, over the range around the reference optimum, and again over
  the part of it with no wheel slip;
* the speed-ups, and each solver's error in traversal time against a
  converged reference (the exact solver at a far finer discretisation),
  beside its target (the speed targets are in bench_batch.py and
  bench_startup.py).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

from cvtsim.constants import GRAVITY
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.params.vehicle import RunSettings
from cvtsim.solvers.exact import Accuracy, simulate_exact, summarize_exact
from cvtsim.solvers.executor import available_cpus
from cvtsim.solvers.stepping import simulate_stepping

#: Worker processes a large exact batch is shared out to when asked for (as
#: the cvtsim command does) on this machine.
WORKERS = available_cpus()

#: The converged reference: 3x the nodes, ~3x the panels, 5x the samples and
#: 10x tighter sliding tolerances than the exact solver's defaults.
FINE = Accuracy(nodes=30, panels=8, root_panels=10, samples=256, coarse_samples=256,
                rtol=1e-13, atol=1e-13)


def median_time(fn, repeats, warmup=False):
    """The median wall time of ``repeats`` calls of ``fn``, and its last
    result; with ``warmup``, after one untimed call (a process's first batch
    of a size pays for its memory, which a loop of them does not)."""
    times = []
    result = fn() if warmup else None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def plain_loop(v, ratio, dt, distance, max_time=600.0, record="full", finite=True):
    """The paper's method for one ratio as a plain scalar loop: the equations
    of cvtsim.model.model (eqs 6, 11-29) written out with math and floats, stepped
    as cvtsim.solvers.stepping does (eqs 9, 10, 29; the hold at a phase change
    is left out, the reference car has none). ``record="full"`` keeps every
    column of the stepping solver's time series at every step and returns them
    as numpy arrays (the same output); ``"state"`` keeps only the state of each
    step (time, distance, speeds, acceleration, phase, slip) in lists; None
    keeps nothing. Returns the traversal time, the number of steps and the
    series (a dict of arrays, or None). Only constants are read from the
    vehicle, before the loop; ``finite`` says whether the top speed is reached
    (False when drag-limited: the run then ends at the distance)."""
    k = 60.0 / (2.0 * math.pi)
    r = v.tyre_radius
    nf = v.final_drive_ratio
    low = v.cvt_low_ratio * ratio * nf
    high = v.cvt_high_ratio * ratio * nf
    ni, ne, ns, nmax = v.idle_speed, v.engagement_speed, v.shift_speed, v.governed_speed
    ve, vs1 = ne * r / (k * low), ns * r / (k * low)
    vs2, vmax = ns * r / (k * high), nmax * r / (k * high)
    c2, c1, c0 = v.torque_polynomial  # eq 16, a quadratic
    # Clutch torque, eq 24 (eqs 21-23).
    te = (c2 * ne + c1) * ne + c0
    slope = 2.0 * c2 * ne + c1
    dn = ni - ne
    qa = (v.idle_clutch_torque - te - slope * dn) / dn ** 2
    qb = slope - 2.0 * qa * ne
    qc = te - slope * ne + qa * ne * ne
    base = v.gearbox_efficiency * v.cv_joint_efficiency
    eta_f, eta_s = base * v.cvt_efficiency_fixed, base * v.cvt_efficiency_shifting
    rot = v.primary_inertia + v.transmission_inertia
    fixed_j = v.driveshaft_inertia * nf * nf + v.wheel_inertia
    m = v.mass
    w = m * GRAVITY
    drag_k = 0.5 * v.air_density * v.drag_coefficient * v.frontal_area
    rolling = v.rolling_resistance_coefficient * w * math.cos(v.grade)
    other = w * math.sin(v.grade) + v.hitch_force_longitudinal
    moment0 = (w * v.cg_to_front_axle * math.cos(v.grade)
               + v.hitch_force_longitudinal * v.hitch_height
               + v.hitch_force_vertical * (v.hitch_to_rear_axle + v.wheelbase)
               + w * v.cg_height * math.sin(v.grade))
    ha, wb, h = v.aero_center_height, v.wheelbase, v.cg_height
    mu, muk = v.static_friction, v.kinetic_friction
    gk = ns * r / (k * ratio * nf)

    def drive(u, slipping):
        """(torque, overall ratio, efficiency, J, engine speed) at tyre surface
        speed u (eqs 16-26), and the phase."""
        if u < ve:
            n = ni + (ne - ni) * (u / ve) ** 2
            if slipping:
                return (c2 * n + c1) * n + c0, low, eta_f, rot * low * low + fixed_j, n, 0
            return (qa * n + qb) * n + qc, low, base, rot * low * low + fixed_j, n, 0
        if u < vs1:
            n = k * low * u / r
            return (c2 * n + c1) * n + c0, low, eta_f, rot * low * low + fixed_j, n, 1
        if u < vs2:
            n_tf = gk / min(max(u, vs1), vs2) * ratio * nf
            return (c2 * ns + c1) * ns + c0, n_tf, eta_s, rot * n_tf * n_tf + fixed_j, ns, 2
        if u < vmax:
            n = k * high * u / r
            return (c2 * n + c1) * n + c0, high, eta_f, rot * high * high + fixed_j, n, 3
        return ((c2 * nmax + c1) * nmax + c0, high, eta_f, rot * high * high + fixed_j,
                nmax, 4)

    names = ("time", "distance", "speed", "wheel_speed", "acceleration", "phase",
             "engine_speed", "cvt_ratio", "overall_ratio", "tractive_force", "drag_force",
             "rolling_resistance_force", "rear_axle_load", "traction_limit", "wheel_slip")
    cols = [[] for _ in names]
    (rec_t, rec_s, rec_v, rec_vw, rec_a, rec_phase, rec_n, rec_cvt, rec_ntf, rec_f,
     rec_drag, rec_roll, rec_wr, rec_lim, rec_slip) = (col.append for col in cols)
    full, state = record == "full", record == "state"
    g_nf = ratio * nf
    t = s = u = uw = 0.0
    slipping = False
    traversal = time_to_top = None
    steps = 0
    max_steps = int(math.ceil(max_time / dt))
    while True:
        drag = drag_k * u * u
        moment = moment0 + drag * ha
        limit = mu * moment / (wb - mu * h) * GRAVITY / w
        if not slipping:
            tq, n_tf, eta, j, n, phase = drive(u, False)
            force = tq * n_tf * eta / r
            a = (force - drag - rolling - other) / (m + j / (r * r))
            if phase == 4:
                a = 0.0
            elif a > limit:
                slipping = True
        if slipping:
            fk = muk * moment / (wb - muk * h)
            a = fk / m
            tq, n_tf, eta, j, n, phase = drive(uw, True)
            force = tq * n_tf * eta / r
            aw = (tq * n_tf * eta - fk * r) / j * r
            if phase == 4 and aw > 0.0:
                aw = 0.0
        else:
            aw = a
        if full:
            rec_t(t)
            rec_s(s)
            rec_v(u)
            rec_vw(uw)
            rec_a(a)
            rec_phase(phase)
            rec_n(n)
            rec_cvt(n_tf / g_nf)
            rec_ntf(n_tf)
            rec_f(force)
            rec_drag(drag)
            rec_roll(rolling)
            rec_wr((moment + m * a * h) / wb)
            rec_lim(limit)
            rec_slip(slipping)
        elif state:
            rec_t(t)
            rec_s(s)
            rec_v(u)
            rec_vw(uw)
            rec_a(a)
            rec_phase(phase)
            rec_slip(slipping)
        if steps == 0 and a <= 0.0:
            return None, steps, None
        if traversal is not None and (time_to_top is not None or not finite):
            break
        if steps >= max_steps:
            break
        u_new = u + a * dt
        s_new = s + u * dt + 0.5 * a * dt * dt
        gov_at = None
        if u < vmax <= u_new:
            gov_at = (vmax - u) / a
            s_new = s + u * gov_at + 0.5 * a * gov_at * gov_at + vmax * (dt - gov_at)
            u_new = vmax
            if time_to_top is None:
                time_to_top = t + gov_at
        if traversal is None and s_new >= distance:
            gap = distance - s
            if a == 0.0:
                tau = gap / u
            else:
                tau = 2.0 * gap / (u + math.sqrt(max(u * u + 2.0 * a * gap, 0.0)))
            if gov_at is not None and tau > gov_at:
                s_gov = s + u * gov_at + 0.5 * a * gov_at * gov_at
                tau = gov_at + (distance - s_gov) / vmax
            traversal = t + tau
        if slipping:
            uw_new = uw + aw * dt
            if uw < vmax < uw_new:
                uw_new = vmax
            if uw_new <= u_new:
                slipping = False
                uw_new = u_new
        else:
            uw_new = u_new
        steps += 1
        t = steps * dt
        s, u, uw = s_new, max(u_new, 0.0), max(uw_new, 0.0)
    if not full:
        return traversal, steps, None
    kinds = {"phase": np.int64, "wheel_slip": bool}
    return traversal, steps, {name: np.fromiter(col, kinds.get(name, float), len(col))
                              for name, col in zip(names, cols)}


def stepping_loop_only(vehicle, ratio, settings, repeats):
    """The stepping solver's time less the two parts outside its step loop
    (the top-speed root of cvtsim.model.limits and the assembly of the series
    columns by cvtsim.model.phases), measured by wrapping them: the median over
    ``repeats`` runs."""
    from cvtsim.model import phases  # noqa: PLC0415
    from cvtsim.solvers import stepping  # noqa: PLC0415

    spent = [0.0]
    originals = phases.series_columns, stepping.top_speed

    def timed(fn):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            spent[0] += time.perf_counter() - t0
            return out
        return wrapper

    phases.series_columns, stepping.top_speed = (timed(f) for f in originals)
    try:
        times = []
        for _ in range(repeats):
            spent[0] = 0.0
            t0 = time.perf_counter()
            simulate_stepping(vehicle, ratio, settings)
            times.append(time.perf_counter() - t0 - spent[0])
    finally:
        phases.series_columns, stepping.top_speed = originals
    return statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, smaller subset")
    parser.add_argument("--full", action="store_true",
                        help="time the stepping sweeps on all 1,000 ratios, once each "
                             "(about four minutes) instead of on a subset")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else args.repeats
    vehicle = reference_vehicle()
    ratio = vehicle.gearbox_ratio
    settings = RunSettings(time_step=1e-3)
    distance = settings.distance
    print(f"cvtsim solver benchmark: reference vehicle, gearbox ratio {ratio:g}, "
          f"{distance:g} m, dt = 1 ms; median of {repeats} repeats; "
          f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}, numpy {np.__version__}")
    ref_one = summarize_exact(vehicle, [ratio], settings, accuracy=FINE)
    t_ref = float(ref_one.traversal_time[0])
    print(f"converged reference traversal time (exact, fine): {t_ref:.12f} s "
          f"(wheel slip: {bool(ref_one.wheel_slip[0])})")
    print()

    # -- one run -------------------------------------------------------------------
    t_step, run = median_time(lambda: simulate_stepping(vehicle, ratio, settings), repeats)
    err_step = run.traversal_time - t_ref
    steps = len(run.series["time"])
    finite = run.time_to_top_speed is not None
    t_loop, (trav_loop, n_loop, loop_series) = median_time(
        lambda: plain_loop(vehicle, ratio, 1e-3, distance, finite=finite), repeats)
    same = all(np.allclose(loop_series[k], run.series[k], rtol=1e-12, atol=1e-9)
               for k in loop_series)
    t_loop_state, _ = median_time(
        lambda: plain_loop(vehicle, ratio, 1e-3, distance, record="state", finite=finite),
        repeats)
    t_loop0, _ = median_time(
        lambda: plain_loop(vehicle, ratio, 1e-3, distance, record=None, finite=finite),
        repeats)
    t_inner = stepping_loop_only(vehicle, ratio, settings, repeats)
    t_exact, ex = median_time(lambda: simulate_exact(vehicle, ratio, settings), repeats)
    t_exact_sum, exs = median_time(lambda: summarize_exact(vehicle, [ratio], settings),
                                   max(repeats, 21), warmup=True)
    err_exact = ex.traversal_time - t_ref
    print("one run")
    print(f"  stepping, 1 ms ({steps} steps):         {t_step * 1e3:9.2f} ms  "
          f"({t_step / steps * 1e6:.2f} us/step)   error {err_step:+.3e} s")
    print(f"    of which the step loop:               {t_inner * 1e3:9.2f} ms  "
          f"({t_inner / steps * 1e6:.2f} us/step; the rest is the top-speed root and "
          "the series arrays)")
    print(f"  plain scalar loop, same 15-column series: {t_loop * 1e3:7.2f} ms  "
          f"({t_loop / n_loop * 1e6:.2f} us/step)   same traversal time: "
          f"{trav_loop == run.traversal_time}, same series (1e-12): {same}")
    print(f"  plain scalar loop, step state in lists:   {t_loop_state * 1e3:7.2f} ms  "
          f"({t_loop_state / n_loop * 1e6:.2f} us/step)")
    print(f"  plain scalar loop, summary only:          {t_loop0 * 1e3:7.2f} ms  "
          f"({t_loop0 / n_loop * 1e6:.2f} us/step)")
    print(f"  exact, with series ({len(ex.series['time'])} points):    {t_exact * 1e3:9.2f} ms"
          f"                       error {err_exact:+.3e} s")
    print(f"  exact, summary only:                    {t_exact_sum * 1e3:9.2f} ms")
    print(f"  speed-up exact vs stepping (one run):   {t_step / t_exact:9.1f} x with series, "
          f"{t_step / t_exact_sum:.1f} x summary only")
    print(f"  stepping / plain loop, same output:     {t_step / t_loop:9.2f}   (time ratio; <= 1: "
          "no slower)")
    print(f"  stepping's step loop / plain loop with the step state: "
          f"{t_inner / t_loop_state:.2f}")
    # A run whose tyres slip: the exact solver integrates the slide with DOP853.
    slip_ratio = 9.0
    ref_slip = float(summarize_exact(vehicle, [slip_ratio], settings,
                                     accuracy=FINE).traversal_time[0])
    t_step_slip, run_slip = median_time(
        lambda: simulate_stepping(vehicle, slip_ratio, settings), repeats)
    t_exact_slip, ex_slip = median_time(
        lambda: simulate_exact(vehicle, slip_ratio, settings), repeats)
    print(f"one run with wheel slip (gearbox ratio {slip_ratio:g}, slip for "
          f"{ex_slip.slip_time:.3f} s)")
    print(f"  stepping, 1 ms:                         {t_step_slip * 1e3:9.2f} ms  "
          f"error {run_slip.traversal_time - ref_slip:+.3e} s")
    print(f"  exact, with series:                     {t_exact_slip * 1e3:9.2f} ms  "
          f"error {ex_slip.traversal_time - ref_slip:+.3e} s   speed-up "
          f"{t_step_slip / t_exact_slip:.1f} x")
    print()

    # -- sweeps ---------------------------------------------------------------------
    def sweep(lo, hi, label):
        ratios = np.linspace(lo, hi, 1000)
        ref = summarize_exact(vehicle, ratios, settings, accuracy=FINE)
        slipping = ratios[ref.wheel_slip]
        subset_n = len(ratios) if args.full else 20 if args.quick else 50
        pick = np.linspace(0, len(ratios) - 1, subset_n).round().astype(int)
        t_sub, runs = median_time(
            lambda: [simulate_stepping(vehicle, float(g), settings) for g in ratios[pick]],
            1 if args.full else max(1, repeats // 2))
        t_step_sweep = t_sub * len(ratios) / subset_n
        err_s = np.array([r.traversal_time for r in runs]) - ref.traversal_time[pick]
        t_ex, b = median_time(lambda: summarize_exact(vehicle, ratios, settings), repeats,
                               warmup=True)
        err_e = b.traversal_time - ref.traversal_time
        ratios10 = np.linspace(lo, hi, 10000)
        t_ex10, b10 = median_time(lambda: summarize_exact(vehicle, ratios10, settings),
                                  repeats, warmup=True)
        t_ex10_procs, _ = median_time(
            lambda: summarize_exact(vehicle, ratios10, settings, workers=WORKERS), repeats,
            warmup=True)
        ref10 = summarize_exact(vehicle, ratios10, settings, accuracy=FINE)
        err10 = np.nanmax(np.abs(b10.traversal_time - ref10.traversal_time))
        print(f"sweep {label}: gearbox ratios {lo:g} to {hi:g}")
        if slipping.size:
            print(f"  wheel slip at {slipping.size} of 1000 ratios: from {slipping.min():.4f} "
                  f"to {slipping.max():.4f}")
        else:
            print("  no ratio slips")
        print(f"  stepping, 1,000 ratios:  {t_step_sweep:9.3f} s   (timed on {subset_n} evenly "
              f"spread ratios, {t_sub:.3f} s, scaled x{len(ratios) / subset_n:g})   "
              f"max |error| {np.nanmax(np.abs(err_s)):.3e} s")
        print(f"  exact, 1,000 ratios:     {t_ex:9.4f} s   max |error| "
              f"{np.nanmax(np.abs(err_e)):.3e} s   speed-up {t_step_sweep / t_ex:.0f} x")
        print(f"  exact, 10,000 ratios:    {t_ex10:9.4f} s   max |error| {err10:.3e} s   "
              f"({int(b10.wheel_slip.sum())} slip; in this process; in {WORKERS} worker "
              f"processes, as the cvtsim command runs it, {t_ex10_procs:.4f} s)")
        return dict(step_sweep=t_step_sweep, exact_sweep=t_ex, exact_10k=t_ex10,
                    error=max(np.nanmax(np.abs(err_e)), err10))

    full = sweep(6.0, 10.0, "around the reference optimum")
    print()
    ratios = np.linspace(6.0, 10.0, 1000)
    first_slip = ratios[summarize_exact(vehicle, ratios, settings).wheel_slip]
    sweeps = [full]
    if first_slip.size:
        hi = float(first_slip.min()) - 0.01
        sweeps.append(sweep(6.0, hi, "without wheel slip"))
    print()
    error = max([abs(err_exact), abs(ex_slip.traversal_time - ref_slip)]
                + [x["error"] for x in sweeps])
    checks = [("exact solver's error <= 1e-6 s", f"{error:.1e} s", error <= 1e-6)]
    print("speed (figures; the speed targets are bench_batch.py's and bench_startup.py's):")
    print(f"  exact against stepping, 1,000-ratio sweep: "
          f"{min(x['step_sweep'] / x['exact_sweep'] for x in sweeps):.0f} x; one exact run, "
          f"summary only: {t_exact_sum * 1e3:.2f} ms; 10,000 ratios: "
          f"{max(x['exact_10k'] for x in sweeps):.3f} s")
    print("target, on this machine:")
    for name, figure, ok in checks:
        print(f"  {name:48s} {figure:>10s}   {'met' if ok else 'NOT met'}")
    return full


if __name__ == "__main__":
    main()
