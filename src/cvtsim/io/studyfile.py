"""Study files: a tuning study in TOML, read into a :class:`Study` for
:func:`cvtsim.analysis.tuning.tune.tune`.

The format (``examples/tune-*.toml`` are complete, commented examples)::

    name = "My study"                    # optional
    vehicle = "baja2025"                 # a built-in's name, or a vehicle file
                                         # (a path relative to the study file)

    [inputs]                             # the design inputs: any numeric vehicle input
    gearbox_ratio = {start = 5, stop = 10, step = 0.25, resolution = 0.001}
    shift_speed = {start = "3000 rpm", stop = "3800 rpm", step = "100 rpm", resolution = "5 rpm"}
    cvt_low_ratio = [3.5, 3.9]           # a list: hardware options, not refined
                                         # (also {values = [...]}, or "START:STOP:STEP")
    helix_angle = ["28 deg", "38 deg"]   # a part's input (the vehicle's [cvt.parts])
    flyweights = ["gx9-56g", "gx9-67g"]  # a part catalogue's entries, by name
    cvt_model = "parts"                  # a choice: one reading for every design

    [constraints]                        # all optional
    no_wheel_slip = ["acceleration"]     # events whose run must not spin the tyres
    engagement_above_idle = "200 rpm"    # engagement_speed >= idle_speed + this
    shift_below_governed = "0 rpm"       # shift_speed <= governed_speed - this
    max_slip_probability = 0.05          # over the [uncertain] samples (cvtsim.io.uncertainfile)

    [events.acceleration]                # metric: the traversal time (less is better)
    weight = 75
    distance = "150 ft"                  # default: the vehicle file's run.distance
    [events.hill_climb]                  # metric: the time up the grade
    weight = 75
    grade = "15 deg"
    distance = "100 ft"
    steepest_grade = true                # also the steepest grade, best and current design
    [events.sled_pull]                   # metric: the distance pulled (more is better)
    weight = 75
    hitch_force_longitudinal = "300 lbf" # the pull at rest, F0
    hitch_force_growth = "50 N/m"        # k: the pull grows as F0 + k s
    [events.top_speed]                   # metric: the top speed (more is better)
    weight = 50
    grade = "0 deg"

    [score]
    normalisation = "best"               # or "range"
    [refine]
    cells = 3                            # the best grid designs refined (0: none)
    [uncertain]                          # inputs not known exactly (cvtsim.io.uncertainfile)
    static_friction = {normal = [0.9, 0.05]}

Values take units exactly as a vehicle file's (:func:`cvtsim.io.vehiclefile.parse_input`).
Every problem is a :class:`StudyFileError`, one line
``<file>: <location> = <value>: <what is allowed>``, as a vehicle file's.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from pathlib import Path

from cvtsim.errors import ParameterError, StudyFileError
from cvtsim.io import studyparts
from cvtsim.io.partsfile import CATALOGUES
from cvtsim.io.tomlfile import read_toml
from cvtsim.io.uncertainfile import Uncertainty, parse_slip_limits, parse_uncertain
from cvtsim.io.vehiclefile import load_vehicle, parse_input
from cvtsim.params.fields import field_info
from cvtsim.params.metadata import PROFILE
from cvtsim.params.vehicle import RunSettings, Vehicle

#: The events a study may score, and each one's metric: (name, unit, larger is better).
EVENTS = {
    "acceleration": ("traversal_time", "s", False),
    "hill_climb": ("time", "s", False),
    "sled_pull": ("distance_pulled", "m", True),
    "top_speed": ("top_speed", "m/s", True),
}
#: The keys each event takes besides ``weight``.
EVENT_KEYS = {
    "acceleration": ("distance",),
    "hill_climb": ("grade", "distance", "steepest_grade"),
    "sled_pull": ("hitch_force_longitudinal", "hitch_force_growth"),
    "top_speed": ("grade",),
}
#: How the events' metrics become points (see :func:`cvtsim.analysis.tuning.scoring.points`).
NORMALISATIONS = {
    "best": "each event's metric relative to the best design's (best / time, or "
            "distance / best): the best design gets the event's whole weight",
    "range": "each event's metric placed between the worst feasible design (0) and "
             "the best (the whole weight)",
}
TOP_KEYS = ("name", "vehicle", "inputs", "constraints", "events", "score", "refine",
            "uncertain")
CONSTRAINT_KEYS = ("no_wheel_slip", "engagement_above_idle", "shift_below_governed",
                   "max_slip_probability")
#: Inputs a study may not vary: they are the events' roads, or not numbers.
NOT_DESIGN_INPUTS = ("grade", "hitch_force_longitudinal", "hitch_force_growth",
                     "torque_polynomial", "traction_check", "inertia_model", "cvt_model",
                     "clutch_model")
#: The most designs a study's grid may hold.
MAX_DESIGNS = 10_000_000


@dataclass(frozen=True)
class DesignInput:
    """A design input: its grid ``values`` (in the vehicle file's units: SI,
    rpm; a part catalogue's entries by their index in it,
    :func:`~cvtsim.io.studyparts.catalogue_names`), its bounds, and the
    ``resolution`` it is refined to (None: a list of options, never refined)."""

    name: str
    values: tuple[float, ...]
    resolution: float | None = None

    @property
    def low(self) -> float:
        return min(self.values)

    @property
    def high(self) -> float:
        return max(self.values)

    @property
    def step(self) -> float:
        """The grid's spacing (0 for a single value)."""
        ordered = sorted(self.values)
        return min((b - a for a, b in zip(ordered, ordered[1:])), default=0.0)


@dataclass(frozen=True)
class Event:
    """An event, its weight and its road: ``distance`` [m] (acceleration,
    hill climb), ``grade`` [rad] (hill climb, top speed), the sled's pull
    ``hitch_force_longitudinal`` [N] + ``hitch_force_growth`` [N/m] * s."""

    kind: str
    weight: float
    distance: float | None = None
    grade: float = 0.0
    hitch_force_longitudinal: float = 0.0
    hitch_force_growth: float = 0.0
    steepest_grade: bool = False

    @property
    def metric(self) -> str:
        return EVENTS[self.kind][0]

    @property
    def unit(self) -> str:
        return EVENTS[self.kind][1]

    @property
    def larger_is_better(self) -> bool:
        return EVENTS[self.kind][2]

    @property
    def road(self) -> dict:
        """The inputs the event sets on every design."""
        return {"grade": self.grade, "hitch_force_longitudinal": self.hitch_force_longitudinal,
                "hitch_force_growth": self.hitch_force_growth}


@dataclass(frozen=True)
class Constraints:
    """What a feasible design must satisfy (None: no such constraint)."""

    no_wheel_slip: tuple[str, ...] = ()
    engagement_above_idle: float | None = None
    shift_below_governed: float | None = None
    #: ``((event, p), ...)``: the most probable a slip may be there over the
    #: ``[uncertain]`` samples (:mod:`cvtsim.io.uncertainfile`)
    max_slip_probability: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Study:
    """A tuning study: the vehicle, the design inputs, the constraints, the
    weighted events and how to score them."""

    vehicle: Vehicle
    settings: RunSettings
    vehicle_name: str
    inputs: tuple[DesignInput, ...]
    events: tuple[Event, ...]
    constraints: Constraints = Constraints()
    normalisation: str = "best"
    refine_cells: int = 3
    name: str = "study"
    source: str = "<study>"
    vehicle_source: str = ""  #: the built-in's name or the vehicle file's path
    uncertain: Uncertainty | None = None  #: the ``[uncertain]`` table, if any

    def event(self, kind: str) -> Event | None:
        return next((e for e in self.events if e.kind == kind), None)

    def replace(self, **changes) -> "Study":
        """A copy with some fields changed (``events``, ``inputs``, ...)."""
        return dataclasses.replace(self, **changes)

    def with_weights(self, **weights) -> "Study":
        """A copy with some events' weights changed (0 keeps the event, unscored)."""
        kinds = [e.kind for e in self.events]
        for kind, weight in weights.items():
            if kind not in kinds:
                raise ParameterError(kind, weight, f"is not an event of the study "
                                     f"({', '.join(kinds)})")
            if isinstance(weight, bool) or not isinstance(weight, (int, float)) \
                    or not math.isfinite(weight) or weight < 0:
                raise ParameterError(kind, weight, "must be a weight: a number at least 0")
        events = tuple(dataclasses.replace(e, weight=float(weights.get(e.kind, e.weight)))
                       for e in self.events)
        return self.replace(events=events)

    @property
    def grid_size(self) -> int:
        return math.prod(len(i.values) for i in self.inputs)


# -- reading -------------------------------------------------------------------------

def load_study(path, *, overrides: dict | None = None, vehicle=None) -> Study:
    """Read a study file; ``overrides`` (SI values by vehicle input, as
    ``--set`` gives them) change the vehicle it names; ``vehicle`` (a built-in's
    name or a vehicle file's path, from the current folder) replaces it."""
    data, source = read_toml(path, "study file")
    if vehicle is not None:
        from cvtsim.io import builtins  # noqa: PLC0415

        data = dict(data, vehicle=str(vehicle) if builtins.is_builtin(str(vehicle))
                    else str(Path(vehicle).absolute()))
    return parse_study(data, source, base=Path(path).parent, overrides=overrides)


def parse_study(data: dict, source: str = "<study>", *, base: Path | None = None,
                overrides: dict | None = None) -> Study:
    """A :class:`Study` from parsed TOML ``data`` (laid out as the file is)."""
    def fail(location, value=_MISSING, allowed=""):
        if value is _MISSING:
            return StudyFileError(source, location, allowed=allowed)
        return StudyFileError(source, location, value, allowed)

    for key, value in data.items():
        if key not in TOP_KEYS:
            raise fail(key, _shown(value), _unknown(key, TOP_KEYS, "a study file"))
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name.strip():
        raise fail("name", name, "must be a non-empty string")
    if "vehicle" not in data:
        raise fail("vehicle", allowed="missing; give a built-in's name (reference, baja2025) "
                   "or a vehicle file's path")
    own = Path(source) if base is not None and Path(source).is_file() else None
    loaded, vehicle_source = _vehicle(data["vehicle"], base, overrides, fail, own)
    vehicle, table = studyparts.choice_readings(_section(data, "inputs", fail, required=True),
                                                loaded.vehicle, fail)
    inputs = _inputs(table, vehicle, fail)
    events = _events(_section(data, "events", fail, required=True), vehicle, loaded.settings,
                     fail)
    constraints = _constraints(_section(data, "constraints", fail), events, fail)
    score = _section(data, "score", fail)
    for key in score:
        if key != "normalisation":
            raise fail(f"score.{key}", _shown(score[key]), _unknown(key, ("normalisation",),
                                                                    "[score]"))
    normalisation = score.get("normalisation", "best")
    if normalisation not in NORMALISATIONS:
        raise fail("score.normalisation", normalisation,
                   f"must be one of {', '.join(repr(n) for n in NORMALISATIONS)}")
    refine = _section(data, "refine", fail)
    for key in refine:
        if key != "cells":
            raise fail(f"refine.{key}", _shown(refine[key]), _unknown(key, ("cells",),
                                                                      "[refine]"))
    cells = refine.get("cells", 3)
    if isinstance(cells, bool) or not isinstance(cells, int) or not 0 <= cells <= 100:
        raise fail("refine.cells", cells, "must be a whole number from 0 (no refinement) to 100")
    uncertain = None
    if "uncertain" in data:
        uncertain = parse_uncertain(data["uncertain"], vehicle, source)
        both = [i.name for i in inputs if i.name in uncertain.names]
        if both:
            raise fail(f"uncertain.{both[0]}", "{...}", "is a design input too; an input is "
                       "either chosen ([inputs]) or uncertain, not both")
    if constraints.max_slip_probability and uncertain is None:
        raise fail("constraints.max_slip_probability", constraints.max_slip_probability[0][1],
                   "needs an [uncertain] table: the samples the probability is over")
    study = Study(vehicle, loaded.settings, loaded.name, inputs, events, constraints,
                  normalisation, cells, name.strip(), source, vehicle_source, uncertain)
    if study.grid_size > MAX_DESIGNS:
        raise fail("inputs", f"{study.grid_size} designs",
                   f"the grid may hold at most {MAX_DESIGNS:,} designs; take fewer values")
    return study


_MISSING = object()


def _shown(value):
    return "{...}" if isinstance(value, dict) else value


def _unknown(key, allowed, where) -> str:
    close = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.6)
    hint = f"did you mean {close[0]}? " if close else ""
    return f"unknown key; {hint}allowed in {where}: {', '.join(allowed)}"


def _section(data, key, fail, required=False) -> dict:
    if key not in data:
        if required:
            raise fail(f"[{key}]", allowed=f"missing; a study needs an [{key}] section")
        return {}
    value = data[key]
    if not isinstance(value, dict):
        raise fail(key, value, f"must be a section: write [{key}] and its keys below it")
    if required and not value:
        raise fail(f"[{key}]", allowed="is empty; name at least one")
    return value


def _vehicle(value, base, overrides, fail, study=None):
    from cvtsim.io import builtins  # noqa: PLC0415

    if not isinstance(value, str) or not value.strip():
        raise fail("vehicle", value, "must be a built-in's name (reference, baja2025) or a "
                   "vehicle file's path, as a string")
    if builtins.is_builtin(value):
        return load_vehicle(value, overrides=overrides), value
    path = Path(value)
    if not path.is_absolute() and base is not None:
        path = base / path
    if not path.exists():
        raise fail("vehicle", value, f"no such vehicle file ({path}) and not a built-in "
                   f"({', '.join(builtins.BUILTINS)})")
    if study is not None and path.resolve() == Path(study).resolve():
        raise fail("vehicle", value, "names this study file itself; give a vehicle file "
                   f"(cvtsim init writes one) or a built-in ({', '.join(builtins.BUILTINS)})")
    return load_vehicle(path, overrides=overrides), str(path)


def _number(key, value, location, fail):
    try:
        return parse_input(key, value)
    except ParameterError as error:
        raise fail(location, value, error.allowed) from None


def _inputs(table, vehicle, fail) -> tuple[DesignInput, ...]:
    out = []
    if not table:
        raise fail("[inputs]", allowed="gives no design input; name at least one")
    for key, spec in table.items():
        location = f"inputs.{key}"
        if key in CATALOGUES:
            out.append(DesignInput(key, studyparts.catalogue_values(key, spec, location, fail,
                                                                    vehicle)))
            continue
        try:
            info = field_info(key)
        except ParameterError as error:
            raise fail(location, _shown(spec), error.allowed) from None
        if key in NOT_DESIGN_INPUTS or info.owner is RunSettings or info.kind == PROFILE:
            why = ("set by the events (each event's road)" if key in NOT_DESIGN_INPUTS[:3]
                   else "not a number a design can vary")
            raise fail(location, _shown(spec), f"cannot be a design input: {why}")
        resolution = None
        if isinstance(spec, dict):
            allowed = {"start", "stop", "step", "resolution", "values"}
            for k in spec:
                if k not in allowed:
                    raise fail(f"{location}.{k}", _shown(spec[k]),
                               _unknown(k, sorted(allowed), f"[inputs] {key}"))
            if "values" in spec:
                if set(spec) - {"values"}:
                    raise fail(location, "{...}", "give either values = [...] (options, not "
                               "refined) or start, stop, step and resolution, not both")
                values = _list(key, spec["values"], f"{location}.values", fail)
            else:
                for k in ("start", "stop", "step"):
                    if k not in spec:
                        raise fail(f"{location}.{k}", allowed="missing; a range is start, "
                                   "stop, step (stop included) and a resolution to refine to")
                start, stop, step = (_number(key, spec[k], f"{location}.{k}", fail)
                                     for k in ("start", "stop", "step"))
                values = _range(start, stop, step, spec, location, fail)
                if "resolution" in spec:
                    resolution = _number(key, spec["resolution"], f"{location}.resolution",
                                         fail)
                    if not 0 < resolution <= step:
                        raise fail(f"{location}.resolution", spec["resolution"],
                                   "must be greater than zero and at most the step")
                else:
                    resolution = step / 100
        elif isinstance(spec, list):
            values = _list(key, spec, location, fail)
        elif isinstance(spec, str) and spec.count(":") == 2:
            start, stop, step = (_number(key, x.strip(), location, fail)
                                 for x in spec.split(":"))
            values = _range(start, stop, step, {"step": spec}, location, fail)
            resolution = step / 100
        else:
            raise fail(location, spec, "must be a range {start = ..., stop = ..., step = ..., "
                       "resolution = ...}, a list of values, or \"START:STOP:STEP\"")
        for v in (min(values), max(values)):
            try:
                vehicle.replace(**{key: v})
            except ParameterError as error:
                if error.field == key:
                    raise fail(location, _shown(spec), f"{_number_text(v)} {error.allowed}") \
                        from None
        out.append(DesignInput(key, tuple(values), resolution))
    studyparts.check_part_inputs(table, vehicle, fail)
    return tuple(out)


def _number_text(value: float) -> str:
    return f"{value:.6g}"


def _range(start, stop, step, spec, location, fail):
    if not step > 0:
        raise fail(f"{location}.step", spec["step"], "must be greater than zero")
    if not stop >= start:
        raise fail(location, "{...}", f"stop ({stop:.6g}) must be at least start ({start:.6g})")
    count = math.floor((stop - start) / step * (1 + 1e-12)) + 1
    if count > MAX_DESIGNS:
        raise fail(f"{location}.step", spec["step"], f"gives {count:,} values; at most "
                   f"{MAX_DESIGNS:,}")
    # 12 significant digits: 6 + 3 * 0.1 is 6.3, not 6.300000000000001.
    return [float(f"{start + k * step:.12g}") for k in range(count)]


def _list(key, items, location, fail):
    if not isinstance(items, list) or not items:
        raise fail(location, _shown(items), "must be a non-empty list of values")
    values = [_number(key, x, f"{location}[{i}]", fail) for i, x in enumerate(items)]
    if len(set(values)) != len(values):
        raise fail(location, items, "lists a value twice")
    return values


def _events(table, vehicle, settings, fail) -> tuple[Event, ...]:
    out = []
    for kind, spec in table.items():
        location = f"events.{kind}"
        if kind not in EVENTS:
            raise fail(f"[{location}]", allowed=_unknown(kind, tuple(EVENTS), "[events]")
                       .replace("unknown key", "unknown event"))
        if not isinstance(spec, dict):
            raise fail(location, spec, f"must be a section: write [{location}] and its keys "
                       "below it")
        for key in spec:
            if key not in ("weight",) + EVENT_KEYS[kind]:
                raise fail(f"{location}.{key}", _shown(spec[key]),
                           _unknown(key, ("weight",) + EVENT_KEYS[kind], f"[{location}]"))
        if "weight" not in spec:
            raise fail(f"{location}.weight", allowed="missing; a number at least 0 (points)")
        weight = spec["weight"]
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) \
                or not math.isfinite(weight) or weight < 0:
            raise fail(f"{location}.weight", weight, "must be a number at least 0 (points)")
        values = {}
        for key in EVENT_KEYS[kind]:
            if key not in spec:
                continue
            if key == "steepest_grade":
                if not isinstance(spec[key], bool):
                    raise fail(f"{location}.{key}", spec[key], "must be true or false")
                values[key] = spec[key]
                continue
            values[key] = _number(key, spec[key], f"{location}.{key}", fail)
        if kind == "hill_climb" and "grade" not in values:
            raise fail(f"{location}.grade", allowed="missing; the hill's grade, e.g. '15 deg'")
        if kind == "sled_pull" and "hitch_force_longitudinal" not in values:
            raise fail(f"{location}.hitch_force_longitudinal",
                       allowed="missing; the sled's pull at rest, e.g. '300 lbf'")
        if kind in ("acceleration", "hill_climb"):
            values.setdefault("distance", settings.distance)
            try:
                dataclasses.replace(settings, distance=values["distance"])
            except ParameterError as error:
                raise fail(f"{location}.distance", spec.get("distance", values["distance"]),
                           error.allowed) from None
        event = Event(kind, float(weight), **values)
        try:
            vehicle.replace(**event.road)
        except ParameterError as error:
            raise fail(f"{location}.{error.field}", spec.get(error.field, error.value),
                       error.allowed) from None
        out.append(event)
    if not any(e.weight > 0 for e in out):
        raise fail("events", "all weights 0", "give at least one event a weight above 0")
    return tuple(out)


def _constraints(table, events, fail) -> Constraints:
    values = {}
    for key, value in table.items():
        location = f"constraints.{key}"
        if key not in CONSTRAINT_KEYS:
            raise fail(location, _shown(value), _unknown(key, CONSTRAINT_KEYS, "[constraints]"))
        if key == "no_wheel_slip":
            kinds = [e.kind for e in events]
            if not isinstance(value, list) or any(v not in kinds for v in value):
                raise fail(location, value, f"must be a list of the study's events "
                           f"({', '.join(kinds)})")
            values[key] = tuple(value)
        elif key == "max_slip_probability":
            values[key] = parse_slip_limits(value, [e.kind for e in events],
                                            table.get("no_wheel_slip"), location, fail)
        else:
            gap = _number("idle_speed", value, location, fail)
            if gap < 0:
                raise fail(location, value, "must be at least 0 rpm")
            values[key] = gap
    return Constraints(**values)


__all__ = ["Constraints", "DesignInput", "EVENTS", "Event", "NORMALISATIONS", "Study",
           "StudyFileError", "load_study", "parse_study"]
