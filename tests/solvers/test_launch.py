"""The exact solver's launch from parts (clutch_model = "parts",
docs/cvt-parts.md, eqs K1-K5): the engine free on its own inertia while the
clutch slips, its energy balance, the flare speed as the engine's plateau,
the lock, and the refusals."""

import math

import numpy as np
import pytest

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.errors import ParameterError
from cvtsim.io.vehiclefile import load_vehicle, reference_vehicle
from cvtsim.model import launch
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.model import Model
from cvtsim.simulate import simulate, simulate_batch
from cvtsim.solvers.exact.launch import launch_batch

#: The built-in car with a clutch that holds the engine before the shift (its
#: own belt_friction, 0.13, does not: see test_refused_where_the_clutch_cannot_hold).
CAR = load_vehicle("baja2025").vehicle.replace(clutch_model="parts", belt_friction=0.8)


def _energy(model, y):
    """Both sides of the launch's energy balance at its end state ``y``."""
    m = model
    kinetic = (0.5 * m.primary_inertia * (y[launch.ENGINE] ** 2
                                          - (m.idle_speed / RPM_PER_RAD_S) ** 2)
               + 0.5 * m.mass * y[launch.SPEED] ** 2
               + 0.5 * m.launch_inertia / m.tyre_radius ** 2 * y[launch.SURFACE] ** 2)
    losses = sum(y[k] for k in (launch.SLIP_HEAT, launch.RESISTANCE_WORK,
                                launch.DRIVELINE_LOSS, launch.TYRE_HEAT))
    return y[launch.ENGINE_WORK], kinetic + losses


@pytest.mark.parametrize("ratio", [6.0, 8.32, 12.0])
def test_the_launch_conserves_energy(ratio):
    # Engine work = the kinetic energy of the engine and primary, the car and
    # every part behind the belt + the resistances' work + the clutch's slip
    # heat + the driveline's losses + the sliding tyres' heat (8.32 and 12 slide
    # before the lock, 6 does not).
    model = Model.of(CAR, ratio)
    run = launch_batch(Model.of(CAR, designs={"gearbox_ratio": [ratio]}), 45.72, 600.0,
                       DEFAULT_ACCURACY)
    assert run.locked[0]
    work, balance = _energy(model, run.y[0])
    assert work > 500.0
    assert balance == pytest.approx(work, rel=1e-6)
    assert (run.slide_time[0] > 0.0) == (ratio > 7.0)


def test_the_lock_is_where_the_primary_meets_the_engine_below_the_flare_speed():
    result = simulate(CAR)
    lock = result.clutch_lock
    model = Model.of(CAR)
    assert lock is not None and result.completed
    assert lock.flare_speed == pytest.approx(2961.5, abs=0.1)
    assert lock.engine_speed < lock.flare_speed
    clutching = result.series["phase"] == 0
    engine = result.series["engine_speed"][clutching]
    assert engine.max() <= lock.flare_speed * (1 + 1e-12)
    assert np.all(np.diff(engine) >= -1e-9)  # (eq K4 alone: the engine only runs up)
    # The phase table's first phase ends at the lock, the engine there at the
    # wheels' surface speed through the low ratio.
    assert result.phases[0].name == "clutching"
    assert result.phases[0].end_time == pytest.approx(lock.time, abs=1e-12)
    last = np.nonzero(clutching)[0][-1]
    surface = result.series["wheel_speed"][last]
    assert float(launch.primary_speed(model, surface)) * RPM_PER_RAD_S == pytest.approx(
        lock.engine_speed, rel=1e-9)


def test_the_engine_plateaus_at_the_flare_speed_behind_a_load_it_barely_moves():
    # A hitch that the clutch's drive passes only near the flare speed: the car
    # starts late and creeps, and the engine sits at the flare speed (eq K3's
    # root) until the clutch locks.
    # (At a ratio of 4 the tyres grip all through: the pull is below their grip.)
    model = Model.of(CAR, 4.0)
    _, torque, drive, _ = launch.cannot_start(model)
    hitch = 0.8 * float(drive) - model.rolling_force
    car = CAR.replace(hitch_force_longitudinal=hitch)
    run = launch_batch(Model.of(car, designs={"gearbox_ratio": [4.0]}), 45.72, 600.0,
                       DEFAULT_ACCURACY)
    engine = run.y[0, launch.ENGINE] * RPM_PER_RAD_S
    assert run.locked[0] and run.t[0] > 1.0 and run.slide_time[0] == 0.0
    assert engine == pytest.approx(model.flare_speed, rel=1e-9)
    assert engine <= model.flare_speed * (1 + 1e-12)


def test_a_batch_gives_each_design_its_single_run():
    ratios = np.array([6.0, 8.32, 10.0])
    batch = simulate_batch(CAR, ratios)
    for r, t in zip(ratios, batch.traversal_time):
        assert t == pytest.approx(simulate(CAR, r).traversal_time, rel=1e-9)
    # (and designs with their own parts: the clutch's constants one a design)
    masses = np.array([0.06, 0.075])
    batch = simulate_batch(CAR, {"flyweight_mass": masses})
    for mass, t in zip(masses, batch.traversal_time):
        assert t == pytest.approx(simulate(CAR.replace(flyweight_mass=mass)).traversal_time,
                                  rel=1e-9)


def test_the_paper_launch_stays_the_default():
    paper = simulate(load_vehicle("baja2025").vehicle)
    assert paper.clutch_lock is None and "clutch_lock" not in paper.summary()
    lock = simulate(CAR).summary()["clutch_lock"]
    assert set(lock) == {"time", "distance", "speed", "engine_speed", "flare_speed",
                         "engine_work", "slip_heat"}
    assert lock["engine_speed"] > 2900.0 and abs(lock["flare_speed"] - 2961.48) < 0.01


def test_refused_where_the_clutch_cannot_hold():
    with pytest.raises(ParameterError) as err:
        simulate(CAR.replace(belt_friction=0.13))
    assert err.value.field == "belt_friction" and "at least 0.46" in str(err.value)
    with pytest.raises(ParameterError) as err:
        reference_vehicle().replace(clutch_model="parts")
    assert err.value.field == "clutch_model" and "[cvt.parts]" in str(err.value)
    with pytest.raises(ParameterError) as err:
        Model.of(CAR.replace(primary_inertia=0.0))
    assert err.value.field == "primary_inertia"
    assert not math.isnan(Model.of(CAR).flare_speed)
