"""The primary (driving) clutch from its parts: the ramp that turns the
flyweights' outward travel into the moving sheave's axial travel, the
flyweights' axial force through it, the primary spring, the sheave's pitch
radius and the engagement speed at rest (docs/cvt-parts.md, eqs P1-P6).

The primary's travel ``x`` [m] is the moving sheave's axial travel from
fully open; it clamps the belt at ``x = x_g`` (the engagement travel), where
the belt sits at the low stop. The ramp is given as its angle against the
axis at a few travels (a straight ramp: one angle): its slope
``kappa = dr_f/dx = tan(angle)`` is interpolated linearly between them and
held beyond, so the flyweight radius (its integral) is smooth.

All functions take scalars or numpy arrays.
"""

from __future__ import annotations

import numpy as np


def ramp_slope(travel, ramp_travel, ramp_angle):
    """Eq P1: kappa(x) = dr_f/dx, the flyweights' outward travel per unit of
    the sheave's axial travel [-]: tan(ramp_angle) at each ``ramp_travel``,
    linear between them and constant beyond.

    >>> round(float(ramp_slope(0.003, (0.0, 0.01), (np.pi / 4, np.pi / 3))), 6)
    1.219615
    """
    slopes = np.tan(np.asarray(ramp_angle, dtype=float))
    return np.interp(travel, np.asarray(ramp_travel, dtype=float), slopes)


def ramp_height(travel, ramp_travel, ramp_angle):
    """Eq P2: h(x), the flyweights' outward travel [m], the integral of eq P1
    from 0 to ``x`` (exact: the slope is piecewise linear).

    >>> round(float(ramp_height(0.01, (0.0,), (np.pi / 4,))), 12)
    0.01
    """
    nodes = np.asarray(ramp_travel, dtype=float)
    slopes = np.tan(np.asarray(ramp_angle, dtype=float))
    x = np.asarray(travel, dtype=float)
    # The integral at each node (trapezoids: the slope is linear between nodes),
    # then the part of the segment below x (the slope there at its mean).
    at_nodes = np.concatenate(([slopes[0] * nodes[0]],
                               slopes[0] * nodes[0] + np.cumsum(
                                   0.5 * (slopes[1:] + slopes[:-1]) * np.diff(nodes))))
    below = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 1)
    start = np.where(x < nodes[0], 0.0, nodes[below])
    base = np.where(x < nodes[0], 0.0, at_nodes[below])
    slope_x = ramp_slope(x, nodes, ramp_angle)
    slope_start = np.where(x < nodes[0], slopes[0], slopes[below])
    return base + 0.5 * (slope_start + slope_x) * (x - start)


def flyweight_radius(travel, rest_radius, ramp_travel, ramp_angle):
    """Eq P3: r_f(x) = r_f0 + h(x), the flyweights' radius [m]."""
    return rest_radius + ramp_height(travel, ramp_travel, ramp_angle)


def flyweight_force(omega, count, mass, radius, slope):
    """Eq P4: F_f = n m omega^2 r_f kappa, the flyweights' axial force on the
    moving sheave [N] (virtual work: the centrifugal force n m omega^2 r_f
    through dr_f equals F_f through dx; the arms' own inertia and friction
    neglected). ``omega`` in rad/s.

    >>> round(float(flyweight_force(100.0, 4, 0.1, 0.05, 0.5)), 9)
    100.0
    """
    return (count * mass) * omega**2 * radius * slope


def primary_spring_force(travel, preload, rate):
    """Eq P5: F_ps = F_p0 + k_p x, the primary spring's force [N] (its preload
    at the sheave fully open)."""
    return preload + rate * travel


def primary_pitch_radius(travel, low_radius, engagement_travel, half_angle):
    """Eq P6: r_p = r_p,low + (x - x_g) / (2 tan phi), the primary's pitch
    radius [m]: closing the groove by dx lifts the belt (its width fixed) by
    dx / (2 tan phi), each of the two flanks at phi from the radial plane."""
    return low_radius + (travel - engagement_travel) / (2.0 * np.tan(half_angle))


def primary_travel(pitch_radius, low_radius, engagement_travel, half_angle):
    """Eq P6 inverted: the primary's travel at the pitch radius ``r_p`` [m]."""
    return engagement_travel + 2.0 * np.tan(half_angle) * (pitch_radius - low_radius)


#: Points at which the engagement speed looks for the hardest travel to pass
#: before the sheave reaches the belt (the two ends are always among them).
ENGAGEMENT_POINTS = 257


def engagement_omega(count, mass, rest_radius, ramp_travel, ramp_angle, preload, rate,
                     engagement_travel):
    """Eq P7: the engagement speed at rest [rad/s]: the least speed at which
    the flyweights carry the sheave from fully open to the belt, the largest
    over ``0 <= x <= x_g`` of ``sqrt(F_ps(x) / (n m r_f(x) kappa(x)))`` (no
    belt load before it clamps). With no travel to the belt (``x_g = 0``) it
    is ``sqrt(F_p0 / (n m r_f0 kappa_0))``.

    >>> round(engagement_omega(4, 0.1, 0.05, (0.0,), (np.pi / 4,), 200.0, 0.0, 0.0), 9)
    100.0
    """
    x = np.linspace(0.0, engagement_travel, ENGAGEMENT_POINTS)
    radius = flyweight_radius(x, rest_radius, ramp_travel, ramp_angle)
    slope = ramp_slope(x, ramp_travel, ramp_angle)
    need = primary_spring_force(x, preload, rate) / ((count * mass) * radius * slope)
    return float(np.sqrt(np.max(need)))
