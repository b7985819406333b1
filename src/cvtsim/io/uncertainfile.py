"""The ``[uncertain]`` table of a study file (or of a file of its own, for
``cvtsim risk --uncertain``): the vehicle inputs not known exactly, each with
a distribution, and how to sample them. Read into an :class:`Uncertainty`;
the sampling and the statistics are :mod:`cvtsim.analysis.uncertainty`'s.

The format::

    [uncertain]
    samples = 512                        # how many days (samples) each design is run on
    seed = 1                             # the same seed, the same samples
    sampling = "sobol"                   # scrambled Sobol' points, or "lhs" (Latin hypercube)
    objective = "expected"               # the robust choice's objective: "expected" (the mean
                                         # score), "pNN" (the score reached on NN % of days)
                                         # or "nominal" (the score of the nominal run)
    quantiles = [10, 50, 90]             # pNN: the figure reached on NN % of days
    confidence = 0.95                    # of the slip probability's interval
    interval = "wilson"                  # or "clopper-pearson"
    sensitivity = 128                    # base samples of the Sobol' indices (0: none)
    correlation = [["static_friction", "kinetic_friction", 0.8]]   # rank correlations
    static_friction = {normal = [0.9, 0.08]}
    kinetic_friction = {normal = [0.7, 0.06], high = 0.9}  # low, high: truncated there too
    mass = {normal = ["226.8 kg", "5 kg"]}
    rolling_resistance_coefficient = {uniform = [0.03, 0.06]}
    engagement_speed = {triangular = ["1700 rpm", "1800 rpm", "1950 rpm"]}
    drag_coefficient = {lognormal = [0.8, 0.1]}        # its mean and standard deviation

Each value takes units as the vehicle file's (:func:`cvtsim.io.vehiclefile.parse_input`).
Every distribution is truncated to what its input allows
(:func:`cvtsim.params.validation.allowed_range`), and to ``low`` and ``high``
if given. Every problem is a :class:`~cvtsim.errors.StudyFileError`, one line
``<file>: <location> = <value>: <what is allowed>``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from cvtsim.errors import ParameterError, StudyFileError
from cvtsim.io.tomlfile import read_toml
from cvtsim.io.vehiclefile import parse_input
from cvtsim.params.fields import field_info
from cvtsim.params.validation import allowed_range
from cvtsim.params.vehicle import Vehicle

#: Each distribution's parameters, in the input's units.
DISTRIBUTIONS = {
    "normal": ("mean", "sd"),
    "uniform": ("low", "high"),
    "triangular": ("low", "mode", "high"),
    "lognormal": ("mean", "sd"),
}
#: How the unit hypercube is filled (:mod:`scipy.stats.qmc`).
SAMPLINGS = ("sobol", "lhs")
#: The confidence intervals of a probability.
INTERVALS = ("wilson", "clopper-pearson")
#: The keys of ``[uncertain]`` besides the inputs.
SETTING_KEYS = ("samples", "seed", "sampling", "objective", "quantiles", "confidence",
                "interval", "sensitivity", "correlation")
#: Inputs that cannot be uncertain: the events' roads, and what is not a number.
NOT_UNCERTAIN = ("grade", "hitch_force_longitudinal", "hitch_force_growth",
                 "torque_polynomial", "traction_check", "inertia_model", "gearbox_ratio")
#: The most samples a design is run on.
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True)
class UncertainInput:
    """An input not known exactly: its distribution, its parameters (the
    input's units: SI, rpm) and the interval it is truncated to."""

    name: str
    distribution: str
    parameters: tuple[float, ...]
    low: float = -math.inf
    high: float = math.inf

    @property
    def centre(self) -> float:
        """The distribution's mean, mode or middle: the input's nominal value."""
        p = self.parameters
        if self.distribution == "uniform":
            return (p[0] + p[1]) / 2
        if self.distribution == "triangular":
            return p[1]
        return p[0]

    @property
    def spread(self) -> float:
        """Its standard deviation before truncation (0: not uncertain at all)."""
        p = self.parameters
        if self.distribution == "uniform":
            return (p[1] - p[0]) / math.sqrt(12)
        if self.distribution == "triangular":
            a, c, b = p
            return math.sqrt((a * a + b * b + c * c - a * b - a * c - b * c) / 18)
        return p[1]

    def describe(self) -> str:
        """``normal(0.9, 0.08) [-]``: the distribution as the text shows it."""
        unit = field_info(self.name).unit
        args = ", ".join(f"{x:.6g}" for x in self.parameters)
        return f"{self.distribution}({args}) [{unit}]"


@dataclass(frozen=True)
class Uncertainty:
    """The uncertain inputs and how to sample them (see the module's format)."""

    inputs: tuple[UncertainInput, ...]
    samples: int = 512
    seed: int = 0
    sampling: str = "sobol"
    objective: str = "expected"
    quantiles: tuple[float, ...] = (10.0, 50.0, 90.0)
    confidence: float = 0.95
    interval: str = "wilson"
    sensitivity: int = 128
    correlation: tuple[tuple[str, str, float], ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(i.name for i in self.inputs)

    @property
    def objective_level(self) -> float | None:
        """NN of an objective ``"pNN"`` (None for the others)."""
        return float(self.objective[1:]) if self.objective.startswith("p") else None


# -- reading -------------------------------------------------------------------------

def load_uncertain(path, vehicle: Vehicle) -> Uncertainty:
    """The ``[uncertain]`` table of a TOML file (a study file, or a file
    holding that table alone), each input checked against ``vehicle``."""
    data, source = read_toml(path)
    if "uncertain" not in data:
        raise StudyFileError(source, "[uncertain]", allowed="missing; the file needs an "
                             "[uncertain] table of the inputs not known exactly")
    return parse_uncertain(data["uncertain"], vehicle, source)


def parse_uncertain(table, vehicle: Vehicle, source: str = "<uncertain>",
                    location: str = "uncertain") -> Uncertainty:
    """An :class:`Uncertainty` from the parsed ``[uncertain]`` table, each
    input checked against ``vehicle``."""
    def fail(where, value, allowed):
        return StudyFileError(source, where, value, allowed)

    if not isinstance(table, dict):
        raise fail(location, table, "must be a section: write [uncertain] and its keys below it")
    inputs, settings = [], {}
    for key, spec in table.items():
        where = f"{location}.{key}"
        if key in SETTING_KEYS:
            settings[key] = _setting(key, spec, where, fail)
            continue
        inputs.append(parse_uncertain_input(key, spec, vehicle, where, fail))
    if not inputs:
        raise fail(location, "{...}", "names no uncertain input; give at least one, e.g. "
                   "static_friction = {normal = [0.9, 0.08]}")
    names = [i.name for i in inputs]
    for k, (a, b, rho) in enumerate(settings.get("correlation", ())):
        for name in (a, b):
            if name not in names:
                raise fail(f"{location}.correlation[{k}]", name,
                           f"is not an uncertain input ({', '.join(names)})")
        if a == b:
            raise fail(f"{location}.correlation[{k}]", a, "correlates an input with itself")
    return Uncertainty(tuple(inputs), **settings)


def parse_uncertain_input(key, spec, vehicle: Vehicle, where: str, fail) -> UncertainInput:
    """One uncertain input: ``{normal = [mean, sd], low = ..., high = ...}``."""
    shown = "{...}" if isinstance(spec, dict) else spec
    try:
        info = field_info(key)
    except ParameterError as error:
        raise fail(where, shown, f"{error.allowed}; or one of {', '.join(SETTING_KEYS)}") \
            from None
    if key in NOT_UNCERTAIN or info.owner is not Vehicle:
        why = ("a design's own choice" if key == "gearbox_ratio" else
               "set by the events (each event's road)" if key in NOT_UNCERTAIN[:3]
               else "not a number")
        raise fail(where, shown, f"cannot be uncertain: {why}")
    if not isinstance(spec, dict):
        raise fail(where, spec, "must be a distribution: {normal = [mean, sd]}, {uniform = "
                   "[low, high]}, {triangular = [low, mode, high]} or {lognormal = [mean, sd]}")
    kinds = [k for k in spec if k in DISTRIBUTIONS]
    for k in spec:
        if k not in DISTRIBUTIONS and k not in ("low", "high"):
            raise fail(f"{where}.{k}", spec[k], "unknown key; allowed: "
                       f"{', '.join(DISTRIBUTIONS)}, low, high")
    if len(kinds) != 1:
        raise fail(where, shown, "must name one distribution: " + ", ".join(DISTRIBUTIONS))
    kind = kinds[0]
    values = spec[kind]
    wanted = DISTRIBUTIONS[kind]
    if not isinstance(values, list) or len(values) != len(wanted):
        raise fail(f"{where}.{kind}", values, f"must be a list [{', '.join(wanted)}]")
    numbers = tuple(_value(key, x, f"{where}.{kind}[{i}]", fail, spread=wanted[i] == "sd")
                    for i, x in enumerate(values))
    low, high, words = allowed_range(key)
    for end in ("low", "high"):
        if end in spec:
            value = _value(key, spec[end], f"{where}.{end}", fail)
            low, high = (max(low, value), high) if end == "low" else (low, min(high, value))
    made = UncertainInput(key, kind, numbers, low, high)
    _check_shape(made, values, f"{where}.{kind}", words, fail)
    if not low < made.centre < high:
        raise fail(where, shown, f"its centre {made.centre:.6g} must lie inside the interval "
                   f"it is truncated to, {low:.6g} to {high:.6g} ({key} is {words})")
    try:
        vehicle.replace(**{key: made.centre})
    except ParameterError as error:
        if error.field == key:
            raise fail(where, shown, f"its centre {made.centre:.6g} {error.allowed}") from None
    return made


def _check_shape(made, values, where, words, fail):
    p = made.parameters
    if made.distribution in ("normal", "lognormal") and p[1] < 0:
        raise fail(where, values, "the standard deviation must be at least 0")
    if made.distribution == "lognormal" and not p[0] > 0:
        raise fail(where, values, "a lognormal's mean must be greater than zero")
    if made.distribution == "uniform" and not p[0] < p[1]:
        raise fail(where, values, "low must be below high")
    if made.distribution == "triangular" and not (p[0] <= p[1] <= p[2] and p[0] < p[2]):
        raise fail(where, values, "must be low <= mode <= high, low below high")


def _value(key, value, where, fail, spread=False):
    try:
        number = parse_input(key, value)
    except ParameterError as error:
        if spread and isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)  # (a spread may be 0 where the input may not)
        raise fail(where, value, error.allowed) from None
    return float(number)


def _setting(key, value, where, fail):
    if key in ("samples", "seed", "sensitivity"):
        least = {"samples": 1, "seed": 0, "sensitivity": 0}[key]
        most = MAX_SAMPLES if key != "seed" else 2 ** 63 - 1
        if isinstance(value, bool) or not isinstance(value, int) or not least <= value <= most:
            raise fail(where, value, f"must be a whole number from {least} to {most:,}")
        return value
    if key == "sampling":
        return _choice(value, SAMPLINGS, where, fail)
    if key == "interval":
        return _choice(value, INTERVALS, where, fail)
    if key == "objective":
        return check_objective(value, where, fail)
    if key == "confidence":
        if not _is_number(value) or not 0 < value < 1:
            raise fail(where, value, "must be a number between 0 and 1, e.g. 0.95")
        return float(value)
    if key == "quantiles":
        if not isinstance(value, list) or not value or \
                any(not _is_number(q) or not 0 < q < 100 for q in value):
            raise fail(where, value, "must be a list of percents between 0 and 100, e.g. "
                       "[10, 50, 90]")
        return tuple(sorted({float(q) for q in value}))
    if not isinstance(value, list):
        raise fail(where, value, "must be a list of [input, input, rank correlation]")
    out = []
    for k, item in enumerate(value):
        if not isinstance(item, list) or len(item) != 3 or not isinstance(item[0], str) \
                or not isinstance(item[1], str) or not _is_number(item[2]) \
                or not -1 < item[2] < 1:
            raise fail(f"{where}[{k}]", item, "must be [input, input, rank correlation], the "
                       "correlation between -1 and 1")
        out.append((item[0], item[1], float(item[2])))
    return tuple(out)


def parse_slip_limits(value, kinds, no_wheel_slip, where: str, fail) -> tuple:
    """``max_slip_probability`` of ``[constraints]``: a probability for the
    events ``no_wheel_slip`` lists (every event without it), or a table
    ``{event = probability}``; as ``((event, p), ...)``."""
    def probability(p, at):
        if not _is_number(p) or not 0 <= p <= 1:
            raise fail(at, p, "must be a probability from 0 to 1, e.g. 0.05")
        return float(p)

    if isinstance(value, dict):
        for kind in value:
            if kind not in kinds:
                raise fail(f"{where}.{kind}", value[kind], f"is not an event of the study "
                           f"({', '.join(kinds)})")
        return tuple((kind, probability(p, f"{where}.{kind}")) for kind, p in value.items())
    p = probability(value, where)
    chosen = [k for k in kinds if isinstance(no_wheel_slip, list) and k in no_wheel_slip] \
        or list(kinds)
    return tuple((kind, p) for kind in chosen)


def check_objective(value, where: str, fail) -> str:
    """``"expected"``, ``"nominal"`` or ``"pNN"`` (NN a percent), else an error."""
    if isinstance(value, str) and (value in ("expected", "nominal")
                                   or re.fullmatch(r"p(\d{1,2}(\.\d+)?)", value)
                                   and 0 < float(value[1:]) < 100):
        return value
    raise fail(where, value, "must be \"expected\" (the mean score), \"pNN\" (the score "
               "reached on NN % of days, e.g. \"p90\") or \"nominal\"")


def _choice(value, allowed, where, fail):
    if value not in allowed:
        raise fail(where, value, f"must be one of {', '.join(repr(a) for a in allowed)}")
    return value


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def parse_distribution_text(key: str, text: str, vehicle: Vehicle,
                            option: str = "--vary-uncertain") -> UncertainInput:
    """An uncertain input written ``normal:MEAN:SD`` (``uniform:LOW:HIGH``,
    ``triangular:LOW:MODE:HIGH``, ``lognormal:MEAN:SD``; each value may carry
    a unit), as ``--vary-uncertain KEY=...`` gives it."""
    kind, _, rest = text.partition(":")
    kind = kind.strip()
    values = [v.strip() for v in rest.split(":")] if rest else []
    spec = {kind: [_plain(v) for v in values]}
    return parse_uncertain_input(key, spec, vehicle, f"{option} {key}",
                                 lambda where, value, allowed: StudyFileError(
                                     option, where.split(" ", 1)[1], text, allowed))


def _plain(text: str):
    try:
        return float(text)
    except ValueError:
        return text


__all__ = ["DISTRIBUTIONS", "INTERVALS", "SAMPLINGS", "UncertainInput", "Uncertainty",
           "load_uncertain", "parse_distribution_text", "parse_slip_limits", "parse_uncertain"]
