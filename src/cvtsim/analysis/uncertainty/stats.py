"""The statistics of a design over its samples: a probability with its
confidence interval (Wilson's score interval, or Clopper and Pearson's exact
one), the figure reached on NN % of days (``pNN``), and one design's
reductions (:func:`reduce_rows`), computed from the samples of a chunk of
designs at a time.

>>> low, high = wilson(np.array([5]), np.array([100]), 0.95)
>>> round(float(low[0]), 4), round(float(high[0]), 4)
(0.0215, 0.1118)
"""

from __future__ import annotations

import numpy as np
from scipy import stats


def wilson(k, n, confidence: float):
    """Wilson's score interval of a probability seen ``k`` times in ``n``."""
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    z = stats.norm.ppf(0.5 + confidence / 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


def clopper_pearson(k, n, confidence: float):
    """Clopper and Pearson's exact interval of a probability seen ``k`` times in ``n``."""
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    alpha = 1 - confidence
    with np.errstate(invalid="ignore", divide="ignore"):
        low = np.where(k > 0, stats.beta.ppf(alpha / 2, k, n - k + 1), 0.0)
        high = np.where(k < n, stats.beta.ppf(1 - alpha / 2, k + 1, n - k), 1.0)
    return low, high


def interval(k, n, confidence: float, method: str = "wilson"):
    """A probability's interval by ``method`` ("wilson" or "clopper-pearson")."""
    return (clopper_pearson if method == "clopper-pearson" else wilson)(k, n, confidence)


def level_name(level: float) -> str:
    """``p90`` for 90 (percent)."""
    return f"p{level:g}"


def reached(values, level: float, larger_is_better: bool) -> np.ndarray:
    """Along the last axis, the figure reached (at least as good) on
    ``level`` % of the samples, NaN ones left out: the ``level``-th
    percentile of a time, the ``(100 - level)``-th of a distance or a score
    (a sample, never between two: the inverted CDF)."""
    q = (100 - level if larger_is_better else level) / 100
    values = np.asarray(values, dtype=float)
    out = np.full(values.shape[:-1], np.nan)
    some = np.any(~np.isnan(values), axis=-1)
    if np.any(some):
        out[some] = np.nanquantile(values[some], q, axis=-1, method="inverted_cdf")
    return out


def reduce_rows(metrics: dict, slips: dict, completed: dict, cannot_start: dict,
                valid: np.ndarray, larger: dict, score=None, *, levels=(10.0, 50.0, 90.0),
                confidence: float = 0.95, method: str = "wilson") -> dict:
    """The per-design statistics of a chunk of designs (rows) over their
    samples (columns): each event's slip probability and interval, the
    shares that cannot start and that do not finish, its metric's mean (over
    the runs that finished it) and ``pNN`` (a run that does not finish
    counts as the worst), and the score's mean and ``pNN``; ``valid``
    marks the samples that are a vehicle (the others are left out)."""
    n = valid.sum(axis=1)
    out = {"valid_samples": n.astype(float)}
    with np.errstate(invalid="ignore", divide="ignore"):
        for kind, metric in metrics.items():
            k = (slips[kind] & valid).sum(axis=1)
            low, high = interval(k, n, confidence, method)
            out[f"{kind}_slip_probability"] = k / n
            out[f"{kind}_slip_probability_low"] = low
            out[f"{kind}_slip_probability_high"] = high
            out[f"{kind}_cannot_start"] = (cannot_start[kind] & valid).sum(axis=1) / n
            done = completed[kind] & valid
            out[f"{kind}_not_completed"] = (valid & ~done).sum(axis=1) / n
            out[f"{kind}_mean"] = np.where(done, metric, 0.0).sum(axis=1) / done.sum(axis=1)
            worst = -np.inf if larger[kind] else np.inf
            ranked = np.where(valid, np.where(done, metric, worst), np.nan)
            for level in levels:
                out[f"{kind}_{level_name(level)}"] = reached(ranked, level, larger[kind])
        if score is not None:
            s = np.where(valid, score, np.nan)
            out["score_expected"] = np.where(n > 0, np.nansum(s, axis=1) / n, np.nan)
            for level in levels:
                out[f"score_{level_name(level)}"] = reached(s, level, True)
    return out


__all__ = ["clopper_pearson", "interval", "level_name", "reached", "reduce_rows", "wilson"]
