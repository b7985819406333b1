"""Resistances to motion: aerodynamic drag (paper eq 11), rolling resistance
(eq 12), for a run up or down a grade the grade force of eq 1's free body,
and a sled's pull that grows with distance.

All functions take scalars or numpy arrays; SI units.
"""

from __future__ import annotations

import numpy as np


def aerodynamic_drag(speed, air_density, drag_coefficient, frontal_area):
    """D_A = 1/2 rho V^2 C_D A, paper eq 11 [N].

    >>> round(aerodynamic_drag(10.0, 1.204, 0.7, 0.78), 3)
    32.869
    """
    return speed * speed * (0.5 * air_density * drag_coefficient * frontal_area)


def rolling_resistance(weight, rolling_resistance_coefficient, grade=0.0):
    """R_x = f_r W, paper eq 12, with the normal load W cos(theta) on a grade [N].

    The paper takes f_r constant over the speeds of a Baja run.

    >>> round(float(rolling_resistance(2000.0, 0.05)), 6)
    100.0
    """
    return rolling_resistance_coefficient * weight * np.cos(grade)


def grade_resistance(weight, grade=0.0):
    """W sin(theta), the component of weight along the road [N]; zero on the
    paper's level ground."""
    return weight * np.sin(grade)


def hitch_force(initial, growth, distance):
    """R_hx + k s, a sled's pull at the hitch that grows with the distance
    pulled (none before the start) [N]; ``growth`` 0 is a constant hitch force.

    >>> float(hitch_force(300.0, 40.0, 10.0)), float(hitch_force(300.0, 40.0, -1.0))
    (700.0, 300.0)
    """
    return initial + growth * np.maximum(distance, 0.0)
