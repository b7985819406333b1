"""Pulls found as a person reading the log would find them (issue 19, items
1-4): several pulls in a session with idling, a roll and stops between them;
a GPS trusted only with a fix; a wheel sensor mapped with a ratio; the idle
read from the log; bad or ambiguous logs named in one line."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cvtsim.analysis.calibration.inspection import inspect_log
from cvtsim.errors import CvtsimWarning
from tests.support.logs import RACECAPTURE_MAP, error_of, read, session_log, team_car


@pytest.fixture(scope="module")
def car(reference):
    return team_car(reference)


@pytest.fixture(scope="module")
def plain(car):
    return session_log(car, seed=1)


def _check_pulls(log, samples):
    assert len(log.pulls) == len(samples["pulls"])
    for pull, (start, lift) in zip(log.pulls, samples["pulls"]):
        assert abs(pull.start - start) <= 0.1 and abs(pull.end - lift) <= 0.1
        assert pull.complete and pull.ended_by == "engine"
    # the roll at walking pace is no pull
    assert len(log.rolls) == len(samples["rolls"])
    for (a, b, top), (start, end) in zip(log.rolls, samples["rolls"]):
        assert start - 0.1 <= a and b <= end + 0.1 and top < 2.0


def test_every_pull_of_a_session_is_found_within_a_tenth_of_a_second(plain):
    text, samples = plain
    log = read(text)
    _check_pulls(log, samples)
    # the run is the first complete pull, ending where the driver lifts
    assert log.pull == 0
    assert (log.start_time, log.end_time) == (log.pulls[0].start, log.pulls[0].end)
    assert log.notes == ()


@pytest.mark.slow
@pytest.mark.parametrize("gps, extra", [("fix", {}), ("never", {}),
                                        ("later", {"gps_fix_time": 40.0})])
def test_racecapture_sessions_at_1_50_and_200_hz(car, gps, extra):
    text, samples = session_log(car, racecapture=True, gps=gps, seed=2, **extra)
    log = read(text, channels=RACECAPTURE_MAP)
    _check_pulls(log, samples)
    assert log.rates["speed"] == 1 and log.rates["engine_speed_rpm"] == 50
    assert log.rates["acceleration"] == 200
    assert log.quantum["engine_speed_rpm"] == 60.0


def test_a_run_is_picked_by_its_number(plain):
    text, samples = plain
    log = read(text, run=2)
    assert log.pull == 1 and abs(log.start_time - samples["pulls"][1][0]) <= 0.1
    assert log.select(0).start_time == log.pulls[0].start
    message = error_of(text, run=3)
    assert message == "run.csv: run = 3: the log has 2 pulls (cvtsim log LOG lists them)"


def test_the_idle_before_the_pull_is_read(plain, car):
    log = read(plain[0])
    assert abs(log.idle_speed - car.idle_speed) <= 15  # 40 rpm of scatter in 60 rpm steps
    assert all(abs(p.idle_speed - car.idle_speed) <= 15 for p in log.pulls)
    assert abs(log.pulls[0].engine_top - car.shift_speed) <= 100


def test_the_coast_after_the_lift_is_found(plain):
    log = read(plain[0])
    for pull, (start, end) in zip(log.pulls, plain[1]["coasts"]):
        assert pull.coast is not None
        assert start <= pull.coast[0] <= start + 0.6 and end - 0.6 <= pull.coast[1] <= end


# -- the GPS trusted only with a fix --------------------------------------------------

def test_a_gps_that_never_has_a_fix_is_never_used(car):
    text, _ = session_log(car, gps="never", seed=3)
    log = read(text)
    assert "speed" not in log.channel_names
    assert log.notes == ("speed: GPS without a fix (GPSQual 0, GPSSats 0), not used",)
    shown = inspect_log(log).text()
    assert "note: speed: GPS without a fix (GPSQual 0, GPSSats 0), not used" in shown
    # without its status channels: a speed at zero while the wheels turn
    lines = [",".join(c for k, c in enumerate(line.split(",")) if k < 5)
             for line in text.splitlines()]
    log = read("\n".join(lines) + "\n")
    assert "speed" not in log.channel_names
    assert log.notes == ("speed: reads 0 m/s while the wheels turn: a GPS without a fix?, "
                         "not used",)


def test_a_gps_that_gets_a_fix_mid_log_is_used_from_its_fix(car):
    text, samples = session_log(car, gps="later", gps_fix_time=40.0, seed=4)
    log = read(text)
    assert log.time("speed")[0] >= 40.0
    assert log.notes[0].startswith("speed: ") and "GPS without a fix (GPSQual 0" in log.notes[0]
    _check_pulls(log, samples)


def test_a_wheel_sensor_on_a_secondary_is_mapped_with_a_ratio(plain):
    text, _ = plain
    doubled = text.splitlines()
    header = doubled[0].split(",")
    k = header.index("wheel_speed_rpm [rpm]")
    header[k] = "RPM2 [rpm]"
    rows = [",".join(header)]
    for line in doubled[1:]:
        cells = line.split(",")
        cells[k] = f"{2 * float(cells[k]):.6g}"
        rows.append(",".join(cells))
    twice = "\n".join(rows) + "\n"
    log = read(twice, channels={"wheel_speed_rpm": "RPM2"})
    assert any("disagree" in n and "RPM2*0.5" in n for n in inspect_log(log).notes)
    mapped = read(twice, channels={"wheel_speed_rpm": "RPM2*0.5"})
    np.testing.assert_allclose(mapped.values("wheel_speed_rpm"),
                               read(text).values("wheel_speed_rpm"))
    assert mapped.columns["wheel_speed_rpm"] == "RPM2 [rpm]*0.5"
    assert not any("disagree" in n for n in inspect_log(mapped).notes)
    assert read(twice, channels={"wheel_speed_rpm": "RPM2/2"}).columns["wheel_speed_rpm"] \
        == "RPM2 [rpm]*0.5"


# -- bad or ambiguous logs: one line naming the problem ----------------------------------

def test_a_log_with_only_rolls_says_so_in_one_line(car):
    text, _ = session_log(car, [("idle", 3.0), ("roll", 2.0, 1.2), ("idle", 3.0)], seed=5)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = read(text)
    said = [str(w.message) for w in caught if issubclass(w.category, CvtsimWarning)]
    assert len(said) == 1 and "\n" not in said[0]
    assert said[0].startswith("run.csv: no pull in the log, only rolls: no stretch of motion "
                              "reaches 3 m/s within 3 s of moving off (1 roll, at most 1.")
    assert log.pulls == () and log.warnings == tuple(said)


def test_a_log_without_motion_is_refused_in_one_line(car):
    text, _ = session_log(car, [("idle", 5.0)], seed=6)
    assert error_of(text) == ("run.csv: wheel_speed_rpm = 'at most 0 rpm': no run in the log: it "
                              "never leaves zero (give a --window)")


def test_a_pull_cut_by_the_end_of_the_log_is_named(car):
    text, samples = session_log(car, [("idle", 4.0), ("pull", 3.0, None)], seed=7)
    log = read(text)
    assert len(log.pulls) == 1 and not log.pulls[0].complete
    assert log.pulls[0].ended_by == "end of log"
    assert abs(log.start_time - samples["pulls"][0][0]) <= 0.1
    assert ("the run (pull 1) is cut by the end of the log: the driver had not lifted when the "
            "logger stopped") in inspect_log(log).notes
    # a later complete pull is the run
    text, samples = session_log(car, [("idle", 4.0), ("pull", 3.0, 0.0), ("idle", 3.0),
                                      ("pull", 3.0, None)], seed=8)
    log = read(text)
    assert [p.complete for p in log.pulls] == [True, False] and log.pull == 0


def test_the_inspection_exports(plain):
    result = inspect_log(read(plain[0]))
    data = result.json_data()
    assert [p["number"] for p in data["pulls"]] == [1, 2] and data["run"] == 1
    assert {c["channel"] for c in data["channels"]} >= {"speed", "wheel_speed_rpm",
                                                        "engine_speed_rpm", "gps_quality"}
    assert result.to_csv().splitlines()[0] == ("pull,start [s],end [s],duration [s],"
                                                "top_speed [m/s],distance [m],complete,"
                                                "idle_speed [rpm]")


# -- a shift curve that droops, a wheel sensor's spike (a team's RaceCapture log) ---------

def _drooping_pull_text(seed: int = 11, accel_sign: float = 0.0) -> str:
    """50 Hz: at rest to 2 s, a pull to the lift at 8 s, a coast to 12 s.
    The engine rises to 3500 rpm by 2.6 s and then droops 550 rpm by the
    lift (more than the lift's 420 rpm: 30 % of its 1400 rpm rise), as a
    Gaged GX9 with a 28 deg helix does while it upshifts; after the lift it
    falls to idle (0.15 s); the wheel sensor reads 10 % high at one sample
    near the top. Engine speed in 60 rpm steps over 20 rpm of scatter.
    ``accel_sign`` (+1, -1) adds an accelerometer: the wheels' rate (on a
    0.3 m tyre) times the sign, over 0.05 g of scatter."""
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0.0, 12.0, 0.02), 3)
    run = np.clip(t - 2.0, 0.0, None)
    wheel = 450.0 * (1.0 - np.exp(-np.minimum(run, 6.0) / 2.5))
    wheel = np.where(t > 8.0, wheel - 19.0 * (t - 8.0), wheel)
    wheel[np.searchsorted(t, 6.0)] *= 1.1
    engine = np.where(t < 2.0, 2100.0, np.minimum(2100.0 + 1400.0 * run / 0.6, 3500.0))
    engine = np.where(t > 2.6, 3500.0 - 550.0 * (t - 2.6) / 5.4, engine)
    engine = np.where(t > 8.0, 2100.0 + 850.0 * np.exp(-(t - 8.0) / 0.15), engine)
    engine = 60.0 * np.round((engine + rng.normal(0.0, 20.0, len(t))) / 60.0)
    rows = ["time [ms],wheel_speed_rpm [rpm],engine_speed_rpm [rpm]"]
    rows += [f"{1000 * a:.0f},{b:.0f},{c:.0f}" for a, b, c in zip(t, wheel, engine)]
    if accel_sign:
        g = accel_sign * np.gradient(wheel * 2 * np.pi / 60 * 0.3, t) / 9.80665
        g += rng.normal(0.0, 0.05, len(t))
        rows = [rows[0] + ",AccelX [g]"] + [f"{row},{x:.3f}" for row, x in zip(rows[1:], g)]
    return "\n".join(rows) + "\n"


def test_a_drooping_shift_curve_is_no_lift_and_a_spike_no_top():
    log = read(_drooping_pull_text())
    assert len(log.pulls) == 1
    pull = log.pulls[0]
    # the engine's slow fall through the shift ends nothing; the lift does
    assert abs(pull.start - 2.0) <= 0.1 and abs(pull.end - 8.0) <= 0.1
    assert pull.complete and pull.ended_by == "engine"
    # and after it, the coast (the engine at idle, the car rolling to 12 s)
    assert pull.coast is not None and 8.4 <= pull.coast[0] <= 8.7


def test_the_lift_is_a_quick_fall_the_speed_top_a_held_one():
    from cvtsim.io.pulls import median_of_three, running_max, speed_top  # noqa: PLC0415

    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.05, 300))
    x = rng.normal(size=300)
    for window in (0.0, 0.1, 1.0, 30.0):
        brute = [x[(t >= t[i] - window) & (t <= t[i])].max() for i in range(len(t))]
        np.testing.assert_array_equal(running_max(t, x, window), brute)
    np.testing.assert_array_equal(median_of_three(np.array([1.0, 9.0, 2.0, 3.0])),
                                  [1.0, 2.0, 3.0, 3.0])
    # one sample 2 m/s high is no top to fall from; two in a row are
    t = np.arange(0.0, 2.0, 0.02)
    v = np.full_like(t, 10.0)
    v[50] = 12.0
    assert speed_top(t, v) == (None, np.inf)
    v[51] = 12.0
    top, dropped = speed_top(t, v)
    assert top == pytest.approx(t[50]) and dropped == pytest.approx(t[52])


def test_columns_in_rpm_that_no_channel_takes_are_named():
    # A RaceCapture car: the engine on RPM3, the wheels on RPM2, neither a
    # name cvtsim guesses (RPM alone is the engine): one line says which
    # columns to map, and no more, since only the wiring tells them apart.
    text = _drooping_pull_text().replace(
        "time [ms],wheel_speed_rpm [rpm],engine_speed_rpm [rpm]",
        "Interval [ms],RPM2 [rpm],RPM3 [rpm]", 1)
    assert error_of(text) == (
        "run.csv: has no wheel_speed_rpm, speed or distance to find the run's start in; the "
        "columns in rpm 'RPM2' and 'RPM3' are mapped to no channel: name them, --channel "
        "engine_speed_rpm=COLUMN --channel wheel_speed_rpm=COLUMN (which is which, only the "
        "logger's wiring says)")
    log = read(text, channels={"wheel_speed_rpm": "RPM2"})
    assert log.notes == ("the column in rpm 'RPM3' is mapped to no channel (--channel "
                         "engine_speed_rpm=COLUMN, --channel wheel_speed_rpm=COLUMN)",)
    log = read(text, channels={"wheel_speed_rpm": "RPM2", "engine_speed_rpm": "RPM3"})
    assert log.notes == () and abs(log.end_time - 8.0) <= 0.1


def test_an_accelerometer_facing_backwards_is_read_the_right_way_round():
    forwards = read(_drooping_pull_text(accel_sign=1.0))
    backwards = read(_drooping_pull_text(accel_sign=-1.0))
    assert forwards.notes == ()
    (note,) = backwards.notes
    head = "acceleration: AccelX [g] reads against the speed's rate (correlation "
    assert note.startswith(head) and note.endswith(
        " samples): the logger faces backwards; its sign reversed")
    # the speed's change over 0.5 s against the acceleration's integral over
    # it: the same rate but for 0.05 g of scatter, so a correlation near -1
    r = float(note[len(head):].split()[0])
    assert -1.0 <= r <= -0.95
    # reversed, the backward one is the forward one but for their scatter:
    # the same seed draws the same 0.05 g, which the sign turns round, so
    # a - b is twice it: mean 0 (to 3 standard errors of 600 samples) and a
    # scatter of 0.1 g (to 3 of its own, 0.028 m/s^2)
    a, b = forwards.values("acceleration"), backwards.values("acceleration")
    assert len(a) == len(b) == 600
    assert abs(np.mean(a - b)) < 0.12
    assert abs(np.std(a - b) - 0.1 * 9.80665) < 0.085
    launch = forwards.time("acceleration") < 3.0
    assert np.mean(b[launch & (forwards.time("acceleration") > 2.1)]) > 3.0  # m/s^2, forwards
