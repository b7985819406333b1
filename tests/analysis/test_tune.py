"""Tuning studies: the best design's events are single runs' events, nothing on
the grid scores better, the refinement stops at its resolution, the optimum
moves as physics says when the weights change, and the command line."""

import json
import math

import numpy as np
import pytest

from cvtsim.analysis.events import sled
from cvtsim.analysis.tuning import scoring, tune
from cvtsim.cli.main import main
from cvtsim.errors import ParameterError
from cvtsim.io.studyfile import load_study, parse_study
from cvtsim.simulate import simulate
from tests.support.paths import ROOT

EXAMPLES = ROOT / "examples"

# Batch rows and single runs share the exact solver's quadrature and root
# finding, converged to about 1e-12 s (README, solvers benchmark); 1e-9 of the
# value is a thousand times that, and far below any difference a design makes
# (one resolution step of the ratio moves the time by about 1e-4 s).
SAME_RUN = 1e-9
# The tuning study's sled pulls are the batch pull (DOP853 at rtol 1e-9), and
# the single sled_pull is the batch pull of one design: the same steps but for
# the rounding of the batch's products; 1e-6 is the tolerance to which
# tests/analysis/test_sled_batch.py holds the batch against solve_ivp's reference.
SAME_PULL = 1e-6


def small_study(**changes):
    """The reference car, ratio x engagement speed, three cheap events."""
    data = {
        "vehicle": "reference",
        "inputs": {"gearbox_ratio": {"start": 7.0, "stop": 9.0, "step": 0.5,
                                     "resolution": 0.01},
                   "engagement_speed": [1800.0, 2100.0]},
        "constraints": {"no_wheel_slip": ["acceleration"]},
        "events": {"acceleration": {"weight": 75},
                   "hill_climb": {"weight": 50, "grade": "10 deg", "distance": "30 m"},
                   "top_speed": {"weight": 25}},
        "refine": {"cells": 1},
    }
    data.update(changes)
    return parse_study(data, "<test>")


@pytest.fixture(scope="module")
def small():
    return tune.tune(small_study())


def single_metrics(study, design):
    """Each event's metric and slip flag from single runs (simulate, sled_pull)."""
    design = dict(design)
    ratio = design.pop("gearbox_ratio")
    out = {}
    for e in study.events:
        car = study.vehicle.replace(**design, **e.road)
        settings = scoring.event_settings(study, e)
        if e.kind == "sled_pull":
            pull = sled.sled_pull(car, ratio, settings)
            out[e.kind] = (pull.distance_pulled, pull.wheel_slip)
            continue
        run = simulate(car, ratio, settings)
        value = run.top_speed if e.kind == "top_speed" else run.traversal_time
        out[e.kind] = (np.nan if value is None else value, run.wheel_slip)
    return out


def brute_score(study, metric_rows, refs):
    """The score of designs from their metrics, written out here from the
    file format's definition ("best": best / time, distance / best)."""
    total = 0.0
    for e in study.events:
        value = metric_rows[e.kind][0]
        best = refs[e.kind][0]
        if not np.isfinite(value):
            continue
        total += e.weight * (value / best if e.larger_is_better else best / value)
    return total


def test_the_best_designs_events_are_those_of_single_runs(small):
    study = small.study
    best = small.design(small.best)
    singles = single_metrics(study, best)
    for e in study.events:
        value, slip = singles[e.kind]
        assert small.metrics[e.kind][small.best] == pytest.approx(value, rel=SAME_RUN)
        assert bool(small.wheel_slip[e.kind][small.best]) == slip
    # and the current design is the file's
    assert small.design(small.current) == {"gearbox_ratio": study.vehicle.gearbox_ratio,
                                          "engagement_speed": study.vehicle.engagement_speed}


@pytest.mark.slow
def test_brute_force_over_the_grid_finds_nothing_better(small):
    """Every grid design run alone and scored from its metrics by the file
    format's definition, against the tuned best: none is better (beyond the
    solvers' convergence, SAME_RUN of the score), and none that slips in the
    acceleration event counts."""
    study = small.study
    best_score = small.score[small.best]
    scores = []
    for ratio in study.inputs[0].values:
        for engagement in study.inputs[1].values:
            singles = single_metrics(study, {"gearbox_ratio": ratio,
                                             "engagement_speed": engagement})
            if singles["acceleration"][1]:  # slips: infeasible
                continue
            scores.append(brute_score(study, singles, small.references))
    assert scores, "the grid has feasible designs"
    assert max(scores) <= best_score * (1 + SAME_RUN)
    # The refinement found better than the grid (the grid's step is 0.5).
    assert best_score > max(scores)


def test_the_refined_best_has_no_better_neighbour_one_resolution_away(small):
    study = small.study
    best = small.design(small.best)
    ratio = study.inputs[0]
    neighbours = {"gearbox_ratio": np.array([best["gearbox_ratio"] - ratio.resolution,
                                             best["gearbox_ratio"] + ratio.resolution]),
                  "engagement_speed": np.full(2, best["engagement_speed"])}
    ev = scoring.evaluate(study, neighbours)
    _, scores = scoring.score(study, ev, small.references)
    scores = np.where(np.isfinite(scores), scores, -np.inf)
    assert np.all(scores <= small.score[small.best] * (1 + SAME_RUN))
    assert small.origin[small.best] == "refined"
    assert best["gearbox_ratio"] % 0.5 != 0  # off the grid's lattice


def test_infeasible_designs_have_no_score_and_say_why(small):
    slips = small.wheel_slip["acceleration"]
    assert slips.any()
    assert np.all(np.isnan(small.score[slips]))
    assert set(small.violation[slips]) == {"wheel slip in acceleration"}
    assert np.all(small.violation[small.feasible] == "")


def test_pareto_front_matches_a_pairwise_check():
    rng = np.random.default_rng(3)
    values = rng.integers(0, 6, size=(400, 3)).astype(float)
    values[::17] = np.nan
    front = set(scoring.pareto_front(values, chunk=64).tolist())
    for i, v in enumerate(values):
        if np.isnan(v).any():
            assert i not in front
            continue
        others = values[np.all(np.isfinite(values), axis=1)]
        dominated = np.any(np.all(others >= v, axis=1) & np.any(others > v, axis=1))
        duplicate_before = any(np.array_equal(values[j], v) for j in range(i))
        assert (i in front) == (not dominated and not duplicate_before), i


def ratio_study(acceleration=75.0, hill_climb=0.0, top_speed=0.0):
    return parse_study({
        "vehicle": "reference",
        "inputs": {"gearbox_ratio": {"start": 5.0, "stop": 13.0, "step": 0.5,
                                     "resolution": 0.01}},
        "events": {"acceleration": {"weight": acceleration},
                   "hill_climb": {"weight": hill_climb, "grade": "15 deg",
                                  "distance": "100 ft"},
                   "top_speed": {"weight": top_speed}},
        "refine": {"cells": 1},
    }, "<test>")


def best_ratio(study):
    result = tune.tune(study)
    return result.design(result.best)["gearbox_ratio"]


@pytest.mark.slow
def test_the_optimum_moves_as_physics_says_with_the_weights():
    """More weight on the hill climb: a numerically larger reduction; more on
    the top speed: a smaller one.

    Up a grade the car must lift its weight (W sin theta, a quarter of it on
    15 deg) besides accelerating; the engine's torque is the same, so the
    wheels need more of it: a larger overall ratio, the engine kept near its
    torque peak longer. The reference car judges slip by the paper's eq 28,
    whose limit rises uphill, so the larger ratio also grips. The top speed is
    the governor's, ``N_max r / (N_CVT,high N_gearbox)`` (or drag's, which a
    smaller ratio reaches at a higher speed): it falls as the ratio grows.
    The acceleration event alone sits between (8.03, its traction limit and
    least time)."""
    alone = best_ratio(ratio_study())
    hill = best_ratio(ratio_study(hill_climb=75.0))
    more_hill = best_ratio(ratio_study(hill_climb=300.0))
    top = best_ratio(ratio_study(top_speed=25.0))
    more_top = best_ratio(ratio_study(top_speed=100.0))
    # Each move is many resolution steps (0.01): these are not rounding.
    assert more_hill > hill + 0.1 > alone + 0.2
    assert more_top < top - 0.1 < alone - 0.2


@pytest.mark.slow
def test_more_sled_weight_a_larger_reduction():
    """The sled's pull grows with the distance, F0 + k s, until the car
    stalls where its wheel force at the slowest speed no longer beats it: a
    larger reduction multiplies the engine's torque more, so it pulls further
    (until the tyres' grip, not the engine, runs out). Scored on the grid
    alone (``rescore``: the same runs, other weights), so few sled pulls run."""
    study = parse_study({
        "vehicle": "reference",
        "inputs": {"gearbox_ratio": [6.0, 8.0, 10.0, 12.0]},
        "events": {"acceleration": {"weight": 75},
                   "sled_pull": {"weight": 0, "hitch_force_longitudinal": "400 N",
                                 "hitch_force_growth": "200 N/m"}},
        "refine": {"cells": 0},
    }, "<test>")
    result = tune.tune(study)
    pulled = result.metrics["sled_pull"]
    order = np.argsort(result.inputs["gearbox_ratio"])
    assert np.all(np.diff(pulled[order][:4]) > 0), pulled  # more reduction, further
    alone = result.design(result.best)["gearbox_ratio"]
    heavy = result.rescore(sled_pull=300.0)
    with pytest.raises(ParameterError, match="sledpull = 3: is not an event"):
        result.rescore(sledpull=3)
    assert heavy.design(heavy.best)["gearbox_ratio"] > alone
    # each sled metric is the single pull's
    k = heavy.best
    single = sled.sled_pull(study.vehicle.replace(**study.event("sled_pull").road),
                              result.inputs["gearbox_ratio"][k], study.settings)
    assert pulled[k] == pytest.approx(single.distance_pulled, rel=SAME_PULL)


@pytest.mark.slow
def test_the_shipped_examples_best_design_equals_single_runs():
    """Each shipped study tuned (the reference car's with its sled pull); its
    best design's metrics are those of single runs with its inputs."""
    for path in sorted(EXAMPLES.glob("tune-*.toml")):
        study = load_study(path)
        result = tune.tune(study)
        assert result.best is not None, path
        singles = single_metrics(study, result.design(result.best))
        for e in study.events:
            assert result.metrics[e.kind][result.best] == pytest.approx(
                singles[e.kind][0], rel=SAME_PULL if e.kind == "sled_pull" else SAME_RUN), \
                (path, e.kind)
            assert bool(result.wheel_slip[e.kind][result.best]) == singles[e.kind][1]
        assert result.score[result.best] >= np.nanmax(result.score[result.origin == "grid"])
        assert result.score[result.best] >= result.score[result.current] or \
            not result.feasible[result.current]


@pytest.mark.slow
def test_progress_moves_with_the_batches():
    study = parse_study({
        "vehicle": "reference",
        "inputs": {"gearbox_ratio": {"start": 6.0, "stop": 10.0, "step": 0.0005}},
        "events": {"acceleration": {"weight": 1}},
        "refine": {"cells": 0},
    }, "<test>")
    calls = []
    tune.tune(study, progress=lambda done, total: calls.append((done, total)))
    total = calls[-1][1]
    assert total == 8001 and calls[-1][0] == total
    partial = [d for d, _ in calls if 0 < d < total]
    assert len(partial) >= 1  # per piece of the batch, not 0 % then 100 %
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_a_json_and_csv_round_trip(small, tmp_path):
    data = json.loads(small.to_json())
    assert data["best"]["inputs"]["gearbox_ratio"] == small.design(small.best)["gearbox_ratio"]
    assert data["designs"] == len(small) and len(data["pareto_front"]) == len(small.pareto)
    path = tmp_path / "designs.csv"
    small.to_csv(path)
    lines = path.read_text().splitlines()
    assert len(lines) == len(small) + 1
    head = lines[0].split(",")
    assert "acceleration_traversal_time [s]" in head and "hill_climb_wheel_slip [-]" in head
    with pytest.raises(FileExistsError):
        small.to_csv(path)


def invoke(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_cli_tune_prints_best_beside_current_and_equals_cvtsim_run(capsys, tmp_path):
    path = EXAMPLES / "tune-baja2025.toml"  # (no sled pull: a second or two)
    csv_path = tmp_path / "designs.csv"
    code, out, err = invoke(capsys, "tune", str(path), "--json", "--csv", str(csv_path))
    assert code == 0, err
    data = json.loads(out)
    best = data["best"]
    assert csv_path.exists()
    assert len(csv_path.read_text().splitlines()) == data["designs"] + 1
    # cvtsim run --set ... with the best design's inputs gives its acceleration time
    sets = [f"--set={k}={v!r}" for k, v in best["inputs"].items()]
    code, out, err = invoke(capsys, "run", "baja2025", *sets, "--distance", "150 ft",
                            "--json")
    assert code == 0, err
    run = json.loads(out)
    assert run["traversal_time"] == pytest.approx(
        best["events"]["acceleration"]["traversal_time"], rel=SAME_RUN)
    hill = data["events"]["hill_climb"]
    code, out, err = invoke(capsys, "run", "baja2025", *sets, f"--set=grade={hill['grade']!r}",
                            "--distance", repr(hill["distance"]), "--json")
    assert json.loads(out)["traversal_time"] == pytest.approx(
        best["events"]["hill_climb"]["time"], rel=SAME_RUN)
    # the text: the best and the current design, event by event, and the front
    code, out, err = invoke(capsys, "tune", str(path), "--set", "mass=280 kg")
    assert code == 0, err
    assert "best" in out and "current" in out and "Pareto front" in out
    assert "acceleration: traversal time [s]" in out and "<- best" in out
    # an existing --csv is refused in one line
    code, out, err = invoke(capsys, "tune", str(path), "--csv", str(csv_path))
    assert code == 2 and "exists" in err and len(err.strip().splitlines()) == 1


def test_set_reaches_the_study_vehicle(capsys):
    code, out, err = invoke(capsys, "tune", str(EXAMPLES / "tune-reference.toml"),
                            "--set", "mass=-1")
    assert code == 2 and err.strip() == "cvtsim: error: mass = -1: must be greater than zero"


def test_vehicle_replaces_the_studys_car(capsys, tmp_path):
    """--vehicle tunes another car (a calibrated one) with the same study: its
    current design is that car's, and a file that is not there is one line."""
    path = EXAMPLES / "tune-baja2025.toml"
    code, out, err = invoke(capsys, "tune", str(path), "--vehicle", "reference", "--json")
    assert code == 0, err
    data = json.loads(out)
    from cvtsim.io.vehiclefile import reference_vehicle

    ref = reference_vehicle()
    assert data["current"]["inputs"]["gearbox_ratio"] == pytest.approx(ref.gearbox_ratio)
    run = simulate(ref, ref.gearbox_ratio, scoring.event_settings(
        load_study(path, vehicle="reference"),
        load_study(path, vehicle="reference").event("acceleration")))
    assert data["current"]["events"]["acceleration"]["traversal_time"] == pytest.approx(
        run.traversal_time, rel=SAME_RUN)
    code, out, err = invoke(capsys, "tune", str(path), "--vehicle", str(tmp_path / "no.toml"))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "--vehicle" in err and "no such vehicle file" in err


@pytest.mark.slow
@pytest.mark.parametrize("car, grade", [("reference", 0.0), ("baja2025", 0.0),
                                        ("baja2025", math.radians(12.0))])
def test_the_slip_screen_agrees_with_the_runs(car, grade):
    """A design ruled out for spinning its tyres is ruled out without its
    run (the scanner's onset from rest): the same verdict as the full run's
    wheel_slip, design by design, across the traction limit."""
    from cvtsim.io.vehiclefile import load_vehicle
    from cvtsim.simulate import simulate_batch

    vehicle = load_vehicle(car).vehicle.replace(grade=grade)
    ratios, shifts = np.meshgrid(np.linspace(4.0, 12.0, 41), [3000.0, 3400.0, 3800.0])
    columns = {"gearbox_ratio": ratios.ravel(), "shift_speed": shifts.ravel()}
    screened = scoring.slips_from_rest(vehicle, columns)
    runs = simulate_batch(vehicle, columns)
    assert screened.any() and not screened.all()
    assert np.array_equal(screened, runs.wheel_slip)


def test_screening_changes_no_answer():
    study = small_study(refine={"cells": 0})
    screened = tune.tune(study)
    full = tune.TuneResult.of(study, scoring.evaluate(study, scoring.grid_inputs(study),
                                                   screen=False).__class__.concatenate(
        [scoring.evaluate(study, scoring.grid_inputs(study), screen=False),
         scoring.evaluate(study, scoring.current_inputs(study), screen=False)]),
        screened.origin, screened.current)
    assert screened.best == full.best
    assert np.array_equal(screened.feasible, full.feasible)
    np.testing.assert_array_equal(screened.score, full.score)
    # the screened designs were not run in the other events
    out = ~screened.feasible
    assert np.all(np.isnan(screened.metrics["hill_climb"][out]))
    assert np.all(np.isfinite(full.metrics["hill_climb"][out]))


def test_input_constraints_and_impossible_designs_are_infeasible_and_say_why():
    study = parse_study({
        "vehicle": "reference",  # idle 1600, engagement 1800, shift 3600, governed 3800 rpm
        "inputs": {"gearbox_ratio": [8.0], "engagement_speed": [1700.0, 1900.0, 3700.0],
                   "shift_speed": [3600.0, 3800.0]},
        "constraints": {"engagement_above_idle": "200 rpm", "shift_below_governed": "100 rpm"},
        "events": {"acceleration": {"weight": 1}},
        "refine": {"cells": 0},
    }, "<test>")
    result = tune.tune(study)
    why = {(e, s): v for e, s, v in zip(result.inputs["engagement_speed"],
                                        result.inputs["shift_speed"], result.violation)}
    assert why[(1700.0, 3600.0)] == "engagement_speed below idle_speed + 200 rpm"
    assert why[(1900.0, 3800.0)] == "shift_speed above governed_speed - 100 rpm"
    assert why[(3700.0, 3600.0)].startswith("invalid: shift_speed = 3600: must be above "
                                            "engagement_speed")
    assert why[(1900.0, 3600.0)] == ""
    feasible = result.feasible & (result.origin == "grid")
    assert feasible.sum() == 1 and np.isfinite(result.score[feasible]).all()
    assert np.all(np.isnan(result.metrics["acceleration"][~result.feasible]))


def test_points_above_the_weight_are_explained(capsys):
    # Issue 18, item 7: the current design at "points (of 75) 75.30" with no
    # word on why: points are relative to the best feasible design, and only
    # a design that is not feasible does better than it.
    study = load_study(EXAMPLES / "tune-baja2025.toml")
    pts = {e.kind: np.array([e.weight, e.weight * 1.004]) for e in study.events}
    assert scoring.above_weight(study, pts, 0) == []
    assert scoring.above_weight(study, pts, 1) == [e.kind for e in study.events]
    code, out, err = invoke(capsys, "tune", str(EXAMPLES / "tune-baja2025.toml"))
    assert code == 0, err
    lines = out.splitlines()
    at = lines.index("the current design is not feasible: wheel slip in acceleration")
    assert lines[at + 1] == ("its points above the weight (acceleration): it does better there "
                             "than the best feasible design, which sets the points")
