"""The report's sweep of traversal time against ratio (issue 10, item 20):
dense about the slip onset and the least-time ratio, the onset drawn where
the traction search puts it, the range the user's; and the figures that mark
each run's crossing of the distance and its phases in its own colour."""

from __future__ import annotations

import csv
import functools
import io

import numpy as np
import pytest

from cvtsim.analysis.optimum import optimize
from cvtsim.analysis.ratios import SWEEP_POINTS, parse_sweep_ratios, sweep_ratios
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.report import build as report
from cvtsim.viz import plots

SOLVER = "exact"  # the sweep's structure is the same for both; exact is quick
SETTINGS = RunSettings()


def reference_car():
    from cvtsim.io.vehiclefile import reference_vehicle

    return reference_vehicle()


@functools.cache
def optimum():
    return optimize(reference_car(), SETTINGS, SOLVER)


def span_of(patch):
    if hasattr(patch, "get_width"):
        return patch.get_x(), patch.get_x() + patch.get_width()
    xs = np.asarray(patch.get_xy())[:, 0]
    return xs.min(), xs.max()


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """A report of the reference car, and the Axes of every figure it drew."""
    drawn = {}
    original = {name: getattr(plots, name) for name in ("plot_sweep", "plot_figures")}

    def keep(name):
        def wrapper(*args, **kwargs):
            out = original[name](*args, **kwargs)
            drawn[name] = out
            return out
        return wrapper

    patch = pytest.MonkeyPatch()
    for name in original:
        patch.setattr(plots, name, keep(name))
    patch.setattr(report, "FIGURE_FORMATS", ("png",))
    try:
        result = report.write_report(reference_car(), SETTINGS, out_dir=tmp_path_factory.mktemp(
            "r") / "out", solver=SOLVER)
    finally:
        patch.undo()
    return result, drawn


@pytest.mark.slow
def test_the_sweep_has_ratios_within_1e_3_either_side_of_the_onset(written):
    result, _ = written
    onset = result.optimum.traction_limited_ratio
    ratios = np.asarray(result.sweep.gearbox_ratio)
    below = ratios[(ratios < onset) & (ratios > onset - 1e-3)]
    above = ratios[(ratios > onset) & (ratios < onset + 1e-3)]
    assert below.size and above.size
    # the traction-limited ratio itself grips, the search's first slipping ratio slips
    slip = dict(zip(ratios.tolist(), result.sweep.wheel_slip.tolist()))
    assert not slip[onset]
    assert slip[result.optimum.traction.slipping_ratio]
    # Finer than the old 33-point grid (7 % apart) about the onset: ten ratios within 5 %.
    assert np.count_nonzero(np.abs(ratios / onset - 1) < 0.05) >= 10
    # and the default range is still the least-time search's (2.68 to 24.1 here)
    coarse = result.optimum.sweep.gearbox_ratio
    assert ratios.min() == pytest.approx(min(coarse)) and ratios.max() == pytest.approx(max(coarse))
    assert np.all(np.diff(ratios) > 0)


@pytest.mark.slow
def test_the_slip_shading_starts_at_the_onset_and_the_jump_is_not_drawn(written):
    result, drawn = written
    ax = drawn["plot_sweep"]
    onset = result.optimum.traction_limited_ratio
    (region, *more) = [p for p in ax.patches if p.get_gid() == "slip"]
    assert not more  # the reference car slips above the onset, all the way up
    assert span_of(region)[0] == pytest.approx(onset, abs=1e-12)  # not a midpoint (8.317)
    (curve,) = [line for line in ax.lines if line.get_gid() == "sweep"]
    x, y = curve.get_xdata(), curve.get_ydata()
    gap = int(np.flatnonzero(np.isnan(x))[0])
    assert x[gap - 1] == pytest.approx(onset) and x[gap + 1] > onset
    # the jump is real: the first slipping sample is slower by far more than the
    # grid's slope would make it (0.07 s on the reference car)
    assert y[gap + 1] - y[gap - 1] > 0.05
    (line,) = [line for line in ax.lines if line.get_gid() == "traction_limited_ratio"]
    assert line.get_xdata()[0] == pytest.approx(onset)


@pytest.mark.slow
def test_sweep_csv_is_the_report_sweep(written):
    result, _ = written
    rows = list(csv.DictReader(io.StringIO(result.paths["sweep.csv"].read_text())))
    assert [float(r["gearbox_ratio [-]"]) for r in rows] == pytest.approx(
        result.sweep.gearbox_ratio.tolist(), rel=1e-9)
    # run with the report's settings, not the search's cut-off: every top speed is there
    assert all(r["top_speed [m/s]"] for r in rows)


@pytest.mark.slow
def test_figures_7_and_8_mark_each_runs_distance_and_fig_6_colours_and_the_limit(written):
    result, drawn = written
    axes = drawn["plot_figures"]
    for name in ("fig7_velocity", "fig8_displacement"):
        (marks,) = [c for c in axes[name].collections if c.get_gid() == "distance_crossing"]
        assert [t for t, _ in marks.get_offsets()] == pytest.approx(
            [run.traversal_time for run in result.runs])
    ax = axes["fig6_acceleration"]
    runs = [line for line in ax.lines if line.get_gid() == "run"]
    limits = [line for line in ax.lines if line.get_gid() == "traction_limit"]
    assert [line.get_color() for line in limits] == [line.get_color() for line in runs]
    (low,) = [c for c in ax.collections if c.get_gid() == "phase_low"]
    import matplotlib.colors as mcolors

    assert [tuple(e) for e in low.get_edgecolors()] == [mcolors.to_rgba(line.get_color())
                                                        for line in runs]


def test_sweep_ratios_take_the_users_range_and_add_the_dense_points_inside_it():
    o = optimum()
    onset, slipping = o.traction_limited_ratio, o.traction.slipping_ratio
    ratios = sweep_ratios(o, "6:10:0.5")
    grid = np.arange(6.0, 10.01, 0.5)
    assert set(grid.tolist()) <= set(ratios.tolist())
    assert onset in ratios and slipping in ratios
    assert ratios.min() == 6.0 and ratios.max() == 10.0
    # START:STOP alone: 33 geometric ratios, ends included
    geometric = sweep_ratios(o, "7:9")
    assert geometric[0] == 7.0 and geometric[-1] == pytest.approx(9.0)
    assert np.count_nonzero(~np.isin(geometric, np.geomspace(7, 9, SWEEP_POINTS))) == (
        len(geometric) - SWEEP_POINTS)
    # a range that leaves the onset out gets no points about it
    far = sweep_ratios(o, "12:14:1")
    assert far.tolist() == [12.0, 13.0, 14.0]


@pytest.mark.parametrize("text, words", [
    ("10:6", "reversed range"), ("6:x", "not a number"), ("6:10:-1", "STEP"),
    ("7", "at least two"), ("", "empty"), ("0:5", "greater than zero")])
def test_bad_sweep_ratios_are_refused_with_the_field(text, words):
    with pytest.raises(ParameterError, match="sweep_ratios") as info:
        parse_sweep_ratios(text)
    assert words in str(info.value)


def test_report_sweep_ratios_are_checked_before_anything_is_computed(tmp_path, monkeypatch):
    monkeypatch.setattr(report, "optimize", lambda *a, **k: pytest.fail("computed"))
    with pytest.raises(ParameterError, match="sweep_ratios"):
        report.write_report(reference_car(), SETTINGS, out_dir=tmp_path / "r", solver=SOLVER,
                            sweep_ratios="9:7")
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_cli_report_takes_a_sweep_range(capsys, tmp_path):
    from tests.support.cli import invoke

    out = tmp_path / "r"
    code, _, err = invoke(capsys, "report", "--out", str(out), "--sweep-ratios", "7:9")
    assert code == 0, err
    rows = list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))
    ratios = [float(r["gearbox_ratio [-]"]) for r in rows]
    assert min(ratios) == 7.0 and max(ratios) == pytest.approx(9.0)
    assert len(ratios) > SWEEP_POINTS  # the dense points about the onset added


def test_cli_report_refuses_a_bad_sweep_range_in_one_line(capsys, tmp_path):
    from tests.support.cli import invoke

    code, out, err = invoke(capsys, "report", "--out", str(tmp_path / "r"),
                            "--sweep-ratios", "9:7")
    assert code == 2 and out == ""
    (line,) = err.strip().splitlines()
    assert line.startswith("cvtsim: error: --sweep-ratios = 9:7:") and "reversed" in line
    assert not (tmp_path / "r").exists()
