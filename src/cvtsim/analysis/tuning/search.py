"""The compass search of a tuning study: from each starting design, every
input given as a range one step either way, all in one batch; the best move
is taken, and when none is better the steps halve, down to each input's
resolution (see :mod:`cvtsim.analysis.tuning.tune`). What "better" means is
the caller's: the score by default, a robust objective for
:mod:`cvtsim.analysis.tuning.robust`."""

from __future__ import annotations

import math

import numpy as np

from cvtsim.analysis.tuning.scoring import score

#: The most steps of the compass search from one cell.
MAX_REFINE_STEPS = 200
#: A move must beat the current score by this much (relative) to be taken:
#: well above the solvers' rounding (1e-12 s in a traversal time).
MIN_GAIN = 1e-9


def snap(inp, value: float) -> float:
    """``value`` within the input's bounds, on its resolution's lattice from the low end."""
    value = min(max(value, inp.low), inp.high)
    k = round((value - inp.low) / inp.resolution)
    return float(f"{min(inp.low + k * inp.resolution, inp.high):.12g}")


def refine(study, starts: list, refs, run, limit=MAX_REFINE_STEPS, values=None):
    """The compass search from each design of ``starts`` ({name: float}
    each), all in step, so that one batch an event holds every search's
    trial designs; ``run`` evaluates designs ({name: array}); ``values(ev)``
    is each evaluated design's value, larger better and NaN where infeasible
    (default: its score, :func:`cvtsim.analysis.tuning.scoring.score`). Returns
    the evaluations it made."""
    movable = [i for i in study.inputs if i.resolution is not None and i.high > i.low]
    if not movable or not starts:
        return []
    made, seen = [], {}

    def key(x):
        return tuple(x[i.name] for i in study.inputs)

    def values_of(designs):
        new = list({key(d): d for d in designs if key(d) not in seen}.values())
        if new:
            ev = run({name: np.array([d[name] for d in new]) for name in new[0]})
            made.append(ev)
            s = score(study, ev, refs)[1] if values is None else values(ev)
            for d, v in zip(new, s):
                seen[key(d)] = float(v) if np.isfinite(v) else -math.inf
        return [seen[key(d)] for d in designs]

    xs = []
    for start in starts:
        x = {i.name: float(start[i.name]) for i in study.inputs}
        x.update({i.name: snap(i, x[i.name]) for i in movable})
        xs.append(x)
    hs = [{i.name: max(i.step / 2, i.resolution) for i in movable} for _ in xs]
    here = values_of(xs)
    active = list(range(len(xs)))
    for _ in range(limit):
        if not active:
            break
        trials, owner = [], []
        for c in active:
            for i in movable:
                for sign in (-1.0, 1.0):
                    y = dict(xs[c])
                    y[i.name] = snap(i, xs[c][i.name] + sign * hs[c][i.name])
                    if y[i.name] != xs[c][i.name]:
                        trials.append(y)
                        owner.append(c)
        scores = values_of(trials)
        still = []
        for c in active:
            own = [j for j, o in enumerate(owner) if o == c]
            j = max(own, key=lambda j: scores[j]) if own else None
            if j is not None and scores[j] > here[c] + MIN_GAIN * max(abs(here[c]), 1.0):
                xs[c], here[c] = trials[j], scores[j]
                still.append(c)
            elif any(hs[c][i.name] > i.resolution for i in movable):
                hs[c] = {i.name: max(hs[c][i.name] / 2, i.resolution) for i in movable}
                still.append(c)
        active = still
    return made


__all__ = ["MAX_REFINE_STEPS", "MIN_GAIN", "refine", "snap"]
