"""A study's part inputs (docs/tuning.md, "Tuning the CVT's parts"): a
part catalogue's entries as a design input (``helix = ["gx9-28", "gx9-38"]``,
each design's value the index of its entry in the catalogue), a design's
entries turned into the part fields they give, and a choice input given one
reading for every design of the study (``cvt_model = "parts"``).
"""

from __future__ import annotations

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.io.partsfile import CATALOGUES, catalogue, catalogue_fields, catalogue_source
from cvtsim.params.fields import field_info
from cvtsim.params.metadata import CHOICE
from cvtsim.params.parts import PART_INPUTS

#: The design value of a catalogue input whose parts are the vehicle file's
#: own (the vehicle's parts match no entry of the catalogue).
OWN_PARTS = -1.0


def catalogue_names(key: str) -> tuple[str, ...]:
    """The entries of the catalogue ``key`` (a ``[cvt.parts]`` key: ``helix``,
    ``flyweights``, ...), in the file's order: a design's value indexes them.

    >>> catalogue_names("flyweights")
    ('gx9-35g', 'gx9-56g', 'gx9-67g')
    """
    return tuple(catalogue(key))


def catalogue_values(key: str, items, location: str, fail, vehicle) -> tuple[float, ...]:
    """The design values (indices in :func:`catalogue_names`) of the
    entries ``items`` a study lists for the catalogue input ``key``, each
    checked on ``vehicle``; ``fail(location, value, allowed)`` makes the error."""
    names = catalogue_names(key)
    if not isinstance(items, list) or not items:
        raise fail(location, items, f"must be a non-empty list of the catalogue's entries, "
                   f"e.g. [\"{names[0]}\", \"{names[-1]}\"]")
    for i, item in enumerate(items):
        if item not in names:
            raise fail(f"{location}[{i}]", item, "must name one of " + ", ".join(
                f'"{n}"' for n in names) + f" ({catalogue_source(key)})")
    if len(set(items)) != len(items):
        raise fail(location, items, "lists an entry twice")
    values = tuple(float(names.index(item)) for item in items)
    for k, value in enumerate(values):
        try:
            vehicle.replace(**entry_fields(key, value, vehicle))
        except ParameterError as error:
            raise fail(f"{location}[{k}]", items[k], f"{error.field}: {error.allowed}") from None
    return values


def check_part_inputs(table: dict, vehicle, fail) -> None:
    """Refuse a study's ``[inputs]`` that gives a catalogue's entries and
    also a field they set (``helix`` and ``helix_angle``), or varies the
    parts of a vehicle whose run does not read them."""
    varied = [k for k in table if k in CATALOGUES or k in PART_INPUTS]
    if varied and not uses_parts(vehicle):
        raise fail(f"inputs.{varied[0]}", shown_spec(table[varied[0]]),
                   "changes nothing while the vehicle's cvt_model is \"paper\": give "
                   "cvt_model = \"parts\" in [inputs] (or in the vehicle file's [cvt])")
    for key in (k for k in table if k in CATALOGUES):
        both = [name for name in CATALOGUES[key].fields if name in table]
        if both:
            raise fail(f"inputs.{both[0]}", shown_spec(table[both[0]]),
                       f"is given by inputs.{key} (its entries); give one or the other")


def entry_fields(key: str, value: float, vehicle) -> dict:
    """The part fields (SI) of the catalogue input ``key``'s design value
    ``value``: its entry's, or the vehicle's own at :data:`OWN_PARTS`."""
    if value < 0:
        return {name: vehicle.input_value(name) for name in CATALOGUES[key].fields}
    return catalogue_fields(key, catalogue_names(key)[int(value)])


def entry_label(key: str, value: float) -> str:
    """How a catalogue input's design value is shown: its entry's name."""
    return "(the vehicle's)" if value < 0 else catalogue_names(key)[int(value)]


def current_value(key: str, vehicle) -> float:
    """The vehicle's own value of the design input ``key``; for a catalogue
    input, the entry whose every field its parts hold, else :data:`OWN_PARTS`."""
    if key not in CATALOGUES:
        return float(vehicle.input_value(key))
    own = entry_fields(key, OWN_PARTS, vehicle)
    for k, name in enumerate(catalogue_names(key)):
        if catalogue_fields(key, name) == own:
            return float(k)
    return OWN_PARTS


def vehicle_columns(vehicle, columns: dict) -> dict:
    """A study's design ``columns`` ({name: array}) as the vehicle's inputs:
    the column of each catalogue input replaced by one column for each
    field its entries give."""
    out = dict(columns)
    for key in [k for k in columns if k in CATALOGUES]:
        index = np.asarray(out.pop(key), dtype=float)
        table = {k: entry_fields(key, k, vehicle) for k in np.unique(index)}
        for name in CATALOGUES[key].fields:
            out[name] = np.array([table[k][name] for k in index], dtype=float)
    return out


def vehicle_design(vehicle, design: dict) -> dict:
    """One design's inputs ({name: value}) as the vehicle's, as
    :func:`vehicle_columns` gives them (a catalogue input's value its
    index or its entry's name)."""
    out = dict(design)
    for key in [k for k in design if k in CATALOGUES]:
        value = out.pop(key)
        if isinstance(value, str):
            value = float(catalogue_names(key).index(value))
        out.update(entry_fields(key, float(value), vehicle))
    return out


def shown_spec(spec):
    """A study's value as its error shows it (a table as ``{...}``)."""
    return "{...}" if isinstance(spec, dict) else spec


def uses_parts(vehicle) -> bool:
    """Whether ``vehicle``'s run reads its CVT's parts."""
    return vehicle.cvt_model == "parts"


def input_unit(name: str) -> str:
    """The unit of the design input ``name`` (``-`` for a catalogue's entries).

    >>> input_unit("helix"), input_unit("helix_angle"), input_unit("shift_speed")
    ('-', 'rad', 'rpm')
    """
    return "-" if name in CATALOGUES else field_info(name).unit


def shown_value(name: str, value):
    """A design input's value as shown: a catalogue's entry by its name."""
    return entry_label(name, value) if name in CATALOGUES else value


def shown_column(name: str, values):
    """A design input's column as shown: a catalogue's, its entries' names."""
    if name not in CATALOGUES:
        return values
    return np.array([entry_label(name, v) for v in values], dtype=object)


def design_vehicle(vehicle, design: dict, **road):
    """``vehicle`` with a design's inputs (a catalogue's entry by its index
    or its name, :func:`vehicle_design`) and ``road`` set."""
    return vehicle.replace(**vehicle_design(vehicle, design), **road)


def choice_readings(table: dict, vehicle, fail):
    """The choice inputs of a study's ``[inputs]`` ``table`` given one
    reading each (a string: ``cvt_model = "parts"``): the study's vehicle
    with them set, and the table's other inputs."""
    rest, readings = {}, {}
    for key, spec in table.items():
        try:
            kind = field_info(key).kind
        except ParameterError:
            kind = None
        if kind != CHOICE or not isinstance(spec, str):  # (a list: no design input)
            rest[key] = spec
            continue
        readings[key] = spec
    if readings:
        try:
            vehicle = vehicle.replace(**readings)
        except ParameterError as error:
            raise fail(f"inputs.{error.field}", readings.get(error.field, error.value),
                       error.allowed) from None
    return vehicle, rest


__all__ = ["OWN_PARTS", "catalogue_names", "check_part_inputs", "catalogue_values", "choice_readings",
           "current_value", "design_vehicle", "entry_fields", "entry_label",
           "input_unit", "shown_column", "shown_value", "uses_parts", "vehicle_columns", "vehicle_design"]
