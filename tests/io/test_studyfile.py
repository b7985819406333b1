"""Study files: what they read, and one line for each thing wrong in one."""

import math

import pytest

from cvtsim.cli.main import main
from cvtsim.errors import StudyFileError, VehicleFileError
from cvtsim.io.studyfile import load_study
from tests.support.paths import ROOT

EXAMPLES = ROOT / "examples"

GOOD = """\
name = "a study"
vehicle = "reference"

[inputs]
gearbox_ratio = {start = 6, stop = 9, step = 0.5, resolution = 0.001}
shift_speed = {start = "3400 rpm", stop = "3800 rpm", step = "200 rpm", resolution = "5 rpm"}
cvt_low_ratio = [3.5, 3.9]

[constraints]
no_wheel_slip = ["acceleration"]
engagement_above_idle = "100 rpm"

[events.acceleration]
weight = 75
distance = "100 ft"

[events.hill_climb]
weight = 50
grade = "10 deg"
distance = "30 m"

[events.sled_pull]
weight = 75
hitch_force_longitudinal = "200 lbf"
hitch_force_growth = "50 N/m"

[events.top_speed]
weight = 25
"""


def write(tmp_path, text, name="study.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_study_reads_with_units_as_a_vehicle_file(tmp_path):
    study = load_study(write(tmp_path, GOOD))
    ratio, shift, low = study.inputs
    assert ratio.values == (6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0) and ratio.resolution == 0.001
    assert shift.values == (3400.0, 3600.0, 3800.0) and shift.resolution == 5.0
    assert low.values == (3.5, 3.9) and low.resolution is None  # options: never refined
    assert study.grid_size == 7 * 3 * 2
    acc, hill, sled, top = study.events
    assert acc.distance == pytest.approx(30.48, abs=1e-12)  # 100 ft, exactly 30.48 m
    assert hill.grade == pytest.approx(math.radians(10), rel=1e-14)
    assert sled.hitch_force_longitudinal == pytest.approx(200 * 0.45359237 * 9.80665, rel=1e-14)
    assert sled.hitch_force_growth == 50.0
    assert top.distance is None and top.grade == 0.0
    assert study.constraints.no_wheel_slip == ("acceleration",)
    assert study.constraints.engagement_above_idle == 100.0
    assert study.normalisation == "best" and study.refine_cells == 3


def test_a_vehicle_file_is_found_beside_the_study_and_set_overrides_it(tmp_path):
    (tmp_path / "car.toml").write_text(
        (ROOT / "src/cvtsim/data/reference.toml").read_text())
    study = load_study(write(tmp_path, GOOD.replace('"reference"', '"car.toml"')),
                       overrides={"mass": 250.0})
    assert study.vehicle.mass == 250.0


def test_a_study_whose_vehicle_is_itself_says_so(tmp_path):
    """It said "unknown key": the study read as a vehicle file."""
    path = write(tmp_path, GOOD.replace('"reference"', '"study.toml"'))
    with pytest.raises(StudyFileError) as error:
        load_study(path)
    assert 'vehicle = "study.toml": names this study file itself' in str(error.value)
    assert "unknown key" not in str(error.value)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("tune-*.toml")))
def test_the_shipped_examples_read(path):
    study = load_study(path)
    assert study.grid_size > 1 and study.events


BAD = [
    # (what is replaced, by what, the location the line must name, a phrase it must hold)
    ('vehicle = "reference"', 'vehicle = "nowhere.toml"', "vehicle = \"nowhere.toml\"",
     "no such vehicle file"),
    ('vehicle = "reference"\n', "", "vehicle", "missing"),
    ('name = "a study"', 'name = "a study"\nweights = 3', "weights = 3", "unknown key"),
    ("step = 0.5,", "step = -0.5,", "inputs.gearbox_ratio.step = -0.5",
     "greater than zero"),
    ("start = 6,", "start = 0,", "inputs.gearbox_ratio", "greater than zero"),
    ('stop = "3800 rpm"', 'stop = "3800 kg"', 'inputs.shift_speed.stop = "3800 kg"',
     "engine speed"),
    ("resolution = 0.001", "resolution = 2", "inputs.gearbox_ratio.resolution = 2",
     "at most the step"),
    ("cvt_low_ratio = [3.5, 3.9]", "cvt_low_ratio = [3.5, 3.5]", "inputs.cvt_low_ratio",
     "twice"),
    ("cvt_low_ratio = [3.5, 3.9]", "grade = [0.1, 0.2]", "inputs.grade",
     "set by the events"),
    ("cvt_low_ratio = [3.5, 3.9]", 'inertia_model = ["paper"]', "inputs.inertia_model",
     "cannot be a design input"),
    ("cvt_low_ratio = [3.5, 3.9]", "shift_sped = [3400]", "inputs.shift_sped",
     "did you mean shift_speed"),
    ("cvt_low_ratio = [3.5, 3.9]", "cvt_low_ratio = 3.9", "inputs.cvt_low_ratio = 3.9",
     "a range"),
    ('no_wheel_slip = ["acceleration"]', 'no_wheel_slip = ["drag_race"]',
     "constraints.no_wheel_slip", "the study's events"),
    ('engagement_above_idle = "100 rpm"', 'engagement_above_idle = "100 m"',
     'constraints.engagement_above_idle = "100 m"', "engine speed"),
    ("[events.top_speed]", "[events.endurance]", "[events.endurance]", "unknown event"),
    ("weight = 25", "weight = -1", "events.top_speed.weight = -1", "at least 0"),
    ("weight = 25", "", "events.top_speed.weight", "missing"),
    ('grade = "10 deg"', 'grade = "10 kg"', 'events.hill_climb.grade = "10 kg"', "angle"),
    ('grade = "10 deg"\n', "", "events.hill_climb.grade", "missing"),
    ('distance = "30 m"', 'distance = "-3 m"', 'events.hill_climb.distance = "-3 m"',
     "distance"),
    ('hitch_force_growth = "50 N/m"', 'hitch_force_growth = "50 N"',
     'events.sled_pull.hitch_force_growth = "50 N"', "force per distance"),
    ('distance = "100 ft"', 'distance = "100 ft"\ngrade = 0.1', "events.acceleration.grade",
     "unknown key"),
    ("[events.top_speed]\nweight = 25", '[score]\nnormalisation = "percent"',
     'score.normalisation = "percent"', "'best', 'range'"),
    ("[events.top_speed]\nweight = 25", "[refine]\ncells = -1", "refine.cells = -1",
     "whole number"),
    ("[events.top_speed]", "[events.top_speed", "line", "TOML syntax error"),
]


@pytest.mark.parametrize("old, new, location, phrase", BAD)
def test_each_study_file_error_is_one_line_naming_the_key(tmp_path, capsys, old, new,
                                                          location, phrase):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(VehicleFileError) as caught:
        load_study(path)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: "), message
    assert location in message and phrase in message, message
    # The command line: the same line, exit status 2, no traceback.
    code = main(["tune", str(path)])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.strip() == f"cvtsim: error: {message}"


def test_study_errors_are_study_file_errors_and_a_missing_file_says_so(tmp_path):
    with pytest.raises(StudyFileError, match="no such file"):
        load_study(tmp_path / "none.toml")
    with pytest.raises(StudyFileError, match=r"\[inputs\]: missing"):
        load_study(write(tmp_path, 'vehicle = "reference"\n[events.top_speed]\nweight = 1\n'))
    with pytest.raises(StudyFileError, match="at least one event a weight above 0"):
        load_study(write(tmp_path, GOOD.replace("weight = 75", "weight = 0")
                         .replace("weight = 50", "weight = 0").replace("weight = 25",
                                                                       "weight = 0")))
