"""Input read right or refused in one line: vehicle files that are not what
they seem, quantity strings, hints for common slips, parse_input, and the
same parser on the command line."""

import json
import math
import os
import warnings

import pytest

from cvtsim.cli.main import main
from cvtsim.errors import ParameterError
from cvtsim.io.tomlfile import MAX_FILE_SIZE
from cvtsim.io.vehiclefile import (
    SCHEMA,
    TABLE,
    field_location,
    field_unit,
    load_vehicle,
    parse_input,
    reference,
)
from cvtsim.params.fields import FIELDS
from cvtsim.units import parse_quantity, split_quantity
from tests.support.vehiclefiles import REFERENCE_TEXT, error_of, variant, with_table

FOOT = 0.3048  # m, exact
MS = 1e-3  # s


def user_error(capsys, *args) -> str:
    code = main(list(args))
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert "Traceback" not in err and "Warning" not in err
    (line,) = err.strip().splitlines()
    assert line.startswith("cvtsim: error: ")
    return line


# -- quantity strings: one number and one unit ---------------------------------------

@pytest.mark.parametrize("text", ["226.8.1 kg", "2 4", "8.03.1", "2 * 3 kg", "3 kg 4 kg",
                                  "1,5 kg", "2 kg / 3", "kg", "(2) kg", "1e3.5 kg"])
def test_not_one_number_and_one_unit_is_refused(text):
    # pint read "226.8.1 kg" as 22.68 kg, "2 4" as 8 and "8.03.1" as 0.803.
    assert split_quantity(text) is None
    with pytest.raises(ParameterError) as caught:
        parse_quantity(text, "mass", "chassis.mass")
    assert str(caught.value).startswith(f"chassis.mass = {text!r}: must be a mass")


@pytest.mark.parametrize("text, kind, expected", [
    ("1ms", "time", MS), ("1e-3s", "time", MS), ("1 ms", "time", MS),
    ("5deg", "angle", 5 * math.pi / 180), ("150ft", "length", 150 * FOOT),
    ("1e2 kg*m^2", "inertia", 100.0), ("85%", "fraction", 0.85), ("+3 N", "force", 3.0),
    (".5 m", "length", 0.5), ("2.5e3 rpm", "engine_speed", 2500.0),
])
def test_a_unit_written_against_its_number_is_read(text, kind, expected):
    assert parse_quantity(text, kind, "x") == pytest.approx(expected, rel=1e-14)


# -- files that are not vehicle files --------------------------------------------------

def test_a_link_to_dev_zero_is_refused_at_once(tmp_path):
    link = tmp_path / "zero.toml"
    link.symlink_to("/dev/zero")
    assert str(error_of(link)).endswith("is not a regular file (a device, a pipe or a "
                                        "socket); a vehicle file is a TOML text file")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
def test_a_named_pipe_is_refused_without_blocking(tmp_path):
    pipe = tmp_path / "car.toml"
    os.mkfifo(pipe)
    assert "is not a regular file" in str(error_of(pipe))


def test_a_directory_is_refused(tmp_path):
    assert str(error_of(tmp_path)).endswith("is a directory, not a vehicle file")


def test_a_file_over_one_mebibyte_is_refused(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text(REFERENCE_TEXT + "#" * MAX_FILE_SIZE)
    assert "more than a vehicle file can be (1,048,576 bytes, 1 MiB)" in str(error_of(path))
    assert MAX_FILE_SIZE == 1 << 20


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "car.toml"
    path.write_bytes(b"\xef\xbb\xbf" + REFERENCE_TEXT.encode())
    assert load_vehicle(path).vehicle == reference().vehicle


@pytest.mark.parametrize("text", [
    "a = " + "[" * 1500 + "]" * 1500,
    "a = " + "{b=" * 400 + "1" + "}" * 400,
])
def test_toml_nested_too_deeply_is_one_line(tmp_path, text):
    path = tmp_path / "car.toml"
    path.write_text(text)
    assert str(error_of(path)).endswith(
        "TOML nested too deeply (arrays or tables hundreds of levels inside one another); "
        "a vehicle file needs at most a list in a table")


@pytest.mark.parametrize("text", [
    "[chassis]\nmass = " + "[" * 400 + "]" * 400,
    "[chassis." + ".".join(["a"] * 400) + "]\n",
    "[engine.torque_table." + ".".join(["a"] * 400) + "]\n",
])
def test_deeply_nested_values_are_shown_shortened(tmp_path, text):
    # These parse, and showing them in the message recursed past Python's limit.
    path = tmp_path / "car.toml"
    path.write_text(text)
    assert len(str(error_of(path))) < 300


# -- hints -------------------------------------------------------------------------------

@pytest.mark.parametrize("line, expected", [
    ("mass = 500 lb", 'put a value with a unit in quotes: mass = "500 lb"'),
    ("mass = 226.8kg   # with driver", 'put a value with a unit in quotes: mass = "226.8kg"'),
])
def test_an_unquoted_value_with_a_unit_gets_a_hint(tmp_path, line, expected):
    assert str(error_of(variant(tmp_path, ("mass", line)))).endswith(expected)


def test_a_plain_syntax_error_gets_no_unit_hint(tmp_path):
    assert "quotes" not in str(error_of(variant(tmp_path, ("mass", "mass = = 3"))))


def test_an_engine_key_below_the_torque_table_is_said_to_have_landed_there(tmp_path):
    path = with_table(tmp_path, "speed = [1800, 2600, 3400]\ntorque = [25, 27, 25]")
    text = path.read_text()
    text = text.replace("governed_speed = ", "# governed_speed = ", 1)
    text = text.replace("torque = [25, 27, 25]", "torque = [25, 27, 25]\ngoverned_speed = 3800")
    path.write_text(text)
    assert str(error_of(path)).endswith(
        "engine.torque_table.governed_speed = 3800: governed_speed belongs in [engine], but it "
        "is written below the [engine.torque_table] header, so it landed in that table; move "
        "it above [engine.torque_table] (a header takes every key below it)")


def test_a_max_time_too_long_for_the_step_blames_max_time(tmp_path):
    path = variant(tmp_path, ("time_step", 'time_step = "1 ms"\nmax_time = "1e9 s"'))
    assert str(error_of(path)).endswith(
        'run.max_time = "1e9 s": must be at most time_step * 1e+08 = 1e+05 s '
        "(a run of at most 1e+08 steps)")


# -- inputs that lift the rear wheels or overflow, in a file ---------------------------------

def test_a_hitch_that_lifts_the_rear_wheels_is_refused_in_the_file(tmp_path):
    path = variant(tmp_path, ("hitch_force_vertical", 'hitch_force_vertical = "-5000 N"'))
    assert 'road.hitch_force_vertical = "-5000 N": lifts the rear (driven) wheels at rest' \
        in str(error_of(path))


def test_a_huge_torque_coefficient_is_refused_without_numpy_warnings(tmp_path):
    path = variant(tmp_path, ("torque_polynomial", "torque_polynomial = [1e300, 8e-3, 7.8]"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        message = str(error_of(path))
    assert "engine.torque_polynomial = [1e+300, 0.008, 7.8]: makes a peak engine torque" \
        in message


# -- the schema, from the field metadata -------------------------------------------------

def test_schema_is_the_field_metadata():
    for section, keys in SCHEMA.items():
        for key, kind in keys.items():
            if kind == TABLE:
                continue
            assert FIELDS[key].section == section and FIELDS[key].kind == kind
            assert field_location(key) == f"{section}.{key}"
            assert field_unit(key) == FIELDS[key].unit
    assert list(SCHEMA) == ["chassis", "aero", "tyres", "engine", "cvt", "driveline", "road",
                            "run"]


# -- parse_input: one value of any input, as the file reads it ---------------------------

@pytest.mark.parametrize("key, value, expected", [
    ("tyre_radius", "11.5 in", 0.2921), ("tyre_radius", 0.3, 0.3),
    ("shift_speed", "3600 rpm", 3600.0), ("shift_speed", 3600, 3600.0),
    ("distance", "150ft", 150 * FOOT), ("time_step", "1ms", MS),
    ("mass", "500 lbf", 500 * 0.45359237), ("cvt_efficiency_fixed", "85 %", 0.85),
    ("torque_polynomial", [1, 2.5], (1.0, 2.5)),
])
def test_parse_input_reads_as_the_file_does(key, value, expected):
    assert parse_input(key, value) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("key, value, expected", [
    ("tyre_radius", "11 kg", "tyre_radius = '11 kg': must be a length"),
    ("mass", "2 4", "mass = '2 4': must be a mass"),
    ("mass", math.nan, "mass = nan: must be a finite number"),
    ("tyre_radios", "11 in", "tyre_radios = 11 in: unknown input; did you mean tyre_radius?"),
    ("torque_polynomial", "1, 2", "torque_polynomial = 1, 2: must be a list of numbers"),
])
def test_parse_input_refuses_naming_the_key(key, value, expected):
    with pytest.raises(ParameterError) as caught:
        parse_input(key, value)
    assert str(caught.value).startswith(expected)
    assert caught.value.field == key


# -- the command line: the same parser, one line --------------------------------------------

@pytest.mark.parametrize("args, expected", [
    (("--ratio", "2 4"), "cvtsim: error: --ratio = 2 4: must be a plain number"),
    (("--ratio", "8.03.1"), "cvtsim: error: --ratio = 8.03.1: must be a plain number"),
    (("--ratio", "1e308"), "cvtsim: error: gearbox_ratio = 1e+308: makes the low phase's "
                           "overall ratio (eq 6) inf"),
])
def test_cli_refuses_what_the_parser_refuses(capsys, args, expected):
    assert user_error(capsys, "run", *args).startswith(expected)


def test_cli_reads_a_unit_against_its_number(capsys):
    code = main(["run", "--solver", "stepping", "--dt", "2ms", "--distance", "1e-3km",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(out)
    assert data["time_step"] == pytest.approx(2 * MS, rel=1e-14)
    assert data["distance"] == pytest.approx(1.0, rel=1e-14)


def test_cli_shows_a_warning_as_one_line_and_goes_on(capsys, tmp_path):
    path = variant(tmp_path, ("tyre_radius", 'tyre_radius = "23 in"'))
    code = main(["run", str(path)])
    out, err = capsys.readouterr()
    assert code == 0
    assert err.splitlines() == [
        f"cvtsim: warning: {path}: tyre_radius = 0.5842 m looks like a diameter: it is above 0.4 m, "
        "more than any Baja or ATV tyre's radius (give the rolling radius, half the diameter)"]
    assert "traversal time" in out
