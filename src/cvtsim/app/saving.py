"""The edited car as a vehicle file: the file the page loaded (a built-in's
packaged text, or the user's file), every line and comment kept, with each
input the page changed written in place (or added to its section) as the
exact number in the file's unit, and a comment with the value it replaced;
a part given as a catalogue's entry is first written out as its fields
(:func:`cvtsim.io.partsfile.written_out`), as ``cvtsim fit``'s calibrated
file does. The text must load back to the same car (every input, the run
settings and the name) or it is refused: the page then saves nothing.

The page downloads the text: the browser asks where, and before replacing
a file; the server writes no file.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import PurePath

from cvtsim.app.vehicles import load, vehicle_source
from cvtsim.errors import ParameterError
from cvtsim.io.partsfile import written_out
from cvtsim.io.tomlfile import parse_toml
from cvtsim.io.vehiclefile import LoadedVehicle, field_unit, parse_vehicle
from cvtsim.io.vehiclelines import SECTION, set_key
from cvtsim.params.fields import field_info
from cvtsim.params.metadata import PARTS


def changed_inputs(base: LoadedVehicle, edited: LoadedVehicle) -> dict:
    """The inputs of ``edited`` that differ from ``base``'s (vehicle, its
    CVT's parts and the run settings), by field name, each as the vehicle
    file writes it (engine speeds in rpm)."""
    changed = {}
    for f in dataclasses.fields(base.vehicle):
        if f.metadata["kind"] == PARTS:
            continue
        if getattr(base.vehicle, f.name) != getattr(edited.vehicle, f.name):
            changed[f.name] = getattr(edited.vehicle, f.name)
    if edited.vehicle.cvt_parts is not None:
        before = base.vehicle.cvt_parts.to_dict() if base.vehicle.cvt_parts is not None else {}
        for name, value in edited.vehicle.cvt_parts.to_dict().items():
            if before.get(name) != value:
                changed[name] = value
    for f in dataclasses.fields(base.settings):
        if getattr(base.settings, f.name) != getattr(edited.settings, f.name):
            changed[f.name] = getattr(edited.settings, f.name)
    return changed


def toml_value(value) -> str:
    """A value as TOML writes it: the exact float (``repr``), a list of
    them, or a quoted string.

    >>> toml_value(0.1), toml_value((1.0, 2.5)), toml_value("parts")
    ('0.1', '[1.0, 2.5]', '"parts"')
    """
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(repr(float(v)) for v in value) + "]"
    return repr(float(value))


def _write(lines: list[str], name: str, value) -> list[str]:
    """``lines`` with the input ``name`` set to ``value`` in its section."""
    unit = field_unit(name)
    note = ("" if unit == "-" else f"{unit}, ") + "set in cvtsim app"
    unwritable = set_key(lines, field_info(name).section, name, toml_value(value), f"# {note}")
    if unwritable is not None:
        raise ParameterError(name, unwritable.strip(), "cannot be rewritten in place "
                             "(a value over several lines); edit the file by hand")
    return lines


def _write_name(lines: list[str], name: str) -> list[str]:
    line = f"name = {json.dumps(name, ensure_ascii=False)}  # set in cvtsim app"
    for k, text in enumerate(lines):
        if SECTION.match(text):
            break
        if re.match(r"^\s*name\s*=", text):
            lines[k] = line
            return lines
    return [line, *lines]


def saved_text(spec, sets=None) -> tuple[str, str]:
    """The vehicle file of the car a request describes, and the name of the
    file it came from (a built-in's: ``reference.toml``): see the module.
    Raises :class:`ParameterError` if the text would not load back to the
    same car."""
    text, source, _ = vehicle_source(spec)
    base, edited = load(spec), load(spec, sets)
    changed = changed_inputs(base, edited)
    lines = written_out(text.splitlines(), list(changed))
    for name, value in changed.items():
        lines = _write(lines, name, value)
    if edited.name != base.name:
        lines = _write_name(lines, edited.name)
    saved = "\n".join(lines) + "\n"
    back = parse_vehicle(parse_toml(saved, "the saved vehicle file"),
                         source="the saved vehicle file", default_name=base.name)
    if back.vehicle != edited.vehicle or back.settings != edited.settings \
            or back.name != edited.name:
        raise ParameterError("save", source, "the saved file would not load back to the same "
                             "car; save the inputs by hand (cvtsim vehicle --toml)")
    return saved, PurePath(source).name
