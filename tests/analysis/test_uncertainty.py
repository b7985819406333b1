"""The uncertain inputs' statistics: the slip probability against the
friction's CDF at the design's threshold friction, every per-design
statistic against single runs of the same samples, the Sobol' indices of a
function known in closed form, the samples' correlation, the robust choice
against the spread."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from cvtsim.analysis.tuning.tune import tune
from cvtsim.analysis.uncertainty.batch import EventCase, run_designs
from cvtsim.analysis.uncertainty.risk import risk
from cvtsim.analysis.uncertainty.sampling import cdf, draw, rank_correlate, unit_points
from cvtsim.analysis.uncertainty.sensitivity import sobol_indices
from cvtsim.analysis.uncertainty.stats import clopper_pearson, reached, wilson
from cvtsim.io.uncertainfile import UncertainInput
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate
from tests.support.uncertain import robust_study, uncertainty

RATIO = 7.6


def slips(mu: float, ratio: float = RATIO) -> bool:
    return simulate(reference_vehicle().replace(static_friction=mu), ratio).wheel_slip


@pytest.fixture(scope="module")
def threshold():
    """The static friction below which the run at RATIO spins its tyres, by
    bisection on single runs."""
    low, high = 0.71, 1.2
    assert slips(low) and not slips(high)
    while high - low > 1e-7:
        mid = (low + high) / 2
        low, high = (mid, high) if slips(mid) else (low, mid)
    return (low + high) / 2


@pytest.mark.parametrize("spec", [{"uniform": [0.75, 1.0]}, {"normal": [0.88, 0.05],
                                                               "low": 0.71}])
def test_the_slip_probability_is_the_friction_cdf_at_the_threshold(threshold, spec):
    u = uncertainty({"samples": 512, "seed": 5, "sensitivity": 0, "static_friction": spec})
    result = risk(reference_vehicle(), u, RATIO)
    mu = result.samples["static_friction"]
    far = np.abs(mu - threshold) > 1e-5
    assert np.array_equal(result.runs["wheel_slip"][far], (mu < threshold)[far])
    expected = float(cdf(u.inputs[0], threshold))
    low, high = result.slip_interval
    assert low <= expected <= high
    assert abs(result.slip_probability - expected) < 0.05


def test_every_statistic_equals_the_one_from_single_runs():
    rng = np.random.default_rng(11)
    car = reference_vehicle()
    designs = {"gearbox_ratio": rng.uniform(7.0, 9.0, 3), "shift_speed": rng.uniform(2900, 3300, 3)}
    samples = {"static_friction": rng.uniform(0.75, 1.0, 7), "mass": rng.uniform(215, 240, 7)}
    settings = RunSettings()
    case = EventCase("acceleration", car, settings)
    got = run_designs((case,), designs, samples, levels=(10.0, 50.0, 90.0), keep=True)
    for i in range(3):
        times, slipped = [], []
        for j in range(7):
            run = simulate(car.replace(shift_speed=designs["shift_speed"][i],
                                       static_friction=samples["static_friction"][j],
                                       mass=samples["mass"][j]),
                           designs["gearbox_ratio"][i], settings)
            times.append(run.traversal_time)
            slipped.append(run.wheel_slip)
        assert got.runs["metric"]["acceleration"][i] == pytest.approx(times, abs=1e-12)
        row = got.row(i)
        assert row["acceleration_slip_probability"] == np.mean(slipped)
        assert row["acceleration_mean"] == pytest.approx(np.mean(times), abs=1e-12)
        for q in (10, 50, 90):
            expected = np.quantile(times, q / 100, method="inverted_cdf")
            assert row[f"acceleration_p{q}"] == pytest.approx(expected, abs=1e-12)
        low, high = wilson(np.sum(slipped), 7, 0.95)
        assert row["acceleration_slip_probability_low"] == pytest.approx(float(low))
        assert row["acceleration_slip_probability_high"] == pytest.approx(float(high))


def test_the_sobol_indices_of_an_additive_function():
    inputs = (UncertainInput("a", "uniform", (0.0, 1.0), -1.0, 2.0),
              UncertainInput("b", "uniform", (0.0, 1.0), -1.0, 2.0),
              UncertainInput("c", "uniform", (0.0, 1.0), -1.0, 2.0))
    weights = {"a": 3.0, "b": 1.0, "c": 0.0}
    truth = {k: w * w / sum(v * v for v in weights.values()) for k, w in weights.items()}

    def fn(x):
        return {"y": sum(w * x[k] for k, w in weights.items())}

    found = sobol_indices(fn, inputs, base=1024, seed=2)
    for name, s in found.indices["y"].items():
        for key in ("S1", "ST"):
            assert abs(s[key] - truth[name]) <= s[f"{key}_conf"] + 0.01, (name, key, s)
    assert found.measure_first()[:2] == ["a", "b"]
    again = sobol_indices(fn, inputs, base=1024, seed=2)
    assert again.indices == found.indices


def test_rank_correlation_keeps_each_input_and_pairs_them():
    points = unit_points(2048, 2, "lhs", 1)
    paired = rank_correlate(points, np.array([[1.0, 0.8], [0.8, 1.0]]), 2)
    for j in range(2):
        assert np.array_equal(np.sort(paired[:, j]), np.sort(points[:, j]))
    assert stats.spearmanr(paired[:, 0], paired[:, 1])[0] == pytest.approx(0.8, abs=0.03)
    u = uncertainty({"samples": 256, "correlation": [["static_friction", "kinetic_friction",
                                                        0.9]],
                     "static_friction": {"normal": [0.9, 0.05]},
                     "kinetic_friction": {"normal": [0.7, 0.05]}})
    x = draw(u)
    assert stats.spearmanr(x["static_friction"], x["kinetic_friction"])[0] > 0.8
    assert np.array_equal(draw(u)["static_friction"], x["static_friction"])


def test_samples_are_truncated_to_what_the_input_allows():
    u = uncertainty({"samples": 4096, "sampling": "lhs",
                     "rolling_resistance_coefficient": {"normal": [0.01, 0.02]}})
    x = draw(u)["rolling_resistance_coefficient"]
    assert x.min() >= 0.0 and x.max() > 0.05


def test_the_intervals():
    assert clopper_pearson(0, 10, 0.95)[0] == 0.0
    assert clopper_pearson(10, 10, 0.95)[1] == 1.0
    low, high = clopper_pearson(5, 100, 0.95)
    assert (round(float(low), 4), round(float(high), 4)) == (0.0164, 0.1128)
    assert reached(np.array([[1.0, 2.0, 3.0, 4.0]]), 75, False)[0] == 3.0
    assert reached(np.array([[1.0, 2.0, 3.0, 4.0]]), 75, True)[0] == 1.0
    assert math.isnan(reached(np.array([[np.nan, np.nan]]), 50, False)[0])


@pytest.mark.slow
def test_a_wider_spread_moves_the_robust_ratio_down_and_none_is_the_nominal_answer():
    none = tune(robust_study(0.0))
    nominal = none.inputs["gearbox_ratio"][none.best]
    robust = none.robust
    assert abs(robust.inputs["gearbox_ratio"][robust.best] - nominal) <= 0.01
    narrow, wide = (tune(robust_study(sd)).robust for sd in (0.02, 0.06))
    r_narrow = narrow.inputs["gearbox_ratio"][narrow.best]
    r_wide = wide.inputs["gearbox_ratio"][wide.best]
    assert r_wide < r_narrow < nominal + 0.01
    for r in (narrow, wide):
        assert r.stats.columns["acceleration_slip_probability"][r.best] <= 0.05
