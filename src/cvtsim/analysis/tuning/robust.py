"""The robust choice of a study with an ``[uncertain]`` table: every
nominally feasible design run on every sample of the uncertain inputs in
each event (one batch, reduced as it goes:
:func:`cvtsim.analysis.uncertainty.batch.run_designs`), each sample scored
against the nominal study's references, the slip limits
(``max_slip_probability``) kept, the objective (the expected score, the
score reached on NN % of days, or the nominal score) maximised over them,
and the best of them refined by the study's compass search
(:func:`cvtsim.analysis.tuning.search.refine`) on the same samples.

The samples are the same for every design (common random numbers), so that
two designs differ by their design, not by their days.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.tuning.scoring import evaluate, event_settings, points, score
from cvtsim.analysis.tuning.search import refine
from cvtsim.analysis.uncertainty.batch import DesignStats, EventCase, run_designs
from cvtsim.analysis.uncertainty.risk import design_sensitivity
from cvtsim.analysis.uncertainty.sampling import draw
from cvtsim.analysis.uncertainty.stats import level_name

#: Bins of the time histograms of the nominal and the robust best.
BINS = 24


def cases_of(study) -> tuple[EventCase, ...]:
    """The study's events as the batch's cases."""
    out = []
    for e in study.events:
        fixed = ({k: v for k, v in e.road.items() if k != "grade"}
                 if e.kind == "sled_pull" else {})
        metric = "traversal_time" if e.metric == "time" else e.metric  # (the hill's)
        out.append(EventCase(e.kind, study.vehicle.replace(**e.road), event_settings(study, e),
                             metric, e.larger_is_better, e.kind == "sled_pull", fixed))
    return tuple(out)


def sample_scores(events, refs, normalisation, metrics, completed) -> np.ndarray:
    """Each run's score (designs x samples) against the nominal references."""
    return np.sum([e.weight * points(e, metrics[e.kind], completed[e.kind], refs[e.kind],
                                     normalisation) for e in events], axis=0)


@dataclass(frozen=True)
class RobustResult:
    """The designs evaluated over the samples: their ``inputs``, statistics
    (``stats.columns``), nominal feasibility and score, whether the slip
    limits hold (``feasible``), the ``objective``; the rows of the robust
    and the nominal best (None if none), each one's time samples in the
    first event, and the Sobol' indices at each (None if not asked)."""

    uncertainty: object
    inputs: dict
    stats: DesignStats
    nominal_score: np.ndarray
    feasible: np.ndarray
    objective: np.ndarray
    origin: np.ndarray
    best: int | None
    nominal_best: int | None
    limits: tuple
    runs: dict
    sensitivity: dict

    def __len__(self):
        return len(self.objective)

    def design(self, row: int) -> dict:
        return {k: float(v[row]) for k, v in self.inputs.items()}

    def row_summary(self, row: int) -> dict:
        """Design ``row``: its inputs, statistics, nominal score and objective."""
        return {"inputs": self.design(row), **self.stats.row(row),
                "nominal_score": float(self.nominal_score[row]),
                "objective": float(self.objective[row]), "feasible": bool(self.feasible[row])}

    def summary(self) -> dict:
        from cvtsim.analysis.uncertainty.result import distributions_data  # noqa: PLC0415

        u = self.uncertainty
        return {
            "samples": u.samples, "seed": u.seed, "sampling": u.sampling,
            "objective": u.objective, "quantiles": list(u.quantiles),
            "confidence": u.confidence, "interval": u.interval,
            "inputs": distributions_data(u), "correlation": [list(c) for c in u.correlation],
            "max_slip_probability": dict(self.limits), "designs": len(self),
            "feasible_designs": int(self.feasible.sum()),
            "nominal_best": None if self.nominal_best is None
            else self.row_summary(self.nominal_best),
            "robust_best": None if self.best is None else self.row_summary(self.best),
            "sensitivity": {k: v.json_data() for k, v in self.sensitivity.items()},
            "measure_first": self.measure_first(),
        }

    def measure_first(self) -> list[str]:
        """The uncertain inputs ranked at the robust best (else the nominal
        best): the one worth measuring first first."""
        for label in ("robust_best", "nominal_best"):
            if label in self.sensitivity:
                return self.sensitivity[label].measure_first()
        return []

    def headline(self, event) -> str | None:
        """``the nominal best 8.031 slips on 48 % of days; 7.620 slips on 5 %
        and costs 0.031 s`` (the first design input, ``event``'s mean metric)."""
        from cvtsim.analysis.uncertainty.result import percent  # noqa: PLC0415

        if self.best is None or self.nominal_best is None:
            return None
        name = next(iter(self.inputs))
        a, b = self.nominal_best, self.best
        p = self.stats.columns[f"{event.kind}_slip_probability"]
        m = self.stats.columns[f"{event.kind}_mean"]
        cost = (m[a] - m[b]) if event.larger_is_better else (m[b] - m[a])
        if a == b:
            return (f"the nominal best {self.inputs[name][a]:.4g} slips on {percent(p[a])} "
                    "of days, and is the robust best too")
        return (f"the nominal best {self.inputs[name][a]:.4g} slips on {percent(p[a])} of "
                f"days; {self.inputs[name][b]:.4g} slips on {percent(p[b])} and costs "
                f"{cost:.3g} {event.unit} ({event.kind}, mean {event.metric.replace('_', ' ')})")

    def distribution_data(self, event) -> dict:
        """The time histograms of the nominal and the robust best in ``event``."""
        series = []
        for label, row in (("nominal best", self.nominal_best), ("robust best", self.best)):
            values = self.runs.get(label)
            if row is None or values is None:
                continue
            finite = values[np.isfinite(values)]
            counts, edges = np.histogram(finite, bins=BINS) if finite.size else ([], [])
            levels = {level_name(q): self.stats.columns[f"{event.kind}_{level_name(q)}"][row]
                      for q in self.uncertainty.quantiles}
            series.append((f"{label} ({self.inputs[next(iter(self.inputs))][row]:.4g})",
                           counts, edges, levels))
        return {"series": series, "x_label": f"{event.kind.replace('_', ' ')}: "
                f"{event.metric.replace('_', ' ')} [{event.unit}]",
                "title": f"over {self.uncertainty.samples} samples"}


def robust_tune(study, result, workers=None, executor=None, progress=None) -> RobustResult:
    """The robust choice of ``study`` beside its nominal tuning ``result``
    (a :class:`~cvtsim.analysis.tuning.result.TuneResult`); see the module."""
    u = study.uncertain
    cases = cases_of(study)
    samples = draw(u)
    refs = result.references
    scorer = functools.partial(sample_scores, study.events, refs, study.normalisation)
    limits = study.constraints.max_slip_probability
    options = {"scorer": scorer, "levels": u.quantiles, "confidence": u.confidence,
               "method": u.interval, "executor": executor, "workers": workers}

    def objective_of(stats, nominal):
        level = u.objective_level
        value = (nominal if u.objective == "nominal" else stats.columns["score_expected"]
                 if level is None else stats.columns[f"score_{level_name(level)}"])
        ok = np.ones(len(value), bool)
        for kind, p in limits:
            ok &= stats.columns[f"{kind}_slip_probability"] <= p
        return ok, value

    rows = np.nonzero(result.feasible)[0]
    designs = {k: v[rows] for k, v in result.inputs.items()}
    stats = run_designs(cases, designs, samples, progress=progress, **options)
    nominal = result.score[rows]
    parts = [(stats, nominal, result.origin[rows].astype(object))]
    ok, value = objective_of(stats, nominal)
    order = np.nonzero(ok & np.isfinite(value))[0]
    if order.size and any(i.resolution is not None for i in study.inputs):
        start = int(order[np.argmax(value[order])])

        def run(d):
            ev = evaluate(study, d, None, workers, executor)
            return ev, run_designs(cases, d, samples, **options)

        def values(made):
            ev, st = made
            nom = score(study, ev, refs)[1]
            good, v = objective_of(st, nom)
            return np.where(ev.feasible & good, v, np.nan)

        for ev, st in refine(study, [{k: float(v[start]) for k, v in designs.items()}], refs,
                             run, values=values):
            keep = np.nonzero(ev.feasible)[0]
            if keep.size:
                sub = DesignStats({k: v[keep] for k, v in st.designs.items()},
                                  {k: v[keep] for k, v in st.columns.items()})
                parts.append((sub, score(study, ev, refs)[1][keep],
                              np.full(keep.size, "refined", dtype=object)))
    stats = DesignStats.concatenate([p[0] for p in parts])
    nominal = np.concatenate([p[1] for p in parts])
    origin = np.concatenate([p[2] for p in parts])
    ok, value = objective_of(stats, nominal)
    best = None
    if np.any(ok & np.isfinite(value)):
        best = int(np.nanargmax(np.where(ok, value, np.nan)))
    nominal_best = None
    if result.best is not None:
        target = result.design(result.best)
        match = np.all([stats.designs[k] == v for k, v in target.items()], axis=0)
        nominal_best = int(np.nonzero(match)[0][0]) if match.any() else None
    chosen = {label: row for label, row in (("nominal best", nominal_best),
                                            ("robust best", best)) if row is not None}
    runs, sensitivity = {}, {}
    first = study.events[0]
    for label, row in chosen.items():
        design = {k: float(v[row]) for k, v in stats.designs.items()}
        kept = run_designs(cases, {k: [v] for k, v in design.items()}, samples, keep=True,
                           **options)
        r = kept.runs
        runs[label] = np.where(r["valid"][0] & r["completed"][first.kind][0],
                               r["metric"][first.kind][0], np.nan)
        found = design_sensitivity(cases, design, u, executor, workers)
        if found is not None:
            sensitivity[label.replace(" ", "_")] = found
    return RobustResult(u, stats.designs, stats, nominal, ok, value, origin, best,
                        nominal_best, limits, runs, sensitivity)


__all__ = ["RobustResult", "cases_of", "robust_tune", "sample_scores"]
