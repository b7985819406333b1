"""The static shift curve from the parts (docs/cvt-parts.md, eqs C1-C4):
the CVT's state at any primary travel (pitch radii, ratio, wraps, the
secondary's travel), the primary's force balance against the belt, and the
engine speed that holds each ratio at full-throttle torque (eq 16), so the
shift curve against the CVT ratio and against road speed; and the
engagement speed at rest.

``parts`` is any object with ``primary``, ``secondary`` and ``belt``
holding the fields of :mod:`cvtsim.params.parts` (SI). Travels and ratios
may be arrays; engine speeds are in rpm, as everywhere in cvtsim.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.physics.cvt import road_speed_at
from cvtsim.physics.engine import engine_torque
from cvtsim.physics.parts import belt as belt_eqs
from cvtsim.physics.parts import primary as primary_eqs
from cvtsim.physics.parts import secondary as secondary_eqs

#: Bisection steps for the engine speed of eq C3 (each halves the bracket:
#: 80 take it far below a float's resolution).
SPEED_STEPS = 80


class CvtState(NamedTuple):
    """The CVT's geometry at a primary travel (eq C1)."""

    travel: np.ndarray  #: the primary's travel from fully open [m]
    primary_radius: np.ndarray  #: r_p [m]
    secondary_radius: np.ndarray  #: r_s [m], eq B2
    ratio: np.ndarray  #: N_CVT = r_s / r_p [-]
    primary_wrap: np.ndarray  #: theta_p [rad]
    secondary_wrap: np.ndarray  #: theta_s [rad]
    secondary_travel: np.ndarray  #: y [m], eq S1


class ShiftCurve(NamedTuple):
    """The static shift curve: at each primary travel, the engine speed at
    which the CVT holds that ratio at full throttle (eq C3)."""

    travel: np.ndarray  #: the primary's travel from fully open [m]
    ratio: np.ndarray  #: the CVT ratio there [-]
    engine_speed: np.ndarray  #: the engine speed that holds it [rpm]
    secondary_force: np.ndarray  #: the secondary's clamping force there [N]
    slipping: np.ndarray  #: whether the engine's torque there is above the belt's capacity (eq B5)


def low_stop_travel(parts) -> float:
    """The primary's travel at the low stop, where it clamps the belt [m]."""
    return parts.primary.primary_engagement_travel


def high_stop_travel(parts) -> float:
    """The primary's travel at the high stop [m]."""
    return parts.primary.primary_engagement_travel + parts.primary.primary_stroke


def cvt_state(parts, travel) -> CvtState:
    """Eq C1: the CVT's geometry at the primary travel ``x`` (from the low
    stop's to the high stop's): eq P6, the belt's closure (eq B2), the
    wraps (eq B3) and the secondary's opening (eq S1)."""
    p, b = parts.primary, parts.belt
    x = np.asarray(travel, dtype=float)
    r_p = primary_eqs.primary_pitch_radius(x, b.primary_low_radius,
                                           p.primary_engagement_travel, b.sheave_half_angle)
    r_s = belt_eqs.secondary_pitch_radius(r_p, b.belt_length, b.center_distance)
    r_s_low = belt_eqs.secondary_pitch_radius(b.primary_low_radius, b.belt_length,
                                              b.center_distance)
    wrap_p, wrap_s = belt_eqs.wrap_angles(r_p, r_s, b.center_distance)
    y = secondary_eqs.secondary_travel(r_s, r_s_low, b.sheave_half_angle)
    return CvtState(x, r_p, r_s, r_s / r_p, wrap_p, wrap_s, y)


def ratio_range(parts) -> tuple[float, float]:
    """The CVT ratios at the low and the high stop [-] (eq C1 at the stops)."""
    state = cvt_state(parts, [low_stop_travel(parts), high_stop_travel(parts)])
    return float(state.ratio[0]), float(state.ratio[1])


def secondary_force_at(parts, state: CvtState, secondary_torque):
    """Eq S5 with the secondary's parts, at ``state``, passing ``secondary_torque`` [N]."""
    s = parts.secondary
    return secondary_eqs.secondary_clamping_force(
        state.secondary_travel, secondary_torque, s.secondary_spring_preload,
        s.secondary_spring_rate, s.torsion_spring_rate, s.secondary_pretension,
        s.helix_radius, s.helix_angle)


def primary_surplus(parts, state: CvtState, omega, torque):
    """Eq C2: the primary's axial force beyond what holds the ratio [N],
    ``F_f - F_ps - (theta_p / theta_s) F_s``, at ``omega`` [rad/s] with the
    engine torque ``torque`` [N m] (the secondary passing ``torque N_CVT``,
    the belt's loss neglected): zero on the shift curve, above zero where
    the CVT shifts up."""
    p = parts.primary
    radius = primary_eqs.flyweight_radius(state.travel, p.flyweight_radius,
                                          p.ramp_travel, p.ramp_angle)
    slope = primary_eqs.ramp_slope(state.travel, p.ramp_travel, p.ramp_angle)
    flyweights = primary_eqs.flyweight_force(omega, p.flyweight_count, p.flyweight_mass,
                                             radius, slope)
    spring = primary_eqs.primary_spring_force(state.travel, p.primary_spring_preload,
                                              p.primary_spring_rate)
    secondary = secondary_force_at(parts, state, torque * state.ratio)
    return flyweights - spring - belt_eqs.clamping_force_ratio(
        state.primary_wrap, state.secondary_wrap) * secondary


def full_throttle_torque(engine_speed, torque_polynomial):
    """Eq 16 at ``engine_speed`` [rpm], never below zero [N m]: beyond the
    curve's zero the engine passes nothing to the belt."""
    return np.maximum(engine_torque(engine_speed, torque_polynomial), 0.0)


def shift_curve(parts, torque_polynomial, travel=None, points: int = 41) -> ShiftCurve:
    """Eq C3: the static shift curve at full throttle: at each primary travel
    (``travel``, or ``points`` from the low stop to the high stop), the
    engine speed [rpm] at which eq C2 is zero, found by bisection from a
    bracket that starts at rest and doubles until the flyweights win; with
    the ratio, the secondary's clamping force and whether the belt slips
    there (eq B5).
    """
    if travel is None:
        travel = np.linspace(low_stop_travel(parts), high_stop_travel(parts), points)
    state = cvt_state(parts, travel)

    def surplus(omega):
        torque = full_throttle_torque(omega * RPM_PER_RAD_S, torque_polynomial)
        return primary_surplus(parts, state, omega, torque)

    low = np.zeros_like(state.travel)
    high = np.full_like(state.travel, 100.0)  # rad/s
    for _ in range(64):
        short = surplus(high) <= 0
        if not np.any(short):
            break
        low, high = np.where(short, high, low), np.where(short, 2.0 * high, high)
    for _ in range(SPEED_STEPS):
        mid = 0.5 * (low + high)
        up = surplus(mid) > 0
        low, high = np.where(up, low, mid), np.where(up, mid, high)
    omega = 0.5 * (low + high)
    speed = omega * RPM_PER_RAD_S
    torque = full_throttle_torque(speed, torque_polynomial)
    force = secondary_force_at(parts, state, torque * state.ratio)
    b = parts.belt
    capacity = belt_eqs.belt_torque_capacity(force, state.primary_radius, state.primary_wrap,
                                             state.secondary_wrap, b.sheave_half_angle,
                                             b.belt_friction)
    return ShiftCurve(state.travel, state.ratio, speed, force, torque > capacity)


def shift_speed(parts, torque_polynomial) -> float:
    """The engine speed at which the upshift begins at full throttle [rpm]:
    eq C3 at the low stop."""
    return float(shift_curve(parts, torque_polynomial, [low_stop_travel(parts)]).engine_speed[0])


def engagement_speed(parts) -> float:
    """Eq P7 with the primary's parts: the engagement speed at rest [rpm]."""
    p = parts.primary
    omega = primary_eqs.engagement_omega(
        p.flyweight_count, p.flyweight_mass, p.flyweight_radius, p.ramp_travel, p.ramp_angle,
        p.primary_spring_preload, p.primary_spring_rate, p.primary_engagement_travel)
    return omega * RPM_PER_RAD_S


def shift_road_speed(curve: ShiftCurve, gearbox_ratio, tyre_radius, final_drive_ratio=1.0):
    """Eq C4: the road speed at each point of the shift curve [m/s], eq 25
    inverted with the overall ratio ``N_CVT N_gearbox N_f``."""
    return road_speed_at(curve.engine_speed, curve.ratio * gearbox_ratio * final_drive_ratio,
                         tyre_radius)


__all__ = ["CvtState", "ShiftCurve", "cvt_state", "engagement_speed",
           "ratio_range", "shift_curve", "shift_road_speed", "shift_speed"]
