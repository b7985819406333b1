"""The assembled model: phases, continuity, scalar and array paths."""

import numpy as np
import pytest

from cvtsim.model.model import Model
from cvtsim.physics import cvt
from cvtsim.physics.engine import engine_torque


def test_scalar_and_array_paths_agree(reference):
    model = Model.of(reference)
    speeds = np.linspace(0.0, model.boundaries[3] * 1.05, 97)
    batch = model.drive(speeds)
    for k, v in enumerate(speeds):
        one = model.drive(float(v))
        for name, value in one._asdict().items():
            assert getattr(batch, name)[k] == pytest.approx(value, rel=1e-14, abs=1e-300), name
    np.testing.assert_allclose(
        model.power_limited_acceleration(speeds),
        [model.power_limited_acceleration(float(v)) for v in speeds], rtol=1e-14)


def test_array_of_ratios_broadcasts(reference):
    ratios = np.array([6.5, 7.23, 8.03, 9.5])
    many = Model.of(reference, ratios).power_limited_acceleration(3.0)
    one = [Model.of(reference, float(g)).power_limited_acceleration(3.0) for g in ratios]
    np.testing.assert_allclose(many, one, rtol=1e-14)


def test_engine_speed_and_cvt_ratio_are_continuous_at_phase_changes(reference):
    model = Model.of(reference)
    for index, boundary in enumerate(model.boundaries):
        below = model.drive(boundary, phase=index)
        above = model.drive(boundary, phase=index + 1)
        assert below.engine_speed == pytest.approx(above.engine_speed, rel=1e-12)
        assert below.cvt_ratio == pytest.approx(above.cvt_ratio, rel=1e-12)


def test_engagement_speeds_and_torque_match(reference):
    model = Model.of(reference)
    ve = model.boundaries[0]
    clutching = model.drive(ve, phase=cvt.CLUTCHING)
    assert clutching.engine_speed == pytest.approx(reference.engagement_speed, rel=1e-12)
    # eq 22: the clutch passes the engine's full torque at N_e
    assert clutching.torque == pytest.approx(engine_torque(reference.engagement_speed,
                                                           reference.torque_polynomial), rel=1e-12)
    # at rest the belt passes T_i (eq 21)
    assert model.drive(0.0).torque == pytest.approx(reference.idle_clutch_torque, rel=1e-12)


def test_sliding_locks_the_clutch(reference):
    model = Model.of(reference)
    v = 0.5 * model.boundaries[0]
    gripping, sliding = model.drive(v), model.drive(v, slipping=True)
    assert gripping.phase == sliding.phase == cvt.CLUTCHING
    assert sliding.torque == pytest.approx(engine_torque(sliding.engine_speed,
                                                         reference.torque_polynomial))
    assert sliding.efficiency == pytest.approx(model.efficiency_fixed)
    assert gripping.efficiency == pytest.approx(model.efficiency_clutching)


def test_governed_phase_holds_speed(reference):
    model = Model.of(reference)
    vmax = model.boundaries[3]
    assert model.phase(vmax) == cvt.GOVERNED
    assert model.power_limited_acceleration(vmax) == 0.0
    assert model.drive(vmax).engine_speed == reference.governed_speed


def test_rear_axle_load_at_traction_limit_gives_the_limit(reference):
    # eq 27 at the eq 28 acceleration: mu W_r = M a_max
    model = Model.of(reference)
    road = model.road(12.0)
    load = model.rear_axle_load(road, road.traction_limit)
    assert reference.static_friction * load == pytest.approx(reference.mass * road.traction_limit,
                                                             rel=1e-12)
