"""Vehicle files: the one place that reads a TOML vehicle description into a
:class:`~cvtsim.params.vehicle.Vehicle`, its :class:`~cvtsim.params.vehicle.RunSettings`
and its name.

The format (the packaged ``data/reference.toml`` is a complete, commented
example)::

    name = "My car"                 # optional

    [chassis]   mass, wheelbase, cg_to_front_axle, cg_height
    [aero]      drag_coefficient, frontal_area, air_density, aero_center_height
    [tyres]     tyre_radius, static_friction, kinetic_friction,
                rolling_resistance_coefficient
    [engine]    idle_speed, governed_speed, and the torque curve: either
                torque_polynomial = [a, b, c]   (N m vs rpm, highest power first)
                or a table fitted by least squares (eq 16):
                [engine.torque_table]
                speed = [2000, 2600, 3200]     (rpm, or strings with units)
                torque = [19.0, 19.6, 18.8]    (N m, or strings with units)
                degree = 2                     (optional; 2 as in the paper)
    [cvt]       cvt_low_ratio, cvt_high_ratio, engagement_speed, shift_speed,
                idle_clutch_torque, cvt_efficiency_fixed, cvt_efficiency_shifting
                [cvt.parts]  optional: the CVT's parts (:mod:`cvtsim.io.partsfile`)
    [driveline] gearbox_ratio, final_drive_ratio, gearbox_efficiency,
                cv_joint_efficiency, primary_inertia, transmission_inertia,
                driveshaft_inertia, wheel_inertia
    [road]      grade, hitch_force_longitudinal, hitch_force_vertical,
                hitch_height, hitch_to_rear_axle
                (grade > 0 uphill; hitch_force_longitudinal > 0 pulls the
                car backwards, hitch_force_vertical > 0 pushes the hitch
                down; the hitch is hitch_height above the ground and
                hitch_to_rear_axle behind the rear axle)
    [run]       distance, time_step, max_time

Keys are the nomenclature's names. A plain number is in the nomenclature's
unit (SI; engine speeds in rpm; angles in rad); a string carries its unit
("23 in", "500 lbf", "14 ft*lbf", "1800 rpm", "85 %", "5 deg", "1 ms").
Inputs with a default in :class:`Vehicle` or :class:`RunSettings` may be left
out; all others are required.

Every problem is a :class:`VehicleFileError` whose message is one line,
``<file>: <section.key> = <value>: <what is allowed>``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import warnings
from pathlib import Path
from typing import NamedTuple

from cvtsim.errors import NOTHING, CvtsimWarning, ParameterError, UnitError, VehicleFileError, show_value
from cvtsim.io import builtins
from cvtsim.io.partsfile import apply_part_inputs, parse_part_input, parse_parts, part_key
from cvtsim.io.tomlfile import decode_text, parse_toml, read_file_bytes
from cvtsim.params.fields import FIELDS, field_info, unknown_input
from cvtsim.params.metadata import CHOICE, COEFFICIENTS
from cvtsim.params.reading import check_choice
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.physics.engine import fit_torque_curve
from cvtsim.units import KINDS, parse_quantity

#: The value of engine.torque_table: a sub-table, fitted into torque_polynomial.
TABLE = "table"


def _schema() -> dict[str, dict[str, str]]:
    schema: dict[str, dict[str, str]] = {}
    for name, info in FIELDS.items():
        schema.setdefault(info.section, {})[name] = info.kind
        if name == "torque_polynomial":
            schema[info.section]["torque_table"] = TABLE
    return schema


#: For each section, its keys and the kind of quantity (see
#: :data:`cvtsim.units.KINDS`) each one holds, in the order of the reference
#: file: derived from the metadata of the :class:`Vehicle` and
#: :class:`RunSettings` fields (see :func:`cvtsim.params.fields.field_info`).
SCHEMA: dict[str, dict[str, str]] = _schema()

#: The table of the CVT's parts, [cvt.parts]: section and key.
PARTS_TABLE = ("cvt", "parts")
#: Keys of [engine.torque_table].
TORQUE_TABLE_KEYS = ("speed", "torque", "degree")
#: The paper fitted a quadratic (eq 16).
DEFAULT_TORQUE_DEGREE = 2
#: Keys allowed outside any section.
TOP_LEVEL_KEYS = ("name",)

#: The section each field is written in.
FIELD_SECTION: dict[str, str] = {
    key: section for section, keys in SCHEMA.items() for key in keys
}

_VEHICLE_FIELDS = {f.name: f for f in dataclasses.fields(Vehicle)}
_RUN_FIELDS = {f.name: f for f in dataclasses.fields(RunSettings)}

#: Where the packaged reference vehicle is shown as coming from in messages.
REFERENCE_SOURCE = "cvtsim/data/reference.toml"


class LoadedVehicle(NamedTuple):
    """What a vehicle file describes."""

    vehicle: Vehicle
    settings: RunSettings
    name: str


# -- reading ------------------------------------------------------------------

def load_vehicle(path=None, *, overrides: dict | None = None) -> LoadedVehicle:
    """Read a vehicle file (TOML); ``None`` reads the packaged reference vehicle,
    and a built-in's name (:mod:`cvtsim.io.builtins`: ``"reference"``,
    ``"baja2025"``) that built-in.

    ``overrides`` maps field names to SI values that replace (or supply)
    the file's, e.g. ``{"gearbox_ratio": 7.5}``; they are validated with
    the rest, and an invalid one raises :class:`ParameterError` (it is not
    the file's fault).

    >>> car, settings, name = load_vehicle()
    >>> round(settings.distance, 2)
    45.72
    """
    if path is None or builtins.is_builtin(path):  # a built-in vehicle's name
        builtin = builtins.DEFAULT if path is None else path
        source, raw = builtins.source(builtin), builtins.read_bytes(builtin)
    else:
        source = str(path)
        raw = read_file_bytes(Path(path), source)
    data = parse_toml(decode_text(raw, source), source)
    default_name = "reference vehicle" if path is None else Path(path).stem
    return parse_vehicle(data, source=source, overrides=overrides, default_name=default_name)


@functools.lru_cache(maxsize=1)
def reference() -> LoadedVehicle:
    """The packaged reference file: the paper's vehicle, its run settings and name."""
    return load_vehicle(None)


def reference_vehicle() -> Vehicle:
    """The paper's vehicle, packaged with cvtsim (``data/reference.toml``).

    >>> reference_vehicle().cvt_low_ratio
    3.9
    """
    return reference().vehicle


def parse_vehicle(data: dict, source: str = "<vehicle data>", *,
                  overrides: dict | None = None,
                  default_name: str = "vehicle") -> LoadedVehicle:
    """Build the vehicle and run settings from parsed TOML ``data`` (a dict
    laid out as the file is). ``source`` names the data in error messages."""
    if not isinstance(data, dict):
        raise VehicleFileError(source, allowed="must be a TOML document (a table of sections)")
    name = default_name
    sections: dict[str, dict] = {}
    for key, value in data.items():
        if key == "name":
            if not isinstance(value, str) or not value.strip():
                raise VehicleFileError(source, "name", value, "must be a non-empty string")
            name = value.strip()
        elif key in SCHEMA:
            if not isinstance(value, dict):
                raise VehicleFileError(
                    source, key, value, f"must be a section: write [{key}] and its keys below it"
                )
            sections[key] = value
        else:
            where = f"[{key}]" if isinstance(value, dict) else key
            shown = NOTHING if isinstance(value, dict) else value
            raise VehicleFileError(source, where, shown, _unknown_top_level(key, value))

    values: dict[str, float | tuple] = {}  # field -> SI value
    written: dict[str, object] = {}  # field -> value as written in the file
    for section, table in sections.items():
        for key, value in table.items():
            location = f"{section}.{key}"
            if (section, key) == PARTS_TABLE:
                values["cvt_parts"] = parse_parts(value, source, location)
                continue
            if key not in SCHEMA[section]:
                raise VehicleFileError(source, location, value, _unknown_key(section, key))
            kind = SCHEMA[section][key]
            if kind == COEFFICIENTS:
                values[key] = _coefficients(value, source, location)
            elif kind == CHOICE:
                try:
                    values[key] = check_choice(key, value)
                except ParameterError as error:
                    raise VehicleFileError(source, location, value, error.allowed) from None
            elif kind == TABLE:
                values[key] = _torque_table(value, source, location)
            else:
                try:
                    values[key] = parse_quantity(value, kind, location)
                except UnitError as error:
                    raise VehicleFileError(source, location, value, error.allowed) from None
            written[key] = value

    _choose_torque_curve(values, source)
    overrides = dict(overrides or {})
    part_inputs = {k: overrides.pop(k) for k in list(overrides) if part_key(k) is not None}
    for field in overrides:
        if field not in _VEHICLE_FIELDS and field not in _RUN_FIELDS:
            raise ValueError(f"overrides: unknown field {field!r}")
    values.update(overrides)
    if part_inputs:  # a part's inputs (cvt.parts.<field>, or a catalogue's entry)
        values["cvt_parts"] = apply_part_inputs(values.get("cvt_parts"), part_inputs)
        overrides.update(part_inputs)
    _check_required(values, source)

    run_values = {k: v for k, v in values.items() if k in _RUN_FIELDS}
    vehicle_values = {k: v for k, v in values.items() if k in _VEHICLE_FIELDS}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", CvtsimWarning)
            settings = RunSettings(**run_values)
            vehicle = Vehicle(**vehicle_values)
    except ParameterError as error:
        if error.field in overrides:
            raise
        raise _relocate(error, written, source) from None
    for w in caught:  # said again, with the file they come from
        if issubclass(w.category, CvtsimWarning):
            warnings.warn(f"{source}: {w.message}", CvtsimWarning, stacklevel=2)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return LoadedVehicle(vehicle, settings, name)


# -- pieces -------------------------------------------------------------------

def _coefficients(value, source, location) -> tuple[float, ...]:
    allowed = ("must be a list of numbers, the torque polynomial's coefficients "
               "(N m vs rpm, highest power first), e.g. [-1.4879e-6, 8.3945e-3, 7.8578]")
    if not isinstance(value, list) or not value:
        raise VehicleFileError(source, location, value, allowed)
    for c in value:
        if isinstance(c, bool) or not isinstance(c, (int, float)):
            raise VehicleFileError(source, location, value, allowed)
    coefficients = []
    for c in value:
        try:
            c = float(c)
        except OverflowError:
            c = math.inf
        if not math.isfinite(c):
            raise VehicleFileError(source, location, value, "coefficients must be finite numbers")
        coefficients.append(c)
    return tuple(coefficients)


def _torque_table(value, source, location) -> tuple[float, ...]:
    """Fit eq 16 to [engine.torque_table]; returns the coefficients."""
    example = "speed = [2000, 2600, 3200], torque = [19.0, 19.6, 18.8], degree = 2"
    if not isinstance(value, dict):
        raise VehicleFileError(
            source, location, value, f"must be a table: [engine.torque_table] with {example}"
        )
    for key, item in value.items():
        if key not in TORQUE_TABLE_KEYS:
            if key in FIELD_SECTION:
                raise VehicleFileError(
                    source, f"{location}.{key}", item,
                    f"{key} belongs in [{FIELD_SECTION[key]}], but it is written below the "
                    f"[engine.torque_table] header, so it landed in that table; move it "
                    f"above [engine.torque_table] (a header takes every key below it)",
                )
            close = difflib.get_close_matches(key, TORQUE_TABLE_KEYS, n=1)
            hint = f"did you mean {close[0]}? " if close else ""
            raise VehicleFileError(
                source, f"{location}.{key}", item,
                f"unknown key; {hint}allowed: {', '.join(TORQUE_TABLE_KEYS)}",
            )
    for key in ("speed", "torque"):
        if key not in value:
            raise VehicleFileError(source, f"{location}.{key}", allowed=f"missing; {example}")
    columns = {}
    for key, kind, what in (
        ("speed", "engine_speed", "engine speeds (rpm, or strings such as '2000 rpm')"),
        ("torque", "torque", "torques (N m, or strings such as '14 ft*lbf')"),
    ):
        items = value[key]
        if not isinstance(items, list) or not items:
            raise VehicleFileError(
                source, f"{location}.{key}", items, f"must be a list of {what}, e.g. {example}"
            )
        column = []
        for i, item in enumerate(items):
            where = f"{location}.{key}[{i}]"
            try:
                column.append(parse_quantity(item, kind, where))
            except UnitError as error:
                raise VehicleFileError(source, where, item, error.allowed) from None
        columns[key] = column
    speeds, torques = columns["speed"], columns["torque"]
    for i, speed in enumerate(speeds):
        if not speed > 0:
            raise VehicleFileError(
                source, f"{location}.speed[{i}]", value["speed"][i], "must be greater than zero"
            )
    if len(speeds) != len(torques):
        raise VehicleFileError(
            source, location, value,
            f"speed and torque must have the same number of points "
            f"(here {len(speeds)} and {len(torques)})",
        )
    degree = value.get("degree", DEFAULT_TORQUE_DEGREE)
    if isinstance(degree, bool) or not isinstance(degree, int) or degree < 1:
        raise VehicleFileError(
            source, f"{location}.degree", degree,
            f"must be a whole number of at least 1 (default {DEFAULT_TORQUE_DEGREE}, as the paper)",
        )
    distinct = len(set(speeds))
    if distinct <= degree:
        raise VehicleFileError(
            source, location, value,
            f"a degree-{degree} fit needs at least {degree + 1} points at distinct speeds "
            f"(here {distinct})",
        )
    return tuple(fit_torque_curve(speeds, torques, degree))


def _choose_torque_curve(values: dict, source: str) -> None:
    table = values.pop("torque_table", None)
    if table is not None and "torque_polynomial" in values:
        raise VehicleFileError(
            source, "engine.torque_table",
            allowed="give either engine.torque_polynomial or [engine.torque_table], not both",
        )
    if table is not None:
        values["torque_polynomial"] = table


def _check_required(values: dict, source: str) -> None:
    missing = [
        key
        for keys in SCHEMA.values()
        for key in keys
        if key in _VEHICLE_FIELDS and key not in values
        and _VEHICLE_FIELDS[key].default is dataclasses.MISSING
        and _VEHICLE_FIELDS[key].default_factory is dataclasses.MISSING
    ]
    if not missing:
        return
    first = missing[0]
    location = f"{FIELD_SECTION[first]}.{first}"
    if first == "torque_polynomial":
        needed = ("give torque_polynomial = [...] (N m vs rpm, highest power first) "
                  "or an [engine.torque_table] with speed and torque lists")
    else:
        needed = f"{KINDS[SCHEMA[FIELD_SECTION[first]][first]].description}"
    others = ""
    if len(missing) > 1:
        shown = ", ".join(f"{FIELD_SECTION[k]}.{k}" for k in missing[1:6])
        more = ", ..." if len(missing) > 6 else ""
        others = f" (also missing: {shown}{more})"
    raise VehicleFileError(source, location, allowed=f"missing; required: {needed}{others}")


def _relocate(error: ParameterError, written: dict, source: str) -> VehicleFileError:
    """A dataclass's ParameterError, placed in the file."""
    field = error.field
    section = FIELD_SECTION.get(field)
    if field == "torque_polynomial" and "torque_table" in written:
        return VehicleFileError(
            source, "engine.torque_table", written["torque_table"],
            f"its fit {show_value(error.value)} {error.allowed}",
        )
    location = f"{section}.{field}" if section else field
    if field in written:
        return VehicleFileError(source, location, written[field], error.allowed)
    return VehicleFileError(
        source, location, error.value, f"{error.allowed} (this is the default value)"
    )


def _unknown_key(section: str, key: str) -> str:
    suggestion = _suggest(key, prefer=section)
    allowed = ", ".join(SCHEMA[section])
    if suggestion:
        return f"unknown key; did you mean {suggestion}?"
    return f"unknown key; allowed in [{section}]: {allowed}"


def _unknown_top_level(key: str, value) -> str:
    if isinstance(value, dict):
        close = difflib.get_close_matches(key, list(SCHEMA), n=1, cutoff=0.6)
        if close:
            return f"unknown section; did you mean [{close[0]}]?"
        if key == "torque_table":
            return "unknown section; did you mean [engine.torque_table]?"
        return f"unknown section; the sections are {', '.join(f'[{s}]' for s in SCHEMA)}"
    suggestion = _suggest(key)
    if suggestion:
        return f"unknown key outside any section; did you mean {suggestion}?"
    return f"unknown key; only {', '.join(TOP_LEVEL_KEYS)} may stand outside a section"


def _suggest(key: str, prefer: str | None = None) -> str | None:
    """The nearest known key, in any section, as ``[section] key``."""
    candidates = list(FIELD_SECTION)
    close = difflib.get_close_matches(key, candidates, n=3, cutoff=0.6)
    if not close:
        return None
    best = close[0]
    # Among equally good matches, one in the section being read wins.
    ratio = difflib.SequenceMatcher(None, key, best).ratio()
    for other in close[1:]:
        if FIELD_SECTION[other] == prefer and \
                difflib.SequenceMatcher(None, key, other).ratio() == ratio:
            best = other
    return f"[{FIELD_SECTION[best]}] {best}"


def field_unit(field: str) -> str:
    """The unit a vehicle or run input is held in, as CSV headers write it
    (``"-"`` for a plain number; engine speeds in rpm). From the field's
    metadata (:func:`cvtsim.params.fields.field_info`).

    >>> field_unit("tyre_radius"), field_unit("idle_speed"), field_unit("mass")
    ('m', 'rpm', 'kg')
    """
    return field_info(field).unit


def field_location(field: str) -> str:
    """``section.key`` of a field in a vehicle file.

    >>> field_location("tyre_radius")
    'tyres.tyre_radius'
    """
    return field_info(field).location


def parse_input(key: str, value):
    """``value`` for the vehicle or run input ``key``, read exactly as the
    vehicle file reads it: a plain number in the field's unit (SI; engine
    speeds in rpm) or a string with a unit; a float (a tuple of floats for
    ``torque_polynomial``); a part's input (``helix_angle`` or
    ``cvt.parts.helix_angle``, or a catalogue's entry, ``helix = "gx9-28"``)
    as the ``[cvt.parts]`` table reads it. Not yet checked against the other
    inputs (that happens when the :class:`Vehicle` is built). Raises
    :class:`ParameterError` naming ``key``.

    >>> parse_input("tyre_radius", "11.5 in"), parse_input("shift_speed", 3600)
    (0.2921, 3600.0)
    """
    if part_key(key) is not None:  # a part's input (docs/cvt-parts.md)
        return parse_part_input(key, value)
    try:
        info = field_info(key)
    except ParameterError:
        raise unknown_input(key, value) from None
    if info.kind == COEFFICIENTS:
        try:
            return _coefficients(value, "", key)
        except VehicleFileError as error:
            raise ParameterError(key, value, error.allowed) from None
    if info.kind == CHOICE:
        return check_choice(key, value)
    return parse_quantity(value, info.kind, key)
