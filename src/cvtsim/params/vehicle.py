"""Vehicle and run parameters: frozen dataclasses, validated when built.

Names follow the project's nomenclature. Everything is SI except engine speeds,
which are in rpm because the paper's equations 16, 20, 24, 25 and 26 are written
in rpm. Defaults exist only where the paper (or a physical convention) fixes a
value; the source of each is given beside it.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cvtsim.constants import BAJA_DISTANCE, GRAVITY  # noqa: F401 - re-exported: defined there
from cvtsim.errors import CvtsimWarning, ParameterError  # noqa: F401 - re-exported: defined there
from cvtsim.physics.engine import engine_torque


# -- the inputs: each one's unit, symbol, source and place in the file ---------

def _input(kind: str, unit: str, symbol: str, section: str, source: str,
           default=dataclasses.MISSING):
    """A dataclass field of an input, with its metadata: ``kind`` (the kind of
    quantity in :data:`cvtsim.units.KINDS` that reads a value with a unit),
    ``unit`` (as CSV headers write it, ``-`` for a plain number), ``symbol``
    (the paper's), ``section`` (of the vehicle file) and ``source`` (the
    equations that use it, and where a default comes from)."""
    return dataclasses.field(default=default, metadata={
        "kind": kind, "unit": unit, "symbol": symbol, "section": section, "source": source,
    })


#: The kind of ``torque_polynomial``: a list of plain numbers.
COEFFICIENTS = "coefficients"

#: The kind of an input that names one of a few readings of the model.
CHOICE = "choice"

#: The readings each choice input allows, the first the default.
CHOICES = {
    "traction_check": ("force", "paper"),
    "inertia_model": ("paper", "per_shaft"),
}


def _choice(section: str, source: str, name: str):
    return dataclasses.field(default=CHOICES[name][0], metadata={
        "kind": CHOICE, "unit": "-", "symbol": "", "section": section, "source": source,
    })


@dataclass(frozen=True, kw_only=True)
class Vehicle:
    """Every input of the paper's program, in SI (engine speeds in rpm).

    Fields are keyword-only, in the order of the vehicle file; each one's
    unit, symbol, section and source are in its metadata (see
    :func:`field_info`). A field may be given as a number in its unit or as
    a string with a unit (``tyre_radius="11 in"``); it is held as a float.
    Only the road and hitch inputs of eq 1, the final drive (absent in the
    paper's car, so ``I_d = 0``, ``N_f = 1``), the air density and the CVT
    efficiencies stated by the paper have defaults.
    """

    # chassis
    mass: float = _input("mass", "kg", "M", "chassis",
                         "eqs 1, 13-15; vehicle with driver")
    wheelbase: float = _input("length", "m", "L", "chassis", "eqs 1-5, 28")
    cg_height: float = _input("length", "m", "h", "chassis", "eqs 1-5, 28")
    cg_to_front_axle: float = _input("length", "m", "b", "chassis",
                                     "eqs 1-4; horizontal, from the front axle")
    # aerodynamics
    drag_coefficient: float = _input("fraction", "-", "C_D", "aero", "eq 11")
    frontal_area: float = _input("area", "m^2", "A", "aero", "eq 11")
    air_density: float = _input(
        "density", "kg/m^3", "rho", "aero",
        "eq 11; default: air at normal temperature and pressure (20 degC, "
        "101.325 kPa), as the paper says", 1.204)
    aero_center_height: float = _input("length", "m", "h_a", "aero",
                                       "eq 1; height of the aerodynamic force")
    # tyres
    tyre_radius: float = _input("length", "m", "r", "tyres",
                                "eqs 6, 13-15, 25; rolling radius of the driven wheels")
    static_friction: float = _input("fraction", "-", "mu", "tyres", "eqs 4, 5, 28")
    kinetic_friction: float = _input("fraction", "-", "mu_k", "tyres",
                                     "eqs 28, 29 while the tyres slide (section IV.D)")
    rolling_resistance_coefficient: float = _input("fraction", "-", "f_r", "tyres", "eq 12")
    traction_check: str = _choice(
        "tyres",
        "how slip is judged: 'force' (default), the driven tyres' force (the car's force "
        "balance) against mu times eq 1's rear axle load, every resistance and the grade "
        "counted; 'paper', eq 15 against eq 28 as printed (level ground, no resistance)",
        "traction_check")
    # engine (eq 16)
    torque_polynomial: tuple[float, ...] = _input(
        COEFFICIENTS, "N m vs rpm", "", "engine",
        "eq 16; coefficients, highest power first (or fitted to [engine.torque_table])")
    idle_speed: float = _input("engine_speed", "rpm", "N_i", "engine", "eqs 17-24")
    governed_speed: float = _input("engine_speed", "rpm", "N_max", "engine",
                                   "section IV.C; the governor")
    # CVT
    cvt_low_ratio: float = _input("ratio", "-", "N_CVT,low", "cvt", "eqs 6, 25")
    cvt_high_ratio: float = _input("ratio", "-", "N_CVT,high", "cvt", "eqs 6, 25")
    engagement_speed: float = _input("engine_speed", "rpm", "N_e", "cvt", "eqs 17-24")
    shift_speed: float = _input("engine_speed", "rpm", "N_s", "cvt", "eq 26")
    idle_clutch_torque: float = _input("torque", "N m", "T_i", "cvt", "eq 21")
    cvt_efficiency_fixed: float = _input(
        "fraction", "-", "eta_CVT", "cvt",
        "default: the paper's 85 % in the fixed-ratio phases (section IV.B, fig. 5)", 0.85)
    cvt_efficiency_shifting: float = _input(
        "fraction", "-", "eta_CVT,s", "cvt",
        "default: the paper's 90 % while shifting (section IV.C)", 0.90)
    # driveline
    gearbox_ratio: float = _input("ratio", "-", "N_gearbox", "driveline",
                                  "eqs 6-8; the ratio being chosen")
    final_drive_ratio: float = _input(
        "ratio", "-", "N_f", "driveline",
        "eq 6; default 1: the paper's car has no final drive (section IV)", 1.0)
    gearbox_efficiency: float = _input("fraction", "-", "eta_g", "driveline", "eqs 6, 8")
    cv_joint_efficiency: float = _input("fraction", "-", "eta_cv", "driveline", "eqs 6, 8")
    primary_inertia: float = _input("inertia", "kg m^2", "I_e", "driveline",
                                    "eq 13; parts at engine speed (primary pulley)")
    transmission_inertia: float = _input("inertia", "kg m^2", "I_t", "driveline",
                                         "eq 13; secondary pulley, gearbox")
    driveshaft_inertia: float = _input(
        "inertia", "kg m^2", "I_d", "driveline",
        "eq 13; default 0: the paper's car has no final drive (section IV)", 0.0)
    wheel_inertia: float = _input("inertia", "kg m^2", "I_w", "driveline",
                                  "eqs 13, 29; wheels and axle shafts")
    inertia_model: str = _choice(
        "driveline",
        "how the rotating parts are charged: 'paper' (default), eq 13's (I_e + I_t) N_tf^2; "
        "'per_shaft', each part at its own speed (dynamics.shaft_inertia)",
        "inertia_model")
    # road and hitch (eq 1): the paper's run is on level ground with no hitch.
    grade: float = _input("angle", "rad", "theta", "road",
                          "eq 1; positive uphill; default 0 (level ground)", 0.0)
    hitch_force_longitudinal: float = _input(
        "force", "N", "R_hx", "road", "eq 1; positive pulling back; default 0 (no hitch)", 0.0)
    hitch_force_vertical: float = _input(
        "force", "N", "R_hz", "road", "eq 1; positive pushing down; default 0 (no hitch)", 0.0)
    hitch_height: float = _input("length", "m", "h_h", "road", "eq 1; default 0", 0.0)
    hitch_to_rear_axle: float = _input("length", "m", "d_h", "road",
                                       "eq 1; behind the rear axle; default 0", 0.0)
    hitch_force_growth: float = _input(
        "force_per_length", "N/m", "k", "road",
        "a sled's pull growing with distance, R_hx + k s (events.sled_pull); default 0", 0.0)

    def __post_init__(self):
        object.__setattr__(
            self, "torque_polynomial", _coefficients(self.torque_polynomial)
        )
        _read_scalars(self)
        for name, allowed in CHOICES.items():
            check_choice(name, getattr(self, name))
        peak_torque = _validate_vehicle(self)
        _warn_implausible(self, peak_torque)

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


#: The shortest run [m]: far below any run worth simulating, and above the
#: distances (1e-20 m, say) where the exact solver's Newton step for the
#: distance divided by a speed that rounds to zero.
MIN_DISTANCE = 1e-9

#: The most steps a stepping run may take (about two minutes of computing):
#: a finer step for a longer ``max_time`` would look like a hang.
MAX_STEPS = 100_000_000


@dataclass(frozen=True, kw_only=True)
class RunSettings:
    """How a run is simulated: its length and the paper's time step. Fields
    take numbers in SI or strings with units (``distance="150 ft"``)."""

    distance: float = _input(
        "length", "m", "", "run",
        "default: 150 ft, the paper's (and SAE Baja's) acceleration distance", BAJA_DISTANCE)
    time_step: float = _input(
        "time", "s", "dt", "run", "eqs 9-10, the stepping solver; default: the paper's "
        "0.001 s (section IV)", 0.001)
    max_time: float = _input(
        "time", "s", "", "run", "a run that has not covered the distance (or reached its "
        "top speed) by then ends there, so that no run can hang; default 600 s", 600.0)

    def __post_init__(self):
        _read_scalars(self)
        _positive(self, "distance")
        _positive(self, "time_step")
        _positive(self, "max_time")
        if self.distance < MIN_DISTANCE:
            raise ParameterError(
                "distance", self.distance,
                f"must be at least {MIN_DISTANCE:g} m (1 nm): a shorter run is lost in "
                "rounding")
        if self.time_step > 1.0:
            raise ParameterError(
                "time_step", self.time_step, "must be at most 1 s (the paper uses 0.001 s)"
            )
        if self.max_time / self.time_step > MAX_STEPS:
            # Blame the one that left its default: a long max_time, else a short step.
            if self.max_time > _default("max_time"):
                raise ParameterError(
                    "max_time", self.max_time,
                    f"must be at most time_step * {MAX_STEPS:.0e} = "
                    f"{self.time_step * MAX_STEPS:.3g} s (a run of at most {MAX_STEPS:.0e} steps)",
                )
            raise ParameterError(
                "time_step", self.time_step,
                f"must be at least max_time / {MAX_STEPS:.0e} = "
                f"{self.max_time / MAX_STEPS:.3g} s (a run of at most {MAX_STEPS:.0e} steps)",
            )
        if self.max_time < 10 * self.time_step:
            raise ParameterError(
                "max_time", self.max_time, "must be at least ten time steps"
            )


def _default(name: str) -> float:
    return _RUN_FIELDS[name].default


# -- field metadata -------------------------------------------------------------

class FieldInfo(NamedTuple):
    """What cvtsim knows of one input (see :func:`field_info`)."""

    name: str  #: the nomenclature name, the vehicle file's key
    kind: str  #: kind of quantity (:data:`cvtsim.units.KINDS`), or ``"coefficients"``
    unit: str  #: the unit its numbers are in, as CSV headers write it (``-``: none)
    symbol: str  #: the paper's symbol ("" if it has none)
    section: str  #: the vehicle file's section
    source: str  #: the equations that use it; where a default comes from
    default: object  #: the default value, or ``None`` if the input is required
    owner: type  #: :class:`Vehicle` or :class:`RunSettings`

    @property
    def required(self) -> bool:
        return self.default is None

    @property
    def location(self) -> str:
        """``section.key`` in a vehicle file."""
        return f"{self.section}.{self.name}"


_VEHICLE_FIELDS = {f.name: f for f in dataclasses.fields(Vehicle)}
_RUN_FIELDS = {f.name: f for f in dataclasses.fields(RunSettings)}


def _info(f, owner) -> FieldInfo:
    m = f.metadata
    default = None if f.default is dataclasses.MISSING else f.default
    return FieldInfo(f.name, m["kind"], m["unit"], m["symbol"], m["section"], m["source"],
                     default, owner)


_SCALAR_KINDS = {
    cls: tuple((f.name, f.metadata["kind"]) for f in dataclasses.fields(cls)
               if f.metadata["kind"] not in (COEFFICIENTS, CHOICE))
    for cls in (Vehicle, RunSettings)
}

#: Every input, by name, in the order of the vehicle file.
FIELDS: dict[str, FieldInfo] = {
    **{name: _info(f, Vehicle) for name, f in _VEHICLE_FIELDS.items()},
    **{name: _info(f, RunSettings) for name, f in _RUN_FIELDS.items()},
}


def field_info(name: str) -> FieldInfo:
    """The unit, kind, symbol, section and source of the input ``name`` (a
    :class:`Vehicle` or :class:`RunSettings` field; an engine speed may be
    named with the ``_rpm`` suffix of :meth:`Vehicle.to_dict`). Raises
    :class:`ParameterError` for an unknown name, suggesting the nearest.

    >>> info = field_info("tyre_radius")
    >>> info.unit, info.symbol, info.location, info.kind
    ('m', 'r', 'tyres.tyre_radius', 'length')
    >>> field_info("idle_speed_rpm").unit
    'rpm'
    """
    if name in FIELDS:
        return FIELDS[name]
    if isinstance(name, str) and name.endswith("_rpm") and name[:-4] in ENGINE_SPEED_FIELDS:
        return FIELDS[name[:-4]]
    raise unknown_input(name)


def unknown_input(name, value=dataclasses.MISSING) -> ParameterError:
    """The error for an input name that is not a field, suggesting the nearest."""
    close = difflib.get_close_matches(str(name), list(FIELDS), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else \
        "; the inputs are the vehicle file's keys, e.g. mass, gearbox_ratio, distance"
    error = ParameterError(str(name), value, f"unknown input{hint}")
    if value is dataclasses.MISSING:
        error.args = (f"{name}: unknown input{hint}",)
    return error


# -- reading values ---------------------------------------------------------------

def check_choice(name: str, value) -> str:
    """A choice input's value, one of :data:`CHOICES` ``[name]``."""
    allowed = CHOICES[name]
    if not isinstance(value, str) or value not in allowed:
        raise ParameterError(name, value, "must be one of " + ", ".join(
            f'"{a}"' for a in allowed))
    return value


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _scalar(name: str, value, kind: str) -> float:
    """A field's value as a float: a number, or a string with a unit."""
    if type(value) is float:  # the common case, first
        return value
    if isinstance(value, str):
        from cvtsim.units import parse_quantity  # noqa: PLC0415 - units imports this module

        return parse_quantity(value, kind, name)
    if not _is_number(value):
        raise ParameterError(name, value, "must be a number, or a string with a unit")
    try:
        return float(value)
    except OverflowError:  # an integer too big for a float
        return math.inf


def _read_scalars(obj) -> None:
    for name, kind in _SCALAR_KINDS[type(obj)]:
        value = getattr(obj, name)
        if type(value) is not float:
            object.__setattr__(obj, name, _scalar(name, value, kind))


def _coefficients(value) -> tuple[float, ...]:
    allowed = ("must be a list of numbers, eq 16's coefficients (N m vs rpm, highest "
               "power first), e.g. [-1.4879e-6, 8.3945e-3, 7.8578]")
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise ParameterError("torque_polynomial", value, allowed)
    value = tuple(value)
    if not all(_is_number(c) for c in value):
        raise ParameterError("torque_polynomial", value, allowed)
    out = []
    for c in value:
        try:
            out.append(float(c))
        except OverflowError:
            out.append(math.inf)
    return tuple(out)


def check_gearbox_ratio(value, vehicle: "Vehicle | None" = None) -> float:
    """A run's gearbox ratio, validated as the vehicle file's would be: a
    positive finite number, or a string such as ``"8.0"``; ``None`` is
    refused (pass the vehicle's own ratio instead). With ``vehicle``, also
    refuses a ratio that makes the vehicle's figures overflow.

    >>> check_gearbox_ratio("8.0")
    8.0
    >>> check_gearbox_ratio(0)
    Traceback (most recent call last):
    ...
    cvtsim.errors.ParameterError: gearbox_ratio = 0: must be greater than zero
    """
    ratio = _scalar("gearbox_ratio", value, "ratio")
    if not math.isfinite(ratio):
        raise ParameterError("gearbox_ratio", value, "must be a finite number")
    if not ratio > 0:
        raise ParameterError("gearbox_ratio", value, "must be greater than zero")
    if vehicle is not None:
        _check_magnitudes(check_vehicle(vehicle), ratio)
    return ratio


def check_gearbox_ratios(values, vehicle: "Vehicle | None" = None) -> np.ndarray:
    """Many gearbox ratios at once (a sweep's), as :func:`check_gearbox_ratio`
    checks one: a 1-D float array, or :class:`ParameterError` naming the
    first bad one. Strings are read one by one.

    >>> check_gearbox_ratios([7, "8.0", 9.5])
    array([7. , 8. , 9.5])
    """
    if isinstance(values, (str, bytes)) or _is_number(values):
        values = [values]
    try:
        array = np.asarray(values)
    except (TypeError, ValueError):  # ragged input
        raise ParameterError("gearbox_ratio", values, "must be numbers") from None
    if array.size == 0:
        raise ParameterError("gearbox_ratio", values, "needs at least one ratio")
    if not isinstance(values, np.ndarray) and array.dtype.kind in "fiu" and any(
            isinstance(x, (bool, np.bool_))
            for x in np.asarray(values, dtype=object).ravel().tolist()):
        array = np.asarray(values, dtype=object)  # numpy would read True as 1.0
    if array.dtype.kind in "fiu":  # numbers: checked at once
        ratios = array.astype(float).ravel()
        bad = ~(np.isfinite(ratios) & (ratios > 0))
        if bad.any():
            check_gearbox_ratio(array.ravel()[np.argmax(bad)].item())  # raises, in words
    else:
        ratios = np.array([check_gearbox_ratio(item) for item in array.ravel().tolist()],
                          dtype=float)
    if vehicle is not None:
        # Every figure checked grows or shrinks with the ratio: the extremes decide.
        for ratio in {float(ratios.min()), float(ratios.max())}:
            _check_magnitudes(check_vehicle(vehicle), ratio)
    return ratios


def check_vehicle(value) -> "Vehicle":
    """``value`` if it is a :class:`Vehicle`, else :class:`ParameterError` naming ``vehicle``."""
    if not isinstance(value, Vehicle):
        raise ParameterError(
            "vehicle", value, "must be a cvtsim Vehicle (vehiclefile.load_vehicle(path).vehicle "
            "or vehiclefile.reference_vehicle())")
    return value


def check_settings(value) -> "RunSettings":
    """``value`` if it is a :class:`RunSettings` (``None``: the defaults), else
    :class:`ParameterError` naming ``settings``."""
    if value is None:
        return RunSettings()
    if not isinstance(value, RunSettings):
        raise ParameterError("settings", value, "must be a cvtsim RunSettings, or None")
    return value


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


#: The least wheel_inertia, as a share of mass tyre_radius^2: ten times
#: below a kart's driven axle (about 0.01 of it; a Baja car's wheels are about
#: 0.05), and where the exact solver still runs a sliding run in well under 1 s.
MIN_WHEEL_INERTIA_SHARE = 1e-3


def _validate_vehicle(v: Vehicle) -> float:
    """Refuse an invalid vehicle; return its peak engine torque [N m]."""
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
    _non_negative(v, "hitch_force_growth")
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

    from cvtsim.physics.cvt import clutch_torque, clutch_torque_coefficients  # noqa: PLC0415

    peak_torque = float(np.max(torque))
    _check_range("torque_polynomial", coefficients, peak_torque,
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
    _check_rear_load(v)
    _check_magnitudes(v, v.gearbox_ratio, peak_torque)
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


#: Every figure the model derives from the inputs (ratios, speeds, forces,
#: masses) must lie within this range, or be zero where zero is allowed:
#: the model multiplies up to three of them (a force times a ratio over a
#: mass), and 1e100 cubed still fits a float (1.8e308), so nothing overflows
#: to inf or NaN in the middle of a run.
MAGNITUDE_RANGE = (1e-100, 1e100)


def _check_range(field, value, quantity, what, zero_ok=False):
    low, high = MAGNITUDE_RANGE
    size = abs(quantity)
    if math.isfinite(quantity) and (low <= size or zero_ok) and size <= high:
        return
    raise ParameterError(
        field, value,
        f"makes {what} {quantity:.3g}, beyond what cvtsim computes with "
        f"({low:.0e} to {high:.0e} in SI): a mistyped value?",
    )


def _most_extreme(v: Vehicle, names, ratio=None) -> tuple[str, float]:
    """Of the inputs ``names``, the one farthest from 1 in orders of magnitude:
    the likely culprit when a figure derived from them is out of range."""
    def value(name):
        return ratio if name == "gearbox_ratio" and ratio is not None else getattr(v, name)

    def orders(name):
        x = abs(value(name))
        return math.inf if not math.isfinite(x) else abs(math.log10(x)) if x > 0 else -1.0

    name = max(names, key=orders)
    return name, value(name)


def _check_magnitudes(v: Vehicle, ratio: float, peak: float | None = None) -> None:
    """Refuse inputs whose derived figures would overflow (``--ratio 1e308``)."""
    from cvtsim.physics.cvt import overall_ratio, road_speed_at  # noqa: PLC0415 - cvt imports engine
    from cvtsim.physics.dynamics import effective_mass, equivalent_inertia, tractive_force  # noqa: PLC0415
    from cvtsim.physics.resistance import aerodynamic_drag  # noqa: PLC0415
    from cvtsim.physics.traction import static_moment  # noqa: PLC0415 - traction imports this module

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
        low, high = MAGNITUDE_RANGE
        # (Where zero is allowed a tiny value is too: it adds nothing to a sum
        # and overflows nothing, so only the upper bound applies.)
        if math.isfinite(quantity) and (low <= abs(quantity) or zero_ok) \
                and abs(quantity) <= high:
            continue
        field, value = _most_extreme(v, names, float(ratio))
        _check_range(field, value, quantity, what, zero_ok)


def _check_rear_load(v: Vehicle) -> None:
    from cvtsim.physics.traction import static_moment  # noqa: PLC0415 - traction imports this module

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


# -- plausibility -----------------------------------------------------------------

#: Above this the tyre "radius" is likely a diameter: a 23 in Baja tyre has a
#: rolling radius of about 0.29 m, and a 30 in ATV tyre 0.38 m [m].
PLAUSIBLE_TYRE_RADIUS = 0.4
#: An idle clutch torque (eq 21) beyond this many times the engine's peak
#: torque cannot come from the engine: at idle the clutch only begins to bite.
PLAUSIBLE_CLUTCH_TORQUE_FACTOR = 3.0


def peak_engine_torque(v: Vehicle) -> float:
    """The largest torque of eq 16 from idle to the governed speed, sampled
    as the validation samples it (513 points) [N m]."""
    speeds = np.linspace(v.idle_speed, v.governed_speed, 513)
    return float(np.max(engine_torque(speeds, v.torque_polynomial)))


def _warn_implausible(v: Vehicle, peak: float) -> None:
    """One :class:`CvtsimWarning` for each valid value that looks wrong
    (``peak``: the engine's peak torque [N m])."""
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
