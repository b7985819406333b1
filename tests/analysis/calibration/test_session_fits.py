"""Compare-log and fit on sessions as a team's logger writes them (issue 19,
items 2, 4 and 6): with no window they take the first pull, the known
inputs lie within two standard errors of the fit (started far from them,
at the paper's speeds), the idle is read from the log, and a fit of the
wrong run says first, in one line, that it is lost."""

from __future__ import annotations

import pytest

from cvtsim.analysis.calibration.bounds import default_bounds, log_bounds
from cvtsim.analysis.calibration.fitting import fit
from cvtsim.analysis.calibration.overlay import compare_log
from cvtsim.cli.log import format_fit
from tests.support.logs import RACECAPTURE_MAP, read, session_log, team_car

FREE = ("engagement_speed", "shift_speed")


@pytest.fixture(scope="module")
def car(reference):
    return team_car(reference)


@pytest.fixture(scope="module")
def file_car(car):
    """The team's vehicle file before calibration: the paper's engine speeds."""
    return car.replace(idle_speed=1600.0, engagement_speed=1800.0, shift_speed=3600.0)


SESSIONS = {"plain, GPS with a fix": {},
            "RaceCapture, GPS never fixed": {"racecapture": True, "gps": "never"},
            "RaceCapture, GPS fixed mid-log": {"racecapture": True, "gps": "later",
                                               "gps_fix_time": 40.0}}


@pytest.fixture(scope="module", params=list(SESSIONS))
def session(request, car):
    kwargs = SESSIONS[request.param]
    text, samples = session_log(car, seed=11, **kwargs)
    return read(text, channels=RACECAPTURE_MAP if kwargs else None), samples


def _within_two_standard_errors(result, car):
    for name, value, error in zip(result.free, result.values, result.standard_errors):
        assert abs(value - getattr(car, name)) <= 2 * error, (name, value, error)


@pytest.mark.slow
def test_compare_log_and_fit_take_the_first_pull(session, car, file_car):
    log, samples = session
    overlay = compare_log(car, log).overlays[0]
    start, lift = samples["pulls"][0]
    assert abs(overlay.start_time - start) <= 0.05
    assert overlay.duration == pytest.approx(log.end_time - overlay.start_time)
    assert abs(log.end_time - lift) <= 0.1
    assert overlay.rms_speed_error < 0.2
    result = fit(file_car, log, FREE)
    _within_two_standard_errors(result, car)
    assert result.idle_source == "log" and abs(result.idle_speed - car.idle_speed) <= 15
    assert result.reduced_chi_square < 3 and result.lost is None and result.warnings == ()


@pytest.mark.slow  # a fit: seconds
def test_the_logs_idle_and_bounds_are_used(car, file_car):
    text, _ = session_log(car, seed=12)
    log = read(text)
    # the file's engagement speed, 1800 rpm, lies below the log's idle: kept, and said
    refused = fit(file_car, log, ("shift_speed",))
    assert refused.idle_source == "file" and refused.idle_speed == 1600.0
    assert any(w.startswith("the logs idle at 19") for w in refused.warnings)
    file_car = file_car.replace(engagement_speed=car.engagement_speed)
    result = fit(file_car, log, ("shift_speed",))
    assert result.idle_source == "log" and abs(result.idle_speed - car.idle_speed) <= 15
    assert "idle speed 19" in format_fit(result) and "read from the log(s)" in format_fit(result)
    with_idle = file_car.replace(idle_speed=result.idle_speed)
    # engagement between the idle and the engine's top; the shift about that top
    lo, hi = log_bounds(with_idle, "engagement_speed", [log], FREE)
    assert lo == pytest.approx(result.idle_speed + 1.0) and hi <= log.run_pull.engine_top
    top = log.run_pull.engine_top
    wide = default_bounds(with_idle, "shift_speed", FREE)
    assert log_bounds(with_idle, "shift_speed", [log], FREE) == (max(wide[0], 0.7 * top),
                                                                 min(wide[1], 1.1 * top))
    # an idle given wins; a free idle is not read
    assert fit(file_car, log, ("shift_speed",), idle_speed=1900.0).idle_speed == 1900.0
    assert fit(file_car, log, ("shift_speed", "idle_speed")).idle_source == "file"


@pytest.mark.slow
def test_a_fit_of_the_wrong_run_says_first_that_it_is_lost(car, file_car):
    text, _ = session_log(car, seed=13)
    log = read(text, window=(2.0, None))  # from 26 s before the pull, as the run
    result = fit(file_car, log, FREE)
    assert result.lost is not None and result.lost.startswith("the fit is lost: ")
    assert "wrong run" in result.lost and "--channel" in result.lost and "--unit" in result.lost
    first = format_fit(result).splitlines()[0]
    assert first == f"warning: {result.lost}"


@pytest.mark.slow
def test_several_pulls_of_one_log_fit_together(car, file_car):
    from cvtsim.io.logs import pull_logs

    text, _ = session_log(car, seed=14)
    logs = pull_logs(read(text))
    assert [log.source for log in logs] == ["run.csv, pull 1", "run.csv, pull 2"]
    result = fit(file_car, logs, FREE)
    _within_two_standard_errors(result, car)
    assert len(result.start_times) == 2
