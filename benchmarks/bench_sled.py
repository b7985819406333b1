"""The batch sled pull (cvtsim.analysis.events.sled_batch.sled_pull_batch): 10,000 random designs
(gearbox ratio, starting pull and its growth per row) on the reference car
with the force check, and one design at a time by sled_pull for comparison
(not a test; the figure beside its target, met / NOT met).

    python benchmarks/bench_sled.py [--designs 10000] [--repeats 1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from cvtsim.analysis.events import sled, sled_batch
from cvtsim.io.vehiclefile import reference_vehicle

TARGET = 5.0  # s for 10,000 designs ("a few seconds")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    car = reference_vehicle().replace(traction_check="force")
    rng = np.random.default_rng(1)
    n = args.designs
    designs = {"gearbox_ratio": rng.uniform(6, 14, n),
               "hitch_force_growth": rng.uniform(10, 60, n),
               "hitch_force_longitudinal": rng.uniform(0, 400, n)}
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        batch = sled_batch.sled_pull_batch(car, designs)
        times.append(time.perf_counter() - t0)
    took = statistics.median(times)
    print(f"{n} designs: {took:.2f} s ({1e6 * took / n:.0f} us a design); "
          f"{int(batch.stalled.sum())} stalled, {int(batch.wheel_slip.sum())} slid")
    t0 = time.perf_counter()
    for i in range(5):
        row = {k: float(v[i]) for k, v in designs.items() if k != "gearbox_ratio"}
        sled.sled_pull(car.replace(**row), float(designs["gearbox_ratio"][i]))
    one = (time.perf_counter() - t0) / 5
    print(f"sled_pull, one design at a time: {one:.3f} s a design")
    scaled = took * 10_000 / n
    print(f"target: 10,000 designs in at most {TARGET:g} s: {scaled:.2f} s, "
          f"{'met' if scaled <= TARGET else 'NOT met'}")


if __name__ == "__main__":
    main()
