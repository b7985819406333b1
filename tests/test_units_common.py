"""The common units converted without pint agree with pint."""

import itertools

import pytest

from cvtsim import units
from cvtsim.errors import UnitError
from cvtsim.units import COMMON_UNITS, KINDS, parse_quantity

VALUES = [1, 0.5, 11.5, 23, 150, 500, 226.8, 0.001, 3.7e-5, 1234.5678, 9.87654321e10,
          -3, 1e-90, 7.123456789012345]
EXPRESSIONS = {
    "length": ["m", "mm", "cm", "km", "in", "ft"],
    "mass": ["kg", "g", "lb", "lbf", "N", "kN"],
    "force": ["N", "kN", "lbf", "kg*m/s^2"],
    "time": ["s", "ms", "min"],
    "angle": ["rad", "deg", "°"],
    "engine_speed": ["rpm", "rps", "rad/s", "rad/min", "deg/s"],
    "fraction": ["%", "percent"],
    "ratio": ["%"],
    "torque": ["N*m", "N m", "ft*lbf", "lbf*ft", "lbf ft", "kN*m", "kg*m^2/s^2"],
    "inertia": ["kg*m^2", "kg m^2", "kg*m**2", "lb*ft^2", "lb*ft**2", "lb*in^2", "g*cm^2"],
    "area": ["m^2", "ft^2", "in^2", "cm^2", "m*m", "m m", "ft*in"],
    "density": ["kg/m^3", "lb/ft^3", "g/cm^3", "kg/m**3", "kg*m^-3"],
}


def _through_pint(monkeypatch, text, kind):
    monkeypatch.setattr(units, "convert_common", lambda *args: None)
    try:
        return parse_quantity(text, kind, "x")
    finally:
        monkeypatch.undo()


@pytest.mark.parametrize("kind, unit", [(k, u) for k, us in EXPRESSIONS.items() for u in us])
def test_common_units_agree_with_pint(monkeypatch, kind, unit):
    for value in VALUES:
        text = f"{value} {unit}"
        assert units.convert_common(float(value), unit, KINDS[kind]) is not None, text
        fast = parse_quantity(text, kind, "x")
        # Both keep 15 significant digits; they may differ by one in the last
        # of them when the unrounded products straddle a rounding boundary.
        assert fast == pytest.approx(_through_pint(monkeypatch, text, kind), rel=1e-14, abs=0)


def test_every_common_unit_is_exercised():
    used = {name for us in EXPRESSIONS.values() for u in us
            for name in units.FACTOR_PATTERN.findall(u) for name in [name[0]]}
    assert set(COMMON_UNITS) <= used


@pytest.mark.parametrize("text, kind", list(itertools.product(
    ["3 kg", "5 %", "1 Hz", "2 m/s", "1 N*m"], ["length", "angle", "engine_speed"])))
def test_a_common_unit_of_the_wrong_kind_is_refused_as_pint_refuses_it(monkeypatch, text,
                                                                         kind):
    with pytest.raises(UnitError) as fast:
        parse_quantity(text, kind, "x")
    monkeypatch.setattr(units, "convert_common", lambda *args: None)
    with pytest.raises(UnitError) as slow:
        parse_quantity(text, kind, "x")
    assert str(fast.value) == str(slow.value)


def test_the_reference_file_loads_the_same_without_the_fast_path(monkeypatch):
    from cvtsim.io.vehiclefile import load_vehicle

    fast = load_vehicle(None)
    monkeypatch.setattr(units, "convert_common", lambda *args: None)
    assert load_vehicle(None) == fast  # every value bit for bit
