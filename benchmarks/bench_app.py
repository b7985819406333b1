"""How long the app's server takes to answer a slider's move (issue 22,
item 3): the run within 100 ms, the ratio sweep within 300 ms, on a 2-core
machine, by the exact solver.

Each request goes to the app in-process (Starlette's TestClient), and its
server time is the one the server reports in its ``Server-Timing`` header
(reading the car, computing, writing the JSON). Every timed request is a
new design, so nothing is answered from the app's cache: a run at another
gearbox ratio each time, the sweep (80 ratios) and the optima for another
mass each time; for the reference car and for baja2025 shifting along its
parts' curve. The median is printed beside its target, with met / NOT
met; then the three optima (``cvtsim optimize``'s searches, drawn when they
come) and the sweep and optima on a ratio slider's move (the same car at
another ratio: from the cache), with no target of their own.

    python benchmarks/bench_app.py            # N = 15, about 30 s
    python benchmarks/bench_app.py -n 31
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


#: The cars timed: the paper's, and a modern one shifting along its parts'
#: curve (the heavier work: eq R2's shift curve at every step).
CARS = (("reference", {}), ("baja2025, cvt_model = parts", {"cvt_model": "parts"}))


def timed(client, path: str, builtin: str, sets: list[dict]) -> list[float]:
    return [server_ms(client.post(path, json={"vehicle": {"builtin": builtin}, "set": s}))
            for s in sets]


def verdict(value: float, target: float) -> str:
    return "met" if value <= target else "NOT met"


def time_car(client, builtin: str, base: dict, n: int) -> dict:
    """The medians [ms] of one car's requests (see the module)."""
    first = {**base, "mass": 200.0}
    for path in ("/api/run", "/api/sweep", "/api/optimum"):  # each kind's modules loaded
        timed(client, path, builtin, [first])
    ratios = [{**base, "gearbox_ratio": 6.0 + 4.0 * k / n} for k in range(n)]
    masses = [{**base, "mass": 220.0 + k} for k in range(n)]
    moved = [{**base, "mass": 220.0, "gearbox_ratio": 6.0 + k / n} for k in range(n)]
    return {
        "run": statistics.median(timed(client, "/api/run", builtin, ratios)),
        "sweep": statistics.median(timed(client, "/api/sweep", builtin, masses)),
        "optimum": statistics.median(timed(client, "/api/optimum", builtin,
                                           masses[: max(3, n // 5)])),
        "cached": statistics.median(a + b for a, b in zip(
            timed(client, "/api/sweep", builtin, moved),
            timed(client, "/api/optimum", builtin, moved))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=15, help="requests of each kind (default 15)")
    n = parser.parse_args().n
    print(f"the app's server time, median of {n} requests (exact solver)")
    with TestClient(create_app()) as client:
        for label, base in CARS:
            builtin = label.split(",")[0]
            got = time_car(client, builtin, base, n)
            print(label)
            print(f"  run (a new gearbox ratio)            {got['run']:8.1f} ms   target "
                  f"{TARGETS['run']:.0f} ms   {verdict(got['run'], TARGETS['run'])}")
            print(f"  sweep, {SWEEP_RATIOS} ratios (a new mass)       {got['sweep']:8.1f} ms   "
                  f"target {TARGETS['sweep']:.0f} ms   {verdict(got['sweep'], TARGETS['sweep'])}")
            print(f"  the three optima (a new mass)        {got['optimum']:8.1f} ms   (no target: "
                  "drawn when they come)")
            print(f"  sweep and optima, the ratio moved    {got['cached']:8.1f} ms   (no target: "
                  "the app's cache)")


if __name__ == "__main__":
    main()
