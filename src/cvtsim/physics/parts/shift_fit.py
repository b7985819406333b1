"""The parts' shift curve as the run uses it (docs/cvt-parts.md, eqs R1-R3):
a smooth interpolant of the engine speed against the secondary's speed
along the static shift curve (eq C3), so that the shifting phase has the
engine speed, the CVT ratio and the torque at any road speed, smooth in it
(the exact solver's quadrature needs a smooth integrand within a phase).

The secondary's speed ``n_s = N / N_CVT`` [rpm] rises along the shift from
the low stop to the high stop; the road speed is ``n_s`` through the
gearbox and the final drive (eq 25 with ``N_CVT = 1``). The interpolant is
a Chebyshev series in ``n_s`` fitted by least squares to the curve at
:data:`FIT_POINTS` travels and through its two ends exactly (so the shift
meets the fixed ratios without a step in the engine speed); its error, the largest distance from the curve
at those travels and at the travels halfway between them, is stated with
it (:attr:`ShiftFit.error`). The curve itself is only continuous in its
slope where the ramp's angle is given (eq P1 is piecewise linear), so the
error falls slowly with the degree: a few rpm for the built-in GX9.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.polynomial import chebyshev

from cvtsim.errors import ParameterError
from cvtsim.physics.parts import shift

#: The Chebyshev series' degree (eq R2).
FIT_DEGREE = 32

#: The travels from the low stop to the high stop at which the curve is fitted.
FIT_POINTS = 513


class ShiftFit(NamedTuple):
    """The shift curve of eq R2: ``N = sum c_k T_k(t)``, ``t`` the secondary's
    speed mapped from ``[secondary_low, secondary_high]`` onto ``[-1, 1]``."""

    secondary_low: float  #: n_s at the low stop [rpm]
    secondary_high: float  #: n_s at the high stop [rpm]
    coefficients: tuple  #: c_0 ... c_K [rpm]
    low_ratio: float  #: N_CVT at the low stop [-]
    high_ratio: float  #: N_CVT at the high stop [-]
    error: float  #: the largest distance of the fit from eq C3 [rpm]


def secondary_speeds(curve: shift.ShiftCurve):
    """Eq R1: the secondary's speed along the curve, ``n_s = N / N_CVT`` [rpm]."""
    return curve.engine_speed / curve.ratio


def chebyshev_sum(t, coefficients):
    """``sum c_k T_k(t)`` by Clenshaw's recurrence; each coefficient a float
    or one a design (an array that broadcasts against ``t``)."""
    b1 = b2 = 0.0
    for c in coefficients[:0:-1]:
        b1, b2 = 2.0 * t * b1 - b2 + c, b1
    return t * b1 - b2 + coefficients[0]


def fitted_engine_speed(secondary_speed, secondary_low, secondary_high, coefficients):
    """Eq R2: the engine speed [rpm] the fitted shift curve holds at the
    secondary's speed ``n_s`` [rpm] (between ``secondary_low`` and
    ``secondary_high``)."""
    t = (2.0 * secondary_speed - (secondary_low + secondary_high)) / (
        secondary_high - secondary_low)
    return chebyshev_sum(t, coefficients)


def fit_shift_curve(parts, torque_polynomial, degree: int = FIT_DEGREE,
                    points: int = FIT_POINTS) -> ShiftFit:
    """Eq R2 for ``parts`` at full throttle on eq 16's ``torque_polynomial``:
    the Chebyshev series fitted to eq C3 at ``points`` travels, and its error
    (at those travels and halfway between them). Raises
    :class:`ParameterError` where the secondary's speed does not rise along
    the shift (a curve that folds back has no engine speed for a road speed).
    """
    lo, hi = shift.low_stop_travel(parts), shift.high_stop_travel(parts)
    travel = np.linspace(lo, hi, points)
    curve = shift.shift_curve(parts, torque_polynomial, travel)
    n_s = secondary_speeds(curve)
    if not np.all(np.diff(n_s) > 0):
        raise ParameterError("cvt_parts", "shift curve",
                             "its engine speed must fall less steeply than the CVT ratio "
                             "along the shift (the secondary's speed must rise), else a road "
                             "speed has more than one engine speed")
    low, high = float(n_s[0]), float(n_s[-1])
    t = (2.0 * n_s - (low + high)) / (high - low)
    coefficients = chebyshev.chebfit(t, curve.engine_speed, degree)
    # Through the two stops exactly (T_0 and T_1 take up the ends' residuals),
    # so that the shift meets the fixed ratios' engine speeds without a step.
    ends = chebyshev.chebval(np.array([-1.0, 1.0]), coefficients) - curve.engine_speed[[0, -1]]
    coefficients[0] -= 0.5 * (ends[0] + ends[1])
    coefficients[1] -= 0.5 * (ends[1] - ends[0])
    between = shift.shift_curve(parts, torque_polynomial, 0.5 * (travel[1:] + travel[:-1]))
    error = 0.0
    for c in (curve, between):
        fitted = fitted_engine_speed(secondary_speeds(c), low, high, tuple(coefficients))
        error = max(error, float(np.max(np.abs(fitted - c.engine_speed))))
    return ShiftFit(low, high, tuple(float(c) for c in coefficients),
                    float(curve.ratio[0]), float(curve.ratio[-1]), error)


def flat_shift_fit(shift_speed, low_ratio, high_ratio) -> ShiftFit:
    """A shift curve flat at ``shift_speed`` [rpm] between the two ratios:
    the paper's shift (eq 26) written as eq R2, exact."""
    return ShiftFit(shift_speed / low_ratio, shift_speed / high_ratio, (float(shift_speed),),
                    float(low_ratio), float(high_ratio), 0.0)


__all__ = ["FIT_DEGREE", "FIT_POINTS", "ShiftFit", "chebyshev_sum", "fit_shift_curve",
           "fitted_engine_speed", "flat_shift_fit", "secondary_speeds"]
