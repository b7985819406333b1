"""Samples of the uncertain inputs (:class:`cvtsim.io.uncertainfile.Uncertainty`):
points of the unit hypercube (scrambled Sobol' or a Latin hypercube, from
:mod:`scipy.stats.qmc`), given the rank correlations asked for (Iman and
Conover, 1982), and mapped through each input's truncated inverse CDF.

>>> from cvtsim.io.uncertainfile import UncertainInput
>>> mu = UncertainInput("static_friction", "uniform", (0.8, 1.0), 0.0, 10.0)
>>> round(float(inverse_cdf(mu, np.array([0.25]))[0]), 12)
0.85
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats
from scipy.stats import qmc

#: How far inside (0, 1) a point of the hypercube is kept, so that a
#: truncated distribution never gives its open end (zero mass, say).
EDGE = 1e-12


def frozen(inp):
    """The scipy distribution of ``inp`` before truncation (None for a point:
    a spread of 0)."""
    p = inp.parameters
    if inp.spread == 0.0:
        return None
    if inp.distribution == "normal":
        return stats.norm(p[0], p[1])
    if inp.distribution == "uniform":
        return stats.uniform(p[0], p[1] - p[0])
    if inp.distribution == "triangular":
        a, c, b = p
        return stats.triang((c - a) / (b - a), loc=a, scale=b - a)
    # lognormal from its mean and standard deviation
    sigma2 = math.log1p((p[1] / p[0]) ** 2)
    return stats.lognorm(math.sqrt(sigma2), scale=p[0] / math.sqrt(1 + (p[1] / p[0]) ** 2))


def cdf(inp, x) -> np.ndarray:
    """The truncated distribution's CDF at ``x``."""
    dist = frozen(inp)
    x = np.asarray(x, dtype=float)
    if dist is None:
        return np.where(x >= inp.centre, 1.0, 0.0)
    lo, hi = dist.cdf(inp.low), dist.cdf(inp.high)
    return np.clip((dist.cdf(np.clip(x, inp.low, inp.high)) - lo) / (hi - lo), 0.0, 1.0)


def inverse_cdf(inp, u) -> np.ndarray:
    """The truncated distribution's quantiles at ``u`` (points of (0, 1))."""
    dist = frozen(inp)
    u = np.clip(np.asarray(u, dtype=float), EDGE, 1 - EDGE)
    if dist is None:
        return np.full(u.shape, inp.centre)
    lo, hi = dist.cdf(inp.low), dist.cdf(inp.high)
    return np.clip(dist.ppf(lo + u * (hi - lo)), inp.low, inp.high)


def unit_points(n: int, dimensions: int, sampling: str, seed: int) -> np.ndarray:
    """``n`` points of the unit hypercube: scrambled Sobol' (any ``n``: the
    first ``n`` of the next power of two) or a Latin hypercube, seeded."""
    rng = np.random.default_rng(seed)
    if sampling == "lhs":
        return qmc.LatinHypercube(d=dimensions, seed=rng).random(n)
    engine = qmc.Sobol(d=dimensions, scramble=True, seed=rng)
    return engine.random_base2(max(0, math.ceil(math.log2(max(n, 1)))))[:n]


def rank_correlate(points: np.ndarray, target: np.ndarray, seed: int) -> np.ndarray:
    """``points`` (n x d) with each column reordered so that their rank
    correlation is near ``target`` (d x d, positive definite): Iman and
    Conover's method. Each column keeps its values, so each input keeps its
    distribution exactly; only the pairing changes."""
    n, d = points.shape
    rng = np.random.default_rng(seed)
    scores = stats.norm.ppf(np.arange(1, n + 1) / (n + 1))
    table = np.stack([rng.permutation(scores) for _ in range(d)], axis=1)
    now = np.corrcoef(table, rowvar=False)
    t = table @ np.linalg.inv(np.linalg.cholesky(now)).T @ np.linalg.cholesky(target).T
    out = np.empty_like(points)
    for j in range(d):
        order = np.argsort(np.argsort(t[:, j]))
        out[:, j] = np.sort(points[:, j])[order]
    return out


def correlation_matrix(uncertainty) -> np.ndarray:
    """The rank correlations asked for, as a matrix over the inputs' order."""
    names = list(uncertainty.names)
    c = np.eye(len(names))
    for a, b, rho in uncertainty.correlation:
        i, j = names.index(a), names.index(b)
        c[i, j] = c[j, i] = rho
    return c


def draw(uncertainty, n: int | None = None) -> dict:
    """The samples: ``{input: array of n}`` (``n`` default ``uncertainty.samples``)."""
    from cvtsim.errors import ParameterError  # noqa: PLC0415

    n = uncertainty.samples if n is None else n
    points = unit_points(n, len(uncertainty.inputs), uncertainty.sampling, uncertainty.seed)
    if uncertainty.correlation and n > 2:
        target = correlation_matrix(uncertainty)
        if np.min(np.linalg.eigvalsh(target)) <= 0:
            raise ParameterError("correlation", uncertainty.correlation,
                                 "must form a positive definite correlation matrix")
        points = rank_correlate(points, target, uncertainty.seed + 1)
    return {inp.name: inverse_cdf(inp, points[:, k])
            for k, inp in enumerate(uncertainty.inputs)}


__all__ = ["cdf", "draw", "inverse_cdf", "rank_correlate", "unit_points"]
