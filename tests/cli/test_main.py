import csv
import dataclasses
import io
import json
import re
import subprocess
import sys

import pytest

from cvtsim.analysis.estimate import analytic_estimate
from cvtsim.cli import _common as cli
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.simulate import simulate
from tests.support.cli import invoke, user_error, variant, with_table
from tests.support.vehiclefiles import REFERENCE_TEXT

RUN_KEYS = ("traversal_time", "speed_at_distance", "top_speed", "time_to_top_speed",
            "distance_to_top_speed", "wheel_slip", "slip_time", "phases")


# -- the commands -------------------------------------------------------------

def test_vehicle_json_round_trips_the_dataclass(capsys):
    code, out, _ = invoke(capsys, "vehicle", "--json")
    assert code == 0
    data = json.loads(out)
    car, settings, name = load_vehicle()
    assert data.pop("name") == name
    for key, value in dataclasses.asdict(settings).items():
        assert data.pop(key) == value
    assert data == car.to_dict()
    assert "idle_speed_rpm" in data and "idle_speed" not in data


def test_vehicle_json_of_a_file_with_units(tmp_path, capsys):
    path = variant(tmp_path, ("tyre_radius", 'tyre_radius = "12 in"'), ("name", 'name = "Mine"'))
    data = json.loads(invoke(capsys, "vehicle", path, "--json")[1])
    assert data["tyre_radius"] == pytest.approx(12 * 0.0254, rel=1e-12)
    assert data["name"] == "Mine"


def test_vehicle_listing_names_every_field(capsys):
    code, out, _ = invoke(capsys, "vehicle")
    assert code == 0
    car = load_vehicle().vehicle
    for key in car.to_dict():
        assert key.removesuffix("_rpm") in out
    assert f"{car.idle_speed:.6g} rpm" in out
    assert f"{car.tyre_radius:.6g} m" in out


def test_run_json_has_the_required_keys_and_matches_the_api(capsys):
    code, out, _ = invoke(capsys, "run", "--json", "--solver", "stepping")
    assert code == 0
    data = json.loads(out)
    assert set(RUN_KEYS) <= set(data)
    car, settings, _ = load_vehicle()
    expected = simulate(car, None, settings, "stepping")
    assert data["traversal_time"] == pytest.approx(expected.traversal_time, rel=1e-12)
    assert [p["name"] for p in data["phases"]] == [p.name for p in expected.phases]


def test_run_options_override_the_file(capsys):
    car, settings, _ = load_vehicle()
    data = json.loads(invoke(capsys, "run", "--json", "--solver", "stepping", "--ratio", "7",
                             "--distance", "100 ft", "--dt", "2 ms")[1])
    assert data["gearbox_ratio"] == 7.0
    assert data["distance"] == pytest.approx(30.48, rel=1e-12)
    assert data["time_step"] == pytest.approx(0.002, rel=1e-12)
    expected = simulate(car.with_ratio(7.0), None,
                        dataclasses.replace(settings, distance=30.48, time_step=0.002), "stepping")
    assert data["traversal_time"] == pytest.approx(expected.traversal_time, rel=1e-9)


def test_run_plain_numbers_are_si(capsys):
    data = json.loads(invoke(capsys, "run", "--json", "--solver", "stepping",
                             "--distance", "30", "--dt", "0.002")[1])
    assert data["distance"] == 30.0 and data["time_step"] == 0.002


def test_run_summary_shows_the_figures(capsys):
    car, settings, name = load_vehicle()
    result = simulate(car, None, settings, "stepping")
    code, out, _ = invoke(capsys, "run", "--solver", "stepping")
    assert code == 0
    assert name in out
    assert f"{result.traversal_time:.4f} s" in out
    assert f"{result.speed_at_distance:.3f} m/s" in out
    assert f"{result.top_speed:.3f} m/s" in out
    assert "wheel slip" in out
    for phase in result.phases:
        assert re.search(rf"^{phase.name}\s+{phase.start_time:.4f}\s+{phase.end_time:.4f}",
                         out, flags=re.M)


def test_run_summary_shows_why_a_run_did_not_complete(tmp_path, capsys):
    path = variant(tmp_path, ("grade", 'grade = "40 deg"'))
    car, settings, _ = load_vehicle(path)
    result = simulate(car, None, settings, "stepping")
    assert not result.completed  # the premise: the car cannot climb 40 degrees
    code, out, _ = invoke(capsys, "run", path, "--solver", "stepping")
    assert code == 0
    assert f"status: {result.status}: {result.message}" in out


def test_csv_writes_the_time_series(tmp_path, capsys):
    target = tmp_path / "run.csv"
    code, out, _ = invoke(capsys, "run", "--solver", "stepping", "--csv", str(target))
    assert code == 0 and str(target) in out
    rows = list(csv.reader(io.StringIO(target.read_text())))
    assert rows[0][0] == "time [s]" and "engine_speed [rpm]" in rows[0]
    assert len(rows) > 100


def test_csv_refuses_to_overwrite_without_a_terminal(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "stdin_is_terminal", lambda: False)
    target = tmp_path / "run.csv"
    target.write_text("precious")
    line = user_error(capsys, "run", "--csv", str(target))
    assert f"--csv = {target}" in line and "--force" in line
    assert target.read_text() == "precious"


def test_csv_force_overwrites(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "stdin_is_terminal", lambda: False)
    target = tmp_path / "run.csv"
    target.write_text("precious")
    code, _, _ = invoke(capsys, "run", "--solver", "stepping", "--csv", str(target), "--force")
    assert code == 0 and target.read_text().startswith("time [s]")


@pytest.mark.parametrize("answer, overwritten", [("y\n", True), ("n\n", False)])
def test_csv_asks_on_a_terminal(tmp_path, capsys, monkeypatch, answer, overwritten):
    monkeypatch.setattr(cli, "stdin_is_terminal", lambda: True)
    monkeypatch.setattr(sys, "stdin", io.StringIO(answer))
    target = tmp_path / "run.csv"
    target.write_text("precious")
    code, _, err = invoke(capsys, "run", "--solver", "stepping", "--csv", str(target))
    assert "Overwrite" in err
    assert target.read_text().startswith("time [s]") is overwritten
    assert code == (0 if overwritten else 2)


def test_estimate_json(capsys):
    code, out, _ = invoke(capsys, "estimate", "--json")
    assert code == 0
    data = json.loads(out)
    assert data == pytest.approx(analytic_estimate(load_vehicle().vehicle).to_dict())
    assert "analytic_ratio" in data


def test_estimate_text(capsys):
    code, out, _ = invoke(capsys, "estimate")
    assert code == 0
    ratio = analytic_estimate(load_vehicle().vehicle).analytic_ratio
    assert f"{ratio:.4f}" in out and "eq 8" in out


def test_torque_table_vehicle_through_the_cli(tmp_path, capsys):
    path = with_table(tmp_path, "speed = [2000, 3000, 4000]\ntorque = [19.0, 19.5, 17.0]")
    data = json.loads(invoke(capsys, "vehicle", path, "--json")[1])
    assert data["torque_polynomial"] == pytest.approx([-1.5e-6, 0.008, 9.0], rel=1e-9)


@pytest.mark.parametrize("command", ["run", "estimate", "vehicle"])
def test_every_command_help_has_an_example(capsys, command):
    code, out, _ = invoke(capsys, command, "--help")
    assert code == 0
    assert "Example" in out and f"cvtsim {command}" in out


def test_group_help_and_no_arguments(capsys):
    code, out, _ = invoke(capsys, "--help")
    assert code == 0 and "run" in out and "estimate" in out and "vehicle" in out
    code, out2, _ = invoke(capsys)
    assert code == 0 and "Usage" in out2


def test_python_m_cvtsim_help():
    done = subprocess.run([sys.executable, "-m", "cvtsim", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0
    assert "Usage: cvtsim" in done.stdout


def test_python_m_cvtsim_error_exit_status(tmp_path):
    done = subprocess.run([sys.executable, "-m", "cvtsim", "run", str(tmp_path / "none.toml")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip() == f"cvtsim: error: {tmp_path / 'none.toml'}: no such file"


# -- every bad input, through the CLI -----------------------------------------

def test_missing_file(tmp_path, capsys):
    path = str(tmp_path / "nothere.toml")
    assert user_error(capsys, "run", path) == f"cvtsim: error: {path}: no such file"


def test_toml_syntax_error(tmp_path, capsys):
    path = variant(tmp_path, ("wheelbase", "wheelbase = = 1.5"))
    line_number = next(i for i, line in enumerate(REFERENCE_TEXT.splitlines(), 1)
                       if line.startswith("wheelbase"))
    line = user_error(capsys, "vehicle", path)
    assert f"{path}: line {line_number}, column" in line and "TOML syntax error" in line


def test_unknown_key(tmp_path, capsys):
    path = variant(tmp_path, ("tyre_radius", "tire_radius = 0.29"))
    line = user_error(capsys, "estimate", path)
    assert line.endswith("tyres.tire_radius = 0.29: unknown key; did you mean [tyres] tyre_radius?")


def test_unknown_key_in_the_wrong_section(tmp_path, capsys):
    path = variant(tmp_path, ("cg_height", ""),
                   ("drag_coefficient", "drag_coefficient = 0.7\ncg_height = 0.5"))
    assert user_error(capsys, "run", path).endswith(
        "aero.cg_height = 0.5: unknown key; did you mean [chassis] cg_height?")


def test_unknown_section(tmp_path, capsys):
    path = tmp_path / "car.toml"
    path.write_text(REFERENCE_TEXT.replace("[driveline]", "[drivetrain]"))
    line = user_error(capsys, "run", str(path))
    assert "[drivetrain]: unknown section; did you mean" in line


def test_missing_required_value(tmp_path, capsys):
    path = variant(tmp_path, ("tyre_radius", ""))
    line = user_error(capsys, "run", path)
    assert f"{path}: tyres.tyre_radius: missing; required: a length" in line


def test_wrong_dimension(tmp_path, capsys):
    path = variant(tmp_path, ("wheelbase", 'wheelbase = "1.5 kg"'))
    assert user_error(capsys, "run", path).endswith(
        f"{path}: chassis.wheelbase = \"1.5 kg\": must be a length, e.g. '1.5 m', '23 in' or '150 ft'")


def test_not_a_number(tmp_path, capsys):
    path = variant(tmp_path, ("mass", 'mass = "heavy"'))
    line = user_error(capsys, "run", path)
    assert 'chassis.mass = "heavy": must be a mass' in line


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", '"nan kg"'])
def test_nan_and_infinite(tmp_path, capsys, value):
    path = variant(tmp_path, ("mass", f"mass = {value}"))
    assert f"chassis.mass = {value}: must be a finite number" in user_error(capsys, "run", path)


@pytest.mark.parametrize("line, expected", [
    ("mass = 0", "chassis.mass = 0: must be greater than zero"),
    ('tyre_radius = "-11 in"', 'tyres.tyre_radius = "-11 in": must be greater than zero'),
    ("static_friction = -0.9", "tyres.static_friction = -0.9: must be greater than zero"),
])
def test_zero_or_negative(tmp_path, capsys, line, expected):
    path = variant(tmp_path, (line.split()[0], line))
    assert expected in user_error(capsys, "run", path)


@pytest.mark.parametrize("key, line, expected", [
    ("engagement_speed", 'engagement_speed = "1000 rpm"',
     'cvt.engagement_speed = "1000 rpm": must be above idle_speed'),
    ("shift_speed", "shift_speed = 1700", "cvt.shift_speed = 1700: must be above engagement_speed"),
    ("governed_speed", "governed_speed = 3000", "engine.governed_speed = 3000: must be at least shift_speed"),
])
def test_speeds_out_of_order(tmp_path, capsys, key, line, expected):
    assert expected in user_error(capsys, "run", variant(tmp_path, (key, line)))


def test_cvt_high_ratio_not_below_low(tmp_path, capsys):
    path = variant(tmp_path, ("cvt_high_ratio", "cvt_high_ratio = 3.9"))
    assert "cvt.cvt_high_ratio = 3.9: must be below cvt_low_ratio" in user_error(capsys, "run", path)


@pytest.mark.parametrize("key, value", [("gearbox_efficiency", "1.01"),
                                        ("cv_joint_efficiency", "0"),
                                        ("cvt_efficiency_fixed", '"110 %"'),
                                        ("cvt_efficiency_shifting", "-0.9")])
def test_efficiency_outside_zero_one(tmp_path, capsys, key, value):
    path = variant(tmp_path, (key, f"{key} = {value}"))
    line = user_error(capsys, "run", path)
    assert f".{key} = {value}: must be in (0, 1]" in line


def test_cg_outside_wheelbase(tmp_path, capsys):
    path = variant(tmp_path, ("cg_to_front_axle", 'cg_to_front_axle = "3 m"'))
    assert 'chassis.cg_to_front_axle = "3 m": must lie inside the wheelbase' in \
        user_error(capsys, "run", path)


def test_wheelbase_not_above_mu_h(tmp_path, capsys):
    path = variant(tmp_path, ("wheelbase", 'wheelbase = "0.6 m"'), ("cg_height", 'cg_height = "0.8 m"'),
                   ("cg_to_front_axle", 'cg_to_front_axle = "0.3 m"'))
    line = user_error(capsys, "run", path)
    assert 'chassis.wheelbase = "0.6 m": must exceed static_friction * cg_height' in line


def test_torque_curve_not_positive(tmp_path, capsys):
    path = variant(tmp_path, ("torque_polynomial", "torque_polynomial = [-0.01, 20.0]"))
    line = user_error(capsys, "run", path)
    assert "engine.torque_polynomial = [-0.01, 20.0]: must give positive torque" in line


def test_torque_table_too_few_points(tmp_path, capsys):
    path = with_table(tmp_path, "speed = [2000, 3000, 4000]\ntorque = [19, 19.5, 17]\ndegree = 3")
    line = user_error(capsys, "run", path)
    assert "engine.torque_table = {speed = [2000, 3000, 4000]" in line
    assert "a degree-3 fit needs at least 4 points" in line


def test_torque_table_fit_not_positive(tmp_path, capsys):
    path = with_table(tmp_path, "speed = [2000, 3000, 4000]\ntorque = [-1, -1, -1]")
    line = user_error(capsys, "run", path)
    assert "engine.torque_table = " in line and "must give positive torque" in line


@pytest.mark.parametrize("args, expected", [
    (["--ratio", "-3"], "--ratio = -3: must be greater than zero"),
    (["--ratio", "0"], "--ratio = 0: must be greater than zero"),
    (["--ratio", "nan"], "--ratio = nan: must be a finite number"),
    (["--ratio", "fast"], "--ratio = fast: must be a plain number"),
    (["--dt", "-1 ms"], "--dt = -1 ms: must be greater than zero"),
    (["--dt", "0"], "--dt = 0: must be greater than zero"),
    (["--dt", "2 s"], "--dt = 2 s: must be at most 1 s"),
    (["--dt", "5 m"], "--dt = 5 m: must be a time"),
    (["--distance", "3 kg"], "--distance = 3 kg: must be a length"),
    (["--distance", "inf"], "--distance = inf: must be a finite number"),
    (["--solver", "magic"], "'--solver': 'magic' is not one of 'exact', 'stepping'"),
    (["--bogus"], "No such option"),
])
def test_bad_options(capsys, args, expected):
    assert expected in user_error(capsys, "run", *args)


def test_csv_into_a_directory(tmp_path, capsys):
    assert "is a directory" in user_error(capsys, "run", "--csv", str(tmp_path))


def test_csv_into_a_missing_directory(tmp_path, capsys):
    target = str(tmp_path / "no" / "such" / "run.csv")
    line = user_error(capsys, "run", "--solver", "stepping", "--csv", target)
    assert f"--csv = {target}: cannot write" in line


def test_unknown_command(capsys):
    assert "No such command 'sprint'" in user_error(capsys, "sprint")


# -- start-up: each command imports only what it uses --------------------------

HEAVY = ("matplotlib", "scipy.optimize", "scipy.integrate", "pint", "numpy")


def _modules_after(*args) -> set[str]:
    """The heavy modules loaded by ``cvtsim ARGS`` in a fresh process."""
    code = ("import sys\nfrom cvtsim.cli.main import main\n"
            f"status = main({list(args)!r})\n"
            f"print('loaded:', *(m for m in {HEAVY!r} if m in sys.modules))\n"
            "raise SystemExit(status)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    last = done.stdout.strip().splitlines()[-1].split()
    assert last[0] == "loaded:"
    return set(last[1:])


def test_help_imports_nothing_heavy():
    assert _modules_after("--help") == set()
    assert _modules_after("run", "--help") == set()


@pytest.mark.slow
def test_run_and_optimize_import_neither_matplotlib_nor_scipy_nor_pint():
    # the reference file's units ("11.5 in", "150 ft", ...) are read without pint
    assert _modules_after("run") == {"numpy"}
    assert _modules_after("optimize") == {"numpy"}
    assert _modules_after("vehicle") == {"numpy"}


@pytest.mark.slow
def test_report_imports_matplotlib(tmp_path):
    assert "matplotlib" in _modules_after("report", "--out", str(tmp_path / "r"))


def test_solver_names_written_in_the_cli_are_the_solvers():
    from cvtsim.simulate import SOLVERS, default_solver

    assert cli.SOLVER_NAMES == SOLVERS
    assert cli.DEFAULT_SOLVER == default_solver()


def test_vehicle_toml_loads_back_to_the_same_vehicle(capsys, tmp_path):
    import tomllib

    source = variant(tmp_path, ("mass", 'mass = "500 lb"'), ("grade", 'grade = "5 deg"'))
    code, out, err = invoke(capsys, "vehicle", source, "--toml")
    assert code == 0, err
    tomllib.loads(out)  # valid TOML
    written = tmp_path / "resolved.toml"
    written.write_text(out)
    again, original = load_vehicle(written), load_vehicle(source)
    assert again.vehicle == original.vehicle  # every float to the last bit
    assert again.settings == original.settings and again.name == original.name
    assert "--json" in user_error(capsys, "vehicle", "--toml", "--json")


def test_run_result_repr_is_short(reference):
    text = repr(simulate(reference, 8.0))
    assert len(text) < 300 and text.startswith("RunResult(gearbox_ratio=8, solver='exact'")
    assert "traversal_time=5.06" in text


def test_vehicle_toml_keeps_the_cvts_parts(capsys, tmp_path):
    """The parts (catalogue entries resolved, a part input changed by --set)
    and the parts' models are written, and load back to the same car."""
    code, out, err = invoke(capsys, "vehicle", "baja2025", "--set", "cvt_model=parts",
                            "--set", "helix_angle=28deg", "--toml")
    assert code == 0, err
    assert "[cvt.parts]" in out
    written = tmp_path / "resolved.toml"
    written.write_text(out)
    expected = load_vehicle("baja2025").vehicle.replace(cvt_model="parts", helix_angle="28 deg")
    assert load_vehicle(written).vehicle == expected
    assert load_vehicle("reference").vehicle.cvt_parts is None
    code, out, err = invoke(capsys, "vehicle", "reference", "--toml")
    assert "[cvt.parts]" not in out
