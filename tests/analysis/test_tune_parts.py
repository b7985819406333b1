"""Tuning the CVT's parts (cvt_model = "parts"): a study over flyweight
masses and helix angles (and a catalogue's entries) gives a best design that
a single run with those parts reproduces to 1e-9 s; a design whose shift
curve ends above the governed speed is infeasible alone, with its reason."""

import numpy as np
import pytest

from cvtsim.analysis.tuning import tune
from cvtsim.io import studyparts
from cvtsim.io.studyfile import load_study, parse_study
from cvtsim.simulate import simulate
from tests.support.paths import ROOT

# As tests/analysis/test_tune.py: batch rows and single runs share the exact
# solver, converged to about 1e-12 s.
SAME_RUN = 1e-9


def parts_study(inputs, cells=1):
    return parse_study({
        "vehicle": "baja2025",
        "inputs": {"cvt_model": "parts",
                   "gearbox_ratio": {"start": 5.5, "stop": 6.5, "step": 0.5,
                                     "resolution": 0.01}, **inputs},
        "constraints": {"no_wheel_slip": ["acceleration"]},
        "events": {"acceleration": {"weight": 75}, "top_speed": {"weight": 25}},
        "refine": {"cells": cells},
    }, "<test>")


def assert_best_is_its_single_run(study, result):
    design = result.design(result.best)
    ratio = design.pop("gearbox_ratio")
    car = studyparts.design_vehicle(study.vehicle, design)
    run = simulate(car, ratio, study.settings)
    assert result.metrics["acceleration"][result.best] == pytest.approx(
        run.traversal_time, abs=SAME_RUN)
    assert result.metrics["top_speed"][result.best] == pytest.approx(run.top_speed, rel=SAME_RUN)
    assert not run.wheel_slip
    return car


def test_the_best_flyweights_and_helix_are_a_single_runs():
    study = parts_study({"flyweight_mass": ["60 g", "75 g"],
                         "helix_angle": ["33 deg", "42 deg"]})
    result = tune.tune(study)
    assert result.best is not None
    car = assert_best_is_its_single_run(study, result)
    best = result.design(result.best)
    assert car.cvt_parts.primary.flyweight_mass == best["flyweight_mass"]
    assert car.cvt_parts.secondary.helix_angle == best["helix_angle"]
    # the designs differ by their parts: not all one time
    grid = result.origin == "grid"
    assert len(set(np.round(result.metrics["acceleration"][grid & result.feasible], 9))) > 2


def test_a_catalogues_entries_name_the_best_parts():
    study = parts_study({"helix": ["gx9-33", "gx9-42"]}, cells=0)
    result = tune.tune(study)
    summary = result.summary()
    assert summary["best"]["inputs"]["helix"] in ("gx9-33", "gx9-42")
    assert summary["current"]["inputs"]["helix"] == "gx9-38"  # the car's own
    assert_best_is_its_single_run(study, result)
    head, first = result.to_csv().splitlines()[:2]
    assert head.startswith("gearbox_ratio [-],helix [-],") and ",gx9-33," in first


def test_a_shift_curve_above_the_governed_speed_is_that_designs_alone():
    study = parts_study({"flyweight_mass": ["56 g", "67 g"], "helix_angle": ["33 deg"]})
    from cvtsim.analysis.tuning import scoring

    ev = scoring.evaluate(study, {"gearbox_ratio": np.array([6.0, 6.0]),
                                  "flyweight_mass": np.array([0.056, 0.067]),
                                  "helix_angle": np.radians([33.0, 33.0])})
    assert "governed_speed" in ev.violation[0] and "shift curve" in ev.violation[0]
    assert ev.violation[1] == "" and np.isfinite(ev.metrics["acceleration"][1])


def test_the_shipped_parts_study_reads():
    study = load_study(ROOT / "examples" / "tune-parts-baja2025.toml")
    assert study.vehicle.cvt_model == "parts"
    assert [i.name for i in study.inputs] == ["gearbox_ratio", "flyweight_mass", "helix_angle"]
