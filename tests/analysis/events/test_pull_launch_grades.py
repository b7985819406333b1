"""The sled pull up a grade with the launch from parts (clutch_model =
"parts"), where the hill's search once hung: a single pull at 24.727 deg
(the launch found the car's start again and again without end) finishes, and
agrees with its neighbours; the hill itself finishes with a steepest grade."""

import json

import numpy as np
import pytest

from cvtsim.analysis.events.pulling import pull
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.params.vehicle import RunSettings
from tests.support.cli import invoke

CAR = load_vehicle("baja2025").vehicle.replace(clutch_model="parts", belt_friction=0.8)
SETTINGS = RunSettings()
#: The grade that hung [deg], and the neighbours the hill's search tried about it.
GRADES = (24.717, 24.727, 24.736)


def _pull(grades):
    n = len(grades)
    return pull(CAR, {"gearbox_ratio": np.full(n, CAR.gearbox_ratio),
                      "grade": np.radians(grades)}, SETTINGS, distance=SETTINGS.distance)


def test_the_pull_that_hung_finishes_short_of_the_distance():
    pulled = _pull(GRADES[1:2])
    figures = pulled.figures
    assert not pulled.reached[0] and figures["stalled"][0]
    assert 0.5 < figures["distance_pulled"][0] < SETTINGS.distance
    assert figures["wheel_slip"][0]  # (the tyres slid before the clutch locked)


@pytest.mark.slow
def test_the_pull_that_hung_agrees_with_its_neighbours():
    # The steeper the grade, the shorter the pull: 24.717 deg climbs the
    # distance, 24.727 and 24.736 stall, the steeper one sooner (as the
    # same pulls one at a time: the batch changes nothing).
    pulled = _pull(GRADES)
    figures = pulled.figures
    assert pulled.reached.tolist() == [True, False, False]
    assert figures["stalled"].tolist() == [False, True, True]
    distance = figures["distance_pulled"]
    assert distance[0] == pytest.approx(SETTINGS.distance, rel=1e-12)
    assert distance[0] > distance[1] > distance[2] > 0.0
    alone = _pull(GRADES[1:2]).figures
    assert alone["distance_pulled"][0] == pytest.approx(distance[1], rel=1e-9)


@pytest.mark.slow
def test_the_hill_with_the_launch_from_parts_finishes(capsys):
    code, out, err = invoke(capsys, "hill", "baja2025", "--set", "clutch_model=parts",
                            "--set", "belt_friction=0.8", "--json")
    assert code == 0, err
    hill = json.loads(out)
    # It climbs its grade and not one its tolerance (0.01 deg) steeper; with
    # 24.717 deg climbing and 24.727 not (above), its grade is below 24.727
    # and that steeper one above 24.717.
    tolerance = np.degrees(hill["tolerance"])
    assert tolerance == pytest.approx(0.01, rel=1e-12)
    assert GRADES[0] < hill["grade_deg"] + tolerance and hill["grade_deg"] < GRADES[1]
    assert hill["message"].startswith(f"climbs {hill['grade_deg']:.2f} deg in ")
