"""The magnitude checks: every figure the model derives from a vehicle's
inputs (the overall ratios of eq 6, the speeds of eq 25, the inertia and mass
of eqs 13 and 15, the tractive force, eq 11's drag, eq 1's rear axle load)
must lie within :data:`MAGNITUDE_RANGE`, so that nothing overflows in a run;
the input farthest from 1 in orders of magnitude is blamed. And the car must
not be so light for its drag that a run's speeds fall below what the solvers
resolve (:func:`check_drag_scale`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cvtsim.constants import GRAVITY
from cvtsim.errors import ParameterError
from cvtsim.physics.cvt import overall_ratio, road_speed_at
from cvtsim.physics.dynamics import effective_mass, equivalent_inertia, tractive_force
from cvtsim.physics.engine import engine_torque
from cvtsim.physics.resistance import aerodynamic_drag
from cvtsim.physics.traction import static_moment

#: Every figure the model derives from the inputs (ratios, speeds, forces,
#: masses) must lie within this range, or be zero where zero is allowed:
#: the model multiplies up to three of them (a force times a ratio over a
#: mass), and 1e100 cubed still fits a float (1.8e308), so nothing overflows
#: to inf or NaN in the middle of a run.
MAGNITUDE_RANGE = (1e-100, 1e100)


def _in_range(quantity, zero_ok=False) -> bool:
    # (Where zero is allowed a tiny value is too: it adds nothing to a sum
    # and overflows nothing, so only the upper bound applies.)
    low, high = MAGNITUDE_RANGE
    size = abs(quantity)
    return math.isfinite(quantity) and (low <= size or zero_ok) and size <= high


def check_range(field, value, quantity, what, zero_ok=False):
    """Refuse ``value`` of ``field`` if the figure ``quantity`` it makes (``what``)
    is not finite or lies outside :data:`MAGNITUDE_RANGE` (zero may be allowed)."""
    if _in_range(quantity, zero_ok):
        return
    low, high = MAGNITUDE_RANGE
    raise ParameterError(
        field, value,
        f"makes {what} {quantity:.3g}, beyond what cvtsim computes with "
        f"({low:.0e} to {high:.0e} in SI): a mistyped value?",
    )


def _most_extreme(v, names, ratio=None) -> tuple[str, float]:
    """Of the inputs ``names``, the one farthest from 1 in orders of magnitude:
    the likely culprit when a figure derived from them is out of range."""
    def value(name):
        return ratio if name == "gearbox_ratio" and ratio is not None else getattr(v, name)

    def orders(name):
        x = abs(value(name))
        return math.inf if not math.isfinite(x) else abs(math.log10(x)) if x > 0 else -1.0

    name = max(names, key=orders)
    return name, value(name)


def check_magnitudes(v, ratio: float, peak: float | None = None) -> None:
    """Refuse inputs of the vehicle ``v`` whose derived figures at the gearbox
    ratio ``ratio`` would overflow (``--ratio 1e308``); ``peak``: the engine's
    peak torque [N m], else computed."""
    ratios = ("cvt_low_ratio", "cvt_high_ratio", "gearbox_ratio", "final_drive_ratio")
    # numpy scalars: a division by an underflowed zero gives inf, not an exception.
    r, ratio = np.float64(v.tyre_radius), np.float64(ratio)
    with np.errstate(all="ignore"):
        if peak is None:
            peak = peak_engine_torque(v)
        n_low = float(overall_ratio(v.cvt_low_ratio, ratio, v.final_drive_ratio))
        n_high = float(overall_ratio(v.cvt_high_ratio, ratio, v.final_drive_ratio))
        v_engage = float(road_speed_at(v.engagement_speed, n_low, r))
        v_top = float(road_speed_at(v.governed_speed, n_high, r))
        inertia = float(equivalent_inertia(n_low, v.primary_inertia, v.transmission_inertia,
                                           v.wheel_inertia, v.driveshaft_inertia,
                                           v.final_drive_ratio))
        mass = float(effective_mass(v.mass, inertia, r))
        force = float(tractive_force(peak, n_low, 1.0, r))
        drag = float(aerodynamic_drag(v_top, v.air_density, v.drag_coefficient,
                                      v.frontal_area))
        weight = np.float64(v.mass) * GRAVITY
        rear_load = float(static_moment(
            weight, v.cg_to_front_axle, 0.0, v.aero_center_height, v.grade, v.cg_height,
            v.hitch_force_longitudinal, v.hitch_height, v.hitch_force_vertical,
            v.hitch_to_rear_axle, v.wheelbase)) / v.wheelbase
    hitch = ("hitch_force_longitudinal", "hitch_force_vertical", "hitch_height",
             "hitch_to_rear_axle")
    checks = (
        ("the low phase's overall ratio (eq 6)", n_low, ratios, False),
        ("the overdrive's overall ratio (eq 6)", n_high, ratios, False),
        ("the speed at engagement (eq 25)", v_engage,
         ratios + ("engagement_speed", "tyre_radius"), False),
        ("the speed at the governor (eq 25)", v_top,
         ratios + ("governed_speed", "tyre_radius"), False),
        ("the rotating inertia at the wheels (eq 13)", inertia,
         ratios + ("primary_inertia", "transmission_inertia", "wheel_inertia",
                   "driveshaft_inertia"), False),
        ("the effective mass (eq 15)", mass,
         ratios + ("mass", "primary_inertia", "transmission_inertia", "wheel_inertia",
                   "tyre_radius"), False),
        ("the peak tractive force (eq 6)", force, ratios + ("tyre_radius",), False),
        ("the drag at the governor (eq 11)", drag,
         ratios + ("air_density", "drag_coefficient", "frontal_area", "tyre_radius"), True),
        ("the weight", weight, ("mass",), False),
        ("the rear axle load at rest (eq 1)", rear_load,
         ("mass", "wheelbase", "cg_to_front_axle", "cg_height") + hitch, False),
        ("the hitch's pull (eq 1)", v.hitch_force_longitudinal, hitch[:1], True),
        ("the hitch's vertical force (eq 1)", v.hitch_force_vertical, hitch[1:2], True),
    )
    for what, quantity, names, zero_ok in checks:
        quantity = float(quantity)
        if not _in_range(quantity, zero_ok):
            field, value = _most_extreme(v, names, float(ratio))
            check_range(field, value, quantity, what, zero_ok)


def peak_engine_torque(v) -> float:
    """The largest torque of eq 16 from idle to the governed speed, sampled
    as the validation samples it (513 points) [N m]."""
    speeds = np.linspace(v.idle_speed, v.governed_speed, 513)
    return float(np.max(engine_torque(speeds, v.torque_polynomial)))


#: The least speed at which eq 11's drag may equal the car's weight [m/s].
#: Below it drag's moment outweighs the weight's in eq 1 at speeds the
#: solvers cannot resolve (their tolerance is 1e-11 m/s): a slide's rear load,
#: and with it eq 28, then grows as the square of a speed of 1e-15 m/s, and
#: the exact solver's slides of 1e-25 s never ended (a mass of 1e-31 kg, or
#: 1e-40, in the reference car). A real car's is near 100 m/s, a feather's
#: 1 m/s; at 1 mm/s the car would be a speck of dust.
MIN_DRAG_SPEED = 1e-3


def check_drag_scale(v) -> None:
    """Refuse a vehicle ``v`` whose weight eq 11's drag would equal below
    :data:`MIN_DRAG_SPEED`: ``m g = rho C_d A V^2 / 2`` at ``V`` under 1 mm/s,
    blaming the mass when it is the input farthest from 1 in orders of
    magnitude, else the drag input that is."""
    drag_per_speed_squared = 0.5 * v.air_density * v.drag_coefficient * v.frontal_area
    weight = v.mass * GRAVITY
    if not drag_per_speed_squared > 0 or weight >= drag_per_speed_squared * MIN_DRAG_SPEED ** 2:
        return
    speed = math.sqrt(weight / drag_per_speed_squared)
    field, value = _most_extreme(v, ("mass", "air_density", "drag_coefficient", "frontal_area"))
    share = (speed / MIN_DRAG_SPEED) ** 2  # what the weight is of the least allowed
    unit = {f.name: f.metadata["unit"] for f in dataclasses.fields(v)}[field]
    unit = "" if unit == "-" else f" {unit}"
    allowed = (f"at least {value / share:.3g}{unit} for this drag" if field == "mass" else
               f"at most {value * share:.3g}{unit} for this mass")
    raise ParameterError(
        field, value,
        f"makes drag (eq 11) equal the weight at {speed:.3g} m/s, below the "
        f"{MIN_DRAG_SPEED:g} m/s a run needs; must be {allowed} (a mistyped value?)",
    )
