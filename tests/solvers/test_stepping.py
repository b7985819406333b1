"""The paper's time-stepping solver: physics and numerics."""

import importlib
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from cvtsim.errors import ParameterError
from cvtsim.model.limits import slip_onset, top_speed
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings
from cvtsim.physics import cvt
from cvtsim.results.run import CANNOT_START, COMPLETED, DISTANCE_NOT_COVERED
from cvtsim.solvers.stepping import simulate_stepping
from tests.support.strategies import vehicles

NO_SLIP_RATIO = 7.5  # between the reference's analytic (7.23) and slip-onset (8.03) ratios


def _phase_slice(run, name):
    index = cvt.PHASES.index(name)
    rows = np.nonzero(run.series["phase"] == index)[0]
    return slice(rows[0], rows[-1] + 1)


def _energy_residual(run, vehicle, name):
    """(work of eq 6's tractive force - kinetic energy gained - work against drag
    and rolling resistance) / work, over one fixed-ratio phase (trapezoid rule)."""
    sl = _phase_slice(run, name)
    s = run.series
    dist, v = s["distance"][sl], s["speed"][sl]
    ratio = s["overall_ratio"][sl][0]
    inertia = ((vehicle.primary_inertia + vehicle.transmission_inertia) * ratio**2
               + vehicle.wheel_inertia)
    work = np.trapezoid(s["tractive_force"][sl], dist)
    kinetic = 0.5 * (vehicle.mass + inertia / vehicle.tyre_radius**2) * (v[-1]**2 - v[0]**2)
    losses = np.trapezoid(s["drag_force"][sl] + s["rolling_resistance_force"][sl], dist)
    return (work - kinetic - losses) / work


@pytest.mark.slow
@pytest.mark.parametrize("phase", ["low", "overdrive"])
def test_energy_balance_in_fixed_ratio_phases(reference, phase):
    # Work of the tractive force = translational + rotational kinetic energy gained
    # + work against drag and rolling resistance. Eqs 9-10 hold the acceleration
    # for a step and the work is summed by the trapezoid rule, so the residual is
    # O(dt): below 1e-3 at 1 ms, and it must shrink as the step does.
    residuals = []
    for dt in (2e-3, 1e-3, 5e-4):
        run = simulate_stepping(reference, NO_SLIP_RATIO, RunSettings(time_step=dt))
        assert not run.wheel_slip
        residuals.append(abs(_energy_residual(run, reference, phase)))
    assert residuals[1] < 1e-3
    assert residuals[2] < residuals[1] < residuals[0]


def test_shifting_phase_energy_does_not_close_with_paper_inertia(reference):
    # Model-notes: eq 13 charges (I_e + I_t) N_tf^2 with N_tf falling while the
    # engine turns at constant speed, so the kinetic energy of a fixed inertia
    # cannot balance the work there. The balance closes with the paper's own
    # inertia force J(v) a / r^2 integrated over distance instead.
    run = simulate_stepping(reference, NO_SLIP_RATIO, RunSettings(time_step=5e-4))
    sl = _phase_slice(run, "shifting")
    s = run.series
    dist, v, a = s["distance"][sl], s["speed"][sl], s["acceleration"][sl]
    inertia = ((reference.primary_inertia + reference.transmission_inertia)
               * s["overall_ratio"][sl]**2 + reference.wheel_inertia)
    work = np.trapezoid(s["tractive_force"][sl], dist)
    losses = np.trapezoid(s["drag_force"][sl] + s["rolling_resistance_force"][sl], dist)
    inertia_work = np.trapezoid(inertia * a / reference.tyre_radius**2, dist)
    translational = 0.5 * reference.mass * (v[-1]**2 - v[0]**2)
    assert (work - translational - inertia_work - losses) / work == pytest.approx(0, abs=1e-3)


@pytest.mark.slow
def test_converges_first_order_in_the_step(reference):
    # Eqs 9-10 evaluate the acceleration at the start of each step: a first-order
    # method. The time to top speed (a smooth integral over the whole run) shows it
    # cleanly: halving dt roughly halves its change.
    runs = [simulate_stepping(reference, NO_SLIP_RATIO, RunSettings(time_step=dt))
            for dt in (4e-3, 2e-3, 1e-3, 5e-4, 6.25e-5)]
    top = np.array([r.time_to_top_speed for r in runs])
    diffs = np.abs(np.diff(top[:-1]))
    ratios = diffs[1:] / diffs[:-1]
    assert np.all((ratios > 0.3) & (ratios < 0.7)), (top, ratios)
    # The traversal time's error is of the order of the step (the paper's
    # claim): within 0.5 dt of a run at 1/16 of the step, for every dt.
    finest = runs[-1].traversal_time
    for run in runs[:-1]:
        assert abs(run.traversal_time - finest) < 0.5 * run.settings.time_step


def test_summary_is_consistent_with_the_series(reference):
    run = simulate_stepping(reference, NO_SLIP_RATIO)
    assert run.status == COMPLETED and not run.wheel_slip
    s = run.series
    # traversal time lies in the step that crosses the distance
    k = np.searchsorted(s["distance"], run.settings.distance)
    assert s["time"][k - 1] <= run.traversal_time <= s["time"][k] + 1e-12
    assert s["speed"][k - 1] <= run.speed_at_distance <= s["speed"][k] + 1e-12
    # governor-limited top speed (Table I's mechanism)
    assert run.top_speed_limit == "governor"
    assert run.top_speed == pytest.approx(Model.of(reference, NO_SLIP_RATIO).boundaries[3])
    assert s["speed"].max() == pytest.approx(run.top_speed, rel=1e-12)
    assert run.distance_to_top_speed > run.settings.distance
    names = [p.name for p in run.phases]
    assert names == list(cvt.PHASES)
    for before, after in zip(run.phases, run.phases[1:]):
        assert before.end_time == pytest.approx(after.start_time)
    # every phase starts at the speed its boundary says (within one step's change)
    for span, boundary in zip(run.phases[1:], Model.of(reference, NO_SLIP_RATIO).boundaries):
        assert span.start_speed == pytest.approx(boundary, abs=0.01)


def test_table1_top_speeds_from_runs(reference):
    # Table I: 17.864 m/s at 7.23 and 16.084 m/s at 8.03 (rounded to 1e-3; the
    # ratios are rounded to 0.01, which is 7e-4 relative in speed)
    for ratio, speed in ((7.23, 17.864), (8.03, 16.084)):
        assert simulate_stepping(reference, ratio).top_speed == pytest.approx(speed, rel=7e-4)


@pytest.mark.slow
def test_slip_starts_where_the_traction_check_says(reference):
    ratio = 9.0
    model = Model.of(reference, ratio)
    onset = slip_onset(model)
    assert onset is not None
    run = simulate_stepping(reference, ratio, RunSettings(time_step=2.5e-4))
    assert run.wheel_slip and run.slip_time > 0
    first = run.slips[0]
    # the step that first slips starts within one step's speed change of the onset
    assert first.start_speed == pytest.approx(onset, abs=0.01)
    # the tyres grip again with the wheels back at vehicle speed
    s = run.series
    after = np.searchsorted(s["time"], first.end_time) + 1
    assert not s["wheel_slip"][after]
    assert s["wheel_speed"][after] == pytest.approx(s["speed"][after], rel=1e-12)
    # while sliding the wheels run ahead of the car and the car moves at eq 28 with mu_k
    sliding = s["wheel_slip"]
    assert np.all(s["wheel_speed"][sliding] >= s["speed"][sliding] - 1e-12)
    np.testing.assert_allclose(s["acceleration"][sliding],
                               model.road(s["speed"][sliding]).sliding_acceleration, rtol=1e-12)


def test_no_slip_below_onset(reference):
    run = simulate_stepping(reference, NO_SLIP_RATIO)
    assert not run.wheel_slip and run.slip_time == 0
    assert slip_onset(Model.of(reference, NO_SLIP_RATIO)) is None


def test_car_that_cannot_start(reference):
    heavy_uphill = reference.replace(grade=math.radians(40), static_friction=0.9)
    run = simulate_stepping(heavy_uphill, 3.0)
    assert run.status == CANNOT_START
    assert run.traversal_time is None
    assert "cannot start" in run.message


def test_drag_limited_run_still_covers_the_distance(reference):
    draggy = reference.replace(frontal_area=6.0)
    speed, limit, finite = top_speed(Model.of(draggy, NO_SLIP_RATIO))
    assert limit == "resistance" and not finite
    run = simulate_stepping(draggy, NO_SLIP_RATIO, RunSettings(time_step=2e-3))
    assert run.completed
    assert run.time_to_top_speed is None and run.distance_to_top_speed is None
    assert run.top_speed == pytest.approx(speed)
    assert run.series["speed"].max() < speed
    # at its top speed drag and rolling resistance balance the drive (eq 15 = 0)
    assert Model.of(draggy, NO_SLIP_RATIO).power_limited_acceleration(speed) == pytest.approx(
        0, abs=1e-9)


def test_max_time_ends_a_run_that_cannot_finish(reference):
    run = simulate_stepping(reference, NO_SLIP_RATIO,
                            RunSettings(distance=1000.0, time_step=1e-2, max_time=5.0))
    assert run.status == DISTANCE_NOT_COVERED
    assert "max_time" in run.message
    assert run.series["time"][-1] == pytest.approx(5.0)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles())
def test_every_valid_vehicle_finishes_or_says_why(vehicle):
    run = simulate_stepping(vehicle, None, RunSettings(time_step=5e-3, max_time=120.0))
    assert run.status in (COMPLETED, CANNOT_START, DISTANCE_NOT_COVERED)
    if run.completed:
        assert math.isfinite(run.traversal_time) and run.traversal_time > 0
        assert math.isfinite(run.speed_at_distance) and run.speed_at_distance > 0
        assert math.isfinite(run.top_speed) and run.top_speed > 0
        assert math.isfinite(run.slip_time) and run.slip_time >= 0
        assert run.speed_at_distance <= max(run.top_speed, run.series["speed"].max()) + 1e-9
    else:
        assert run.message
    for column in run.series.values():
        assert np.all(np.isfinite(column.astype(float)))
    json_text = run.to_json()
    assert "NaN" not in json_text and "Infinity" not in json_text


def test_tyres_at_the_limit_without_sliding_speed_are_one_slip(reference):
    # kinetic = static friction: the wheels never run ahead of the car, the tyres
    # sit at the traction limit. Each such step moved at eq 28's acceleration for
    # its whole length, and consecutive ones are one interval.
    car = reference.replace(kinetic_friction=reference.static_friction)
    run = simulate_stepping(car, 9.0, RunSettings(time_step=1e-3))
    assert run.wheel_slip
    steps_at_limit = int(np.count_nonzero(run.series["wheel_slip"]))
    assert run.slip_time == pytest.approx(steps_at_limit * 1e-3, abs=2e-3)
    for before, after in zip(run.slips, run.slips[1:]):
        assert after.start_time > before.end_time + 0.5e-3  # separated, else joined


def test_a_step_too_fine_for_max_time_is_refused():
    with pytest.raises(ParameterError, match="time_step"):
        RunSettings(time_step=1e-6, max_time=600.0)
    assert RunSettings(time_step=1e-6, max_time=60.0).time_step == 1e-6


def test_a_summary_records_nothing_and_says_the_same(reference):
    # Issue 10, item 2: record=False keeps no series (memory flat in the run's
    # length) and no phase spans; every summary figure is the recorded run's,
    # to the bit (the same steps).
    settings = RunSettings(time_step=1e-3)
    full = simulate_stepping(reference, 9.0, settings)
    bare = simulate_stepping(reference, 9.0, settings, record=False)
    assert bare.series == {} and bare.phases == ()
    assert full.series["time"].size > 5000 and full.phases
    for name in ("traversal_time", "speed_at_distance", "top_speed", "time_to_top_speed",
                 "distance_to_top_speed", "slip_time", "status", "slips"):
        assert getattr(bare, name) == getattr(full, name), name


def test_a_stepping_batch_records_no_series(reference, monkeypatch):
    simulate_module = importlib.import_module("cvtsim.simulate")

    seen = []

    def spy(*args, **kwargs):
        seen.append(kwargs.get("record"))
        return simulate_stepping(*args, **kwargs)

    monkeypatch.setattr(simulate_module, "simulate_stepping", spy)
    batch = simulate_module.simulate_batch(reference, [7.5, 9.0], RunSettings(time_step=5e-3),
                                           solver="stepping")
    assert seen == [False, False]
    assert batch.wheel_slip.tolist() == [False, True]


def test_a_series_that_would_not_fit_is_refused_up_front(reference):
    # Issue 10, item 2: 1e5 m at 6e-6 s (a step RunSettings accepts) would
    # record 1e8 rows (max_time 600 s); refused before a step is taken, naming
    # time_step and the step that would fit. A summary of the same run is allowed.
    from cvtsim.solvers.stepping import MAX_SERIES_ROWS

    settings = RunSettings(time_step=6e-6, distance=1e5)
    with pytest.raises(ParameterError, match=r"^time_step = 6e-06: makes a time series of "
                       r"1e\+08 rows for this 600 s run, more than 2e\+06: a step of at least "
                       r"0\.0003 s"):
        simulate_stepping(reference, None, settings)
    # The run's length comes from the exact solver, not max_time: the
    # reference run ends at its top speed, 7.7 s, so 1 us makes 7.7e6 rows.
    settings = RunSettings(time_step=1e-6, max_time=60.0)
    assert settings.max_time / settings.time_step > MAX_SERIES_ROWS
    with pytest.raises(ParameterError, match="time_step = 1e-06: makes a time series of 7.7"):
        simulate_stepping(reference, None, settings)


def test_a_step_that_skips_a_phase_is_warned_of(reference):
    # Issue 10, item 7: at 1 s the reference run's low phase (shorter than that)
    # has no step, so its equations are never evaluated: one warning naming
    # time_step and the phase. At 0.1 s every phase has a step: no warning.
    from cvtsim.errors import CvtsimWarning

    with pytest.warns(CvtsimWarning, match=r"^time_step = 1 s: no step falls in the low phase"):
        run = simulate_stepping(reference, 8.0314, RunSettings(time_step=1.0))
    assert "low" not in [p.name for p in run.phases]
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", CvtsimWarning)
        run = simulate_stepping(reference, 8.0314, RunSettings(time_step=0.1))
    assert [p.name for p in run.phases] == list(cvt.PHASES)
