"""How long the ``cvtsim`` command takes to answer, start-up included.

Each command runs N times (default 7), each time in a fresh Python process,
as a user's script would call it; the script prints the median wall time
beside its target and met / NOT met: ``--help`` 0.2 s, ``run`` 0.4 s,
``optimize`` 0.6 s, and a 10,001-ratio ``sweep --json`` at most 0.3 s longer
than an 11-ratio one.

    python benchmarks/bench_startup.py            # N = 7
    python benchmarks/bench_startup.py -n 15

To see where the start-up time goes: ``python -X importtime -m cvtsim run``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

SRC = Path(__file__).resolve().parent.parent / "src"

#: (what, arguments, target [s]); None: no target of its own.
COMMANDS = (
    ("cvtsim --help", ["--help"], 0.2),
    ("cvtsim run (reference vehicle)", ["run"], 0.4),
    ("cvtsim optimize", ["optimize"], 0.6),
    ("cvtsim sweep --ratios 6:6.01:0.001 --json (11 ratios)",
     ["sweep", "--ratios", "6:6.01:0.001", "--json"], None),
    ("cvtsim sweep --ratios 6:10:0.0004 --json (10,001 ratios)",
     ["sweep", "--ratios", "6:10:0.0004", "--json"], None),
)
#: The 10,001-ratio sweep may take at most this much longer than the 11-ratio one.
SWEEP_EXTRA_TARGET = 0.3


def wall_times(args: list[str], n: int) -> list[float]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    times = []
    for _ in range(n):
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "cvtsim", *args], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        times.append(time.perf_counter() - start)
        if done.returncode != 0:
            raise SystemExit(f"cvtsim {' '.join(args)} failed: {done.stderr.strip()}")
    return times


def verdict(value: float, target: float) -> str:
    return "met" if value <= target else "NOT met"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=7, help="runs of each command (default 7)")
    n = parser.parse_args().n
    print(f"median wall time of {n} runs, each in a fresh process ({sys.executable})\n")
    medians = {}
    for what, args, target in COMMANDS:
        median = statistics.median(wall_times(args, n))
        medians[what] = median
        goal = f"target {target:.2f} s  {verdict(median, target)}" if target else ""
        print(f"{what:<58} {median:6.3f} s   {goal}")
    extra = medians[COMMANDS[4][0]] - medians[COMMANDS[3][0]]
    print(f"{'10,001 ratios against 11: extra time':<58} {extra:6.3f} s   "
          f"target {SWEEP_EXTRA_TARGET:.2f} s  {verdict(extra, SWEEP_EXTRA_TARGET)}")


if __name__ == "__main__":
    main()
