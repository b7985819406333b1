"""Issue 18, item 3: a run ends where its front wheels lift (eq 1's front
axle load at zero), in both solvers, in single runs and in batches; runs
that never lift keep every figure."""

import math

import numpy as np
import pytest

from cvtsim.model.limits import front_lift
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate, simulate_batch

#: The paper's traction check on a grade warns (it is what lets these runs lift).
pytestmark = pytest.mark.filterwarnings(
    'ignore:traction_check = "paper" with grade:cvtsim.errors.CvtsimWarning')


@pytest.fixture
def uphill(reference):
    """The reference car on 25 deg: at ratio 14 its front wheels lift at
    0.613 m/s, in the clutching phase (eq 28 as printed, the paper's check,
    lets eq 15 exceed what the front axle carries)."""
    return reference.replace(grade=math.radians(25.0))


def test_a_run_ends_where_the_front_wheels_lift(uphill):
    # Regression: this run completed, its front wheels lifted, on main's code.
    run = simulate(uphill, 14.0)
    assert run.status == "front_lift"
    assert not run.completed
    lift = front_lift(Model.of(uphill, 14.0))
    assert run.message.startswith(f"the front wheels lift at {lift:.3f} m/s, in the clutching "
                                  "phase: the load transfer")
    assert run.traversal_time is None and run.speed_at_distance is None
    assert run.time_to_top_speed is None
    # The series ends there.
    assert run.series["speed"][-1] == pytest.approx(lift, abs=1e-12)
    assert run.series["speed"].max() == pytest.approx(lift, abs=1e-12)
    assert [p.name for p in run.phases] == ["clutching"]
    assert run.summary()["status"] == "front_lift"


def test_the_stepping_solver_converges_on_the_exact_lift(uphill):
    exact = simulate(uphill, 14.0)
    t_lift, v_lift = exact.series["time"][-1], exact.series["speed"][-1]
    errors = []
    for dt in (1e-3, 1e-4, 1e-5):
        run = simulate(uphill, 14.0, RunSettings(time_step=dt), solver="stepping")
        assert run.status == "front_lift"
        assert run.message.startswith("the front wheels lift at 0.6")
        errors.append((abs(run.series["speed"][-1] - v_lift), abs(run.series["time"][-1] - t_lift)))
    # First order in the step, as the slip onset.
    assert errors[0][0] > errors[1][0] > errors[2][0]
    assert errors[2][0] < 1e-4 and errors[2][1] < 2e-5


def test_a_batch_gives_each_run_its_status(uphill):
    ratios = np.array([6.0, 10.0, 11.0, 12.0, 14.0, 16.0])
    batch = simulate_batch(uphill, ratios)
    status = [simulate(uphill, float(g)).status for g in ratios]
    assert list(batch.status) == status
    assert status == ["cannot_start", "completed", "completed", "front_lift", "front_lift",
                      "front_lift"]
    lifted = np.asarray(batch.status) == "front_lift"
    assert np.isnan(batch.traversal_time[lifted]).all()
    steps = simulate_batch(uphill, ratios, RunSettings(time_step=1e-3), solver="stepping")
    assert list(steps.status) == status


def test_runs_that_never_lift_are_not_changed(reference):
    # The reference figures (cvtsim optimize): 8.0314 runs 5.0633 s.
    run = simulate(reference, 8.0314)
    assert run.status == "completed"
    assert run.traversal_time == pytest.approx(5.0633, abs=5e-5)
    batch = simulate_batch(reference.replace(grade=math.radians(15.0)),
                           np.linspace(3.0, 16.0, 27))
    assert "front_lift" not in set(batch.status)


def test_the_front_wheels_lift_in_a_slide(reference):
    # Tyres on mu = 0.3 slide at speed, and a drag's moment with h_a = 6 m
    # (a wing high above the car) takes the front axle's load: eq 1 at
    # eq 28's mu_k acceleration reaches zero at 10.15 m/s, the tyres sliding.
    car = reference.replace(aero_center_height=6.0, drag_coefficient=1.5, frontal_area=2.0,
                            static_friction=0.3, kinetic_friction=0.25)
    exact = simulate(car, 6.0)
    assert exact.status == "front_lift"
    assert exact.message.startswith("the front wheels lift at 10.150 m/s, the tyres sliding, "
                                    "in the shifting phase")
    assert bool(exact.series["wheel_slip"][-1])
    v_lift = exact.series["speed"][-1]
    steps = simulate(car, 6.0, RunSettings(time_step=1e-4), solver="stepping")
    assert steps.status == "front_lift" and "the tyres sliding" in steps.message
    assert steps.series["speed"][-1] == pytest.approx(v_lift, abs=5e-3)
    assert list(simulate_batch(car, [6.0, 16.0]).status) == ["front_lift", "completed"]


def test_tyres_that_slip_from_rest_slide_before_the_front_lifts():
    """Regression (a hypothesis find): a car whose gripping acceleration at
    rest would both pass the traction limit and lift the front. The tyres
    slip first (the acceleration that would lift the front is never
    reached): the exact solver slid to the distance as the stepping solver
    does, where it had ended the run as a front lift at rest."""
    from cvtsim.params.vehicle import Vehicle

    car = Vehicle(
        mass=120.0, wheelbase=1.25, cg_height=0.5, cg_to_front_axle=0.375,
        drag_coefficient=0.0, frontal_area=1.0, air_density=1.204, aero_center_height=0.0,
        tyre_radius=0.25, static_friction=1.0, kinetic_friction=1.0,
        rolling_resistance_coefficient=0.0, traction_check="force",
        torque_polynomial=(-1.52714369578436e-06, 0.0078125, 2.0), idle_speed=1200.0,
        governed_speed=1450.0, cvt_low_ratio=3.0, cvt_high_ratio=1.0, engagement_speed=1250.0,
        shift_speed=1450.0, idle_clutch_torque=13.0, gearbox_ratio=15.0, final_drive_ratio=1.0,
        gearbox_efficiency=1.0, cv_joint_efficiency=1.0, primary_inertia=0.0,
        transmission_inertia=0.0, driveshaft_inertia=0.0, wheel_inertia=1.0,
        inertia_model="paper")
    settings = RunSettings(time_step=2e-3, max_time=120.0)
    exact = simulate(car, None, settings, solver="exact")
    stepping = simulate(car, None, settings, solver="stepping")
    assert exact.status == stepping.status == "completed"
    assert exact.wheel_slip and stepping.wheel_slip
    # First order in its 2 ms step: the stepping solver within 1e-5 relative here.
    assert stepping.traversal_time == pytest.approx(exact.traversal_time, rel=1e-5)
