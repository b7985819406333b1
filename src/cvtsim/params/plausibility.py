"""The plausibility warnings: a valid vehicle whose values look mistyped (a
tyre diameter given as its radius, an idle clutch torque (eq 21) the engine
cannot give, tyres that grip less than they roll) builds, with one
:class:`~cvtsim.errors.CvtsimWarning` for each.
"""

from __future__ import annotations

import warnings

from cvtsim.errors import CvtsimWarning

#: Above this the tyre "radius" is likely a diameter: a 23 in Baja tyre has a
#: rolling radius of about 0.29 m, and a 30 in ATV tyre 0.38 m [m].
PLAUSIBLE_TYRE_RADIUS = 0.4
#: An idle clutch torque (eq 21) beyond this many times the engine's peak
#: torque cannot come from the engine: at idle the clutch only begins to bite.
PLAUSIBLE_CLUTCH_TORQUE_FACTOR = 3.0


def warn_implausible(v, peak: float) -> None:
    """One :class:`~cvtsim.errors.CvtsimWarning` for each valid value of the
    vehicle ``v`` that looks wrong (``peak``: the engine's peak torque [N m])."""
    if v.tyre_radius > PLAUSIBLE_TYRE_RADIUS:
        _warn(f"tyre_radius = {v.tyre_radius:.4g} m looks like a diameter: it is above "
              f"{PLAUSIBLE_TYRE_RADIUS} m, more than any Baja or ATV tyre's radius "
              f"(give the rolling radius, half the diameter)")
    if v.idle_clutch_torque > PLAUSIBLE_CLUTCH_TORQUE_FACTOR * peak:
        _warn(f"idle_clutch_torque = {v.idle_clutch_torque:.4g} N m is "
              f"{v.idle_clutch_torque / peak:.3g} times the engine's peak torque "
              f"({peak:.4g} N m, eq 16): the clutch cannot pass more than the engine gives "
              f"(a value in other units, or the secondary's torque?)")
    if v.static_friction < v.rolling_resistance_coefficient:
        _warn(f"static_friction = {v.static_friction:.4g} is below "
              f"rolling_resistance_coefficient = {v.rolling_resistance_coefficient:.4g}: "
              f"the tyres would hold less force than it takes to roll them")


def _warn(message: str) -> None:
    warnings.warn(message, CvtsimWarning, stacklevel=4)
