"""The CVT's parts in a vehicle file: the ``[cvt.parts]`` table read into a
:class:`~cvtsim.params.parts.CvtParts`, and the packaged part catalogues
(``cvtsim/data/parts/*.toml``: flyweights, springs, helices by name) that
the table may name instead of giving a part's values::

    [cvt.parts]
    flyweights = "gx9-67g"          # flyweight_count, flyweight_mass
    primary_spring = "gx9-orange"   # primary_spring_rate, primary_spring_preload
    secondary_spring = "gx9-yellow" # secondary_spring_rate, _preload, torsion_spring_rate
    helix = "gx9-38"                # helix_angle, helix_radius
    flyweight_radius = "50 mm"
    ramp_travel = ["0 mm", "5 mm"]  # with ramp_angle: the ramp's angle at each travel
    ramp_angle = ["13 deg", "19 deg"]   # (or one angle: a straight ramp)
    ...

Every other key is a field of the parts (:mod:`cvtsim.params.parts`), with
a unit as every value of the file may carry. A value the named part gives
may not be given again. Every problem is a
:class:`~cvtsim.errors.VehicleFileError` naming ``cvt.parts.<key>``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import re
from importlib import resources
from typing import NamedTuple

from cvtsim.errors import NOTHING, ParameterError, UnitError, VehicleFileError
from cvtsim.io.tomlfile import decode_text, parse_toml
from cvtsim.params.metadata import PROFILE
from cvtsim.params.parts import PARTS, SECTION, CvtParts
from cvtsim.units import parse_quantity


class Catalogue(NamedTuple):
    """A packaged catalogue of one kind of part: its file and the fields each entry gives."""

    file: str
    fields: tuple[str, ...]


#: The catalogues, by the [cvt.parts] key that names one of their entries.
CATALOGUES: dict[str, Catalogue] = {
    "flyweights": Catalogue("flyweights.toml", ("flyweight_count", "flyweight_mass")),
    "primary_spring": Catalogue("primary_springs.toml",
                                ("primary_spring_rate", "primary_spring_preload")),
    "secondary_spring": Catalogue("secondary_springs.toml",
                                  ("secondary_spring_rate", "secondary_spring_preload",
                                   "torsion_spring_rate")),
    "helix": Catalogue("helices.toml", ("helix_angle", "helix_radius")),
}

#: Each part field's kind (or the table kind), and the part it belongs to.
PART_FIELDS: dict[str, tuple[str, dataclasses.Field]] = {
    f.name: (part, f) for part, cls in PARTS.items() for f in dataclasses.fields(cls)
}


def catalogue_source(key: str) -> str:
    """How messages show a catalogue's file: ``cvtsim/data/parts/<file>``."""
    return f"cvtsim/data/parts/{CATALOGUES[key].file}"


@functools.cache
def catalogue(key: str) -> dict[str, dict]:
    """The entries of the catalogue named by the [cvt.parts] key ``key``, by
    name, each its values as written.

    >>> sorted(catalogue("flyweights"))
    ['gx9-35g', 'gx9-56g', 'gx9-67g']
    """
    source = catalogue_source(key)
    raw = resources.files("cvtsim").joinpath("data", "parts", CATALOGUES[key].file).read_bytes()
    entries = parse_toml(decode_text(raw, source), source)
    for name, entry in entries.items():
        if not isinstance(entry, dict) or set(entry) != set(CATALOGUES[key].fields):
            raise VehicleFileError(source, f"[{name}]", allowed="must give exactly "
                                   + ", ".join(CATALOGUES[key].fields))
    return entries


def read_value(name: str, value, location: str):
    """A part field's value as its dataclass holds it: a float, or a tuple of
    floats for a table (one quantity or a list)."""
    _, f = PART_FIELDS[name]
    kind = f.metadata["kind"]
    if kind != PROFILE:
        return parse_quantity(value, kind, location)
    items = value if isinstance(value, list) else [value]
    if not items:
        raise UnitError(location, value, "must be a quantity or a list of them, not empty")
    return tuple(parse_quantity(item, f.metadata["of"], f"{location}[{i}]")
                 for i, item in enumerate(items))


def parse_parts(table, source: str, location: str = SECTION) -> CvtParts:
    """The :class:`CvtParts` of a vehicle file's ``[cvt.parts]`` ``table``."""
    if not isinstance(table, dict):
        raise VehicleFileError(source, location, table,
                               f"must be a table: write [{location}] and the parts below it")
    values: dict[str, object] = {}
    written: dict[str, tuple[str, object]] = {}  # field -> (where, as written)
    for key, value in table.items():
        where = f"{location}.{key}"
        if key in CATALOGUES:
            entries = catalogue(key)
            if not isinstance(value, str) or value not in entries:
                raise VehicleFileError(source, where, value, "must name one of "
                                       + ", ".join(f'"{n}"' for n in entries)
                                       + f" ({catalogue_source(key)})")
            for name, item in entries[value].items():
                written[name] = (where, value)
                values[name] = read_value(name, item, f"{catalogue_source(key)} [{value}] {name}")
    for key, value in table.items():
        if key in CATALOGUES:
            continue
        where = f"{location}.{key}"
        if key not in PART_FIELDS:
            close = difflib.get_close_matches(key, [*PART_FIELDS, *CATALOGUES], n=1)
            hint = f"did you mean {close[0]}?" if close else \
                "allowed: " + ", ".join([*CATALOGUES, *PART_FIELDS])
            raise VehicleFileError(source, where, value, f"unknown key; {hint}")
        if key in written:
            raise VehicleFileError(source, where, value,
                                   f"given by {written[key][0]} = {written[key][1]!r}; "
                                   "give one or the other")
        try:
            values[key] = read_value(key, value, where)
        except UnitError as error:
            raise VehicleFileError(source, error.field, value, error.allowed) from None
        written[key] = (where, value)
    missing = [name for name in PART_FIELDS if name not in values]
    if missing:
        raise VehicleFileError(source, f"{location}.{missing[0]}", allowed="missing"
                               + (f" (also: {', '.join(missing[1:])})" if missing[1:] else ""))
    try:
        parts = {part: cls(**{f.name: values[f.name] for f in dataclasses.fields(cls)})
                 for part, cls in PARTS.items()}
        return CvtParts(**parts)
    except ParameterError as error:
        where, shown = written.get(error.field, (f"{location}.{error.field}", NOTHING))
        raise VehicleFileError(source, where, shown, error.allowed) from None


#: How ``--set`` and a study may name a part input: the field's own name
#: (``helix_angle``) or its place in the file (``cvt.parts.helix_angle``).
PREFIX = SECTION + "."


def part_key(key) -> str | None:
    """The part field or catalogue key that ``key`` names (with or without
    the ``cvt.parts.`` prefix), or None if it names none.

    >>> part_key("cvt.parts.helix_angle"), part_key("helix"), part_key("mass")
    ('helix_angle', 'helix', None)
    """
    if not isinstance(key, str):
        return None
    name = key[len(PREFIX):] if key.startswith(PREFIX) else key
    return name if name in PART_FIELDS or name in CATALOGUES else None


def parse_part_input(key: str, value):
    """``value`` for the part input ``key`` (:func:`part_key`), read as the
    ``[cvt.parts]`` table reads it: a catalogue's entry name (checked), or
    the field's value. Raises :class:`ParameterError` naming ``key``."""
    name = part_key(key)
    if name in CATALOGUES:
        if not isinstance(value, str) or value not in catalogue(name):
            raise ParameterError(key, value, "must name one of " + ", ".join(
                f'"{n}"' for n in catalogue(name)) + f" ({catalogue_source(name)})")
        return value
    try:
        return read_value(name, value, key)
    except UnitError as error:
        raise ParameterError(key, value, error.allowed) from None


def catalogue_fields(key: str, entry: str) -> dict:
    """The part fields the catalogue ``key``'s ``entry`` gives, read (SI)."""
    return {name: read_value(name, item, f"{catalogue_source(key)} [{entry}] {name}")
            for name, item in catalogue(key)[entry].items()}


def written_out(lines: list[str], names) -> list[str]:
    """A vehicle file's ``lines`` with each ``[cvt.parts]`` line naming a
    catalogue's entry that gives one of the fields ``names`` written out as
    that entry's fields, so that one of them may be rewritten alone."""
    out, section = [], None
    for line in lines:
        head = re.match(r"^\s*\[\s*([A-Za-z0-9_.\- ]+?)\s*\]", line)
        if head:
            section = head.group(1).strip()
        entry = re.match(r"^\s*(\w+)\s*=\s*\"([^\"]*)\"", line) if section == SECTION else None
        if entry and entry.group(1) in CATALOGUES and \
                set(names) & set(CATALOGUES[entry.group(1)].fields):
            key, name = entry.groups()
            for field, value in catalogue(key)[name].items():
                shown = f'"{value}"' if isinstance(value, str) else repr(value)
                out.append(f"{field} = {shown}  # {key} = \"{name}\" ({catalogue_source(key)})")
            continue
        out.append(line)
    return out


def apply_part_inputs(parts: CvtParts | None, inputs: dict) -> CvtParts:
    """``parts`` with the part inputs ``inputs`` (``{key: value}``, keys as
    :func:`part_key` takes them, values as :func:`parse_part_input` gives
    them; a catalogue's entry sets its fields) applied: they replace the
    file's, the catalogues' among them."""
    if parts is None:
        key = next(iter(inputs))
        raise ParameterError(key, inputs[key], "the vehicle has no [cvt.parts] table to set "
                             "it in (docs/cvt-parts.md)")
    fields: dict = {}
    for key, value in inputs.items():
        name = part_key(key)
        if name in CATALOGUES:
            fields.update(catalogue_fields(name, value))
    for key, value in inputs.items():
        name = part_key(key)
        if name not in CATALOGUES:
            fields[name] = value
    return parts.replace(**fields)
