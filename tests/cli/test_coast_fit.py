"""``cvtsim fit --use-coast``, ``--no-use-coast`` and ``--coast-only``
(issue 19, item 5): the coast-down's drag area and coast line, and the
errors of asking for a coast that is not there."""

from __future__ import annotations

import json

import pytest

from tests.support.cli import invoke, user_error
from tests.support.logs import session_log, team_car

FREE = "rolling_resistance_coefficient,drag_coefficient"
#: A pull to 15.9 m/s and a 30 s coast; the log cut at the next lift.
PLAN = (("idle", 5.0), ("pull", 8.0, 30.0), ("idle", 3.0), ("pull", 5.0, None))


@pytest.fixture(scope="module")
def log_file(tmp_path_factory, reference):
    folder = tmp_path_factory.mktemp("coast")
    text, _ = session_log(team_car(reference), PLAN, seed=5)
    path = folder / "coast.csv"
    path.write_text(text)
    return str(path)


@pytest.mark.slow
def test_a_coast_down_prints_the_drag_area_and_the_coast(capsys, log_file, reference):
    code, out, _ = invoke(capsys, "fit", "reference", log_file, "--free", FREE, "--coast-only",
                          "--json")
    assert code == 0
    result = json.loads(out)
    assert result["use_coast"] == "only" and len(result["coasts"]) == 1
    area = result["drag_area"]
    truth = reference.drag_coefficient * reference.frontal_area
    assert abs(area["value"] - truth) <= 2 * area["standard_error"] < 0.02 * truth
    f_r = result["fitted"]["rolling_resistance_coefficient"]
    assert abs(f_r["value"] - 0.04) <= 2 * f_r["standard_error"]
    code, out, _ = invoke(capsys, "fit", "reference", log_file, "--free", FREE, "--coast-only")
    assert code == 0
    assert "\ndrag area C_D A " in out and "(the coast alone fitted)" in out
    assert "mean deceleration log 0." in out
    assert "too short" not in out and "cannot be told apart" not in out


def test_asking_for_a_coast_that_is_not_there_is_one_line(capsys, log_file):
    assert user_error(capsys, "fit", "reference", log_file, "--free", FREE, "--use-coast",
                      "--run", "2") == (
        f"cvtsim: error: use_coast = True: {log_file}: pull 2 is cut by the end of the log "
        "(cvtsim log LOG lists each pull's coast); fit without the coast (--no-use-coast)")
    assert user_error(capsys, "fit", "reference", log_file, "--free", FREE, "--coast-only",
                      "--window", "4:14").endswith(
        f"{log_file}: its run is given by a window (cvtsim log LOG lists each pull's coast); "
        "fit without the coast (--no-use-coast)")
    assert user_error(capsys, "fit", "reference", log_file, "--free", FREE, "--coast-only",
                      "--no-use-coast") == (
        "cvtsim: error: --coast-only: fits the coasts alone; it cannot go with --no-use-coast")
    assert user_error(capsys, "fit", "reference", log_file, "--free", FREE, "--coast-only",
                      "--use", "engine_speed_rpm").startswith(
        "cvtsim: error: use_coast = only: the coast is compared on the speed or the wheel speed")


#: The keys of ``fit --json`` before the coast: a fit without it prints these alone.
FIT_KEYS = {"fitted", "rms_speed_error", "samples", "initial", "bounds", "units", "correlation",
            "start_times", "channels", "reduced_chi_square", "warnings", "success", "message",
            "evaluations", "logs", "idle_speed"}


@pytest.mark.slow
def test_no_use_coast_is_the_fit_without_the_coast(capsys, log_file):
    free = "rolling_resistance_coefficient"
    code, out, _ = invoke(capsys, "fit", "reference", log_file, "--free", free, "--no-use-coast",
                          "--json")
    assert code == 0
    without = json.loads(out)
    assert set(without) == FIT_KEYS and all("coast" not in log for log in without["logs"])
    code, out, _ = invoke(capsys, "fit", "reference", log_file, "--free", free, "--json")
    with_coast = json.loads(out)  # on by default: a road-load input is free
    assert set(with_coast) == FIT_KEYS | {"use_coast", "coasts"}
    assert with_coast["samples"] == without["samples"] + with_coast["coasts"][0]["samples"]
    assert with_coast["fitted"][free]["standard_error"] < without["fitted"][free]["standard_error"]
