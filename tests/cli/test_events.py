"""cvtsim sled and cvtsim hill: output and every error path (one line, exit 2)."""

import json

import pytest

from cvtsim.analysis.events import sled_batch
from tests.support.cli import invoke, user_error

SLED = ("--set", "hitch_force_longitudinal=300 N", "--set", "hitch_force_growth=40",
        "--set", "traction_check=force")


def test_sled_prints_the_pull(capsys, reference):
    code, out, err = invoke(capsys, "sled", *SLED, "--ratio", "8.03")
    assert code == 0, err
    car = reference.replace(traction_check="force", hitch_force_longitudinal=300.0,
                            hitch_force_growth=40.0)
    pull = sled_batch.sled_pull_batch(car, [8.03])
    assert f"distance pulled     {pull.distance_pulled[0]:.3f} m" in out
    assert "wheel slip          yes" in out and "stalled after" in out


def test_sled_json(capsys):
    code, out, _ = invoke(capsys, "sled", *SLED, "--json")
    data = json.loads(out)
    assert code == 0 and data["stalled"] is True and data["hitch_force_growth"] == 40.0
    assert data["distance_pulled"] > 0 and data["cannot_start"] is False


def test_sled_that_cannot_start(capsys):
    code, out, _ = invoke(capsys, "sled", "--set", "hitch_force_longitudinal=1500 N",
                          "--set", "traction_check=force")
    assert code == 0 and "cannot start" in out


def test_sled_max_time(capsys):
    code, out, _ = invoke(capsys, "sled", "--max-time", "2 s", "--json",
                          "--set", "hitch_force_longitudinal=22 N")
    data = json.loads(out)
    assert code == 0 and data["stalled"] is False and data["time"] == 2.0


@pytest.mark.slow
def test_hill_json(capsys):
    code, out, err = invoke(capsys, "hill", "--ratio", "8.03", "--distance", "10 m",
                            "--set", "traction_check=force", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert 20.0 < data["grade_deg"] < 30.0 and data["traversal_time"] > 0
    code, text, _ = invoke(capsys, "hill", "--ratio", "8.03", "--distance", "10 m",
                           "--set", "traction_check=force")
    assert f"steepest grade      {data['grade_deg']:.2f} deg" in text


@pytest.mark.parametrize("args,said", [
    (("sled", "--ratio", "-1"), "--ratio = -1"),
    (("sled", "--ratio", "abc"), "--ratio = abc"),
    (("sled", "--max-time", "0"), "--max-time = 0"),
    (("sled", "--max-time", "5 m"), "--max-time = 5 m"),
    (("sled", "--set", "hitch_force_growth=-3"), "hitch_force_growth"),
    # issue 18, item 5: nothing to pull, said at once
    (("sled", "--max-time", "1e5 s"), "hitch_force_longitudinal = 0: nothing to pull"),
    (("sled", "--set", "no_such_input=3"), "no_such_input"),
    (("sled", "--set", "novalue"), "--set = novalue"),
    (("sled", "no_such_file.toml"), "no_such_file.toml"),
    (("hill", "--ratio", "0"), "--ratio = 0"),
    (("hill", "--distance", "-5 m"), "--distance = -5 m"),
    (("hill", "--max-grade", "95 deg"), "--max-grade = 95 deg"),
    (("hill", "--max-grade", "3 kg"), "--max-grade = 3 kg"),
    (("hill", "--set", "hitch_force_growth=5"), "hitch_force_growth"),
    (("hill", "no_such_file.toml"), "no_such_file.toml"),
])
def test_errors_are_one_line(capsys, args, said):
    assert said in user_error(capsys, *args)


def test_report_on_bad_input_writes_nothing(capsys, tmp_path):
    out_dir = tmp_path / "review"
    user_error(capsys, "report", "--set", "grade=steep", "--out", str(out_dir))
    assert not out_dir.exists()


def test_hill_out_of_time_says_how_to_raise_it(capsys):
    # Issue 18, item 4.
    code, out, err = invoke(capsys, "hill", "--max-time", "1 s", "--set", "traction_check=force")
    assert code == 0, err
    assert out.splitlines()[-1] == (
        "  the car does not cover 45.72 m within max_time = 1 s even on level ground "
        "(it is still moving then): raise max_time (--max-time)")


def test_the_papers_check_off_level_ground_is_warned_once(capsys):
    # Issue 18, item 2: one line, once in a command, naming the force check.
    code, out, err = invoke(capsys, "sweep", "--ratios", "8.03", "--vary",
                            "grade=-0.5,-0.3,-0.2,0")
    assert code == 0 and "-0.5" in out
    assert err.splitlines() == [
        'cvtsim: warning: traction_check = "paper" with grade not 0: eq 28 holds on level '
        "ground with no hitch only, so its traction limit is not the tyres' here (it rises "
        'uphill and behind a hitch); traction_check = "force" is the check that holds here']
    code, out, err = invoke(capsys, "hill", "--max-time", "1 s")
    assert code == 0 and len(err.splitlines()) == 1 and "force" in err
    code, out, err = invoke(capsys, "run", "--set", "traction_check=force", "--set", "grade=0.1")
    assert code == 0 and err == ""
