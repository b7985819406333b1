"""The overlay and the fit: synthetic logs made by cvtsim from a car with
known inputs (quantised, noised, sampled at 50 Hz with gaps, started at a
random time) are read back and fitted; the calibrated vehicle file; the
commands; the figures."""

from __future__ import annotations

import dataclasses
import io
import json
import os
import subprocess
import sys
from importlib import resources

import numpy as np
import pytest

from cvtsim.analysis.calibration.bounds import default_bounds
from cvtsim.analysis.calibration.calibrated import write_calibrated_vehicle
from cvtsim.analysis.calibration.channels import FIT_CHANNELS
from cvtsim.analysis.calibration.fitting import CORRELATION_LIMIT, fit
from cvtsim.analysis.calibration.overlay import compare_log
from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.analysis.calibration.trace import simulate_trace
from cvtsim.cli.main import main
from cvtsim.errors import FitError
from cvtsim.io.logs import read_log
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate

#: The car that made the logs: the reference car at 7.5 (it does not slip)
#: with six inputs away from the reference file's values.
TRUE = dict(engagement_speed=1900.0, shift_speed=3500.0, rolling_resistance_coefficient=0.05,
            tyre_radius=0.30, idle_clutch_torque=12.5, primary_inertia=0.004)
#: Where the fits start: about the reference file's values, each more than
#: three standard errors from the truth, so that a fit that did not move
#: would fail.
GUESS = dict(engagement_speed=1750.0, shift_speed=3600.0, rolling_resistance_coefficient=0.04,
             tyre_radius=0.2921, idle_clutch_torque=9.0, primary_inertia=0.002)
#: The test set: combinations of up to four free inputs.
COMBINATIONS = [
    ("engagement_speed", "shift_speed"),
    ("rolling_resistance_coefficient", "tyre_radius"),
    ("engagement_speed", "shift_speed", "rolling_resistance_coefficient", "tyre_radius"),
    ("idle_clutch_torque", "primary_inertia", "rolling_resistance_coefficient", "shift_speed"),
]
LOG_SEED = 2  # fixed seeds: the same noise every run


@pytest.fixture(scope="module")
def true_car(reference):
    car = reference.replace(gearbox_ratio=7.5, **TRUE)
    # the no-slip case: the fit's other tests (slip) live in the report
    assert not simulate(car, settings=RunSettings(distance=1e5, max_time=6.0)).wheel_slip
    return car


@pytest.fixture(scope="module")
def samples(true_car):
    return synthetic_samples(true_car, duration=6.0, seed=LOG_SEED)


@pytest.fixture(scope="module")
def log(samples):
    return read_log(io.StringIO(format_log(samples)), source="run2.csv")


@pytest.fixture(scope="module")
def second_log(true_car):
    s = synthetic_samples(true_car, duration=6.0, seed=5)
    text = format_log(s, format="racecapture", rates={"speed": 10})
    return read_log(io.StringIO(text), source="run5.log", channels={"wheel_speed_rpm": "RPM2"})


@pytest.fixture(scope="module")
def fits(true_car, log):
    return {free: fit(true_car.replace(**{n: GUESS[n] for n in free}), [log], free)
            for free in COMBINATIONS}


# -- the simulated run as functions of time ------------------------------------------

@pytest.mark.slow
def test_the_interpolated_exact_run_matches_fine_time_stepping(true_car):
    trace = simulate_trace(true_car, 6.0)
    fine = simulate(true_car, settings=RunSettings(distance=1e5, max_time=6.0, time_step=1e-4),
                    solver="stepping").series
    keep = fine["time"] <= 6.0
    values = trace.evaluate(fine["time"][keep])
    # The stepping solver's own error at 0.1 ms is of the order of 1e-4 m/s
    # and 1e-4 m (README: first order, 1.4e-4 s in traversal time at 1 ms); a
    # linear interpolation of the exact series would be off by 1e-2.
    assert np.max(np.abs(values["speed"] - fine["speed"][keep])) < 5e-4
    assert np.max(np.abs(values["distance"] - fine["distance"][keep])) < 5e-4
    assert np.max(np.abs(values["engine_speed"] - fine["engine_speed"][keep])) < 1.0  # rpm
    # at rest before the start, holding the top speed after the series
    before = trace.evaluate(np.array([-1.0]))
    assert before["speed"][0] == 0 and before["engine_speed"][0] == true_car.idle_speed


# -- the fit: known inputs within two standard errors --------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("free", COMBINATIONS, ids=lambda f: "+".join(f))
def test_known_inputs_lie_within_two_standard_errors(fits, free, samples):
    result = fits[free]
    assert result.success and result.warnings == ()
    for name, value, se in zip(result.free, result.values, result.standard_errors):
        true = TRUE[name]
        assert abs(value - true) <= 2 * se, (name, value, se)
        # the errors are small enough to mean something (under 10 % of the
        # value), and the fit moved: it started more than 3 errors away
        assert se < 0.1 * abs(true), (name, se)
        assert abs(GUESS[name] - true) > 3 * se, (name, se)
    # the run's start, fitted: within 10 ms of the true one (the log's found
    # start is up to 100 ms late; 10 ms is 0.07 m/s at launch)
    assert abs(result.start_times[0] - samples["start_time"]) < 0.01
    # the noise is that of the synthetic log: chi-square about 1
    assert 0.5 < result.reduced_chi_square < 2.0


@pytest.mark.slow
def test_several_logs_fit_together(true_car, log, second_log):
    free = COMBINATIONS[2]
    start = true_car.replace(**{n: GUESS[n] for n in free})
    both = fit(start, [log, second_log], free)
    alone = fit(start, [second_log], free)
    assert both.sources == ("run2.csv", "run5.log") and len(both.start_times) == 2
    assert both.samples == sum(c["samples"] for c in both.channels.values())
    assert both.samples > alone.samples
    for name, value, se, se_alone in zip(free, both.values, both.standard_errors,
                                         alone.standard_errors):
        assert abs(value - TRUE[name]) <= 2 * se, (name, value, se)
        assert se < se_alone, name  # two logs know more than one


@pytest.mark.slow
@pytest.mark.parametrize("channels, free", [
    (("acceleration", "distance"), ("rolling_resistance_coefficient", "idle_clutch_torque")),
    (("engine_speed_rpm",), ("engagement_speed", "shift_speed")),
])
def test_other_channels_fit_too(true_car, channels, free):
    # an accelerometer (in g) and a distance (in ft) and no speed at all; or
    # a tachometer alone, for the engine speeds it sees directly
    s = synthetic_samples(true_car, duration=6.0, seed=4, channels=channels)
    # a tachometer cannot show where the car starts: a window 0.2 s early
    window = (s["start_time"] - 0.2, None) if channels == ("engine_speed_rpm",) else None
    log = read_log(io.StringIO(format_log(s)), source="other.csv", window=window)
    assert log.channel_names == tuple(c for c in FIT_CHANNELS if c in channels)
    result = fit(true_car.replace(**{n: GUESS[n] for n in free}), [log], free)
    assert result.warnings == ()
    for name, value, se in zip(result.free, result.values, result.standard_errors):
        assert abs(value - TRUE[name]) <= 2 * se, (name, value, se)
        assert abs(GUESS[name] - TRUE[name]) > 3 * se, (name, se)
    assert 0.5 < result.reduced_chi_square < 2.0
    if channels == ("acceleration", "distance"):
        # but these channels cannot tell the shift speed from the rolling
        # resistance (both set the acceleration in the long shifting phase)
        both = fit(true_car, [log], ["shift_speed", "rolling_resistance_coefficient"])
        assert any("shift_speed and rolling_resistance_coefficient cannot be told apart" in w
                   for w in both.warnings)


@pytest.mark.slow
def test_inputs_that_cannot_be_told_apart_are_named(true_car, log):
    # The primary and transmission inertias enter the model only as their sum
    # (eqs 13-15): no log can separate them.
    result = fit(true_car.replace(primary_inertia=0.003), [log],
                 ["primary_inertia", "transmission_inertia"])
    assert any("primary_inertia and transmission_inertia" in w for w in result.warnings)
    # From the engine speed alone, the rolling resistance and the tyre radius
    # act only through the short low-ratio phase, together.
    result = fit(true_car, [log], ["rolling_resistance_coefficient", "tyre_radius"],
                 channels=["engine_speed_rpm"])
    assert abs(result.correlation[0, 1]) > CORRELATION_LIMIT
    assert any("cannot be told apart" in w for w in result.warnings)


@pytest.mark.slow
def test_a_slide_in_the_clutching_phase_is_named(true_car):
    # At ratio 11 the tyres slide from launch; the slide locks the clutch, so
    # the engagement speed barely matters: the fit must say so.
    sliding = true_car.replace(gearbox_ratio=11.0)
    run = simulate(sliding, settings=RunSettings(distance=1e5, max_time=3.0))
    assert run.wheel_slip and run.slips[0].start_time < run.phases[0].end_time
    log = read_log(io.StringIO(format_log(synthetic_samples(sliding, duration=3.0, seed=3))),
                   source="slide.csv")
    result = fit(sliding.replace(engagement_speed=GUESS["engagement_speed"]), [log],
                 ["engagement_speed"], multistart=False)
    assert any("slide" in w and "engagement_speed" in w for w in result.warnings)
    assert not any("slide" in w for w in fit(sliding, [log], ["shift_speed"],
                                             multistart=False).warnings)


def test_fit_errors_are_one_line(true_car, log):
    with pytest.raises(FitError) as info:
        fit(true_car, [log], ["shift_sped"])
    assert str(info.value) == "free = shift_sped: unknown vehicle input; did you mean shift_speed?"
    with pytest.raises(FitError, match="must be finite with lower < upper"):
        fit(true_car, [log], ["shift_speed"], bounds={"shift_speed": (3600, 3500)})
    with pytest.raises(FitError, match="not free"):
        fit(true_car, [log], ["shift_speed"], bounds={"mass": (100, 300)})
    with pytest.raises(FitError, match="unknown channel"):
        fit(true_car, [log], ["shift_speed"], channels=["rpm"])
    # a bound the vehicle refuses is named with the value it refuses
    with pytest.raises(FitError) as info:
        fit(true_car, [log], ["shift_speed"], bounds={"shift_speed": (3000, 5000)})
    assert str(info.value) == ("bounds.shift_speed = 3000:5000: the vehicle refuses shift_speed "
                               "= 5000 (governed_speed = 3800: must be at least shift_speed = 5000 rpm)")


def test_default_bounds_keep_the_vehicle_valid(true_car):
    free = ("idle_speed", "engagement_speed", "shift_speed", "governed_speed")
    bounds = {n: default_bounds(true_car, n, free) for n in free}
    # each engine speed stays on its side of the half-way points to its neighbours
    assert bounds["engagement_speed"][1] < bounds["shift_speed"][0]
    assert bounds["idle_speed"][1] < bounds["engagement_speed"][0]
    assert bounds["shift_speed"][1] < bounds["governed_speed"][0]
    lo, hi = default_bounds(true_car, "shift_speed")
    assert hi == true_car.governed_speed and lo > true_car.engagement_speed
    assert default_bounds(true_car, "gearbox_efficiency")[1] <= 1.0
    for name in ("primary_inertia", "rolling_resistance_coefficient"):
        lo, hi = default_bounds(true_car, name)
        assert lo == 0.0 and hi > getattr(true_car, name)
        true_car.replace(**{name: lo}), true_car.replace(**{name: hi})  # both valid


# -- the overlay ----------------------------------------------------------------------

def test_overlay_of_the_true_car_matches_its_log(true_car, log, samples):
    result = compare_log(true_car, [log], name="true car")
    o = result.overlays[0]
    assert o.speed_source == "speed" and o.distance_source == "integrated speed"
    # The log's speed is the model's plus N(0, 0.1 m/s): over about 280
    # samples the RMS lies within 0.1 +- 0.02 (its spread is 0.1/sqrt(2n) = 0.004).
    assert 0.08 < o.rms_speed_error < 0.12
    assert 36 < o.rms_engine_speed_error < 60  # 40 rpm of noise, 60 rpm steps: sqrt(40^2 + 60^2/12) = 43
    # the mean engine speed in the shifting phase: 60 rpm steps over 40 rpm
    # of scatter (which dithers them) over ~250 samples: 3 rpm of error
    assert abs(o.measured_shifting_engine_speed - TRUE["shift_speed"]) <= 10
    assert o.simulated_shifting_engine_speed == TRUE["shift_speed"]
    # time to 150 ft: the integrated GPS speed's error is about 0.1 m/s /
    # sqrt(n) over ~5 s, a few ms
    assert o.simulated_time_to_distance == pytest.approx(
        simulate(true_car).traversal_time, abs=1e-6)
    assert abs(o.measured_time_to_distance - o.simulated_time_to_distance) < 0.02
    assert abs(o.start_time - samples["start_time"]) < 0.01
    wrong = compare_log(true_car.replace(**GUESS), [log])
    assert wrong.rms_speed_error > 2 * result.rms_speed_error


def test_overlay_exports(true_car, log):
    result = compare_log(true_car, [log], name="true car")
    data = json.loads(result.to_json())
    assert data["vehicle"] == "true car" and data["logs"][0]["source"] == "run2.csv"
    assert data["rms_speed_error"] == pytest.approx(result.rms_speed_error)
    rows = result.to_csv().splitlines()
    assert rows[0] == "log,channel,time [s],measured,simulated,unit,phase"
    o = result.overlays[0]
    assert len(rows) - 1 == sum(len(t) for t, _ in o.measured.values())
    assert any(r.split(",")[-1] == "shifting" for r in rows[1:])


# -- results and the calibrated vehicle file -------------------------------------------

@pytest.mark.slow
def test_fit_exports(fits):
    result = fits[COMBINATIONS[0]]
    data = json.loads(result.to_json())
    assert set(data["fitted"]) == set(COMBINATIONS[0])
    for name, entry in data["fitted"].items():
        assert set(entry) == {"value", "standard_error"}
        assert entry["value"] == pytest.approx(result.values[result.free.index(name)])
    assert data["rms_speed_error"] == pytest.approx(result.rms_speed_error)
    assert data["samples"] == result.samples
    assert np.array(data["correlation"]).shape == (2, 2)
    assert result.to_csv().splitlines()[1].startswith("engagement_speed,rpm,1750,")


@pytest.mark.slow
def test_calibrated_vehicle_file(fits, tmp_path):
    result = fits[COMBINATIONS[2]]
    out = tmp_path / "calibrated.toml"
    write_calibrated_vehicle(result, out)
    text = out.read_text()
    assert text.splitlines()[0].startswith("# Calibrated with cvtsim fit:")
    assert "run2.csv" in text.splitlines()[0]
    reference_text = resources.files("cvtsim").joinpath("data", "reference.toml").read_text()
    assert reference_text.splitlines()[0] in text  # the file's own comments are kept
    loaded = load_vehicle(out)
    assert loaded.name == "Verulkar et al. 2018 SAE Baja car (reference), calibrated"
    for name, value in zip(result.free, result.values):
        assert getattr(loaded.vehicle, name) == pytest.approx(value, rel=1e-8)
    assert 'was "3600 rpm"' in text
    # never over an existing file without force; the file is left as it was
    out.write_text("# mine\n")
    with pytest.raises(FitError, match="file exists"):
        write_calibrated_vehicle(result, out)
    assert out.read_text() == "# mine\n"
    write_calibrated_vehicle(result, out, force=True)
    assert load_vehicle(out).vehicle.shift_speed == pytest.approx(result.values[1])


@pytest.mark.slow
def test_a_fitted_input_missing_from_the_file_is_added_to_its_section(fits, tmp_path):
    source = tmp_path / "car.toml"
    text = resources.files("cvtsim").joinpath("data", "reference.toml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.strip().startswith("cvt_efficiency_fixed")]
    source.write_text("\n".join(lines) + "\n")
    result = dataclasses.replace(fits[COMBINATIONS[0]], free=("cvt_efficiency_fixed",),
                                 values=(0.8,), standard_errors=(0.01,))
    write_calibrated_vehicle(result, tmp_path / "out.toml", source)
    assert load_vehicle(tmp_path / "out.toml").vehicle.cvt_efficiency_fixed == 0.8


@pytest.mark.slow
def test_a_failed_write_leaves_nothing(fits, tmp_path, monkeypatch):
    out = tmp_path / "calibrated.toml"

    def fail(*args):
        raise OSError("disk full")

    # The file is put in place by a hard link (never over an existing file) or,
    # where the file system has none, by a rename: either failing leaves nothing.
    monkeypatch.setattr(os, "replace", fail)
    monkeypatch.setattr(os, "link", fail)
    with pytest.raises(OSError):
        write_calibrated_vehicle(fits[COMBINATIONS[0]], out)
    assert list(tmp_path.iterdir()) == []


# -- the commands ------------------------------------------------------------------------

def invoke(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def user_error(capsys, *args) -> str:
    code, out, err = invoke(capsys, *args)
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cvtsim: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory, samples, true_car):
    folder = tmp_path_factory.mktemp("logs")
    (folder / "run2.csv").write_text(format_log(samples))
    car = folder / "car.toml"
    text = resources.files("cvtsim").joinpath("data", "reference.toml").read_text()
    text = text.replace("gearbox_ratio = 8.03", "gearbox_ratio = 7.5")
    for name in ("rolling_resistance_coefficient", "tyre_radius", "idle_clutch_torque",
                 "primary_inertia", "engagement_speed"):
        text = "\n".join(f"{name} = {TRUE[name]}" if ln.startswith(f"{name} =") else ln
                         for ln in text.splitlines()) + "\n"
    car.write_text(text)
    assert load_vehicle(car).vehicle == true_car.replace(shift_speed=3600.0)
    return folder


def test_compare_log_command(capsys, files):
    code, out, err = invoke(capsys, "compare-log", files / "car.toml", files / "run2.csv")
    assert code == 0, err
    assert "RMS speed error" in out and "engine speed, shifting [rpm]" in out
    code, out, _ = invoke(capsys, "compare-log", files / "car.toml", files / "run2.csv", "--json")
    data = json.loads(out)
    assert data["logs"][0]["simulated_shifting_engine_speed_rpm"] == 3600.0
    assert abs(data["logs"][0]["measured_shifting_engine_speed_rpm"] - 3500.0) <= 10


def test_fit_command(capsys, files):
    out_file = files / "fitted.toml"
    code, out, err = invoke(capsys, "fit", files / "car.toml", files / "run2.csv",
                            "--free", "shift_speed", "--out", out_file, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert set(data) >= {"fitted", "rms_speed_error", "samples"}
    shift = data["fitted"]["shift_speed"]
    assert abs(shift["value"] - 3500.0) <= 2 * shift["standard_error"]  # in rpm, as the file
    assert load_vehicle(out_file).vehicle.shift_speed == pytest.approx(shift["value"])
    before = out_file.read_text()
    message = user_error(capsys, "fit", files / "car.toml", files / "run2.csv",
                         "--free", "shift_speed", "--out", out_file)
    assert message == f"cvtsim: error: --out = {out_file}: file exists; use --force to overwrite it"
    assert out_file.read_text() == before
    code, out, _ = invoke(capsys, "fit", files / "car.toml", files / "run2.csv",
                          "--free", "shift_speed", "--out", out_file, "--force")
    assert code == 0 and "shift_speed" in out and "calibrated vehicle written to" in out


def test_fit_command_bounds_with_units(capsys, files):
    code, out, err = invoke(capsys, "fit", files / "car.toml", files / "run2.csv", "--free",
                            "shift_speed", "--bound", "shift_speed=3.4e3 rpm:3700", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["bounds"]["shift_speed"] == [3400.0, 3700.0]
    assert 3400 < data["fitted"]["shift_speed"]["value"] < 3700
    assert "must be an engine speed" in user_error(
        capsys, "fit", files / "car.toml", files / "run2.csv", "--free", "shift_speed",
        "--bound", "shift_speed=3400 m:3700")


def test_log_command_errors(capsys, files, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("clock,speed\n0,0\n1,2\n")
    car, log = files / "car.toml", files / "run2.csv"
    assert user_error(capsys, "compare-log", car, bad).startswith(
        f"cvtsim: error: {bad}: time = None: no time column among 'clock', 'speed'")
    assert "did you mean shift_speed?" in user_error(capsys, "fit", car, log, "--free", "shiftspeed")
    assert user_error(capsys, "fit", car, log, "--free", "shift_speed", "--channel", "rpm") == \
        "cvtsim: error: --channel = rpm: must be NAME=COLUMN"
    assert "unknown channel 'engine'" in user_error(capsys, "compare-log", car, log,
                                                    "--channel", "engine=RPM")
    assert "--window = 5" in user_error(capsys, "compare-log", car, log, "--window", "5")
    assert "no such column" in user_error(capsys, "compare-log", car, log,
                                          "--channel", "wheel_speed_rpm=RPM2")
    assert "is not among --free" in user_error(capsys, "fit", car, log, "--free", "shift_speed",
                                               "--bound", "tyre_radius=0.2:0.3")
    assert "must end in .png" in user_error(capsys, "compare-log", car, log, "--plot", tmp_path / "x.txt")


# -- figures ------------------------------------------------------------------------------

@pytest.mark.slow
def test_figures_draw_the_overlay_and_the_shift_curve(fits, tmp_path):
    from cvtsim.viz import log_plots as plots_log

    result = fits[COMBINATIONS[0]]
    fig = result.plot()
    assert len(fig.axes) == 5  # speed, distance, engine speed, shift curve, wheel speed
    shift = fig.axes[3]
    gids = {line.get_gid() for line in shift.get_lines()}
    assert {"measured", "simulated:clutching", "simulated:low", "simulated:shifting"} <= gids
    speed = plots_log.plot_comparison(result.comparison, "speed")
    assert [line.get_gid() for line in speed.get_lines()] == ["measured", "simulated"]
    plots_log.save_figure(fig, tmp_path / "fit.png")
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="kind"):
        plots_log.plot_comparison(result.comparison, "velocity")


def test_the_log_modules_do_not_import_matplotlib():
    code = ("import sys, cvtsim.io.logs, cvtsim.analysis.calibration.calibrated, cvtsim.cli.log, "
            "cvtsim.analysis.calibration.synthetic; "
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'")
    subprocess.run([sys.executable, "-c", code], check=True,
                   env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
