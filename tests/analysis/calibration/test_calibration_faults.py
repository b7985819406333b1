"""Faults in comparing and fitting logs (issue 18, items 13, 14 and 16 and
the smaller ones): the model's run sized to the log, a run taken to the end
of a log whose channels all stop, non-numeric free inputs, the sample count
of the RMS speed error, overlapping singular-Jacobian warnings, the
overlay's wheel-speed panel."""

from __future__ import annotations

import io

import numpy as np
import pytest

from cvtsim.analysis.calibration.bounds import check_free
from cvtsim.analysis.calibration.fitting import fit
from cvtsim.analysis.calibration.overlay import compare_log
from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.analysis.calibration.trace import simulate_trace
from cvtsim.cli.log import format_fit
from cvtsim.errors import FitError
from cvtsim.io.logs import read_log
from tests.support.cli import user_error


@pytest.fixture(scope="module")
def car(reference):
    return reference.replace(gearbox_ratio=7.5, primary_inertia=0.004)


@pytest.fixture(scope="module")
def samples(car):
    return synthetic_samples(car, duration=4.0, seed=3)


def read(text, **kwargs):
    return read_log(io.StringIO(text), source="run.csv", **kwargs)


# -- item 13: the model's run is sized to the pull, not to the log ---------------------

def test_a_run_as_long_as_a_days_log_is_simulated_to_its_top_speed_only(car):
    trace = simulate_trace(car, 165598.0)  # refused before: max_time past time_step * 1e8
    assert trace.t[-1] <= 600.0
    far = trace.evaluate(np.array([1e5]))
    assert far["speed"][0] == pytest.approx(trace.v[-1])


def test_a_log_in_minutes_is_compared(car, samples):
    log = read(format_log(samples), units={"time": "min"})  # ms read as minutes: 60,000 times
    assert log.duration > 1e5
    overlay = compare_log(car, log).overlays[0]
    assert overlay.duration == pytest.approx(log.end_time - overlay.start_time)


# -- item 14: every channel stops at once, the engine idles ------------------------------

def test_the_run_ends_where_every_channel_drops_to_zero(car, samples):
    t_drop = samples["time"][-1]
    after = t_drop + 0.02 * np.arange(1, 3001)  # 60 s of idling after the drop
    idle = {"time": np.r_[samples["time"], after], "start_time": samples["start_time"],
            "speed": np.r_[samples["speed"], np.zeros_like(after)],
            "wheel_speed_rpm": np.r_[samples["wheel_speed_rpm"], np.zeros_like(after)],
            "engine_speed_rpm": np.r_[samples["engine_speed_rpm"],
                                      np.full_like(after, car.idle_speed)]}
    log = read(format_log(idle))
    assert log.end_time == pytest.approx(t_drop, abs=1e-3)  # the log's clock in ms
    overlay = compare_log(car, log).overlays[0]
    assert overlay.duration < 4.1
    assert overlay.rms_engine_speed_error < 200  # idle samples would give over 1000 rpm


# -- item 16: a non-numeric input is not fitted ------------------------------------------

@pytest.mark.parametrize("name, choices", [("traction_check", "'force' or 'paper'"),
                                           ("inertia_model", "'paper' or 'per_shaft'")])
def test_a_choice_is_refused_as_a_free_input(name, choices):
    with pytest.raises(FitError) as info:
        check_free(["shift_speed", name])
    assert str(info.value) == (f"free = {name}: is a choice ({choices}), not a number: "
                               "a fit takes inputs that are single numbers")


@pytest.fixture(scope="module")
def log_file(tmp_path_factory, samples):
    path = tmp_path_factory.mktemp("faults") / "run.csv"
    path.write_text(format_log(samples))
    return path


def test_the_commands_refuse_a_choice_in_one_line(capsys, log_file, tmp_path):
    line = user_error(capsys, "fit", "reference", str(log_file), "--free", "traction_check")
    assert line == ("cvtsim: error: --free = traction_check: traction_check: is a choice "
                    "('force' or 'paper'), not a number: a fit takes inputs that are single "
                    "numbers")
    line = user_error(capsys, "report", "--log", str(log_file), "--fit-free", "inertia_model",
                      "--out", str(tmp_path / "r"))
    assert line.startswith("cvtsim: error: --fit-free = inertia_model: is a choice")


# -- the smaller ones -------------------------------------------------------------------

@pytest.fixture(scope="module")
def shift_fit(car, samples):
    return fit(car.replace(shift_speed=3500.0), read(format_log(samples)), ["shift_speed"])


def test_the_rms_speed_error_counts_the_speed_samples(shift_fit):
    speed = shift_fit.comparison.overlays[0].measured["speed"][0]
    assert shift_fit.comparison.speed_samples == len(speed) < shift_fit.samples
    text = format_fit(shift_fit)
    assert (f"over {len(speed)} speed samples (reduced chi-square "
            f"{shift_fit.reduced_chi_square:.3g} over {shift_fit.samples} samples of all "
            "channels)") in text


def test_one_singular_jacobian_warning(car, samples):
    # neither acts on a run without a hitch force: two null directions
    result = fit(car, read(format_log(samples)), ["hitch_height", "hitch_to_rear_axle"],
                 multistart=False)
    singular = [w for w in result.warnings if w.startswith("singular Jacobian")]
    assert singular == ["singular Jacobian: the logs do not determine hitch_height and "
                        "hitch_to_rear_axle (their standard errors are not meaningful)"]


def test_the_overlay_has_a_wheel_speed_panel(shift_fit):
    from cvtsim.viz import log_plots

    fig = shift_fit.comparison.plot()
    titles = [ax.get_title() for ax in fig.axes]
    assert "Wheel speed: log against model" in titles
    ax = log_plots.plot_comparison(shift_fit.comparison, "wheel_speed")
    measured, simulated = ax.get_lines()
    assert (measured.get_gid(), simulated.get_gid()) == ("measured", "simulated")
    t, rpm = shift_fit.comparison.overlays[0].measured["wheel_speed_rpm"]
    np.testing.assert_array_equal(measured.get_ydata(), rpm)
    # the model's wheel speed, in rpm, ends near the log's
    assert simulated.get_ydata()[-1] == pytest.approx(rpm[-1], rel=0.05)
