"""The exact solver (cvtsim.solvers.exact) against the paper's time stepping,
against itself at a finer discretisation, and in its special cases.

Nothing here hard-codes a figure of the reference vehicle: every expected
value is derived in the test (from the stepping solver, from the model's own
functions, or from an independent integration with scipy).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.limits import slip_onset, top_speed
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.physics.cvt import OVERDRIVE, PHASES
from cvtsim.results.run import CANNOT_START, COMPLETED, DISTANCE_NOT_COVERED, SERIES_COLUMNS
from cvtsim.solvers.exact import Accuracy, simulate_exact, summarize_exact
from cvtsim.solvers.stepping import simulate_stepping
from tests.support import scan_reference
from tests.support.exact_reference import slip_reference

#: A discretisation far finer than the default, as the converged reference:
#: 3x the Gauss-Legendre nodes, ~3x the panels, 5x the sign-change samples,
#: and 10x tighter integrator tolerances while sliding.
FINE = Accuracy(nodes=30, panels=8, root_panels=10, samples=256, coarse_samples=256,
                rtol=1e-13, atol=1e-13)

STEPS = (4e-3, 2e-3, 1e-3, 5e-4)


def _ratios(reference, kind):
    """A ratio of each kind for whatever the reference vehicle is: the
    paper's eq 15 decides which ratios slip or are drag-limited, so find them
    rather than hard-code them."""
    grid = np.linspace(2.0, 16.0, 141)
    batch = summarize_exact(reference, grid)
    models = [Model.of(reference, g) for g in grid]
    limits = [top_speed(m)[1] for m in models]
    if kind == "slip":
        pick = np.nonzero(batch.wheel_slip)[0]
        return float(grid[pick[len(pick) // 3]])
    if kind == "resistance":
        pick = [k for k, lim in enumerate(limits)
                if lim == "resistance" and batch.status[k] == COMPLETED]
        return float(grid[pick[len(pick) // 2]])
    pick = [k for k, lim in enumerate(limits)
            if lim == "governor" and not batch.wheel_slip[k]]
    return float(grid[pick[len(pick) // 2]])


def _slope(dts, errors):
    """Least-squares slope of log|error| against log dt."""
    return float(np.polyfit(np.log(dts), np.log(np.abs(errors)), 1)[0])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["governor", "slip", "resistance"])
def test_stepping_converges_to_exact(reference, kind):
    """Eqs 9-10 are first order (constant acceleration over a step, and phase
    changes and the slip check placed on the step grid), so the stepping
    solver's error must fall roughly in proportion to dt."""
    ratio = _ratios(reference, kind)
    exact = simulate_exact(reference, ratio)
    assert exact.status == COMPLETED
    runs = [simulate_stepping(reference, ratio, RunSettings(time_step=dt)) for dt in STEPS]
    dts = np.array(STEPS)

    # Top speed: both come from the same model equations (eq 15 = 0 or the
    # governor); root tolerances are 1e-13 m/s, so allow 1e-9 m/s.
    for run in runs:
        assert run.top_speed == pytest.approx(exact.top_speed, abs=1e-9)
        assert run.top_speed_limit == exact.top_speed_limit

    # Traversal time: error at most 1 s per s of step (a generous bound on
    # the first-order error constant, which is ~0.1-0.4 for this car), and
    # the log-log slope near 1. The error of an event placed on a step grid
    # is a sawtooth in dt, so the slope of four points is only "roughly" 1:
    # accept 0.5 to 2.
    err = np.array([r.traversal_time - exact.traversal_time for r in runs])
    assert np.all(np.abs(err) <= 1.0 * dts), err
    assert 0.5 <= _slope(dts, err) <= 2.0, err
    assert abs(err[-1]) < abs(err[0])

    if exact.time_to_top_speed is None:
        assert all(r.time_to_top_speed is None for r in runs)
    else:
        err = np.array([r.time_to_top_speed - exact.time_to_top_speed for r in runs])
        # The time to top speed integrates 1/a over a longer run (where a is
        # small the first-order error grows): up to 2 s per s of step.
        assert np.all(np.abs(err) <= 2.0 * dts), err
        assert 0.5 <= _slope(dts, err) <= 2.0, err

    assert all(r.wheel_slip == exact.wheel_slip for r in runs)
    if exact.wheel_slip:
        assert len(exact.slips) == 1
        s = exact.slips[0]
        # The stepping solver notices slip at the start of the step after
        # the onset, and the grip inside a step by linear interpolation:
        # both within one step, plus the first-order drift of the run before
        # (at most dt as above): |error| <= 2 dt.
        on = np.array([r.slips[0].start_time - s.start_time for r in runs])
        off = np.array([r.slips[0].end_time - s.end_time for r in runs])
        assert np.all(np.abs(on) <= 2.0 * dts), on
        assert np.all(np.abs(off) <= 2.0 * dts), off
        assert abs(off[-1]) < abs(off[0])
        slip = np.array([r.slip_time - exact.slip_time for r in runs])
        assert np.all(np.abs(slip) <= 2.0 * dts), slip


def test_exact_traversal_converged(reference):
    """The default discretisation against a far finer one, over ratios that
    are drag-limited, governor-limited and slipping: the issue asks for the
    traversal time converged to 1e-6 s. Other figures to the same 1e-6 (s,
    m, m/s)."""
    grid = np.linspace(3.0, 16.0, 53)
    base = summarize_exact(reference, grid)
    fine = summarize_exact(reference, grid, accuracy=FINE)
    assert base.wheel_slip.any() and (~base.wheel_slip).any()
    assert np.isnan(base.time_to_top_speed).any()  # some are drag-limited
    np.testing.assert_array_equal(base.status, fine.status)
    np.testing.assert_array_equal(base.wheel_slip, fine.wheel_slip)
    for name in ("traversal_time", "speed_at_distance", "top_speed", "time_to_top_speed",
                 "distance_to_top_speed", "slip_time"):
        a, b = getattr(base, name), getattr(fine, name)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-6, equal_nan=True, err_msg=name)


@pytest.mark.slow
def test_batch_equals_single_runs(reference):
    """The batch and a single run do the same arithmetic, elementwise; only
    the sliding integrator's steps may round differently, so 1e-12 s."""
    grid = np.linspace(3.0, 16.0, 14)
    batch = summarize_exact(reference, grid)
    for k, ratio in enumerate(grid):
        run = simulate_exact(reference, float(ratio))
        for name, value in (("traversal_time", run.traversal_time),
                            ("speed_at_distance", run.speed_at_distance),
                            ("time_to_top_speed", run.time_to_top_speed),
                            ("distance_to_top_speed", run.distance_to_top_speed),
                            ("top_speed", run.top_speed), ("slip_time", run.slip_time)):
            expected = getattr(batch, name)[k]
            if value is None:
                assert math.isnan(expected), (ratio, name)
            else:
                assert value == pytest.approx(expected, rel=0.0, abs=1e-12), (ratio, name)
        assert run.status == batch.status[k]
        assert run.wheel_slip == batch.wheel_slip[k]


@pytest.mark.slow
def test_same_limits_as_an_independent_scan(reference):
    """Top speed and slip onset agree with an independent scalar root finder
    (256 samples a phase and Brent to 1e-13 m/s, tests/support/scan_reference.py):
    1e-9 m/s."""
    for ratio in np.linspace(3.0, 16.0, 14):
        model = Model.of(reference, float(ratio))
        run = simulate_exact(reference, float(ratio))
        speed, limit, _ = scan_reference.top_speed(model)
        assert run.top_speed == pytest.approx(speed, abs=1e-9)
        assert run.top_speed_limit == limit
        onset = scan_reference.slip_onset(model)
        assert run.wheel_slip == (onset is not None)
        if onset is not None:
            assert run.slips[0].start_speed == pytest.approx(onset, abs=1e-9)
        assert top_speed(model)[0] == pytest.approx(speed, abs=1e-9)


def test_drag_limited(reference):
    """Eq 15 falls to zero: the top speed is only approached (no time to top
    speed) but the distance is covered, at a speed below the top speed. The
    traversal time is checked against scipy's adaptive quad of the same
    integrals (independent of the Gauss-Legendre panels and of the map
    around the root), to 1e-8 s (quad's tolerance 1e-11 on each piece)."""
    ratio = _ratios(reference, "resistance")
    model = Model.of(reference, ratio)
    run = simulate_exact(reference, ratio)
    assert run.top_speed_limit == "resistance"
    assert run.time_to_top_speed is None and run.distance_to_top_speed is None
    assert run.speed_at_distance < run.top_speed
    bounds = (0.0,) + tuple(float(b) for b in model.boundaries)
    vd = run.speed_at_distance

    def a(v, p):
        return float(model.power_limited_acceleration(v, drive=model.drive(v, phase=p)))

    t = s = 0.0
    for p in range(4):
        lo, hi = bounds[p], min(bounds[p + 1], vd)
        if hi <= lo:
            break
        t += quad(lambda v: 1.0 / a(v, p), lo, hi, epsabs=1e-11, epsrel=1e-13)[0]
        s += quad(lambda v: v / a(v, p), lo, hi, epsabs=1e-11, epsrel=1e-13)[0]
    assert s == pytest.approx(run.settings.distance, abs=1e-8)
    assert t == pytest.approx(run.traversal_time, abs=1e-8)
    # The run ends at the distance.
    assert run.series["time"][-1] == pytest.approx(run.traversal_time, abs=1e-12)
    assert run.series["distance"][-1] == pytest.approx(run.settings.distance, abs=1e-9)


def test_root_just_past_the_governor(reference):
    """A ratio at which eq 15 in overdrive would reach zero just past the
    governed speed: a(v) is tiny at the phase's end, so 1/a is nearly
    singular there. The time to top speed must still converge (default vs
    fine to 1e-6 s) and match scipy's adaptive quad to 1e-6 s."""
    from scipy.optimize import brentq

    def a_end(g):
        m = Model.of(reference, g)
        v = float(m.boundaries[3])
        return float(m.power_limited_acceleration(v, drive=m.drive(v, phase=OVERDRIVE)))

    grid = np.linspace(2.0, 16.0, 141)
    values = np.array([a_end(g) for g in grid])
    k = np.nonzero((values[:-1] < 0) & (values[1:] > 0))[0][0]
    crossover = brentq(a_end, grid[k], grid[k + 1], xtol=1e-14)
    ratio = crossover * (1.0 + 1e-5)  # a(v_max) ~ 1e-5 of its scale
    assert 0 < a_end(ratio) < 1e-3
    run = simulate_exact(reference, ratio)
    fine = simulate_exact(reference, ratio, accuracy=FINE)
    assert run.top_speed_limit == "governor"
    assert run.time_to_top_speed == pytest.approx(fine.time_to_top_speed, abs=1e-6)
    model = Model.of(reference, ratio)
    bounds = (0.0,) + tuple(float(b) for b in model.boundaries)
    t = 0.0
    for p in range(4):
        def inv(v, p=p):
            return 1.0 / float(model.power_limited_acceleration(
                v, drive=model.drive(v, phase=p)))
        t += quad(inv, bounds[p], bounds[p + 1], epsabs=1e-10, epsrel=1e-12, limit=500)[0]
    if not run.wheel_slip:
        assert run.time_to_top_speed == pytest.approx(t, abs=1e-6)


def test_hold_at_a_phase_change(reference):
    """With a poor fixed-ratio CVT efficiency the acceleration jumps from
    positive to negative where overdrive begins: the car holds that speed,
    reached in finite time, and covers the rest at it."""
    vehicle = reference.replace(cvt_efficiency_fixed=0.15)
    ratio = 7.0
    model = Model.of(vehicle, ratio)
    speed, limit, finite = top_speed(model)
    if not (finite and limit == "resistance"):
        pytest.skip("this vehicle has no hold at a phase change")
    run = simulate_exact(vehicle, ratio)
    assert run.top_speed == pytest.approx(speed, abs=1e-12)
    assert run.time_to_top_speed is not None
    if run.distance_to_top_speed < run.settings.distance:
        expected = run.time_to_top_speed + (
            run.settings.distance - run.distance_to_top_speed) / speed
        assert run.traversal_time == pytest.approx(expected, abs=1e-12)
    # The stepping solver agrees to first order. Here the acceleration drops
    # by most of itself where the clutch locks up (V_e: from eq 24 at the
    # driveline efficiency to eq 16 at 15 %), and the stepping solver keeps the
    # old acceleration for up to one step past it; with a small acceleration
    # afterwards that costs up to ~7 s per s of step (a sawtooth in dt).
    # Bound: 10 dt.
    for dt in (1e-3, 5e-4):
        step = simulate_stepping(vehicle, ratio, RunSettings(time_step=dt))
        assert step.top_speed == pytest.approx(speed, abs=1e-12)
        assert abs(step.traversal_time - run.traversal_time) <= 10 * dt
        assert abs(step.time_to_top_speed - run.time_to_top_speed) <= 10 * dt


def test_cannot_start(reference):
    """Rolling resistance above what the clutch delivers at rest: eq 15 <= 0
    at v = 0. Both solvers say so in the same way."""
    vehicle = reference.replace(rolling_resistance_coefficient=0.4)
    ratio = 2.0
    assert top_speed(Model.of(vehicle, ratio))[1] == "none"
    run = simulate_exact(vehicle, ratio)
    step = simulate_stepping(vehicle, ratio)
    assert run.status == step.status == CANNOT_START
    assert run.message == step.message
    assert run.traversal_time is None and run.time_to_top_speed is None
    assert run.top_speed == 0.0 and run.top_speed_limit == "none"
    assert len(run.series["time"]) == 1
    batch = summarize_exact(vehicle, [ratio, 8.0])
    assert batch.status[0] == CANNOT_START and batch.status[1] == COMPLETED
    assert math.isnan(batch.traversal_time[0])


def test_slipping_ratio(reference):
    """Slip starts where eq 15 first exceeds eq 28 (common.slip_onset), ends
    where the tyre surface speed is back down to the vehicle speed, and the
    vectorised sliding integrator agrees with solve_ivp (DOP853, same
    tolerances) to 1e-9 s and 1e-9 m/s (both are converged to ~1e-12)."""
    ratio = _ratios(reference, "slip")
    model = Model.of(reference, ratio)
    run = simulate_exact(reference, ratio)
    assert run.wheel_slip and run.slip_time > 0
    span = run.slips[0]
    assert span.start_speed == pytest.approx(slip_onset(model), abs=1e-9)
    ref = slip_reference(model, span.start_time, span.start_distance, span.start_speed,
                run.settings.distance, run.settings.max_time, Accuracy())
    assert ref.t_end == pytest.approx(span.end_time, abs=1e-9)
    assert ref.v_end == pytest.approx(span.end_speed, abs=1e-9)
    assert ref.s_end == pytest.approx(span.end_distance, abs=1e-9)
    series = run.series
    sliding = series["wheel_slip"]
    inside = (series["time"] > span.start_time) & (series["time"] < span.end_time)
    assert np.all(sliding[inside])
    assert np.all(series["wheel_speed"][inside] >= series["speed"][inside] - 1e-9)
    # While sliding the car accelerates at eq 28 with mu_k.
    np.testing.assert_allclose(series["acceleration"][inside & sliding],
                               model.road(series["speed"][inside & sliding]).sliding_acceleration,
                               rtol=1e-12)


@pytest.mark.slow
def test_series(reference):
    """The time series has every column, runs in time order from rest to the
    end of the run, holds every phase change at its boundary speed, and passes
    through the distance at the traversal time."""
    for kind in ("governor", "slip", "resistance"):
        ratio = _ratios(reference, kind)
        run = simulate_exact(reference, ratio)
        series = run.series
        assert set(name for name, _ in SERIES_COLUMNS) <= set(series)
        n = len(series["time"])
        assert 200 <= n <= 5000
        assert all(len(series[name]) == n for name, _ in SERIES_COLUMNS)
        t = series["time"]
        assert t[0] == 0.0 and np.all(np.diff(t) >= 0)
        end = max(run.traversal_time, run.time_to_top_speed or 0.0)
        assert t[-1] == pytest.approx(end, abs=1e-9)
        assert np.all(np.diff(series["distance"]) >= -1e-12)
        # Distance at the traversal time, by linear interpolation of a dense series.
        s_at = np.interp(run.traversal_time, t, series["distance"])
        assert s_at == pytest.approx(run.settings.distance, rel=1e-3)
        # Phase spans are contiguous and in the paper's order.
        names = [p.name for p in run.phases]
        assert names == sorted(names, key=PHASES.index)
        for a, b in zip(run.phases, run.phases[1:]):
            assert a.end_time == b.start_time
        bounds = (0.0,) + tuple(float(b) for b in Model.of(reference, ratio).boundaries)
        for span in run.phases:
            if not run.wheel_slip and span.name != "clutching":
                assert span.start_speed == pytest.approx(bounds[PHASES.index(span.name)],
                                                         abs=1e-9)


@pytest.mark.slow
def test_blocks_and_processes_change_nothing(reference):
    """More ratios than one block and than a batch one process takes, in one
    process and shared out to two: each ratio's arithmetic is the same, so
    the same figures but for rounding (Newton's iterations for s(v) = distance
    stop when the whole batch has converged, so a ratio may get one more)."""
    acc = DEFAULT_ACCURACY
    grid = np.linspace(3.0, 16.0, max(acc.block, acc.process_min) + 37)
    one = summarize_exact(reference, grid, workers=1)
    two = summarize_exact(reference, grid, workers=2)
    small = summarize_exact(reference, grid[:: 97])
    assert one.wheel_slip.any() and not one.wheel_slip.all()
    np.testing.assert_array_equal(one.status, two.status)
    for name in ("traversal_time", "time_to_top_speed", "slip_time", "top_speed"):
        np.testing.assert_allclose(getattr(one, name), getattr(two, name),
                                   rtol=0.0, atol=1e-12, equal_nan=True)
        np.testing.assert_allclose(getattr(one, name)[:: 97], getattr(small, name),
                                   rtol=0.0, atol=1e-12, equal_nan=True)


def test_coarse_samples_flag_what_may_hide_a_root():
    """The coarse scan's check: a parabola dipping below zero between two
    samples of the same sign is flagged, and so is one grazing zero from
    above; one well clear of zero, a straight line through zero (a sign
    change the scan sees) and a constant are not."""
    from cvtsim.model.limits import may_hide_a_root

    x = np.linspace(0.0, 1.0, 12)
    mid = 0.5 * (x[5] + x[6])  # halfway between two samples
    rows = np.stack([
        (x - mid) ** 2 - 0.2 * (x[6] - x[5]) ** 2,  # two roots between samples 5 and 6
        (x - mid) ** 2 + 1e-6,  # grazes zero
        (x - mid) ** 2 + 0.5,  # clear of zero
        x - mid,  # one sign change, seen
        np.full_like(x, 3.0),
    ])
    flags = may_hide_a_root(rows)
    assert flags.tolist() == [True, True, False, False, False]


#: Vehicles (inputs only) that once broke the exact solver, found by random
#: search against the stepping solver: the sliding wheels held at the end of
#: shifting (the fixed-ratio efficiency is so low that eq 29 turns negative
#: across it); tyres sliding with no sliding speed (at the onset, in the
#: clutching phase, eq 29 would slow the wheels below the vehicle); and a
#: slide that carries the car past its drag-limited top speed.
REGRESSIONS = [
    (dict(mass=198.234, static_friction=0.50426, rolling_resistance_coefficient=0.10040,
          drag_coefficient=0.94792, wheel_inertia=1.69466, primary_inertia=0.0084563,
          cvt_efficiency_fixed=0.59685, idle_clutch_torque=11.836, kinetic_friction=0.45510),
     15.5277),
    (dict(mass=168.740, static_friction=0.93042, rolling_resistance_coefficient=0.048684,
          drag_coefficient=0.42072, wheel_inertia=0.37251, primary_inertia=0.0052451,
          cvt_efficiency_fixed=0.50549, cvt_efficiency_shifting=0.69533,
          idle_clutch_torque=10.706, grade=0.093594, hitch_force_longitudinal=56.332,
          hitch_height=0.39827, kinetic_friction=0.77764), 15.5204),
    (dict(mass=160.003, static_friction=0.50191, rolling_resistance_coefficient=0.13696,
          drag_coefficient=0.90381, wheel_inertia=0.63881, primary_inertia=0.0077346,
          cvt_efficiency_fixed=0.65608, cvt_efficiency_shifting=0.85006,
          idle_clutch_torque=8.7058, grade=0.095168, hitch_force_longitudinal=55.513,
          hitch_height=0.12233, kinetic_friction=0.41176), 7.76156),
]


#: A car whose tyres slip from rest, sliding with no sliding speed: once the
#: wheels spin up, a trial step of 2 s took the clutching phase's formula far
#: past the phase, overflowed, and its error estimate (NaN) let it through;
#: the slide then never ended (found by random search).
REGRESSIONS.append((
    dict(mass=351.958, static_friction=0.535559, kinetic_friction=0.528513,
         rolling_resistance_coefficient=0.120425, drag_coefficient=0.88341,
         wheel_inertia=1.99692, primary_inertia=0.000130063, cvt_efficiency_fixed=0.612958,
         cvt_efficiency_shifting=0.947658, idle_clutch_torque=12.0859, grade=0.143706,
         final_drive_ratio=1.67049, driveshaft_inertia=0.00272867, idle_speed=1665.95,
         engagement_speed=1874.77, shift_speed=2326.09, governed_speed=2827.81,
         torque_polynomial=(-5.83274e-07, 0.00511945, 4.37597), cvt_low_ratio=3.88930,
         cvt_high_ratio=0.994984, tyre_radius=0.236178, wheelbase=1.84516,
         cg_height=0.308249, cg_to_front_axle=1.36477, aero_center_height=0.310382,
         frontal_area=1.05903, gearbox_efficiency=0.945365, cv_joint_efficiency=0.952445),
    9.64517))


#: Tyres that slip from rest with no sliding speed until eq 15 is back within
#: eq 28 at 1.08 m/s: a 2.7 s step (the solution is that smooth) went past
#: it, and the margin's sign at the step's ends did not show it; a longest
#: step puts that right (found by random search).
REGRESSIONS.append((
    dict(mass=148.510, static_friction=0.670519, kinetic_friction=0.527076,
         rolling_resistance_coefficient=0.133521, drag_coefficient=0.00974904,
         wheel_inertia=1.80508, primary_inertia=5.49385e-05, cvt_efficiency_fixed=0.649952,
         cvt_efficiency_shifting=0.919918, idle_clutch_torque=14.6917, grade=-0.0649314,
         idle_speed=1222.27, engagement_speed=1500.30, shift_speed=2545.92,
         governed_speed=2545.92, torque_polynomial=(-2.21992e-06, 0.00892176, 2.14523),
         cvt_low_ratio=2.57861, cvt_high_ratio=0.919552, tyre_radius=0.226705,
         wheelbase=1.60999, cg_height=0.516661, cg_to_front_axle=0.655465,
         aero_center_height=0.442146, frontal_area=0.976695, gearbox_efficiency=0.905128,
         cv_joint_efficiency=0.920796),
    5.55165))


#: More found by random search (full precision: they sit on knife edges):
#: the wheels' surface speed, back down to the car's from a gap of zero,
#: went on falling without the slide ending (it ran away to -4e24 m/s and
#: hung); tyres whose grip would have lasted no time at all (mu_k = mu, at
#: the start of shifting) slid and gripped 10,000 times over at one speed,
#: where they go on sliding with no sliding speed; a slide that left the car
#: above a phase boundary it is held at, which it then passed on the way
#: down; a slide that ended exactly on a phase boundary, taken as held there
#: though eq 15 below it slows the car too.
REGRESSIONS += [
    (dict(mass=420.61635942572065, static_friction=0.34135061625512164,
          kinetic_friction=0.31113429769626355,
          rolling_resistance_coefficient=0.011653233983314675,
          drag_coefficient=0.6956064895593644, wheel_inertia=2.1923349661313263,
          primary_inertia=0.00011558436669642772, cvt_efficiency_fixed=0.6093184886999335,
          cvt_efficiency_shifting=0.9760794082061947, idle_clutch_torque=13.25282530380513,
          grade=-0.11530559550116126, idle_speed=1522.2024894846913,
          engagement_speed=1626.5256091738197, shift_speed=2402.7768033754064,
          governed_speed=2402.7768033754064,
          torque_polynomial=(-1.8244266901084925e-06, 0.006967152588871062, 7.52869919043512),
          cvt_low_ratio=2.9080661426865286, cvt_high_ratio=1.1278120590610137,
          tyre_radius=0.28052443577132335, wheelbase=1.835521916320158,
          cg_height=0.3999684178477162, cg_to_front_axle=0.710589677229086,
          aero_center_height=0.7760368264051541, frontal_area=0.5423169714776472,
          gearbox_efficiency=0.8383414161252135, cv_joint_efficiency=0.9713880866514822),
     4.701205121971272),
    (dict(mass=245.47853727874272, static_friction=1.0562286720764997,
          kinetic_friction=1.0562286720764997,
          rolling_resistance_coefficient=0.03371624618975144,
          drag_coefficient=0.852969605216389, wheel_inertia=1.2114570541322744,
          primary_inertia=4.12388584629036e-05, cvt_efficiency_fixed=0.5893213883479289,
          cvt_efficiency_shifting=0.6234596947318658, idle_clutch_torque=14.297316652472395,
          grade=-0.10625036063308617), 15.310348462543637),
    (dict(mass=125.39582618821863, static_friction=0.5094914651915041,
          kinetic_friction=0.45718197155142604,
          rolling_resistance_coefficient=0.014778924046613634,
          drag_coefficient=0.7078799640674096, wheel_inertia=1.4542347162221179,
          primary_inertia=0.0012942246288713554, cvt_efficiency_fixed=0.5621707860448761,
          cvt_efficiency_shifting=1.0, idle_clutch_torque=6.304713564908942,
          grade=0.26306239321850233, hitch_force_longitudinal=178.9932999123401,
          hitch_height=0.5989805322591064), 15.329272203589188),
    (dict(kinetic_friction=0.3857, wheel_inertia=1.7407878031594672, primary_inertia=0.0001177,
          cvt_efficiency_fixed=0.564068733418532, hitch_force_longitudinal=218.6,
          torque_polynomial=(-2.973588587192367e-06, 0.011817930886544934, 4.837860192535207),
          cvt_high_ratio=1.052, wheelbase=1.8102408804850836,
          cg_to_front_axle=0.43215470062093697, gearbox_efficiency=0.8365,
          cv_joint_efficiency=0.9146626426661724), 13.188846312948428),
]


#: A slide that ends as the car reaches the governed speed with the wheels
#: held there: it ended one bit below it, and the car then slowed down
#: instead of being governed (the grip now sets the car's speed to the
#: wheels', to the bit).
REGRESSIONS.append((
    dict(mass=255.83067730208228, static_friction=0.5228537201750816,
         kinetic_friction=0.370541481947132, rolling_resistance_coefficient=0.02273891886302851,
         drag_coefficient=0.43833896104150366, wheel_inertia=2.4825501993505243,
         primary_inertia=0.0001651545525792437, cvt_efficiency_fixed=0.9900422084594611,
         cvt_efficiency_shifting=0.6589169452250287, idle_clutch_torque=11.030196825602824,
         grade=0.2514573878726007, idle_speed=1293.228154271976,
         engagement_speed=1975.5782698381086, shift_speed=2375.79025779918,
         governed_speed=2472.3583884149534,
         torque_polynomial=(-1.8402937916947572e-06, 0.0065160994411182635, 10.30716255706537),
         cvt_low_ratio=3.5242389677468204, cvt_high_ratio=1.1909317633718892,
         tyre_radius=0.300555316600299, wheelbase=1.7490674737395193,
         cg_height=0.5572232175515597, cg_to_front_axle=0.47162349421725497,
         aero_center_height=0.09061771121156681, frontal_area=0.8849969793015329,
         gearbox_efficiency=0.9342964108869832, cv_joint_efficiency=0.9824832718530792),
    11.049278485132627))


@pytest.mark.slow
@pytest.mark.parametrize("case", range(len(REGRESSIONS)))
def test_unusual_slides_agree_with_stepping(reference, case):
    """The regression vehicles: same status and slip as the stepping solver,
    traversal time within its first-order error. The acceleration jumps at
    phase changes and slip events here, so the error constant is larger than
    for the reference car: allow 10 s per s of step (the worst seen over 240
    random vehicles was ~8) at dt = 0.5 ms, and require it to shrink at 0.25 ms
    to within the same bound."""
    changes, ratio = REGRESSIONS[case]
    vehicle = reference.replace(**changes)
    run = simulate_exact(vehicle, ratio)
    assert run.status == COMPLETED and run.wheel_slip
    fine = simulate_exact(vehicle, ratio, accuracy=FINE)
    assert run.traversal_time == pytest.approx(fine.traversal_time, abs=1e-6)
    batch = summarize_exact(vehicle, [ratio])
    assert batch.traversal_time[0] == pytest.approx(run.traversal_time, abs=1e-12)
    for dt in (5e-4, 2.5e-4):
        step = simulate_stepping(vehicle, ratio, RunSettings(time_step=dt))
        assert step.status == run.status and step.wheel_slip
        assert abs(step.traversal_time - run.traversal_time) <= 10 * dt
        assert abs(step.slips[-1].end_time - run.slips[-1].end_time) <= 10 * dt


#: A car that barely moves off (a weak clutch on a 28 % grade: eq 15 is
#: 0.008 m/s^2 at rest, 4 m/s^2 at engagement), found by random search: the
#: map of the clutching phase grades its panels towards the phase's end, so
#: dt/dv's peak at rest was under-resolved (0.013 s off in 17.5 s).
SLOW_START = (dict(mass=208.940, static_friction=0.70547, kinetic_friction=0.61854,
                   rolling_resistance_coefficient=0.0, drag_coefficient=0.47930,
                   wheel_inertia=0.12660, primary_inertia=0.0049720,
                   cvt_efficiency_fixed=0.52808, cvt_efficiency_shifting=0.61829,
                   idle_clutch_torque=4.9788, grade=0.27668, transmission_inertia=0.0053013),
              8.90668)


@pytest.mark.slow
def test_a_near_standstill_is_resolved(reference):
    """SLOW_START: the panels where dt/dv varies steeply are halved until
    they converge, so the default accuracy agrees with the fine one to well
    within 1e-6 s (1e-9 s: both converge to ~1e-12 s here), the batch with
    the single run, and the stepping solver converges towards it (its error
    shrinks with the step, within 2 s per s of step)."""
    changes, ratio = SLOW_START
    vehicle = reference.replace(**changes)
    run = simulate_exact(vehicle, ratio)
    fine = simulate_exact(vehicle, ratio, accuracy=FINE)
    assert run.status == COMPLETED and not run.wheel_slip
    assert run.phases[1].start_time > 9.0  # the clutching phase takes over 9 s
    assert run.traversal_time == pytest.approx(fine.traversal_time, abs=1e-9)
    batch = summarize_exact(vehicle, np.array([ratio] + [ratio * 1.01] * 70))
    assert batch.traversal_time[0] == pytest.approx(run.traversal_time, abs=1e-12)
    errors = [abs(simulate_stepping(vehicle, ratio, RunSettings(time_step=dt)).traversal_time
                  - run.traversal_time) for dt in (1e-3, 2.5e-4)]
    assert errors[1] < errors[0] <= 2.0 * 1e-3
    # The series has no repeated rows (padded panels of no width, panel ends).
    t, phase = run.series["time"], run.series["phase"]
    assert np.all(np.diff(t) >= 0.0)
    assert not np.any((np.diff(t) == 0.0) & (np.diff(phase) == 0))


def test_a_phase_that_ends_nearly_stalled_is_resolved(reference):
    """A heavy, poorly efficient car whose shifting phase ends with eq 15 at
    3e-4 m/s^2 (26 s of shifting): the panels' dt/dw varied too little
    between nodes to be flagged, yet the default accuracy was 1.2e-5 s off;
    the panels whose Legendre tail is large are now halved too (found by
    random search)."""
    vehicle = reference.replace(
        mass=367.14150341259756, static_friction=1.1955214765236004,
        kinetic_friction=1.1955214765236004, rolling_resistance_coefficient=0.1112956160644696,
        drag_coefficient=0.6602504061238084, wheel_inertia=1.0031090981251702,
        primary_inertia=0.019273080649021467, cvt_efficiency_fixed=0.522023273586683,
        cvt_efficiency_shifting=0.5455345616346811, idle_clutch_torque=14.71101834670411,
        grade=0.03368671180550861, hitch_force_longitudinal=195.85943721255853,
        hitch_height=0.08258123020701348, hitch_force_vertical=-176.10990407949043,
        hitch_to_rear_axle=0.3527508903608641, final_drive_ratio=1.7084594465186227,
        driveshaft_inertia=0.0026423131988581117)
    ratio = 14.148036618289733
    run = simulate_exact(vehicle, ratio)
    fine = simulate_exact(vehicle, ratio, accuracy=FINE)
    # (held at the end of shifting: the run ends there, no overdrive follows)
    assert not run.wheel_slip and run.top_speed_limit == "phase_boundary"
    assert run.phases[-1].name == "shifting" and run.phases[-1].end_time > 25.0
    assert run.traversal_time == pytest.approx(fine.traversal_time, abs=1e-9)


@pytest.mark.slow
def test_a_car_that_cannot_quite_move_off_stays_cheap(reference):
    """Eq 15 at rest of 3e-6 m/s^2, a rounding error's worth of the forces
    behind it: the clutching phase's panels never agree to refine_tol, so
    their halving stops at refine_panels (it once made 15,807 panels, and a
    batch holding this ratio took 8 s and 2.4 GB; found by random search).
    The run is the same in a batch as alone, and as the stepping solver's."""
    vehicle = reference.replace(
        mass=315.005900624171, rolling_resistance_coefficient=0.12111649631139201,
        idle_clutch_torque=8.54850970495994, grade=0.23043083121075147,
        hitch_force_longitudinal=-53.65192968974168)
    settings = RunSettings(max_time=120.0)
    ratios = np.append(np.linspace(3.0, 16.0, 100), 9.3691)
    batch = summarize_exact(vehicle, ratios, settings)
    run = simulate_exact(vehicle, 9.3691, settings)
    step = simulate_stepping(vehicle, 9.3691, RunSettings(max_time=120.0, time_step=5e-4))
    assert batch.status[-1] == run.status == step.status == DISTANCE_NOT_COVERED
    assert len(run.series["time"]) < 50 * 256 + 1000


def test_a_slip_that_would_begin_after_max_time(reference):
    """A car (a heavy hitch load) that creeps for 200 s before its tyres
    slip: the slide would begin after max_time = 120 s; the run stops at
    max_time (the sliding integrator was once handed a negative step there
    and looped for ever; found by random search)."""
    changes = dict(
        mass=193.81258234669326, static_friction=0.5568549071301796,
        kinetic_friction=0.3141663207490184, rolling_resistance_coefficient=0.03440870792556276,
        drag_coefficient=0.0, wheel_inertia=1.6499928800098447,
        primary_inertia=0.0013705166140223625, cvt_efficiency_fixed=0.7926138419894524,
        cvt_efficiency_shifting=0.8859322789814896, idle_clutch_torque=4.947766854617099,
        grade=0.0, hitch_force_longitudinal=178.03236989028585, hitch_height=0.365219732697305,
        hitch_force_vertical=134.83230607238545, hitch_to_rear_axle=0.5879868982295752,
        idle_speed=1797.6901235174469, engagement_speed=2304.6937866232606,
        shift_speed=3691.4803749869316, governed_speed=4161.539980418061,
        torque_polynomial=(-9.569090144450419e-07, 0.011579997662425606, 10.88315352642172),
        cvt_low_ratio=2.597622794763453, cvt_high_ratio=0.8449001975231936,
        tyre_radius=0.346552133178189, wheelbase=1.8832950262675718,
        cg_height=0.43879362125820603, cg_to_front_axle=0.7727040632188824,
        aero_center_height=0.7411456247213754, frontal_area=1.2111721616594695,
        gearbox_efficiency=0.9916179558672917, cv_joint_efficiency=0.9131634624741545)
    vehicle = reference.replace(**changes)
    settings = RunSettings(max_time=120.0)
    import signal

    _hang_guard(60)
    try:
        batch = summarize_exact(vehicle, [7.2500425356614], settings)
        run = simulate_exact(vehicle, 7.2500425356614, settings)
        longer = summarize_exact(vehicle, [7.2500425356614], RunSettings(max_time=600.0))
    finally:
        signal.alarm(0)
    assert batch.slip_time[0] == 0.0 and not run.wheel_slip
    assert longer.slip_time[0] > 0.0  # given the time, it does slip


def test_phases_at_once_or_one_by_one(reference):
    """Rows in different phases are evaluated phase by phase, as slices
    (rows sorted by phase) or as subsets: the same floats either way, and
    the same as each row evaluated alone."""
    from cvtsim.model import limits, phases

    rng = np.random.default_rng(7)
    ratios = rng.uniform(3.0, 16.0, 60)
    phase = rng.integers(0, 5, 60)
    model = Model.of(reference, ratios)
    bounds = model.bounds()
    lo, hi = bounds[np.arange(60), np.minimum(phase, 3)], bounds[np.arange(60), 4]
    x = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 7)
    results = []
    for order in (None, np.argsort(phase, kind="stable")):
        k = np.arange(60) if order is None else order
        a, margin = limits.in_phases(phases.grip, model.take(k), x[k], phase[k])
        back = np.empty_like(a), np.empty_like(margin)
        back[0][k], back[1][k] = a, margin
        results.append(back)
    for other in results[1:]:
        np.testing.assert_array_equal(other[0], results[0][0])
        np.testing.assert_array_equal(other[1], results[0][1])
    for i in (0, 17, 59):
        alone = limits.in_phases(phases.grip, model.take(slice(i, i + 1)),
                                 x[i:i + 1], phase[i:i + 1])
        np.testing.assert_array_equal(alone[0][0], results[0][0][i])


def _hang_guard(seconds):
    """Fail (not hang) if the block takes far longer than it can: a guard
    against an endless loop, not a timing."""
    import signal

    def fail(*_):
        raise AssertionError(f"no result after {seconds} s: an endless loop")

    signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)


@pytest.mark.slow
def test_grip_right_after_a_slide_does_not_slip_again_forever():
    # A vehicle from the random-vehicle tests: after its slide the tyres grip
    # where the slip margin is zero to rounding; evaluated again it came out
    # 1e-16 above zero, and slides of no length followed one another without
    # end. Accuracy.regrip_margin makes the regrip stick.
    from cvtsim.io.vehiclefile import reference_vehicle

    car = reference_vehicle().replace(
        mass=243.0349923729873, wheelbase=1.9476885204823504,
        cg_to_front_axle=1.1615594061093186, cg_height=0.6374458992803714,
        drag_coefficient=0.1725753054491483, frontal_area=1.0864773992875174,
        aero_center_height=0.07366363082199513, tyre_radius=0.3128727607064332,
        static_friction=0.3, kinetic_friction=0.27017596572477814,
        rolling_resistance_coefficient=0.04436702500248258,
        torque_polynomial=(-2.6487420123986536e-06, 0.005997617140093205, 10.552911492796294),
        idle_speed=1737.2719269347836, governed_speed=3212.6897126550602, cvt_low_ratio=2.5,
        cvt_high_ratio=0.7606208529195385, engagement_speed=2239.7835355624015,
        shift_speed=3212.0284036144217, idle_clutch_torque=14.44289612659101,
        gearbox_ratio=5.678405377663833, gearbox_efficiency=0.8535021800536282,
        cv_joint_efficiency=0.9929927831029559, primary_inertia=2.2250738585072014e-308,
        transmission_inertia=1e-13, wheel_inertia=1.7409731239327686,
        grade=-0.07281613720039956)
    settings = RunSettings(time_step=2e-3, max_time=120.0)
    _hang_guard(120)
    try:
        exact = simulate_exact(car, None, settings)
        stepping = simulate_stepping(car, None, settings)
    finally:
        import signal
        signal.alarm(0)
    assert exact.completed and exact.wheel_slip
    # first order at 2 ms: within a few steps of the paper's method
    assert exact.traversal_time == pytest.approx(stepping.traversal_time, abs=10 * 2e-3)


def test_a_run_that_slips_without_end_is_stopped_with_a_message():
    from cvtsim.io.vehiclefile import reference_vehicle

    run = simulate_exact(reference_vehicle(), 9.0, accuracy=Accuracy(max_slides=0))  # slips once
    assert run.status == "distance_not_covered"
    assert "slipped and gripped again" in run.message
    assert run.traversal_time is None


@pytest.mark.slow
def test_sliding_wheels_pass_a_phase_of_no_width():
    # shift speed = governed speed: no overdrive. Sliding wheels that reach the
    # end of shifting are at the governor at once; they used to run on in
    # overdrive's formulas, and the car slid on past its governed speed.
    car = Vehicle(
        mass=120.0, wheelbase=2.0, cg_to_front_axle=0.75, cg_height=0.5, drag_coefficient=0.0,
        frontal_area=1.0, aero_center_height=0.0, tyre_radius=0.25, static_friction=1.0,
        kinetic_friction=0.5, rolling_resistance_coefficient=0.0,
        torque_polynomial=(-5e-07, 0.0078125, 2.0), idle_speed=1200.0, governed_speed=1450.0,
        cvt_low_ratio=3.0, cvt_high_ratio=1.0, engagement_speed=1250.0, shift_speed=1450.0,
        idle_clutch_torque=3.0, gearbox_ratio=7.0, gearbox_efficiency=1.0,
        cv_joint_efficiency=1.0, primary_inertia=0.0, transmission_inertia=0.0,
        wheel_inertia=1.0)
    exact = simulate_exact(car)
    stepping = simulate_stepping(car, None, RunSettings(time_step=1e-4))
    assert exact.wheel_slip and stepping.wheel_slip
    assert exact.series["speed"].max() <= exact.top_speed * (1 + 1e-12)
    # first order: at 0.1 ms the stepping run is within a few steps
    assert exact.traversal_time == pytest.approx(stepping.traversal_time, abs=1e-3)
    assert exact.slips[-1].end_time == pytest.approx(stepping.slips[-1].end_time, abs=1e-3)
    assert [p.name for p in exact.phases] == [p.name for p in stepping.phases]


@pytest.mark.parametrize("distance", [1e-9, 1e-6, 1e-4])
def test_a_tiny_distance_is_timed_exactly(reference, distance):
    # Issue 10, item 8: 1e-6 m came out 12 % long (Newton for the distance,
    # from a guess linear in w where s grows as w^2 from rest, overshot and
    # was still halving its way back after its 8 iterations). From rest s = a0 t^2 / 2 + O(t^3), so
    # t = sqrt(2 d / a0) to a relative error of the order of the speed
    # reached against a0's own scale: at most 1e-3 (measured 3e-5 at 1e-4 m,
    # 3e-7 at 1e-6 m); the old answer was 0.12 off.
    from cvtsim.model import phases

    a0 = phases.grip(Model.of(reference, None), 0, 0.0)[0]
    run = simulate_exact(reference, None, RunSettings(distance=distance))
    assert run.traversal_time == pytest.approx(math.sqrt(2 * distance / a0), rel=1e-3)
    assert run.speed_at_distance == pytest.approx(math.sqrt(2 * distance * a0), rel=1e-3)


@pytest.mark.parametrize("solver", ["exact", "stepping"])
def test_slips_and_phases_end_with_the_run(reference, solver):
    # Issue 10, item 6: phase and slip tables ran past the end of the run (a
    # slide listed to 8.40 s in a 5.68 s run). A drag-limited car (no time to
    # top speed, so the run ends at the distance) sliding from 0.19 s on at
    # ratio 9 over 0.5 m ends inside its slide: the slide is cut at the end.
    from cvtsim.simulate import simulate

    car = reference.replace(frontal_area=6.0)
    run = simulate(car, 9.0, RunSettings(distance=0.5), solver=solver)
    assert run.time_to_top_speed is None and run.wheel_slip
    end = float(run.series["time"][-1])
    # the stepping run ends at the end of the step that covers the distance
    assert end == pytest.approx(run.traversal_time, abs=run.settings.time_step)
    assert run.slips[-1].end_time == pytest.approx(end, abs=1e-12)
    for span in run.slips + run.phases:
        assert span.start_time <= span.end_time <= end + 1e-12
    starts = [p.start_time for p in run.phases]
    assert starts == sorted(starts) and run.phases[-1].end_time == pytest.approx(end)
    # The reference car at ratio 2 (the shifting from 12.30 s back to 9.35 s).
    slow = simulate(reference, 2.0, solver=solver)
    ends = [p.end_time for p in slow.phases]
    assert ends == sorted(ends) and ends[-1] <= slow.series["time"][-1] + 1e-12
