"""Reading a vehicle file's [cvt.parts] (cvtsim.io.partsfile) and the part
catalogues it names; a vehicle without parts is as before."""

import math
import tomllib

import pytest

from cvtsim.errors import VehicleFileError
from cvtsim.io import builtins
from cvtsim.io.partsfile import CATALOGUES, catalogue
from cvtsim.io.vehiclefile import load_vehicle, parse_vehicle
from cvtsim.params.parts import CvtParts


def baja_data():
    return tomllib.loads(builtins.read_bytes("baja2025").decode())


def read(parts):
    data = baja_data()
    data["cvt"]["parts"] = parts
    return parse_vehicle(data, source="car.toml").vehicle


def test_the_builtin_reads_its_parts_from_the_catalogues():
    parts = load_vehicle("baja2025").vehicle.cvt_parts
    assert isinstance(parts, CvtParts)
    assert parts.primary.flyweight_count == 8 and parts.primary.flyweight_mass == 0.067
    assert parts.secondary.helix_angle == pytest.approx(math.radians(38), rel=1e-15)
    assert parts.primary.ramp_travel == (0.0, 0.005, 0.01, 0.016, 0.024)


def test_a_vehicle_without_parts_is_unchanged():
    car = load_vehicle("reference").vehicle
    assert car.cvt_parts is None
    assert "cvt_parts" not in car.to_dict()
    assert "cvt_parts" not in load_vehicle("baja2025").vehicle.to_dict()


def test_every_catalogue_entry_reads():
    for key in CATALOGUES:
        for name in catalogue(key):
            data = dict(baja_data()["cvt"]["parts"])
            data[key] = name
            assert read(data).cvt_parts is not None


def test_a_straight_ramp_is_one_angle():
    data = dict(baja_data()["cvt"]["parts"], ramp_travel="0 mm", ramp_angle="15 deg")
    assert read(data).cvt_parts.primary.ramp_angle == pytest.approx((math.radians(15),), rel=1e-14)


@pytest.mark.parametrize("change, message", [
    ({"helix": "gx9-99"}, r'cvt\.parts\.helix = "gx9-99": must name one of "gx9-24"'),
    ({"helix_angle": "30 deg"}, r'cvt\.parts\.helix_angle = "30 deg": given by '
                                r"cvt\.parts\.helix = 'gx9-38'"),
    ({"flyweight_raduis": "50 mm"}, r"unknown key; did you mean flyweight_radius\?"),
    ({"belt_length": "34 kg"}, r'cvt\.parts\.belt_length = "34 kg": must be a length'),
    ({"belt_length": "1 in"}, r'cvt\.parts\.belt_length = "1 in": must be between'),
    ({"ramp_angle": ["13 deg"]}, r"ramp_travel = .*: must have one travel for each"),
    ({"sheave_half_angle": "50 deg"}, r"must be between 0 and 45 deg"),
])
def test_errors_name_the_key_the_value_and_what_is_allowed(change, message):
    data = dict(baja_data()["cvt"]["parts"], **change)
    with pytest.raises(VehicleFileError, match=message) as caught:
        read(data)
    assert str(caught.value).startswith("car.toml: ")
    assert "\n" not in str(caught.value)


def test_a_missing_part_is_named():
    data = dict(baja_data()["cvt"]["parts"])
    del data["belt_friction"]
    with pytest.raises(VehicleFileError, match=r"cvt\.parts\.belt_friction: missing"):
        read(data)
