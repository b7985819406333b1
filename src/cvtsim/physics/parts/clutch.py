"""The primary as a centrifugal clutch: its clamping force on the belt at
the engaged position, the torque the belt passes while it slips on the
primary's flanks, and the flare speed at which that torque meets the
engine's (docs/cvt-parts.md, "The launch from parts", eqs K1-K3).

Speeds in rad/s, forces in N, torques in N m; every function takes scalars
or numpy arrays (one entry a design) and broadcasts them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.physics.engine import engine_torque
from cvtsim.physics.parts import primary as primary_eqs
from cvtsim.physics.parts.primary import flyweight_force

#: Bisection steps for the flare speed (eq K3, :func:`flare_speed`): each halves the bracket, 80
#: take it far below a float's resolution.
FLARE_STEPS = 80


def engaged_clamping_force(omega, count, mass, radius, slope, spring_force,
                           engagement_omega):
    """Eq K1: the primary's axial clamping force on the belt at the engaged
    position x_g [N], ``F_ax = F_f(omega, x_g) - F_ps(x_g)`` (eqs P4, P5
    there: ``radius`` r_f(x_g), ``slope`` kappa(x_g), ``spring_force``
    F_ps(x_g)) from the engagement speed at rest ``engagement_omega`` (eq
    P7) up, zero below it (the sheave has not reached the belt) and never
    below zero.

    >>> float(engaged_clamping_force(100.0, 4, 0.1, 0.05, 0.5, 40.0, 90.0))
    60.0
    >>> float(engaged_clamping_force(80.0, 4, 0.1, 0.05, 0.5, 40.0, 90.0))
    0.0
    """
    force = flyweight_force(omega, count, mass, radius, slope) - spring_force
    return np.where(omega >= engagement_omega, np.maximum(force, 0.0), 0.0)


def clutch_torque_capacity(clamping_force, pitch_radius, half_angle, friction):
    """Eq K2: the torque the belt passes while it slips on the primary
    [N m], ``T_c = 2 mu F_ax r_p / cos(phi)``.

    Each flank, at ``phi`` to the radial plane, presses the belt with a
    normal force N whose axial part N cos(phi) is the clamping force; the
    belt slipping over the whole wrap, kinetic friction ``mu`` acts along
    the belt on both flanks, 2 mu N, at the pitch radius. (The same follows
    from the capstan with the wedge's friction mu / sin(phi) over a wrap
    that slips everywhere, eq B4's clamping force integrated over it: the
    wrap angle cancels.)

    >>> round(float(clutch_torque_capacity(1000.0, 0.025, 0.0, 0.5)), 12)
    25.0
    """
    return 2.0 * friction * clamping_force * pitch_radius / np.cos(half_angle)


class ClutchConstants(NamedTuple):
    """What eqs K1-K3 take from the parts: the primary at its engaged
    position x_g and the belt there (each a float, or an array a design)."""

    count: object  #: n, the flyweights
    mass: object  #: m [kg], each
    radius: object  #: r_f(x_g) [m], eq P3
    slope: object  #: kappa(x_g) [-], eq P1
    spring_force: object  #: F_ps(x_g) [N], eq P5
    engagement_omega: object  #: eq P7 [rad/s]
    pitch_radius: object  #: r_p,low [m]
    half_angle: object  #: phi [rad]
    friction: object  #: mu [-]


def clutch_constants(parts) -> ClutchConstants:
    """The constants of eqs K1-K3 for ``parts`` (a
    :class:`~cvtsim.params.parts.CvtParts`)."""
    p, b = parts.primary, parts.belt
    x = p.primary_engagement_travel
    return ClutchConstants(
        p.flyweight_count, p.flyweight_mass,
        float(primary_eqs.flyweight_radius(x, p.flyweight_radius, p.ramp_travel, p.ramp_angle)),
        float(primary_eqs.ramp_slope(x, p.ramp_travel, p.ramp_angle)),
        float(primary_eqs.primary_spring_force(x, p.primary_spring_preload,
                                               p.primary_spring_rate)),
        primary_eqs.engagement_omega(p.flyweight_count, p.flyweight_mass, p.flyweight_radius,
                                     p.ramp_travel, p.ramp_angle, p.primary_spring_preload,
                                     p.primary_spring_rate, x),
        b.primary_low_radius, b.sheave_half_angle, b.belt_friction)


def clutch_torque(omega, c: ClutchConstants):
    """Eqs K1 and K2 with the constants ``c``: the slipping clutch's torque
    at the engine speed ``omega`` [rad/s] -> [N m]."""
    clamp = engaged_clamping_force(omega, c.count, c.mass, c.radius, c.slope, c.spring_force,
                                   c.engagement_omega)
    return clutch_torque_capacity(clamp, c.pitch_radius, c.half_angle, c.friction)


def flare_speed(c: ClutchConstants, torque_polynomial, highest_speed):
    """Eq K3: the flare speed [rpm], where the slipping clutch's torque (eqs
    K1, K2 with the constants ``c``) meets the engine's at full throttle
    (eq 16), ``T_c(w) = T_e(w)``, found by bisection between the
    engagement speed and ``highest_speed`` [rpm]; NaN where the clutch's
    torque stays below the engine's all the way up (a design whose clutch
    cannot hold the engine there). With the car held at rest the engine
    runs up to it (``I_e dw/dt = T_e - T_c`` falls to zero there) and no
    further.

    >>> c = ClutchConstants(4, 0.1, 0.05, 0.5, 0.0, 0.0, 0.025, 0.0, 0.5)
    >>> round(float(flare_speed(c, (20.0,), 10000.0)) / RPM_PER_RAD_S, 6)  # sqrt(20 / 0.00025)
    282.842712
    """
    def surplus(omega):
        return engine_torque(omega * RPM_PER_RAD_S, torque_polynomial) - clutch_torque(omega, c)

    high = np.asarray(highest_speed, dtype=float) / RPM_PER_RAD_S
    low = np.asarray(c.engagement_omega, dtype=float)
    low, high = np.broadcast_arrays(low, high * np.ones_like(np.asarray(c.friction, float)))
    holds = surplus(high) <= 0.0
    for _ in range(FLARE_STEPS):
        mid = 0.5 * (low + high)
        up = surplus(mid) > 0.0
        low, high = np.where(up, mid, low), np.where(up, high, mid)
    return np.where(holds, 0.5 * (low + high), np.nan) * RPM_PER_RAD_S


__all__ = ["ClutchConstants", "clutch_constants", "clutch_torque", "clutch_torque_capacity",
           "engaged_clamping_force", "flare_speed"]
