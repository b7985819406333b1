"""Issue 10, items 4, 5 and 7: the two solvers and the studies agree with
themselves and with each other, on cars found by fuzzing and on random ones."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

from cvtsim.analysis.min_time import min_time_ratio
from cvtsim.analysis.optimum import optimize
from cvtsim.analysis.traction_limit import slips, traction_limited_ratio
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.simulate import simulate, simulate_batch
from tests.support.strategies import vehicles

# Cars found by fuzzing (uniform draws over the ranges of tests.support.strategies.vehicles).
COMMON = dict(traction_check="force")
#: Resistance-limited top speed (never reached); the model's first onset,
#: 7.30 m/s at ratio 2.676, comes after the 150 ft are covered (6.02 m/s);
#: sliding on mu_k it cannot hold its speed against rolling resistance.
SLOW_SLIDER = dict(
    mass=328.16603281009475, wheelbase=1.7549546669624398, cg_height=0.671098211576952,
    cg_to_front_axle=0.6354326705187175, drag_coefficient=0.7401570963563177,
    frontal_area=1.284805074033325, aero_center_height=0.11871381546707793,
    tyre_radius=0.3007515774928057, static_friction=0.3564439399391036,
    kinetic_friction=0.1991243555352315, rolling_resistance_coefficient=0.11711917242232373,
    torque_polynomial=(-1.8045587317808402e-06, 0.00886298691993632, 5.987660699565819),
    idle_speed=1550.349919884356, governed_speed=4002.783581132345,
    cvt_low_ratio=3.222278986692324, cvt_high_ratio=0.7064330964529907,
    engagement_speed=2000.843018148247, shift_speed=3716.7029551246346,
    idle_clutch_torque=13.656587207651135, gearbox_ratio=5.959001882451044,
    gearbox_efficiency=0.9204805443208088, cv_joint_efficiency=0.9685260129578962,
    primary_inertia=0.005915752228288975, transmission_inertia=0.0012056816725127051,
    wheel_inertia=0.35995718003542737, grade=-0.042985228862398556)
#: Top speed held at a phase boundary (finite), slip from 9.59 m/s at ratio
#: 1.2547, a slide that lasts to max_time.
ENDLESS_SLIDE = dict(
    mass=129.87998818320025, wheelbase=1.420485488883911, cg_height=0.5832531396010059,
    cg_to_front_axle=0.3731757421105552, drag_coefficient=0.5123883482008852,
    frontal_area=1.3711276514152404, aero_center_height=0.4198044657764164,
    tyre_radius=0.2743212048525264, static_friction=0.33912953240875143,
    kinetic_friction=0.27892146583046273, rolling_resistance_coefficient=0.08761748648943436,
    torque_polynomial=(-7.444065340249413e-07, 0.008725666798922505, 4.910489173552393),
    idle_speed=1694.9645306788516, governed_speed=2992.6945920451217,
    cvt_low_ratio=2.5506223880593137, cvt_high_ratio=0.6173132945926766,
    engagement_speed=2242.7398490777123, shift_speed=2793.2932593057367,
    idle_clutch_torque=7.906824183147181, gearbox_ratio=13.02700027729995,
    gearbox_efficiency=0.805321752343045, cv_joint_efficiency=0.9978760618294289,
    primary_inertia=0.00627527893879222, transmission_inertia=0.0022795708274955264,
    wheel_inertia=1.0611853846687989, grade=-0.06945930555924536)
#: On a 9.6 % grade its tyres spin at rest above ratio 12.97: it cannot start.
SPINS_AT_REST = dict(
    mass=335.1346207817139, wheelbase=1.5998516590742202, cg_height=0.6494106500466914,
    cg_to_front_axle=0.46957692506325743, drag_coefficient=0.6418167702325194,
    frontal_area=1.201508394498383, aero_center_height=0.4720787491807301,
    tyre_radius=0.3409660571515423, static_friction=0.8667380740928259,
    kinetic_friction=0.49710203143691967, rolling_resistance_coefficient=0.12585142023492119,
    torque_polynomial=(-2.4723983438240426e-06, 0.004944307127487285, 7.512384097996134),
    idle_speed=1479.2042432185508, governed_speed=2932.5886830707873,
    cvt_low_ratio=3.6759237210514595, cvt_high_ratio=0.8488800952067939,
    engagement_speed=2176.4147148120555, shift_speed=2823.57348834493,
    idle_clutch_torque=9.307653681822709, gearbox_ratio=11.94591974038889,
    gearbox_efficiency=0.9723112487805644, cv_joint_efficiency=0.9393604011690069,
    primary_inertia=0.016742330253010935, transmission_inertia=0.008123338925916143,
    wheel_inertia=0.2813146429792165, grade=0.167535150948432)

STEP = RunSettings(time_step=1e-3)


def car(inputs):
    return Vehicle(**inputs, **COMMON)


# -- item 4: the traction limit is where the runs themselves start to slip -----------

def test_a_slip_after_the_run_is_over_does_not_limit_the_ratio():
    # Fuzzed: optimize said "slip from 2.676" where neither solver's run
    # slips: the onset (7.30 m/s) comes after the distance, and the top speed
    # is never reached, so the run is over first. The pair is now the runs'.
    vehicle = car(SLOW_SLIDER)
    for solver in ("exact", "stepping"):
        assert not simulate(vehicle, 2.6761279032991148, STEP, solver).wheel_slip
    limit = traction_limited_ratio(vehicle, STEP, "exact")
    assert limit.found and limit.ratio > 2.7
    assert not simulate(vehicle, limit.ratio, STEP, "exact").wheel_slip
    assert simulate(vehicle, limit.slipping_ratio, STEP, "exact").wheel_slip
    # ... where the onset lies before the distance: the run slips.
    assert not slips(vehicle, limit.ratio, STEP)
    assert slips(vehicle, limit.slipping_ratio, STEP)


def test_a_sliding_car_that_cannot_hold_its_speed_stands_rather_than_reverses():
    # The same car over 400 m: sliding on mu_k it slows to rest at 338 m
    # (it drove backwards, to -2.4 m/s at 150 s, in the exact solver). Both
    # solvers stop it there; the stepping one within its first-order error
    # (a step's travel, 1 mm at 10 ms and under 10 m/s, over a 240 m slide:
    # 0.5 m is a generous bound).
    vehicle = car(SLOW_SLIDER)
    settings = RunSettings(distance=400.0, max_time=150.0, time_step=1e-2)
    exact = simulate(vehicle, 2.6761279032991148, settings, "exact")
    stepping = simulate(vehicle, 2.6761279032991148, settings, "stepping")
    for run in (exact, stepping):
        assert run.status == "distance_not_covered"
        assert run.series["speed"].min() >= 0.0
        assert run.series["speed"][-1] == 0.0
    assert exact.series["distance"][-1] == pytest.approx(stepping.series["distance"][-1], abs=0.5)
    assert np.all(np.diff(exact.series["distance"]) >= 0.0)


@pytest.mark.slow
def test_a_slide_to_max_time_before_the_top_speed_is_part_of_the_run():
    # Fuzzed: the top speed (a phase boundary) is reached in finite time, but
    # the slide from 26.1 s never ends: the exact run ended at the distance
    # (16.0 s) and listed no slip; the stepping run goes on looking for the
    # top speed to max_time and slides 574 s. Both now slide to max_time.
    vehicle = car(ENDLESS_SLIDE)
    settings = RunSettings(max_time=60.0, time_step=1e-3)
    exact = simulate(vehicle, 1.2547, settings, "exact")
    stepping = simulate(vehicle, 1.2547, settings, "stepping")
    for run in (exact, stepping):
        assert run.wheel_slip and run.time_to_top_speed is None
        assert run.slips[-1].end_time == pytest.approx(60.0)
        assert run.phases[-1].end_time == pytest.approx(60.0)
    # (the onset time to within a step of the stepping solver)
    assert exact.slips[0].start_time == pytest.approx(stepping.slips[0].start_time, abs=2e-3)
    assert exact.traversal_time == pytest.approx(stepping.traversal_time, rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["exact", "stepping"])
def test_tyres_that_spin_at_rest_are_a_slip_in_both_solvers(solver):
    # Fuzzed: the stepping solver listed the wheels spinning at rest as a
    # slip of no length, the exact one as none.
    vehicle = car(SPINS_AT_REST)
    run = simulate(vehicle, 13.1, STEP, solver)
    assert run.status == "cannot_start" and run.wheel_slip and run.slip_time == 0.0
    batch = simulate_batch(vehicle, [5.0, 13.1], STEP, solver)
    assert batch.wheel_slip.tolist() == [False, True]
    assert not simulate(vehicle, 12.0, STEP, solver).wheel_slip


#: The property's margin about the onset: ratios 3 % beyond the grip/slip pair.
#: Closer to the onset the first slide may be far shorter than a step (the
#: margin just touches eq 28) and the stepping solver (first order, 1 ms)
#: steps over it; fuzzing found agreement from 0.1 % above the pair on.
MARGIN = 0.03


@pytest.mark.slow
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles())
def test_exact_and_stepping_agree_on_slip_away_from_the_onset(vehicle):
    run_settings = RunSettings(time_step=1e-3, max_time=40.0)
    limit = traction_limited_ratio(vehicle, run_settings, "exact")
    assume(limit.found)
    for ratio in (limit.ratio * (1 - MARGIN), limit.slipping_ratio * (1 + MARGIN)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            exact = simulate(vehicle, ratio, run_settings, "exact")
            stepping = simulate(vehicle, ratio, run_settings, "stepping")
        assert exact.wheel_slip == stepping.wheel_slip, ratio
        assert exact.wheel_slip == (ratio > limit.ratio)


# -- item 5: the least time is the least of a dense sweep --------------------------------

@pytest.mark.slow
@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles())
def test_no_point_of_a_dense_sweep_beats_the_least_time(vehicle):
    # (max_time bounds the slides that last to it, the slow runs of a sweep)
    run_settings = RunSettings(max_time=30.0)
    minimum = min_time_ratio(vehicle, run_settings, "exact")
    assume(minimum.ratio is not None)
    ratios = minimum.sweep.gearbox_ratio
    grid = np.geomspace(ratios.min(), ratios.max(), 400)
    times = simulate_batch(vehicle, grid, run_settings, "exact").traversal_time
    best = np.nanmin(np.where(np.isfinite(times), times, np.nan)) if np.isfinite(times).any() \
        else math.inf
    # The search's runs are the same exact runs (to rounding, 1e-12 s); a
    # point of the 400 between the search's 400 dense points (denser: they span
    # the slip region only) can still land in a narrower dip than they resolve:
    # TOLERANCE bounds that.
    assert minimum.traversal_time <= best * (1 + DENSE_TOLERANCE)


#: Relative time the least-time search may leave to a 400-point sweep (see
#: cvtsim.analysis.min_time.DENSE_POINTS): measured on fuzzed cars.
DENSE_TOLERANCE = 1e-9


# -- item 7: the stepping optimize agrees with itself ----------------------------------

@pytest.mark.slow
def test_the_stepping_optimize_agrees_with_itself(reference):
    settings = RunSettings(time_step=2e-3)
    result = optimize(reference, settings, "stepping")
    limit = result.traction
    assert limit.found
    assert not simulate(reference, limit.ratio, settings, "stepping").wheel_slip
    assert simulate(reference, limit.slipping_ratio, settings, "stepping").wheel_slip
    # The model's onset (8.0323) is passed by 2 ms steps: the pair moved up.
    assert limit.slipping_ratio > 8.0323
    if not result.minimum.wheel_slip:
        assert result.min_time_ratio <= limit.ratio
    assert result.min_time_traversal_time <= result.traction_limited_traversal_time
    run = limit.run
    assert run.traversal_time == result.traction_limited_traversal_time and not run.wheel_slip


def test_the_stepping_phase_table_meets_the_top_speed(reference):
    # At 1 s the governor is reached 0.61 s into the last step: the phase
    # table put the governed phase's start at the step's end (7.00 s) while
    # "reached after" said 6.39 s.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = simulate(reference, 8.0314, RunSettings(time_step=1.0), "stepping")
    governed = run.phases[-1]
    assert governed.name == "governed"
    assert governed.start_time == pytest.approx(run.time_to_top_speed, rel=1e-12)
    assert governed.start_distance == pytest.approx(run.distance_to_top_speed, rel=1e-12)
    assert run.phases[-2].end_time == governed.start_time
