"""The [uncertain] table: distributions with units, truncation, the
settings, and one-line errors naming the key, the value and what is allowed."""

from __future__ import annotations

import math

import pytest

from cvtsim.errors import StudyFileError
from cvtsim.io.studyfile import load_study, parse_study
from cvtsim.io.uncertainfile import load_uncertain, parse_distribution_text
from cvtsim.io.vehiclefile import reference_vehicle
from tests.support.uncertain import uncertainty

STUDY = {"vehicle": "reference", "inputs": {"gearbox_ratio": [7.0, 8.0]},
         "events": {"acceleration": {"weight": 75}}}


def test_units_truncation_and_defaults():
    u = uncertainty({"mass": {"normal": ["500 lb", "10 lb"]},
                     "engagement_speed": {"triangular": ["1700 rpm", "1800 rpm", "1950 rpm"]},
                     "gearbox_efficiency": {"uniform": ["90 %", "99 %"], "low": 0.92}})
    mass, engagement, efficiency = u.inputs
    assert mass.parameters == pytest.approx((226.796185, 4.5359237))
    assert (mass.low, mass.high) == (0.0, math.inf)
    assert engagement.parameters == (1700.0, 1800.0, 1950.0)
    assert (efficiency.low, efficiency.high) == (0.92, 1.0)
    assert (u.samples, u.seed, u.sampling, u.objective, u.interval) == \
        (512, 0, "sobol", "expected", "wilson")


@pytest.mark.parametrize("table, words", [
    ({"mas": {"normal": [200, 5]}}, "uncertain.mas"),
    ({"mass": {"normal": [200]}}, "uncertain.mass.normal = [200]: must be a list [mean, sd]"),
    ({"mass": {"normal": [200, -1]}}, "the standard deviation must be at least 0"),
    ({"mass": {"gauss": [200, 1]}}, "uncertain.mass.gauss = 200"[:20]),
    ({"mass": 200}, "uncertain.mass = 200: must be a distribution"),
    ({"mass": {"normal": [-5, 1]}}, "must lie inside the interval"),
    ({"grade": {"normal": [0.1, 0.01]}}, "cannot be uncertain"),
    ({"samples": 0, "mass": {"normal": [200, 1]}}, "uncertain.samples = 0: must be a whole"),
    ({"sampling": "grid", "mass": {"normal": [200, 1]}}, "must be one of 'sobol', 'lhs'"),
    ({"objective": "p900", "mass": {"normal": [200, 1]}}, 'uncertain.objective = "p900"'),
    ({"samples": 8}, "names no uncertain input"),
    ({"correlation": [["mass", "static_friction", 0.5]], "mass": {"normal": [200, 1]}},
     "is not an uncertain input"),
])
def test_errors_name_the_key_the_value_and_what_is_allowed(table, words):
    with pytest.raises(StudyFileError) as error:
        uncertainty(table)
    assert words in str(error.value)
    assert "\n" not in str(error.value)


def test_a_study_reads_its_uncertain_table_and_slip_limit():
    study = parse_study(dict(STUDY, uncertain={"static_friction": {"normal": [0.9, 0.05]}},
                             constraints={"no_wheel_slip": ["acceleration"],
                                          "max_slip_probability": 0.05}))
    assert study.uncertain.names == ("static_friction",)
    assert study.constraints.max_slip_probability == (("acceleration", 0.05),)


def test_a_slip_limit_needs_samples_and_an_input_is_chosen_or_uncertain():
    with pytest.raises(StudyFileError, match="needs an \\[uncertain\\] table"):
        parse_study(dict(STUDY, constraints={"max_slip_probability": 0.05}))
    with pytest.raises(StudyFileError, match="uncertain.shift_speed .*is a design input too"):
        parse_study(dict(STUDY, inputs={"shift_speed": [3000, 3200]},
                         uncertain={"shift_speed": {"normal": [3100, 50]}}))
    with pytest.raises(StudyFileError, match="uncertain.gearbox_ratio"):
        parse_study(dict(STUDY, uncertain={"gearbox_ratio": {"normal": [8, 1]}}))
    with pytest.raises(StudyFileError, match="must be a probability"):
        parse_study(dict(STUDY, uncertain={"mass": {"normal": [200, 1]}},
                         constraints={"max_slip_probability": 5}))


def test_the_shipped_example_and_a_file_of_its_own(tmp_path):
    study = load_study("examples/robust-reference.toml")
    assert set(study.uncertain.names) >= {"static_friction", "mass",
                                         "rolling_resistance_coefficient"}
    path = tmp_path / "days.toml"
    path.write_text("[uncertain]\nmass = {uniform = ['220 kg', '235 kg']}\n")
    assert load_uncertain(path, reference_vehicle()).inputs[0].parameters == (220.0, 235.0)
    path.write_text("samples = 3\n")
    with pytest.raises(StudyFileError, match="\\[uncertain\\]: missing"):
        load_uncertain(path, reference_vehicle())


def test_the_command_line_form():
    made = parse_distribution_text("mass", "normal:226.8 kg:5 kg", reference_vehicle())
    assert made.parameters == (226.8, 5.0)
    with pytest.raises(StudyFileError, match="--vary-uncertain: mass.normal"):
        parse_distribution_text("mass", "normal:1", reference_vehicle())
