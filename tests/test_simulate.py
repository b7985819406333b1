"""The simulation API over random valid vehicles: both solvers finish or say
why, and agree with each other."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.results.run import CANNOT_START, COMPLETED, DISTANCE_NOT_COVERED
from cvtsim.simulate import BatchSummary, simulate, simulate_batch
from tests.support.strategies import vehicles

RUN = RunSettings(time_step=2e-3, max_time=120.0)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles())
def test_exact_solver_finishes_or_says_why_and_agrees_with_stepping(vehicle):
    exact = simulate(vehicle, None, RUN, solver="exact")
    assert exact.status in (COMPLETED, CANNOT_START, DISTANCE_NOT_COVERED)
    if not exact.completed:
        assert exact.message
    else:
        assert math.isfinite(exact.traversal_time) and exact.traversal_time > 0
        assert math.isfinite(exact.speed_at_distance) and exact.speed_at_distance > 0
    assert "NaN" not in exact.to_json()
    stepping = simulate(vehicle, None, RUN, solver="stepping")
    # Both read the same model: whether the car starts is decided at rest.
    assert (exact.status == CANNOT_START) == (stepping.status == CANNOT_START)
    assert exact.top_speed == pytest.approx(stepping.top_speed, rel=1e-9)
    if exact.completed and stepping.completed and not exact.wheel_slip \
            and not stepping.wheel_slip:
        # The stepping solver is first order: at 2 ms its traversal time is off
        # by about a step per phase change (a few ms on a run of seconds); 1 %
        # bounds that for every car of the strategy, whose runs last 2-60 s.
        assert stepping.traversal_time == pytest.approx(exact.traversal_time, rel=1e-2)


@pytest.mark.slow
def test_batch_matches_single_runs_for_both_solvers(reference):
    ratios = [6.0, 7.23, 8.03, 9.0]
    for solver in ("exact", "stepping"):
        batch = simulate_batch(reference, ratios, RUN, solver=solver)
        assert isinstance(batch, BatchSummary) and len(batch) == 4
        single = [simulate(reference, r, RUN, solver=solver) for r in ratios]
        np.testing.assert_allclose(batch.traversal_time, [r.traversal_time for r in single],
                                   rtol=1e-12)
        assert list(batch.wheel_slip) == [r.wheel_slip for r in single]


def test_unknown_solver_is_refused(reference):
    with pytest.raises(ValueError, match="solver"):
        simulate(reference, 8.0, RUN, solver="euler")


@pytest.mark.parametrize("solver", ["exact", "stepping"])
def test_an_overflowing_ratio_is_refused_without_numpy_warnings(reference, solver):
    # Issue 10, item 13: simulate(car, 1e308) printed numpy's "overflow
    # encountered in multiply" (the overall ratio, eq 6) before any answer.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParameterError, match=r"^gearbox_ratio = 1e\+308: makes "):
            simulate(reference, 1e308, solver=solver)


def test_the_papers_traction_check_off_level_ground_is_warned(reference):
    # Issue 18, item 2: eq 28 holds on level ground with no hitch only; off it
    # (5.380 s at -0.5 rad against 5.063 s on level ground) the paper's check
    # gave impossible answers with no warning.
    import warnings

    from cvtsim.errors import CvtsimWarning
    from cvtsim.simulate import simulate_batch

    with pytest.warns(CvtsimWarning, match=r'^traction_check = "paper" with grade not 0: eq 28 '
                                           r'holds on level ground with no hitch only.*'
                                           r'traction_check = "force"'):
        simulate(reference.replace(grade=0.1), 8.0)
    with pytest.warns(CvtsimWarning, match=r"with grade not 0"):
        simulate_batch(reference, {"gearbox_ratio": [8.03, 8.03], "grade": [-0.5, 0.0]})
    with pytest.warns(CvtsimWarning, match=r"with hitch_force_longitudinal not 0"):
        simulate(reference.replace(hitch_force_longitudinal=100.0), 8.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CvtsimWarning)
        simulate(reference, 8.0)  # level ground, no hitch
        simulate(reference.replace(grade=0.1, traction_check="force"), 8.0)
        simulate_batch(reference, [8.0, 9.0])
