"""Quantities with units: one pint registry for the package, and the parser
that turns a vehicle-file value (or a command-line option) into a float in
the SI unit of its field.

A plain number means the nomenclature's unit: SI, engine speeds in rpm,
angles in rad. A string carries its unit, e.g. ``"23 in"``, ``"550 lbf"``,
``"14 ft*lbf"``, ``"1800 rpm"``, ``"85 %"``, ``"5 deg"``, ``"1 ms"``. Units are
converted once, on load; everything inside cvtsim is SI.

>>> round(parse_quantity("11.5 in", "length"), 6)
0.2921
>>> round(parse_quantity("500 lbf", "mass"), 3)
226.796
>>> parse_quantity("85 %", "fraction")
0.85
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

from .vehicle import ParameterError


@functools.cache
def registry():
    """The package's one pint unit registry, built on first use (building it
    takes about a fifth of a second, so values in the units of
    :data:`SIMPLE_UNITS` and plain numbers never need it)."""
    import pint  # noqa: PLC0415 - heavy: only when a value carries a unit pint must read

    return pint.UnitRegistry()


def __getattr__(name):
    # ``units.ureg`` and ``units.Quantity``, built on first access.
    if name == "ureg":
        return registry()
    if name == "Quantity":
        return registry().Quantity
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: Standard gravity [m/s^2] (CGPM 1901), used to read a weight ("500 lbf") as a mass.
STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class Kind:
    """A kind of quantity: the unit its numbers are kept in, and how to
    describe it in an error message."""

    name: str
    unit: str  #: the unit a plain number means, and the unit of the result
    symbol: str  #: the unit as shown in listings ("" for a plain number)
    description: str  #: "a length, e.g. ..." for error messages
    #: exponent of radian in the root units the quantity must have: pint
    #: counts angles as dimensionless, so "5 deg" and "5 %" would both be
    #: accepted for either an angle or a fraction without this check.
    radian_power: int = 0


KINDS: dict[str, Kind] = {
    k.name: k
    for k in (
        Kind("mass", "kg", "kg", "a mass, e.g. '226.8 kg' or '500 lb' (or a weight, '500 lbf')"),
        Kind("length", "m", "m", "a length, e.g. '1.5 m', '23 in' or '150 ft'"),
        Kind("area", "m**2", "m^2", "an area, e.g. '0.78 m^2' or '8.4 ft^2'"),
        Kind("density", "kg/m**3", "kg/m^3", "a density, e.g. '1.204 kg/m^3'"),
        Kind("inertia", "kg*m**2", "kg m^2", "a moment of inertia, e.g. '0.985 kg*m^2' or '23.4 lb*ft^2'"),
        Kind("torque", "N*m", "N m", "a torque, e.g. '11.31 N*m' or '14 ft*lbf'"),
        Kind("force", "N", "N", "a force, e.g. '100 N' or '22.5 lbf'"),
        Kind("time", "s", "s", "a time, e.g. '1 ms' or 0.001 (s)"),
        Kind("engine_speed", "rpm", "rpm",
             "an engine speed, e.g. '1800 rpm' or '188.5 rad/s' (not Hz, which is "
             "ambiguous: say 'rps' for revolutions per second)", radian_power=1),
        Kind("angle", "rad", "rad", "an angle, e.g. '5 deg' or 0.0873 (rad)", radian_power=1),
        Kind("fraction", "dimensionless", "", "a plain number or a percentage, e.g. 0.85 or '85 %'"),
        Kind("ratio", "dimensionless", "", "a plain number, e.g. 3.9"),
    )
}

# A string value must start with its number: "23 in", not "in" (pint would
# read that as 1 inch) nor an expression of units alone.
_LEADING_NUMBER = re.compile(
    r"^\s*[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf|infinity)(?![A-Za-z_])",
    re.IGNORECASE,
)


class UnitError(ParameterError):
    """A value that is not a number of the kind its field needs.

    ``field`` names the field (or option), ``value`` is the value as given,
    ``allowed`` says what is expected.
    """

    def __init__(self, field: str, value, allowed: str):
        super().__init__(field, value, allowed)
        # Show strings quoted, as they are written in a file.
        shown = repr(value) if isinstance(value, str) else value
        self.args = (f"{field} = {shown}: {allowed}",)


def kind(name: str) -> Kind:
    """The :class:`Kind` called ``name`` (one of :data:`KINDS`)."""
    try:
        return KINDS[name]
    except KeyError:
        raise ValueError(f"unknown kind of quantity {name!r}; known: {', '.join(KINDS)}") from None


def parse_quantity(value, kind_name: str, field: str = "value") -> float:
    """``value`` as a float in the unit of ``kind_name`` (see :data:`KINDS`).

    ``value`` is a number (meaning the kind's own unit) or a string with a
    number and a unit. A ``mass`` given as a force is a weight and is divided
    by standard gravity. Raises :class:`UnitError` naming ``field`` when the
    value is not a number, has the wrong dimension, or is NaN or infinite.

    >>> parse_quantity("1 ms", "time")
    0.001
    >>> parse_quantity(1800, "engine_speed")
    1800.0
    >>> round(parse_quantity("5 deg", "angle"), 6)
    0.087266
    """
    k = kind(kind_name)
    expected = f"must be {k.description}"
    if isinstance(value, bool):
        raise UnitError(field, value, expected)
    if isinstance(value, (int, float)):
        try:
            number = float(value)
        except OverflowError:  # an integer too big for a float
            number = math.inf
    elif isinstance(value, str):
        number = _parse_string(value, k, field, expected)
    else:
        raise UnitError(field, value, expected)
    if not math.isfinite(number):
        raise UnitError(field, value, f"must be a finite number ({k.description})")
    return number


#: Units read without pint, by kind, each with its factor to the kind's unit
#: exactly as pint computes it (``registry().Quantity(1, unit).to(kind.unit)
#: .magnitude``: so 0.30479999999999996 for the foot, not 0.3048; a test holds
#: every entry to pint's). pint converts by multiplying the number by that
#: factor, and the result is rounded the same way below, so a value in one of
#: these units reads exactly as pint would read it (also tested); any other
#: unit goes to pint.
SIMPLE_UNITS: dict[str, dict[str, float]] = {
    "mass": {"kg": 1.0, "g": 0.001, "lb": 0.4535923700000001},
    "length": {"m": 1.0, "mm": 0.001, "cm": 0.01, "km": 1000.0, "in": 0.0254, "ft": 0.30479999999999996},
    "area": {"m^2": 1.0, "m**2": 1.0},
    "density": {"kg/m^3": 1.0, "kg/m**3": 1.0},
    "inertia": {"kg*m^2": 1.0, "kg*m**2": 1.0},
    "torque": {"N*m": 1.0, "N m": 1.0},
    "force": {"N": 1.0, "kN": 1000.0},
    "time": {"s": 1.0, "ms": 0.001},
    "engine_speed": {"rpm": 1.0},
    "angle": {"rad": 1.0, "deg": 0.017453292519943295},
    "fraction": {"%": 0.01},
}

# A number alone, or a number and one of SIMPLE_UNITS (the whole string).
_SIMPLE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?:(\S.*?)\s*)?$")


def _parse_simple(text: str, k: Kind) -> float | None:
    """``text`` in SI without pint, or None when pint must read it."""
    match = _SIMPLE.match(text)
    if match is None:
        return None
    number, unit = match.groups()
    if unit is None:
        return float(number)  # a bare number in a string, "0.9": the kind's unit
    factor = SIMPLE_UNITS.get(k.name, {}).get(unit)
    if factor is None:
        return None
    return float(f"{float(number) * factor:.15g}")


def _parse_string(text: str, k: Kind, field: str, expected: str) -> float:
    if not _LEADING_NUMBER.match(text):
        raise UnitError(field, text, f"{expected}; it must start with a number")
    simple = _parse_simple(text, k)
    if simple is not None:
        return simple
    ureg = registry()
    import pint  # noqa: PLC0415 - loaded by registry() already

    try:
        quantity = ureg.Quantity(text)
    except Exception as error:  # noqa: BLE001 - pint raises many kinds on bad text
        reason = " ".join(str(error).split()).split(". ")[0].rstrip(".")
        reason = reason or type(error).__name__
        raise UnitError(field, text, f"{expected} ({reason})") from None
    if not isinstance(quantity, pint.Quantity):  # pragma: no cover - pint returns numbers as Quantity
        quantity = ureg.Quantity(quantity)
    if not isinstance(quantity.magnitude, (int, float)):
        raise UnitError(field, text, expected)

    if not dict(quantity.unit_items()):
        return float(quantity.magnitude)  # a bare number in a string, "0.9": the kind's unit
    if k.name == "mass" and quantity.check("[force]"):
        quantity = quantity / ureg.Quantity(STANDARD_GRAVITY, "m/s**2")
    if quantity.dimensionality != ureg.Unit(k.unit).dimensionality:
        raise UnitError(field, text, expected)
    _, root = ureg.get_root_units(quantity.units)
    if dict(ureg.Quantity(1, root).unit_items()).get("radian", 0) != k.radian_power:
        raise UnitError(field, text, expected)
    # Conversion factors in binary floating point leave noise in the 16th
    # digit ("150 ft" -> 45.71999999999999 m); 15 significant digits are far
    # below any measurement, and print as the user would expect.
    return float(f"{quantity.to(k.unit).magnitude:.15g}")


def format_quantity(value: float, kind_name: str) -> str:
    """A value of a kind as text with its unit.

    >>> format_quantity(0.2921, "length")
    '0.2921 m'
    """
    symbol = kind(kind_name).symbol
    return f"{value:.6g} {symbol}" if symbol else f"{value:.6g}"
