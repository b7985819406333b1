"""The inputs by name: each one's unit, kind of quantity, symbol, section and
source (:class:`FieldInfo`), read from the metadata of the
:class:`~cvtsim.params.vehicle.Vehicle` and
:class:`~cvtsim.params.vehicle.RunSettings` fields and of the CVT's parts
(:mod:`cvtsim.params.parts`), and the error for a name that is none of them.
"""

from __future__ import annotations

import dataclasses
import difflib
from typing import NamedTuple

from cvtsim.errors import ParameterError
from cvtsim.params.metadata import ENGINE_SPEED_FIELDS, PARTS
from cvtsim.params.parts import PARTS as PART_CLASSES
from cvtsim.params.vehicle import RunSettings, Vehicle


class FieldInfo(NamedTuple):
    """What cvtsim knows of one input (see :func:`field_info`)."""

    name: str  #: the nomenclature name, the vehicle file's key
    kind: str  #: kind of quantity (:data:`cvtsim.units.KINDS`), or ``"coefficients"``
    unit: str  #: the unit its numbers are in, as CSV headers write it (``-``: none)
    symbol: str  #: the paper's symbol ("" if it has none)
    section: str  #: the vehicle file's section
    source: str  #: the equations that use it; where a default comes from
    default: object  #: the default value, or ``None`` if the input is required
    owner: type  #: :class:`Vehicle`, :class:`RunSettings` or the part's class

    @property
    def required(self) -> bool:
        return self.default is None

    @property
    def location(self) -> str:
        """``section.key`` in a vehicle file."""
        return f"{self.section}.{self.name}"


def _info(f, owner) -> FieldInfo:
    m = f.metadata
    default = None if f.default is dataclasses.MISSING else f.default
    return FieldInfo(f.name, m["kind"], m["unit"], m["symbol"], m["section"], m["source"],
                     default, owner)


#: Every input, by name, in the order of the vehicle file (the vehicle's
#: ``cvt_parts`` is not one: its fields are the parts').
FIELDS: dict[str, FieldInfo] = {
    f.name: _info(f, cls) for cls in (Vehicle, RunSettings) for f in dataclasses.fields(cls)
    if f.metadata["kind"] != PARTS
}


#: Every field of the CVT's parts, by name (``cvt.parts`` their section; the
#: owner the part's class): the part inputs of ``--set``, a batch and a study.
PART_FIELDS: dict[str, FieldInfo] = {
    f.name: _info(f, cls) for cls in PART_CLASSES.values() for f in dataclasses.fields(cls)
}


def field_info(name: str) -> FieldInfo:
    """The unit, kind, symbol, section and source of the input ``name`` (a
    :class:`Vehicle` or :class:`RunSettings` field, or a part's; an engine
    speed may be named with the ``_rpm`` suffix of :meth:`Vehicle.to_dict`).
    Raises :class:`ParameterError` for an unknown name, suggesting the nearest.

    >>> info = field_info("tyre_radius")
    >>> info.unit, info.symbol, info.location, info.kind
    ('m', 'r', 'tyres.tyre_radius', 'length')
    >>> field_info("idle_speed_rpm").unit
    'rpm'
    >>> field_info("helix_angle").location, field_info("helix_angle").owner.__name__
    ('cvt.parts.helix_angle', 'SecondaryClutch')
    """
    if name in FIELDS:
        return FIELDS[name]
    if name in PART_FIELDS:
        return PART_FIELDS[name]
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
