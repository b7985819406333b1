"""Several vehicles side by side (:func:`compare`, :class:`CompareResult`):
each at its own traction-limited ratio, at its least-time ratio and at a named
ratio, with the inputs that differ between them."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields

import numpy as np

from cvtsim.analysis.estimate import analytic_ratio
from cvtsim.analysis.min_time import MinimumTime, min_time_ratio
from cvtsim.analysis.sweep import SWEEP_COLUMNS
from cvtsim.analysis.traction_limit import (
    CANNOT_START_AT_ANY_RATIO,
    NEVER_SLIPS,
    SLIPS_AT_EVERY_RATIO,
    TractionLimit,
    traction_limited_ratio,
)
from cvtsim.errors import ParameterError
from cvtsim.io.vehiclefile import field_unit
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Column, Exportable, json_ready, text_cell, value_cell
from cvtsim.results.run import RunResult
from cvtsim.simulate import default_solver, simulate

#: Figures of each run shown side by side by :func:`compare`: name and unit
#: (a sweep's columns but the ratio and the status).
COMPARE_FIGURES = SWEEP_COLUMNS[1:-1]


@dataclass(frozen=True)
class CompareEntry:
    label: str
    vehicle: Vehicle = field(repr=False)
    settings: RunSettings = field(repr=False)
    analytic_ratio: float
    traction: TractionLimit = field(repr=False)
    named_ratio: float
    at_traction_limit: RunResult | None = field(repr=False)
    at_named_ratio: RunResult = field(repr=False)
    minimum: MinimumTime | None = field(default=None, repr=False)  #: the least-time ratio


@dataclass(frozen=True)
class CompareResult(Exportable):
    """Several vehicles, each at its own traction-limited ratio and at a named
    ratio; ``differences`` maps every input (vehicle and run settings) that is
    not the same for all of them to its value per label."""

    entries: tuple[CompareEntry, ...]
    differences: dict
    gearbox_ratio: float | None  #: the named ratio, None = each vehicle's own
    solver: str

    @property
    def labels(self) -> list[str]:
        return [e.label for e in self.entries]

    def summary(self) -> dict:
        vehicles = []
        for e in self.entries:
            vehicles.append({
                "label": e.label,
                "analytic_ratio": e.analytic_ratio,
                "traction_limited_ratio": e.traction.ratio,
                "traction_limit_status": e.traction.status,
                "at_traction_limited_ratio": _figures(e.at_traction_limit),
                "named_ratio": e.named_ratio,
                "at_named_ratio": _figures(e.at_named_ratio),
                "min_time_ratio": e.minimum.ratio if e.minimum else None,
                "min_time_traversal_time": e.minimum.traversal_time if e.minimum else None,
                "min_time_wheel_slip": e.minimum.wheel_slip if e.minimum else None,
            })
        return json_ready({"gearbox_ratio": self.gearbox_ratio, "solver": self.solver,
                       "differences": self.differences, "vehicles": vehicles})

    def json_data(self) -> dict:
        return self.summary()

    def table(self) -> list[Column]:
        """One row a vehicle and ratio (its traction-limited one, then the
        named one) with the figures of :data:`COMPARE_FIGURES` and the inputs
        that differ."""
        rows = [(e, kind, ratio, _figures(run)) for e in self.entries
                for kind, ratio, run in (("traction_limited", e.traction.ratio, e.at_traction_limit),
                                         ("named", e.named_ratio, e.at_named_ratio))]
        return ([Column("label", "-", [e.label for e, _, _, _ in rows], text_cell),
                 Column("ratio_kind", "-", [kind for _, kind, _, _ in rows], text_cell),
                 Column("gearbox_ratio", "-", [ratio for _, _, ratio, _ in rows], value_cell)]
                + [Column(name, unit, [figures.get(name) for _, _, _, figures in rows], value_cell)
                   for name, unit in COMPARE_FIGURES]
                + [Column(name, field_unit(name), [values[e.label] for e, _, _, _ in rows],
                          value_cell) for name, values in self.differences.items()])

    def text_table(self) -> str:
        """The inputs that differ (with their units) and the results, one
        column a vehicle; a long label is shown by its short form (see
        :func:`_heads`), with a key."""
        labels = self.labels
        heads = _heads(labels)
        key = [f"{h}: {label}" for h, label in zip(heads, labels) if h != label]
        rows = [("input", *heads)]
        if self.differences:
            for name, values in self.differences.items():
                rows.append((f"{name} [{field_unit(name)}]",
                             *(_text(values[label]) for label in labels)))
        else:
            rows.append(("(all inputs the same)", *("" for _ in labels)))

        def ratio_rows(title, ratios, runs):
            rows.append(None)
            rows.append((title, *("" for _ in labels)))
            rows.append(("  gearbox ratio [-]", *(_fixed(r, 4) for r in ratios)))
            for name, unit in COMPARE_FIGURES:
                unit_text = "" if name == "wheel_slip" else f" [{unit}]"
                rows.append((f"  {name.replace('_', ' ')}{unit_text}",
                             *(_fixed(_figures(run).get(name), COMPARE_DECIMALS[name])
                               for run in runs)))

        rows.append(None)
        rows.append(("analytic ratio, eq 8 [-]", *(_fixed(e.analytic_ratio, 4)
                                                   for e in self.entries)))
        ratio_rows("at the traction-limited ratio",
                   [e.traction.ratio if e.traction.found else None for e in self.entries],
                   [e.at_traction_limit for e in self.entries])
        unfound = [e for e in self.entries if not e.traction.found]
        if unfound:
            rows.append(("  (none found)", *(_traction_status_text(e.traction)
                                             if not e.traction.found else ""
                                             for e in self.entries)))
        rows.append(None)
        rows.append(("at the least-time ratio", *("" for _ in labels)))
        rows.append(("  gearbox ratio [-]", *(_fixed(e.minimum.ratio if e.minimum else None, 4)
                                              for e in self.entries)))
        rows.append(("  traversal time [s]",
                     *(_fixed(e.minimum.traversal_time if e.minimum else None, 4)
                       for e in self.entries)))
        rows.append(("  wheel slip", *(_text(e.minimum.wheel_slip) if e.minimum else "-"
                                       for e in self.entries)))
        title = ("at --ratio" if self.gearbox_ratio is not None
                 else "at each vehicle's own gearbox_ratio")
        ratio_rows(title, [e.named_ratio for e in self.entries],
                   [e.at_named_ratio for e in self.entries])
        real = [r for r in rows if r is not None]
        widths = [max(len(str(r[i])) for r in real) for i in range(len(labels) + 1)]
        out = key + [""] if key else []
        for r in rows:
            if r is None:
                out.append("")
                continue
            out.append("  ".join([str(r[0]).ljust(widths[0])]
                                 + [str(c).rjust(w) for c, w in zip(r[1:], widths[1:])]).rstrip())
        return "\n".join(out)

    def plot(self, **kwargs):
        """Draw with :func:`cvtsim.viz.plots.plot_compare`; returns the Figure."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_compare(self, **kwargs))


#: A label longer than this is shown by a short form in :meth:`CompareResult.text_table`.
COMPARE_LABEL_WIDTH = 14


def _heads(labels) -> list[str]:
    """The column heads of ``labels``: a label of at most
    :data:`COMPARE_LABEL_WIDTH` characters as it is; a longer one by the
    word in the parentheses that end it, if short and no other head's (a
    built-in's name ends with its own, "... (reference)"); else a letter.

    >>> _heads(["heavy", "Verulkar et al. 2018 SAE Baja car (reference)", "a long name here"])
    ['heavy', 'reference', 'C']
    """
    def short(label):
        found = re.search(r"\(([^()]+)\)\s*$", label)
        return found.group(1).strip() if found else ""

    heads = [label if len(label) <= COMPARE_LABEL_WIDTH else short(label) for label in labels]
    for k, head in enumerate(heads):
        if not head or len(head) > COMPARE_LABEL_WIDTH or heads.count(head) > 1 \
                or (head != labels[k] and head in labels):
            heads[k] = chr(ord("A") + k) if k < 26 else f"#{k + 1}"
    return heads
#: Decimals of each figure in :meth:`CompareResult.text_table` (a column's digits line up).
COMPARE_DECIMALS = {"traversal_time": 4, "speed_at_distance": 3, "top_speed": 3,
                    "time_to_top_speed": 3, "distance_to_top_speed": 2, "wheel_slip": 0,
                    "slip_time": 3}
#: Why there is no traction-limited ratio, in words.
TRACTION_STATUS_TEXT = {NEVER_SLIPS: "never slips", SLIPS_AT_EVERY_RATIO: "always slips",
                        CANNOT_START_AT_ANY_RATIO: "cannot start"}


def _traction_status_text(traction: TractionLimit) -> str:
    """Why there is no traction-limited ratio, in a word or two: a car that
    cannot start at the highest ratio without slip says so."""
    if traction.run is not None and traction.run.status == "cannot_start":
        return "cannot start"
    return TRACTION_STATUS_TEXT.get(traction.status, traction.status)


def compare(vehicles, gearbox_ratio: float | None = None,
            solver: str | None = None) -> CompareResult:
    """Each ``(label, Vehicle, RunSettings)`` of ``vehicles`` at its own
    traction-limited ratio and at ``gearbox_ratio`` (each vehicle's own
    ``gearbox_ratio`` input when None), and which inputs differ."""
    vehicles = list(vehicles)
    if len(vehicles) < 1:
        raise ParameterError("vehicles", vehicles, "give at least one vehicle to compare")
    if gearbox_ratio is not None:
        if (isinstance(gearbox_ratio, bool) or not isinstance(gearbox_ratio, (int, float))
                or not math.isfinite(gearbox_ratio) or gearbox_ratio <= 0):
            raise ParameterError("gearbox_ratio", gearbox_ratio, "must be a positive number")
        gearbox_ratio = float(gearbox_ratio)
    solver = solver or default_solver()
    seen = set()
    entries = []
    for item in vehicles:
        try:
            label, vehicle, settings = item
        except (TypeError, ValueError):
            raise ParameterError("vehicles", item,
                                 "each entry must be (label, Vehicle, RunSettings)") from None
        if not isinstance(vehicle, Vehicle):
            raise ParameterError("vehicles", label, "the second item must be a Vehicle")
        if settings is not None and not isinstance(settings, RunSettings):
            raise ParameterError("vehicles", label, "the third item must be a RunSettings or "
                                 "None (a ratio for all goes in gearbox_ratio=)")
        settings = settings or RunSettings()
        label = str(label)
        if label in seen:
            raise ParameterError("vehicles", label, "labels must be unique")
        seen.add(label)
        traction = traction_limited_ratio(vehicle, settings, solver)
        named = vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio
        at_named = simulate(vehicle, named, settings, solver)
        minimum = min_time_ratio(vehicle, settings, solver, traction=traction)
        entries.append(CompareEntry(label, vehicle, settings, analytic_ratio(vehicle),
                                    traction, named, traction.run if traction.found else None,
                                    at_named, minimum))
    return CompareResult(tuple(entries), _differences(entries), gearbox_ratio, solver)


def _inputs(entry: CompareEntry) -> dict:
    out = dict(entry.vehicle.to_dict())
    for f in fields(entry.settings):
        out[f.name] = getattr(entry.settings, f.name)
    return out


def _differences(entries) -> dict:
    inputs = [(e.label, _inputs(e)) for e in entries]
    if len(inputs) < 2:
        return {}
    out = {}
    for name in inputs[0][1]:
        values = [d.get(name) for _, d in inputs]
        if any(v != values[0] for v in values[1:]):
            out[name] = {label: d.get(name) for label, d in inputs}
    return out


def _figures(run: RunResult | None) -> dict:
    if run is None:
        return {}
    return {name: getattr(run, name) for name, _ in COMPARE_FIGURES}


def _fixed(value, decimals: int) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{decimals}f}"


def _text(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"  # an input as given, to six digits (0.00485, 226.8, 1e-05)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)

