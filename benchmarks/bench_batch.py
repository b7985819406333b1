"""Batches of designs: the cost per design from 1e3 to 1e6 designs, a grid
of shift speed x gearbox ratio, and the stepping sweep's peak memory (not a
test; figures beside their targets, met / NOT met).

    python benchmarks/bench_batch.py [--repeats 5] [--full]

``--full`` adds the 1e6-design batch (about half a minute) and runs the
stepping sweep over 10,000 ratios (ten times the default 1,000, which take
most of the two minutes the script needs without it); without it the
stepping sweep runs 1,000 ratios and its memory per design is printed.
Medians of ``--repeats`` runs, each after one untimed run of the same batch
(up to 1e5 designs); the machine's other load shows in them.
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


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--full", action="store_true")
    args = parser.parse_args(argv)
    car = reference_vehicle()
    checks = []

    sizes = [1_000, 10_000, 100_000] + ([1_000_000] if args.full else [])
    per = {}
    for n in sizes:
        ratios = np.linspace(6.0, 10.0, n)
        repeats = args.repeats if n <= 10_000 else 1
        per[n] = median_time(lambda: simulate_batch(car, ratios), repeats,
                             warmup=n <= 100_000) / n
        print(f"{n:>9,} ratios 6 to 10: {per[n] * 1e6:7.2f} us a design "
              f"({per[n] * n:.3f} s)")
    flat = max(per.values()) / min(per.values())
    checks.append(("time per design flat (max/min over sizes) <= 1.5",
                   f"{flat:.2f}", flat <= 1.5))
    t10k = per[10_000] * 10_000
    checks.append(("10,000 ratios in-process <= 0.2 s", f"{t10k:.3f} s", t10k <= 0.2))

    grid = {"shift_speed": np.linspace(3200.0, 3800.0, 100)[:, None],
            "gearbox_ratio": np.linspace(6.0, 10.0, 100)[None, :]}
    t_grid = median_time(lambda: simulate_batch(car, grid), args.repeats)
    print(f"shift_speed x gearbox_ratio, 100 x 100 designs: {t_grid:.3f} s")
    checks.append(("10,000-design shift_speed x ratio grid <= 0.3 s", f"{t_grid:.3f} s",
                   t_grid <= 0.3))

    n_step = 10_000 if args.full else 1_000
    peak, added = stepping_memory(n_step)
    small_peak, small_added = stepping_memory(100)
    growth = (added - small_added) / (n_step - 100) * 1e3  # kB a design
    print(f"stepping sweep, {n_step:,} ratios: peak {peak:.0f} MB (the sweep added "
          f"{added:.0f} MB; 100 ratios added {small_added:.0f} MB: "
          f"{growth:.2f} kB a further design)")
    if args.full:
        checks.append(("stepping sweep of 10,000 ratios, peak < 200 MB", f"{peak:.0f} MB",
                       peak < 200))
    else:
        projected = peak + growth * (10_000 - n_step) / 1e3
        checks.append(("stepping sweep of 10,000 ratios, peak < 200 MB (projected)",
                       f"{projected:.0f} MB", projected < 200))

    print("targets (issue 8), on this machine:")
    for name, figure, ok in checks:
        print(f"  {name:58s} {figure:>10s}   {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
