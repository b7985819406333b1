"""Hill climb and sled pull (cvtsim.analysis.events)."""

import math

import numpy as np
import pytest

from cvtsim.analysis.events import hill, sled
from cvtsim.analysis.events.pulling import STALL_SPEED
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate

SHORT = RunSettings(distance=10.0, max_time=30.0)


@pytest.fixture(scope="module")
def car(reference):
    return reference.replace(traction_check="force")


@pytest.mark.slow
def test_steepest_grade_is_a_transition(car):
    tol = math.radians(0.1)
    climb = hill.steepest_grade(car, 8.03, SHORT, tolerance=tol, samples=13)
    assert climb.grade is not None and 0 < climb.grade < math.radians(60)
    assert climb.run.completed
    # Just steeper (by the tolerance, twice) it does not make the distance.
    steeper = hill.hill_run(car, climb.grade + 2 * tol, 8.03, SHORT)
    assert not steeper.completed
    assert '"grade_deg"' in climb.to_json()


def test_sled_pull_stalls_sooner_the_faster_the_pull_grows(car):
    pulls = [sled.sled_pull(car.replace(hitch_force_longitudinal=300.0, hitch_force_growth=k),
                              8.03) for k in (10.0, 40.0)]
    assert all(p.stalled for p in pulls)
    assert pulls[0].distance_pulled > pulls[1].distance_pulled > 0
    for p, k in zip(pulls, (10.0, 40.0)):
        assert p.final_hitch_force == pytest.approx(300.0 + k * p.distance_pulled)
        assert p.series["speed"][-1] == pytest.approx(STALL_SPEED, abs=1e-6)
    assert '"distance_pulled"' in pulls[0].to_json()


def test_sled_pull_with_a_constant_pull_agrees_with_the_exact_solver(car):
    # No growth: the pull is a plain hitch, and the distance the integrator
    # covers in the exact run's traversal time is the run's distance (to the
    # integrator's tolerance, 1e-8 relative, and its handling of the phase
    # kinks: 1 mm).
    hitched = car.replace(hitch_force_longitudinal=200.0)
    run = simulate(hitched, 7.0, RunSettings(max_time=run_time(hitched)))
    pull = sled.sled_pull(hitched, 7.0, RunSettings(max_time=run.traversal_time))
    assert not pull.stalled
    assert pull.distance_pulled == pytest.approx(run.settings.distance, abs=1e-3)


def run_time(vehicle):
    return simulate(vehicle, 7.0).traversal_time + 1.0


def test_a_pull_it_cannot_start_against(car):
    pull = sled.sled_pull(car.replace(hitch_force_longitudinal=1500.0), 8.03)
    assert pull.stalled and pull.distance_pulled == 0.0
    assert "cannot start" in pull.message


def test_hitch_force_growth_is_checked(car):
    with pytest.raises(ParameterError, match="hitch_force_growth"):
        car.replace(hitch_force_growth=-1.0)


def test_a_run_refuses_a_growing_pull(car):
    with pytest.raises(ParameterError, match="hitch_force_growth.*sled pull"):
        simulate(car.replace(hitch_force_growth=5.0), 8.03)


# -- a car that cannot start, in every command ---------------------------------------

@pytest.mark.slow
def test_every_command_says_a_car_cannot_start(capsys, tmp_path):
    from tests.support.cli import invoke, variant

    car = variant(tmp_path, ("grade", 'grade = "35 deg"'),
                  ("traction_check", 'traction_check = "force"'))
    for args, said in ((("run", car), "cannot_start"),
                       (("sweep", car, "--ratios", "6:10:1"), "cannot start at 5 of 5"),
                       (("optimize", car), "cannot start"),
                       (("compare", car, "reference"), "")):
        code, out, err = invoke(capsys, *args)
        assert code == 0, (args, err)
        assert "Traceback" not in out + err
        assert said in out, (args, out)
    out_dir = tmp_path / "review"
    code, out, err = invoke(capsys, "report", car, "--out", str(out_dir))
    assert code == 0 and "Traceback" not in out + err
    assert "cannot start" in (out_dir / "report.html").read_text()


def test_a_car_out_of_time_on_level_ground_is_told_so(car):
    # Issue 18, item 4: "the car does not climb even level ground" when it only
    # ran out of max_time (--distance "10 km" at 600 s).
    climb = hill.steepest_grade(car, 8.03, RunSettings(max_time=1.0))
    assert climb.grade is None and climb.timed_out and climb.run is None
    assert climb.message == ("the car does not cover 45.72 m within max_time = 1 s even on "
                             "level ground (it is still moving then): raise max_time")
    stuck = hill.steepest_grade(car.replace(hitch_force_longitudinal=1500.0), 8.03, SHORT)
    assert stuck.grade is None and not stuck.timed_out
    assert stuck.message.startswith("the car does not climb even level ground: cannot_start")


def test_the_bracket_tells_its_grades_apart():
    # Issue 18, item 6: "climbs 62.20 deg; not 62.20 deg".
    lo, hi = math.radians(62.2021), math.radians(62.2039)
    assert hill.bracket(lo, hi) == ("62.202", "62.204")
    assert hill.bracket(math.radians(28.88), math.radians(28.89)) == ("28.88", "28.89")
    assert hill.bracket(1.0, 1.0 + 1e-9)[0] != hill.bracket(1.0, 1.0 + 1e-9)[1]


def test_the_climb_ends_where_the_front_wheels_lift(reference):
    # Issue 18, item 3: nothing checked the front axle load, so climbs past a
    # lift were reported (62.20 deg at ratio 14 under the paper's check). Eq 1
    # under the clutching phase's 8.3 m/s^2 lifts the front wheels between
    # 19.0 and 19.6 deg (the exact run's series says so); the pull ends there.
    from cvtsim.analysis.events.pulling import pull

    grades = np.radians([19.0, 19.6])
    for g, lifts in zip(grades, (False, True)):
        car = reference.replace(grade=float(g))
        series = simulate(car, 14.0).series
        front = car.weight * math.cos(car.grade) - series["rear_axle_load"]
        assert (front.min() <= 0.0) == lifts
    pulled = pull(reference, {"gearbox_ratio": [14.0, 14.0], "grade": grades}, RunSettings(),
                  distance=RunSettings().distance)
    assert pulled.figures["front_lift"].tolist() == [False, True]
    assert pulled.reached.tolist() == [True, False]
    climb = hill.steepest_grade(reference, 14.0, max_grade=math.radians(80.0), with_run=False)
    assert math.radians(19.0) < climb.grade < math.radians(19.6)
