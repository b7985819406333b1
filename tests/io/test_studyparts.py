"""A study's part inputs: numeric ones as ranges or lists, a part
catalogue's entries by name, a choice given one reading; the refusals,
each one line naming the study file's key."""

import math

import numpy as np
import pytest

from cvtsim.errors import StudyFileError
from cvtsim.io import studyparts
from cvtsim.io.partsfile import catalogue_fields
from cvtsim.io.studyfile import parse_study


def study(inputs, vehicle="baja2025"):
    return parse_study({"vehicle": vehicle, "inputs": inputs,
                        "events": {"acceleration": {"weight": 1}}}, "<test>")


def test_part_inputs_ranges_lists_and_catalogue_entries():
    s = study({"cvt_model": "parts",
               "helix_angle": {"start": "28 deg", "stop": "38 deg", "step": "5 deg",
                               "resolution": "0.5 deg"},
               "flyweight_mass": ["56 g", "67 g"],
               "primary_spring": ["gx9-black", "gx9-orange"]})
    assert s.vehicle.cvt_model == "parts"
    angle, mass, spring = s.inputs
    assert angle.values == pytest.approx(np.radians([28.0, 33.0, 38.0]), rel=1e-12)
    assert angle.resolution == pytest.approx(math.radians(0.5))
    assert mass.values == (0.056, 0.067) and mass.resolution is None
    names = studyparts.catalogue_names("primary_spring")
    assert [names[int(v)] for v in spring.values] == ["gx9-black", "gx9-orange"]
    assert spring.resolution is None  # options, never refined
    assert studyparts.input_unit("primary_spring") == "-"
    # a design's entry becomes the fields it gives
    columns = studyparts.vehicle_columns(s.vehicle, {"primary_spring": np.array(spring.values),
                                                     "gearbox_ratio": np.array([7.0, 8.0])})
    black = catalogue_fields("primary_spring", "gx9-black")
    assert set(columns) == {"gearbox_ratio", *black}
    assert columns["primary_spring_rate"][0] == black["primary_spring_rate"]
    car = studyparts.design_vehicle(s.vehicle, {"primary_spring": "gx9-black"})
    assert car.cvt_parts.primary.primary_spring_rate == black["primary_spring_rate"]


def test_the_vehicles_own_entry_is_the_current_design():
    s = study({"cvt_model": "parts", "helix": ["gx9-28", "gx9-33"]})
    # baja2025's helix is gx9-38: its index, though the study does not list it
    assert studyparts.entry_label("helix", studyparts.current_value("helix", s.vehicle)) \
        == "gx9-38"
    odd = s.vehicle.replace(helix_radius=0.05)
    assert studyparts.current_value("helix", odd) == studyparts.OWN_PARTS
    own = studyparts.entry_fields("helix", studyparts.OWN_PARTS, odd)
    assert own["helix_radius"] == 0.05


@pytest.mark.parametrize("inputs, where, phrase", [
    ({"helix_angle": ["28 deg", "38 deg"]}, "inputs.helix_angle",
     'changes nothing while the vehicle\'s cvt_model is "paper"'),
    ({"cvt_model": "parts", "helix": ["gx9-28", "gx9-99"]}, "inputs.helix[1]",
     'must name one of "gx9-24"'),
    ({"cvt_model": "parts", "helix": ["gx9-28", "gx9-28"]}, "inputs.helix", "twice"),
    ({"cvt_model": "parts", "helix": "gx9-28"}, "inputs.helix", "non-empty list"),
    ({"cvt_model": "parts", "helix": ["gx9-28"], "helix_angle": ["30 deg"]},
     "inputs.helix_angle", "is given by inputs.helix"),
    ({"cvt_model": ["paper", "parts"], "gearbox_ratio": [7, 8]}, "inputs.cvt_model",
     "cannot be a design input"),
    ({"cvt_model": "gears", "gearbox_ratio": [7, 8]}, "inputs.cvt_model", "must be one of"),
    ({"cvt_model": "parts"}, "[inputs]", "no design input"),
    ({"cvt_model": "parts", "ramp_angle": ["13 deg"]}, "inputs.ramp_angle",
     "cannot be a design input"),
    ({"cvt_model": "parts", "helix_angle": ["28 deg", "95 deg"]}, "inputs.helix_angle",
     "between 0 and 90 deg"),
])
def test_refusals_name_the_key(inputs, where, phrase):
    with pytest.raises(StudyFileError) as error:
        study(inputs)
    text = str(error.value)
    assert text.startswith(f"<test>: {where}") and phrase in text, text


def test_part_inputs_need_the_parts():
    with pytest.raises(StudyFileError, match=r"inputs.helix_angle.*no \[cvt.parts\]"):
        study({"helix_angle": ["28 deg"], "gearbox_ratio": [7, 8]}, vehicle="reference")
