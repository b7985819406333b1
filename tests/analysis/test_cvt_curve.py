"""The CVT's figures for cvtsim cvt and the report: the paper's equivalents
(the mean over the shift taken exactly on the interpolant) and the closing
note's tuning figures."""

import numpy as np
import pytest
from numpy.polynomial import chebyshev

from cvtsim.analysis.cvt_curve import cvt_curve, mean_engine_speed
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.physics.parts import shift
from cvtsim.physics.parts.shift_fit import fit_shift_curve, fitted_engine_speed

BAJA = load_vehicle("baja2025").vehicle


def test_the_mean_shift_speed_is_the_interpolants_mean_over_road_speed():
    fit = fit_shift_curve(BAJA.cvt_parts, BAJA.torque_polynomial)
    n_s = np.linspace(fit.secondary_low, fit.secondary_high, 20001)
    speeds = fitted_engine_speed(n_s, fit.secondary_low, fit.secondary_high, fit.coefficients)
    trapezoid = np.sum(0.5 * (speeds[1:] + speeds[:-1]) * np.diff(n_s)) / np.ptp(n_s)
    assert mean_engine_speed(fit.coefficients) == pytest.approx(trapezoid, rel=1e-9)
    assert mean_engine_speed(chebyshev.chebfit([-1, 0, 1], [1.0, 1.0, 1.0], 2)) == \
        pytest.approx(1.0, rel=1e-12)


def test_the_table_runs_from_stop_to_stop_at_the_vehicles_ratio():
    curve = cvt_curve(BAJA, points=7)
    ratios = [row["cvt_ratio"] for row in curve.rows]
    low, high = shift.ratio_range(BAJA.cvt_parts)
    assert ratios[0] == pytest.approx(low, rel=1e-12) and ratios[-1] == pytest.approx(high, rel=1e-12)
    for row in curve.rows:  # eq 25 at the row's overall ratio
        overall = row["cvt_ratio"] * BAJA.gearbox_ratio
        assert row["road_speed"] == pytest.approx(
            row["engine_speed_rpm"] * BAJA.tyre_radius / (30 / np.pi * overall), rel=1e-12)
        # eq B4: the smaller wrap, on the smaller pulley, asks the smaller force
        assert (row["primary_force"] < row["secondary_force"]) == (row["cvt_ratio"] > 1)
    assert curve.shift_start == curve.rows[0]["engine_speed_rpm"]


def test_the_closing_notes_tuning_figures():
    """The helix 38 -> 28 deg and two more holes of pretension (24 deg each)
    both raise the shift speed, as the team measured (+180 and +70 rpm);
    the figures are those docs/cvt-parts.md gives."""
    base = cvt_curve(BAJA)
    helix = cvt_curve(BAJA.replace(cvt_parts=BAJA.cvt_parts.replace(helix_angle=np.radians(28))))
    holes = cvt_curve(BAJA.replace(cvt_parts=BAJA.cvt_parts.replace(
        helix_angle=np.radians(28), secondary_pretension=np.radians(96))))
    assert helix.shift_start - base.shift_start == pytest.approx(309, abs=1)
    assert holes.shift_start - helix.shift_start == pytest.approx(55, abs=1)
    assert helix.shift_speed > base.shift_speed and holes.shift_speed > helix.shift_speed
