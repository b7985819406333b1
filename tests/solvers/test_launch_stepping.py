"""The stepping solver's launch from parts (clutch_model = "parts"): an
explicit step of the engine's speed beside the paper's eqs 9-10, which
comes to the exact solver's lock as the step shrinks."""

import numpy as np
import pytest

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.model import launch
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate
from cvtsim.solvers.exact.launch import launch_batch
from cvtsim.solvers.stepping_launch import step_launch

CAR = load_vehicle("baja2025").vehicle.replace(clutch_model="parts", belt_friction=0.8)


def _lock(y, t):
    return np.array([t, y[launch.SPEED], y[launch.ENGINE], y[launch.SLIP_HEAT]])


@pytest.mark.parametrize("ratio", [6.0, 8.32])  # (6 grips all through, 8.32 slides)
@pytest.mark.slow
def test_the_stepped_lock_comes_to_the_exact_one_as_the_step_shrinks(ratio):
    exact = launch_batch(Model.of(CAR, designs={"gearbox_ratio": [ratio]}), 45.72, 600.0,
                         DEFAULT_ACCURACY)
    want = _lock(exact.y[0], exact.t[0])
    model = Model.of(CAR, ratio)
    errors = []
    for dt in (4e-4, 2e-4, 1e-4):
        run = step_launch(model, dt, 100_000)
        assert run.locked
        errors.append(np.abs(_lock(run.states[-1], run.time[-1]) / want - 1))
    errors = np.array(errors)
    # First order (an explicit step, the lock at a step's end): a step four
    # times shorter leaves every error at least 2.5 times smaller (the lock's
    # place on the step grid makes the halvings uneven: the time's error stays
    # within two steps), and at 1e-4 s the lock is within 0.1 % of the exact.
    assert np.all(errors[-1] < errors[0] / 2.5)
    assert errors[-1][0] * want[0] <= 2e-4
    assert np.all(errors[-1] < 1e-3)


def test_a_stepping_run_reports_its_lock_and_the_free_engine():
    settings = RunSettings(time_step=1e-3)
    run = simulate(CAR, settings=settings, solver="stepping")
    exact = simulate(CAR)
    lock = run.clutch_lock
    assert run.completed and lock is not None
    assert lock.time == pytest.approx(exact.clutch_lock.time, abs=3e-3)
    assert lock.engine_speed == pytest.approx(exact.clutch_lock.engine_speed, rel=1e-3)
    before = run.series["time"] < lock.time
    engine = run.series["engine_speed"][before]
    assert engine[0] == pytest.approx(CAR.idle_speed)
    assert engine.max() <= lock.flare_speed * (1 + 1e-12)
    # (eq 20 would hold the engine at idle while the car stands: here it runs
    # up to the engagement, where the clutch's drive soon passes the rolling
    # resistance)
    assert engine[run.series["speed"][before] == 0.0].max() > 2100.0
    assert float(launch.primary_speed(Model.of(CAR), run.series["wheel_speed"][~before][0])) \
        * RPM_PER_RAD_S > 2900.0
