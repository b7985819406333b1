"""Both built-in cars' best designs (gearbox ratio x shift speed) for the
acceleration event alone and for acceleration + hill climb + sled pull,
through cvtsim's tuning study (the figures of issue 11's closing note).
Prints one line a study.

    python scripts/tune_events.py
"""

from __future__ import annotations

from cvtsim.analysis.tuning import tune
from cvtsim.io.studyfile import parse_study

INPUTS = {"gearbox_ratio": {"start": 5.0, "stop": 12.0, "step": 0.5, "resolution": 0.001},
          "shift_speed": {"start": "3000 rpm", "stop": "3800 rpm", "step": "200 rpm",
                          "resolution": "1 rpm"}}
ACCELERATION = {"acceleration": {"weight": 75, "distance": "150 ft"}}
ALL = dict(ACCELERATION,
           hill_climb={"weight": 75, "grade": "15 deg", "distance": "100 ft"},
           sled_pull={"weight": 75, "hitch_force_longitudinal": "100 lbf",
                      "hitch_force_growth": "40 N/m"})


def main():
    for car in ("reference", "baja2025"):
        for label, events in (("acceleration alone", ACCELERATION),
                              ("acceleration + hill climb + sled pull", ALL)):
            study = parse_study({"vehicle": car, "inputs": INPUTS, "events": events,
                                 "constraints": {"no_wheel_slip": ["acceleration"]}},
                                f"<{car}>")
            result = tune.tune(study)
            best = result.design(result.best)
            metrics = ", ".join(f"{kind} {result.metrics[kind][result.best]:.4f}"
                                for kind in result.metrics)
            print(f"{car}, {label}: gearbox_ratio {best['gearbox_ratio']:.3f}, shift_speed "
                  f"{best['shift_speed']:.0f} rpm; {metrics}")


if __name__ == "__main__":
    main()
