"""Designs x samples under uncertainty: 1,000 gearbox ratios each run on
1,000 samples of the uncertain inputs (10^6 runs of the acceleration event,
the static friction, the mass and the rolling resistance uncertain),
reduced to each design's slip probability and time quantiles as the batch
goes (not a test; the figure beside its target, met / NOT met).

    python benchmarks/bench_uncertainty.py [--repeats 1] [--designs 1000] [--samples 1000]

Prints the median wall time of ``--repeats`` runs and the CPU time they
took (this process and its workers): on a shared machine the wall time
carries the others' load, the CPU time much less of it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from cvtsim.analysis.uncertainty.batch import EventCase, run_designs
from cvtsim.analysis.uncertainty.sampling import draw
from cvtsim.io.uncertainfile import parse_uncertain
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.params.vehicle import RunSettings

#: The target for 10^6 runs on a 2-core machine [s].
TARGET = 60.0


def cpu_seconds() -> float:
    """CPU time of this process and of its finished workers [s]."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--designs", type=int, default=1000)
    parser.add_argument("--samples", type=int, default=1000)
    args = parser.parse_args(argv)
    car = reference_vehicle()
    u = parse_uncertain({"samples": args.samples, "seed": 1,
                         "static_friction": {"normal": [0.9, 0.05]},
                         "mass": {"normal": ["226.8 kg", "5 kg"]},
                         "rolling_resistance_coefficient": {"uniform": [0.03, 0.05]}}, car)
    samples = draw(u)
    case = EventCase("acceleration", car, RunSettings())
    designs = {"gearbox_ratio": np.linspace(6.0, 10.0, args.designs)}
    runs = args.designs * args.samples
    walls, cpus = [], []
    for _ in range(args.repeats):
        c0, t0 = cpu_seconds(), time.perf_counter()
        stats = run_designs((case,), designs, samples)
        walls.append(time.perf_counter() - t0)
        cpus.append(cpu_seconds() - c0)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    p = stats.columns["acceleration_slip_probability"]
    print(f"{args.designs:,} designs x {args.samples:,} samples = {runs:,} runs "
          f"(acceleration; slip probability {p.min():.2f} to {p.max():.2f})")
    scaled = wall * 1e6 / runs
    verdict = "met" if scaled <= TARGET else "NOT met"
    print(f"  wall {wall:.1f} s (median of {args.repeats}), CPU {cpu:.1f} s; "
          f"{wall / runs * 1e6:.1f} us a run; for 10^6 runs {scaled:.1f} s "
          f"against {TARGET:g} s: {verdict}")


if __name__ == "__main__":
    main()
