"""The gearbox-ratio study: parsing ratios, sweeps, the traction-limited ratio
(bisection on the slip onset), the least-time ratio, optimize and compare.

Runs use the paper's time stepping at 5 ms (coarser than the paper's 1 ms, to
keep the suite quick; the figures tested here are properties of the search,
not of the step). Nothing depends on the reference vehicle's tuned values:
expected ratios are computed by hand from eqs 15, 16 and 28 for vehicles
built for the purpose.
"""

from __future__ import annotations

import inspect
import json
import math
import types

import numpy as np
import pytest

from cvtsim.analysis import min_time
from cvtsim.analysis.compare import compare
from cvtsim.analysis.estimate import analytic_ratio
from cvtsim.analysis.min_time import COARSE_POINTS, min_time_ratio
from cvtsim.analysis.optimum import optimize
from cvtsim.analysis.ratios import parse_ratios
from cvtsim.analysis.sweep import SWEEP_COLUMNS, sweep
from cvtsim.analysis.traction_limit import (
    CANNOT_START_AT_ANY_RATIO,
    FOUND,
    NEVER_SLIPS,
    RATIO_TOLERANCE,
    SLIPS_AT_EVERY_RATIO,
    TractionLimit,
    ratio_tolerance,
    traction_limited_ratio,
)
from cvtsim.constants import GRAVITY
from cvtsim.errors import ParameterError
from cvtsim.model.limits import slip_onset
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings
from cvtsim.physics.engine import engine_torque
from cvtsim.simulate import BatchSummary, simulate, simulate_batch

SOLVER = "stepping"
FAST = RunSettings(time_step=0.005)
TOL = RATIO_TOLERANCE


def reference_car():
    from cvtsim.io import vehiclefile

    loaded = vehiclefile.reference_vehicle()
    return getattr(loaded, "vehicle", loaded)


def slips(vehicle, ratio):
    return slip_onset(Model.of(vehicle, float(ratio))) is not None


def no_drag_car(**changes):
    """The reference car without drag and with no inertia turning at engine or
    transmission speed, so that eq 28's limit is a constant and eq 15's
    effective mass does not depend on the ratio: the slip onset can then be
    solved by hand."""
    base = dict(drag_coefficient=0.0, primary_inertia=0.0, transmission_inertia=0.0)
    base.update(changes)
    return reference_car().replace(**base)


def traction_limit_constant(v):
    """Eq 28 with D_A = 0: a_max = mu g b / (L - mu h) [m/s^2]."""
    return v.static_friction * GRAVITY * v.cg_to_front_axle / (
        v.wheelbase - v.static_friction * v.cg_height)


def onset_ratio_by_hand(v, torque, efficiency):
    """The gearbox ratio at which eq 15's acceleration, with ``torque`` through
    the CVT's low ratio at ``efficiency``, equals eq 28's limit:

        (T g N_low eta / r - f_r W) / (M + I_w / r^2) = a_max
    """
    effective_mass = v.mass + v.wheel_inertia / v.tyre_radius ** 2
    force = traction_limit_constant(v) * effective_mass + v.rolling_resistance_coefficient * v.weight
    return force * v.tyre_radius / (torque * v.cvt_low_ratio * efficiency)


# -- parse_ratios ------------------------------------------------------------------

def test_range_includes_stop_on_the_grid_despite_float_rounding():
    # 0.1 is not exact in binary: (0.3 - 0.1) / 0.1 = 1.9999999999999998.
    assert parse_ratios("0.1:0.3:0.1").tolist() == pytest.approx([0.1, 0.2, 0.3])
    assert parse_ratios("0.1:0.3:0.1")[-1] == 0.3
    assert parse_ratios("6:10:0.1").size == 41


def test_range_stops_before_stop_off_the_grid():
    assert parse_ratios("1:2:0.3").tolist() == pytest.approx([1.0, 1.3, 1.6, 1.9])


def test_single_point_range_and_lists_keep_their_order():
    assert parse_ratios("8:8:0.5").tolist() == [8.0]
    assert parse_ratios(" 8.03, 7.23 ,9").tolist() == [8.03, 7.23, 9.0]
    assert parse_ratios("7.5").tolist() == [7.5]
    assert parse_ratios("1e1").tolist() == [10.0]


@pytest.mark.parametrize("text, says", [
    ("", "empty"),
    ("   ", "empty"),
    ("-1:2:0.1", "greater than zero"),
    ("0:2:0.1", "greater than zero"),
    ("7,-8", "greater than zero"),
    ("0", "greater than zero"),
    ("9:7:0.1", "reversed"),
    ("7:9:0", "step"),
    ("7:9:-0.5", "step"),
    ("7:9", "three parts"),
    ("7:9:0.1:3", "three parts"),
    ("a:b:c", "not a number"),
    ("7,x", "not a number"),
    ("7,,8", "empty item"),
    ("7,8,", "empty item"),
    ("nan", "not a number"),
    ("inf", "not a number"),
    ("1:1000000:0.001", "at most"),
    ("1:2:1e-320", "at most"),
])
def test_bad_ratios_are_refused_with_the_reason(text, says):
    with pytest.raises(ParameterError) as info:
        parse_ratios(text)
    assert info.value.field == "ratios"
    assert says in str(info.value)


def test_ratios_must_be_text():
    with pytest.raises(ParameterError):
        parse_ratios(8.0)


# -- sweep -------------------------------------------------------------------------

def test_sweep_tabulates_every_ratio_and_exports():
    car = reference_car()
    result = sweep(car, "7:9:1", FAST, SOLVER)
    assert len(result) == 3
    batch = simulate_batch(car, [7.0, 8.0, 9.0], FAST, SOLVER)
    np.testing.assert_array_equal(result.traversal_time, batch.traversal_time)
    np.testing.assert_array_equal(result.wheel_slip, batch.wheel_slip)

    lines = result.to_csv().splitlines()
    assert lines[0] == ("gearbox_ratio [-],traversal_time [s],speed_at_distance [m/s],"
                        "top_speed [m/s],time_to_top_speed [s],distance_to_top_speed [m],"
                        "wheel_slip [-],slip_time [s],status [-]")
    assert len(lines) == 4
    data = json.loads(result.to_json())
    assert [r["gearbox_ratio"] for r in data["runs"]] == [7.0, 8.0, 9.0]
    assert set(data["runs"][0]) == {name for name, _ in SWEEP_COLUMNS}
    assert result.rows()[2]["wheel_slip"] == bool(batch.wheel_slip[2])


def test_sweep_reports_progress_and_writes_csv(tmp_path):
    seen = []
    result = sweep(reference_car(), [8.0, 7.0], FAST, SOLVER, progress=seen.append)
    assert seen[-1] == 2
    path = tmp_path / "sweep.csv"
    assert result.to_csv(path) is None
    assert path.read_text().splitlines()[1].startswith("8,")


@pytest.mark.parametrize("ratios", ["", "9:7:0.5", [], [7.0, -1.0], [7.0, float("nan")]])
def test_sweep_refuses_bad_ratios(ratios):
    with pytest.raises(ParameterError):
        sweep(reference_car(), ratios, FAST, SOLVER)


# -- traction-limited ratio ----------------------------------------------------------

def check_bracket(car, result):
    """The tolerance of the bisection: the ratio grips, the ratio 1e-3 above
    it slips (model predicate), and a simulation of the ratio has no slip."""
    assert result.found
    assert result.slipping_ratio - result.ratio <= TOL
    assert result.slipping_ratio > result.ratio
    assert not slips(car, result.ratio)
    assert slips(car, result.slipping_ratio)
    assert slips(car, result.ratio + TOL)
    assert result.run is not None and not result.run.wheel_slip
    assert result.run.gearbox_ratio == result.ratio


def test_reference_traction_limit_is_bracketed_to_the_tolerance():
    car = reference_car()
    result = traction_limited_ratio(car, FAST, SOLVER)
    check_bracket(car, result)
    assert result.start_ratio == pytest.approx(analytic_ratio(car), rel=1e-12)
    assert simulate(car, result.ratio + 0.1, FAST, SOLVER).wheel_slip


def test_slip_at_the_end_of_clutching_found_where_computed_by_hand():
    # At the end of clutching the clutch passes T(N_e) (eq 22) with only the
    # gearbox and CV-joint efficiencies (eq 24 holds the CVT loss); with no
    # drag that is where the margin of eq 15 over eq 28 peaks (the low
    # phase's 85 % CVT efficiency brings eq 16's peak torque below T(N_e)).
    car = no_drag_car()
    torque = float(engine_torque(car.engagement_speed, car.torque_polynomial))
    assert 0.85 * float(engine_torque(np.linspace(1800, 3600, 1000),
                                      car.torque_polynomial).max()) < torque
    expected = onset_ratio_by_hand(car, torque, car.gearbox_efficiency * car.cv_joint_efficiency)
    result = traction_limited_ratio(car, FAST, SOLVER)
    check_bracket(car, result)
    # Rolling resistance makes the onset lie above eq 8's ratio, so the
    # bracket had to grow from there.
    assert result.ratio > result.start_ratio
    assert expected - TOL <= result.ratio <= expected
    assert expected < result.slipping_ratio <= expected + TOL
    assert result.onset_phase == "clutching"
    engagement_speed = Model.of(car, result.slipping_ratio).boundaries[0]
    # Just past the onset ratio the tyres slip only just before engagement:
    # the margin grows by about a/g per unit of ratio (1e-3 m/s^2 here) and
    # falls by about 0.3 m/s^2 per m/s below V_e, a window of a few mm/s.
    assert engagement_speed * (1 - 1e-2) <= result.onset_speed <= engagement_speed


def test_slip_in_the_low_phase_shrinks_the_bracket_below_eq_8():
    # A lossless CVT in the fixed-ratio phases: eq 16's peak torque (above
    # T(N_e)) then slips the tyres in the low phase at eq 8's ratio, so the
    # bracket must shrink from eq 8; by hand, the onset is where the peak
    # torque through the low ratio meets eq 28.
    # Without rolling resistance and with light wheels, so that nothing but
    # the torque peak separates the onset from eq 8's ratio.
    car = no_drag_car(cvt_efficiency_fixed=1.0, rolling_resistance_coefficient=0.0,
                      wheel_inertia=0.1)
    speeds = np.linspace(car.engagement_speed, car.shift_speed, 100001)
    peak = float(engine_torque(speeds, car.torque_polynomial).max())
    expected = onset_ratio_by_hand(car, peak, car.gearbox_efficiency * car.cv_joint_efficiency)
    result = traction_limited_ratio(car, FAST, SOLVER)
    check_bracket(car, result)
    assert result.ratio < result.start_ratio
    assert slips(car, result.start_ratio)
    # The peak torque is sampled to 0.018 rpm, well inside 1e-3 in ratio.
    assert expected - TOL - 1e-9 <= result.ratio <= expected + 1e-9
    assert result.onset_phase == "low"


def test_never_slips_is_a_clear_outcome():
    # A flywheel at engine speed caps eq 15's acceleration at any ratio:
    # max over N_tf of T eta N_tf / r / (M + I_e N_tf^2 / r^2)
    # = T eta / (2 sqrt(M I_e)), under 1 m/s^2 for I_e = 0.5 kg m^2,
    # far below eq 28's limit.
    car = reference_car().replace(primary_inertia=0.5)
    result = traction_limited_ratio(car, FAST, SOLVER)
    assert result.status == NEVER_SLIPS
    assert result.ratio is None and result.slipping_ratio is None
    assert not slips(car, result.search_range[1])
    assert "do not slip" in result.message


def test_slips_at_every_ratio_is_a_clear_outcome():
    car = reference_car()
    found = traction_limited_ratio(car, FAST, SOLVER)
    result = traction_limited_ratio(car, FAST, SOLVER,
                                    min_ratio=1.5 * found.slipping_ratio)
    assert result.status == SLIPS_AT_EVERY_RATIO
    assert result.ratio is None
    assert slips(car, result.search_range[0])
    assert "slip at every" in result.message


@pytest.mark.parametrize("kwargs", [{"tolerance": 0.0}, {"tolerance": -1e-3},
                                    {"min_ratio": -1.0}, {"min_ratio": 5.0, "max_ratio": 4.0}])
def test_bad_search_options_are_refused(kwargs):
    with pytest.raises(ParameterError):
        traction_limited_ratio(reference_car(), FAST, SOLVER, **kwargs)


# -- least-time ratio ------------------------------------------------------------------

def fine_sweep_check(car, minimum, half_width=0.1, step=0.01):
    """No ratio of a fine sweep around the minimum is quicker, beyond what the
    1e-3 tolerance in ratio allows: the largest slope of the time against the
    ratio (between neighbours on the same side of the slip onset, where the
    time is continuous) times 1e-3."""
    grid = np.arange(minimum.ratio - half_width, minimum.ratio + half_width + step / 2, step)
    fine = simulate_batch(car, grid, FAST, SOLVER)
    times, slip = fine.traversal_time, fine.wheel_slip
    same = slip[1:] == slip[:-1]
    slope = np.max(np.abs(np.diff(times) / np.diff(grid))[same])
    assert np.nanmin(times) >= minimum.traversal_time - slope * TOL - 1e-9


@pytest.mark.slow
def test_least_time_ratio_is_least_over_a_fine_sweep():
    car = reference_car()
    traction = traction_limited_ratio(car, FAST, SOLVER)
    minimum = min_time_ratio(car, FAST, SOLVER, traction=traction)
    fine_sweep_check(car, minimum)
    # The traction-limited run is one of the candidates.
    assert minimum.traversal_time <= traction.run.traversal_time
    assert len(minimum.sweep) >= COARSE_POINTS


@pytest.mark.slow
def test_least_time_ratio_may_lie_past_the_slip_onset():
    # Sliding as hard as gripping (mu_k = mu): slip costs little, so the
    # least time lies among the slipping ratios.
    car = reference_car().replace(kinetic_friction=reference_car().static_friction)
    traction = traction_limited_ratio(car, FAST, SOLVER)
    minimum = min_time_ratio(car, FAST, SOLVER, traction=traction)
    assert minimum.ratio > traction.slipping_ratio
    assert minimum.wheel_slip
    fine_sweep_check(car, minimum)


def synthetic(monkeypatch, time_of):
    """Replace the simulations seen by :mod:`cvtsim.analysis.min_time` by ``time_of(g)``
    -> (traversal time, slips), to test the search itself."""
    def fake_batch(vehicle, ratios, settings=None, solver=None, progress=None):
        ratios = np.atleast_1d(np.asarray(ratios, dtype=float))
        pairs = [time_of(float(g)) for g in ratios]
        nan = np.full(len(ratios), np.nan)
        return BatchSummary(ratios, np.array([p[0] for p in pairs]), nan, nan, nan, nan,
                            np.array([p[1] for p in pairs]), nan,
                            np.array(["completed"] * len(ratios), dtype=object))

    def fake_run(vehicle, ratio, settings=None, solver=None):
        t, s = time_of(float(ratio))
        return types.SimpleNamespace(traversal_time=t, wheel_slip=s)

    monkeypatch.setattr(min_time, "simulate_batch", fake_batch)
    monkeypatch.setattr(min_time, "simulate", fake_run)


def fake_traction(ratio):
    return TractionLimit(FOUND, "", ratio, ratio + 0.5 * TOL, TOL, ratio,
                         (ratio / 64, ratio * 64), 0, None, None, None)


def test_a_minimum_at_the_jump_of_the_slip_onset_is_found(monkeypatch):
    # Time falls towards a smooth minimum at 10, but jumps up by 0.3 s where
    # the tyres start to slip at 8: the least time is at the onset's grip side.
    onset = 8.0

    def time_of(g):
        return 1.0 + (g - 10.0) ** 2 / 100 + (0.3 if g > onset else 0.0), g > onset

    synthetic(monkeypatch, time_of)
    minimum = min_time_ratio(None, FAST, SOLVER, traction=fake_traction(onset))
    assert minimum.ratio == pytest.approx(onset, abs=TOL)
    assert not minimum.wheel_slip


def test_a_minimum_in_the_slip_region_is_refined_to_the_tolerance(monkeypatch):
    def time_of(g):
        return 1.0 + (g - 11.3) ** 2 / 100 + (0.01 if g > 8.0 else 0.0), g > 8.0

    synthetic(monkeypatch, time_of)
    minimum = min_time_ratio(None, FAST, SOLVER, traction=fake_traction(8.0))
    assert minimum.ratio == pytest.approx(11.3, abs=TOL)
    assert minimum.wheel_slip


def test_the_coarse_bracket_moves_when_the_minimum_is_at_its_end(monkeypatch):
    # Centre 8: the first bracket is [8/3, 24]; a minimum at 40 lies beyond it.
    def time_of(g):
        return 1.0 + (math.log(g) - math.log(40.0)) ** 2, False

    synthetic(monkeypatch, time_of)
    minimum = min_time_ratio(None, FAST, SOLVER, traction=fake_traction(8.0))
    assert minimum.ratio == pytest.approx(40.0, abs=TOL)
    assert minimum.sweep.gearbox_ratio.max() > 40.0


def test_runs_that_cover_no_distance_are_never_the_minimum(monkeypatch):
    def time_of(g):
        return (float("nan"), False) if g < 9.0 else (1.0 + (g - 7.0) ** 2, False)

    synthetic(monkeypatch, time_of)
    minimum = min_time_ratio(None, FAST, SOLVER, traction=fake_traction(8.0))
    assert minimum.ratio == pytest.approx(9.0, rel=0.08)  # the coarse grid's 7 % spacing
    assert math.isfinite(minimum.traversal_time)


# -- optimize and compare ----------------------------------------------------------------

OPTIMUM_KEYS = {"analytic_ratio", "traction_limited_ratio", "min_time_ratio",
                "analytic_traversal_time", "traction_limited_traversal_time",
                "min_time_traversal_time", "improvement_percent"}


@pytest.mark.slow
def test_optimize_gives_the_three_ratios_and_the_improvement():
    car = reference_car()
    result = optimize(car, FAST, SOLVER)
    data = json.loads(result.to_json())
    assert OPTIMUM_KEYS <= set(data)
    assert data == json.loads(json.dumps(result.summary()))
    assert result.analytic_ratio == pytest.approx(analytic_ratio(car), rel=1e-12)
    alone = traction_limited_ratio(car, FAST, SOLVER)
    # The stepping solver's steps (5 ms) pass over the shortest slides: its
    # own grip/slip pair lies at or above the model's (issue 10, item 7).
    assert result.traction_limited_ratio >= alone.ratio
    assert not simulate(car, result.traction_limited_ratio, FAST, SOLVER).wheel_slip
    assert simulate(car, result.traction.slipping_ratio, FAST, SOLVER).wheel_slip
    assert result.traction_limited_traversal_time == simulate(
        car, result.traction_limited_ratio, FAST, SOLVER).traversal_time
    assert result.analytic_traversal_time == simulate(
        car, result.analytic_ratio, FAST, SOLVER).traversal_time
    t_a, t_t = result.analytic_traversal_time, result.traction_limited_traversal_time
    assert result.improvement_percent == pytest.approx((t_a - t_t) / t_a * 100, rel=1e-12)
    assert result.min_time_traversal_time <= t_t
    text = result.text_table()
    assert "traction-limited" in text and "%" in text


@pytest.mark.slow
def test_compare_shows_what_differs_and_each_result():
    car = reference_car()
    heavier = car.replace(mass=car.mass + 20.0)
    result = compare([("base", car, FAST), ("heavier", heavier, FAST)],
                     gearbox_ratio=8.0, solver=SOLVER)
    assert result.labels == ["base", "heavier"]
    assert set(result.differences) == {"mass"}
    assert result.differences["mass"] == {"base": car.mass, "heavier": heavier.mass}
    for entry, vehicle in zip(result.entries, (car, heavier)):
        assert entry.traction.ratio == traction_limited_ratio(vehicle, FAST, SOLVER).ratio
        assert entry.at_named_ratio.gearbox_ratio == 8.0
        assert entry.at_traction_limit.gearbox_ratio == entry.traction.ratio
    data = json.loads(result.to_json())
    assert [v["label"] for v in data["vehicles"]] == ["base", "heavier"]
    assert data["vehicles"][1]["at_named_ratio"]["traversal_time"] == pytest.approx(
        result.entries[1].at_named_ratio.traversal_time)
    table = result.text_table()
    assert "mass [kg]" in table and "heavier" in table
    assert "at the traction-limited ratio" in table and "at the least-time ratio" in table


@pytest.mark.slow
def test_compare_uses_each_vehicles_own_ratio_by_default_and_sees_settings():
    car = reference_car()
    other = car.with_ratio(7.5)
    result = compare([("a", car, FAST), ("b", other, RunSettings(time_step=0.004))],
                     solver=SOLVER)
    assert [e.named_ratio for e in result.entries] == [car.gearbox_ratio, 7.5]
    assert set(result.differences) == {"gearbox_ratio", "time_step"}


@pytest.mark.slow
@pytest.mark.parametrize("vehicles, ratio", [
    ([], None),
    ([("a", "not a vehicle", FAST)], None),
    ([("a", None, FAST, 1)], None),
    ("ratio as settings", None),
    ("same", None),
    ("ok", -1.0),
    ("ok", float("nan")),
])
def test_compare_refuses_bad_input(vehicles, ratio):
    car = reference_car()
    if vehicles == "same":
        vehicles = [("a", car, FAST), ("a", car, FAST)]
    elif vehicles == "ratio as settings":
        vehicles = [("a", car, 8.0)]  # the third item is a RunSettings, not a ratio
    elif vehicles == "ok":
        vehicles = [("a", car, FAST)]
    with pytest.raises(ParameterError):
        compare(vehicles, gearbox_ratio=ratio, solver=SOLVER)


# -- the API the CLI wires in ---------------------------------------------------------

@pytest.mark.parametrize("function, parameters", [
    (parse_ratios, ["text"]),
    (sweep, ["vehicle", "ratios", "settings", "solver", "progress", "designs",
             "executor", "scheduler"]),
    (traction_limited_ratio, ["vehicle", "settings", "solver", "tolerance",
                              "min_ratio", "max_ratio"]),
    (min_time_ratio, ["vehicle", "settings", "solver", "traction", "tolerance",
                      "progress"]),
    (optimize, ["vehicle", "settings", "solver", "progress"]),
    (compare, ["vehicles", "gearbox_ratio", "solver"]),
])
def test_documented_arguments_exist(function, parameters):
    assert list(inspect.signature(function).parameters) == parameters


def test_unknown_keyword_arguments_are_refused():
    with pytest.raises(TypeError):
        optimize(reference_car(), FAST, SOLVER, ratios="7:9:1")


@pytest.mark.slow
def test_optimum_and_compare_export_csv():
    import csv as _csv
    import io as _io

    from cvtsim.io.vehiclefile import reference_vehicle

    car = reference_vehicle()
    optimum = optimize(car)
    rows = list(_csv.DictReader(_io.StringIO(optimum.to_csv())))
    assert [r["optimum [-]"] for r in rows] == ["analytic", "traction_limited", "min_time"]
    assert float(rows[1]["gearbox_ratio [-]"]) == pytest.approx(optimum.traction_limited_ratio,
                                                                rel=1e-9)
    heavy = car.replace(mass=250.0)
    result = compare([("ref", car, None), ("heavy", heavy, None)])
    rows = list(_csv.DictReader(_io.StringIO(result.to_csv())))
    assert len(rows) == 4  # two vehicles, each at its traction-limited and its own ratio
    assert {r["mass [kg]"] for r in rows} == {"226.8", "250"}
    named = [r for r in rows if r["ratio_kind [-]"] == "named"]
    assert [float(r["gearbox_ratio [-]"]) for r in named] == [car.gearbox_ratio] * 2


def test_a_car_that_cannot_start_at_any_ratio_is_said_so(reference):
    # Issue 10, item 9: a 1e9 N hitch: no ratio slips because no ratio moves
    # the car; "traction does not limit the ratio" was the answer.
    car = reference.replace(hitch_force_longitudinal=1e9)
    limit = traction_limited_ratio(car)
    assert limit.status == CANNOT_START_AT_ANY_RATIO and limit.ratio is None
    assert limit.message.startswith("the car cannot start at any gearbox ratio up to ")
    assert "traction does not limit" not in limit.message
    # A car that moves and never slips still says so.
    assert traction_limited_ratio(
        reference.replace(primary_inertia=0.0116, transmission_inertia=0.00485)).status \
        == NEVER_SLIPS


def test_the_ratio_tolerance_is_relative_below_one(reference):
    # Issue 10, item 9: behind a final drive of 1000 the traction-limited
    # gearbox ratio is about 0.008, and the absolute 1e-3 was 12 % of it. Below
    # a ratio of 1 the default resolution is 1e-3 of the ratio; above it the
    # paper's 1e-3 (so the reference car's answers do not move).
    assert ratio_tolerance(8.03) == RATIO_TOLERANCE
    assert ratio_tolerance(0.008) == pytest.approx(8e-6)
    car = reference.replace(final_drive_ratio=1000.0)
    limit = traction_limited_ratio(car)
    assert limit.found and limit.ratio < 0.01
    assert limit.slipping_ratio - limit.ratio <= 1e-3 * limit.ratio
    assert not slips(car, limit.ratio) and slips(car, limit.slipping_ratio)
    # The overall ratio at the limit is the reference car's (8.0314 at N_f = 1),
    # to the tolerance: the same car with its reduction moved to the final drive.
    assert limit.ratio * 1000.0 == pytest.approx(8.0314, rel=2e-3)
