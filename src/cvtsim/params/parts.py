"""The CVT's parts: the primary, the secondary and the belt as frozen
dataclasses, validated when built, each field carrying its kind of
quantity, unit, symbol, vehicle-file section and source as the vehicle's
do (:func:`~cvtsim.params.metadata.input_field`); and :class:`CvtParts`,
the three together, a vehicle's optional ``cvt_parts`` (the vehicle file's
``[cvt.parts]``). The equations that use them are in
:mod:`cvtsim.physics.parts` and docs/cvt-parts.md.

A field takes a number in SI (angles in rad) or a string with a unit
(``flyweight_mass="67 g"``); the ramp's two tables take a list of either
(one angle: a straight ramp).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.params.metadata import PROFILE, input_field
from cvtsim.params.reading import read_scalar, read_scalars
from cvtsim.params.validation import check_non_negative, check_positive
from cvtsim.physics.parts import belt as belt_eqs
from cvtsim.physics.parts import primary as primary_eqs

#: The vehicle file's table of the parts.
SECTION = "cvt.parts"

def profile_field(kind: str, unit: str, symbol: str, source: str):
    """A dataclass field holding a table of quantities of ``kind`` (a tuple of floats)."""
    return dataclasses.field(metadata={
        "kind": PROFILE, "of": kind, "unit": unit, "symbol": symbol, "section": SECTION,
        "source": source,
    })


def read_profile(name: str, value, kind: str) -> tuple[float, ...]:
    """A table field's value as a tuple of floats: one quantity or a list of them.

    >>> read_profile("ramp_travel", ["5 mm", 0.01], "length")
    (0.005, 0.01)
    """
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    if not items:
        raise ParameterError(name, value, "must be a quantity or a list of them, not empty")
    return tuple(read_scalar(name, item, kind) for item in items)


def read_fields(obj) -> None:
    """Read every field of the parts dataclass ``obj``: quantities as floats
    and tables as tuples of floats, each checked finite."""
    read_scalars(obj)
    for f in dataclasses.fields(obj):
        if f.metadata["kind"] == PROFILE:
            table = read_profile(f.name, getattr(obj, f.name), f.metadata["of"])
            if not all(math.isfinite(v) for v in table):
                raise ParameterError(f.name, table, "must be finite numbers")
            object.__setattr__(obj, f.name, table)


def check_angle(obj, name: str, low: float, high: float) -> float:
    """The angle ``name`` of ``obj``, if strictly between ``low`` and ``high`` degrees."""
    value = getattr(obj, name)
    if not (math.isfinite(value) and math.radians(low) < value < math.radians(high)):
        raise ParameterError(name, value, f"must be between {low:g} and {high:g} deg "
                             "(in rad, or a string such as '12.5 deg')")
    return value


@dataclass(frozen=True, kw_only=True)
class PrimaryClutch:
    """The primary (driving) clutch: flyweights on a ramp against a spring."""

    flyweight_count: float = input_field("ratio", "-", "n", SECTION,
                                         "eqs P4, P7; the flyweights (each a point mass)")
    flyweight_mass: float = input_field("mass", "kg", "m", SECTION, "eqs P4, P7; each flyweight")
    flyweight_radius: float = input_field(
        "length", "m", "r_f0", SECTION, "eq P3; the flyweights' radius, the sheave fully open")
    ramp_travel: tuple[float, ...] = profile_field(
        "length", "m", "x", "eqs P1-P2; travels of the ramp's angles, from 0 (fully open)")
    ramp_angle: tuple[float, ...] = profile_field(
        "angle", "rad", "alpha", "eqs P1-P2; the ramp's angle to the axis at each travel "
        "(one angle: a straight ramp)")
    primary_spring_rate: float = input_field("force_per_length", "N/m", "k_p", SECTION, "eq P5")
    primary_spring_preload: float = input_field(
        "force", "N", "F_p0", SECTION, "eq P5; the spring's force with the sheave fully open")
    primary_engagement_travel: float = input_field(
        "length", "m", "x_g", SECTION,
        "eqs P6, P7; the sheave's travel from fully open to clamping the belt at the low stop")
    primary_stroke: float = input_field(
        "length", "m", "", SECTION, "eq P6; the sheave's travel from the low stop to the high")

    def __post_init__(self):
        read_fields(self)
        count = check_positive(self, "flyweight_count")
        if count != int(count):
            raise ParameterError("flyweight_count", count, "must be a whole number")
        for name in ("flyweight_mass", "flyweight_radius", "primary_stroke"):
            check_positive(self, name)
        for name in ("primary_spring_rate", "primary_spring_preload",
                     "primary_engagement_travel"):
            check_non_negative(self, name)
        if len(self.ramp_travel) != len(self.ramp_angle):
            raise ParameterError("ramp_travel", self.ramp_travel,
                                 f"must have one travel for each of the {len(self.ramp_angle)} "
                                 "ramp angles")
        if self.ramp_travel[0] != 0 or np.any(np.diff(self.ramp_travel) <= 0):
            raise ParameterError("ramp_travel", self.ramp_travel,
                                 "must start at 0 (fully open) and increase")
        for angle in self.ramp_angle:
            if not 0 < angle < math.pi / 2:
                raise ParameterError("ramp_angle", self.ramp_angle,
                                     "each must be between 0 and 90 deg")
        if primary_eqs.primary_spring_force(0.0, self.primary_spring_preload, 0.0) <= 0 \
                and self.primary_engagement_travel == 0:
            raise ParameterError("primary_spring_preload", self.primary_spring_preload,
                                 "must be above zero when the sheave clamps the belt fully "
                                 "open (primary_engagement_travel = 0): else it never lets go")


@dataclass(frozen=True, kw_only=True)
class SecondaryClutch:
    """The secondary (driven) clutch: a linear and a torsion spring, and the helix."""

    secondary_spring_rate: float = input_field("force_per_length", "N/m", "k_s", SECTION, "eq S2")
    secondary_spring_preload: float = input_field(
        "force", "N", "F_s0", SECTION, "eq S2; the spring's force at the low stop")
    torsion_spring_rate: float = input_field("torque_per_angle", "N m/rad", "k_t", SECTION,
                                             "eq S5")
    secondary_pretension: float = input_field(
        "angle", "rad", "theta_0", SECTION,
        "eq S5; the torsion spring's wind at the low stop (its holes)")
    helix_angle: float = input_field("angle", "rad", "psi", SECTION,
                                     "eqs S3-S5; from the plane of rotation")
    helix_radius: float = input_field("length", "m", "r_h", SECTION,
                                      "eqs S3-S5; of the helix's contact (its rollers)")

    def __post_init__(self):
        read_fields(self)
        for name in ("secondary_spring_rate", "secondary_spring_preload", "torsion_spring_rate",
                     "secondary_pretension"):
            check_non_negative(self, name)
        check_positive(self, "helix_radius")
        check_angle(self, "helix_angle", 0, 90)


@dataclass(frozen=True, kw_only=True)
class Belt:
    """The belt and the sheaves' groove: its length, the centre distance, the
    primary's pitch radius at the low stop and the friction on the flanks."""

    belt_length: float = input_field("length", "m", "L", SECTION, "eqs B1-B2; pitch length")
    center_distance: float = input_field("length", "m", "C", SECTION, "eqs B1-B3")
    primary_low_radius: float = input_field(
        "length", "m", "r_p,low", SECTION, "eq P6; the primary's pitch radius at the low stop")
    sheave_half_angle: float = input_field(
        "angle", "rad", "phi", SECTION, "eqs P6, S1, B4-B5; each flank's from the radial plane")
    belt_friction: float = input_field("fraction", "-", "mu", SECTION,
                                       "eq B5; the belt on the sheaves' flanks")

    def __post_init__(self):
        read_fields(self)
        for name in ("belt_length", "center_distance", "primary_low_radius", "belt_friction"):
            check_positive(self, name)
        check_angle(self, "sheave_half_angle", 0, 45)


@dataclass(frozen=True, kw_only=True)
class CvtParts:
    """The CVT's three parts; checked together: the belt closes at both stops
    without the pulleys touching."""

    primary: PrimaryClutch
    secondary: SecondaryClutch
    belt: Belt

    def __post_init__(self):
        for name, cls in (("primary", PrimaryClutch), ("secondary", SecondaryClutch),
                          ("belt", Belt)):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(name, getattr(self, name), f"must be a {cls.__name__}")
        b = self.belt
        high = primary_eqs.primary_pitch_radius(self.primary.primary_stroke, b.primary_low_radius,
                                                0.0, b.sheave_half_angle)
        for radius, stop in ((b.primary_low_radius, "low"), (high, "high")):
            shortest = belt_eqs.open_belt_length(radius, 0.0, b.center_distance)
            widest = b.center_distance - radius
            longest = belt_eqs.open_belt_length(radius, widest, b.center_distance) \
                if widest > 0 else -math.inf
            if not shortest < b.belt_length < longest:
                raise ParameterError(
                    "belt_length", b.belt_length,
                    f"must be between {shortest:.6g} and {longest:.6g} m at the {stop} stop "
                    f"(primary pitch radius {radius:.6g} m): else the belt does not close "
                    "or the pulleys touch")

    def replace(self, **changes) -> "CvtParts":
        """The same parts with some fields of any of the three changed (validated again)."""
        out = {}
        for name in ("primary", "secondary", "belt"):
            part = getattr(self, name)
            own = {k: changes.pop(k) for k in list(changes)
                   if k in {f.name for f in dataclasses.fields(part)}}
            out[name] = dataclasses.replace(part, **own) if own else part
        if changes:
            raise ParameterError(next(iter(changes)), changes[next(iter(changes))],
                                 "not a field of the CVT's parts")
        return CvtParts(**out)

    def to_dict(self) -> dict:
        """Every field of the three parts by name, SI (tables as lists)."""
        out = {}
        for part in (self.primary, self.secondary, self.belt):
            for f in dataclasses.fields(part):
                value = getattr(part, f.name)
                out[f.name] = list(value) if isinstance(value, tuple) else value
        return out


#: Each part's dataclass, by the name of its attribute in :class:`CvtParts`.
PARTS = {"primary": PrimaryClutch, "secondary": SecondaryClutch, "belt": Belt}

#: Every field of the three parts, by name: the part inputs that
#: ``Vehicle.replace``, a batch's designs and ``--set`` reach.
PART_INPUTS = tuple(f.name for cls in PARTS.values() for f in dataclasses.fields(cls))
