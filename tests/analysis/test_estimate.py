"""Eqs 5-8: the analytical ratio."""

import pytest

from cvtsim.analysis.estimate import analytic_estimate
from cvtsim.physics.engine import engine_torque


def test_eq8_by_hand(reference):
    v = reference
    mu, r, w, b, L, h = (v.static_friction, v.tyre_radius, v.weight, v.cg_to_front_axle,
                         v.wheelbase, v.cg_height)
    te = engine_torque(v.engagement_speed, v.torque_polynomial)
    eta = v.gearbox_efficiency * v.cv_joint_efficiency
    by_hand = mu * r * w * b / (v.cvt_low_ratio * te * eta * (L - mu * h))
    est = analytic_estimate(v)
    assert est.analytic_ratio == pytest.approx(by_hand, rel=1e-13)
    assert est.rear_axle_load == pytest.approx(w * b / (L - mu * h), rel=1e-13)  # eq 4
    assert est.available_tractive_force == pytest.approx(mu * w * b / (L - mu * h), rel=1e-13)


def test_reference_reproduces_paper_7_23(reference):
    # Paper section III.B: 7.23, printed to 0.01.
    assert analytic_estimate(reference).analytic_ratio == pytest.approx(7.23, abs=0.005)


def test_grade_raises_rear_load(reference):
    uphill = reference.replace(grade=0.1)
    assert analytic_estimate(uphill).rear_axle_load > analytic_estimate(reference).rear_axle_load
