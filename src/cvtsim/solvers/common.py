"""What both solvers need: where the run's speed is bounded, and the messages
for runs that cannot finish."""

from __future__ import annotations

import numpy as np

from ..model import Model
from .brent import brentq

# Points per phase at which the power-limited acceleration is sampled to find
# its first zero; a root is then polished with Brent's method. Eq 15 is smooth
# within a phase, so a sign change cannot hide between 256 samples unless two
# roots lie closer than 1/256 of the phase (then the car stops at the first
# one either way, up to that gap).
_SAMPLES = 256


def phase_starts(model: Model):
    """Speeds at which each phase (before ``governed``) begins and ends."""
    ve, vs1, vs2, vmax = model.boundaries
    return ((0.0, ve), (ve, vs1), (vs1, vs2), (vs2, vmax))


def top_speed(model: Model):
    """The highest speed a gripping run reaches, and how it is limited.

    Returns ``(speed, limit, finite)``: ``limit`` is ``"governor"`` when the
    car reaches the governed speed in overdrive, ``"drag"`` when the
    power-limited acceleration (eq 15) falls to zero first, and ``"none"``
    when it is not positive even at rest. ``finite`` says whether the speed is
    reached in finite time: at the governor, or at a phase change where the
    acceleration jumps from positive to negative (the run then holds that
    speed), but not where eq 15 falls smoothly to zero.
    """
    for index, (lo, hi) in enumerate(phase_starts(model)):
        if hi <= lo:
            continue
        phase = np.full(_SAMPLES, index)
        speeds = np.linspace(lo, hi, _SAMPLES)
        values = _phase_acceleration(model, speeds, phase)
        if values[0] <= 0.0:
            return (float(lo), "none" if index == 0 and lo == 0.0 else "drag", lo > 0.0)
        negative = np.nonzero(values <= 0.0)[0]
        if negative.size:
            k = negative[0]

            def f(x, index=index):
                return float(_phase_acceleration(model, np.array([x]),
                                                 np.array([index]))[0])

            root = brentq(f, speeds[k - 1], speeds[k], xtol=1e-13, rtol=1e-15)
            return (float(root), "drag", False)
    return (float(model.boundaries[3]), "governor", True)


def _phase_acceleration(model: Model, speeds, phase):
    """Eq 15 with the phase fixed (so a phase's formula holds at its ends)."""
    drive = model.drive(speeds, phase=phase)
    return model.power_limited_acceleration(speeds, drive=drive)


def cannot_start_message(model: Model) -> str:
    v = model.vehicle
    d = model.drive(0.0)
    r = model.road(0.0)
    return (f"the car cannot start: at rest the drive gives {d.tractive_force:.1f} N "
            f"(clutch torque {d.torque:.2f} N m through an overall ratio of "
            f"{d.overall_ratio:.3g}) against {r.rolling_resistance_force + r.other_resistance:.1f} N "
            f"of rolling, grade and hitch resistance (gearbox_ratio = {model.gearbox_ratio:.4g}, "
            f"mass = {v.mass:.4g} kg)")


def slip_onset(model: Model):
    """The vehicle speed at which a gripping run first slips, or ``None``.

    A run that grips visits every speed from rest to its top speed, so it
    slips exactly where the power-limited acceleration (eq 15) first exceeds
    the traction limit (eq 28) on that range. Found like :func:`top_speed`:
    samples in each phase, then Brent's method on the first sign change.
    """
    speed_limit, _, _ = top_speed(model)
    for index, (lo, hi) in enumerate(phase_starts(model)):
        hi = min(hi, speed_limit)
        if hi <= lo:
            break
        speeds = np.linspace(lo, hi, _SAMPLES)
        margin = _phase_margin(model, speeds, np.full(_SAMPLES, index))
        positive = np.nonzero(margin > 0.0)[0]
        if positive.size:
            k = positive[0]
            if k == 0:
                return float(lo)

            def f(x, index=index):
                return float(_phase_margin(model, np.array([x]), np.array([index]))[0])

            return float(brentq(f, speeds[k - 1], speeds[k], xtol=1e-13, rtol=1e-15))
    return None


def _phase_margin(model: Model, speeds, phase):
    drive = model.drive(speeds, phase=phase)
    road = model.road(speeds)
    return (model.power_limited_acceleration(speeds, drive=drive, road=road)
            - road.traction_limit)
