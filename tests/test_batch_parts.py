"""Batches over the CVT's parts (cvt_model = "parts"): a design may vary a
part's input (helix_angle, flyweight_mass, ...), and each row of the batch
is the single run with those parts, to 1e-9 s."""

import numpy as np
import pytest

from cvtsim.errors import ParameterError
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.simulate import simulate, simulate_batch

LOADED = load_vehicle("baja2025")
CAR = LOADED.vehicle.replace(cvt_model="parts")


def test_a_batch_over_helix_angles_and_flyweight_masses_is_its_single_runs():
    helix = np.radians([33.0, 38.0, 43.0])[:, None]
    mass = np.array([0.067, 0.075])[None, :]
    batch = simulate_batch(CAR, {"helix_angle": helix, "flyweight_mass": mass,
                                 "gearbox_ratio": 7.0}, LOADED.settings)
    assert len(batch.traversal_time) == 6
    assert len(set(np.round(batch.traversal_time, 9))) == 6  # each its own parts
    for i in range(6):
        car = CAR.replace(helix_angle=float(batch.inputs["helix_angle"][i]),
                          flyweight_mass=float(batch.inputs["flyweight_mass"][i]))
        one = simulate(car, 7.0, LOADED.settings)
        assert batch.traversal_time[i] == pytest.approx(one.traversal_time, abs=1e-9)


def test_replace_reaches_the_parts_and_needs_them(reference):
    car = CAR.replace(helix_angle=0.5)
    assert car.cvt_parts.secondary.helix_angle == 0.5
    assert car.cvt_parts.primary == CAR.cvt_parts.primary
    with pytest.raises(ParameterError, match="no \\[cvt.parts\\]"):
        reference.replace(helix_angle=0.5)
    with pytest.raises(ParameterError, match="helix_angle"):
        simulate_batch(CAR, {"helix_angle": [0.5, 2.0]}, LOADED.settings)
