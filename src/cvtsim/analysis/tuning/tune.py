"""Tuning the drivetrain for the events a Baja car is scored on: a study
(:mod:`cvtsim.io.studyfile`) evaluated over the grid of all its design inputs'
combinations, one batch an event (:func:`cvtsim.simulate.simulate_batch`,
:func:`cvtsim.analysis.events.sled_batch.sled_pull_batch`), its best cells refined, and scored.

* Each event's metric: the acceleration's traversal time, the hill climb's
  time up the grade (a design that does not reach the distance scores no
  points there; ``hill_climb_distance`` says how far it got), the sled pull's
  distance pulled, the top speed.
* Points: each metric normalised as the study says (:data:`NORMALISATIONS`):
  ``"best"`` (the default) gives ``best / time`` or ``distance / best``, so the
  best design in the study takes the event's whole weight, as competition
  points read; ``"range"`` places it between the worst feasible design (0) and
  the best. The score is the weighted sum; an infeasible design (an input
  constraint broken, the tyres spinning where the study forbids it, or inputs
  no vehicle can have) has none.
* Refinement: from each of the best ``refine_cells`` grid designs, a bounded
  coordinate (compass) search over the inputs given as ranges: every input
  one step either way, all in one batch; the best move is taken, and when
  none scores better the steps halve, down to each input's resolution. The
  score is discontinuous where the tyres start to slip (and the best design
  often sits right there), so the search compares scores and needs no
  gradient; the points' references stay those of the grid while it runs.
  It stops at a design no neighbour one resolution away beats.
* The vehicle's current design is evaluated the same way (but run in every
  event even when it is infeasible, to be shown beside the best), and is one
  of the study's designs (so the best is never worse than it).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cvtsim.analysis.tuning.result import TuneResult
from cvtsim.analysis.tuning.scoring import (
    Evaluation,
    current_inputs,
    evaluate,
    grid_inputs,
    references,
    score,
)
from cvtsim.io.studyfile import Study

#: The most steps of the compass search from one cell.
MAX_REFINE_STEPS = 200
#: A move must beat the current score by this much (relative) to be taken:
#: well above the solvers' rounding (1e-12 s in a traversal time).
MIN_GAIN = 1e-9


def _snap(inp, value: float) -> float:
    """``value`` within the input's bounds, on its resolution's lattice from the low end."""
    value = min(max(value, inp.low), inp.high)
    k = round((value - inp.low) / inp.resolution)
    return float(f"{min(inp.low + k * inp.resolution, inp.high):.12g}")


def _refine(study, starts: list, refs, run, limit=MAX_REFINE_STEPS):
    """The compass search from each design of ``starts`` ({name: float}
    each), all in step, so that one batch an event holds every search's
    trial designs; ``run`` evaluates designs ({name: array}). Returns the
    evaluations it made."""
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
            _, s = score(study, ev, refs)
            for d, v in zip(new, s):
                seen[key(d)] = float(v) if np.isfinite(v) else -math.inf
        return [seen[key(d)] for d in designs]

    xs = []
    for start in starts:
        x = {i.name: float(start[i.name]) for i in study.inputs}
        x.update({i.name: _snap(i, x[i.name]) for i in movable})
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
                    y[i.name] = _snap(i, xs[c][i.name] + sign * hs[c][i.name])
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


def tune(study: Study, progress=None, workers=None, executor=None,
         screen: bool = True) -> "TuneResult":
    """Evaluate ``study``: its grid, the vehicle's current design, then the
    compass search from the best ``study.refine_cells`` grid designs; score
    every design and find the best and the Pareto front. ``progress(done,
    total)`` follows the grid's batches (the refinement's small batches
    follow them). ``screen=False`` runs the grid's infeasible designs in
    every event too (see :func:`evaluate`; for the maps: the same answer,
    slower)."""
    grid = evaluate(study, grid_inputs(study), progress, workers, executor, screen)
    current = evaluate(study, current_inputs(study), screen=False)  # every event shown
    both = Evaluation.concatenate([grid, current])
    refs = references(study, both)
    _, s = score(study, both, refs)
    parts, origin = [grid, current], ["grid"] * len(grid) + ["current"]
    order = [int(k) for k in np.argsort(-np.where(np.isfinite(s[:len(grid)]),
                                                  s[:len(grid)], -np.inf))
             if np.isfinite(s[k])][:study.refine_cells]
    starts = [{name: float(v[k]) for name, v in grid.inputs.items()} for k in order]
    for ev in _refine(study, starts, refs,
                      lambda d: evaluate(study, d, None, workers, executor)):
        parts.append(ev)
        origin += ["refined"] * len(ev)
    result = TuneResult.of(study, Evaluation.concatenate(parts), np.array(origin, dtype=object),
                           current=len(grid))
    hill = study.event("hill_climb")
    if hill is not None and hill.steepest_grade:
        result = dataclasses.replace(result, steepest_grades=result.steepest_grades_for(hill))
    return result


__all__ = ["TuneResult", "tune"]
