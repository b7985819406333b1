"""The secondary (driven) clutch from its parts: its sheave's travel, the
linear spring, the torsion spring wound through the helix, and the
clamping force they and the helix's torque feedback make
(docs/cvt-parts.md, eqs S1-S5).

The secondary's travel ``y`` [m] is its moving sheave's opening from the
low stop (the belt at its largest secondary radius). The helix angle
``psi`` is measured from the plane of rotation: the helix lifts the sheave
by ``r_h tan(psi)`` per radian it turns.

All functions take scalars or numpy arrays.
"""

from __future__ import annotations

import numpy as np

#: The share of the secondary's torque that passes through the helix: the
#: moving sheave's, half (both sheaves grip the belt alike), as the Terps
#: Racing Baja simulator takes it.
HELIX_TORQUE_SHARE = 0.5


def secondary_travel(pitch_radius, low_radius, half_angle):
    """Eq S1: y = 2 tan(phi) (r_s,low - r_s), the secondary sheave's opening [m]
    (eq P6 on the secondary, the belt sinking)."""
    return 2.0 * np.tan(half_angle) * (low_radius - pitch_radius)


def secondary_spring_force(travel, preload, rate):
    """Eq S2: F_ss = F_s0 + k_s y, the secondary's linear spring [N]."""
    return preload + rate * travel


def helix_twist(travel, helix_radius, helix_angle):
    """Eq S3: the sheave's turn as it opens by ``y`` along the helix [rad],
    ``y / (r_h tan psi)``."""
    return travel / (helix_radius * np.tan(helix_angle))


def helix_force(torque, helix_radius, helix_angle):
    """Eq S4: the axial force a torque ``T`` through the helix makes [N],
    ``T / (r_h tan psi)`` (virtual work: T d(theta) = F dy)."""
    return torque / (helix_radius * np.tan(helix_angle))


def secondary_clamping_force(travel, secondary_torque, preload, rate, torsion_rate,
                             pretension, helix_radius, helix_angle):
    """Eq S5: F_s = F_s0 + k_s y + (k_t (theta_0 + y / (r_h tan psi))
    + T_s / 2) / (r_h tan psi), the secondary's clamping force [N]: the linear
    spring, the torsion spring (pretension ``theta_0``, wound further as the
    sheave opens) and the helix's feedback of the torque ``T_s`` it passes.

    >>> round(float(secondary_clamping_force(0.0, 0.0, 100.0, 0.0, 1.0, 0.5,
    ...                                      0.05, np.pi / 4)), 9)
    110.0
    """
    twist = pretension + helix_twist(travel, helix_radius, helix_angle)
    torque = torsion_rate * twist + HELIX_TORQUE_SHARE * secondary_torque
    return (secondary_spring_force(travel, preload, rate)
            + helix_force(torque, helix_radius, helix_angle))
