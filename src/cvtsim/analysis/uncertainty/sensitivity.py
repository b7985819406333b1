"""Global sensitivity: Sobol' first-order and total indices of each output
to each uncertain input (Saltelli's sampling and Jansen's estimators, by
SALib: ``SALib.sample.sobol`` and ``SALib.analyze.sobol``), with their
bootstrap confidence intervals, and the inputs ranked by what they explain
("measure this first").

The indices take the inputs as independent (a rank correlation asked for
is not applied here): each is sampled on the unit interval and mapped
through its truncated inverse CDF (:func:`cvtsim.analysis.uncertainty.sampling.inverse_cdf`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.uncertainty.sampling import inverse_cdf


@dataclass(frozen=True)
class Sensitivity:
    """Each output's indices by input: ``indices[output][input] = {"S1":
    ..., "S1_conf": ..., "ST": ..., "ST_conf": ...}`` (the ``_conf`` the
    half-widths of their intervals), the base sample size and the runs."""

    inputs: tuple[str, ...]
    indices: dict
    base: int
    runs: int

    def ranking(self) -> list[tuple[str, float, str]]:
        """The inputs, most important first: ``(input, largest total index,
        the output it has it for)``."""
        out = []
        for name in self.inputs:
            best, where = -math.inf, ""
            for output, by_input in self.indices.items():
                st = by_input[name]["ST"]
                if st is not None and math.isfinite(st) and st > best:
                    best, where = st, output
            out.append((name, best if math.isfinite(best) else 0.0, where))
        return sorted(out, key=lambda t: -t[1])

    def measure_first(self) -> list[str]:
        """The inputs ranked, the one worth measuring first first."""
        return [name for name, _, _ in self.ranking()]

    def json_data(self) -> dict:
        return {"base_samples": self.base, "runs": self.runs, "indices": self.indices,
                "measure_first": [{"input": n, "total_index": st, "output": o}
                                  for n, st, o in self.ranking()]}


def saltelli_points(dimensions: int, base: int, seed: int) -> np.ndarray:
    """Saltelli's points of the unit hypercube, ``base * (dimensions + 2)``
    of them (``base`` a power of two: rounded up to one)."""
    from SALib.sample import sobol as sobol_sample  # noqa: PLC0415

    base = 2 ** max(1, math.ceil(math.log2(max(base, 2))))
    problem = {"num_vars": dimensions, "names": [f"x{k}" for k in range(dimensions)],
               "bounds": [[0.0, 1.0]] * dimensions}
    return sobol_sample.sample(problem, base, calc_second_order=False, scramble=True,
                               seed=seed)


def sobol_indices(fn, inputs, base: int = 128, seed: int = 0,
                  confidence: float = 0.95, resamples: int = 200) -> Sensitivity:
    """The Sobol' indices of each output of ``fn`` ({input: array} -> {output:
    array}) to the uncertain ``inputs``
    (:class:`cvtsim.io.uncertainfile.UncertainInput`), from ``base``
    Saltelli samples. An output that does not vary has indices of 0; NaN
    outputs (a run that could not be made) count as the output's worst."""
    from SALib.analyze import sobol as sobol_analyze  # noqa: PLC0415

    names = [i.name for i in inputs]
    points = saltelli_points(len(inputs), base, seed)
    x = {inp.name: inverse_cdf(inp, points[:, k]) for k, inp in enumerate(inputs)}
    outputs = fn(x)
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    indices = {}
    for output, y in outputs.items():
        y = np.asarray(y, dtype=float)
        finite = y[np.isfinite(y)]
        y = np.where(np.isfinite(y), y, finite.max() if finite.size else 0.0)
        if np.ptp(y) == 0:
            indices[output] = {n: {"S1": 0.0, "S1_conf": 0.0, "ST": 0.0, "ST_conf": 0.0}
                               for n in names}
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sobol_analyze.analyze(problem, y, calc_second_order=False,
                                        num_resamples=resamples, conf_level=confidence,
                                        seed=seed)
        indices[output] = {n: {key: float(res[key][k]) for key in
                               ("S1", "S1_conf", "ST", "ST_conf")}
                           for k, n in enumerate(names)}
    return Sensitivity(tuple(names), indices, len(points) // (len(names) + 2), len(points))


__all__ = ["Sensitivity", "saltelli_points", "sobol_indices"]
