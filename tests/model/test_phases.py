"""Each equation is written once: the solvers, the scanner and the series all
compose the leaf functions through cvtsim.model.phases, so changing one leaf
function changes every result."""

import numpy as np
import pytest

from cvtsim.model import phases
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings
from cvtsim.physics import cvt, engine
from cvtsim.simulate import simulate, simulate_batch

RUN = RunSettings(time_step=1e-3)


def _figures(car):
    exact = simulate(car, 8.0)
    stepping = simulate(car, 8.0, RUN, solver="stepping")
    batch = simulate_batch(car, [8.0, 9.0])
    return exact.traversal_time, stepping.traversal_time, float(batch.traversal_time[0])


def test_scaling_eq_16_changes_both_solvers(reference, monkeypatch):
    """Eq 16 scaled by 0.9: every solver's traversal time grows (less
    torque, a slower run), so none of them keeps a copy of eq 16."""
    before = _figures(reference)
    original = engine.engine_torque
    monkeypatch.setattr(engine, "engine_torque", lambda n, c=engine.PAPER_TORQUE_POLYNOMIAL:
                        0.9 * original(n, c))
    after = _figures(reference)
    for b, a in zip(before, after):
        assert a > b + 1e-3  # 10 % less torque: hundredths of a second at least


def test_changing_eq_20_changes_both_solvers(reference, monkeypatch):
    """Eq 20 (the engine speed while clutching) held at the engagement speed
    instead of rising from idle: the clutch passes more torque from rest
    (eq 24 rises with speed there), so every solver's run is quicker."""
    before = _figures(reference)

    def held(road_speed, idle_speed, engagement_speed, engagement_road_speed):
        return engagement_speed + 0.0 * road_speed

    monkeypatch.setattr(cvt, "clutching_engine_speed", held)
    after = _figures(reference)
    for b, a in zip(before, after):
        assert a < b - 1e-4


def test_by_phase_equals_one_phase_at_a_time(reference):
    model = Model.of(reference, 8.0)
    v = np.linspace(0.0, 1.05 * model.boundaries[3], 301)
    p = phases.phase_at(model, v)
    a = phases.power_limited_acceleration(model, v)
    for k in np.unique(p):
        sel = p == k
        np.testing.assert_array_equal(a[sel], phases.grip(model, int(k), v[sel], margin=False))


def test_floats_and_arrays_agree(reference):
    """The same composition on a float and on an array: equal to rounding
    (1e-14 relative: numpy and Python round a product or a power the same but
    for the last bit now and then)."""
    model = Model.of(reference, 8.0)
    for k, u in enumerate((1.0, 3.0, 8.0, 15.5, 16.5)):
        one = phases.grip(model, k, u)
        many = phases.grip(model, k, np.array([u, u]))
        np.testing.assert_allclose(many[0], one[0], rtol=1e-14)
        assert phases.slide(model, k, u, u + 0.5)[1] == pytest.approx(
            phases.slide(model, k, np.array([u]), np.array([u + 0.5]))[1][0], rel=1e-14)
