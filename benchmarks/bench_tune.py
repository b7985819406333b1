"""Tuning studies: a study of 40,000 designs (200 gearbox ratios x 200 shift
speeds, acceleration + hill climb) and one of 1,000,000 designs over four
inputs (the same two events), each timed whole through :func:`cvtsim.analysis.tuning.tune.tune`
(the grid, one batch an event, then the refinement of the best cells), figures
beside their targets, met / NOT met (not a test).

    python benchmarks/bench_tune.py [--repeats 3] [--skip-million] [--car baja2025]

Medians of ``--repeats`` runs of the 40,000-design study (the million-design
study runs once); the machine's other load shows in them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from cvtsim.analysis.tuning import tune
from cvtsim.io.studyfile import parse_study

EVENTS = {"acceleration": {"weight": 75, "distance": "150 ft"},
          "hill_climb": {"weight": 75, "grade": "15 deg", "distance": "100 ft"}}


def study_40k(car):
    return parse_study({
        "vehicle": car,
        "inputs": {"gearbox_ratio": {"start": 5.0, "stop": 10.97, "step": 0.03,
                                     "resolution": 0.001},
                   "shift_speed": {"start": "2810 rpm", "stop": "3805 rpm", "step": "5 rpm",
                                   "resolution": "1 rpm"}},
        "constraints": {"no_wheel_slip": ["acceleration"]},
        "events": EVENTS,
    }, "<bench 40k>")


def study_1m(car):
    return parse_study({
        "vehicle": car,
        "inputs": {"gearbox_ratio": {"start": 5.0, "stop": 9.9, "step": 0.1,
                                     "resolution": 0.001},
                   "shift_speed": {"start": "2850 rpm", "stop": "3800 rpm", "step": "50 rpm",
                                   "resolution": "1 rpm"},
                   "engagement_speed": {"start": "2000 rpm", "stop": "2475 rpm",
                                        "step": "25 rpm", "resolution": "1 rpm"},
                   "cvt_low_ratio": {"start": 3.0, "stop": 3.98, "step": 0.02,
                                     "resolution": 0.001}},
        "constraints": {"no_wheel_slip": ["acceleration"]},
        "events": EVENTS,
    }, "<bench 1m>")


def timed(study):
    t0 = time.perf_counter()
    result = tune.tune(study)
    return time.perf_counter() - t0, result


def line(what, figure, target):
    met = "met" if figure <= target else "NOT met"
    print(f"{what:<58} {figure:8.2f} s   target <= {target:g} s   {met}")


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-million", action="store_true")
    parser.add_argument("--car", default="baja2025")
    args = parser.parse_args(argv)
    print(f"{args.car}: acceleration (150 ft) + hill climb (15 deg, 100 ft), "
          f"{os.cpu_count()} CPUs")
    study = study_40k(args.car)
    assert study.grid_size == 40_000, study.grid_size
    times, result = [], None
    for _ in range(args.repeats):
        t, result = timed(study)
        times.append(t)
    best = result.design(result.best)
    print(f"  40,000-design study: {len(result)} designs in all, best {best}, "
          f"score {result.score[result.best]:.3f}")
    line("200 ratios x 200 shift speeds, two events (median)", statistics.median(times), 2.0)
    if not args.skip_million:
        study = study_1m(args.car)
        assert study.grid_size == 1_000_000, study.grid_size
        t, result = timed(study)
        best = result.design(result.best)
        print(f"  1,000,000-design study: {len(result)} designs, "
              f"{int(result.feasible.sum())} feasible, best {best}")
        line("four inputs, 1,000,000 designs, two events", t, 60.0)


if __name__ == "__main__":
    main()
