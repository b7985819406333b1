"""The report with logged runs (issue 12, item 4): a synthetic log made by
cvtsim from a car with known inputs is added to the report as the overlay
(speed, distance, engine speed, the shift curve with the model's phases),
the errors (a table and each channel's residual) and, fitted, the fit's
table; a bad log is one line and writes nothing."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.report import build as report
from cvtsim.report import logs as report_log
from cvtsim.viz import log_plots as plots_log
from tests.support.cli import invoke

SOLVER = "exact"
SETTINGS = RunSettings()
#: The logged car: the reference car at 7.5 (no slip) with a lower shift speed.
TRUE_SHIFT_SPEED = 3500.0


@pytest.fixture(scope="module")
def log_path(reference, tmp_path_factory):
    car = reference.replace(gearbox_ratio=7.5, shift_speed=TRUE_SHIFT_SPEED)
    path = tmp_path_factory.mktemp("logs") / "run2.csv"
    path.write_text(format_log(synthetic_samples(car, duration=6.0, seed=2)))
    return path


@pytest.fixture(scope="module")
def drawn_report(reference, log_path, tmp_path_factory):
    """A report with the log, no fit; and the figures it drew."""
    drawn = {}
    originals = {"plot_comparison": plots_log.plot_comparison,
                 "plot_residuals": plots_log.plot_residuals}

    def keep(name):
        def wrapper(comparison, *args, **kwargs):
            out = originals[name](comparison, *args, **kwargs)
            drawn[(name, *args)] = out
            return out
        return wrapper

    patch = pytest.MonkeyPatch()
    for name in originals:
        patch.setattr(plots_log, name, keep(name))
    patch.setattr(report, "FIGURE_FORMATS", ("png",))
    try:
        result = report.write_report(reference.replace(gearbox_ratio=7.5), SETTINGS,
                                     out_dir=tmp_path_factory.mktemp("r") / "out",
                                     solver=SOLVER, logs=[log_path], name="reference")
    finally:
        patch.undo()
    return result, drawn


@pytest.mark.slow
def test_the_report_has_the_overlay_and_error_figures(drawn_report):
    result, _ = drawn_report
    for name in report_log.LOG_FIGURES:
        assert result.paths[f"{name}.png"].read_bytes().startswith(b"\x89PNG")
    page = result.html.read_text(encoding="utf-8")
    for name in report_log.LOG_FIGURES:
        assert f'<figure id="{name}"><img' in page
    # every file planned was written (PNG only here: the test's FIGURE_FORMATS)
    assert {n for n in report.planned_files(logs=True) if not n.endswith(".svg")} == set(
        result.paths)
    assert "fit.json" not in result.paths  # nothing fitted


@pytest.mark.slow
def test_the_overlay_figures_draw_the_log_and_the_model(drawn_report):
    result, drawn = drawn_report
    overlay = result.logs.comparison.overlays[0]
    speed = drawn[("plot_comparison", "speed")]
    (measured,) = [line for line in speed.lines if line.get_gid() == "measured"]
    np.testing.assert_array_equal(measured.get_ydata(), overlay.measured["speed"][1])
    (model,) = [line for line in speed.lines if line.get_gid() == "simulated"]
    np.testing.assert_array_equal(model.get_ydata(), overlay.simulated["speed"])
    assert [line.get_gid() for line in drawn[("plot_comparison", "distance")].lines
            ] == ["measured", "simulated"]
    # the shift curve: the model in its four CVT phases (the run reaches overdrive? not
    # in 6 s at 7.5: clutching, low and shifting), and the logged points
    shift = drawn[("plot_comparison", "shift")]
    gids = [line.get_gid() for line in shift.lines]
    assert "measured" in gids
    phases = {p.name for p in overlay.phases}
    assert {g.split(":")[1] for g in gids if g.startswith("simulated:")} == phases
    assert {"clutching", "low", "shifting"} <= phases


@pytest.mark.slow
def test_the_error_figure_shows_each_channels_residual(drawn_report):
    result, drawn = drawn_report
    overlay = result.logs.comparison.overlays[0]
    fig = drawn[("plot_residuals",)]
    assert len(fig.axes) == len(overlay.measured)  # speed, distance, wheel and engine speed
    for ax, (channel, (t, values)) in zip(fig.axes, overlay.measured.items()):
        (points,) = [line for line in ax.lines if line.get_gid() == "residual"]
        np.testing.assert_array_equal(points.get_xdata(), t)
        # log less model at the samples: zero where they agree
        np.testing.assert_allclose(points.get_ydata(), values - overlay.at_samples[channel])
        assert plots_log.RESIDUAL_LABELS[channel] == ax.get_ylabel()
    # the speed residual's RMS is the table's RMS speed error
    speed = fig.axes[0].lines[0].get_ydata()
    assert np.sqrt(np.mean(speed ** 2)) == pytest.approx(overlay.rms_speed_error, rel=1e-12)


@pytest.mark.slow
def test_the_page_has_the_error_figures_of_compare_log(drawn_report):
    result, _ = drawn_report
    overlay = result.logs.comparison.overlays[0]
    page = result.html.read_text(encoding="utf-8")
    section = page.split("<h2>Logged runs against the model</h2>")[1].split("<h2>")[0]
    assert overlay.source.endswith("run2.csv")  # the log as the caller named it
    row = section.split(f"<tr><td>{overlay.source}</td>")[1].split("</tr>")[0]
    cells = re.findall(r"<td>([^<]*)</td>", row)
    assert cells[3] == f"{overlay.rms_speed_error:.4g}"
    assert cells[4] == f"{overlay.rms_engine_speed_error:.4g}"
    assert cells[5:7] == [f"{overlay.measured_time_to_distance:.3f}",
                          f"{overlay.simulated_time_to_distance:.3f}"]
    assert cells[7:9] == [f"{overlay.measured_shifting_engine_speed:.0f}", "3600"]
    # The log's car shifts at 3500 rpm, the file's at 3600: the table shows it (within
    # the 40 rpm noise and 60 rpm steps, averaged over the shifting phase's samples).
    assert abs(overlay.measured_shifting_engine_speed - TRUE_SHIFT_SPEED) < 30
    data = json.loads(result.paths["log_comparison.json"].read_text())
    assert data == json.loads(result.logs.comparison.to_json())
    assert "calibrated" not in section


@pytest.mark.slow
def test_a_fitted_report_is_of_the_calibrated_car_and_shows_the_fit(reference, log_path,
                                                                     tmp_path, monkeypatch):
    monkeypatch.setattr(report, "FIGURE_FORMATS", ("png",))
    result = report.write_report(reference.replace(gearbox_ratio=7.5), SETTINGS,
                                 out_dir=tmp_path / "r", solver=SOLVER, logs=[log_path],
                                 fit_free="shift_speed")
    fit = result.logs.fit
    (value,), (error,) = fit.values, fit.standard_errors
    # the known input lies within two standard errors of the fitted one
    assert abs(value - TRUE_SHIFT_SPEED) < 2 * error
    assert result.optimum.vehicle.shift_speed == value  # the rest is of the calibrated car
    page = result.html.read_text(encoding="utf-8")
    assert "<h3>Fitted inputs</h3>" in page
    assert f"is calibrated to <code>{log_path}</code>: shift_speed fitted" in page
    assert (f"<tr><td>shift_speed</td><td>3600</td><td>{value:.6g}</td><td>{error:.3g}</td>"
            "<td>rpm</td></tr>") in page
    assert f"<tr><td>shift_speed_rpm</td><td>{value:.6g}</td>" in page  # the inputs table
    assert json.loads(result.paths["fit.json"].read_text())["fitted"]["shift_speed"] == {
        "value": value, "standard_error": error}
    assert set(report.planned_files(logs=True, fit=True)) == set(result.paths)  # PNG only


def test_a_bad_log_is_refused_before_anything_is_computed(reference, tmp_path, monkeypatch):
    monkeypatch.setattr(report, "optimize", lambda *a, **k: pytest.fail("computed"))
    bad = tmp_path / "bad.csv"
    bad.write_text("speed [mph],RPM\n0,1600\n1,1800\n")
    with pytest.raises(ParameterError, match="bad.csv.*time"):
        report.write_report(reference, SETTINGS, out_dir=tmp_path / "r", logs=[bad])
    with pytest.raises(ParameterError, match="fit_free"):
        report.write_report(reference, SETTINGS, out_dir=tmp_path / "r", fit_free="shift_speed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]


# -- the command ----------------------------------------------------------------

def _one_line(capsys, *args):
    code, out, err = invoke(capsys, *args)
    assert code == 2 and out == ""
    (line,) = err.strip().splitlines()
    assert line.startswith("cvtsim: error: ") and "Traceback" not in err
    return line


@pytest.mark.parametrize("text, extra, words", [
    ("speed [mph],RPM\n0,1600\n1,1800\n", (), "time"),                 # no time column
    ("time [ms],speed [kg]\n0,0\n1,1\n", (), "kg"),                   # a wrong unit
    ("time [ms],speed [mph]\n0,0\n1,1\n", ("--channel", "engine_speed_rpm=RPM9"), "RPM9"),
    ("time [ms],speed [mph]\n0,0\n20,0\n40,0\n", (), "run"),           # no run in it
])
def test_cli_bad_log_is_one_line_and_writes_nothing(capsys, tmp_path, text, extra, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    line = _one_line(capsys, "report", "--log", str(path), *extra, "--out", str(tmp_path / "r"))
    assert "bad.csv" in line and words in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]


def test_cli_missing_log_and_misplaced_options(capsys, tmp_path, log_path):
    out = tmp_path / "r"
    line = _one_line(capsys, "report", "--log", str(tmp_path / "none.csv"), "--out", str(out))
    assert "none.csv" in line
    line = _one_line(capsys, "report", "--fit-free", "shift_speed", "--out", str(out))
    assert "--fit-free = shift_speed" in line and "--log" in line
    line = _one_line(capsys, "report", "--log", str(log_path), "--fit-free", "shift_sped",
                     "--out", str(out))
    assert "--fit-free = shift_sped" in line and "shift_speed" in line  # the nearest name
    line = _one_line(capsys, "report", "--log", str(log_path), "--log", str(log_path),
                     "--out", str(out))
    assert "given twice" in line
    assert not out.exists()


def test_cli_report_with_a_log_refuses_to_replace_its_files(capsys, tmp_path, log_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "log_speed.png").write_text("an older figure")
    line = _one_line(capsys, "report", "--log", str(log_path), "--out", str(out))
    assert "log_speed.png" in line and "--force" in line
    assert (out / "log_speed.png").read_text() == "an older figure"


@pytest.mark.slow
def test_cli_report_maps_the_logs_channels_and_fits(capsys, tmp_path, log_path, monkeypatch):
    monkeypatch.setattr(report, "FIGURE_FORMATS", ("png",))
    renamed = tmp_path / "rc.csv"  # the engine speed in a column that cannot be guessed
    text = log_path.read_text()
    renamed.write_text(text.replace("engine_speed_rpm [rpm]", "RPM3 [rpm]", 1))
    out = tmp_path / "r"
    code, printed, err = invoke(capsys, "report", "--log", str(renamed), "--channel",
                                "engine_speed_rpm=RPM3", "--set", "gearbox_ratio=7.5",
                                "--fit-free", "shift_speed", "--out", str(out))
    assert code == 0, err
    data = json.loads((out / "fit.json").read_text())
    assert set(data["fitted"]) == {"shift_speed"}
    # the engine speed was read (from RPM3) and fitted to
    assert "engine_speed_rpm" in data["channels"]
    assert str(out / "log_shift_curve.png") in printed
