"""The units of a log's columns: the factor from a column's unit (in its
header, or given by the caller) to its channel's unit, and the units a
logger writes.

A unit must be of the channel's kind (a speed for ``speed``, ...) and made
of units a logger writes (:data:`LOGGER_UNITS`: metres, feet, miles,
seconds, hours, rpm, g, ...): ``parsec/h`` or ``furlongs/fortnight`` are
speeds, but no logger writes them, and a header that says so is wrong.

>>> unit_factor("speed", "km/h", "run.csv", "speed [km/h]")
0.2777777777777778
>>> unit_factor("acceleration", "g", "run.csv", "accel [g]")
9.80665
"""

from __future__ import annotations

from cvtsim import units
from cvtsim.errors import LogError, ParameterError
from cvtsim.units import parse_quantity

#: The kind of quantity each channel is (for :func:`cvtsim.units.parse_quantity`
#: where it knows the kind; speed and acceleration are converted with pint).
CHANNEL_KINDS = {
    "time": "time",
    "distance": "length",
    "wheel_speed_rpm": "engine_speed",
    "engine_speed_rpm": "engine_speed",
}
EXTRA_KINDS = {
    "speed": ("m/s", "a speed, e.g. m/s, km/h or mph"),
    "acceleration": ("m/s**2", "an acceleration, e.g. m/s^2 or g"),
}

#: Spellings loggers use that pint does not read (or reads as something else:
#: "g" is a gram to pint, a standard gravity to a logger).
UNIT_SPELLINGS = {
    "g": "g0", "gs": "g0", "g's": "g0", "kph": "km/h", "kmh": "km/h", "km/h": "km/h",
    "mph": "mph", "rpm": "rpm", "sec": "s", "secs": "s", "msec": "ms",
    "meters": "m", "metres": "m", "feet": "ft", "m/s/s": "m/s**2", "m/s2": "m/s**2",
}

#: The units (pint's names) a column's unit may be made of.
LOGGER_UNITS = frozenset({
    "second", "millisecond", "microsecond", "minute", "hour",
    "meter", "kilometer", "centimeter", "millimeter", "foot", "inch", "yard", "mile",
    "nautical_mile", "knot", "mile_per_hour", "kilometer_per_hour", "foot_per_second",
    "revolutions_per_minute", "revolutions_per_second", "revolution", "radian", "degree",
    "turn", "standard_gravity",
})

#: The usual units of each channel, for the message that refuses another.
USUAL_UNITS = {
    "time": "s, ms, min or h",
    "speed": "m/s, km/h, mph, ft/s or knots",
    "distance": "m, km, ft or mi",
    "wheel_speed_rpm": "rpm or rad/s",
    "engine_speed_rpm": "rpm or rad/s",
    "acceleration": "m/s^2 or g",
}


def unit_factor(channel: str, unit: str | None, source: str, label: str) -> float:
    """The factor from the column's unit to the channel's unit; a
    :class:`~cvtsim.errors.LogError` naming the column for a unit of
    another kind or one no logger writes."""
    if unit is None or unit == "":
        return 1.0
    spelled = UNIT_SPELLINGS.get(unit.lower(), unit)
    if channel == "acceleration" and spelled == "G":
        spelled = "g0"
    field = f"column {label!r} unit"
    kind = CHANNEL_KINDS.get(channel)
    if kind is not None:
        try:
            factor = parse_quantity(f"1 {spelled}", kind, label)
        except ParameterError as error:
            allowed = error.allowed.split("; it must")[0]
            raise LogError(source, field, unit, f"{channel} {allowed}") from None
    else:
        target, description = EXTRA_KINDS[channel]
        try:
            factor = float(units.registry().Quantity(1.0, spelled).to(target).magnitude)
        except Exception:  # noqa: BLE001 - pint raises many kinds on a bad unit
            raise LogError(source, field, unit, f"{channel} must be {description}") from None
    try:
        made_of = {name for name, _ in units.registry().Quantity(1.0, spelled).unit_items()}
    except Exception:  # noqa: BLE001 - a spelling only parse_quantity reads
        made_of = set()
    if not made_of <= LOGGER_UNITS:
        raise LogError(source, field, unit,
                       f"{channel} is in a unit no logger writes; the usual ones are "
                       f"{USUAL_UNITS[channel]} (give the right one with --unit {channel}=UNIT)")
    return factor
