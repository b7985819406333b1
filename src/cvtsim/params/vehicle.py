"""Vehicle and run parameters: frozen dataclasses, validated when built.

Names follow the project's nomenclature. Everything is SI except engine speeds,
which are in rpm because the paper's equations 16, 20, 24, 25 and 26 are written
in rpm. Defaults exist only where the paper (or a physical convention) fixes a
value; the source of each is given beside it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from cvtsim.constants import BAJA_DISTANCE, GRAVITY
from cvtsim.errors import ParameterError
from cvtsim.params.metadata import (
    CHOICES,
    COEFFICIENTS,
    ENGINE_SPEED_FIELDS,
    PARTS,
    PARTS_CHOICES,
    choice_field,
    input_field,
)
from cvtsim.params.parts import PART_INPUTS, CvtParts
from cvtsim.params.plausibility import warn_implausible
from cvtsim.params.reading import check_choice, read_coefficients, read_scalars
from cvtsim.params.validation import check_positive, validate_vehicle


@dataclass(frozen=True, kw_only=True)
class Vehicle:
    """Every input of the paper's program, in SI (engine speeds in rpm).

    Fields are keyword-only, in the order of the vehicle file; each one's
    unit, symbol, section and source are in its metadata (see
    :func:`~cvtsim.params.fields.field_info`). A field may be given as a
    number in its unit or as a string with a unit (``tyre_radius="11 in"``);
    it is held as a float.
    Only the road and hitch inputs of eq 1, the final drive (absent in the
    paper's car, so ``I_d = 0``, ``N_f = 1``), the air density and the CVT
    efficiencies stated by the paper have defaults.
    """

    # chassis
    mass: float = input_field("mass", "kg", "M", "chassis",
                              "eqs 1, 13-15; vehicle with driver")
    wheelbase: float = input_field("length", "m", "L", "chassis", "eqs 1-5, 28")
    cg_height: float = input_field("length", "m", "h", "chassis", "eqs 1-5, 28")
    cg_to_front_axle: float = input_field("length", "m", "b", "chassis",
                                          "eqs 1-4; horizontal, from the front axle")
    # aerodynamics
    drag_coefficient: float = input_field("fraction", "-", "C_D", "aero", "eq 11")
    frontal_area: float = input_field("area", "m^2", "A", "aero", "eq 11")
    air_density: float = input_field(
        "density", "kg/m^3", "rho", "aero",
        "eq 11; default: air at normal temperature and pressure (20 degC, "
        "101.325 kPa), as the paper says", 1.204)
    aero_center_height: float = input_field("length", "m", "h_a", "aero",
                                            "eq 1; height of the aerodynamic force")
    # tyres
    tyre_radius: float = input_field("length", "m", "r", "tyres",
                                     "eqs 6, 13-15, 25; rolling radius of the driven wheels")
    static_friction: float = input_field("fraction", "-", "mu", "tyres", "eqs 4, 5, 28")
    kinetic_friction: float = input_field("fraction", "-", "mu_k", "tyres",
                                          "eqs 28, 29 while the tyres slide (section IV.D)")
    rolling_resistance_coefficient: float = input_field("fraction", "-", "f_r", "tyres", "eq 12")
    traction_check: str = choice_field(
        "tyres",
        "how slip is judged: 'force' (default), the driven tyres' force (the car's force "
        "balance) against mu times eq 1's rear axle load, every resistance and the grade "
        "counted; 'paper', eq 15 against eq 28 as printed (level ground, no resistance)",
        "traction_check")
    # engine (eq 16)
    torque_polynomial: tuple[float, ...] = input_field(
        COEFFICIENTS, "N m vs rpm", "", "engine",
        "eq 16; coefficients, highest power first (or fitted to [engine.torque_table])")
    idle_speed: float = input_field("engine_speed", "rpm", "N_i", "engine", "eqs 17-24")
    governed_speed: float = input_field("engine_speed", "rpm", "N_max", "engine",
                                        "section IV.C; the governor")
    # CVT
    cvt_low_ratio: float = input_field("ratio", "-", "N_CVT,low", "cvt", "eqs 6, 25")
    cvt_high_ratio: float = input_field("ratio", "-", "N_CVT,high", "cvt", "eqs 6, 25")
    engagement_speed: float = input_field("engine_speed", "rpm", "N_e", "cvt", "eqs 17-24")
    shift_speed: float = input_field("engine_speed", "rpm", "N_s", "cvt", "eq 26")
    idle_clutch_torque: float = input_field("torque", "N m", "T_i", "cvt", "eq 21")
    cvt_efficiency_fixed: float = input_field(
        "fraction", "-", "eta_CVT", "cvt",
        "default: the paper's 85 % in the fixed-ratio phases (section IV.B, fig. 5)", 0.85)
    cvt_efficiency_shifting: float = input_field(
        "fraction", "-", "eta_CVT,s", "cvt",
        "default: the paper's 90 % while shifting (section IV.C)", 0.90)
    cvt_parts: CvtParts | None = dataclasses.field(default=None, metadata={
        "kind": PARTS, "unit": "-", "symbol": "", "section": "cvt.parts",
        "source": "docs/cvt-parts.md; the CVT's parts ([cvt.parts]), used by the run where "
                  "cvt_model is 'parts'; default None"})
    cvt_model: str = choice_field(
        "cvt",
        "the shift: 'paper' (default), eq 26 at shift_speed; 'parts', the engine speed of "
        "the parts' shift curve at each ratio and the ratios of its stops "
        "(docs/cvt-parts.md, eqs R1-R3; needs [cvt.parts])",
        "cvt_model")
    clutch_model: str = choice_field(
        "cvt",
        "the launch: 'paper' (default), eqs 17-24 (the engine speed tied to the road speed, "
        "eq 24's clutch torque); 'parts', the engine free on its own inertia (primary_inertia) "
        "while the primary slips, driven by the parts' clutch torque until the clutch locks "
        "(docs/cvt-parts.md, eqs K1-K5; needs [cvt.parts])",
        "clutch_model")
    # driveline
    gearbox_ratio: float = input_field("ratio", "-", "N_gearbox", "driveline",
                                       "eqs 6-8; the ratio being chosen")
    final_drive_ratio: float = input_field(
        "ratio", "-", "N_f", "driveline",
        "eq 6; default 1: the paper's car has no final drive (section IV)", 1.0)
    gearbox_efficiency: float = input_field("fraction", "-", "eta_g", "driveline", "eqs 6, 8")
    cv_joint_efficiency: float = input_field("fraction", "-", "eta_cv", "driveline", "eqs 6, 8")
    primary_inertia: float = input_field("inertia", "kg m^2", "I_e", "driveline",
                                         "eq 13; parts at engine speed (primary pulley)")
    transmission_inertia: float = input_field("inertia", "kg m^2", "I_t", "driveline",
                                              "eq 13; secondary pulley, gearbox")
    driveshaft_inertia: float = input_field(
        "inertia", "kg m^2", "I_d", "driveline",
        "eq 13; default 0: the paper's car has no final drive (section IV)", 0.0)
    wheel_inertia: float = input_field("inertia", "kg m^2", "I_w", "driveline",
                                       "eqs 13, 29; wheels and axle shafts")
    inertia_model: str = choice_field(
        "driveline",
        "how the rotating parts are charged: 'paper' (default), eq 13's (I_e + I_t) N_tf^2; "
        "'per_shaft', each part at its own speed (dynamics.shaft_inertia)",
        "inertia_model")
    # road and hitch (eq 1): the paper's run is on level ground with no hitch.
    grade: float = input_field("angle", "rad", "theta", "road",
                               "eq 1; positive uphill; default 0 (level ground)", 0.0)
    hitch_force_longitudinal: float = input_field(
        "force", "N", "R_hx", "road", "eq 1; positive pulling back; default 0 (no hitch)", 0.0)
    hitch_force_vertical: float = input_field(
        "force", "N", "R_hz", "road", "eq 1; positive pushing down; default 0 (no hitch)", 0.0)
    hitch_height: float = input_field("length", "m", "h_h", "road", "eq 1; default 0", 0.0)
    hitch_to_rear_axle: float = input_field("length", "m", "d_h", "road",
                                            "eq 1; behind the rear axle; default 0", 0.0)
    hitch_force_growth: float = input_field(
        "force_per_length", "N/m", "k", "road",
        "a sled's pull growing with distance, R_hx + k s (events.sled_pull); default 0", 0.0)

    def __post_init__(self):
        object.__setattr__(
            self, "torque_polynomial", read_coefficients(self.torque_polynomial)
        )
        read_scalars(self)
        for name in CHOICES:
            check_choice(name, getattr(self, name))
        if self.cvt_parts is not None and not isinstance(self.cvt_parts, CvtParts):
            raise ParameterError("cvt_parts", self.cvt_parts, "must be a CvtParts or None")
        for name in PARTS_CHOICES:
            if getattr(self, name) == "parts" and self.cvt_parts is None:
                raise ParameterError(name, "parts", "needs the CVT's parts: give a "
                                     "[cvt.parts] table, or keep \"paper\"")
        peak_torque = validate_vehicle(self)
        warn_implausible(self, peak_torque)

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
        """The same vehicle with some inputs changed (validated again); a
        part's input (``helix_angle=0.49``, any field of the CVT's parts)
        changes it in ``cvt_parts``."""
        parts = {k: changes.pop(k) for k in list(changes) if k in PART_INPUTS}
        if parts:
            base = changes.get("cvt_parts", self.cvt_parts)
            if base is None:
                name = next(iter(parts))
                raise ParameterError(name, parts[name], "the vehicle has no [cvt.parts] table "
                                     "to set it in (docs/cvt-parts.md)")
            changes["cvt_parts"] = base.replace(**parts)
        return dataclasses.replace(self, **changes)

    def input_value(self, name: str):
        """The value of the input ``name``: a field of the vehicle, or of its
        CVT's parts (``helix_angle``, ...)."""
        if name in PART_INPUTS and self.cvt_parts is not None:
            return self.cvt_parts.to_dict()[name]
        return getattr(self, name)

    def to_dict(self) -> dict:
        """Every input by its nomenclature name, SI; engine speeds keyed ``_rpm``
        (the CVT's parts are not among them: ``cvt_parts.to_dict()`` has theirs;
        nor ``cvt_model`` while it is the paper's)."""
        out = {}
        for f in dataclasses.fields(self):
            if f.metadata["kind"] == PARTS:
                continue
            if f.name in PARTS_CHOICES and getattr(self, f.name) == "paper":
                continue
            value = getattr(self, f.name)
            key = f.name + "_rpm" if f.name in ENGINE_SPEED_FIELDS else f.name
            out[key] = list(value) if isinstance(value, tuple) else value
        return out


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

    distance: float = input_field(
        "length", "m", "", "run",
        "default: 150 ft, the paper's (and SAE Baja's) acceleration distance", BAJA_DISTANCE)
    time_step: float = input_field(
        "time", "s", "dt", "run", "eqs 9-10, the stepping solver; default: the paper's "
        "0.001 s (section IV)", 0.001)
    max_time: float = input_field(
        "time", "s", "", "run", "a run that has not covered the distance (or reached its "
        "top speed) by then ends there, so that no run can hang; default 600 s", 600.0)

    def __post_init__(self):
        read_scalars(self)
        check_positive(self, "distance")
        check_positive(self, "time_step")
        check_positive(self, "max_time")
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
    return RunSettings.__dataclass_fields__[name].default
