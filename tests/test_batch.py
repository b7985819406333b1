"""A batch in which any input varies per design (simulate_batch): row by row
the figures of single runs with that design's inputs set."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import designs_of, simulate, simulate_batch
from tests.support.strategies import vehicles

RUN = RunSettings(time_step=2e-3, max_time=120.0)

#: Inputs a batch may vary, each with a factor range that keeps a random
#: valid vehicle valid (the engine speeds keep their order: see below).
SCALED = {
    "mass": (0.8, 1.25), "static_friction": (0.9, 1.0), "rolling_resistance_coefficient":
    (0.5, 1.5), "drag_coefficient": (0.5, 1.5), "tyre_radius": (0.9, 1.1),
    "primary_inertia": (0.5, 2.0), "wheel_inertia": (0.5, 2.0),
    "gearbox_efficiency": (0.9, 1.0), "idle_clutch_torque": (0.95, 1.05),
}

#: The figures compared, and how closely: a batch and a single run do the
#: same arithmetic on each design, but Newton's iterations stop when the
#: whole batch has converged and the scanner's coarse pass may sample a
#: design differently, so they agree to the solver's accuracy (1e-9 s; the
#: solver itself converges to ~1e-10 s on the hardest random vehicles).
FIGURES = ("traversal_time", "speed_at_distance", "top_speed", "time_to_top_speed",
           "distance_to_top_speed", "slip_time")
TOL = 1e-9


def _same_as_single_runs(vehicle, batch, rows):
    for i in rows:
        changes = {k: float(v[i]) for k, v in batch.inputs.items() if k != "gearbox_ratio"}
        run = simulate(vehicle.replace(**changes), float(batch.gearbox_ratio[i]), RUN)
        assert run.status == batch.status[i]
        assert run.wheel_slip == bool(batch.wheel_slip[i])
        assert run.top_speed_limit == batch.top_speed_limit[i]
        for name in FIGURES:
            want = getattr(run, name)
            got = float(getattr(batch, name)[i])
            if want is None:
                assert np.isnan(got), name
            else:
                assert got == pytest.approx(want, abs=TOL, rel=TOL), (name, i)


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles(), st.sampled_from(sorted(SCALED)), st.integers(0, 2**32 - 1))
def test_a_batch_varying_any_input_gives_the_single_runs(vehicle, name, seed):
    rng = np.random.default_rng(seed)
    lo, hi = SCALED[name]
    base = getattr(vehicle, name)
    values = base * rng.uniform(lo, hi, 6)
    if name == "static_friction":
        values = np.maximum(values, vehicle.kinetic_friction)
    ratios = vehicle.gearbox_ratio * rng.uniform(0.6, 1.6, 6)
    try:
        columns = designs_of(vehicle, {name: values, "gearbox_ratio": ratios})
    except ParameterError:
        return  # a scaled value that is not a valid vehicle (refused, tested below)
    batch = simulate_batch(vehicle, columns, RUN)
    assert set(batch.inputs) == {name, "gearbox_ratio"}
    _same_as_single_runs(vehicle, batch, range(6))


def test_a_grid_of_shift_speed_and_ratio(reference):
    """shift_speed x gearbox_ratio as a grid: 3 x 4 designs, each row the
    single run with that shift speed and ratio."""
    batch = simulate_batch(reference, {"shift_speed": np.array([[3300.0], [3500.0], [3700.0]]),
                                       "gearbox_ratio": np.array([[6.5, 7.5, 8.5, 9.5]])}, RUN)
    assert len(batch) == 12
    np.testing.assert_array_equal(batch.inputs["shift_speed"], np.repeat([3300.0, 3500, 3700], 4))
    np.testing.assert_array_equal(batch.gearbox_ratio, np.tile([6.5, 7.5, 8.5, 9.5], 3))
    assert batch.wheel_slip.any() and not batch.wheel_slip.all()
    _same_as_single_runs(reference, batch, range(12))


def test_a_batch_of_one_design_carries_what_it_varied(reference):
    """A batch of one design holds its inputs as floats (one run's arithmetic);
    its row still names every input the design set, as a longer batch's do,
    and gives the single run with them, to the bit."""
    batch = simulate_batch(reference, {"mass": [300.0], "gearbox_ratio": [8.0]}, RUN)
    assert set(batch.inputs) == {"mass", "gearbox_ratio"}
    assert float(batch.inputs["mass"][0]) == 300.0
    two = simulate_batch(reference, {"mass": [300.0, 300.0], "gearbox_ratio": [8.0, 8.0]}, RUN)
    assert float(batch.traversal_time[0]) == float(two.traversal_time[0])
    _same_as_single_runs(reference, batch, range(1))


def test_the_stepping_batch_gives_its_single_runs(reference):
    batch = simulate_batch(reference, {"mass": [200.0, 260.0], "gearbox_ratio": [8.0, 9.0]},
                           RUN, solver="stepping")
    for i in range(2):
        run = simulate(reference.replace(mass=float(batch.inputs["mass"][i])),
                       float(batch.gearbox_ratio[i]), RUN, solver="stepping")
        assert float(batch.traversal_time[i]) == run.traversal_time  # same arithmetic


def test_a_design_that_is_no_vehicle_is_refused_with_its_row(reference):
    with pytest.raises(ParameterError, match=r"^governed_speed = 3800: must be at least "
                       r"shift_speed = 5000 rpm \(design row 1\)$"):
        designs_of(reference, {"shift_speed": [3000.0, 5000.0]})
    with pytest.raises(ParameterError, match=r"gearbox_ratio = -1: .*\(design row 2\)"):
        designs_of(reference, {"gearbox_ratio": [7.0, 8.0, -1.0]})
    with pytest.raises(ParameterError, match=r"^mass = nan: must be a finite number"):
        designs_of(reference, {"mass": [float("nan")]})
    with pytest.raises(ParameterError, match=r"^shift_sped = \(in designs\): must be an input"):
        designs_of(reference, {"shift_sped": [3000.0]})
    with pytest.raises(ParameterError, match=r"^designs = mass, gearbox_ratio: must be arrays"):
        designs_of(reference, {"mass": [1.0, 2.0], "gearbox_ratio": [1.0, 2.0, 3.0]})


@pytest.mark.slow
def test_progress_moves_with_the_work(reference):
    """A large batch reports progress piece by piece, not 0 % then 100 %."""
    seen = []
    simulate_batch(reference, np.linspace(6.0, 10.0, 8200), RUN, progress=seen.append)
    assert len(seen) >= 2 and seen == sorted(seen) and seen[-1] == 8200
