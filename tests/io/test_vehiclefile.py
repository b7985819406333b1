import dataclasses
import tomllib

import numpy as np
import pytest

from cvtsim.errors import ParameterError, VehicleFileError
from cvtsim.io.vehiclefile import (
    FIELD_SECTION,
    SCHEMA,
    load_vehicle,
    parse_vehicle,
    reference,
    reference_vehicle,
)
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.physics.engine import PAPER_TORQUE_POLYNOMIAL, engine_torque
from cvtsim.units import parse_quantity
from tests.support.paths import ROOT
from tests.support.vehiclefiles import REFERENCE_TEXT, error_of, variant, with_table

# -- the schema and the reference file ----------------------------------------

def test_schema_holds_every_dataclass_field_exactly_once():
    keys = [k for section in SCHEMA.values() for k in section if k != "torque_table"]
    assert len(keys) == len(set(keys))
    fields = {f.name for f in dataclasses.fields(Vehicle)} | \
        {f.name for f in dataclasses.fields(RunSettings)}
    # The CVT's parts are the [cvt.parts] table (its own keys), not a key of a section.
    assert "cvt_parts" in fields and "cvt_parts" not in keys
    assert set(keys) == fields - {"cvt_parts"}


def test_reference_loads_and_matches_its_raw_values():
    car, settings, name = load_vehicle()
    assert isinstance(car, Vehicle) and isinstance(settings, RunSettings)
    raw = tomllib.loads(REFERENCE_TEXT)
    assert name == raw["name"]
    for section, keys in raw.items():
        if section == "name":
            continue
        for key, value in keys.items():
            kind = SCHEMA[section][key]
            target = settings if section == "run" else car
            if key == "torque_polynomial":
                assert car.torque_polynomial == tuple(value)
            elif kind == "choice":
                assert getattr(target, key) == value, key
            else:
                assert getattr(target, key) == parse_quantity(value, kind), key


def test_reference_helpers_agree():
    assert reference_vehicle() == load_vehicle().vehicle
    assert reference() == load_vehicle()


def test_plain_numbers_are_si_and_weight_is_mass(tmp_path):
    path = variant(tmp_path, ("mass", 'mass = "500 lbf"'), ("tyre_radius", "tyre_radius = 0.3"),
                   ("idle_speed", 'idle_speed = "26.5 rps"'), ("grade", 'grade = "2 deg"'),
                   ("time_step", 'time_step = "0.5 ms"'), ("distance", "distance = 100"))
    car, settings, _ = load_vehicle(path)
    assert car.mass == pytest.approx(500 * 0.45359237, rel=1e-12)
    assert car.tyre_radius == 0.3
    assert car.idle_speed == pytest.approx(1590.0, rel=1e-12)
    assert car.grade == pytest.approx(np.radians(2.0), rel=1e-12)
    assert settings.time_step == pytest.approx(0.0005, rel=1e-12)
    assert settings.distance == 100.0


def test_defaults_apply_when_left_out(tmp_path):
    path = variant(tmp_path, ("grade", ""), ("air_density", ""), ("distance", ""),
                   ("time_step", ""), ("cvt_efficiency_fixed", ""))
    car, settings, _ = load_vehicle(path)
    assert car.grade == 0.0 and car.air_density == 1.204 and car.cvt_efficiency_fixed == 0.85
    assert settings == RunSettings()


def test_name_defaults_to_file_stem(tmp_path):
    path = variant(tmp_path, ("name", ""), name="buggy.toml")
    assert load_vehicle(path).name == "buggy"


def test_overrides_supply_a_missing_gearbox_ratio(tmp_path):
    path = variant(tmp_path, ("gearbox_ratio", ""))
    assert load_vehicle(path, overrides={"gearbox_ratio": 7.5}).vehicle.gearbox_ratio == 7.5
    with pytest.raises(ParameterError, match="gearbox_ratio"):
        load_vehicle(None, overrides={"gearbox_ratio": -1.0})


def test_parse_vehicle_from_a_dict():
    data = tomllib.loads(REFERENCE_TEXT)
    loaded = parse_vehicle(data, source="mine")
    assert loaded.vehicle == reference_vehicle()
    data["tyres"]["tyre_radius"] = "3 s"
    with pytest.raises(VehicleFileError, match=r"^mine: tyres\.tyre_radius = \"3 s\": must be a length"):
        parse_vehicle(data, source="mine")


# -- the torque table ---------------------------------------------------------

def test_torque_table_fit_reproduces_the_paper_polynomial(tmp_path):
    speeds = np.linspace(1600, 3800, 12)
    torques = engine_torque(speeds, PAPER_TORQUE_POLYNOMIAL)
    table = (f"speed = [{', '.join(repr(float(s)) for s in speeds)}]\n"
             f"torque = [{', '.join(repr(float(t)) for t in torques)}]")
    car = load_vehicle(with_table(tmp_path, table)).vehicle
    np.testing.assert_allclose(car.torque_polynomial, PAPER_TORQUE_POLYNOMIAL, rtol=1e-9)


def test_torque_table_three_points_by_hand_with_units(tmp_path):
    # Solved by hand: a 2000^2 + b 2000 + c = 19, ... gives a = -1.5e-6,
    # b = 0.008, c = 9. Torques given in ft*lbf, speeds partly with units.
    nm_per_ftlbf = 0.3048 * 0.45359237 * 9.80665
    torques = ", ".join(f'"{t / nm_per_ftlbf!r} ft*lbf"' for t in (19.0, 19.5, 17.0))
    table = f'speed = ["2000 rpm", 3000, "4000 rpm"]\ntorque = [{torques}]\ndegree = 2'
    car = load_vehicle(with_table(tmp_path, table)).vehicle
    np.testing.assert_allclose(car.torque_polynomial, (-1.5e-6, 0.008, 9.0), rtol=1e-9)


def test_torque_table_default_degree_is_two_and_degree_is_used(tmp_path):
    speeds = [1600, 2000, 2400, 2800, 3200, 3600, 4000]
    cubic = (1e-10, -2e-6, 0.009, 8.0)
    torques = [float(np.polyval(cubic, s)) for s in speeds]
    base = f"speed = {speeds}\ntorque = {torques}"
    quad = load_vehicle(with_table(tmp_path, base, name="a.toml")).vehicle
    assert len(quad.torque_polynomial) == 3
    third = load_vehicle(with_table(tmp_path, base + "\ndegree = 3", name="b.toml")).vehicle
    np.testing.assert_allclose(third.torque_polynomial, cubic, rtol=1e-7)


# -- bad files ----------------------------------------------------------------

def test_missing_file(tmp_path):
    error = error_of(tmp_path / "nothere.toml")
    assert str(error).endswith("no such file")


def test_directory_is_not_a_file(tmp_path):
    assert "is a directory" in str(error_of(tmp_path))


def test_toml_syntax_error_gives_the_line(tmp_path):
    path = variant(tmp_path, ("wheelbase", "wheelbase = = 1.5"))
    line = REFERENCE_TEXT.splitlines().index(
        next(text for text in REFERENCE_TEXT.splitlines() if text.startswith("wheelbase"))) + 1
    assert f": line {line}, column " in str(error_of(path))
    assert "TOML syntax error" in str(error_of(path))


def test_toml_error_at_end_of_file(tmp_path):
    path = variant(tmp_path, append='\nbroken = "unterminated')
    assert "(end of file): TOML syntax error: unterminated string" in str(error_of(path))


def test_not_utf8(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b"name = \"\xff\"\n")
    assert "not UTF-8" in str(error_of(path))


def test_unknown_key_suggests_nearest(tmp_path):
    path = variant(tmp_path, ("tyre_radius", 'tire_radius = "11.5 in"'))
    assert str(error_of(path)).endswith(
        'tyres.tire_radius = "11.5 in": unknown key; did you mean [tyres] tyre_radius?')


def test_key_in_wrong_section_points_to_its_section(tmp_path):
    path = variant(tmp_path, ("idle_speed", ""))
    path.write_text(path.read_text().replace("[cvt]\n", "[cvt]\nidle_speed = 1600\n"))
    assert str(error_of(path)).endswith(
        "cvt.idle_speed = 1600: unknown key; did you mean [engine] idle_speed?")


def test_unknown_section_suggests_nearest(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text(REFERENCE_TEXT.replace("[tyres]", "[tires]"))
    assert str(error_of(path)).endswith("[tires]: unknown section; did you mean [tyres]?")


def test_key_outside_sections(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text("mas = 3\n" + REFERENCE_TEXT)
    assert str(error_of(path)).endswith(
        "mas = 3: unknown key outside any section; did you mean [chassis] mass?")


def test_unknown_key_without_near_name_lists_allowed(tmp_path):
    path = variant(tmp_path, ("tyre_radius", "tyre_radius = 0.29\nzzzz = 1"))
    message = str(error_of(path))
    assert "tyres.zzzz = 1: unknown key; allowed in [tyres]: tyre_radius" in message


@pytest.mark.parametrize("key", ["tyre_radius", "mass", "idle_clutch_torque", "gearbox_ratio",
                                 "wheel_inertia", "drag_coefficient"])
def test_missing_required_value(tmp_path, key):
    message = str(error_of(variant(tmp_path, (key, ""))))
    assert f"{FIELD_SECTION[key]}.{key}: missing; required" in message


def test_missing_torque_curve(tmp_path):
    message = str(error_of(variant(tmp_path, ("torque_polynomial", ""))))
    assert "engine.torque_polynomial: missing" in message and "torque_table" in message


def test_several_missing_are_listed(tmp_path):
    message = str(error_of(variant(tmp_path, ("mass", ""), ("tyre_radius", ""))))
    assert "chassis.mass: missing" in message and "also missing: tyres.tyre_radius" in message


@pytest.mark.parametrize("key, line, expected", [
    ("tyre_radius", 'tyre_radius = "11.5 kg"', 'tyres.tyre_radius = "11.5 kg": must be a length'),
    ("mass", 'mass = "2 m"', 'chassis.mass = "2 m": must be a mass'),
    ("idle_speed", 'idle_speed = "30 Hz"', 'engine.idle_speed = "30 Hz": must be an engine speed'),
    ("grade", 'grade = "5 %"', 'road.grade = "5 %": must be an angle'),
    ("time_step", 'time_step = "1 m"', 'run.time_step = "1 m": must be a time'),
])
def test_wrong_dimension(tmp_path, key, line, expected):
    assert expected in str(error_of(variant(tmp_path, (key, line))))


@pytest.mark.parametrize("line, expected", [
    ('tyre_radius = "big"', 'tyres.tyre_radius = "big": must be a length'),
    ("tyre_radius = true", "tyres.tyre_radius = true: must be a length"),
    ("tyre_radius = [1, 2]", "tyres.tyre_radius = [1, 2]: must be a length"),
    ("tyre_radius = 1979-05-27", "tyres.tyre_radius = 1979-05-27: must be a length"),
])
def test_not_a_number(tmp_path, line, expected):
    assert expected in str(error_of(variant(tmp_path, ("tyre_radius", line))))


def test_torque_polynomial_must_be_numbers(tmp_path):
    path = variant(tmp_path, ("torque_polynomial", 'torque_polynomial = ["a", 1]'))
    assert 'engine.torque_polynomial = ["a", 1]: must be a list of numbers' in str(error_of(path))


@pytest.mark.parametrize("key, line, expected", [
    ("tyre_radius", "tyre_radius = nan", "tyres.tyre_radius = nan: must be a finite number"),
    ("mass", "mass = inf", "chassis.mass = inf: must be a finite number"),
    ("mass", "mass = -inf", "chassis.mass = -inf: must be a finite number"),
    ("wheelbase", 'wheelbase = "nan m"', 'chassis.wheelbase = "nan m": must be a finite number'),
    ("torque_polynomial", "torque_polynomial = [nan, 1.0]",
     "engine.torque_polynomial = [nan, 1.0]: coefficients must be finite"),
])
def test_nan_and_infinity(tmp_path, key, line, expected):
    assert expected in str(error_of(variant(tmp_path, (key, line))))


@pytest.mark.parametrize("edits, expected", [
    ([("mass", "mass = 0")], "chassis.mass = 0: must be greater than zero"),
    ([("tyre_radius", 'tyre_radius = "-11.5 in"')],
     'tyres.tyre_radius = "-11.5 in": must be greater than zero'),
    ([("wheel_inertia", "wheel_inertia = -1")], "driveline.wheel_inertia = -1: must be "),
    ([("frontal_area", 'frontal_area = "-1 m^2"')], 'aero.frontal_area = "-1 m^2": must be '),
    ([("engagement_speed", 'engagement_speed = "100 rpm"')],
     'cvt.engagement_speed = "100 rpm": must be above idle_speed'),
    ([("shift_speed", "shift_speed = 1700")], "cvt.shift_speed = 1700: must be above engagement_speed"),
    ([("governed_speed", 'governed_speed = "2000 rpm"')],
     'engine.governed_speed = "2000 rpm": must be at least shift_speed'),
    ([("cvt_high_ratio", "cvt_high_ratio = 4.5")], "cvt.cvt_high_ratio = 4.5: must be below cvt_low_ratio"),
    ([("gearbox_efficiency", 'gearbox_efficiency = "105 %"')],
     'driveline.gearbox_efficiency = "105 %": must be in (0, 1]'),
    ([("cvt_efficiency_shifting", "cvt_efficiency_shifting = 0")],
     "cvt.cvt_efficiency_shifting = 0: must be in (0, 1]"),
    ([("cg_to_front_axle", 'cg_to_front_axle = "10 m"')],
     'chassis.cg_to_front_axle = "10 m": must lie inside the wheelbase'),
    ([("cg_to_front_axle", "cg_to_front_axle = -0.1")],
     "chassis.cg_to_front_axle = -0.1: must lie inside the wheelbase"),
    ([("cg_height", 'cg_height = "10 m"')],
     "chassis.wheelbase = \"1.50 m\": must exceed static_friction * cg_height"),
    ([("torque_polynomial", "torque_polynomial = [-1.0, 1.0]")],
     "engine.torque_polynomial = [-1.0, 1.0]: must give positive torque"),
    ([("time_step", 'time_step = "2 s"')], 'run.time_step = "2 s": must be at most 1 s'),
])
def test_parameter_errors_are_placed_in_the_file(tmp_path, edits, expected):
    if "1.50 m" in expected:  # the reference's own spelling of its wheelbase
        raw = tomllib.loads(REFERENCE_TEXT)["chassis"]["wheelbase"]
        expected = expected.replace('"1.50 m"', f'"{raw}"' if isinstance(raw, str) else repr(raw))
    assert expected in str(error_of(variant(tmp_path, *edits)))


def test_cross_field_error_names_the_field_and_the_other(tmp_path):
    path = variant(tmp_path, ("kinetic_friction", "kinetic_friction = 0.95"))
    assert "tyres.kinetic_friction = 0.95: must not exceed static_friction" in str(error_of(path))


def test_torque_table_with_too_few_points(tmp_path):
    path = with_table(tmp_path, "speed = [2000, 3000]\ntorque = [19.0, 18.0]")
    message = str(error_of(path))
    assert "engine.torque_table = {speed = [2000, 3000], torque = [19.0, 18.0]}" in message
    assert "a degree-2 fit needs at least 3 points" in message


def test_torque_table_with_repeated_speeds_counts_distinct_points(tmp_path):
    path = with_table(tmp_path, "speed = [2000, 2000, 3000]\ntorque = [19.0, 19.1, 18.0]")
    assert "needs at least 3 points at distinct speeds (here 2)" in str(error_of(path))


@pytest.mark.parametrize("table, expected", [
    ("speed = [2000, 3000, 4000]\ntorque = [19.0, 18.0]",
     "speed and torque must have the same number of points"),
    ("speed = [2000, 3000, 4000]", "engine.torque_table.torque: missing"),
    ("speed = [2000, '3000 kg', 4000]\ntorque = [1, 2, 3]",
     'engine.torque_table.speed[1] = "3000 kg": must be an engine speed'),
    ("speed = [2000, 3000, 4000]\ntorque = [1, 2, nan]",
     "engine.torque_table.torque[2] = nan: must be a finite number"),
    ("speed = [0, 3000, 4000]\ntorque = [1, 2, 3]",
     "engine.torque_table.speed[0] = 0: must be greater than zero"),
    ("speed = [2000, 3000, 4000]\ntorque = [1, 2, 3]\ndegree = 1.5",
     "engine.torque_table.degree = 1.5: must be a whole number"),
    ("speed = [2000, 3000, 4000]\ntorque = [1, 2, 3]\ndegre = 2",
     "engine.torque_table.degre = 2: unknown key; did you mean degree?"),
    ("speed = [2000, 3000, 4000]\ntorque = [-1, -2, -3]",
     "engine.torque_table = {speed = [2000, 3000, 4000], torque = [-1, -2, -3]}: its fit"),
])
def test_bad_torque_tables(tmp_path, table, expected):
    assert expected in str(error_of(with_table(tmp_path, table)))


def test_torque_table_and_polynomial_together(tmp_path):
    path = with_table(tmp_path, "speed = [2000, 3000, 4000]\ntorque = [19, 18, 17]",
                      keep_polynomial=True)
    assert "not both" in str(error_of(path))


def test_section_must_be_a_table(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text('road = 5\n' + REFERENCE_TEXT.replace("[road]", "[unused_road]"))
    assert "road = 5: must be a section" in str(error_of(path))


# -- the sign conventions of the road inputs, as written and as modelled ---------------

def test_road_sign_conventions_are_written_where_users_read(tmp_path):

    from cvtsim.io import vehiclefile as module

    readme = (ROOT / "docs" / "vehicle-file.md").read_text()
    for text in (readme, REFERENCE_TEXT, module.__doc__):
        flat = " ".join(text.replace("#", " ").split())  # comments across lines
        assert "grade > 0 uphill" in flat or "theta: > 0 uphill" in flat
        assert "pulls the car backwards" in flat
        assert "pushes the hitch down" in flat
        assert "behind the rear axle" in flat


def test_road_sign_conventions_are_the_models(reference):
    # what the words above promise: uphill and a backward pull slow the car;
    # uphill, a backward pull above the ground and a downward push on the
    # hitch put load on the driven rear axle
    from cvtsim.physics.traction import rear_axle_load
    from cvtsim.simulate import simulate

    base = simulate(reference, 8.0).traversal_time
    assert simulate(reference.replace(grade=0.05), 8.0).traversal_time > base
    assert simulate(reference.replace(grade=-0.05), 8.0).traversal_time < base
    assert simulate(reference.replace(hitch_force_longitudinal=100.0), 8.0).traversal_time > base
    car = reference
    w = car.mass * 9.81

    def load(**road):
        return float(rear_axle_load(0.0, w, car.cg_to_front_axle, car.wheelbase, car.cg_height,
                                    **road))

    level = load()
    assert load(grade=0.05) > level
    assert load(hitch_force_longitudinal=100.0, hitch_height=0.4) > level
    assert load(hitch_force_vertical=100.0, hitch_to_rear_axle=0.3) > level
    assert load(hitch_force_vertical=-100.0, hitch_to_rear_axle=0.3) < level
