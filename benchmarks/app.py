"""How long the app's server takes to answer a slider's move (issue 22,
item 3): the run within 100 ms, the ratio sweep within 300 ms, on a 2-core
machine, by the exact solver.

Each request goes to the app in-process (Starlette's TestClient), and its
server time is the one the server reports in its ``Server-Timing`` header
(reading the car, computing, writing the JSON). Every timed request is a
new design, so nothing is answered from the app's cache: a run at another
gearbox ratio each time, the sweep (80 ratios) and the optima for another
mass each time. The median is printed beside its target, with met / NOT
met; then the three optima (``cvtsim optimize``'s searches, drawn when they
come) and the sweep and optima on a ratio slider's move (the same car at
another ratio: from the cache), with no target of their own.

    python benchmarks/app.py            # N = 15, about 15 s
    python benchmarks/app.py -n 31
"""

from __future__ import annotations

import argparse
import statistics
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src"))

with warnings.catch_warnings():  # (Starlette's note on httpx's successor)
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

from cvtsim.app.compute import SWEEP_RATIOS  # noqa: E402
from cvtsim.app.server import create_app  # noqa: E402

#: The targets [ms] of a slider's move: the run, and the ratio sweep.
TARGETS = {"run": 100.0, "sweep": 300.0}


def server_ms(response) -> float:
    if response.status_code != 200:
        raise SystemExit(f"{response.url}: {response.status_code} {response.text[:200]}")
    timing = response.headers["Server-Timing"]
    return float(timing.split("dur=", 1)[1])


def timed(client, path: str, sets: list[dict]) -> list[float]:
    return [server_ms(client.post(path, json={"vehicle": {"builtin": "reference"}, "set": s}))
            for s in sets]


def verdict(value: float, target: float) -> str:
    return "met" if value <= target else "NOT met"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=15, help="requests of each kind (default 15)")
    n = parser.parse_args().n
    with TestClient(create_app()) as client:
        timed(client, "/api/run", [{}])  # the first request of each kind loads its modules
        timed(client, "/api/sweep", [{"mass": 200.0}])
        timed(client, "/api/optimum", [{"mass": 200.0}])
        ratios = [{"gearbox_ratio": 6.0 + 4.0 * k / n} for k in range(n)]
        masses = [{"mass": 220.0 + k} for k in range(n)]
        run = statistics.median(timed(client, "/api/run", ratios))
        sweep = statistics.median(timed(client, "/api/sweep", masses))
        optimum = statistics.median(timed(client, "/api/optimum", masses[: max(3, n // 3)]))
        moved = [{"mass": 220.0, "gearbox_ratio": 6.0 + k / n} for k in range(n)]
        cached = statistics.median(a + b for a, b in zip(timed(client, "/api/sweep", moved),
                                                          timed(client, "/api/optimum", moved)))
    print(f"the app's server time, median of {n} requests (exact solver, reference vehicle)")
    print(f"  run (a new gearbox ratio)            {run:8.1f} ms   target "
          f"{TARGETS['run']:.0f} ms   {verdict(run, TARGETS['run'])}")
    print(f"  sweep, {SWEEP_RATIOS} ratios (a new mass)       {sweep:8.1f} ms   target "
          f"{TARGETS['sweep']:.0f} ms   {verdict(sweep, TARGETS['sweep'])}")
    print(f"  the three optima (a new mass)        {optimum:8.1f} ms   (no target: drawn when "
          "they come)")
    print(f"  sweep and optima, the ratio moved    {cached:8.1f} ms   (no target: the app's "
          "cache)")


if __name__ == "__main__":
    main()
