"""Reading logs: units, channel mapping, the RaceCapture format against its
plain-CSV twin, cleaning, the run's start, and every bad-log error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.errors import LogError
from cvtsim.io.logclean import SENTINELS
from cvtsim.io.logs import read_log
from tests.support.logs import error_of, read

MPH = 0.44704
G0 = 9.80665
ALL = ("speed", "distance", "wheel_speed_rpm", "engine_speed_rpm", "acceleration")


@pytest.fixture(scope="module")
def car(reference):
    return reference.replace(gearbox_ratio=7.5, primary_inertia=0.004)


@pytest.fixture(scope="module")
def samples(car):
    return synthetic_samples(car, duration=4.0, seed=7, channels=ALL)


# -- units and channels ------------------------------------------------------------

def test_units_in_headers_are_converted_to_si():
    log = read("time [ms],speed [mph],distance (ft),engine rpm,accel [g],wheel_speed_rpm [rad/s]\n"
               "0,0,0,1600,0,0\n"
               "1000,10,3,1800,0.5,10\n")
    assert log.channel_names == ALL
    np.testing.assert_allclose(log.time("speed"), [0.0, 1.0])
    np.testing.assert_allclose(log.values("speed"), [0.0, 10 * MPH])
    np.testing.assert_allclose(log.values("distance"), [0.0, 3 * 0.3048])
    np.testing.assert_allclose(log.values("engine_speed_rpm"), [1600, 1800])
    np.testing.assert_allclose(log.values("acceleration"), [0.0, 0.5 * G0])  # g is gravity, not gram
    np.testing.assert_allclose(log.values("wheel_speed_rpm"), [0.0, 10 * 60 / (2 * math.pi)])


def test_units_given_by_the_caller_supply_or_replace_the_headers():
    text = "t,speed,RPM2 [rpm]\n0,0,0\n1,36,100\n"
    log = read(text, units={"speed": "km/h", "time": "s"}, channels={"wheel_speed_rpm": "RPM2"})
    np.testing.assert_allclose(log.values("speed"), [0.0, 10.0])
    np.testing.assert_allclose(log.values("wheel_speed_rpm"), [0.0, 100.0])
    assert log.columns["wheel_speed_rpm"] == "RPM2 [rpm]"
    # a caller's unit wins over the header's
    log = read("time [s],speed [m/s]\n0,0\n1,10\n", units={"speed": "mph"})
    np.testing.assert_allclose(log.values("speed"), [0.0, 10 * MPH])


def test_semicolons_and_latin1_are_read(tmp_path):
    path = tmp_path / "export.csv"
    path.write_bytes("time [s];speed [km/h];angle [\u00b0]\n0;0;1\n1;36;2\n".encode("latin-1"))
    log = read_log(path)
    np.testing.assert_allclose(log.values("speed"), [0.0, 10.0])
    path.write_bytes(b"\x00\x01binary")
    with pytest.raises(LogError, match="is a binary file; export the log as CSV"):
        read_log(path)


def test_a_column_without_unit_is_in_the_channels_own_unit():
    log = read("time,speed,engine_speed_rpm\n0,0,1600\n0.5,2,2000\n")
    np.testing.assert_allclose(log.time("speed"), [0.0, 0.5])
    np.testing.assert_allclose(log.values("speed"), [0.0, 2.0])


# -- RaceCapture against its plain-CSV twin -------------------------------------

RATES = {"speed": 10, "distance": 10, "acceleration": 25}  # Hz; the rest at 50


def test_racecapture_export_reads_back_to_the_same_channels_as_its_plain_twin(samples):
    plain = read(format_log(samples), source="twin.csv")
    rc_text = format_log(samples, format="racecapture", rates=RATES)
    assert rc_text.splitlines()[0].startswith('"Interval"|"ms"|0|0|50,"Speed"|"mph"|')
    plain_mixed = read(format_log(samples, rates=RATES), source="twin.csv")
    rc = read(rc_text, source="export.log", channels={"wheel_speed_rpm": "RPM2"})
    assert rc.format == "racecapture" and plain_mixed.format == "csv"
    assert rc.channel_names == plain_mixed.channel_names == ALL
    for channel in ALL:
        np.testing.assert_array_equal(rc.time(channel), plain_mixed.time(channel))
        np.testing.assert_array_equal(rc.values(channel), plain_mixed.values(channel))
    # The slower channels have their own, sparser samples: 10 Hz is a fifth of
    # 50 Hz rows (give or take the rows lost in the gaps), the 50 Hz ones all.
    rows = len(samples["time"])
    assert len(rc.values("engine_speed_rpm")) == rows
    assert abs(len(rc.values("speed")) - rows / 5) <= 3
    assert abs(len(rc.values("acceleration")) - rows / 2) <= 3
    # and what is there is what the full-rate plain log has at those times
    index = np.searchsorted(plain.time("speed"), rc.time("speed"))
    np.testing.assert_array_equal(plain.values("speed")[index], rc.values("speed"))
    assert rc.start_time == plain.start_time  # found from the same 50 Hz wheel speed


# -- cleaning ------------------------------------------------------------------------

def _rows(n=60, dt=0.02):
    """A plain run at 50 Hz: 0.5 s at rest, then 5 m/s^2."""
    t = np.arange(n) * dt
    v = np.where(t < 0.5, 0.0, 5.0 * (t - 0.5))
    rpm = np.where(t < 0.5, 0.0, np.round(v / 0.3 * 60 / (2 * math.pi)))
    engine = np.round((1600 + 200 * v) / 60) * 60
    return t, v, rpm, engine


def _text(t, v, rpm, engine, override=None):
    lines = ["time [s],speed [m/s],wheel_speed_rpm [rpm],engine_speed_rpm [rpm]"]
    for k in range(len(t)):
        cells = [f"{t[k]:.2f}", f"{v[k]:.4f}", f"{rpm[k]:.0f}", f"{engine[k]:.0f}"]
        if override and k in override:
            for col, value in override[k].items():
                cells[col] = value
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def test_sentinels_overflow_and_non_numbers_are_removed():
    t, v, rpm, engine = _rows()
    bad = {40: {3: str(SENTINELS[0])}, 41: {3: "-2147483648"}, 42: {2: "65535"},
           43: {1: "nan"}, 44: {1: "---"}, 45: {3: "1e12"}}
    log = read(_text(t, v, rpm, engine, bad))
    # "nan" and "---" are no samples (as an empty cell), so not counted as removed
    assert log.removed == {"speed": 0, "wheel_speed_rpm": 1, "engine_speed_rpm": 3}
    assert 40 * 0.02 not in log.time("engine_speed_rpm")
    assert log.values("engine_speed_rpm").max() < 30000
    assert len(log.values("speed")) == len(t) - 2


def test_dropouts_and_gps_without_fix_are_removed_but_rest_is_kept():
    t, v, rpm, engine = _rows()
    # a wheel sensor drop-out for 3 samples in mid-run (the wheels turning
    # above 1 m/s on both sides): removed; zeros at rest: kept
    bad = {k: {2: "0"} for k in (45, 46, 47)}
    log = read(_text(t, v, rpm, engine, bad))
    assert log.removed["wheel_speed_rpm"] == 3
    assert np.count_nonzero(log.values("wheel_speed_rpm") == 0) == 26  # 0 to 0.5 s
    assert log.removed["speed"] == 0
    # a GPS reading zero until it has a fix, at 1.5 m/s (from row 40): a jump
    # of 75 m/s^2 no car makes; every zero before it goes (rest included: the
    # log cannot tell them apart) and the start comes from the wheels
    bad = {k: {1: "0"} for k in range(25, 40)}
    log = read(_text(t, v, rpm, engine, bad))
    assert log.removed["speed"] == 40
    assert log.time("speed")[0] == pytest.approx(0.8)
    assert log.start_time == pytest.approx(0.5)
    # a drop-out of the GPS in mid-run
    bad = {k: {1: "0"} for k in (50, 51)}
    log = read(_text(t, v, rpm, engine, bad))
    assert log.removed["speed"] == 2


def test_quantised_channels_keep_their_step(samples):
    log = read(format_log(samples))
    assert log.quantum["engine_speed_rpm"] == 60.0
    assert log.quantum["wheel_speed_rpm"] == 1.0
    assert log.quantum["speed"] == 0.0  # noised, not quantised


# -- the run's start -----------------------------------------------------------------

@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_run_starts_where_the_wheels_leave_zero(car, seed):
    s = synthetic_samples(car, duration=2.0, seed=seed)
    log = read(format_log(s))
    # The clutch takes up slowly (about 0.1 m/s after 50 ms) and the wheel
    # sensor scatters by 2 rpm (0.06 m/s), so its last zero comes up to a few
    # samples after the true start; it is never before it by more than one
    # sample (20 ms). The fit refines the start.
    assert -0.02 <= log.start_time - s["start_time"] <= 0.1
    assert log.end_time == pytest.approx(s["time"][-1] / 1.0, abs=1e-3)


def test_the_run_ends_where_the_driver_lifts():
    # 0.5 s at rest, 5 m/s^2 to 12.5 m/s at 3 s, braking at 8 m/s^2 to rest,
    # and a second launch at 5.5 s: the run is the first, up to its top speed
    t = np.arange(0, 7.0, 0.02)
    v = np.clip(np.minimum(5.0 * (t - 0.5), 12.5 - 8.0 * (t - 3.0)), 0.0, None)
    v = np.where(t >= 5.5, 5.0 * (t - 5.5), v)
    rpm = np.round(v / 0.3 * 60 / (2 * math.pi))
    engine = np.full_like(t, 3000.0)
    log = read(_text(t, v, rpm, engine))
    assert log.start_time == pytest.approx(0.5) and log.end_time == pytest.approx(3.0)
    # without the GPS speed, from the wheels alike
    text = "\n".join(",".join(row.split(",")[:1] + row.split(",")[2:])
                     for row in _text(t, v, rpm, engine).splitlines()) + "\n"
    log = read(text)
    assert log.channel_names == ("wheel_speed_rpm", "engine_speed_rpm")
    assert log.start_time == pytest.approx(0.5) and log.end_time == pytest.approx(3.0)
    # a window's end wins
    log = read(_text(t, v, rpm, engine), window=(None, 6.5))
    assert log.start_time == pytest.approx(0.5) and log.end_time == 6.5


def test_a_window_sets_the_run():
    t, v, rpm, engine = _rows()
    log = read(_text(t, v, rpm, engine), window=(0.2, 1.0))
    assert (log.start_time, log.end_time) == (0.2, 1.0)
    run_t, run_v = log.run("speed")
    assert run_t[0] == pytest.approx(0.0) and run_t[-1] == pytest.approx(0.8)
    log = read(_text(t, v, rpm, engine), window=(None, 1.0))
    assert log.start_time == pytest.approx(0.5) and log.end_time == 1.0


# -- errors: one line naming the file, the column and the value -----------------------

def test_wrong_unit_is_named():
    message = error_of("time [s],speed [kg]\n0,0\n1,2\n")
    assert message.startswith("run.csv: column 'speed [kg]' unit = 'kg': speed must be a speed")
    message = error_of("time [furlongs],speed\n0,0\n1,2\n")
    assert "column 'time [furlongs]' unit = 'furlongs': time must be a time" in message
    message = error_of("time [s],engine_speed_rpm [Hz]\n0,0\n1,2\n")
    assert "'Hz'" in message and "rps" in message


def test_no_time_column_is_named():
    message = error_of("clock,speed [mph]\n0,0\n1,2\n")
    assert message == ("run.csv: time = None: no time column among 'clock', 'speed'; map one "
                       "with time=COLUMN (--channel time=COLUMN)")


def test_a_channel_that_does_not_exist_is_named():
    message = error_of("time,speed\n0,0\n1,2\n", channels={"wheel_speed_rpm": "RPM2"})
    assert message == ("run.csv: wheel_speed_rpm = 'RPM2': no such column; the columns are "
                       "'time', 'speed'")
    message = error_of("time,speed\n0,0\n1,2\n", channels={"wheel_rpm": "speed"})
    assert message.startswith("run.csv: channel = 'wheel_rpm': unknown channel; the channels are time")
    message = error_of("time,speed\n0,0\n1,2\n", units={"sped": "mph"})
    assert "unit = 'sped': unknown channel" in message


def test_no_run_in_the_log_is_named():
    message = error_of("time,speed [mph],engine rpm\n0,0,1600\n1,0.1,1700\n2,0,1650\n")
    assert message == ("run.csv: speed = 'at most 0.0447 m/s': no run in the log: it never "
                       "leaves zero (give a --window)")
    message = error_of("time,speed\n0,5\n1,6\n2,7\n")
    assert "already moving" in message and "5 m/s at 0 s" in message
    message = error_of("time,engine rpm\n0,1600\n1,1700\n")
    assert "no wheel_speed_rpm, speed or distance to find the run's start in" in message


def test_unreadable_logs_are_named(tmp_path):
    assert error_of("") == "run.csv: is empty; a log is CSV with a header row"
    assert error_of("time,speed\n") == "run.csv: has a header but no rows of samples"
    assert "must increase" in error_of("time,speed\n1,0\n0,1\n2,3\n")
    assert "no channel with a sample" in error_of("time,speed\n0,\n1,\n")
    assert "the end must lie within the log" in error_of("time,speed\n0,0\n1,2\n2,4\n",
                                                          window=(0.0, 5.0))
    with pytest.raises(LogError) as info:
        read_log(tmp_path / "missing.csv")
    assert str(info.value) == f"{tmp_path / 'missing.csv'}: no such file"
