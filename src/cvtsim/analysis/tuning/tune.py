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
from cvtsim.analysis.tuning.search import refine
from cvtsim.io.studyfile import Study


def tune(study: Study, progress=None, workers=None, executor=None,
         screen: bool = True) -> "TuneResult":
    """Evaluate ``study``: its grid, the vehicle's current design, then the
    compass search from the best ``study.refine_cells`` grid designs; score
    every design and find the best and the Pareto front. ``progress(done,
    total)`` follows the grid's batches (the refinement's small batches
    follow them). ``screen=False`` runs the grid's infeasible designs in
    every event too (see :func:`evaluate`; for the maps: the same answer,
    slower). A study with an ``[uncertain]`` table also gets its robust
    choice (:func:`cvtsim.analysis.tuning.robust.robust_tune`) in ``robust``."""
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
    for ev in refine(study, starts, refs,
                     lambda d: evaluate(study, d, None, workers, executor)):
        parts.append(ev)
        origin += ["refined"] * len(ev)
    result = TuneResult.of(study, Evaluation.concatenate(parts), np.array(origin, dtype=object),
                           current=len(grid))
    hill = study.event("hill_climb")
    if hill is not None and hill.steepest_grade:
        result = dataclasses.replace(result, steepest_grades=result.steepest_grades_for(hill))
    if study.uncertain is not None:
        from cvtsim.analysis.tuning.robust import robust_tune  # noqa: PLC0415

        result = dataclasses.replace(result, robust=robust_tune(study, result, workers,
                                                                executor))
    return result


__all__ = ["TuneResult", "tune"]
