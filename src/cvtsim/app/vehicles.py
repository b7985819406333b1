"""The car the page edits: a vehicle (a built-in by name, or a vehicle file's
text that the page read from a file the user picked; the server never opens
a path the page sends) and the inputs set on it, read as ``--set`` reads
them; and the inputs the page shows, each with its unit, symbol, what is
allowed and a slider's range.

A request names its vehicle as ``{"builtin": "reference"}`` or
``{"text": "<the file's TOML>", "file": "my_car.toml"}``, and its inputs as
``{"mass": 250.0, "shift_speed": "3400 rpm", ...}`` (plain numbers in the
vehicle file's units, SI and rpm, or strings with a unit).
"""

from __future__ import annotations

import math
from pathlib import PurePath

from cvtsim.analysis.estimate import analytic_ratio
from cvtsim.errors import ParameterError
from cvtsim.io import builtins
from cvtsim.io.tomlfile import parse_toml
from cvtsim.io.vehiclefile import LoadedVehicle, parse_input, parse_vehicle
from cvtsim.params.fields import field_info
from cvtsim.params.metadata import CHOICES
from cvtsim.params.validation import allowed_range

#: The inputs the page shows for every car, in its order.
MAIN_INPUTS = ("gearbox_ratio", "engagement_speed", "shift_speed", "mass", "static_friction",
               "rolling_resistance_coefficient", "grade", "hitch_force_longitudinal")

#: The CVT's parts the page shows where the vehicle has them.
PART_INPUTS_SHOWN = ("flyweight_mass", "primary_spring_preload", "primary_spring_rate",
                     "secondary_spring_preload", "torsion_spring_rate", "helix_angle")

#: The choice the page offers where the vehicle has parts: the paper's
#: shift (eq 26) or the parts' shift curve.
PART_CHOICES = ("cvt_model",)

#: The key of the inputs that names the vehicle (the file's ``name``).
NAME_KEY = "name"

#: Longest vehicle file text the page may send [characters]: far above any
#: vehicle file (the packaged ones are about 7,000).
MAX_TEXT = 1_000_000

#: The gearbox ratios the ratio slider and the sweep span, as factors of
#: eq 8's ratio: the traction-limited ratio and the slip onset lie inside
#: for the packaged cars (eq 8 is the traction limit at the clutching
#: phase's end; the run's own limit is within about 20 % of it).
RATIO_SPAN = (0.6, 1.5)

#: The grade slider's reach either side of level ground [rad] (20 degrees).
GRADE_REACH = math.radians(20.0)

#: Steps a slider has at least across its range.
SLIDER_STEPS = 200


def vehicle_source(spec) -> tuple[str, str, str]:
    """The vehicle file text a request's ``vehicle`` names, how messages
    name it, and the vehicle's default name: ``(text, source, default_name)``."""
    if not isinstance(spec, dict):
        raise ParameterError("vehicle", spec, 'must be {"builtin": NAME} or '
                             '{"text": TOML, "file": NAME.toml}')
    if "builtin" in spec:
        name = spec["builtin"]
        if not builtins.is_builtin(name):
            raise ParameterError("vehicle.builtin", name, "not a built-in vehicle; the built-ins "
                                 f"are {', '.join(builtins.BUILTINS)}")
        default = "reference vehicle" if name == builtins.DEFAULT else name
        return builtins.read_bytes(name).decode("utf-8"), builtins.source(name), default
    text, file = spec.get("text"), spec.get("file", "vehicle.toml")
    if not isinstance(text, str):
        raise ParameterError("vehicle.text", text, "must be the vehicle file's text (TOML)")
    if len(text) > MAX_TEXT:
        raise ParameterError("vehicle.text", f"({len(text):,} characters)",
                             f"must be at most {MAX_TEXT:,} characters (a vehicle file)")
    if not isinstance(file, str) or not file.strip():
        raise ParameterError("vehicle.file", file, "must be the file's name, e.g. my_car.toml")
    # Only its name: the page never tells the server where a file lies.
    file = PurePath(file.replace("\\", "/")).name or "vehicle.toml"
    return text, file, PurePath(file).stem or file


def read_sets(sets) -> tuple[dict, str | None]:
    """The inputs set on the vehicle, each read as the vehicle file reads it
    (:func:`cvtsim.io.vehiclefile.parse_input`), and the name set (or None)."""
    if sets is None:
        return {}, None
    if not isinstance(sets, dict):
        raise ParameterError("set", sets, "must be an object of inputs, e.g. "
                             '{"mass": 250, "shift_speed": "3400 rpm"}')
    overrides, name = {}, None
    for key, value in sets.items():
        if key == NAME_KEY:
            if not isinstance(value, str) or not value.strip():
                raise ParameterError(NAME_KEY, value, "must be the vehicle's name, some text")
            name = value
        elif isinstance(value, bool) or not isinstance(value, (int, float, str, list)):
            raise ParameterError(key, value, "must be a number in the vehicle file's unit or "
                                 "a string with a unit, e.g. '250 kg'")
        else:
            overrides[key] = parse_input(key, value)
    return overrides, name


def load(spec, sets=None) -> LoadedVehicle:
    """The vehicle a request names with its inputs set on it, checked as
    the command line's ``--set`` would: a
    :class:`~cvtsim.io.vehiclefile.LoadedVehicle`."""
    text, source, default_name = vehicle_source(spec)
    overrides, name = read_sets(sets)
    loaded = parse_vehicle(parse_toml(text, source), source=source,
                           overrides=overrides or None, default_name=default_name)
    return loaded if name is None else loaded._replace(name=name)


def ratio_range(vehicle) -> tuple[float, float]:
    """The gearbox ratios the ratio slider and the sweep span: eq 8's ratio
    times :data:`RATIO_SPAN`."""
    centre = analytic_ratio(vehicle)
    return centre * RATIO_SPAN[0], centre * RATIO_SPAN[1]


def slider_range(name: str, vehicle, value: float) -> dict:
    """A slider's ``min``, ``max`` and ``step`` for the input ``name`` at
    ``value``: round numbers, the step a power of ten, the value inside."""
    if name == "gearbox_ratio":
        low, high = ratio_range(vehicle)
    elif name in ("engagement_speed", "shift_speed"):
        low, high = vehicle.idle_speed, vehicle.governed_speed
    elif name == "grade":
        low, high = -GRADE_REACH, GRADE_REACH
    elif name == "hitch_force_longitudinal":
        low, high = 0.0, vehicle.static_friction * vehicle.weight
    elif name == "rolling_resistance_coefficient":
        low, high = 0.0, max(0.1, 3.0 * value)
    else:
        low, high = 0.5 * value, 1.5 * value
    low, high = min(low, value), max(high, value)
    step = 10.0 ** math.floor(math.log10((high - low) / SLIDER_STEPS)) if high > low else 1.0
    return {"min": _round(math.floor(low / step) * step, step),
            "max": _round(math.ceil(high / step) * step, step), "step": step}


def _round(value: float, step: float) -> float:
    return round(value, max(0, -math.floor(math.log10(step))))


def input_values(vehicle) -> dict:
    """Every input of ``vehicle`` by its name (engine speeds in rpm, the
    CVT's parts' too), as the page compares a pinned design's."""
    values = {}
    for key, value in vehicle.to_dict().items():
        values[key[:-4] if key.endswith("_rpm") else key] = value
    if vehicle.cvt_parts is not None:
        values.update(vehicle.cvt_parts.to_dict())
    return values


def _number_or_none(x: float):
    return x if math.isfinite(x) else None


def describe(loaded: LoadedVehicle) -> dict:
    """What the page shows of a vehicle: its name, whether it has parts,
    and each input it offers with its value, unit, symbol, what is allowed
    and a slider's range; every input's value (:func:`input_values`) and
    unit; the choices where it has parts."""
    vehicle = loaded.vehicle
    values = input_values(vehicle)
    names = MAIN_INPUTS + (PART_INPUTS_SHOWN if vehicle.cvt_parts is not None else ())
    shown = []
    for name in names:
        info = field_info(name)
        low, high, words = allowed_range(name)
        value = float(values[name])
        shown.append({
            "name": name, "value": value, "unit": info.unit, "symbol": info.symbol,
            "kind": info.kind, "location": info.location, "source": info.source,
            "group": "parts" if name in PART_INPUTS_SHOWN else "car",
            "allowed": {"min": _number_or_none(low), "max": _number_or_none(high),
                        "words": words},
            "slider": slider_range(name, vehicle, value),
        })
    choices = [{"name": name, "value": getattr(vehicle, name), "options": list(CHOICES[name]),
                "source": field_info(name).source}
               for name in (PART_CHOICES if vehicle.cvt_parts is not None else ())]
    units = {name: field_info(name).unit for name in values}
    return {"name": loaded.name, "has_parts": vehicle.cvt_parts is not None,
            "inputs": shown, "choices": choices, "values": values, "units": units}
