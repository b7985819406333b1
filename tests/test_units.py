import math

import pytest

from cvtsim.constants import STANDARD_GRAVITY
from cvtsim.errors import ParameterError, UnitError
from cvtsim.units import KINDS, format_quantity, parse_quantity

INCH = 0.0254  # m, exact by definition (1959)
POUND = 0.45359237  # kg, exact by definition (1959)
FOOT = 0.3048  # m, exact


@pytest.mark.parametrize("text, kind, expected, rel", [
    ("11.5 in", "length", 11.5 * INCH, 1e-12),  # 0.2921 m
    ("23 in", "length", 23 * INCH, 1e-12),  # 0.5842 m
    ("150 ft", "length", 150 * FOOT, 1e-12),  # 45.72 m
    ("500 lb", "mass", 500 * POUND, 1e-12),  # 226.796 kg
    ("500 lbf", "mass", 500 * POUND, 1e-12),  # a weight: lbf / g0 = lb
    ("14 ft*lbf", "torque", 14 * FOOT * POUND * STANDARD_GRAVITY, 1e-12),  # 18.98 N m
    ("550 lbf", "force", 550 * POUND * STANDARD_GRAVITY, 1e-12),
    ("1800 rpm", "engine_speed", 1800.0, 1e-12),
    ("188.49555921538757 rad/s", "engine_speed", 1800.0, 1e-12),
    ("30 rps", "engine_speed", 1800.0, 1e-12),
    ("85 %", "fraction", 0.85, 1e-12),
    ("85%", "fraction", 0.85, 1e-12),
    ("5 deg", "angle", 5 * math.pi / 180, 1e-12),
    ("1 ms", "time", 0.001, 1e-12),
    ("0.5 ms", "time", 0.0005, 1e-12),
    ("0.78 m^2", "area", 0.78, 1e-12),
    ("1 ft^2", "area", FOOT**2, 1e-12),
    ("1.204 kg/m^3", "density", 1.204, 1e-12),
    ("1 lb*ft^2", "inertia", POUND * FOOT**2, 1e-12),
    ("11.31 N*m", "torque", 11.31, 1e-12),
    ("-3 N", "force", -3.0, 1e-12),
])
def test_string_with_unit_converts_to_si(text, kind, expected, rel):
    assert parse_quantity(text, kind, "x") == pytest.approx(expected, rel=rel, abs=0)


def test_examples_from_the_brief():
    assert parse_quantity("11.5 in", "length") == pytest.approx(0.2921, abs=1e-12)
    assert parse_quantity("500 lbf", "mass") == pytest.approx(226.796, abs=5e-4)
    assert parse_quantity("14 ft*lbf", "torque") == pytest.approx(18.98, abs=5e-3)
    assert parse_quantity("85 %", "fraction") == pytest.approx(0.85, abs=1e-15)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_plain_number_means_the_nomenclature_unit(kind):
    assert parse_quantity(1.25, kind) == 1.25
    assert parse_quantity(3, kind) == 3.0
    assert isinstance(parse_quantity(3, kind), float)
    assert parse_quantity("1.25", kind) == 1.25  # a bare number in a string too


@pytest.mark.parametrize("text, kind", [
    ("23 kg", "length"),
    ("3 m", "mass"),
    ("1 s", "torque"),
    ("2 in in", "length"),
    ("5 %", "angle"),  # a percentage is not an angle (pint calls both dimensionless)
    ("5 deg", "fraction"),
    ("0.1 rad", "ratio"),
    ("30 Hz", "engine_speed"),  # ambiguous: 30 rev/s or 30 rad/s?
    ("1800 rpm", "time"),
    ("1 N", "inertia"),
])
def test_wrong_dimension_is_refused_naming_field_value_and_expectation(text, kind):
    with pytest.raises(UnitError) as caught:
        parse_quantity(text, kind, "tyres.tyre_radius")
    message = str(caught.value)
    assert message.startswith(f"tyres.tyre_radius = {text!r}: must be ")
    assert KINDS[kind].description in message
    assert "\n" not in message


def test_mass_error_message_gives_examples():
    with pytest.raises(UnitError, match=r"a mass, e\.g\. '226\.8 kg' or '500 lb'"):
        parse_quantity("3 m", "mass", "mass")


@pytest.mark.parametrize("value", ["big", "in", "", "3 foo", "1 + 2 m", "3 / 0 m", "20 degC",
                                   True, False, None, [1.0], {"a": 1}])
def test_not_a_number_is_refused(value):
    with pytest.raises(UnitError) as caught:
        parse_quantity(value, "length", "chassis.wheelbase")
    assert str(caught.value).startswith("chassis.wheelbase = ")
    assert "must be a length" in str(caught.value)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "nan m", "inf", "1e400 m",
                                   10**400])
def test_nan_and_infinity_are_refused(value):
    with pytest.raises(UnitError, match="must be a finite number"):
        parse_quantity(value, "length", "x")


def test_unit_error_is_a_parameter_error_with_its_parts():
    with pytest.raises(ParameterError) as caught:
        parse_quantity("3 s", "length", "chassis.cg_height")
    assert caught.value.field == "chassis.cg_height"
    assert caught.value.value == "3 s"
    assert caught.value.allowed.startswith("must be a length")


def test_unknown_kind_is_a_programming_error():
    with pytest.raises(ValueError, match="unknown kind"):
        parse_quantity(1.0, "speediness")


def test_format_quantity():
    assert format_quantity(0.2921, "length") == "0.2921 m"
    assert format_quantity(1800.0, "engine_speed") == "1800 rpm"
    assert format_quantity(0.85, "fraction") == "0.85"


# -- the units read without pint ---------------------------------------------------

from cvtsim import units  # noqa: E402


def test_the_reference_file_never_builds_pints_registry():
    import subprocess
    import sys

    code = ("import sys\nfrom cvtsim import units\nfrom cvtsim.io.vehiclefile import reference\n"
            "reference()\nprint(units.registry.cache_info().currsize, 'pint' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.stdout.split() == ["0", "False"], done.stderr


def test_the_registry_is_built_once():
    assert units.registry() is units.registry()
    assert units.ureg is units.registry()
