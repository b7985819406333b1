"""The result of :func:`cvtsim.analysis.uncertainty.risk.risk`: one design's
slip probability, time distribution and sensitivity, exported through the
one export layer (:class:`cvtsim.results.export.Exportable`) and drawn by
:mod:`cvtsim.viz.uncertainty_plots`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cvtsim.analysis.uncertainty.stats import level_name
from cvtsim.errors import ParameterError
from cvtsim.params.fields import field_info
from cvtsim.results.export import Column, Exportable, flag_cell


def distributions_data(uncertainty) -> dict:
    """The uncertain inputs as JSON: each one's distribution, parameters,
    unit and the interval it is truncated to."""
    return {i.name: {"distribution": i.distribution, "parameters": list(i.parameters),
                     "unit": field_info(i.name).unit, "low": i.low, "high": i.high}
            for i in uncertainty.inputs}


@dataclass(frozen=True)
class RiskResult(Exportable):
    """One design over the samples: ``stats`` (the per-design statistics of
    :func:`cvtsim.analysis.uncertainty.stats.reduce_rows`, event
    ``acceleration``), each sample's inputs and figures (``runs``), the
    histogram of the traversal time, and the Sobol' indices (None if not asked)."""

    name: str
    gearbox_ratio: float
    uncertainty: object
    samples: dict
    stats: dict
    runs: dict
    counts: np.ndarray
    edges: np.ndarray
    sensitivity: object = None
    event: str = field(default="acceleration")

    @property
    def slip_probability(self) -> float:
        return self.stats[f"{self.event}_slip_probability"]

    @property
    def slip_interval(self) -> tuple[float, float]:
        e = self.event
        return (self.stats[f"{e}_slip_probability_low"],
                self.stats[f"{e}_slip_probability_high"])

    def time_reached(self, level: float) -> float:
        """The traversal time reached on ``level`` % of days (a quantile asked for)."""
        return self.stats[f"{self.event}_{level_name(level)}"]

    def json_data(self) -> dict:
        u, e = self.uncertainty, self.event
        low, high = self.slip_interval
        time = {"unit": "s", "mean": self.stats[f"{e}_mean"]}
        time.update({level_name(q): self.time_reached(q) for q in u.quantiles})
        time["histogram"] = {"counts": [int(c) for c in self.counts],
                             "edges": [float(x) for x in self.edges]}
        return {
            "vehicle": self.name, "gearbox_ratio": self.gearbox_ratio, "event": e,
            "samples": u.samples, "valid_samples": int(self.stats["valid_samples"]),
            "sampling": u.sampling, "seed": u.seed, "inputs": distributions_data(u),
            "correlation": [list(c) for c in u.correlation],
            "slip_probability": {"value": self.slip_probability, "low": low, "high": high,
                                 "confidence": u.confidence, "interval": u.interval},
            "cannot_start": self.stats[f"{e}_cannot_start"],
            "not_completed": self.stats[f"{e}_not_completed"],
            "traversal_time": time,
            "sensitivity": None if self.sensitivity is None else self.sensitivity.json_data(),
        }

    def table(self) -> list[Column]:
        """One row a sample: its inputs, the traversal time, the slip flag,
        whether it finished and whether it is a vehicle at all."""
        cols = [Column(name, field_info(name).unit, values)
                for name, values in self.samples.items()]
        valid = self.runs["valid"]
        time = np.where(valid & self.runs["completed"], self.runs["traversal_time"], np.nan)
        cols += [Column("traversal_time", "s", time),
                 Column("wheel_slip", None, self.runs["wheel_slip"] & valid, flag_cell),
                 Column("completed", None, self.runs["completed"] & valid, flag_cell),
                 Column("valid", None, valid, flag_cell)]
        return cols

    def distribution_data(self) -> dict:
        """The time histogram and its quantiles, for the figure."""
        levels = {level_name(q): self.time_reached(q) for q in self.uncertainty.quantiles}
        return {"series": [(f"ratio {self.gearbox_ratio:.4f}", self.counts, self.edges,
                            levels)],
                "title": f"{self.name}: traversal time over {self.uncertainty.samples} "
                         f"samples; slip on {100 * self.slip_probability:.1f} %"}

    def plot(self, kind: str = "distribution"):
        """A matplotlib Figure: ``"distribution"`` (the time histogram) or
        ``"sensitivity"`` (the Sobol' indices' bars)."""
        from cvtsim.viz import uncertainty_plots  # noqa: PLC0415

        if kind == "distribution":
            return uncertainty_plots.plot_time_distributions(self.distribution_data())
        if kind == "sensitivity" and self.sensitivity is not None:
            return uncertainty_plots.plot_sensitivity(sensitivity_data(self.sensitivity))
        raise ParameterError("kind", kind, "must be distribution or sensitivity (the "
                             "latter when the indices were computed)")


def sensitivity_data(sensitivity) -> dict:
    """The Sobol' indices as the bar figure draws them."""
    return {"inputs": list(sensitivity.inputs),
            "outputs": {out: {"S1": [v[n]["S1"] for n in sensitivity.inputs],
                              "ST": [v[n]["ST"] for n in sensitivity.inputs],
                              "ST_conf": [v[n]["ST_conf"] for n in sensitivity.inputs]}
                        for out, v in sensitivity.indices.items()}}


def percent(p: float) -> str:
    """A probability as the text shows it: ``48 %``, ``4.7 %``, ``0 %``."""
    if p is None or not math.isfinite(p):
        return "-"
    value = 100 * p
    return f"{value:.0f} %" if value >= 10 or value == 0 else f"{value:.1f} %"


__all__ = ["RiskResult", "distributions_data", "percent", "sensitivity_data"]
