"""Batches of designs: a batch's fixed cost and its cost per design beyond
it, from 10,000 to 1,000,000 designs, in this process as the library runs
them; a grid of shift speed x gearbox ratio and the stepping sweep's peak
memory (not a test; each target's figure beside it, met / NOT met).

    python benchmarks/bench_batch.py [--repeats 5] [--quick] [--full]

The fixed cost is a batch's time as its number of designs goes to zero:
the intercept of a least-squares line through the medians of small batches
(2 to 1,000 designs; a batch of one runs on floats, not arrays). The cost
per design beyond it is (time - fixed cost) / designs at 1e4, 1e5 and 1e6
designs (``--quick``: without 1e6, about half a minute less). Medians of
``--repeats`` runs, each after one untimed run of the same batch (up to 1e5
designs; 1e6 runs once); the machine's other load shows in them. ``--full``
runs the stepping sweep over 10,000 ratios (ten times the default 1,000,
which take most of the time without it).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np

from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.simulate import simulate_batch


def median_time(fn, repeats, warmup=True):
    """The median wall time of ``repeats`` calls of ``fn``, after one untimed
    call with ``warmup`` (a process's first batch of a size pays for its
    memory, which a loop of them does not)."""
    if warmup:
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


STEPPING_MEMORY = """
import resource, sys, numpy as np
from cvtsim.simulate import simulate_batch
from cvtsim.io.vehiclefile import reference_vehicle
car = reference_vehicle()
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
simulate_batch(car, np.linspace(6.0, 10.0, int(sys.argv[1])), solver="stepping")
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(after / 1024, (after - before) / 1024)
"""


def stepping_memory(n):
    """Peak resident memory [MB] of a fresh process running a stepping sweep
    of ``n`` ratios, and how much of it the sweep added."""
    out = subprocess.run([sys.executable, "-c", STEPPING_MEMORY, str(n)], check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1])


#: The targets [s] and [ratio].
FIXED_COST_TARGET = 0.1
FLAT_TARGET = 1.5
SMALL = (2, 10, 30, 100, 300, 1000)


def fixed_cost(car, repeats):
    """The medians of small batches, and the intercept and slope of a
    least-squares line through them (time against designs)."""
    times = [median_time(lambda: simulate_batch(car, np.linspace(6.0, 10.0, n)), repeats)
             for n in SMALL]
    slope, intercept = np.polyfit(np.array(SMALL, dtype=float), np.array(times), 1)
    return times, float(intercept), float(slope)


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="without the 1e6-design batch")
    parser.add_argument("--full", action="store_true", help="a 10,000-ratio stepping sweep")
    args = parser.parse_args(argv)
    car = reference_vehicle()
    checks = []

    # First, while this process is small: a child's peak memory starts at its
    # parent's size at the fork.
    n_step = 10_000 if args.full else 1_000
    peak, added = stepping_memory(n_step)
    small_peak, small_added = stepping_memory(100)
    growth = (added - small_added) / (n_step - 100) * 1e3  # kB a design
    print(f"stepping sweep, {n_step:,} ratios: peak {peak:.0f} MB (the sweep added "
          f"{added:.0f} MB; 100 ratios added {small_added:.0f} MB: "
          f"{growth:.2f} kB a further design)")

    times, fixed, slope = fixed_cost(car, max(args.repeats, 7))
    print("small batches (ratios 6 to 10): " + ", ".join(
        f"{n:,}: {t * 1e3:.1f} ms" for n, t in zip(SMALL, times)))
    print(f"  least-squares line: {fixed * 1e3:.1f} ms + {slope * 1e6:.1f} us a design")
    checks.append((f"a batch's fixed cost <= {FIXED_COST_TARGET:g} s", f"{fixed:.3f} s",
                   fixed <= FIXED_COST_TARGET))

    sizes = [10_000, 100_000] + ([] if args.quick else [1_000_000])
    per = {}
    for n in sizes:
        ratios = np.linspace(6.0, 10.0, n)
        repeats = args.repeats if n <= 10_000 else 3 if n <= 100_000 else 1
        total = median_time(lambda: simulate_batch(car, ratios), repeats,
                            warmup=n <= 100_000)
        per[n] = (total - fixed) / n
        print(f"{n:>9,} ratios 6 to 10: {total:7.3f} s, {per[n] * 1e6:6.2f} us a design "
              "beyond the fixed cost")
    flat = max(per.values()) / min(per.values())
    span = f"{min(sizes):,} to {max(sizes):,}"
    checks.append((f"cost a design flat, {span} designs (max/min) <= {FLAT_TARGET:g}",
                   f"{flat:.2f}", flat <= FLAT_TARGET))

    grid = {"shift_speed": np.linspace(3200.0, 3800.0, 100)[:, None],
            "gearbox_ratio": np.linspace(6.0, 10.0, 100)[None, :]}
    t_grid = median_time(lambda: simulate_batch(car, grid), args.repeats)
    print(f"shift_speed x gearbox_ratio, 100 x 100 designs: {t_grid:.3f} s")

    print("targets, on this machine:")
    for name, figure, ok in checks:
        print(f"  {name:62s} {figure:>10s}   {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
