"""Issue 10's fuzzing, kept as a property test over random valid vehicles:
both solvers finish (no crash, no hang), give no NaN, list their phases in
order and their slides within the run, and no speed exceeds what the car's
wheels can reach."""

import math
import signal
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings
from cvtsim.results.run import CANNOT_START, COMPLETED, DISTANCE_NOT_COVERED
from cvtsim.simulate import simulate
from tests.support.alarm import with_guard
from tests.support.strategies import vehicles

#: max_time bounds the longest legitimate run (a slide that lasts to it); at
#: 60 s the slowest fuzzed exact run takes about 1.5 s and a 2 ms stepping
#: run 0.3 s, so HANG_GUARD is a hang, not a slow machine.
RUN = RunSettings(time_step=2e-3, max_time=60.0)
HANG_GUARD = 10  # [s]


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="needs SIGALRM")
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles(), st.sampled_from(["exact", "stepping"]))
def test_every_random_vehicle_runs_cleanly(vehicle, solver):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (the stepping solver's skipped-phase warning)
        run = with_guard(lambda: simulate(vehicle, None, RUN, solver), HANG_GUARD)
    assert run.status in (COMPLETED, CANNOT_START, DISTANCE_NOT_COVERED)
    text = run.to_json()
    assert "NaN" not in text and "Infinity" not in text
    for name, column in run.series.items():
        if column.dtype.kind == "f":
            assert np.all(np.isfinite(column)), name
    end = float(run.series["time"][-1])
    assert 0.0 <= end <= RUN.max_time + RUN.time_step
    # Phases in order, each a stretch of the run, one after another.
    for span in run.phases:
        assert 0.0 <= span.start_time <= span.end_time <= end + 1e-9, span
    for before, after in zip(run.phases, run.phases[1:]):
        assert after.start_time == pytest.approx(before.end_time, abs=1e-9)
    # Slides within the run, in order, not overlapping.
    for span in run.slips:
        assert 0.0 <= span.start_time <= span.end_time <= end + 1e-9, span
    for before, after in zip(run.slips, run.slips[1:]):
        assert after.start_time >= before.end_time - 1e-9
    assert run.slip_time == pytest.approx(sum(s.end_time - s.start_time for s in run.slips),
                                          abs=1e-9 + RUN.time_step)
    # Speeds: never backwards; gripping, never above the top speed; sliding
    # (eq 28 leaves drag out, so a slide may carry the car past it), never
    # above the wheels' surface speed at the governed engine speed (the
    # governor holds the wheels there, and the car cannot outrun them).
    speed, wheels = run.series["speed"], run.series["wheel_speed"]
    assert speed.min() >= 0.0 and wheels.min() >= 0.0
    governed = float(np.ravel(Model.of(vehicle, None).bounds())[-1])
    assert speed.max() <= governed * (1 + 1e-9) and wheels.max() <= governed * (1 + 1e-9)
    if not run.wheel_slip and run.top_speed > 0:
        assert speed.max() <= run.top_speed * (1 + 1e-9) + 1e-12
    if run.completed:
        assert math.isfinite(run.traversal_time) and 0 < run.traversal_time <= end + 1e-9
