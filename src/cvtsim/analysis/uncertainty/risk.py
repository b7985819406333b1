"""One design's risk: the vehicle's straight-line run (the acceleration
event) on every sample of the uncertain inputs, its slip probability with
its interval, the distribution of its traversal time, and the Sobol'
indices of the time and of the slip to each input (:class:`RiskResult`).
"""

from __future__ import annotations

import numpy as np

from cvtsim.analysis.uncertainty.batch import EventCase, run_designs
from cvtsim.analysis.uncertainty.result import RiskResult
from cvtsim.analysis.uncertainty.sampling import draw
from cvtsim.analysis.uncertainty.sensitivity import sobol_indices

#: The event one design is run in.
RUN = "acceleration"


def case_of(vehicle, settings) -> EventCase:
    """The straight-line run as the batch's event."""
    return EventCase(RUN, vehicle, settings)


def outputs_of(stats_runs: dict, kind: str = RUN) -> dict:
    """The outputs the indices are of, from a one-design batch's runs: the
    time (NaN where it did not finish) and the slip (1 or 0)."""
    valid = stats_runs["valid"][0]
    time = np.where(stats_runs["completed"][kind][0] & valid, stats_runs["metric"][kind][0],
                    np.nan)
    return {f"{kind}_time": time,
            f"{kind}_wheel_slip": np.where(valid, stats_runs["slip"][kind][0], np.nan)
            .astype(float)}


def design_sensitivity(cases, design: dict, uncertainty, executor=None, workers=None):
    """The Sobol' indices of each event's time and slip at one ``design``
    (input -> float), or None when ``uncertainty.sensitivity`` is 0."""
    if uncertainty.sensitivity == 0:
        return None

    def outputs(x):
        stats = run_designs(cases, {k: [v] for k, v in design.items()}, x, keep=True,
                            executor=executor, workers=workers)
        out = {}
        for case in cases:
            out.update(outputs_of(stats.runs, case.kind))
        return out

    return sobol_indices(outputs, uncertainty.inputs, uncertainty.sensitivity,
                         uncertainty.seed, uncertainty.confidence)


def risk(vehicle, uncertainty, gearbox_ratio: float | None = None, settings=None, *,
         executor=None, workers: int | None = None, bins: int = 20,
         name: str = "") -> RiskResult:
    """The risk of ``vehicle`` at ``gearbox_ratio`` (its own by default) over
    the samples of ``uncertainty`` (:class:`cvtsim.io.uncertainfile.Uncertainty`):
    see :class:`RiskResult`."""
    from cvtsim.params.checks import check_gearbox_ratio  # noqa: PLC0415
    from cvtsim.params.vehicle import RunSettings  # noqa: PLC0415

    settings = RunSettings() if settings is None else settings
    ratio = vehicle.gearbox_ratio if gearbox_ratio is None else \
        check_gearbox_ratio(gearbox_ratio, vehicle)
    cases = (case_of(vehicle, settings),)
    samples = draw(uncertainty)
    design = {"gearbox_ratio": float(ratio)}
    stats = run_designs(cases, {"gearbox_ratio": [ratio]}, samples, keep=True,
                        levels=uncertainty.quantiles, confidence=uncertainty.confidence,
                        method=uncertainty.interval, executor=executor, workers=workers)
    time = outputs_of(stats.runs)[f"{RUN}_time"]
    finite = time[np.isfinite(time)]
    counts, edges = (np.histogram(finite, bins=bins) if finite.size
                     else (np.zeros(0, int), np.zeros(0)))
    sensitivity = design_sensitivity(cases, design, uncertainty, executor, workers)
    return RiskResult(name or "vehicle", float(ratio), uncertainty, samples, stats.row(0),
                      {k: v[0] for k, v in _flat(stats.runs).items()}, counts, edges,
                      sensitivity)


def _flat(runs) -> dict:
    return {"traversal_time": runs["metric"][RUN], "wheel_slip": runs["slip"][RUN],
            "completed": runs["completed"][RUN], "cannot_start": runs["cannot_start"][RUN],
            "valid": runs["valid"]}


__all__ = ["RiskResult", "design_sensitivity", "risk"]
