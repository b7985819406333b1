"""The free inputs of a fit and their bounds: which vehicle inputs (a
part's among them: ``helix_angle``, ``belt_friction``, ...) may be fitted,
and the range each may take so that every trial vehicle is valid."""

from __future__ import annotations

import dataclasses
import difflib

from cvtsim.errors import FitError
from cvtsim.params.fields import PART_FIELDS
from cvtsim.params.metadata import CHOICES, PROFILE
from cvtsim.params.vehicle import Vehicle

#: Default bounds of the inputs the fit knows best, as factors of the start
#: value (see :func:`default_bounds`).
_BOUND_FACTORS = {
    "tyre_radius": (0.7, 1.3),
    "idle_clutch_torque": (0.2, 3.0),
    "rolling_resistance_coefficient": (0.0, 4.0),
    "mass": (0.5, 2.0),
}
_EFFICIENCIES = ("gearbox_efficiency", "cv_joint_efficiency", "cvt_efficiency_fixed",
                 "cvt_efficiency_shifting")
_MAY_BE_ZERO = ("primary_inertia", "transmission_inertia", "driveshaft_inertia",
                "rolling_resistance_coefficient", "drag_coefficient", "frontal_area",
                "aero_center_height")
#: Inertias that may be far from their start value (the reference car's are
#: a hundredth of a measured Baja pulley's): bounded by this at least [kg m^2].
_INERTIA_UPPER = 0.05


_NUMERIC_FIELDS = tuple(f.name for f in dataclasses.fields(Vehicle)
                        if f.name not in ("torque_polynomial", "cvt_parts") and f.name not in CHOICES)
#: The part inputs a fit may free: every number of the parts but the
#: flyweights' count (a whole number) and the ramp's tables.
PART_FREE = tuple(name for name, info in PART_FIELDS.items()
                  if info.kind != PROFILE and name != "flyweight_count")
#: Default bounds of the part inputs, as factors of the start value: the
#: parts' geometry closes the belt and their shift curve must stay below the
#: governed speed only near the start (0.8 to 1.25; the belt's length and the
#: flyweights' mass, whose shift curve climbs fastest, 0.9 to 1.1).
PART_BOUND_FACTORS = {"belt_length": (0.9, 1.1), "flyweight_mass": (0.9, 1.1)}
PART_BOUND_FACTOR = (0.8, 1.25)
#: Angles of the parts, bounded below these [rad] (half a degree short of
#: what the parts allow: the helix's 90 deg, the flanks' 45 deg).
ANGLE_LIMITS = {"helix_angle": 1.562, "sheave_half_angle": 0.777}


def check_free(free) -> tuple[str, ...]:
    """The free inputs' names, each a numeric :class:`Vehicle` field."""
    names = tuple(n.strip() for n in free if n.strip())
    for name in names:
        if name == "torque_polynomial":
            raise FitError("free", name, "the torque curve is not fitted; measure it on a "
                           "dynamometer, or fit the inputs that are single numbers")
        if name in CHOICES:
            shown = " or ".join(repr(c) for c in CHOICES[name])
            raise FitError("free", name, f"is a choice ({shown}), not a number: a fit takes "
                           "inputs that are single numbers")
        if name not in _NUMERIC_FIELDS + PART_FREE:
            close = difflib.get_close_matches(name, _NUMERIC_FIELDS + PART_FREE, n=1)
            hint = f"; did you mean {close[0]}?" if close else \
                "; the inputs are the vehicle file's keys, e.g. engagement_speed, tyre_radius"
            raise FitError("free", name, f"unknown vehicle input{hint}")
    seen = set()
    for name in names:
        if name in seen:
            raise FitError("free", name, "given twice")
        seen.add(name)
    return names


def default_bounds(vehicle: Vehicle, name: str, free=()) -> tuple[float, float]:
    """Bounds of a free input that keep every trial vehicle valid: a range
    about its start value (0.5 to 2 times by default; see the module's
    table), cut to what the vehicle allows (engine speeds in their order,
    efficiencies in (0, 1], ...). Two free engine speeds meet half-way."""
    x0 = vehicle.input_value(name)
    lo_f, hi_f = (PART_BOUND_FACTORS.get(name, PART_BOUND_FACTOR) if name in PART_FREE
                  else _BOUND_FACTORS.get(name, (0.5, 2.0)))
    lo, hi = sorted((x0 * lo_f, x0 * hi_f))  # a negative input (a hitch force) too
    if x0 == 0:
        lo, hi = 0.0, 1.0
    if name in ("primary_inertia", "transmission_inertia", "driveshaft_inertia"):
        lo, hi = 0.0, max(hi, _INERTIA_UPPER)
    elif name in _MAY_BE_ZERO:
        lo = 0.0
    if name == "rolling_resistance_coefficient":
        hi = max(hi, 0.2)
    if name in _EFFICIENCIES:
        hi = min(hi, 1.0)
    speeds = {"idle_speed": vehicle.idle_speed, "engagement_speed": vehicle.engagement_speed,
              "shift_speed": vehicle.shift_speed, "governed_speed": vehicle.governed_speed}
    order = list(speeds)
    if name in speeds:
        k = order.index(name)
        margin = 1.0  # rpm: the order is strict (idle < engagement < shift)
        if k > 0:
            below = order[k - 1]
            limit = speeds[below] if below not in free else 0.5 * (speeds[below] + x0)
            lo = max(lo, limit + margin)
        if k < len(order) - 1:
            above = order[k + 1]
            limit = speeds[above] if above not in free else 0.5 * (speeds[above] + x0)
            if name == "shift_speed" and above not in free:
                hi = min(hi, limit)  # shift_speed may equal governed_speed
            else:
                hi = min(hi, limit - margin)
    if name in ANGLE_LIMITS:
        hi = min(hi, ANGLE_LIMITS[name])
    if name == "kinetic_friction":
        hi = min(hi, vehicle.static_friction)
    if name == "cvt_high_ratio":
        hi = min(hi, vehicle.cvt_low_ratio * (1 - 1e-6))
    if name == "cvt_low_ratio":
        lo = max(lo, vehicle.cvt_high_ratio * (1 + 1e-6))
    if name in PART_FREE and vehicle.cvt_model == "parts":
        lo, hi = (_valid_part_end(vehicle, name, x0, end) for end in (lo, hi))
    return float(lo), float(hi)


#: Bisection steps that bring a part's bound in to a valid vehicle (to
#: 2^-12 of the range's half: a thousandth of a degree of helix).
_PART_BOUND_STEPS = 12


def _valid_part_end(vehicle: Vehicle, name: str, x0: float, end: float) -> float:
    """``end``, or the farthest value toward it from ``x0`` at which the
    parts still make a valid vehicle (a helix 0.8 times a shallow one's
    angle ends the shift curve above the governed speed: the GX9 at 28 deg
    has 27 deg left, not 22.4). ``x0`` itself invalid: ``end`` (the fit
    refuses the start vehicle itself, in one line)."""
    from cvtsim.errors import ParameterError  # noqa: PLC0415
    from cvtsim.model.model import Model  # noqa: PLC0415

    def valid(x: float) -> bool:
        try:
            Model.of(vehicle.replace(**{name: x}))
        except ParameterError:
            return False
        return True

    if valid(end) or not valid(x0):
        return end
    good, bad = x0, end
    for _ in range(_PART_BOUND_STEPS):
        mid = 0.5 * (good + bad)
        good, bad = (mid, bad) if valid(mid) else (good, mid)
    return good


#: The engine speeds whose default bounds the logs narrow (see :func:`log_bounds`).
LOG_BOUNDED = ("engagement_speed", "shift_speed")


def log_bounds(vehicle: Vehicle, name: str, logs, free=()) -> tuple[float, float]:
    """Default bounds of a free input narrowed to what the logs show, where
    they show it (:func:`default_bounds` otherwise, and always within it):
    ``engagement_speed`` lies between the idle (the vehicle's, which the fit
    reads from the logs) and the engine's top in the pulls; ``shift_speed``
    within 0.7 to 1.1 times that top."""
    lo, hi = default_bounds(vehicle, name, free)
    tops = [log.run_pull.engine_top for log in logs
            if getattr(log, "run_pull", None) is not None and log.run_pull.engine_top]
    if name not in LOG_BOUNDED or not tops:
        return lo, hi
    top = min(tops)
    if name == "engagement_speed":
        new = (max(lo, vehicle.idle_speed + 1.0), min(hi, top))
    else:
        new = (max(lo, 0.7 * top), min(hi, 1.1 * top))
    return (float(new[0]), float(new[1])) if new[0] < new[1] else (lo, hi)
