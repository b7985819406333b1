"""The launch from parts on the command line: --set clutch_model=parts
reaches it, cvtsim cvt prints the flare speed at rest, cvtsim run says
where the clutch locked, cvtsim sled why it starts, and a
clutch that cannot hold the engine is one line naming belt_friction."""

import json

from tests.support.cli import invoke, user_error

PARTS = ("--set", "clutch_model=parts", "--set", "belt_friction=0.8")


def test_cvt_prints_the_flare_speed_and_the_clutch_torque(capsys):
    code, out, err = invoke(capsys, "cvt", "baja2025", "--set", "belt_friction=0.8")
    assert code == 0, err
    assert ("flare speed at rest        2961.5 rpm, the slipping clutch passing 22.61 N m"
            in out)
    code, out, _ = invoke(capsys, "cvt", "baja2025", "--json")
    data = json.loads(out)
    assert data["flare_speed_rpm"] is None  # (0.13: none below the governor)
    assert 7.0 < data["flare_torque"] < 8.0 and 0.45 < data["least_launch_friction"] < 0.47


def test_run_says_where_the_clutch_locked(capsys):
    code, out, err = invoke(capsys, "run", "baja2025", *PARTS)
    assert code == 0, err
    assert "clutch locked       at 0.4912 s, 0.540 m, 2.6125 m/s, engine 2960.4 rpm" in out
    # (its JSON, clutch_lock, is RunResult.summary's: tests/solvers/test_launch.py)


def test_sled_says_why_the_clutch_starts_it(capsys):
    code, out, err = invoke(capsys, "sled", "baja2025", "--ratio", "5", *PARTS,
                            "--set", "static_friction=1.2", "--set", "kinetic_friction=1.0",
                            "--set", "hitch_force_longitudinal=1100 N",
                            "--set", "hitch_force_growth=40")
    assert code == 0, err
    assert ("launch from parts: starts: the clutch slips at 2,961 rpm and passes 22.6 N m"
            in out)
    assert "the paper's launch passes only idle_clutch_torque, 16.3 N m, at rest" in out
    assert "distance pulled" in out


def test_a_clutch_that_cannot_hold_the_engine_is_one_line(capsys):
    line = user_error(capsys, "run", "baja2025", "--set", "clutch_model=parts")
    assert "belt_friction = 0.13: must be at least 0.46" in line
    line = user_error(capsys, "run", "--set", "clutch_model=parts")
    assert "clutch_model" in line and "[cvt.parts]" in line
