"""The run with the parts' shift (cvt_model = "parts"): the interpolant of
the shift curve within its stated error, the shifting phase on it, a flat
curve giving the paper's run, and the exact solver exact on it against an
independent quadrature."""

import numpy as np
import pytest
from scipy import integrate, optimize

from cvtsim.errors import ParameterError
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.model import cvt_parts, phases
from cvtsim.model.model import Model
from cvtsim.physics.cvt import SHIFTING
from cvtsim.physics.parts import shift
from cvtsim.physics.parts.shift_fit import fit_shift_curve, fitted_engine_speed, flat_shift_fit
from cvtsim.solvers.exact import simulate_exact
from cvtsim.solvers.stepping import simulate_stepping

LOADED = load_vehicle("baja2025")
BAJA = LOADED.vehicle
PARTS_CAR = BAJA.replace(cvt_model="parts")


def test_the_interpolant_is_within_its_stated_error_between_its_points():
    fit = fit_shift_curve(BAJA.cvt_parts, BAJA.torque_polynomial)
    assert 0 < fit.error < 3.0  # rpm, about 0.1 % of the shift speed
    travel = np.random.default_rng(20).uniform(shift.low_stop_travel(BAJA.cvt_parts),
                                               shift.high_stop_travel(BAJA.cvt_parts), 400)
    curve = shift.shift_curve(BAJA.cvt_parts, BAJA.torque_polynomial, travel)
    fitted = fitted_engine_speed(curve.engine_speed / curve.ratio, fit.secondary_low,
                                 fit.secondary_high, fit.coefficients)
    assert np.max(np.abs(fitted - curve.engine_speed)) <= 1.05 * fit.error
    assert (fit.low_ratio, fit.high_ratio) == pytest.approx(shift.ratio_range(BAJA.cvt_parts),
                                                           rel=1e-12)


def test_the_shifting_phase_follows_the_curve_and_its_stops():
    model = Model.of(PARTS_CAR)
    _, vs1, vs2, _ = model.boundaries
    low, high = shift.ratio_range(BAJA.cvt_parts)
    assert (model.cvt_low_ratio, model.cvt_high_ratio) == pytest.approx((low, high), rel=1e-12)
    u = np.linspace(vs1, vs2, 9)
    d = phases.drive(model, SHIFTING, u)
    assert d.cvt_ratio[0] == pytest.approx(low, rel=1e-12)
    assert d.cvt_ratio[-1] == pytest.approx(high, rel=1e-12)
    # eq 25 holds at every point: the engine speed, the ratio and the road speed agree
    assert d.engine_speed == pytest.approx(u * 30 / np.pi * d.overall_ratio / model.tyre_radius,
                                           rel=1e-12)
    assert d.engine_speed[0] == pytest.approx(shift.shift_speed(BAJA.cvt_parts,
                                                                BAJA.torque_polynomial), abs=3.0)


def test_a_flat_shift_curve_gives_the_papers_run(monkeypatch):
    flat = flat_shift_fit(BAJA.shift_speed, BAJA.cvt_low_ratio, BAJA.cvt_high_ratio)
    monkeypatch.setattr(cvt_parts, "cached_fit", lambda parts, torque: flat)
    for ratio in (6.0, 8.32):
        paper = simulate_exact(BAJA, ratio, LOADED.settings)
        parts = simulate_exact(PARTS_CAR, ratio, LOADED.settings)
        assert parts.traversal_time == pytest.approx(paper.traversal_time, rel=1e-12)
        assert parts.top_speed == pytest.approx(paper.top_speed, rel=1e-12)
        assert [p.start_time for p in parts.phases] == pytest.approx(
            [p.start_time for p in paper.phases], rel=1e-12, abs=1e-15)
        assert [t for s in parts.slips for t in (s.start_time, s.end_time)] == pytest.approx(
            [t for s in paper.slips for t in (s.start_time, s.end_time)], rel=1e-12)
        assert parts.speed_at_distance == pytest.approx(paper.speed_at_distance, rel=1e-12)


def test_the_exact_solver_is_exact_on_the_parts_shift():
    """At ratio 6 the tyres grip and the run ends while shifting: time and
    distance as integrals over speed, by scipy's adaptive quadrature."""
    run = simulate_exact(PARTS_CAR, 6.0, LOADED.settings)
    assert run.phases[-1].name == "shifting" and not run.slips
    model = Model.of(PARTS_CAR, 6.0)
    edges = [0.0, *model.boundaries[:2]]

    def a(v, p):
        return float(phases.grip(model, p, float(v), margin=False))

    def integral(fn, lo, hi, p):
        return integrate.quad(fn, lo, hi, args=(p,), epsabs=0, epsrel=1e-13, limit=200)[0]

    t0 = sum(integral(lambda v, p: 1 / a(v, p), edges[p], edges[p + 1], p) for p in (0, 1))
    s0 = sum(integral(lambda v, p: v / a(v, p), edges[p], edges[p + 1], p) for p in (0, 1))
    assert run.phases[2].start_time == pytest.approx(t0, rel=1e-10)

    def distance(v):
        return s0 + integral(lambda u, p: u / a(u, p), edges[2], v, SHIFTING) - 45.72

    v_end = optimize.brentq(distance, edges[2], model.boundaries[2], xtol=1e-14, rtol=1e-15)
    t_end = t0 + integral(lambda u, p: 1 / a(u, p), edges[2], v_end, SHIFTING)
    assert run.traversal_time == pytest.approx(t_end, rel=1e-9)


def test_the_stepping_solver_runs_the_parts_shift_too():
    exact = simulate_exact(PARTS_CAR, 6.0, LOADED.settings)
    stepped = simulate_stepping(PARTS_CAR, 6.0, LOADED.settings)
    assert stepped.traversal_time == pytest.approx(exact.traversal_time, abs=2e-3)


def test_the_paper_stays_the_default_and_parts_need_parts(reference):
    assert BAJA.cvt_model == "paper" and "cvt_model" not in BAJA.to_dict()
    assert PARTS_CAR.to_dict()["cvt_model"] == "parts"
    with pytest.raises(ParameterError, match=r"cvt_model.*\[cvt.parts\]"):
        reference.replace(cvt_model="parts")
    with pytest.raises(ParameterError, match="engagement_speed.*shift curve"):
        Model.of(PARTS_CAR.replace(engagement_speed=3395.0, shift_speed=3600.0))
    with pytest.raises(ParameterError, match="governed_speed.*end of the parts' shift curve"):
        Model.of(PARTS_CAR.replace(governed_speed=3450.0))
