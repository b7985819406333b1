"""The checks a :class:`~cvtsim.params.vehicle.Vehicle` and its
:class:`~cvtsim.params.vehicle.RunSettings` make when built: each input
finite, positive or a fraction as it must be, the geometry and the engine
speeds in order, eq 16's torque and eq 24's clutch torque positive from idle
up, the front wheels down at the traction limit (eq 4) and both axles
loaded at rest (eq 1 and its front share).
"""

from __future__ import annotations

import math

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.params.magnitudes import check_drag_scale, check_magnitudes, check_range
from cvtsim.physics.cvt import clutch_torque, clutch_torque_coefficients
from cvtsim.physics.engine import engine_torque
from cvtsim.physics.traction import front_axle_load, static_moment


def check_finite(obj, name):
    """The field ``name`` of ``obj``, if it is a finite number, else :class:`ParameterError`."""
    value = getattr(obj, name)
    if not math.isfinite(value):
        raise ParameterError(name, value, "must be a finite number")
    return value


def check_positive(obj, name, what="must be greater than zero"):
    """The field ``name`` of ``obj``, if finite and above zero (else the error says ``what``)."""
    value = check_finite(obj, name)
    if not value > 0:
        raise ParameterError(name, value, what)
    return value


def check_non_negative(obj, name):
    """The field ``name`` of ``obj``, if finite and not below zero."""
    value = check_finite(obj, name)
    if value < 0:
        raise ParameterError(name, value, "must be zero or greater")
    return value


def check_efficiency(obj, name):
    """The field ``name`` of ``obj``, if it is an efficiency, a fraction in (0, 1]."""
    value = check_finite(obj, name)
    if not 0 < value <= 1:
        raise ParameterError(name, value, "must be in (0, 1] (a fraction, e.g. 0.85 or '85 %')")
    return value


#: The least wheel_inertia, as a share of mass tyre_radius^2: ten times
#: below a kart's driven axle (about 0.01 of it; a Baja car's wheels are about
#: 0.05), and where the exact solver still runs a sliding run in well under 1 s.
MIN_WHEEL_INERTIA_SHARE = 1e-3


#: The inputs that must be greater than zero (``wheel_inertia`` too).
POSITIVE_INPUTS = ("mass", "wheelbase", "cg_height", "tyre_radius", "static_friction",
                   "kinetic_friction", "gearbox_ratio", "final_drive_ratio",
                   "cvt_low_ratio", "cvt_high_ratio", "idle_speed", "engagement_speed",
                   "shift_speed", "governed_speed", "idle_clutch_torque")
#: The inputs that must be zero or greater (``hitch_force_growth`` too).
NON_NEGATIVE_INPUTS = ("aero_center_height", "rolling_resistance_coefficient",
                       "drag_coefficient", "frontal_area", "air_density", "primary_inertia",
                       "transmission_inertia", "driveshaft_inertia",
                       "hitch_height", "hitch_to_rear_axle")
#: The inputs that are fractions in (0, 1].
FRACTION_INPUTS = ("gearbox_efficiency", "cv_joint_efficiency", "cvt_efficiency_fixed",
                   "cvt_efficiency_shifting")


def allowed_range(name: str) -> tuple[float, float, str]:
    """The interval an input's own check allows, ``(low, high, words)``
    (the ends themselves may be refused: zero for an input that must be
    greater than zero), before any check between inputs.

    >>> allowed_range("mass"), allowed_range("gearbox_efficiency")[:2]
    ((0.0, inf, 'greater than zero'), (0.0, 1.0))
    """
    if name in POSITIVE_INPUTS or name == "wheel_inertia":
        return 0.0, math.inf, "greater than zero"
    if name in NON_NEGATIVE_INPUTS or name == "hitch_force_growth":
        return 0.0, math.inf, "zero or greater"
    if name in FRACTION_INPUTS:
        return 0.0, 1.0, "a fraction in (0, 1]"
    if name == "grade":
        return -math.pi / 2, math.pi / 2, "an angle between -90 and 90 degrees"
    return -math.inf, math.inf, "a finite number"


def validate_vehicle(v) -> float:
    """Refuse an invalid vehicle ``v`` (a :class:`~cvtsim.params.vehicle.Vehicle`
    being built); return its peak engine torque [N m]."""
    for name in POSITIVE_INPUTS:
        check_positive(v, name)
    # Eq 29 divides by the rotating inertia, so the wheels must have some.
    check_positive(v, "wheel_inertia", "must be greater than zero (eq 29 divides by the "
                   "rotating inertia; wheels and axle shafts are never weightless)")
    for name in NON_NEGATIVE_INPUTS:
        check_non_negative(v, name)
    for name in FRACTION_INPUTS:
        check_efficiency(v, name)
    for name in ("hitch_force_longitudinal", "hitch_force_vertical"):
        check_finite(v, name)
    check_non_negative(v, "hitch_force_growth")
    if not abs(check_finite(v, "grade")) < math.pi / 2:
        raise ParameterError("grade", v.grade, "must be an angle between -90 and 90 degrees")

    b = check_finite(v, "cg_to_front_axle")
    if not 0 < b < v.wheelbase:
        raise ParameterError(
            "cg_to_front_axle", b,
            f"must lie inside the wheelbase, between 0 and wheelbase = {v.wheelbase:.6g} m",
        )
    if v.kinetic_friction > v.static_friction:
        raise ParameterError(
            "kinetic_friction", v.kinetic_friction,
            f"must not exceed static_friction = {v.static_friction:.6g}",
        )
    if not v.wheelbase > v.static_friction * v.cg_height:
        raise ParameterError(
            "wheelbase", v.wheelbase,
            f"must exceed static_friction * cg_height = "
            f"{v.static_friction * v.cg_height:.6g} m (else the front wheels lift and "
            "eqs 4, 5 and 28 no longer hold)",
        )
    if not v.cvt_high_ratio < v.cvt_low_ratio:
        raise ParameterError(
            "cvt_high_ratio", v.cvt_high_ratio,
            f"must be below cvt_low_ratio = {v.cvt_low_ratio:.6g}",
        )
    if not v.idle_speed < v.engagement_speed:
        raise ParameterError(
            "engagement_speed", v.engagement_speed,
            f"must be above idle_speed = {v.idle_speed:.6g} rpm",
        )
    if not v.engagement_speed < v.shift_speed:
        raise ParameterError(
            "shift_speed", v.shift_speed,
            f"must be above engagement_speed = {v.engagement_speed:.6g} rpm",
        )
    if not v.shift_speed <= v.governed_speed:
        raise ParameterError(
            "governed_speed", v.governed_speed,
            f"must be at least shift_speed = {v.shift_speed:.6g} rpm",
        )

    coefficients = v.torque_polynomial
    if len(coefficients) == 0:
        raise ParameterError("torque_polynomial", coefficients, "needs at least one coefficient")
    if not all(math.isfinite(c) for c in coefficients):
        raise ParameterError("torque_polynomial", coefficients, "coefficients must be finite")
    speeds = np.linspace(v.idle_speed, v.governed_speed, 513)
    with np.errstate(all="ignore"):
        torque = engine_torque(speeds, coefficients)
    if not np.all(np.isfinite(torque)):
        worst = speeds[np.argmin(np.isfinite(torque))]
        raise ParameterError(
            "torque_polynomial", coefficients,
            f"gives a torque too large to compute with (it overflows at {worst:.0f} rpm)",
        )
    if not np.all(torque > 0):
        worst = speeds[np.argmin(torque)]
        raise ParameterError(
            "torque_polynomial", coefficients,
            f"must give positive torque at every speed from idle_speed to governed_speed "
            f"(it gives {np.min(torque):.4g} N m at {worst:.0f} rpm)",
        )

    peak_torque = float(np.max(torque))
    check_range("torque_polynomial", coefficients, peak_torque,
                "a peak engine torque (eq 16, from idle_speed to governed_speed)")
    with np.errstate(all="ignore"):
        clutch = clutch_torque_coefficients(
            v.idle_clutch_torque, v.idle_speed, v.engagement_speed, coefficients
        )
        clutch_speeds = np.linspace(v.idle_speed, v.engagement_speed, 257)
        transmitted = clutch_torque(clutch_speeds, clutch)
    if not np.all(np.isfinite(transmitted) & (transmitted > 0)):
        raise ParameterError(
            "idle_clutch_torque", v.idle_clutch_torque,
            "gives a clutch torque (eq 24) that is not positive everywhere between "
            "idle_speed and engagement_speed",
        )

    # The car must not lift its front wheels at its own traction limit (eq 4):
    # W_r <= W  <=>  b <= L - mu h.
    lift_margin = v.wheelbase - v.static_friction * v.cg_height
    if b > lift_margin:
        raise ParameterError(
            "cg_to_front_axle", b,
            f"must be at most wheelbase - static_friction * cg_height = {lift_margin:.6g} m, "
            "else the front wheels lift at the traction limit (eq 4)",
        )

    # The rear (driven) wheels must carry a load at rest (eq 1 with a = 0,
    # V = 0), else the car has no traction at all and tips back on a steep
    # downhill grade or under a hitch pulling up.
    check_rear_load(v)
    # ... and so must the front ones (eq 1's front share at rest), else the
    # car stands on its rear wheels before it moves: a grade steeper than
    # atan((L - b) / h), or a hitch that lifts the front.
    check_front_load(v)
    check_magnitudes(v, v.gearbox_ratio, peak_torque)
    check_drag_scale(v)
    # ... and enough of it. Sliding wheels settle where eq 29's torque meets the
    # tyres' friction at a rate of about M r^2 / I_w times the car's own: far
    # lighter wheels than any car has make eq 29 stiff, and the exact solver's
    # explicit steps shrink with I_w (a run at 1e-6 kg m^2 never finished).
    least = MIN_WHEEL_INERTIA_SHARE * v.mass * v.tyre_radius ** 2
    if v.wheel_inertia < least:
        raise ParameterError(
            "wheel_inertia", v.wheel_inertia,
            f"must be at least {MIN_WHEEL_INERTIA_SHARE:g} mass tyre_radius^2 = {least:.3g} "
            "kg m^2 (real driven wheels are 0.01 to 0.1 of it; lighter ones make eq 29 "
            "too stiff to integrate)")
    return peak_torque


def check_rear_load(v) -> None:
    """Refuse a vehicle whose rear (driven) wheels carry no load at rest (eq 1
    with a = 0, V = 0, grade and hitch counted), blaming the term that pulls
    the load down most."""
    with np.errstate(all="ignore"):
        moment = float(static_moment(
            v.weight, v.cg_to_front_axle, 0.0, v.aero_center_height, v.grade, v.cg_height,
            v.hitch_force_longitudinal, v.hitch_height, v.hitch_force_vertical,
            v.hitch_to_rear_axle, v.wheelbase))
    if moment > 0 and math.isfinite(moment):
        return
    load = moment / v.wheelbase
    # Blame the term of eq 1 that pulls the load down most.
    terms = {
        "grade": v.weight * (v.cg_to_front_axle * math.cos(v.grade)
                             + v.cg_height * math.sin(v.grade))
        - v.weight * v.cg_to_front_axle,
        "hitch_force_longitudinal": v.hitch_force_longitudinal * v.hitch_height,
        "hitch_force_vertical": v.hitch_force_vertical * (v.hitch_to_rear_axle + v.wheelbase),
    }
    field = min(terms, key=lambda k: terms[k] if math.isfinite(terms[k]) else -math.inf)
    shown = f"{load:.4g} N" if math.isfinite(load) else "not a finite number"
    raise ParameterError(
        field, getattr(v, field),
        f"lifts the rear (driven) wheels at rest: their load (eq 1 at rest, with grade and "
        f"hitch) is {shown}, and it must be positive",
    )


def front_lift_grade(v) -> float:
    """The grade [rad] at which the front wheels of ``v`` lift at rest with
    its hitch forces: eq 1's front share at rest,
    W (L - b) cos(theta) - W h sin(theta) - R_hx h_h - R_hz d_h = 0 (over L),
    is R cos(theta + phi) = C with R = W sqrt((L - b)^2 + h^2),
    phi = atan(h / (L - b)), C the hitch's moment; atan((L - b) / h) with no
    hitch (NaN where no grade carries the front)."""
    ahead = v.wheelbase - v.cg_to_front_axle
    hitch = v.hitch_force_longitudinal * v.hitch_height + v.hitch_force_vertical * v.hitch_to_rear_axle
    ratio = hitch / (v.weight * math.hypot(ahead, v.cg_height))
    if not -1.0 <= ratio <= 1.0:
        return math.nan
    return math.acos(ratio) - math.atan2(v.cg_height, ahead)


def check_front_load(v) -> None:
    """Refuse a vehicle whose front wheels carry no load at rest (eq 1's
    front share with a = 0, V = 0, grade and hitch counted,
    :func:`cvtsim.physics.traction.front_axle_load`), naming the grade or the
    hitch force that lifts them and what is allowed."""
    with np.errstate(all="ignore"):
        load = float(front_axle_load(
            0.0, v.weight, v.cg_to_front_axle, v.wheelbase, v.cg_height, 0.0,
            v.aero_center_height, v.grade, v.hitch_force_longitudinal, v.hitch_height,
            v.hitch_force_vertical, v.hitch_to_rear_axle))
    if load > 0 and math.isfinite(load):
        return
    shown = f"{load:.4g} N" if math.isfinite(load) else "not a finite number"
    lifted = f"lifts the front wheels at rest: their load (eq 1's front share at rest) is {shown}"
    # Blame the grade if it is steeper than level ground, else the hitch force
    # whose moment about the rear contact patch lifts the front most.
    terms = {"hitch_force_longitudinal": v.hitch_force_longitudinal * v.hitch_height,
             "hitch_force_vertical": v.hitch_force_vertical * v.hitch_to_rear_axle}
    field = max(terms, key=lambda k: terms[k] if math.isfinite(terms[k]) else math.inf)
    if v.grade > 0 or not terms[field] > 0:
        limit = front_lift_grade(v)
        how = "atan((L - b) / h)" if not any(terms.values()) else "with the hitch as set"
        allowed = (f"a grade below {math.degrees(limit):.4g} deg ({how})"
                   if math.isfinite(limit) and limit > 0 else "no grade (the hitch lifts them)")
        raise ParameterError("grade", v.grade, f"{lifted}; it must be positive: {allowed}")
    arm = v.hitch_height if field == "hitch_force_longitudinal" else v.hitch_to_rear_axle
    most = getattr(v, field) + load * v.wheelbase / arm
    raise ParameterError(field, getattr(v, field),
                         f"{lifted}; it must be positive: {field} below {most:.6g} N")
