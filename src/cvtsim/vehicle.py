"""Vehicle and run parameters: frozen dataclasses, validated when built.

Names follow the project's nomenclature. Everything is SI except engine speeds,
which are in rpm because the paper's equations 16, 20, 24, 25 and 26 are written
in rpm. Defaults exist only where the paper (or a physical convention) fixes a
value; the source of each is given beside it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .engine import engine_torque

#: Gravitational acceleration used by the paper (section III.A) [m/s^2].
GRAVITY = 9.81

#: 150 ft, the SAE Baja acceleration event and the paper's distance [m].
BAJA_DISTANCE = 45.72


class ParameterError(ValueError):
    """A parameter that is outside what the model allows.

    ``field`` is the nomenclature name, ``value`` what was given and
    ``allowed`` a short statement of what is allowed.
    """

    def __init__(self, field: str, value, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {_show(value)}: {allowed}")

    def __reduce__(self):  # so that it crosses to and from worker processes whole
        return type(self), (self.field, self.value, self.allowed)


def _show(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, tuple):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return str(value)


@dataclass(frozen=True)
class Vehicle:
    """Every input of the paper's program, in SI (engine speeds in rpm).

    See the nomenclature in the README for each symbol. Only the road and
    hitch inputs of eq 1, the final drive (absent in the paper's car, so
    ``I_d = 0``, ``N_f = 1``) and the CVT efficiencies stated by the paper have
    defaults.
    """

    # chassis
    mass: float  #: M [kg], vehicle with driver
    wheelbase: float  #: L [m]
    cg_to_front_axle: float  #: b [m]
    cg_height: float  #: h [m]
    # aerodynamics (eq 11)
    drag_coefficient: float  #: C_D [-]
    frontal_area: float  #: A [m^2]
    aero_center_height: float  #: h_a [m]
    # tyres
    tyre_radius: float  #: r [m]
    static_friction: float  #: mu [-]
    kinetic_friction: float  #: mu_k [-]
    rolling_resistance_coefficient: float  #: f_r [-] (eq 12)
    # engine (eq 16)
    torque_polynomial: tuple[float, ...]  #: [N m], rpm; highest power first
    idle_speed: float  #: N_i [rpm]
    governed_speed: float  #: N_max [rpm]
    # CVT
    cvt_low_ratio: float  #: [-]
    cvt_high_ratio: float  #: [-]
    engagement_speed: float  #: N_e [rpm]
    shift_speed: float  #: N_s [rpm]
    idle_clutch_torque: float  #: T_i [N m] (eq 21)
    # driveline
    gearbox_ratio: float  #: N_gearbox [-]
    gearbox_efficiency: float  #: [-]
    cv_joint_efficiency: float  #: [-]
    primary_inertia: float  #: I_e [kg m^2]
    transmission_inertia: float  #: I_t [kg m^2]
    wheel_inertia: float  #: I_w [kg m^2]
    # Paper, section IV.B (fig. 5): 85 % in the fixed-ratio phases.
    cvt_efficiency_fixed: float = 0.85
    # Paper, section IV.C: 90 % while shifting.
    cvt_efficiency_shifting: float = 0.90
    # Paper, section IV: no final drive, so N_f = 1 and I_d = 0.
    final_drive_ratio: float = 1.0
    driveshaft_inertia: float = 0.0
    # Air at normal temperature and pressure (20 degC, 101.325 kPa), as the
    # paper says for eq 11 [kg/m^3].
    air_density: float = 1.204
    # Eq 1: the paper's run is on level ground with no hitch forces.
    grade: float = 0.0  #: theta [rad]
    hitch_force_longitudinal: float = 0.0  #: R_hx [N]
    hitch_force_vertical: float = 0.0  #: R_hz [N]
    hitch_height: float = 0.0  #: h_h [m]
    hitch_to_rear_axle: float = 0.0  #: d_h [m]

    def __post_init__(self):
        object.__setattr__(
            self, "torque_polynomial", tuple(float(c) for c in self.torque_polynomial)
        )
        for f in dataclasses.fields(self):
            if f.name == "torque_polynomial":
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f.name, value, "must be a number")
            object.__setattr__(self, f.name, float(value))
        _validate_vehicle(self)

    # -- derived quantities -------------------------------------------------
    @property
    def weight(self) -> float:
        """W = M g [N]."""
        return self.mass * GRAVITY

    @property
    def driveline_efficiency(self) -> float:
        """Gearbox and CV joints: all that applies in the clutching phase [-]."""
        return self.gearbox_efficiency * self.cv_joint_efficiency

    def with_ratio(self, gearbox_ratio: float) -> "Vehicle":
        """The same vehicle with another gearbox ratio."""
        return dataclasses.replace(self, gearbox_ratio=gearbox_ratio)

    def replace(self, **changes) -> "Vehicle":
        """The same vehicle with some inputs changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Every input by its nomenclature name, SI; engine speeds keyed ``_rpm``."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            key = f.name + "_rpm" if f.name in ENGINE_SPEED_FIELDS else f.name
            out[key] = list(value) if isinstance(value, tuple) else value
        return out


ENGINE_SPEED_FIELDS = ("idle_speed", "engagement_speed", "shift_speed", "governed_speed")


#: The most steps a stepping run may take (about two minutes of computing):
#: a finer step for a longer ``max_time`` would look like a hang.
MAX_STEPS = 100_000_000


@dataclass(frozen=True)
class RunSettings:
    """How a run is simulated: its length and the paper's time step."""

    # 150 ft, the paper's (and SAE Baja's) acceleration distance [m].
    distance: float = BAJA_DISTANCE
    # Paper, section IV: 0.001 s [s].
    time_step: float = 0.001
    # A run that has not covered the distance (or reached its top speed) by
    # then ends there, so that no run can hang [s].
    max_time: float = 600.0

    def __post_init__(self):
        for name in ("distance", "time_step", "max_time"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(name, value, "must be a number")
            object.__setattr__(self, name, float(value))
        _positive(self, "distance")
        _positive(self, "time_step")
        _positive(self, "max_time")
        if self.time_step > 1.0:
            raise ParameterError(
                "time_step", self.time_step, "must be at most 1 s (the paper uses 0.001 s)"
            )
        if self.max_time / self.time_step > MAX_STEPS:
            raise ParameterError(
                "time_step", self.time_step,
                f"must be at least max_time / {MAX_STEPS:.0e} = "
                f"{self.max_time / MAX_STEPS:.3g} s (a run of at most {MAX_STEPS:.0e} steps)",
            )
        if self.max_time < 10 * self.time_step:
            raise ParameterError(
                "max_time", self.max_time, "must be at least ten time steps"
            )


# -- validation ---------------------------------------------------------------

def _finite(obj, name):
    value = getattr(obj, name)
    if not math.isfinite(value):
        raise ParameterError(name, value, "must be a finite number")
    return value


def _positive(obj, name, what="must be greater than zero"):
    value = _finite(obj, name)
    if not value > 0:
        raise ParameterError(name, value, what)
    return value


def _non_negative(obj, name):
    value = _finite(obj, name)
    if value < 0:
        raise ParameterError(name, value, "must be zero or greater")
    return value


def _efficiency(obj, name):
    value = _finite(obj, name)
    if not 0 < value <= 1:
        raise ParameterError(name, value, "must be in (0, 1] (a fraction, e.g. 0.85 or '85 %')")
    return value


def _validate_vehicle(v: Vehicle) -> None:
    for name in ("mass", "wheelbase", "cg_height", "tyre_radius", "static_friction",
                 "kinetic_friction", "gearbox_ratio", "final_drive_ratio",
                 "cvt_low_ratio", "cvt_high_ratio", "idle_speed", "engagement_speed",
                 "shift_speed", "governed_speed", "idle_clutch_torque"):
        _positive(v, name)
    # Eq 29 divides by the rotating inertia, so the wheels must have some.
    _positive(v, "wheel_inertia", "must be greater than zero (eq 29 divides by the "
              "rotating inertia; wheels and axle shafts are never weightless)")
    for name in ("aero_center_height", "rolling_resistance_coefficient",
                 "drag_coefficient", "frontal_area", "air_density", "primary_inertia",
                 "transmission_inertia", "driveshaft_inertia",
                 "hitch_height", "hitch_to_rear_axle"):
        _non_negative(v, name)
    for name in ("gearbox_efficiency", "cv_joint_efficiency", "cvt_efficiency_fixed",
                 "cvt_efficiency_shifting"):
        _efficiency(v, name)
    for name in ("hitch_force_longitudinal", "hitch_force_vertical"):
        _finite(v, name)
    if not abs(_finite(v, "grade")) < math.pi / 2:
        raise ParameterError("grade", v.grade, "must be an angle between -90 and 90 degrees")

    b = _finite(v, "cg_to_front_axle")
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
    torque = engine_torque(speeds, coefficients)
    if not np.all(torque > 0):
        worst = speeds[np.argmin(torque)]
        raise ParameterError(
            "torque_polynomial", coefficients,
            f"must give positive torque at every speed from idle_speed to governed_speed "
            f"(it gives {np.min(torque):.4g} N m at {worst:.0f} rpm)",
        )

    from .cvt import clutch_torque, clutch_torque_coefficients  # noqa: PLC0415

    clutch = clutch_torque_coefficients(
        v.idle_clutch_torque, v.idle_speed, v.engagement_speed, coefficients
    )
    clutch_speeds = np.linspace(v.idle_speed, v.engagement_speed, 257)
    transmitted = clutch_torque(clutch_speeds, clutch)
    if not np.all(transmitted > 0):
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
