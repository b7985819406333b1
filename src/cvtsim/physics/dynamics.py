"""Longitudinal dynamics: tractive force, rotating inertia and acceleration
(paper eqs 6, 13-15) and the spinning wheel of eq 29.

All functions take scalars or numpy arrays; SI units.
"""

from __future__ import annotations

import numpy as np


def tractive_force(torque, overall_ratio, efficiency, tyre_radius):
    """F_xr = T N_tf eta_tf / r, paper eq 6 [N], before inertia losses.

    >>> round(tractive_force(18.0, 30.0, 0.9, 0.3), 6)
    1620.0
    """
    return torque * (overall_ratio * efficiency / tyre_radius)


def equivalent_inertia(overall_ratio, primary_inertia, transmission_inertia,
                       wheel_inertia, driveshaft_inertia=0.0, final_drive_ratio=1.0):
    """The bracket of eq 13, the rotating inertia seen at the wheels [kg m^2]:
    (I_e + I_t) N_tf^2 + I_d N_f^2 + I_w.

    >>> round(equivalent_inertia(10.0, 0.01, 0.005, 1.0), 6)
    2.5
    """
    return (overall_ratio * overall_ratio * (primary_inertia + transmission_inertia)
            + (driveshaft_inertia * final_drive_ratio * final_drive_ratio + wheel_inertia))


def shaft_inertia(gearbox_ratio, transmission_inertia, wheel_inertia, driveshaft_inertia=0.0,
                  final_drive_ratio=1.0, overall_ratio=0.0, primary_inertia=0.0):
    """The rotating inertia seen at the wheels shaft by shaft [kg m^2]: each
    part charged at its own speed (beside the paper's lumped eq 13),

        I_e N_tf^2 + I_t (N_gearbox N_f)^2 + I_d N_f^2 + I_w.

    The kinetic energy of the turning parts is 1/2 sum(I_k omega_k^2) with
    omega_k = n_k omega_w; while n_k is constant its rate of change is
    (sum I_k n_k^2) omega_w alpha_w, so sum(I_k n_k^2) / r^2 adds to the
    mass in eq 15. The secondary pulley and gearbox input turn at
    N_gearbox N_f times the wheels, the driveshaft at N_f, the wheels at
    theirs, in every phase. The engine and primary pulley turn at N_tf times
    the wheels only at the CVT's fixed ratios (low and overdrive): pass
    ``overall_ratio`` = 0 where they do not (clutching: the engine follows
    its own speed behind the slipping belt, on its own torque; shifting: the
    engine holds the shift speed, so its kinetic energy does not change),
    and no engine inertia is charged to the car there.

    >>> round(shaft_inertia(8.0, 0.005, 1.0, overall_ratio=31.2, primary_inertia=0.01), 4)
    11.0544
    >>> round(shaft_inertia(8.0, 0.005, 1.0), 4)
    1.32
    """
    return (overall_ratio * overall_ratio * primary_inertia
            + (gearbox_ratio * final_drive_ratio) ** 2 * transmission_inertia
            + (driveshaft_inertia * final_drive_ratio * final_drive_ratio + wheel_inertia))


def effective_mass(mass, inertia, tyre_radius):
    """The denominator of eq 15, M + [(I_e + I_t) N_tf^2 + I_w] / r^2 [kg]
    (``inertia`` from :func:`equivalent_inertia`)."""
    return mass + inertia / (tyre_radius * tyre_radius)


def acceleration(tractive, drag, rolling, effective_mass, other_resistance=0.0):
    """Power-limited acceleration, paper eq 15 (eqs 13 and 14) [m/s^2]:
    a_x = (T N_tf eta_tf / r - D_A - R_x) / (M + J / r^2).

    ``other_resistance`` holds the grade force and the longitudinal hitch
    force (zero in the paper).

    >>> round(acceleration(1000.0, 50.0, 100.0, 250.0), 6)
    3.4
    """
    if isinstance(drag, (float, int)) and drag == 0.0:  # (no drag: one op fewer)
        return (tractive - (rolling + other_resistance)) / effective_mass
    return (tractive - drag - (rolling + other_resistance)) / effective_mass


def wheel_angular_acceleration(torque, overall_ratio, efficiency, friction_force,
                               tyre_radius, inertia):
    """Angular acceleration of spinning driven wheels, paper eq 29 [rad/s^2]:
    (T N_tf eta_tf - F_k r) / [(I_e + I_t) N_tf^2 + I_w], where
    F_k = mu_k (W b + D_A h_a) / (L - mu_k h) is the sliding friction force.

    >>> round(wheel_angular_acceleration(18.0, 30.0, 0.9, 1000.0, 0.3, 10.0), 6)
    18.6
    """
    return (torque * (overall_ratio * efficiency) - friction_force * tyre_radius) / inertia


def coast_speed(elapsed, initial_speed, resistance, drag_factor, effective_mass):
    """The speed of a car coasting with the clutch out [m/s]: eq 15 with no
    tractive force, the closed form of

        M_eff dv/dt = -(F_0 + c v^2),

    where ``resistance`` F_0 [N] is the part of the road load that does not
    change with speed (eq 12's f_r W cos(theta), the grade's W sin(theta) and
    a hitch's R_hx), ``drag_factor`` c = 1/2 rho C_D A [kg/m] eq 11's
    D_A / V^2, and ``effective_mass`` M_eff [kg] the mass with the rotating
    parts still turning with the wheels. With a = F_0 / M_eff and
    b = c / M_eff, after ``elapsed`` t >= 0 [s] from ``initial_speed`` v_0:

    - a > 0, b > 0: v = sqrt(a/b) tan(atan(v_0 sqrt(b/a)) - sqrt(a b) t),
      at rest from t = atan(v_0 sqrt(b/a)) / sqrt(a b) on;
    - a = 0, b > 0: v = v_0 / (1 + b v_0 t);
    - a < 0 (downhill, the grade beyond the rolling resistance), b > 0: toward
      the terminal speed u = sqrt(-a/b), v = u tanh(atanh(v_0/u) + sqrt(-a b) t)
      from below it, u coth(acoth(v_0/u) + sqrt(-a b) t) from above;
    - b = 0: v = v_0 - a t (at rest from v_0 / a on where a > 0).

    All arguments may be scalars or arrays (broadcast together).

    >>> round(float(coast_speed(10.0, 15.0, 100.0, 0.3, 240.0)), 6)
    9.035299
    >>> float(coast_speed(60.0, 15.0, 100.0, 0.3, 240.0))
    0.0
    >>> round(float(coast_speed(2.0, 10.0, 120.0, 0.0, 240.0)), 12)
    9.0
    """
    t, v0, mass, force, c = (np.asarray(x, float) for x in np.broadcast_arrays(
        elapsed, initial_speed, effective_mass, resistance, drag_factor))
    a, b = force / mass, c / mass
    with np.errstate(all="ignore"):
        ab = np.sqrt(np.abs(a * b))
        # a > 0: the tangent form, to rest
        k = np.sqrt(np.where(a > 0, b / np.where(a > 0, a, 1.0), 0.0))
        phase = np.arctan(v0 * k) - ab * t
        braking = np.where(phase > 0, np.tan(phase) / np.where(k > 0, k, 1.0), 0.0)
        # a < 0: toward the terminal speed, from below or from above
        u = np.sqrt(np.where(a < 0, -a / np.where(b > 0, b, 1.0), 1.0))
        r = v0 / u
        below = u * np.tanh(np.arctanh(np.clip(r, 0.0, 1.0 - 1e-16)) + ab * t)
        above = u / np.tanh(np.arctanh(np.clip(1.0 / np.where(r > 0, r, 1.0), 0.0, 1.0 - 1e-16))
                            + ab * t)
        driving = np.where(r < 1.0, below, np.where(r > 1.0, above, u))
        drag_only = v0 / (1.0 + b * v0 * t)
        linear = v0 - a * t
    return np.where(b > 0, np.where(a > 0, braking, np.where(a < 0, driving, drag_only)),
                    np.where(a > 0, np.maximum(linear, 0.0), linear))
