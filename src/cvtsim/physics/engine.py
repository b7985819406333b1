"""Engine torque at wide-open throttle (paper eq 16), its slope (the C_1 of
eq 23), the engine's power and the least-squares fit of eq 16 to measured points.

All functions take scalars or numpy arrays. Engine speeds are in rpm, torque in
N m, as in the paper.
"""

from __future__ import annotations

import numpy as np

from cvtsim.constants import RAD_S_PER_RPM

#: Paper eq 16: quadratic least-squares fit of the Briggs & Stratton M19 net
#: torque curve, T = -1.4879e-6 N^2 + 8.3945e-3 N + 7.8578 [N m], N in rpm.
PAPER_TORQUE_POLYNOMIAL = (-1.4879e-6, 8.3945e-3, 7.8578)


def polyval(coefficients, x):
    """Evaluate a polynomial, highest power first, by Horner's rule.

    Plain arithmetic, so it is as fast on a Python float as on an array
    (``numpy.polyval`` costs microseconds per call on a scalar).

    >>> polyval((1.0, -2.0, 3.0), 2.0)
    3.0
    """
    if len(coefficients) == 1:
        return coefficients[0] + 0.0 * x
    result = coefficients[0] * x + coefficients[1]
    for c in coefficients[2:]:
        result = result * x + c
    return result


def derivative_coefficients(coefficients):
    """Coefficients of the derivative of a polynomial, highest power first.

    >>> derivative_coefficients((1.0, -2.0, 3.0))
    (2.0, -2.0)
    """
    n = len(coefficients) - 1
    return tuple(float(c) * (n - k) for k, c in enumerate(coefficients[:-1])) or (0.0,)


def engine_torque(engine_speed, coefficients=PAPER_TORQUE_POLYNOMIAL):
    """Net engine torque at wide-open throttle, paper eq 16.

    Parameters
    ----------
    engine_speed : float or array
        Engine speed N [rpm].
    coefficients : sequence of float
        Polynomial coefficients [N m / rpm^k], highest power first.

    Returns
    -------
    Torque T [N m].

    References
    ----------
    Verulkar et al. 2018, eq 16.

    >>> round(engine_torque(1800.0), 3)
    18.147
    """
    return polyval(coefficients, engine_speed)


def engine_torque_slope(engine_speed, coefficients=PAPER_TORQUE_POLYNOMIAL):
    """dT/dN of eq 16 [N m / rpm]; at N_e it is the C_1 of eq 23.

    >>> round(engine_torque_slope(1800.0), 8)
    0.00303806
    """
    return polyval(derivative_coefficients(coefficients), engine_speed)


def engine_power(engine_speed, coefficients=PAPER_TORQUE_POLYNOMIAL):
    """Engine power T * omega [W] with N in rpm.

    >>> round(engine_power(3600.0) / 1000, 2)
    7.09
    """
    return engine_torque(engine_speed, coefficients) * engine_speed * RAD_S_PER_RPM


def fit_torque_curve(engine_speeds, torques, degree=2):
    """Least-squares polynomial through measured (rpm, N m) points, as the
    paper fitted eq 16 (a quadratic) to the maker's curve.

    Returns the coefficients, highest power first. Needs more points than
    ``degree``.

    >>> c = fit_torque_curve([2000, 3000, 4000], [19.0, 19.5, 17.0], degree=2)
    >>> [f"{x:.4g}" for x in c]
    ['-1.5e-06', '0.008', '9']
    """
    speeds = np.asarray(engine_speeds, dtype=float)
    values = np.asarray(torques, dtype=float)
    if speeds.shape != values.shape or speeds.ndim != 1:
        raise ValueError("engine speeds and torques must be two lists of the same length")
    if len(speeds) <= degree:
        raise ValueError(f"a degree-{degree} fit needs at least {degree + 1} points")
    polynomial = np.polynomial.Polynomial.fit(speeds, values, degree)
    return tuple(float(c) for c in polynomial.convert().coef[::-1])
