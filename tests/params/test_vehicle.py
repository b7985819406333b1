"""The Vehicle and RunSettings dataclasses: their field metadata, values
given with units through the API, and the checks made when they are built."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from cvtsim import constants
from cvtsim.errors import CvtsimWarning, ParameterError
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.params import metadata, validation, vehicle
from cvtsim.params.checks import (
    check_gearbox_ratio,
    check_gearbox_ratios,
    check_settings,
    check_vehicle,
)
from cvtsim.params.fields import FIELDS, field_info
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.physics import cvt, traction
from cvtsim.units import KINDS

INCH = 0.0254  # m, exact by definition
FOOT = 0.3048  # m, exact


# -- constants ------------------------------------------------------------------

def test_constants_live_in_one_module_and_the_old_names_are_the_same_objects():
    assert vehicle.GRAVITY is constants.GRAVITY == 9.81
    assert vehicle.BAJA_DISTANCE is constants.BAJA_DISTANCE == pytest.approx(150 * FOOT, abs=1e-12)
    assert cvt.RPM_PER_RAD_S is constants.RPM_PER_RAD_S
    assert traction.GRAVITY is constants.GRAVITY
    # 60 / (2 pi), bit for bit the value the model used before it moved.
    assert constants.RPM_PER_RAD_S == 60.0 / (2.0 * np.pi)


# -- field metadata ---------------------------------------------------------------

def test_every_field_carries_unit_symbol_section_and_source():
    for cls in (Vehicle, RunSettings):
        for f in dataclasses.fields(cls):
            assert set(f.metadata) == {"kind", "unit", "symbol", "section", "source"}, f.name
            assert f.metadata["source"], f.name
            kind = f.metadata["kind"]
            if kind == metadata.CHOICE:  # a reading of the model, named by a word
                assert f.default in metadata.CHOICES[f.name], f.name
            elif kind == metadata.PARTS:  # the CVT's parts, optional: their fields carry theirs
                assert f.default is None and f.metadata["unit"] == "-", f.name
            elif kind != metadata.COEFFICIENTS:
                # The unit CSV headers write is the kind's own unit ("-": a plain number).
                assert f.metadata["unit"] == (KINDS[kind].symbol or "-"), f.name


def test_field_info_examples():
    assert field_info("mass")[:5] == ("mass", "mass", "kg", "M", "chassis")
    assert field_info("shift_speed").unit == "rpm"
    assert field_info("shift_speed_rpm") is field_info("shift_speed")
    assert field_info("distance").owner is RunSettings
    assert field_info("time_step").location == "run.time_step"
    assert field_info("grade").default == 0.0 and not field_info("grade").required
    assert field_info("tyre_radius").required
    assert list(FIELDS)[:4] == ["mass", "wheelbase", "cg_height", "cg_to_front_axle"]


def test_field_info_of_an_unknown_name_suggests_the_nearest():
    with pytest.raises(ParameterError, match=r"^tyre_radios: unknown input; did you mean "
                                             r"tyre_radius\?$"):
        field_info("tyre_radios")


# -- values with units through the API -----------------------------------------------

def test_replace_and_run_settings_take_strings_with_units(reference):
    car = reference.replace(tyre_radius="11 in", mass="500 lb")
    assert car.tyre_radius == pytest.approx(11 * INCH, rel=1e-14)
    assert car.mass == pytest.approx(500 * 0.45359237, rel=1e-14)
    assert isinstance(car.tyre_radius, float)
    settings = RunSettings(distance="100 ft", time_step="0.5 ms")
    assert settings.distance == pytest.approx(100 * FOOT, rel=1e-14)
    assert settings.time_step == pytest.approx(5e-4, rel=1e-14)


def test_numpy_numbers_are_numbers(reference):
    car = reference.replace(gearbox_ratio=np.float32(7.5), grade=np.int64(0))
    assert type(car.gearbox_ratio) is float and car.gearbox_ratio == 7.5
    assert type(car.grade) is float


@pytest.mark.parametrize("value, expected", [
    ("11 kg", "tyre_radius = '11 kg': must be a length"),
    (True, "tyre_radius = True: must be a number"),
    (None, "tyre_radius = None: must be a number"),
    ("226.8.1 m", "tyre_radius = '226.8.1 m': must be a length"),
])
def test_replace_refuses_what_the_file_refuses(reference, value, expected):
    with pytest.raises(ParameterError) as caught:
        reference.replace(tyre_radius=value)
    assert str(caught.value).startswith(expected)
    assert caught.value.field == "tyre_radius"


# -- the gearbox ratio of a run -------------------------------------------------------

@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 0, 0.0, -1, True, False,
                                   "eight", "8 m", "2 4", None, [8.0]])
def test_check_gearbox_ratio_refuses(value):
    with pytest.raises(ParameterError) as caught:
        check_gearbox_ratio(value)
    assert caught.value.field == "gearbox_ratio"
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("value, expected", [("8.0", 8.0), (8, 8.0), (7.25, 7.25),
                                             (np.float64(9.5), 9.5)])
def test_check_gearbox_ratio_accepts(value, expected):
    assert check_gearbox_ratio(value) == expected
    assert type(check_gearbox_ratio(value)) is float


def test_check_gearbox_ratio_with_the_vehicle_refuses_an_overflowing_ratio(reference):
    assert check_gearbox_ratio(8.0, reference) == 8.0
    with pytest.raises(ParameterError, match=r"^gearbox_ratio = 1e\+308: makes the low "
                                             r"phase's overall ratio"):
        check_gearbox_ratio(1e308, reference)


def test_check_vehicle_and_settings():
    with pytest.raises(ParameterError, match=r"^vehicle = car: must be a cvtsim Vehicle"):
        check_vehicle("car")
    with pytest.raises(ParameterError, match=r"^settings = 8: must be a cvtsim RunSettings"):
        check_settings(8)
    assert check_settings(None) == RunSettings()


# -- rear wheels that lift (issue: they drove backwards) ------------------------------------

def test_rear_wheels_lifted_by_the_hitch_are_refused(reference):
    with pytest.raises(ParameterError) as caught:
        reference.replace(hitch_force_vertical=-5000.0)
    assert caught.value.field == "hitch_force_vertical"
    # Eq 1 at rest: (W b + R_hz L) / L with the reference's W = 226.8 * 9.81 N,
    # b = 0.8732 m, L = 1.5 m: 1295 - 5000 = -3705 N.
    load = (226.8 * 9.81 * 0.8732 - 5000.0 * 1.5) / 1.5
    assert f"is {load:.4g} N" in str(caught.value)
    assert "lifts the rear (driven) wheels at rest" in str(caught.value)


def test_rear_wheels_lifted_by_a_steep_downhill_are_refused(reference):
    # W_r = 0 at tan(theta) = -b / h: -60.2 deg for b = 0.8732 m, h = 0.5 m.
    limit = math.atan(-reference.cg_to_front_axle / reference.cg_height)
    reference.replace(grade=limit + 1e-3)  # just short of it: accepted
    with pytest.raises(ParameterError, match=r"^grade = .*lifts the rear"):
        reference.replace(grade=limit - 1e-3)


# -- numbers that overflow ------------------------------------------------------------

@pytest.mark.parametrize("changes, field", [
    ({"gearbox_ratio": 1e308}, "gearbox_ratio"),
    ({"gearbox_ratio": 1e-200}, "gearbox_ratio"),
    ({"torque_polynomial": (1e300, 8.3945e-3, 7.8578)}, "torque_polynomial"),
    ({"torque_polynomial": (-1.4879e-6, 8.3945e-3, 1e300)}, "torque_polynomial"),
    ({"tyre_radius": 1e-301}, "tyre_radius"),
    ({"mass": 1e300}, "mass"),
    ({"hitch_force_longitudinal": -1e300, "hitch_height": 1.0}, "hitch_force_longitudinal"),
])
def test_values_that_overflow_are_refused_in_one_line_without_numpy_warnings(
        reference, changes, field):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning would fail the test
        with pytest.raises(ParameterError) as caught:
            reference.replace(**changes)
    assert caught.value.field == field
    assert "\n" not in str(caught.value)


# -- implausible values: warned, not refused ------------------------------------------------

def _warnings_of(**changes):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Vehicle(**{**dataclasses.asdict(reference_vehicle()), **changes})
    return [str(w.message) for w in caught if issubclass(w.category, CvtsimWarning)]


def test_the_reference_car_draws_no_warning():
    assert _warnings_of() == []


def test_a_diameter_given_as_the_tyre_radius_is_warned():
    (message,) = _warnings_of(tyre_radius=23 * INCH)
    assert message.startswith("tyre_radius = 0.5842 m looks like a diameter")
    assert _warnings_of(tyre_radius=0.39) == []


def test_an_idle_clutch_torque_far_above_the_engine_is_warned():
    # Peak of eq 16 between 1600 and 3800 rpm: at 8.3945e-3 / (2 * 1.4879e-6) = 2821 rpm.
    peak = -1.4879e-6 * 2821**2 + 8.3945e-3 * 2821 + 7.8578
    (message,) = _warnings_of(idle_clutch_torque=40 * peak)
    assert message.startswith(f"idle_clutch_torque = {40 * peak:.4g} N m is 40 times the "
                              f"engine's peak torque ({peak:.4g} N m")
    assert _warnings_of(idle_clutch_torque=2.9 * peak) == []


def test_static_friction_below_rolling_resistance_is_warned():
    (message,) = _warnings_of(static_friction=0.03, kinetic_friction=0.03)
    assert message.startswith("static_friction = 0.03 is below "
                              "rolling_resistance_coefficient = 0.04")


# -- run settings -------------------------------------------------------------------

def test_too_many_steps_blame_max_time_when_it_is_the_long_one():
    with pytest.raises(ParameterError, match=r"^max_time = 1e\+09: must be at most "
                                             r"time_step \* 1e\+08 = 1e\+05 s"):
        RunSettings(max_time=1e9)
    with pytest.raises(ParameterError, match=r"^time_step = 1e-09: must be at least max_time"):
        RunSettings(time_step=1e-9)


def test_a_distance_below_a_nanometre_is_refused():
    # At 1e-20 m the exact solver divided by zero (a numpy RuntimeWarning).
    assert RunSettings(distance=1e-9).distance == 1e-9
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParameterError, match=r"^distance = 1e-20: must be at least 1e-09 m"):
            RunSettings(distance=1e-20)


def test_check_gearbox_ratios_names_the_first_bad_one(reference):
    assert check_gearbox_ratios(np.array([6.0, 8.0])).tolist() == [6.0, 8.0]
    assert check_gearbox_ratios(7.5).tolist() == [7.5]
    with pytest.raises(ParameterError, match=r"^gearbox_ratio = nan: must be a finite number"):
        check_gearbox_ratios([6.0, math.nan, -1.0])
    with pytest.raises(ParameterError, match=r"^gearbox_ratio = True: must be a number"):
        check_gearbox_ratios([6.0, True])
    with pytest.raises(ParameterError, match=r"^gearbox_ratio = 1e\+308: makes"):
        check_gearbox_ratios([6.0, 1e308], reference)
    with pytest.raises(ParameterError, match="needs at least one ratio"):
        check_gearbox_ratios([])


def test_wheels_far_lighter_than_any_car_has_are_refused(reference):
    # Issue 10, item 1: at wheel_inertia = 1e-6 kg m^2 eq 29 is so stiff that
    # the exact solver's explicit steps never finished a sliding run. The least
    # allowed is 1e-3 mass tyre_radius^2 (0.0194 kg m^2 for the reference car,
    # whose own is 0.985), named with its value.
    least = validation.MIN_WHEEL_INERTIA_SHARE * reference.mass * reference.tyre_radius ** 2
    assert least == pytest.approx(0.01935, rel=1e-3)
    for light in (1e-6, 1e-4, 0.99 * least):
        with pytest.raises(ParameterError, match=r"wheel_inertia = .*must be at least 0\.001 "
                           r"mass tyre_radius\^2 = 0\.0194 kg m\^2"):
            reference.replace(primary_inertia=1e-12, transmission_inertia=1e-12,
                              wheel_inertia=light)
    assert reference.replace(wheel_inertia=1.01 * least).wheel_inertia == 1.01 * least


# -- front wheels that lift at rest (issue 18, item 3) ----------------------------------

def test_front_wheels_lifted_at_rest_by_a_steep_grade_are_refused(reference):
    # Eq 1's front share at rest, W [(L - b) cos(theta) - h sin(theta)] / L,
    # is zero at atan((L - b) / h) = atan(0.6268 / 0.5) = 51.42 deg.
    reference.replace(grade=math.radians(51.3))  # just short of it: accepted
    with pytest.raises(ParameterError) as caught:
        reference.replace(grade=math.radians(51.5))
    text = str(caught.value)
    assert caught.value.field == "grade"
    assert text.startswith("grade = 0.898845: lifts the front wheels at rest")
    load = reference.weight * (0.6268 * math.cos(math.radians(51.5))
                               - 0.5 * math.sin(math.radians(51.5))) / 1.5
    assert f"is {load:.4g} N" in text
    assert text.endswith("a grade below 51.42 deg (atan((L - b) / h))")


def test_front_wheels_lifted_at_rest_by_the_hitch_are_refused(reference):
    # A sled pulling back at 0.5 m: R_hx h_h takes W (L - b) = 1394 N m off
    # the front axle's moment at 2789 N.
    car = reference.replace(hitch_height=0.5)
    most = reference.weight * (1.5 - 0.8732) / 0.5
    car.replace(hitch_force_longitudinal=0.99 * most)
    with pytest.raises(ParameterError, match=r"^hitch_force_longitudinal = 3000: lifts the "
                       r"front wheels at rest: .* below 2789\.\d+ N$"):
        car.replace(hitch_force_longitudinal=3000.0)
    # A tongue weight behind the rear axle tips the car back about it too.
    car = reference.replace(hitch_to_rear_axle=0.3)
    with pytest.raises(ParameterError, match=r"^hitch_force_vertical = 9000: lifts the front"):
        car.replace(hitch_force_vertical=9000.0)
