"""The coast after the lift as a coast-down test (issue 19, item 5): on a
synthetic session whose coast is the same model, a fit of the coast alone
recovers rolling resistance and the drag area within two standard errors;
a short coast is said to be too short to tell them apart; the coast is on
by default only where a road-load input is free."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cvtsim.analysis.calibration.coast import (
    COAST_RELATIVE_ERROR,
    coast_choice,
    coast_terms,
)
from cvtsim.analysis.calibration.fitting import fit
from cvtsim.analysis.calibration.overlay import compare_log
from cvtsim.cli.log import format_comparison, format_fit
from cvtsim.errors import FitError
from tests.support.logs import read, session_log, team_car

ROAD_LOAD = ("rolling_resistance_coefficient", "drag_coefficient")
#: An 8 s pull to 15.9 m/s, then a 30 s coast with the clutch out to 2 m/s
#: (the speed logged at 50 Hz with 0.1 m/s of noise, the wheel speed with
#: 2 rpm, as synthetic_log's).
LONG = (("idle", 5.0), ("pull", 8.0, 30.0), ("idle", 3.0))
#: The same pull, lifted for 3.5 s: 15.9 to 14.1 m/s.
SHORT = (("idle", 5.0), ("pull", 8.0, 3.5), ("idle", 3.0))


@pytest.fixture(scope="module")
def car(reference):
    return team_car(reference)


@pytest.fixture(scope="module")
def file_car(car):
    """The file before the coast-down: rolling resistance and drag 50 % and 29 % off."""
    return car.replace(rolling_resistance_coefficient=0.06, drag_coefficient=0.5)


@pytest.fixture(scope="module")
def long_log(car):
    text, samples = session_log(car, LONG, seed=3)
    return read(text), samples, text


def _z_scores(result, car):
    """(value - truth) / standard error of rolling resistance and the drag area."""
    f_r = result.values[0]
    area, area_se = result.drag_area
    return ((f_r - car.rolling_resistance_coefficient) / result.standard_errors[0],
            (area - car.drag_coefficient * car.frontal_area) / area_se)


def test_the_coast_mass_counts_the_parts_turning_with_the_wheels(car):
    force, c, mass = coast_terms(car)
    assert force == pytest.approx(car.rolling_resistance_coefficient * car.weight, rel=1e-12)
    assert c == pytest.approx(0.5 * car.air_density * car.drag_coefficient * car.frontal_area)
    r = car.tyre_radius
    assert mass == pytest.approx(car.mass + (car.transmission_inertia * car.gearbox_ratio ** 2
                                             + car.wheel_inertia) / r ** 2, rel=1e-12)
    # the engine and primary are left at idle behind the open clutch
    assert coast_terms(car.replace(primary_inertia=0.5))[2] == mass
    assert coast_terms(car.replace(transmission_inertia=0.01))[2] > mass
    # a grade adds W sin(theta) and takes cos(theta) of the rolling resistance
    uphill = coast_terms(car.replace(grade=0.1))[0]
    assert uphill == pytest.approx(car.weight * (0.04 * math.cos(0.1) + math.sin(0.1)), rel=1e-12)
    with pytest.raises(FitError, match="hitch_force_growth"):
        coast_terms(car.replace(hitch_force_growth=5.0))


def test_the_coast_is_found_after_the_lift(long_log):
    log, samples, _ = long_log
    lift = samples["pulls"][0][1]
    start, end = log.run_pull.coast
    assert 0.4 <= start - lift <= 0.6  # COAST_SETTLE after the lift, to a sample
    assert samples["coasts"][0][1] - 1.0 <= end <= samples["coasts"][0][1]


def test_a_coast_down_recovers_rolling_resistance_and_drag_area(long_log, car, file_car):
    log, _, _ = long_log
    result = fit(file_car, log, ROAD_LOAD, use_coast="only")
    z_fr, z_area = _z_scores(result, car)
    assert abs(z_fr) <= 2 and abs(z_area) <= 2, (z_fr, z_area)
    # and the standard errors say the coast tells them: 1 % or better
    assert result.standard_errors[0] < 0.01 * result.values[0]
    assert result.drag_area[1] < 0.01 * result.drag_area[0]
    assert result.use_coast == "only" and 0.8 < result.reduced_chi_square < 1.25
    # no warning: the two correlate (-0.93) but are told apart
    assert result.warnings == ()
    summary = json.loads(result.to_json())
    assert summary["drag_area"]["value"] == pytest.approx(result.drag_area[0])
    assert summary["coasts"][0]["initial_speed"] == pytest.approx(15.9, abs=0.2)
    text = format_fit(result)
    assert "drag area C_D A" in text and "(the coast alone fitted)" in text
    coast = result.comparison.overlays[0].coast
    assert coast["measured_deceleration"] == pytest.approx(coast["simulated_deceleration"], rel=0.01)


def test_a_short_coast_is_said_to_be_too_short(car, file_car):
    text, _ = session_log(car, SHORT, seed=3)
    result = fit(file_car, read(text), ROAD_LOAD, use_coast="only")
    short = [w for w in result.warnings if "too short to tell rolling resistance from drag" in w]
    assert len(short) == 1 and short[0].startswith("the coast from 15.9 to 14.1 m/s is too short")
    assert max(result.standard_errors[0] / result.values[0],
               result.drag_area[1] / result.drag_area[0]) > COAST_RELATIVE_ERROR
    assert short[0] in json.loads(result.to_json())["warnings"]
    assert f"warning: {short[0]}" in format_fit(result)


def test_the_coast_is_on_where_a_road_load_input_is_free(long_log):
    log, _, _ = long_log
    assert coast_choice(None, [log], ("rolling_resistance_coefficient",)) is True
    assert coast_choice(None, [log], ("frontal_area", "shift_speed")) is True
    assert coast_choice(None, [log], ("shift_speed",)) is False
    assert coast_choice(False, [log], ROAD_LOAD) is False
    assert coast_choice("only", [log], ROAD_LOAD) == "only"


def test_asking_for_a_coast_that_is_not_there_names_the_run(long_log):
    log, _, text = long_log
    windowed = read(text, window=(4.0, 14.0))
    with pytest.raises(FitError) as info:
        coast_choice(True, [windowed], ROAD_LOAD)
    assert str(info.value).startswith("use_coast = True: run.csv: its run is given by a window")
    with pytest.raises(FitError, match="must be True, False or 'only'"):
        coast_choice("yes", [log], ROAD_LOAD)


def test_compare_log_shows_the_coast(long_log, car):
    log, _, _ = long_log
    comparison = compare_log(car, log)
    coast = comparison.overlays[0].coast
    assert coast["measured_deceleration"] == pytest.approx(coast["simulated_deceleration"], rel=0.01)
    # the logged coast scatters by its 0.1 m/s about the model's, with no
    # trend left (the synthetic coast is the same model: 5 % more mass, or
    # the RK4 on the mass alone it replaced, leaves one)
    assert coast["rms_speed_error"] == pytest.approx(0.1, abs=0.015)
    residual = coast["speed"] - coast["at_samples"]
    slope = np.polyfit(coast["time"], residual, 1)[0]
    assert abs(slope) < 0.003  # m/s per s; its standard error is 0.0006
    line = [x for x in format_comparison(comparison).splitlines() if "coast from" in x]
    assert len(line) == 1 and "mean deceleration log 0." in line[0]
    assert "coast" in comparison.overlays[0].figures()
    # the figure's speed panel draws the logged coast and the model's
    gids = [line.get_gid() for line in comparison.plot("speed").get_lines()]
    assert gids.count("measured:coast") == 1 and gids.count("simulated:coast") == 1


@pytest.mark.slow
def test_the_coast_beside_the_pull_recovers_them_too(long_log, car, file_car):
    log, _, _ = long_log
    result = fit(file_car, log, ROAD_LOAD)  # on by default: a road-load input is free
    assert result.use_coast is True
    z_fr, z_area = _z_scores(result, car)
    assert abs(z_fr) <= 2 and abs(z_area) <= 2, (z_fr, z_area)
    without = fit(file_car, log, ROAD_LOAD, use_coast=False)
    assert "coasts" not in json.loads(without.to_json())
    assert without.samples < result.samples
    assert without.drag_area[1] > 3 * result.drag_area[1]
