"""The built-in vehicles: the modern Baja car's values against its sources,
names in place of files, and the ``vehicles`` and ``init`` commands."""

import json
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

from cvtsim.cli import vehicles as cli_vehicles
from cvtsim.errors import VehicleFileError
from cvtsim.io import builtins
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.simulate import simulate
from tests.support.cli import invoke, user_error
from tests.support.paths import ROOT

#: The Baja SAE chart of the Kohler CH440 (UW-Madison and McMaster Baja
#: simulators, TuksBaja), as model-notes.md gives it: rpm, N m.
CHART_SPEED = [2400, 2600, 2800, 3000, 3200, 3400, 3600]
CHART_TORQUE = [25.08, 24.54, 23.59, 22.51, 20.88, 19.66, 18.30]
BAJA_NAME = "Modern SAE Baja car, Kohler CH440 (baja2025)"


@pytest.fixture(scope="module")
def baja():
    return load_vehicle("baja2025")


def torque(car, speed):
    """Eq 16: the coefficients are highest power first (the file format)."""
    return np.polyval(car.torque_polynomial, speed)


# -- the registry ---------------------------------------------------------------

def test_every_builtin_has_a_file_and_a_description():
    paths = builtins.builtin_vehicles()
    assert list(paths) == ["reference", "baja2025"]
    for name, path in paths.items():
        assert path.is_file(), name
        tomllib.loads(path.read_text(encoding="utf-8"))
        assert builtins.descriptions()[name].strip()
        assert builtins.source(name) == f"cvtsim/data/{path.name}"
    assert builtins.DEFAULT == "reference"


@pytest.mark.parametrize("name", list(builtins.BUILTINS))
def test_a_name_reads_the_same_as_its_file(name):
    by_name = load_vehicle(name)
    by_path = load_vehicle(Path(str(builtins.builtin_vehicles()[name])))
    assert by_name == by_path


def test_no_vehicle_is_the_reference():
    assert load_vehicle(None) == load_vehicle("reference")


def test_a_path_object_or_a_relative_path_is_a_file_not_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(VehicleFileError, match=r"^baja2025: no such file$"):
        load_vehicle(Path("baja2025"))
    with pytest.raises(VehicleFileError, match=r"^\./baja2025: no such file$"):
        load_vehicle("./baja2025")
    assert not builtins.is_builtin("baja2025.toml") and not builtins.is_builtin(None)


# -- the modern Baja car against its sources ------------------------------------

def test_baja2025_chassis(baja):
    car, settings, name = baja
    assert name == BAJA_NAME
    assert car.mass == 275.0
    assert car.wheelbase == 1.422 and car.cg_height == 0.509
    # 55 % on the rear axle: b / L, the file's b rounded to 0.1 mm.
    assert car.cg_to_front_axle / car.wheelbase == pytest.approx(0.55, abs=0.0001 / 1.422)
    assert car.tyre_radius == pytest.approx(11.5 * 0.0254, rel=1e-12)  # 23 in tyres
    assert (car.cvt_low_ratio, car.cvt_high_ratio) == (3.9, 0.9)
    assert settings.distance == pytest.approx(45.72, rel=1e-12)


def test_baja2025_speeds_and_inertias(baja):
    car = baja.vehicle
    assert car.governed_speed == 3800  # Baja SAE rules for the CH440
    assert car.idle_speed < car.engagement_speed < car.shift_speed <= car.governed_speed
    assert 2000 <= car.engagement_speed <= 2200
    assert 3400 <= car.shift_speed <= 3600
    assert car.primary_inertia == pytest.approx(0.02)
    assert car.transmission_inertia == pytest.approx(0.01)
    # Two driven wheels of 0.25-0.45 kg m^2 each, plus up to 0.02 for the shafts.
    assert 2 * 0.25 <= car.wheel_inertia <= 2 * 0.45 + 0.02


def test_baja2025_torque_follows_the_chart(baja):
    car = baja.vehicle
    # The requirement: within 2 % at both ends of the chart.
    for speed, chart in ((2400, 25.08), (3600, 18.30)):
        assert torque(car, speed) == pytest.approx(chart, rel=0.02)
    # The file's comment: within 0.3 N m of every point.
    assert np.max(np.abs(torque(car, CHART_SPEED) - CHART_TORQUE)) < 0.3
    # ... and its printed coefficients, to the digits it prints.
    assert car.torque_polynomial == pytest.approx((-1.949e-6, 5.838e-3, 22.42), rel=5e-4)
    # ... and "the fit published for 2025 lies 1-4 % below" over the chart's span.
    above = torque(car, CHART_SPEED) / np.polyval([-2e-6, 0.0058, 22.536], CHART_SPEED) - 1
    assert 0.01 <= above.min() and above.max() <= 0.04


def test_baja2025_torque_positive_from_idle_to_governed(baja):
    car = baja.vehicle
    speeds = np.linspace(car.idle_speed, car.governed_speed, 2201)
    values = torque(car, speeds)
    assert values.min() > 0
    assert values.min() == pytest.approx(torque(car, car.governed_speed))  # falls throughout
    assert torque(car, 1800) == pytest.approx(26.6, abs=0.05)  # the file's comment


def test_baja2025_comments_on_power_and_clutch_torque(baja):
    car = baja.vehicle
    speeds = np.arange(2400.0, 3800.0, 1.0)
    power = torque(car, speeds) * speeds * np.pi / 30
    # "peak power about 3200 rpm, 7.1 kW"
    assert abs(speeds[np.argmax(power)] - 3200) <= 50
    assert power.max() / 1000 == pytest.approx(7.1, abs=0.05)
    # T_i: the paper's eq 24 proportion (11.31 of 18.147 N m) of T at engagement,
    # to the 0.1 N m the file gives it.
    assert car.idle_clutch_torque == pytest.approx(
        11.31 / 18.147 * torque(car, car.engagement_speed), abs=0.05)
    assert torque(car, car.engagement_speed) == pytest.approx(26.09, abs=0.005)


# -- names where files are taken -------------------------------------------------

def test_cvtsim_run_baja2025(capsys, baja):
    code, out, err = invoke(capsys, "run", "baja2025", "--json")
    assert code == 0, err
    data = json.loads(out)
    api = simulate(baja.vehicle, None, baja.settings)
    assert data["traversal_time"] == api.traversal_time
    assert data["top_speed"] == api.top_speed
    code, out, _ = invoke(capsys, "run", "baja2025")
    assert code == 0 and out.startswith(BAJA_NAME) and "gearbox ratio 8.32" in out


@pytest.mark.slow
@pytest.mark.parametrize("args", [
    ["estimate", "baja2025"],
    ["vehicle", "baja2025"],
    ["sweep", "baja2025", "--ratios", "7,8"],
    ["compare", "baja2025", "reference"],
])
def test_every_command_takes_a_builtin_name(capsys, args):
    code, out, err = invoke(capsys, *args)
    assert code == 0, err
    assert BAJA_NAME in out


def test_the_name_is_case_sensitive(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert user_error(capsys, "run", "Baja2025") == "cvtsim: error: Baja2025: no such file"


# -- cvtsim vehicles --------------------------------------------------------------

def test_vehicles_lists_names_and_descriptions(capsys):
    code, out, _ = invoke(capsys, "vehicles")
    assert code == 0
    lines = out.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(builtins.BUILTINS)
    for line, text in zip(lines, builtins.descriptions().values()):
        assert text in line
    assert "(default)" in lines[0] and "(default)" not in lines[1]


def test_vehicles_json(capsys):
    code, out, _ = invoke(capsys, "vehicles", "--json")
    assert code == 0
    rows = json.loads(out)["vehicles"]
    assert [(r["name"], r["description"]) for r in rows] == list(builtins.descriptions().items())
    assert [r["default"] for r in rows] == [True, False]


@pytest.mark.parametrize("command", ["vehicles", "init"])
def test_help_has_examples(capsys, command):
    code, out, _ = invoke(capsys, command, "--help")
    assert code == 0 and "Examples" in out and f"cvtsim {command}" in out


# -- cvtsim init ------------------------------------------------------------------

@pytest.mark.parametrize("builtin", list(builtins.BUILTINS))
def test_init_writes_a_copy_that_loads_as_the_builtin(capsys, tmp_path, builtin):
    path = tmp_path / "my_car.toml"
    code, out, err = invoke(capsys, "init", str(path), "--from", builtin)
    assert code == 0, err
    assert f"{path} written" in out
    written = load_vehicle(path)
    original = load_vehicle(builtin)
    assert written.vehicle == original.vehicle and written.settings == original.settings
    assert written.name == "my_car"
    # Every comment of the built-in is kept; only the name line changed.
    text = path.read_text(encoding="utf-8")
    packaged = builtins.read_bytes(builtin).decode("utf-8")
    assert text.startswith("# A vehicle file started by `cvtsim init` from the built-in "
                           f"vehicle '{builtin}'.")
    kept = [line for line in packaged.splitlines() if not line.startswith("name = ")]
    body = [line for line in text.splitlines() if not line.startswith("name = ")]
    assert body[-len(kept):] == kept
    assert os.listdir(tmp_path) == ["my_car.toml"]  # no temporary file left


def test_init_defaults_to_the_reference(capsys, tmp_path):
    path = tmp_path / "car.toml"
    code, out, _ = invoke(capsys, "init", str(path), "--json")
    assert code == 0
    assert json.loads(out) == {"written": str(path), "from": "reference"}
    assert load_vehicle(path).vehicle == load_vehicle("reference").vehicle


def test_init_never_overwrites(capsys, tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("# my own car\n", encoding="utf-8")
    line = user_error(capsys, "init", str(path), "--from", "baja2025")
    assert line == (f"cvtsim: error: NAME.toml = {path}: file exists; cvtsim init never "
                    "overwrites a file: choose another name")
    assert path.read_text(encoding="utf-8") == "# my own car\n"
    assert os.listdir(tmp_path) == ["mine.toml"]


def test_init_bad_arguments(capsys, tmp_path):
    assert user_error(capsys, "init", str(tmp_path / "x.toml"), "--from", "nope") == (
        "cvtsim: error: --from = nope: not a built-in vehicle; the built-ins are "
        "reference, baja2025 (cvtsim vehicles)")
    assert user_error(capsys, "init", str(tmp_path)) == (
        f"cvtsim: error: NAME.toml = {tmp_path}: is a folder; give a file name")
    missing = tmp_path / "no" / "x.toml"
    assert user_error(capsys, "init", str(missing)) == (
        f"cvtsim: error: NAME.toml = {missing}: the folder {missing.parent} does not exist")
    assert os.listdir(tmp_path) == []


def test_init_loses_the_race_to_another_writer(capsys, tmp_path, monkeypatch):
    """A file that appears between the check and the write is kept, and no
    temporary file is left."""
    path = tmp_path / "car.toml"

    def link(source, target):
        Path(target).write_text("# theirs\n", encoding="utf-8")
        raise FileExistsError(target)

    monkeypatch.setattr(cli_vehicles.os, "link", link)
    assert "file exists" in user_error(capsys, "init", str(path))
    assert path.read_text(encoding="utf-8") == "# theirs\n"
    assert os.listdir(tmp_path) == ["car.toml"]


def test_init_without_hard_links(capsys, tmp_path, monkeypatch):
    def link(source, target):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(cli_vehicles.os, "link", link)
    path = tmp_path / "car.toml"
    code, _, err = invoke(capsys, "init", str(path), "--from", "baja2025")
    assert code == 0, err
    assert load_vehicle(path).vehicle == load_vehicle("baja2025").vehicle
    assert os.listdir(tmp_path) == ["car.toml"]


def test_init_names_a_vehicle_with_quotes_safely(capsys, tmp_path):
    path = tmp_path / 'my "fast" car.toml'
    assert invoke(capsys, "init", str(path))[0] == 0
    assert load_vehicle(path).name == 'my "fast" car'


# -- the guide's account of the car -----------------------------------------------

README = ROOT / "docs" / "vehicles.md"


@pytest.mark.slow
@pytest.mark.skipif(not README.is_file(), reason="the README is beside the tests in a checkout")
def test_readme_shows_what_optimize_baja2025_prints(capsys, baja):
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## The modern Baja car"):]
    shown = section.split("```sh\ncvtsim optimize baja2025\n```\n\n```\n", 1)[1]
    shown = shown.split("```", 1)[0]
    code, out, _ = invoke(capsys, "optimize", "baja2025")
    assert code == 0
    assert shown.strip() == out.strip()
    # The figures of the paragraph below it, to the digits it gives.
    from cvtsim.analysis.optimum import optimize
    from cvtsim.simulate import simulate

    paragraph = section[section.index("The file charges each rotating part"):
                        section.index("## The files")]
    paragraph = " ".join(paragraph.split())
    car = baja.vehicle
    best = optimize(car)
    assert (f"the traction-limited ratio is {best.traction_limited_ratio:.2f} "
            f"({best.traction_limited_run.traversal_time:.3f} s over 150 ft)") in paragraph
    assert (f"least-time ratio, {best.min_time_ratio:.2f} "
            f"({best.summary()['min_time_traversal_time']:.3f} s over 150 ft, against "
            f"{simulate(car).traversal_time:.3f} s at the file's starting ratio of "
            f"{car.gearbox_ratio:g})") in paragraph
    lumped = optimize(car.replace(inertia_model="paper"))
    assert lumped.summary()["traction_limit_status"] == "never_slips"
    assert (f"least time would come at {lumped.min_time_ratio:.2f}, "
            f"{lumped.summary()['min_time_traversal_time']:.3f} s") in paragraph
    r2 = car.tyre_radius ** 2
    reflected = ((car.primary_inertia + car.transmission_inertia)
                 * (car.cvt_low_ratio * car.gearbox_ratio) ** 2 / r2)
    per_shaft = (car.transmission_inertia * car.gearbox_ratio ** 2 + car.wheel_inertia) / r2
    assert f"add {reflected:.0f} kg at {car.gearbox_ratio:.2f}" in paragraph
    assert f"wheels ({per_shaft:.0f} kg at the file's ratio of {car.gearbox_ratio:.2f})" \
        in paragraph
