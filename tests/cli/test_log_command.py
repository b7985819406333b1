"""``cvtsim log`` and ``--run`` (issue 19, items 1 and 2): what a log holds,
as read, and the pull the log commands take."""

from __future__ import annotations

import json

import pytest

from tests.support.cli import invoke, user_error
from tests.support.logs import session_log, team_car


@pytest.fixture(scope="module")
def log_file(tmp_path_factory, reference):
    folder = tmp_path_factory.mktemp("session")
    text, samples = session_log(team_car(reference), gps="never", seed=21)
    path = folder / "session.csv"
    path.write_text(text)
    return path, samples


def test_log_lists_the_channels_the_notes_and_every_pull(capsys, log_file):
    path, samples = log_file
    code, out, err = invoke(capsys, "log", str(path))
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == f"{path}: csv log"
    assert any(line.split()[:3] == ["engine_speed_rpm", "[rpm]", "->"] for line in lines)
    assert "note: speed: GPS without a fix (GPSQual 0, GPSSats 0), not used" in lines
    assert any(line.startswith("idle speed before the run 19") for line in lines)
    pulls = [line for line in lines if line.startswith("pull ")]
    assert len(pulls) == 2 and pulls[0].endswith("(the run)")
    assert any(line.startswith("roll: ") and line.endswith("(not a pull)") for line in lines)
    code, out, _ = invoke(capsys, "log", str(path), "--json")
    data = json.loads(out)
    assert len(data["pulls"]) == 2 and data["run"] == 1
    for pull, (start, lift) in zip(data["pulls"], samples["pulls"]):
        assert abs(pull["start"] - start) <= 0.1 and abs(pull["end"] - lift) <= 0.1
    speed = next(c for c in data["channels"] if c["channel"] == "speed")
    assert speed["trusted"] is False


def test_run_picks_a_pull_for_compare_log(capsys, log_file):
    path, samples = log_file
    code, out, err = invoke(capsys, "compare-log", "reference", str(path), "--run", "2", "--json")
    assert code == 0, err
    start = json.loads(out)["logs"][0]["start_time"]
    assert abs(start - samples["pulls"][1][0]) <= 0.1
    # --set changes the vehicle as cvtsim run's does: the model's shifting
    # figure is the set shift speed
    code, out, err = invoke(capsys, "compare-log", "reference", str(path), "--set",
                            "shift_speed=3450")
    assert code == 0, err
    assert f"note: {path}: speed: GPS without a fix (GPSQual 0, GPSSats 0), not used" in out
    assert "speed from the wheel speed x tyre_radius" in out
    shifting = next(line for line in out.splitlines() if "engine speed, shifting" in line)
    assert shifting.split()[-1] == "3450"



def test_set_is_refused_in_one_line_where_it_cannot_hold(capsys, log_file, tmp_path):
    path, _ = log_file
    assert user_error(capsys, "compare-log", "reference", str(path), "--set", "shift_speed") == (
        "cvtsim: error: --set = shift_speed: must be KEY=VALUE, e.g. shift_speed=3400 or "
        "'tyre_radius=11 in'")
    # --out writes the vehicle file's inputs with the fitted ones: a --set
    # input would be lost from it, so the two together are refused
    assert user_error(capsys, "fit", "reference", str(path), "--free", "shift_speed",
                      "--set", "mass=250 kg", "--out", str(tmp_path / "cal.toml")) == (
        "cvtsim: error: --set = mass=250 kg: --out writes the vehicle file's own inputs with "
        "the fitted ones; put the --set inputs in the file first, or leave out --out")
    assert not (tmp_path / "cal.toml").exists()

def test_bad_run_options_are_one_line(capsys, log_file):
    path, _ = log_file
    assert user_error(capsys, "compare-log", "reference", str(path), "--run", "0") == (
        "cvtsim: error: --run = 0: must be a pull's number (1 for the first; cvtsim log LOG "
        "lists them) or all")
    assert user_error(capsys, "compare-log", "reference", str(path), "--run", "5") == (
        f"cvtsim: error: {path}: run = 5: the log has 2 pulls (cvtsim log LOG lists them)")
    assert user_error(capsys, "log", str(path), "--channel", "sats=GPSSats").startswith(
        "cvtsim: error: --channel = sats=GPSSats: unknown channel 'sats'; the channels are time")


@pytest.mark.slow
def test_fit_run_all_fits_every_pull_together(capsys, log_file, tmp_path):
    path, _ = log_file
    code, out, err = invoke(capsys, "fit", "reference", str(path), "--run", "all",
                            "--free", "engagement_speed,shift_speed", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert list(data["start_times"]) == [f"{path}, pull 1", f"{path}, pull 2"]
    assert data["idle_speed"]["source"] == "log" and abs(data["idle_speed"]["value"] - 1980) <= 15
    assert [log["source"] for log in data["logs"]] == list(data["start_times"])
