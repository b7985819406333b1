"""Quantities with units: the one parser that turns a vehicle-file value (or
a command-line option, or a string given to the API) into a float in the SI
unit of its field, and the package's one pint registry, built on first need.

A plain number means the nomenclature's unit: SI, engine speeds in rpm,
angles in rad. A string is one number and at most one unit, e.g. ``"23 in"``,
``"550 lbf"``, ``"14 ft*lbf"``, ``"1800 rpm"``, ``"85 %"``, ``"5deg"``,
``"1ms"``; anything else (``"226.8.1 kg"``, ``"2 4"``) is refused. The common
units are converted with their exact factors (:data:`COMMON_UNITS`), the rest
by pint. Units are converted once, on load; everything inside cvtsim is SI.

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

from cvtsim.constants import (
    FOOT,
    INCH,
    POUND,
    RAD_PER_REV,
    RAD_S_PER_RPM,
    STANDARD_GRAVITY,
)
from cvtsim.errors import UnitError


@functools.lru_cache(maxsize=1)
def registry():
    """The package's one pint unit registry, built on first use (building it
    takes a good fraction of a second, and a plain number needs none)."""
    import pint  # noqa: PLC0415 - only a value with a unit needs it

    return pint.UnitRegistry()


def __getattr__(name):
    # ``units.ureg`` and ``units.Quantity``, kept for callers, built lazily.
    if name == "ureg":
        return registry()
    if name == "Quantity":
        return registry().Quantity
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
        Kind("force_per_length", "N/m", "N/m",
             "a force per distance, e.g. '50 N/m' or '3 lbf/ft'"),
        Kind("torque_per_angle", "N*m/rad", "N m/rad",
             "a torque per angle, e.g. '3 N*m/rad' or '0.4644 lbf*in/deg'", radian_power=-1),
        Kind("time", "s", "s", "a time, e.g. '1 ms' or 0.001 (s)"),
        Kind("engine_speed", "rpm", "rpm",
             "an engine speed, e.g. '1800 rpm' or '188.5 rad/s' (not Hz, which is "
             "ambiguous: say 'rps' for revolutions per second)", radian_power=1),
        Kind("angle", "rad", "rad", "an angle, e.g. '5 deg' or 0.0873 (rad)", radian_power=1),
        Kind("fraction", "dimensionless", "", "a plain number or a percentage, e.g. 0.85 or '85 %'"),
        Kind("ratio", "dimensionless", "", "a plain number, e.g. 3.9"),
    )
}

# A string value is exactly one number and, optionally, one unit: "23 in",
# "1ms", "85 %". The number is read by Python, never by pint, which would
# multiply what stands side by side ("2 4" = 8) and read "226.8.1" as
# 226.8 * 0.1. The unit may hold digits only as exponents ("m^2", "m**2").
_NUMBER = re.compile(
    r"\s*(?P<number>[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf(?:inity)?))",
    re.IGNORECASE,
)
_UNIT = re.compile(
    r"""(?:
        [^\W\d]+                          # a unit name: letters (any script) and _
        | [%°]                            # percent, degree
        | \s*(?:\^|\*\*)\s*[-+]?\d+(?:\.\d+)?  # an exponent
        | \s*[*/·]\s*                     # times, per
        | [()]                            # grouping
        | \s+                             # a product, "N m"
    )+""",
    re.VERBOSE,
)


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


def split_quantity(text: str) -> tuple[str, str] | None:
    """``(number, unit)`` of a string that is one number and one (possibly
    empty) unit, else None.

    >>> split_quantity("1ms"), split_quantity(" 2.5e3 kg*m^2 "), split_quantity("0.9")
    (('1', 'ms'), ('2.5e3', 'kg*m^2'), ('0.9', ''))
    >>> split_quantity("226.8.1 kg"), split_quantity("2 4"), split_quantity("8.03.1")
    (None, None, None)
    """
    match = _NUMBER.match(text)
    if not match:
        return None
    number = match.group("number")
    rest = text[match.end():].strip()
    if rest and not (_UNIT.fullmatch(rest) and re.match(r"[^\W\d]|[%°(]", rest)):
        return None
    if number[-1:].isalpha() and rest[:1].isalpha() and not text[match.end():][:1].isspace():
        return None  # "infm": no number, or a unit glued to a word
    return number, rest


def _parse_string(text: str, k: Kind, field: str, expected: str) -> float:
    parts = split_quantity(text)
    if parts is None:
        raise UnitError(field, text, f"{expected}: one number, then at most one unit")
    number_text, unit_text = parts
    number = float(number_text)
    if not math.isfinite(number):
        raise UnitError(field, text, f"must be a finite number ({k.description})")
    if not unit_text:
        return number  # a bare number in a string, "0.9": the kind's unit
    fast = convert_common(number, unit_text, k)
    if fast is not None:
        return fast
    ureg = registry()
    try:
        unit = ureg.parse_units(unit_text)
        quantity = ureg.Quantity(number, unit)
    except Exception as error:  # noqa: BLE001 - pint raises many kinds on bad text
        reason = " ".join(str(error).split()).split(". ")[0].rstrip(".")
        reason = reason or type(error).__name__
        raise UnitError(field, text, f"{expected} ({reason})") from None
    if k.name == "mass" and quantity.check("[force]"):
        quantity = quantity / ureg.Quantity(STANDARD_GRAVITY, "m/s**2")
    if quantity.dimensionality != ureg.Unit(k.unit).dimensionality:
        raise UnitError(field, text, expected)
    _, root = ureg.get_root_units(quantity.units)
    if dict(ureg.Quantity(1, root).unit_items()).get("radian", 0) != k.radian_power:
        raise UnitError(field, text, expected)
    try:
        converted = float(quantity.to(k.unit).magnitude)
    except Exception as error:  # noqa: BLE001 - an offset unit, "20 degC"
        raise UnitError(field, text, f"{expected} ({type(error).__name__})") from None
    if not math.isfinite(converted):
        raise UnitError(field, text, f"must be a finite number ({k.description}); "
                        "this one overflows in SI")
    # Conversion factors in binary floating point leave noise in the 16th
    # digit ("150 ft" -> 45.71999999999999 m); 15 significant digits are far
    # below any measurement, and print as the user would expect.
    return float(f"{converted:.15g}")


# -- common units without pint ------------------------------------------------------
#
# Importing pint and building its registry takes about half a second, more
# than a whole run. The units vehicle files use most are converted here with
# their exact SI factors (as pint defines them); anything else, and every
# error, goes through pint. The results agree with pint's to the 15
# significant digits both keep (tested unit by unit).

# Dimension exponents over (metre, kilogram, second, radian): pint counts the
# radian as dimensionless, and cvtsim keeps it apart (see Kind.radian_power).
_L, _M, _T, _A = (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)
_NONE = (0, 0, 0, 0)
_FORCE = (1, 1, -2, 0)
_DEGREE = math.pi / 180.0  # rad
#: Each common unit: its factor to SI and its dimension exponents.
COMMON_UNITS: dict[str, tuple[float, tuple[int, int, int, int]]] = {
    "m": (1.0, _L), "mm": (1e-3, _L), "cm": (1e-2, _L), "km": (1e3, _L),
    "in": (INCH, _L), "ft": (FOOT, _L),
    "kg": (1.0, _M), "g": (1e-3, _M), "lb": (POUND, _M),
    "N": (1.0, _FORCE), "kN": (1e3, _FORCE), "lbf": (POUND * STANDARD_GRAVITY, _FORCE),
    "s": (1.0, _T), "ms": (1e-3, _T), "min": (60.0, _T),
    "rad": (1.0, _A), "deg": (_DEGREE, _A), "°": (_DEGREE, _A),
    "rpm": (RAD_S_PER_RPM, (0, 0, -1, 1)), "rps": (RAD_PER_REV, (0, 0, -1, 1)),
    "%": (0.01, _NONE), "percent": (0.01, _NONE),
}
#: Each kind's unit: its factor to SI and its dimension exponents.
_KIND_SI = {
    "mass": (1.0, _M), "length": (1.0, _L), "area": (1.0, (2, 0, 0, 0)),
    "density": (1.0, (-3, 1, 0, 0)), "inertia": (1.0, (2, 1, 0, 0)),
    "torque": (1.0, (2, 1, -2, 0)), "force": (1.0, _FORCE), "time": (1.0, _T),
    "force_per_length": (1.0, (0, 1, -2, 0)), "torque_per_angle": (1.0, (2, 1, -2, -1)),
    "engine_speed": COMMON_UNITS["rpm"], "angle": (1.0, _A),
    "fraction": (1.0, _NONE), "ratio": (1.0, _NONE),
}
# unit [^ or ** exponent], then more joined by * or a space, then at most one
# "/ unit [exponent]".
_FACTOR = r"([^\W\d]+|[%°])\s*(?:(?:\^|\*\*)\s*([-+]?\d+))?"
_COMMON = re.compile(
    rf"{_FACTOR}((?:\s*\*\s*{_FACTOR}|\s+{_FACTOR})*)(?:\s*/\s*{_FACTOR})?")
#: One factor of a unit: its name and its exponent, if any.
FACTOR_PATTERN = re.compile(_FACTOR)


def convert_common(number: float, unit_text: str, k: Kind) -> float | None:
    """``number`` in ``unit_text`` in the unit of ``k``, when every unit in
    it is common and its dimension is the kind's; else None (pint decides)."""
    match = _COMMON.fullmatch(unit_text)
    if not match:
        return None
    numerator, _, denominator = unit_text.partition("/")
    parts = [(m, 1) for m in FACTOR_PATTERN.finditer(numerator)]
    parts += [(m, -1) for m in FACTOR_PATTERN.finditer(denominator)]
    factor, dims = 1.0, [0, 0, 0, 0]
    for m, sign in parts:
        if m.group(1) not in COMMON_UNITS:
            return None
        unit_factor, unit_dims = COMMON_UNITS[m.group(1)]
        power = sign * int(m.group(2) or 1)
        factor *= unit_factor ** power
        dims = [d + power * e for d, e in zip(dims, unit_dims)]
    target_factor, target_dims = _KIND_SI[k.name]
    if k.name == "mass" and tuple(dims) == _FORCE:  # a weight: divided by standard gravity
        factor, dims = factor / STANDARD_GRAVITY, list(_M)
    if tuple(dims) != target_dims:
        return None  # pint words the error
    converted = number * factor / target_factor
    if not math.isfinite(converted):
        return None
    return float(f"{converted:.15g}")


def format_quantity(value: float, kind_name: str) -> str:
    """A value of a kind as text with its unit.

    >>> format_quantity(0.2921, "length")
    '0.2921 m'
    """
    symbol = kind(kind_name).symbol
    return f"{value:.6g} {symbol}" if symbol else f"{value:.6g}"
