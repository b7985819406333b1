"""The front wheels lifting in a run: eq 1's front share, the front axle load
(:func:`cvtsim.model.phases.front_load`), as a margin the solvers locate the
way they locate the slip onset, and the run's message where it falls to zero.

While the tyres grip, the car accelerates at eq 15 and the margin is a
function of the vehicle speed in each phase (:func:`grip_front_load`); while
they slide, at eq 28 with ``mu_k`` (:func:`cvtsim.model.phases.slide`), and the
margin is the front load at that acceleration. Either way the load transfer
``M a h / L`` of eq 1 and the drag's moment ``D_A h_a / L`` take load off the
front axle; the front wheels lift where nothing is left.
"""

from __future__ import annotations

from cvtsim.model import phases
from cvtsim.physics.cvt import PHASES


def grip_front_load(model, phase: int, speed):
    """Eq 1's front axle load [N] with gripping tyres in ``phase`` (an int) at
    vehicle speeds ``speed``: the car's acceleration is eq 15's
    (:func:`cvtsim.model.phases.grip`). The front wheels lift where it falls
    to zero."""
    a = phases.grip(model, phase, speed, margin=False)
    return phases.front_load(model, speed, a)


def front_lift_message(model, speed: float, acceleration: float, phase: int,
                       sliding: bool = False) -> str:
    """Why a run ended where its front wheels lift, in one line: the speed,
    the phase (of the tyre surface speed), and the terms of eq 1 that took
    the front axle's load, for one design (``model`` of floats)."""
    m = model
    at_rest = float(phases.front_load(m, 0.0, 0.0))
    # (eq 1's terms told apart by evaluating it: at rest, with the acceleration
    # alone, and at the speed with its drag)
    transfer = at_rest - float(phases.front_load(m, 0.0, acceleration))
    drag = at_rest - transfer - float(phases.front_load(m, speed, acceleration))
    name = PHASES[min(int(phase), len(PHASES) - 1)]
    how = "the tyres sliding, " if sliding else ""
    where = "as the car moves off" if speed == 0.0 else f"at {speed:.3f} m/s"
    return (f"the front wheels lift {where}, {how}in the {name} phase: the load transfer "
            f"of {acceleration:.3g} m/s^2 (M a h / L = {transfer:.1f} N) and the drag's "
            f"moment ({drag:.1f} N) take the whole {at_rest:.1f} N the front axle carries at "
            f"rest (eq 1's front share falls to zero; gearbox_ratio = "
            f"{float(m.gearbox_ratio):.4g})")


__all__ = ["grip_front_load", "front_lift_message"]
