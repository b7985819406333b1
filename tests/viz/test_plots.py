"""Figures: the right curves, markers and labels (counted, never compared as
images), and the model never importing matplotlib."""

from __future__ import annotations

import functools
import subprocess
import sys
import types

import matplotlib.colors
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from cvtsim.analysis import sweep as sweeps
from cvtsim.analysis.compare import compare
from cvtsim.analysis.traction_limit import traction_limited_ratio
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate
from cvtsim.viz import plots

SOLVER = "stepping"
FAST = RunSettings(time_step=0.005)  # figures' structure does not depend on the step


def reference_car():
    from cvtsim.io import vehiclefile

    loaded = vehiclefile.reference_vehicle()
    return getattr(loaded, "vehicle", loaded)


@functools.cache
def runs():
    """Three runs: two grip, the mildest-to-most aggressive, one slips."""
    car = reference_car()
    traction = traction_limited_ratio(car, FAST, SOLVER)
    ratios = (0.9 * traction.ratio, traction.ratio, 1.2 * traction.ratio)
    return tuple(simulate(car, g, FAST, SOLVER) for g in ratios)


def run_lines(ax):
    return [line for line in ax.lines if line.get_gid() == "run"]


def by_gid(ax, gid):
    return [a for a in [*ax.lines, *ax.collections, *ax.patches] if a.get_gid() == gid]


UNITS = {"acceleration": ("time [s]", "acceleration [m/s^2]"),
         "velocity": ("time [s]", "velocity [m/s]"),
         "displacement": ("time [s]", "displacement [m]"),
         "speed_diagram": ("vehicle speed [m/s]", "engine speed [rpm]")}

FUNCTIONS = {"acceleration": plots.plot_acceleration, "velocity": plots.plot_velocity,
             "displacement": plots.plot_displacement,
             "speed_diagram": plots.plot_speed_diagram}


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(FUNCTIONS))
def test_paper_figures_have_one_curve_per_ratio_and_labelled_axes(kind):
    ax = FUNCTIONS[kind](list(runs()))
    assert isinstance(ax, Axes)
    lines = run_lines(ax)
    assert len(lines) == len(runs())
    assert (ax.get_xlabel(), ax.get_ylabel()) == UNITS[kind]
    x, y = plots.KINDS[kind][:2]
    for line, run in zip(lines, runs()):
        np.testing.assert_array_equal(line.get_xdata(), run.series[x])
        np.testing.assert_array_equal(line.get_ydata(), run.series[y])
        assert f"{run.gearbox_ratio:.3f}" in line.get_label()
    # Besides the runs: the distance line (fig 8), each run's traction limit (fig 6)
    # and its legend entry (an empty line).
    drawn = [line for line in ax.lines if line.get_gid() != "legend"]
    assert len(drawn) == len(runs()) * (1 + (kind == "acceleration")) + (kind == "displacement")
    assert all(len(line.get_xdata()) == 0 for line in ax.lines if line.get_gid() == "legend")
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sum("gearbox ratio" in t for t in legend) == len(runs())
    assert "(wheel slip)" in legend[2] and "(wheel slip)" not in legend[0]


@pytest.mark.parametrize("kind", list(FUNCTIONS))
def test_phase_changes_are_marked_once_per_run_and_phase(kind):
    ax = FUNCTIONS[kind](list(runs()))
    for phase in plots.PHASE_MARKERS:
        expected = sum(1 for run in runs() for span in run.phases[1:] if span.name == phase)
        found = by_gid(ax, f"phase_{phase}")
        if expected == 0:
            assert not found
            continue
        (collection,) = found
        assert len(collection.get_offsets()) == expected
        # one legend entry a phase (in black; the markers take their runs' colours)
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert legend.count(f"start of {phase}") == 1
    # Every run passes clutching, low, shifting and overdrive on its way.
    for phase in ("low", "shifting", "overdrive"):
        assert len(by_gid(ax, f"phase_{phase}")[0].get_offsets()) == len(runs())


def test_phase_markers_take_each_runs_colour():
    ax = plots.plot_acceleration(list(runs()))
    colours = [matplotlib.colors.to_rgba(line.get_color()) for line in run_lines(ax)]
    assert len(set(colours)) == len(runs())  # told apart
    for phase in ("low", "shifting", "overdrive"):
        (markers,) = by_gid(ax, f"phase_{phase}")
        # one marker a run (each passes the phase), in run order, edged in its colour
        edges = [tuple(e) for e in markers.get_edgecolors()]
        assert edges == colours
        offsets = markers.get_offsets()
        for (t, a), run in zip(offsets, runs()):
            span = next(s for s in run.phases if s.name == phase)
            assert t == pytest.approx(span.start_time)


def test_acceleration_figure_shows_each_runs_traction_limit():
    ax = plots.plot_acceleration(list(runs()))
    limits = by_gid(ax, "traction_limit")
    assert len(limits) == len(runs())
    for line, curve, run in zip(limits, run_lines(ax), runs()):
        assert line.get_color() == curve.get_color() and line.get_linestyle() == "--"
        np.testing.assert_array_equal(line.get_xdata(), run.series["time"])
        np.testing.assert_array_equal(line.get_ydata(), run.series["traction_limit"])
    # The slipping run's acceleration reaches its limit, the gripping ones' stays below it
    # (the limit is eq 28 with mu; a sliding car runs at mu_k, below it).
    grip, _, slip = runs()
    assert slip.wheel_slip and not grip.wheel_slip
    assert np.all(grip.series["acceleration"] <= grip.series["traction_limit"] + 1e-9)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend.count("traction limit (eq 28), dashed") == 1


@pytest.mark.parametrize("kind", ["velocity", "displacement"])
def test_velocity_and_displacement_mark_where_each_run_covers_the_distance(kind):
    ax = FUNCTIONS[kind](list(runs()))
    (marks,) = by_gid(ax, "distance_crossing")
    offsets = marks.get_offsets()
    assert len(offsets) == len(runs())
    colours = [matplotlib.colors.to_rgba(line.get_color()) for line in run_lines(ax)]
    assert [tuple(c) for c in marks.get_facecolors()] == colours
    for (t, y), run, line in zip(offsets, runs(), run_lines(ax)):
        assert t == pytest.approx(run.traversal_time)
        expected = run.speed_at_distance if kind == "velocity" else FAST.distance
        assert y == pytest.approx(expected)
        # on the run's own curve (within one step's interpolation: 5 ms at < 3 m/s^2... )
        assert y == pytest.approx(np.interp(t, line.get_xdata(), line.get_ydata()), rel=2e-3)
    assert by_gid(plots.plot_acceleration(list(runs())), "distance_crossing") == []


def test_phase_markers_lie_on_their_curves():
    ax = plots.plot_velocity([runs()[0]])
    run = runs()[0]
    (low,) = by_gid(ax, "phase_low")
    (t, v), = low.get_offsets()
    span = next(s for s in run.phases if s.name == "low")
    assert t == pytest.approx(span.start_time)
    assert v == pytest.approx(np.interp(t, run.series["time"], run.series["speed"]))


def test_displacement_marks_the_run_distance():
    ax = plots.plot_displacement(list(runs()))
    (line,) = by_gid(ax, "distance")
    assert line.get_ydata()[0] == pytest.approx(FAST.distance)


def test_plot_figures_gives_the_four_paper_figures_on_separate_figures():
    axes = plots.plot_figures(list(runs()), labels=["a", "b", "c"])
    assert list(axes) == list(plots.PAPER_FIGURES)
    assert len({id(ax.figure) for ax in axes.values()}) == 4
    for ax in axes.values():
        assert [line.get_label().split(":")[0] for line in run_lines(ax)] == ["a", "b", "c"]


def test_drawing_on_a_given_axes_returns_it():
    ax = plots.new_axes()
    assert plots.plot_velocity(runs()[0], ax=ax) is ax
    assert plots.plot_velocity(runs()[1], ax=ax) is ax
    assert len(run_lines(ax)) == 2


def test_run_plot_forwards_and_overview_has_four_axes():
    run = runs()[0]
    fig = run.plot("speed_diagram")
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    assert ax.get_ylabel() == "engine speed [rpm]" and len(run_lines(ax)) == 1
    fig = run.plot()
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    assert [a.get_ylabel() for a in fig.axes] == [UNITS[k][1] for k in plots.KINDS]
    assert all(len(run_lines(a)) == 1 for a in fig.axes)


def test_bad_plot_requests_are_refused():
    with pytest.raises(ValueError, match="kind"):
        runs()[0].plot("torque")
    with pytest.raises(ValueError, match="overview"):
        runs()[0].plot("overview", ax=plots.new_axes())
    with pytest.raises(TypeError):
        plots.plot_velocity([])
    with pytest.raises(ValueError, match="labels"):
        plots.plot_velocity(list(runs()), labels=["one"])


# -- sweep figure -----------------------------------------------------------------------

def span_of(patch):
    """x extent of an axvspan: a Rectangle (matplotlib >= 3.9) or a Polygon."""
    if hasattr(patch, "get_width"):
        return patch.get_x(), patch.get_x() + patch.get_width()
    xs = np.asarray(patch.get_xy())[:, 0]
    return xs.min(), xs.max()


def synthetic_sweep(slip):
    ratios = np.linspace(5.0, 12.0, len(slip))
    n = len(ratios)
    nan = np.full(n, np.nan)
    return sweeps.SweepResult(ratios, 5.0 + (ratios - 8.0) ** 2 / 10, nan, nan, nan, nan,
                             np.asarray(slip, dtype=bool), nan,
                             np.array(["completed"] * n, dtype=object),
                             vehicle=None, settings=FAST, solver=SOLVER)


def synthetic_optimum(analytic=7.2, traction=8.03, least=8.03):
    return types.SimpleNamespace(analytic_ratio=analytic, analytic_traversal_time=5.1,
                                 traction_limited_ratio=traction,
                                 traction_limited_traversal_time=5.0,
                                 min_time_ratio=least, min_time_traversal_time=5.0)


def test_sweep_figure_has_the_curve_the_slip_region_and_three_optima():
    slip = [False] * 7 + [True] * 8  # ratios 5..12 in 0.5 steps: slip from 8.5
    ax = plots.plot_sweep(synthetic_sweep(slip), optimum=synthetic_optimum())
    (curve,) = by_gid(ax, "sweep")
    x = curve.get_xdata()
    # every sample, and the curve broken (one NaN) between the last grip and first slip
    assert np.count_nonzero(np.isfinite(x)) == 15 and len(x) == 16
    assert np.isnan(x[7]) and x[6] == 8.0 and x[8] == 8.5
    (region,) = by_gid(ax, "slip")
    x0, x1 = span_of(region)
    # The onset is known (between 8.0 and 8.5): shading starts there.
    assert (x0, x1) == pytest.approx((8.03, 12.0))
    for gid in ("analytic_ratio", "traction_limited_ratio", "min_time_ratio"):
        (line,) = [a for a in ax.lines if a.get_gid() == gid]
        assert len(by_gid(ax, gid + "_point")) == 1
    assert len(ax.lines) == 4
    assert ax.get_xlabel() == "gearbox ratio [-]"
    assert ax.get_ylabel() == f"traversal time of {FAST.distance:.2f} m [s]"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "wheel slip" in legend and len(legend) == 5


def test_each_block_of_slipping_ratios_is_shaded():
    slip = [False, True, True, False, False, True, True, True]
    ax = plots.plot_sweep(synthetic_sweep(slip))
    assert len(by_gid(ax, "slip")) == 2
    # the curve is broken at each change between grip and slip, and nowhere else
    (curve,) = by_gid(ax, "sweep")
    assert np.flatnonzero(np.isnan(curve.get_xdata())).tolist() == [1, 4, 7]
    assert len(ax.lines) == 1  # no optimum given: the curve only
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend.count("wheel slip") == 1


def test_missing_optima_are_left_out():
    ax = plots.plot_sweep(synthetic_sweep([False] * 5),
                          optimum=synthetic_optimum(traction=None, least=None))
    assert [a.get_gid() for a in ax.lines] == ["sweep", "analytic_ratio"]


def test_result_plots_forward_to_the_plotting_module():
    sweep = sweeps.sweep(reference_car(), "6:10:1", FAST, SOLVER)
    fig = sweep.plot()
    assert isinstance(fig, Figure)  # as run.plot(): every result's plot() gives a Figure
    ax, = fig.axes
    assert len(by_gid(ax, "sweep")) == 1
    assert len(by_gid(ax, "slip")) == int(sweep.wheel_slip.any())


@pytest.mark.slow
def test_compare_plot_draws_each_vehicle_twice():
    car = reference_car()
    result = compare([("a", car, FAST), ("b", car.replace(mass=car.mass + 30), FAST)],
                     gearbox_ratio=8.0, solver=SOLVER)
    ax, = result.plot().axes
    assert len(run_lines(ax)) == 4
    assert ax.get_ylabel() == "velocity [m/s]"
    ax, = result.plot(kind="displacement").axes
    assert len(by_gid(ax, "distance")) == 1


@pytest.mark.slow
def test_the_model_never_imports_matplotlib():
    code = ("import sys\n"
            "import cvtsim, cvtsim.model.model, cvtsim.simulate, cvtsim.results.run, "
            "cvtsim.analysis.ratios, cvtsim.analysis.sweep, cvtsim.analysis.traction_limit, "
            "cvtsim.analysis.min_time, cvtsim.analysis.optimum, cvtsim.analysis.compare, "
            "cvtsim.analysis.estimate, cvtsim.solvers.stepping\n"
            "from cvtsim.io.vehiclefile import reference_vehicle\n"
            "from cvtsim.simulate import simulate\n"
            "car = reference_vehicle(); car = getattr(car, 'vehicle', car)\n"
            "r = simulate(car, 8.0, solver='stepping')\n"
            "r.to_json(); r.to_csv()\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_traction_figure_shows_each_ratio_against_the_limit():
    from cvtsim.io.vehiclefile import reference_vehicle
    from cvtsim.model.limits import slip_onset
    from cvtsim.model.model import Model

    car = reference_vehicle()
    grip, slip = 7.5, 9.0
    assert slip_onset(Model.of(car, grip)) is None and slip_onset(Model.of(car, slip)) is not None
    from cvtsim.analysis.traction_curves import traction_curves

    ax = traction_curves(car, [grip, slip], labels=["mild", "aggressive"]).plot()
    curves = [line for line in ax.get_lines() if line.get_gid() == "power_limited"]
    limits = [line for line in ax.get_lines() if line.get_gid() == "traction_limit"]
    assert len(curves) == 2 and len(limits) == 1
    onsets = [c for c in ax.collections if c.get_gid() == "slip_onset"]
    assert len(onsets) == 1  # only the aggressive ratio crosses the limit
    # the mild ratio's curve stays under the limit everywhere it is drawn
    v, a = curves[0].get_xdata(), curves[0].get_ydata()
    ok = np.isfinite(a)
    assert np.all(a[ok] <= Model.of(car, grip).road(v[ok]).traction_limit + 1e-12)
    assert ax.get_xlabel() == "vehicle speed [m/s]"
    assert ax.get_ylabel() == "acceleration [m/s^2]"
