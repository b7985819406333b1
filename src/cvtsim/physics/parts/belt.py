"""The belt between the two pulleys: the open-belt length, its closure (the
secondary's pitch radius for any primary pitch radius), the wrap angles, the
ratio of the clamping forces the belt asks of the two pulleys, and the
torque the belt can carry before it slips (docs/cvt-parts.md, eqs B1-B5).

All lengths in m, angles in rad; functions take scalars or numpy arrays.
"""

from __future__ import annotations

import numpy as np

#: The relative tolerance of the belt's closure (eq B2): the secondary's
#: pitch radius is solved until the belt's length is met to this.
CLOSURE_TOLERANCE = 1e-12

#: Newton steps at most for eq B2 (it converges in a handful).
CLOSURE_STEPS = 60


def span_angle(primary_radius, secondary_radius, center_distance):
    """beta = asin((r_s - r_p) / C), the spans' angle to the line of centres [rad]."""
    return np.arcsin((secondary_radius - primary_radius) / center_distance)


def open_belt_length(primary_radius, secondary_radius, center_distance):
    """Eq B1: the pitch length of an open belt [m],
    ``L = 2 C cos(beta) + pi (r_p + r_s) + 2 beta (r_s - r_p)``.

    >>> round(float(open_belt_length(0.05, 0.05, 0.2)), 12) == round(0.4 + np.pi * 0.1, 12)
    True
    """
    beta = span_angle(primary_radius, secondary_radius, center_distance)
    return (2.0 * center_distance * np.cos(beta) + np.pi * (primary_radius + secondary_radius)
            + 2.0 * beta * (secondary_radius - primary_radius))


def secondary_pitch_radius(primary_radius, belt_length, center_distance):
    """Eq B2: the secondary's pitch radius r_s [m] that closes a belt of
    ``belt_length`` at the primary pitch radius ``r_p``: eq B1 solved for
    r_s by Newton's method, ``dL/dr_s = pi + 2 beta`` (the ``C cos beta``
    and ``beta (r_s - r_p)`` terms' other derivatives cancel), from the
    parallel-span guess; eq B1 is convex in r_s there, so the steps close
    from one side. Met to :data:`CLOSURE_TOLERANCE` of the length.

    >>> r_s = secondary_pitch_radius(0.03, 0.8636, 0.23114)
    >>> abs(float(open_belt_length(0.03, r_s, 0.23114)) / 0.8636 - 1) < 1e-12
    True
    """
    r_p = np.asarray(primary_radius, dtype=float)
    r_s = (belt_length - 2.0 * center_distance) / np.pi - r_p
    r_s = np.minimum(r_s, r_p + center_distance * (1 - 1e-9))
    for _ in range(CLOSURE_STEPS):
        beta = span_angle(r_p, r_s, center_distance)
        error = open_belt_length(r_p, r_s, center_distance) - belt_length
        r_s = r_s - error / (np.pi + 2.0 * beta)
        if np.all(np.abs(error) <= CLOSURE_TOLERANCE * belt_length):
            break
    return r_s


def wrap_angles(primary_radius, secondary_radius, center_distance):
    """Eq B3: the belt's wrap on the primary and the secondary [rad],
    ``theta_p = pi - 2 beta`` and ``theta_s = pi + 2 beta``."""
    beta = span_angle(primary_radius, secondary_radius, center_distance)
    return np.pi - 2.0 * beta, np.pi + 2.0 * beta


def clamping_force_ratio(primary_wrap, secondary_wrap):
    """Eq B4: F_p / F_s = theta_p / theta_s, the ratio of the clamping forces
    the belt asks of the two pulleys at rest on its ratio: each belt element
    of tension T over d(theta) is held by the two flanks at phi, which
    press on the sheave axially with ``T d(theta) / (2 tan phi)``; with one
    tension along both wraps (no radial slip, the belt's mass neglected) the
    clamping forces are ``T theta / (2 tan phi)`` on each pulley."""
    return primary_wrap / secondary_wrap


def belt_torque_capacity(secondary_force, primary_radius, primary_wrap, secondary_wrap,
                         half_angle, friction):
    """Eq B5: the engine torque the belt can carry before it slips [N m],
    with the secondary's clamping force ``F_s``: the capstan relation
    ``T_1 / T_2 = exp(mu' theta)`` over the smaller wrap, ``mu' = mu / sin
    phi`` the wedge's friction, and the creep arc (the tension changes only
    over the active arc at the belt's exit) on the secondary, so that
    ``2 tan(phi) F_s = T_2 (theta_s - theta) + (T_1 - T_2) / mu'``; then
    ``T = (T_1 - T_2) r_p``."""
    mu = friction / np.sin(half_angle)
    theta = np.minimum(primary_wrap, secondary_wrap)
    growth = np.expm1(mu * theta)  # T_1 / T_2 - 1 at the slip limit
    slack = 2.0 * np.tan(half_angle) * secondary_force / (
        (secondary_wrap - theta) + growth / mu)
    return slack * growth * primary_radius
