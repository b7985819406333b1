"""Issue 18, item 3: the command line reports a run that ends where the
front wheels lift, and refuses a car whose front lifts at rest."""

import json

from tests.support.cli import invoke, user_error


def test_run_reports_the_front_wheels_lifting(capsys):
    # Regression: `cvtsim run --ratio 14 --set grade=25deg` completed, its
    # front wheels off the ground.
    code, out, _ = invoke(capsys, "run", "--ratio", "14", "--set", "grade=25deg")
    assert code == 0
    assert "status: front_lift: the front wheels lift at 0.613 m/s, in the clutching phase" in out
    assert "traversal time      - (the run ended where the front wheels lift)" in out
    assert "reached after     - (the front wheels lift first)" in out
    data = json.loads(invoke(capsys, "run", "--ratio", "14", "--set", "grade=25deg",
                             "--json")[1])
    assert data["status"] == "front_lift"
    assert data["traversal_time"] is None


def test_sweep_gives_each_run_its_status(capsys):
    data = json.loads(invoke(capsys, "sweep", "--ratios", "11,14", "--set", "grade=25deg",
                             "--json")[1])
    assert [r["status"] for r in data["runs"]] == ["completed", "front_lift"]


def test_a_car_whose_front_lifts_at_rest_is_refused(capsys):
    line = user_error(capsys, "run", "--set", "grade=52deg")
    assert line.startswith("cvtsim: error: grade = 0.907571: lifts the front wheels at rest")
    assert line.endswith("a grade below 51.42 deg (atan((L - b) / h))")


def test_the_sweep_says_at_which_ratios_the_front_wheels_lift(capsys):
    code, out, _ = invoke(capsys, "sweep", "--ratios", "6:16:1", "--set", "grade=25deg")
    assert code == 0
    assert ("the front wheels lift at 5 of 11 ratios (from 12.0000 to 16.0000; "
            "`cvtsim run` at one says why)") in out
