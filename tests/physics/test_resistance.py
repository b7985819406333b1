"""Eqs 11 and 12."""

import numpy as np
import pytest

from cvtsim.physics.resistance import aerodynamic_drag, grade_resistance, rolling_resistance


def test_drag_eq11_by_hand():
    # 0.5 * 1.204 * 15^2 * 0.7 * 0.78 = 73.9557 N
    assert aerodynamic_drag(15.0, 1.204, 0.7, 0.78) == pytest.approx(73.95570, rel=1e-12)
    np.testing.assert_allclose(aerodynamic_drag(np.array([0.0, 2.0]), 1.2, 1.0, 1.0), [0.0, 2.4])


def test_rolling_eq12_and_grade():
    assert rolling_resistance(2224.9, 0.04) == pytest.approx(88.996, rel=1e-12)
    theta = np.radians(10)
    assert rolling_resistance(1000.0, 0.05, theta) == pytest.approx(50 * np.cos(theta), rel=1e-14)
    assert grade_resistance(1000.0, theta) == pytest.approx(1000 * np.sin(theta), rel=1e-14)
    assert grade_resistance(1000.0) == 0.0
