"""An independent reference for the root scanner of :mod:`cvtsim.model.limits`,
for the tests: 256 samples a phase and Brent's method (scipy) on the first
sign change, one design at a time (the first version's scanner)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from cvtsim.model import phases

SAMPLES = 256


def _phase_ranges(model):
    ve, vs1, vs2, vmax = (float(b) for b in model.boundaries)
    return ((0.0, ve), (ve, vs1), (vs1, vs2), (vs2, vmax))


def top_speed(model):
    """(speed, limit, finite) as :func:`cvtsim.model.limits.top_speed`."""
    for index, (lo, hi) in enumerate(_phase_ranges(model)):
        if hi <= lo:
            continue
        speeds = np.linspace(lo, hi, SAMPLES)
        values = phases.grip(model, index, speeds, margin=False)
        if values[0] <= 0.0:
            if index == 0 and lo == 0.0:
                return 0.0, "none", False
            return float(lo), "phase_boundary", True
        negative = np.nonzero(values <= 0.0)[0]
        if negative.size:
            k = negative[0]
            root = brentq(lambda x, i=index: float(phases.grip(model, i, x, margin=False)),
                          speeds[k - 1], speeds[k], xtol=1e-13, rtol=1e-15)
            return float(root), "resistance", False
    return float(model.boundaries[3]), "governor", True


def slip_onset(model):
    """The first speed where eq 15 exceeds eq 28 below the top speed, or None."""
    limit = top_speed(model)[0]
    for index, (lo, hi) in enumerate(_phase_ranges(model)):
        hi = min(hi, limit)
        if hi <= lo:
            break
        speeds = np.linspace(lo, hi, SAMPLES)
        margin = phases.grip(model, index, speeds)[1]
        positive = np.nonzero(margin > 0.0)[0]
        if positive.size:
            k = positive[0]
            if k == 0:
                return float(lo)
            return float(brentq(lambda x, i=index: float(phases.grip(model, i, x)[1]),
                                speeds[k - 1], speeds[k], xtol=1e-13, rtol=1e-15))
    return None
