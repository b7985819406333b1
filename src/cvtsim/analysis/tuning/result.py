"""The result of a tuning study (:func:`cvtsim.analysis.tuning.tune.tune`): every design's
inputs, each event's metric, slip flag and points, the score, the best and
current designs and the Pareto front; CSV and JSON export, and the data of
its figures (drawn by :mod:`cvtsim.viz.plots`)."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from dataclasses import dataclass, field

import numpy as np

from cvtsim.analysis.tuning.scoring import (
    Evaluation,
    event_settings,
    metric_name,
    pareto_front,
    references,
    score,
)
from cvtsim.errors import ParameterError
from cvtsim.io.files import write_or_return
from cvtsim.io.studyfile import Event, Study
from cvtsim.io.studyparts import design_vehicle, input_unit, shown_column, shown_value
from cvtsim.results.export import json_ready

#: The figures of a study's robust choice (see :meth:`TuneResult.robust_figure`).
ROBUST_FIGURES = ("slip_map", "robust_times", "sensitivity")


@dataclass(frozen=True)
class TuneResult:
    """A tuning study's every design: its inputs (name -> array, the vehicle
    file's units), each event's metric, slip flag and whether it finished,
    the points and score, whether it is feasible (and why not), where it
    came from (``origin``: "grid", "current", "refined"); the best design's
    row (None if no design is feasible), the current design's row, the
    Pareto front's rows (between the weighted events' points), each event's
    (best, worst) reference metric, and the steepest grades (best and current
    design) if the hill climb asks for them."""

    study: Study
    inputs: dict
    metrics: dict
    wheel_slip: dict
    completed: dict
    points: dict
    score: np.ndarray
    feasible: np.ndarray
    violation: np.ndarray
    origin: np.ndarray
    best: int | None
    current: int
    pareto: np.ndarray
    references: dict
    extras: dict = field(default_factory=dict)
    steepest_grades: dict = field(default_factory=dict)
    #: the robust choice (:class:`cvtsim.analysis.tuning.robust.RobustResult`)
    #: of a study with an ``[uncertain]`` table, else None
    robust: object = None

    @classmethod
    def of(cls, study: Study, ev: Evaluation, origin, current: int) -> "TuneResult":
        refs = references(study, ev)
        pts, s = score(study, ev, refs)
        best = int(np.nanargmax(s)) if np.isfinite(s).any() else None
        weighted = [e.kind for e in study.events if e.weight > 0]
        front = np.zeros(0, dtype=int)
        if weighted:
            front = pareto_front(np.stack([np.where(ev.feasible, pts[k], np.nan)
                                           for k in weighted], axis=1))
        return cls(study, ev.inputs, ev.metrics, ev.wheel_slip, ev.completed, pts, s,
                   ev.feasible, ev.violation, origin, best, current, front, refs, ev.extras)

    def __len__(self):
        return len(self.score)

    # -- designs -------------------------------------------------------------------------
    def design(self, row: int) -> dict:
        """The inputs of design ``row`` ({name: float})."""
        return {name: float(v[row]) for name, v in self.inputs.items()}

    def vehicle_of(self, row: int, event: Event | None = None):
        """The vehicle of design ``row`` (on ``event``'s road if given)."""
        return design_vehicle(self.study.vehicle, self.design(row),
                              **(event.road if event is not None else {}))

    def row_summary(self, row: int) -> dict:
        """Design ``row``: its inputs, each event's metric, slip flag and points, its score."""
        return {
            "inputs": {k: shown_value(k, v) for k, v in self.design(row).items()},
            "events": {e.kind: {e.metric: self.metrics[e.kind][row],
                                "wheel_slip": bool(self.wheel_slip[e.kind][row]),
                                "completed": bool(self.completed[e.kind][row]),
                                "points": self.points[e.kind][row]}
                       for e in self.study.events},
            "score": self.score[row], "feasible": bool(self.feasible[row]),
            "violation": self.violation[row], "origin": self.origin[row],
        }

    def rescore(self, **weights) -> "TuneResult":
        """The same designs scored with some events' weights changed
        (``rescore(sled_pull=150)``), the best and the front found again;
        nothing is simulated again, and nothing refined (nor the steepest grades)."""
        study = self.study.with_weights(**weights)
        ev = Evaluation(self.inputs, self.metrics, self.wheel_slip, self.completed,
                        self.extras, self.feasible, self.violation)
        return TuneResult.of(study, ev, self.origin, self.current)

    def steepest_grades_for(self, hill: Event) -> dict:
        from cvtsim.analysis.events.hill import steepest_grade  # noqa: PLC0415

        out = {}
        for label, row in (("best", self.best), ("current", self.current)):
            if row is None:
                continue
            design = self.design(row)
            ratio = design.pop("gearbox_ratio", None)
            car = design_vehicle(self.study.vehicle, design, grade=0.0,
                                 hitch_force_longitudinal=0.0, hitch_force_growth=0.0)
            climb = steepest_grade(car, ratio, event_settings(self.study, hill))
            out[label] = climb.grade
        return out

    # -- export --------------------------------------------------------------------------
    def columns(self) -> list[tuple[str, np.ndarray]]:
        """Every per-design column, ``(header, values)``, header ``name [unit]``."""
        cols = [(f"{name} [{input_unit(name)}]", shown_column(name, v))
                for name, v in self.inputs.items()]
        for e in self.study.events:
            cols.append((f"{metric_name(e)} [{e.unit}]", self.metrics[e.kind]))
            cols.append((f"{e.kind}_wheel_slip [-]", self.wheel_slip[e.kind]))
            cols.append((f"{e.kind}_points [-]", self.points[e.kind]))
        for name, v in self.extras.items():
            unit = "m" if name.endswith("distance") else "-"
            cols.append((f"{name} [{unit}]", v))
        cols += [("score [-]", self.score), ("feasible [-]", self.feasible),
                 ("origin [-]", self.origin), ("violation [-]", self.violation)]
        return cols

    def to_csv(self, path=None, *, overwrite: bool = False) -> str | None:
        """One row a design: its inputs, every event's metric, slip flag and
        points, the score, feasible, origin and why not feasible. Returns the
        text when ``path`` is None, else writes the file whole (an existing
        one only with ``overwrite=True``)."""
        cols = self.columns()
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow([h for h, _ in cols])
        cells = []
        for _, v in cols:
            v = np.asarray(v)
            if v.dtype == bool:
                cells.append(np.where(v, "true", "false"))
            elif v.dtype == object:
                cells.append(v.astype(str))
            else:
                cells.append(np.array([f"{x:.10g}" if math.isfinite(x) else "" for x in v],
                                      dtype=object))
        writer.writerows(zip(*cells))
        return write_or_return(buffer.getvalue(), path, overwrite)

    def summary(self) -> dict:
        s = self.study
        return json_ready({
            "study": s.name, "source": s.source, "vehicle": s.vehicle_name,
            "normalisation": s.normalisation,
            "inputs": {i.name: {"low": i.low, "high": i.high, "values": len(i.values),
                                "resolution": i.resolution, "unit": input_unit(i.name)}
                       for i in s.inputs},
            "events": {e.kind: {"weight": e.weight, "metric": e.metric, "unit": e.unit,
                                "distance": e.distance, "grade": e.grade,
                                "hitch_force_longitudinal": e.hitch_force_longitudinal,
                                "hitch_force_growth": e.hitch_force_growth,
                                "reference": dict(zip(("best", "worst"),
                                                      self.references[e.kind]))}
                       for e in s.events},
            "designs": len(self), "grid_designs": int(np.sum(self.origin == "grid")),
            "refined_designs": int(np.sum(self.origin == "refined")),
            "feasible_designs": int(np.sum(self.feasible)),
            "best": None if self.best is None else self.row_summary(self.best),
            "current": self.row_summary(self.current),
            "steepest_grade": self.steepest_grades or None,
            "pareto_front": [self.row_summary(int(r)) for r in self.pareto],
        } | ({} if self.robust is None else {"robust": self.robust.summary()}))

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent, allow_nan=False)

    # -- figures' data (drawn by cvtsim.viz.plots) ------------------------------------------------
    def map_data(self, x: str | None = None, y: str | None = None) -> dict:
        """Each event's metric and slip flag over the grid of two design
        inputs ``x`` and ``y`` (default: the first two ranges), the other
        inputs at the grid values nearest the best design's: ``{"x": values,
        "y": values, "metric": {event: (len(y), len(x)) array}, "slip":
        {...}, "feasible": array, "best": (x, y), "current": (x, y)}``."""
        ranged = [i for i in self.study.inputs if len(i.values) > 1]
        names = [i.name for i in ranged]
        x = x or (names[0] if names else None)
        y = y or next((n for n in names if n != x), None)
        if x is None or y is None or x not in names or y not in names or x == y:
            raise ParameterError("map", f"{x} x {y}", "needs two different design inputs "
                                 f"with several values each (the study's: {', '.join(names)})")
        grid = self.origin == "grid"
        anchor = self.best if self.best is not None else self.current
        keep = grid.copy()
        for i in self.study.inputs:
            if i.name in (x, y):
                continue
            values = np.asarray(i.values)
            near = values[np.argmin(np.abs(values - self.inputs[i.name][anchor]))]
            keep &= self.inputs[i.name] == near
        xs = np.asarray(self.study.inputs[names.index(x)].values)
        ys = np.asarray(self.study.inputs[names.index(y)].values)
        ix = np.searchsorted(xs, self.inputs[x][keep])
        iy = np.searchsorted(ys, self.inputs[y][keep])

        def grid_of(values, fill):
            out = np.full((ys.size, xs.size), fill, dtype=np.asarray(values).dtype)
            out[iy, ix] = np.asarray(values)[keep]
            return out
        return {
            "x": xs, "y": ys, "x_name": f"{x} [{input_unit(x)}]",
            "y_name": f"{y} [{input_unit(y)}]",
            "metric": {e.kind: grid_of(self.metrics[e.kind], np.nan) for e in self.study.events},
            "slip": {e.kind: grid_of(self.wheel_slip[e.kind], False) for e in self.study.events},
            "feasible": grid_of(self.feasible, False),
            "events": self.study.events,
            "best": None if self.best is None else (self.inputs[x][self.best],
                                                    self.inputs[y][self.best]),
            "current": (self.inputs[x][self.current], self.inputs[y][self.current]),
        }

    def event_runs(self) -> dict:
        """For each event, the best and the current design's runs: ``{event:
        [(label, RunResult or SledPull), ...]}``."""
        from cvtsim.analysis.events.sled import sled_pull  # noqa: PLC0415
        from cvtsim.simulate import simulate  # noqa: PLC0415

        out = {}
        rows = [("best", self.best), ("current", self.current)]
        for e in self.study.events:
            runs = []
            for label, row in rows:
                if row is None:
                    continue
                design = self.design(row)
                ratio = design.pop("gearbox_ratio", None)
                car = design_vehicle(self.study.vehicle, design, **e.road)
                settings = event_settings(self.study, e)
                if e.kind == "sled_pull":
                    runs.append((label, sled_pull(car, ratio, settings)))
                    continue
                if e.kind == "top_speed":  # far enough to show the top speed reached
                    reach = self.study.settings.distance
                    probe = simulate(car, ratio, settings)
                    if probe.distance_to_top_speed is not None:
                        reach = max(reach, 1.1 * probe.distance_to_top_speed)
                    settings = dataclasses.replace(settings, distance=reach)
                runs.append((label, simulate(car, ratio, settings)))
            out[e.kind] = runs
        return out

    def plot(self, kind: str = "map", **kwargs):
        """A figure of the study (a matplotlib Figure): ``"map"`` (each event's
        metric over two design inputs, slip hatched, the optimum marked;
        ``x=``, ``y=`` name them), ``"pareto"`` (the front between two events,
        ``events=(a, b)``) or ``"runs"`` (the best and current design's run in
        each event)."""
        from cvtsim.viz import plots  # noqa: PLC0415

        if kind == "map":
            return plots.figure_of(plots.plot_tune_map(self.map_data(**kwargs)))
        if kind == "pareto":
            return plots.figure_of(plots.plot_tune_pareto(self.pareto_data(**kwargs)))
        if kind == "runs":
            return plots.figure_of(plots.plot_tune_runs(self.event_runs()))
        if kind in ROBUST_FIGURES and self.robust is not None:
            return self.robust_figure(kind)
        raise ParameterError("kind", kind, "must be one of map, pareto, runs (and, with an "
                             f"[uncertain] table, {', '.join(ROBUST_FIGURES)})")

    def robust_figure(self, kind: str):
        """The robust choice's figures: ``"slip_map"``, ``"robust_times"`` or
        ``"sensitivity"`` (drawn by :mod:`cvtsim.viz.uncertainty_plots`)."""
        from cvtsim.analysis.uncertainty.result import sensitivity_data  # noqa: PLC0415
        from cvtsim.viz import uncertainty_plots  # noqa: PLC0415

        r = self.robust
        if kind == "slip_map":
            return uncertainty_plots.plot_slip_map(self.slip_map_data())
        if kind == "robust_times":
            return uncertainty_plots.plot_time_distributions(
                r.distribution_data(self.study.events[0]))
        if kind == "sensitivity" and r.sensitivity:
            label = "robust_best" if "robust_best" in r.sensitivity else "nominal_best"
            return uncertainty_plots.plot_sensitivity(sensitivity_data(r.sensitivity[label]))
        raise ParameterError("kind", kind, "no Sobol' indices were asked for "
                             "([uncertain] sensitivity = 0)")

    def slip_map_data(self) -> dict:
        """The slip probability over the grid's designs (the first limited
        event), the other inputs at the robust best's grid values: over the
        first two ranged inputs, or the first alone."""
        r = self.robust
        kind, limit = (r.limits[0] if r.limits else (self.study.events[0].kind, None))
        ranged = [i for i in self.study.inputs if len(i.values) > 1] or list(self.study.inputs)
        x = ranged[0]
        y = ranged[1] if len(ranged) > 1 else None
        grid = r.origin == "grid"
        p = r.stats.columns[f"{kind}_slip_probability"]
        anchor = r.best if r.best is not None else 0
        keep = grid.copy()
        for i in self.study.inputs:
            if i.name not in (x.name, getattr(y, "name", None)):
                values = np.asarray(i.values)
                keep &= r.inputs[i.name] == values[np.argmin(np.abs(values - r.inputs[i.name]
                                                                    [anchor]))]
        xs = np.asarray(x.values)
        ys = None if y is None else np.asarray(y.values)
        out = np.full(xs.size if y is None else (ys.size, xs.size), np.nan)
        ix = np.searchsorted(xs, r.inputs[x.name][keep])
        if y is None:
            out[ix] = p[keep]
        else:
            out[np.searchsorted(ys, r.inputs[y.name][keep]), ix] = p[keep]

        def at(row):
            if row is None:
                return None
            return ((r.inputs[x.name][row], p[row]) if y is None
                    else (r.inputs[x.name][row], r.inputs[y.name][row]))
        return {"x": xs, "y": ys, "x_name": f"{x.name} [{input_unit(x.name)}]",
                "y_name": None if y is None else f"{y.name} [{input_unit(y.name)}]",
                "probability": out, "limit": limit, "nominal": at(r.nominal_best),
                "robust": at(r.best),
                "title": f"{kind.replace('_', ' ')}: slip probability over "
                         f"{r.uncertainty.samples} samples"}

    def pareto_data(self, events=None) -> dict:
        """Two events' metrics over the feasible designs, the front's rows
        among them, the best and current design: for the Pareto figure."""
        weighted = [e for e in self.study.events if e.weight > 0]
        chosen = [self.study.event(k) for k in events] if events else weighted[:2]
        if len(chosen) < 2 or any(e is None for e in chosen):
            raise ParameterError("events", events, "needs two of the study's events")
        a, b = chosen
        return {"events": (a, b), "x": self.metrics[a.kind], "y": self.metrics[b.kind],
                "feasible": self.feasible, "front": self.pareto, "best": self.best,
                "current": self.current}


__all__ = ["TuneResult"]
