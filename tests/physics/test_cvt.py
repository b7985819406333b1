"""Eqs 17-26: the CVT's phases."""

import numpy as np
import pytest

from cvtsim.physics import cvt
from cvtsim.physics.engine import PAPER_TORQUE_POLYNOMIAL, engine_torque, engine_torque_slope


def test_eq24_from_eq16_and_idle_torque():
    # Model-notes: T_i = 11.31 N m reproduces eq 24 = -1.5568e-4 N^2 + 0.5634 N - 491.6480.
    # T_i is printed to 0.01 N m; a change of 0.005 N m moves a by 0.005/200^2 = 1.25e-7
    # (0.08 %), b by 2 * 1800 * 1.25e-7 = 4.5e-4 and c by 1800^2 * 1.25e-7 = 0.41, so
    # those are the tolerances the printed values can be held to.
    a, b, c = cvt.clutch_torque_coefficients(11.31, 1600.0, 1800.0, PAPER_TORQUE_POLYNOMIAL)
    assert a == pytest.approx(-1.5568e-4, abs=1.3e-7)
    assert b == pytest.approx(0.5634, abs=4.6e-4)
    assert c == pytest.approx(-491.6480, abs=0.41)


def test_clutch_torque_meets_eqs_21_to_23():
    coefficients = cvt.clutch_torque_coefficients(11.31, 1600.0, 1800.0, PAPER_TORQUE_POLYNOMIAL)
    assert cvt.clutch_torque(1600.0, coefficients) == pytest.approx(11.31, rel=1e-12)
    assert cvt.clutch_torque(1800.0, coefficients) == pytest.approx(engine_torque(1800.0), rel=1e-12)
    a, b, _ = coefficients
    assert 2 * a * 1800.0 + b == pytest.approx(engine_torque_slope(1800.0), rel=1e-9)


def test_eq20_coefficient():
    # (1800 - 1600) / 1.8146^2 = 60.737 (paper eq 20); V_e printed to 1e-4 m/s, so 1e-4 relative.
    v = np.array([0.0, 1.0, 1.8146])
    n = cvt.clutching_engine_speed(v, 1600.0, 1800.0, 1.8146)
    assert n[0] == 1600.0
    assert n[1] - 1600.0 == pytest.approx(60.7370, rel=1e-4)
    assert n[2] == pytest.approx(1800.0, rel=1e-14)
    # dN/dV = 0 at rest (eq 19): a central difference at 0 of an even function vanishes.
    h = 1e-6
    slope = (cvt.clutching_engine_speed(h, 1600.0, 1800.0, 1.8146)
             - cvt.clutching_engine_speed(0.0, 1600.0, 1800.0, 1.8146)) / h
    assert abs(slope) < 1e-3


def test_table1_top_speeds_from_tyre_and_governor():
    # Table I: 17.864 and 16.084 m/s; 23 in tyre (0.2921 m), 3800 rpm, 0.9 overdrive.
    # The paper's 7.23 is rounded: +-0.005 in ratio is 0.07 % in speed.
    r = 23 * 0.0254 / 2
    assert cvt.road_speed_at(3800.0, 0.9 * 7.23, r) == pytest.approx(17.864, rel=1e-4)
    assert cvt.road_speed_at(3800.0, 0.9 * 8.03, r) == pytest.approx(16.084, rel=1e-4)


def test_eq25_is_inverse_of_road_speed():
    n = cvt.engine_speed_at(7.5, 31.3, 0.29)
    assert cvt.road_speed_at(n, 31.3, 0.29) == pytest.approx(7.5, rel=1e-14)
    # By hand: 60 * 31.3 * 7.5 / (2 pi 0.29)
    assert n == pytest.approx(60 * 31.3 * 7.5 / (2 * np.pi * 0.29), rel=1e-14)


def test_eq26_spans_low_to_high_during_shifting(reference):
    ve, vs1, vs2, vmax = cvt.phase_boundaries(reference)
    assert 0 < ve < vs1 < vs2 <= vmax
    g, r, ns = reference.gearbox_ratio, reference.tyre_radius, reference.shift_speed
    assert cvt.shifting_cvt_ratio(vs1, ns, g, r) == pytest.approx(reference.cvt_low_ratio, rel=1e-13)
    assert cvt.shifting_cvt_ratio(vs2, ns, g, r) == pytest.approx(reference.cvt_high_ratio, rel=1e-13)
    # It holds the engine at N_s: eq 25 with the shifting ratio gives N_s anywhere in between.
    v = np.linspace(vs1, vs2, 11)
    n = cvt.engine_speed_at(v, cvt.overall_ratio(cvt.shifting_cvt_ratio(v, ns, g, r), g), r)
    np.testing.assert_allclose(n, ns, rtol=1e-13)


def test_phase_efficiencies(reference):
    base = reference.gearbox_efficiency * reference.cv_joint_efficiency
    eff = cvt.phase_efficiency(np.arange(5), reference)
    np.testing.assert_allclose(eff, [base, base * 0.85, base * 0.90, base * 0.85, base * 0.85])
