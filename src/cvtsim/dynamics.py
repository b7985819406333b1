"""Longitudinal dynamics: tractive force, rotating inertia and acceleration
(paper eqs 6, 13-15) and the spinning wheel of eq 29.

All functions take scalars or numpy arrays; SI units.
"""

from __future__ import annotations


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
