"""Time of a fit of four vehicle inputs to a logged run (not a test).

    python benchmarks/bench_fit.py [--repeats 3]

The log is synthetic (cvtsim.analysis.calibration.synthetic): the reference car at gearbox ratio
7.5 with six inputs moved from the reference file's values, 6 s of run at
50 Hz (GPS speed, wheel speed, engine speed at 60 rpm steps), noised, with
gaps and a random start. Four inputs are fitted from about the reference
values; the log is read from its CSV text inside the timing. Prints the
median time of the repeats, the fitted values against the true ones, and
whether the target (at most 5 s) is met. A second case, at ratio 11 where
the tyres slide at launch, is timed for information.
"""

from __future__ import annotations

import argparse
import io
import statistics
import time

from cvtsim.analysis.calibration.fitting import fit
from cvtsim.analysis.calibration.synthetic import synthetic_log
from cvtsim.io.logs import read_log
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.simulate import simulate

TARGET = 5.0  # s, for the four-input fit
TRUE = dict(engagement_speed=1900.0, shift_speed=3500.0, rolling_resistance_coefficient=0.05,
            tyre_radius=0.30, idle_clutch_torque=12.5, primary_inertia=0.004)
START = dict(engagement_speed=1750.0, shift_speed=3600.0, rolling_resistance_coefficient=0.04,
             tyre_radius=0.2921, idle_clutch_torque=9.0, primary_inertia=0.002)
FREE = ("engagement_speed", "shift_speed", "rolling_resistance_coefficient", "tyre_radius")


def one_case(ratio: float, repeats: int, seed: int = 2):
    true = reference_vehicle().replace(gearbox_ratio=ratio, **TRUE)
    start = true.replace(**{n: START[n] for n in FREE})
    text = synthetic_log(true, duration=6.0, rate=50.0, seed=seed)
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        log = read_log(io.StringIO(text), source="synthetic.csv")
        result = fit(start, [log], FREE)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result, true


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for ratio in (7.5, 11.0):
        elapsed, result, true = one_case(ratio, args.repeats)
        run = simulate(true)
        label = f"gearbox ratio {ratio:g}, " + (
            f"the tyres slide for {run.slip_time:.2f} s" if run.wheel_slip else "no slip")
        rows.append((label, elapsed))
        print(f"fit of {len(FREE)} inputs to a 6 s log at 50 Hz, {label}: "
              f"{elapsed:.2f} s (median of {args.repeats}), {result.evaluations} simulated runs, "
              f"{result.samples} samples")
        for name, value, se in zip(result.free, result.values, result.standard_errors):
            t = getattr(true, name)
            print(f"  {name:32s} {value:11.6g} +- {se:9.3g}   true {t:9.6g}   "
                  f"({(value - t) / se:+.2f} standard errors)")
        for w in result.warnings:
            print(f"  warning: {w}")
    print()
    label, elapsed = rows[0]
    ok = elapsed <= TARGET
    print(f"  {'four-input fit, 6 s log at 50 Hz (' + label + ')':60s} {elapsed:6.2f} s  "
          f"target {TARGET:g} s   {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
