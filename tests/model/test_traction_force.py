"""The force traction check off level ground (issue 9): grades, hitches,
downhill, the paper's check kept, and the energy balance of each inertia
model in each phase."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cvtsim.analysis.optimum import optimize
from cvtsim.analysis.traction_limit import traction_limited_ratio
from cvtsim.errors import ParameterError
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.params.vehicle import RunSettings
from cvtsim.physics import cvt
from cvtsim.simulate import simulate
from tests.support.strategies import vehicles

#: A gripping row may sit above the traction limit by the margin at which the
#: tyres are let grip again after a slide (accuracy.regrip_margin, 1e-8 m/s^2
#: times the car's mass: about 1e-5 N), and by rounding: the tyre force and
#: mu W_r are sums of a few terms of up to 1e4 N, each good to about 1e-16 of
#: itself, so 1e-9 of the load is far above rounding and far below anything
#: physical (a real violation in the issue was 900 N).
ROUNDING = 1e-9


def _excess_allowed(vehicle, load):
    return vehicle.mass * DEFAULT_ACCURACY.regrip_margin + ROUNDING * np.abs(load)


def _check_rows(run):
    """Every gripping row pushes at most mu W_r; every speed before the top
    speed is at most the top speed."""
    s = run.series
    v = run.vehicle
    grip = ~s["wheel_slip"].astype(bool)
    available = v.static_friction * s["rear_axle_load"]
    excess = s["tyre_force"] - available
    assert np.all(excess[grip] <= _excess_allowed(v, available[grip])), \
        float(excess[grip].max())
    # The top speed bounds every speed reached (runs end at the distance or at
    # the top speed, whichever is later); 1e-12 relative is rounding of the
    # series' speeds (they are the solver's states, not recomputed).
    assert np.all(s["speed"] <= run.top_speed * (1 + 1e-12) + 1e-12)


@st.composite
def hill_and_sled_vehicles(draw):
    try:
        # (a drawn car the vehicle checks refuse, e.g. a drag coefficient of
        # 1e-103 that no computation resolves, is no example)
        base = draw(vehicles())
        return base.replace(
            grade=math.radians(draw(st.floats(-10.0, 35.0))),
            hitch_force_longitudinal=draw(st.floats(0.0, 1500.0)),
            hitch_height=draw(st.floats(0.0, 0.5)),
            hitch_force_vertical=draw(st.floats(-100.0, 300.0)),
            hitch_to_rear_axle=draw(st.floats(0.0, 0.6)),
            traction_check="force")
    except ParameterError:
        assume(False)


@pytest.mark.slow
@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(hill_and_sled_vehicles())
def test_force_check_holds_on_hills_and_behind_sleds(vehicle):
    run = simulate(vehicle, None, RunSettings(max_time=30.0))
    _check_rows(run)
    limit = traction_limited_ratio(vehicle, RunSettings(max_time=30.0))
    assume(limit.found)
    _check_rows(limit.run)
    assert not limit.run.wheel_slip
    # The search's pair is a true transition: its slipping ratio slips (within
    # the run, or, when the run ends at the distance below a top speed it only
    # approaches, at a speed the run does not reach).
    above = simulate(vehicle, limit.slipping_ratio, RunSettings(max_time=30.0))
    assert (above.wheel_slip or above.status == "cannot_start"
            or limit.onset_speed >= max(above.series["speed"]))
    _check_rows(above)
    _check_rows(simulate(vehicle, limit.ratio * 1.005, RunSettings(max_time=30.0)))


@pytest.mark.slow
def test_half_a_percent_above_the_traction_limited_ratio_slips(reference):
    for car in (reference, reference.replace(traction_check="force"),
                reference.replace(traction_check="force", grade=math.radians(10.0)),
                reference.replace(traction_check="force", hitch_force_longitudinal=500.0)):
        limit = traction_limited_ratio(car)
        assert limit.found
        assert simulate(car, limit.ratio * 1.005).wheel_slip


def test_a_narrow_slip_band_is_not_the_traction_limit():
    """This random car (found by the test above) seemed to slip only in a
    narrow band of ratios and grip again above it: the traction limit is the
    onset of the slip that persists (0.5 % above it slips)."""
    # Its "band" was a slip after the run is over: below ratio 1.337 the onset
    # comes after the distance, at a top speed the car only approaches, so the
    # run never slips; the slip predicate is now the run's (issue 10, item 4),
    # and the search checks the ratios just above its answer for a band.
    from cvtsim.params.vehicle import Vehicle

    car = Vehicle(
        mass=120.0, wheelbase=2.0, cg_height=0.5, cg_to_front_axle=0.525, drag_coefficient=0.5,
        frontal_area=1.0, aero_center_height=0.0, tyre_radius=0.25, static_friction=0.5,
        kinetic_friction=0.5, rolling_resistance_coefficient=0.0, traction_check="force",
        torque_polynomial=(-5e-07, 0.0078125, 2.0), idle_speed=1200.0, governed_speed=2092.0,
        cvt_low_ratio=3.0, cvt_high_ratio=1.0, engagement_speed=1250.0, shift_speed=2092.0,
        idle_clutch_torque=3.0, gearbox_ratio=3.0, gearbox_efficiency=1.0,
        cv_joint_efficiency=1.0, primary_inertia=0.0, transmission_inertia=0.0,
        wheel_inertia=0.125)
    limit = traction_limited_ratio(car, RunSettings(max_time=30.0))
    assert simulate(car, limit.ratio * 1.005, RunSettings(max_time=30.0)).wheel_slip


@pytest.mark.slow
def test_a_grade_and_a_hitch_lower_the_traction_limited_ratio(reference):
    """Uphill, the tyres must carry the grade force W sin(theta) besides the
    car's acceleration, while eq 1 adds only W h sin(theta) / L to the rear
    load (and takes W b (1 - cos(theta)) / L away): with mu h < L the grip
    gained is less than the force needed, so less of the tyres' grip is left
    for acceleration and a lower ratio already spins them. Behind a hitch the
    same: the pull R_hx must be pushed by the tyres in full, while its moment
    adds only R_hx h_h / L to the rear load (h_h < L / mu). The paper's eq 28
    adds the load and forgets the force, so it says the opposite (the issue:
    8.58 level, 12.2 on 15 deg, 17.6 behind 300 lbf)."""
    car = reference.replace(traction_check="force")
    level = traction_limited_ratio(car).ratio
    hill = traction_limited_ratio(car.replace(grade=math.radians(15.0))).ratio
    sled = traction_limited_ratio(
        car.replace(hitch_force_longitudinal=150 * 4.4482216152605, hitch_height=0.3)).ratio
    assert hill < level - 0.1
    assert sled < level - 0.1
    # The paper's reading, for contrast: higher on the hill.
    paper = reference.replace(grade=math.radians(15.0))
    assert traction_limited_ratio(paper).ratio > traction_limited_ratio(reference).ratio


@pytest.mark.slow
def test_paper_check_reproduces_the_papers_figures(reference):
    # The reference file says traction_check = "paper": cvtsim optimize prints
    # 7.2300, 8.0314, 5.0633 s and 1.37 % (README, Quick start); rounding to the
    # printed digits.
    assert reference.traction_check == "paper" and reference.grade == 0.0
    best = optimize(reference)
    assert round(best.analytic_ratio, 4) == 7.2300
    assert round(best.traction_limited_ratio, 4) == 8.0314
    assert round(best.traction_limited_traversal_time, 4) == 5.0633
    assert round(best.analytic_traversal_time, 4) == 5.1334
    assert f"{best.improvement_percent:.2f}" == "1.37"


def _run(car, ratio, grade_deg):
    return simulate(car.replace(grade=math.radians(grade_deg)), ratio)


@pytest.mark.slow
def test_downhill_is_faster_the_steeper_it_is(reference):
    # Gravity helps the car down the slope: it must not be taken for wheel
    # slip, nor make a slide slower than gripping.
    car = reference.replace(traction_check="force")
    times = []
    for grade in (0, -2, -5, -10, -15, -20, -25, -30, -35, -40):
        run = _run(car, 8.03, grade)
        assert run.completed
        _check_rows(run)
        times.append(run.traversal_time)
    assert np.all(np.diff(times) < 0), times


@pytest.mark.parametrize("grade", [-3, -10, -20, -30, -40])
def test_a_car_that_only_rolls_never_slips(reference, grade):
    # Gearbox ratio 0.01: the engine all but disconnected (overall ratio 0.035);
    # the car rolls down under gravity and the tyres carry almost no drive.
    # (At -3 deg rolling resistance, 0.04 cos(theta), still outweighs the slope,
    # sin(3 deg) = 0.052 only just: it creeps off.)
    car = reference.replace(traction_check="force")
    run = _run(car, 0.01, grade)
    assert run.completed and not run.wheel_slip
    _check_rows(run)


@pytest.mark.slow
def test_slides_stay_below_the_top_speed_on_grades_and_hitches(reference):
    # The issue: during slides with a grade or a hitch the speed at the distance
    # exceeded the reported top speed.
    car = reference.replace(traction_check="force", kinetic_friction=0.5)
    for ratio in (9.0, 11.0, 14.0):
        for grade, hitch in ((0.0, 0.0), (5.0, 0.0), (-5.0, 0.0), (0.0, 600.0)):
            run = simulate(car.replace(grade=math.radians(grade), hitch_force_longitudinal=hitch),
                           ratio)
            _check_rows(run)
            if run.completed:
                assert run.speed_at_distance <= run.top_speed * (1 + 1e-12)
                assert run.traversal_time >= run.settings.distance / run.top_speed


# -- energy balance ---------------------------------------------------------------------

def _rotating_inertia(vehicle, gearbox_ratio, phase, overall_ratio):
    """The rotating inertia seen at the wheels, written out here from the
    inertia model's statement (not from dynamics)."""
    v = vehicle
    shafts = v.driveshaft_inertia * v.final_drive_ratio ** 2 + v.wheel_inertia
    if v.inertia_model == "paper":
        return (v.primary_inertia + v.transmission_inertia) * overall_ratio ** 2 + shafts
    engine = v.primary_inertia * overall_ratio ** 2 if phase in ("low", "overdrive") else 0.0
    return engine + v.transmission_inertia * (gearbox_ratio * v.final_drive_ratio) ** 2 + shafts


@pytest.mark.parametrize("model", ["paper", "per_shaft"])
@pytest.mark.parametrize("phase", ["clutching", "low", "shifting", "overdrive"])
def test_energy_balance_of_each_inertia_model(reference, model, phase):
    # Over a phase of a gripping exact run: the work of the tractive force
    # (eq 6) = translational + rotational kinetic energy gained + the work
    # against drag, rolling resistance, grade and hitch. Measured Baja inertias,
    # a grade and a hitch make every term count (over 400 m the run reaches
    # overdrive). The series' rows are the exact solution sampled 48 times a
    # quadrature panel; the work integrals are taken by the trapezoid rule over
    # them, whose error is about 3e-6 of the work here (it falls 16-fold with
    # four times the samples): 1e-4 covers it, while leaving out the engine's
    # inertia or charging it while clutching breaks the balance by 1e-3 or more.
    car = reference.replace(inertia_model=model, primary_inertia=0.0116,
                            transmission_inertia=0.0049, grade=math.radians(1.0),
                            hitch_force_longitudinal=50.0, traction_check="force")
    run = simulate(car, 7.0, RunSettings(distance=400.0))
    assert run.completed and not run.wheel_slip
    s = run.series
    rows = np.nonzero(s["phase"] == cvt.PHASES.index(phase))[0]
    assert rows.size > 20
    sl = slice(rows[0], rows[-1] + 1)
    dist, v = s["distance"][sl], s["speed"][sl]
    ratio = s["overall_ratio"][sl]
    work = np.trapezoid(s["tractive_force"][sl], dist)
    losses = np.trapezoid(s["drag_force"][sl] + s["rolling_resistance_force"][sl]
                          + s["grade_force"][sl] + s["hitch_force"][sl], dist)
    translational = 0.5 * car.mass * (v[-1] ** 2 - v[0] ** 2)
    inertia = np.array([_rotating_inertia(car, 7.0, phase, n) for n in ratio])
    r2 = car.tyre_radius ** 2
    if model == "paper" and phase == "shifting":
        # Eq 13 charges (I_e + I_t) N_tf^2 with N_tf falling while the engine
        # turns at the shift speed: no kinetic energy of fixed parts matches
        # it, and the balance closes with the paper's own inertia force,
        # J(v) a / r^2, integrated over distance instead.
        rotational = np.trapezoid(inertia * s["acceleration"][sl] / r2, dist)
    else:
        assert np.ptp(inertia) <= 1e-12 * inertia.max()
        rotational = 0.5 * inertia[0] / r2 * (v[-1] ** 2 - v[0] ** 2)
    residual = (work - translational - rotational - losses) / work
    assert abs(residual) < 1e-4, residual
