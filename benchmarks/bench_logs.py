"""Time and peak memory of reading a 200 MB log, and of overlaying it on the
model (not a test).

    python benchmarks/bench_logs.py [--megabytes 200] [--read-only] [--keep FILE]

The log is a day of a logger left running: a synthetic pull of the reference
car (cvtsim.analysis.calibration.synthetic, 6 s at 50 Hz: GPS speed, wheel
speed, engine speed), then the car held at its top speed, noised, at 50 Hz
until the file is ``--megabytes`` long (about 8 million rows, 46 hours, for
200 MB). Each step runs in a fresh Python process, which reports its own
time and peak resident memory: reading the log (``read_log``), then
``compare_log`` of the reference car against it (the run found in the log
is the whole day: the model's run must be sized to the pull, not the log).
Prints each beside its target, met or NOT met.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

#: Targets for a 200 MB log (scaled with --megabytes): seconds, and peak
#: resident memory in MB (the reader keeps about 8 bytes a wanted cell).
TARGETS = {"read_log": (40.0, 800.0), "compare_log": (90.0, 1600.0)}

_CHILD = """
import json, resource, sys, time, warnings
t0 = time.perf_counter()
from cvtsim.io.logs import read_log
log = read_log(sys.argv[1])
out = {{"rows": int(len(log.time("engine_speed_rpm"))), "duration": log.duration}}
if {compare}:
    from cvtsim.analysis.calibration.overlay import compare_log
    from cvtsim.io.vehiclefile import reference_vehicle
    overlay = compare_log(reference_vehicle(), log).overlays[0]
    out["rms_speed_error"] = overlay.rms_speed_error
out["seconds"] = time.perf_counter() - t0
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def write_log(path: str, megabytes: float) -> int:
    """A pull, then the car at its top speed until the file is ``megabytes``
    long; returns its size in bytes."""
    from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
    from cvtsim.io.vehiclefile import reference_vehicle

    samples = synthetic_samples(reference_vehicle(), duration=6.0, seed=1, gaps=0)
    rng = np.random.default_rng(1)
    with open(path, "w") as handle:
        handle.write(format_log(samples))
        t_last = samples["time"][-1]
        top = (samples["speed"][-5:].mean(), samples["wheel_speed_rpm"][-5:].mean(),
               samples["engine_speed_rpm"][-5:].mean())
        limit = megabytes * 1e6
        chunk = 100_000
        while handle.tell() < limit:
            t = t_last + 0.02 * np.arange(1, chunk + 1)
            t_last = t[-1]
            speed = (top[0] + rng.normal(0, 0.1, chunk)) / 0.44704
            wheel = np.round(top[1] + rng.normal(0, 2.0, chunk))
            engine = np.round((top[2] + rng.normal(0, 40.0, chunk)) / 60) * 60
            handle.write("".join(f"{a * 1000:.0f},{b:.6g},{c:.6g},{d:.6g}\n"
                                 for a, b, c, d in zip(t, speed, wheel, engine)))
    return os.path.getsize(path)


def measure(path: str, compare: bool) -> dict:
    code = _CHILD.format(compare=compare)
    done = subprocess.run([sys.executable, "-c", code, path], check=True, capture_output=True,
                          text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--megabytes", type=float, default=200.0)
    parser.add_argument("--read-only", action="store_true", help="time the reading only")
    parser.add_argument("--keep", default=None, metavar="FILE",
                        help="write the log to FILE and keep it (default: a temporary file)")
    args = parser.parse_args()
    path = args.keep or tempfile.mkstemp(suffix=".csv")[1]
    try:
        size = write_log(path, args.megabytes)
        scale = size / 200e6
        print(f"log: {size / 1e6:.0f} MB")
        for step in ("read_log",) if args.read_only else ("read_log", "compare_log"):
            result = measure(path, step == "compare_log")
            seconds, peak = TARGETS[step]
            seconds, peak = seconds * scale, peak * max(scale, 0.25)
            ok = result["seconds"] <= seconds and result["peak_mb"] <= peak
            print(f"  {step:12s} {result['rows']:>9d} rows, run {result['duration']:9.0f} s:  "
                  f"{result['seconds']:6.1f} s (target {seconds:.0f} s), peak "
                  f"{result['peak_mb']:6.0f} MB (target {peak:.0f} MB)   "
                  f"{'met' if ok else 'NOT met'}")
    finally:
        if args.keep is None:
            os.unlink(path)


if __name__ == "__main__":
    main()
