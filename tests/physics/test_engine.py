"""Eq 16 and the torque-curve fit."""

import numpy as np
import pytest

from cvtsim.physics.engine import (
    PAPER_TORQUE_POLYNOMIAL,
    derivative_coefficients,
    engine_power,
    engine_torque,
    engine_torque_slope,
    fit_torque_curve,
    polyval,
)


def test_eq16_at_engagement_by_hand():
    # -1.4879e-6 * 1800^2 + 8.3945e-3 * 1800 + 7.8578 = 18.14696 N m (model-notes: 18.147)
    assert engine_torque(1800.0) == pytest.approx(-1.4879e-6 * 1800**2 + 8.3945e-3 * 1800 + 7.8578,
                                                  rel=1e-15)
    assert engine_torque(1800.0) == pytest.approx(18.147, abs=5e-4)


def test_slope_is_c1_of_eq23():
    # dT/dN = 2 * -1.4879e-6 * 1800 + 8.3945e-3 = 0.00303806 N m/rpm (model-notes
    # prints 0.0030383, a slip in the fourth digit: the arithmetic is exact here).
    assert engine_torque_slope(1800.0) == pytest.approx(8.3945e-3 - 2 * 1.4879e-6 * 1800,
                                                        rel=1e-13)
    assert engine_torque_slope(1800.0) == pytest.approx(0.00303806, abs=5e-9)


def test_peak_torque_and_power_as_model_notes_state():
    speeds = np.linspace(1600, 5000, 340001)
    torque = engine_torque(speeds)
    power = engine_power(speeds)
    # Vertex of the parabola: 8.3945e-3 / (2 * 1.4879e-6) = 2821 rpm, 19.70 N m.
    assert speeds[np.argmax(torque)] == pytest.approx(2821, abs=1)
    assert torque.max() == pytest.approx(19.70, abs=0.01)
    assert speeds[np.argmax(power)] == pytest.approx(4180, abs=10)
    # "10 BHP": about 7.1 kW at the 3600 rpm shift speed.
    assert engine_power(3600.0) == pytest.approx(7086, abs=5)


def test_polyval_matches_numpy_on_arrays_and_scalars():
    x = np.linspace(-3, 5, 17)
    c = (0.5, -1.0, 2.0, 3.0)
    np.testing.assert_allclose(polyval(c, x), np.polyval(c, x), rtol=1e-14)
    assert polyval(c, 1.5) == pytest.approx(np.polyval(c, 1.5), rel=1e-15)
    assert derivative_coefficients(c) == (1.5, -2.0, 2.0)


@pytest.mark.parametrize("degree", [2, 3])
def test_fit_recovers_a_polynomial_from_its_points(degree):
    coefficients = PAPER_TORQUE_POLYNOMIAL if degree == 2 else (1e-10, -2e-6, 8e-3, 8.0)
    speeds = np.linspace(1600, 4000, 9)
    fitted = fit_torque_curve(speeds, engine_torque(speeds, coefficients), degree)
    np.testing.assert_allclose(engine_torque(speeds, fitted), engine_torque(speeds, coefficients),
                               rtol=1e-10)


def test_fit_is_least_squares():
    speeds = np.array([1800, 2400, 3000, 3400, 3600.0])
    torques = np.array([25.4, 26.8, 26.4, 24.8, 23.9])  # Kohler CH440 (model-notes)
    fitted = fit_torque_curve(speeds, torques, 2)
    expected = np.polyfit(speeds, torques, 2)
    np.testing.assert_allclose(fitted, expected, rtol=1e-8)


def test_fit_needs_more_points_than_degree():
    with pytest.raises(ValueError, match="at least 3 points"):
        fit_torque_curve([2000, 3000], [19, 19.5], 2)
