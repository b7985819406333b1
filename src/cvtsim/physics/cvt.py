"""The centrifugal CVT: its four phases (paper section IV.A-C, eqs 17-26):
the overall ratio (section III.B), the engine speed of a fixed ratio (eq 25)
and its inverse, the clutching engine speed (eqs 17-20), the clutch torque
(eqs 21-24), the shifting ratio (eq 26), the phase boundaries and each
phase's driveline efficiency.

Engine speeds are in rpm, road speeds in m/s. Parameters may be floats or
per-design arrays; factors that hold only parameters are grouped so that they
fold into one number (or one number a design) before they meet the state. A
"road speed" here is the speed of the driven tyres' surface, ``omega_w * r``:
it equals the vehicle speed while the tyres grip, and it is what sets the
engine speed and the CVT ratio when they slip (paper IV.D).

All functions take scalars or numpy arrays.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.physics.engine import engine_torque, engine_torque_slope

#: The phases of a run, in the order they occur (paper fig. 4), and a fifth,
#: ``governed``, once the engine reaches its governed speed in overdrive.
PHASES = ("clutching", "low", "shifting", "overdrive", "governed")


class Phase(IntEnum):
    """A phase of the run, numbered in the order they occur (series and
    batches store these numbers; ``PHASES[p]`` is the name)."""

    CLUTCHING = 0
    LOW = 1
    SHIFTING = 2
    OVERDRIVE = 3
    GOVERNED = 4


#: The phases' numbers as plain ints, for the hot paths (comparing an int with
#: an IntEnum member goes through the enum's attribute machinery).
CLUTCHING, LOW, SHIFTING, OVERDRIVE, GOVERNED = (int(p) for p in Phase)


def overall_ratio(cvt_ratio, gearbox_ratio, final_drive_ratio=1.0):
    """N_tf = N_CVT * N_gearbox * N_f (paper section III.B) [-]."""
    return cvt_ratio * (gearbox_ratio * final_drive_ratio)


def engine_speed_at(road_speed, overall_ratio, tyre_radius):
    """Engine speed of a fixed ratio, paper eq 25: N = 60 N_tf V / (2 pi r) [rpm].

    >>> round(engine_speed_at(10.0, 3.9 * 8.03, 0.2921), 1)
    10238.1
    """
    return road_speed * (RPM_PER_RAD_S * overall_ratio / tyre_radius)


def road_speed_at(engine_speed, overall_ratio, tyre_radius):
    """Inverse of eq 25: the road speed at which a fixed ratio turns the engine
    at ``engine_speed`` [m/s].

    The Table I top speeds (17.864 and 16.084 m/s): 0.9 overdrive, 23 in
    tyre, 3800 rpm governor.

    >>> round(road_speed_at(3800.0, 0.9 * 7.23, 0.2921), 2)
    17.86
    >>> round(road_speed_at(3800.0, 0.9 * 8.03, 0.2921), 3)
    16.084
    """
    return engine_speed * tyre_radius / (RPM_PER_RAD_S * overall_ratio)


def clutching_engine_speed(road_speed, idle_speed, engagement_speed, engagement_road_speed):
    """Engine speed while the belt slips, paper eqs 17-20.

    The quadratic through N(0) = N_i with dN/dV(0) = 0 and N(V_e) = N_e:
    ``N = N_i + (N_e - N_i) (V / V_e)^2``. Eq 20's printed coefficient 60.737
    is (1800 - 1600) / V_e^2 with V_e = 1.8146 m/s (to the printed digits).

    >>> round(clutching_engine_speed(1.0, 1600.0, 1800.0, 1.81463) - 1600.0, 3)
    60.737
    """
    return idle_speed + (engagement_speed - idle_speed) * (road_speed / engagement_road_speed) ** 2


def clutch_torque_coefficients(idle_clutch_torque, idle_speed, engagement_speed,
                               torque_polynomial):
    """Coefficients (a, b, c) of the clutch torque T = a N^2 + b N + c, eq 24.

    The quadratic of eqs 21-23: T(N_i) = T_i, T(N_e) = T_e and
    dT/dN(N_e) = C_1, with T_e and C_1 the engine torque (eq 16) and its slope
    at the engagement speed. With the paper's eq 16, N_i = 1600, N_e = 1800 rpm
    and T_i = 11.31 N m this gives eq 24 as printed.

    >>> a, b, c = clutch_torque_coefficients(11.31, 1600.0, 1800.0,
    ...                                      (-1.4879e-6, 8.3945e-3, 7.8578))
    >>> f"{a:.4e} {b:.4f} {c:.1f}"
    '-1.5574e-04 0.5637 -491.9'
    """
    torque_at_engagement = engine_torque(engagement_speed, torque_polynomial)
    slope_at_engagement = engine_torque_slope(engagement_speed, torque_polynomial)
    dn = idle_speed - engagement_speed
    a = (idle_clutch_torque - torque_at_engagement - slope_at_engagement * dn) / dn**2
    # T = a (N - N_e)^2 + C_1 (N - N_e) + T_e, expanded.
    b = slope_at_engagement - 2.0 * a * engagement_speed
    c = torque_at_engagement - slope_at_engagement * engagement_speed + a * engagement_speed**2
    return (a, b, c)


def clutch_torque(engine_speed, coefficients):
    """Torque the slipping primary passes on, eq 24 [N m] (N in rpm)."""
    a, b, c = coefficients
    return (a * engine_speed + b) * engine_speed + c


def shifting_cvt_ratio(road_speed, shift_speed, gearbox_ratio, tyre_radius,
                       final_drive_ratio=1.0):
    """CVT ratio that holds the engine at the shift speed, paper eq 26 [-].

    N_CVT = 2 pi r N_s / (60 N_gearbox V) (times 1/N_f with a final drive).
    """
    return (shift_speed * tyre_radius
            / (RPM_PER_RAD_S * gearbox_ratio * final_drive_ratio)) / road_speed


def phase_boundaries(vehicle, gearbox_ratio=None):
    """Road speeds at which the phases change [m/s]: engagement V_e, start of
    shifting, end of shifting (overdrive reached) and the governed speed.

    ``gearbox_ratio`` may be an array; the result is then a tuple of arrays.
    """
    g = vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio
    low = overall_ratio(vehicle.cvt_low_ratio, g, vehicle.final_drive_ratio)
    high = overall_ratio(vehicle.cvt_high_ratio, g, vehicle.final_drive_ratio)
    r = vehicle.tyre_radius
    return (
        road_speed_at(vehicle.engagement_speed, low, r),
        road_speed_at(vehicle.shift_speed, low, r),
        road_speed_at(vehicle.shift_speed, high, r),
        road_speed_at(vehicle.governed_speed, high, r),
    )


def phase_efficiency(phase, vehicle):
    """Driveline efficiency eta_tf in a phase (paper IV.A-C) [-].

    Clutching: gearbox and CV joints only (the CVT loss is inside eq 24);
    low ratio and overdrive: times ``cvt_efficiency_fixed`` (85 %); shifting:
    times ``cvt_efficiency_shifting`` (90 %).
    """
    base = vehicle.driveline_efficiency
    cvt = np.where(
        phase == SHIFTING, vehicle.cvt_efficiency_shifting,
        np.where(phase == CLUTCHING, 1.0, vehicle.cvt_efficiency_fixed),
    )
    return base * cvt
