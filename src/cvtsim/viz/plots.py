"""Figures: the paper's figures 6-9 over several runs, the traversal time of a
sweep, and comparisons. The only module of cvtsim that imports matplotlib.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas,
never through ``pyplot``, so they work headless (no display, any backend) and
leave no global state behind. Every function takes ``ax=None`` (a new figure)
or an Axes to draw on, and returns the Axes it drew on (``plot_run`` with
``kind="overview"`` returns the Figure of its four Axes); ``ax.figure`` is the
figure to save.

Curves carry a ``gid`` saying what they are (``"run"`` for a run's curve,
``"sweep"``, ``"distance"``, ``"analytic_ratio"``, ...), so that tests and
callers can find them without comparing images.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: What each single-axes kind plots: series on x and y, axis labels with units,
#: and the paper's figure it reproduces.
KINDS = {
    "acceleration": ("time", "acceleration", "time [s]", "acceleration [m/s^2]",
                     "Acceleration against time (paper fig. 6)"),
    "velocity": ("time", "speed", "time [s]", "velocity [m/s]",
                 "Velocity against time (paper fig. 7)"),
    "displacement": ("time", "distance", "time [s]", "displacement [m]",
                     "Displacement against time (paper fig. 8)"),
    "speed_diagram": ("speed", "engine_speed", "vehicle speed [m/s]", "engine speed [rpm]",
                      "Speed diagram (paper fig. 9)"),
}

#: The paper's figures, by the file name the report gives each.
PAPER_FIGURES = {
    "fig6_acceleration": "acceleration",
    "fig7_velocity": "velocity",
    "fig8_displacement": "displacement",
    "fig9_speed_diagram": "speed_diagram",
}

#: Marker of the point where a run enters each phase (the first phase,
#: clutching, starts at rest and is not marked).
PHASE_MARKERS = {"low": "o", "shifting": "s", "overdrive": "^", "governed": "*"}

FIGSIZE = (7.0, 4.5)  #: inches; a page-width figure at 100 dpi


def new_axes(figsize=FIGSIZE):
    """A fresh Axes on its own Agg-backed Figure."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def figure_of(drawn) -> Figure:
    """The Figure of what a plotting function returned (an Axes or a Figure):
    every result's ``plot()`` returns a Figure."""
    return drawn if isinstance(drawn, Figure) else drawn.figure


def _runs(runs) -> list:
    if hasattr(runs, "series"):
        return [runs]
    if isinstance(runs, Sequence) and not isinstance(runs, str):
        out = list(runs)
        if out and all(hasattr(r, "series") for r in out):
            return out
    raise TypeError("runs must be a RunResult or a non-empty sequence of them")


def run_label(run, name: str | None = None) -> str:
    """The legend text of a run: its gearbox ratio (and a name, if given)."""
    text = f"gearbox ratio {run.gearbox_ratio:.3f}"
    if name:
        text = f"{name}: {text}"
    if run.wheel_slip:
        text += " (wheel slip)"
    return text


def plot_runs(runs, kind: str, ax=None, labels=None, mark_phases: bool = True,
              linestyle: str = "-", mark_distance: bool = True, traction_limit: bool = True):
    """One curve per run of the quantity ``kind`` (see :data:`KINDS`), the
    phase changes marked in each run's colour; returns the Axes.

    ``labels`` optionally names each run (e.g. ``["analytical",
    "traction-limited"]``); the legend always shows the gearbox ratio. On
    the velocity and displacement figures ``mark_distance`` marks where each
    run covers the run's distance (its traversal time); on the acceleration
    figure ``traction_limit`` draws each run's traction limit (eq 28, the
    series' ``traction_limit``: the tyres slip where the acceleration would
    exceed it) dashed in the run's colour.
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")
    runs = _runs(runs)
    if labels is not None and len(labels) != len(runs):
        raise ValueError(f"labels: {len(labels)} given for {len(runs)} runs")
    xname, yname, xlabel, ylabel, title = KINDS[kind]
    ax = new_axes() if ax is None else ax
    colors = []
    for k, run in enumerate(runs):
        name = None if labels is None else labels[k]
        (line,) = ax.plot(run.series[xname], run.series[yname], linestyle=linestyle,
                          label=run_label(run, name), gid="run")
        colors.append(line.get_color())
    if mark_phases:
        _mark_phases(ax, runs, xname, yname, colors)
    if kind == "acceleration" and traction_limit:
        _traction_limits(ax, runs, colors)
    if kind in ("velocity", "displacement") and mark_distance:
        _distance_crossings(ax, runs, yname, colors)
    if kind == "displacement":
        distance = runs[0].settings.distance
        ax.axhline(distance, color="0.5", linestyle=":", linewidth=1.0, gid="distance",
                   label=f"run distance {distance:.2f} m")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def _mark_phases(ax, runs, xname, yname, colors=None):
    """A marker where each run enters each phase, edged in the run's colour
    (``colors``, one a run; black without), one legend entry per phase."""
    colors = ["black"] * len(runs) if colors is None else list(colors)
    points = {name: ([], [], []) for name in PHASE_MARKERS}
    for run, color in zip(runs, colors):
        t = run.series["time"]
        x, y = run.series[xname], run.series[yname]
        for span in run.phases[1:]:
            if span.name not in points:
                continue
            # The change lies inside a step: interpolate both series in time.
            px = span.start_speed if xname == "speed" else np.interp(span.start_time, t, x)
            py = (span.start_distance if yname == "distance"
                  else np.interp(span.start_time, t, y))
            points[span.name][0].append(px)
            points[span.name][1].append(py)
            points[span.name][2].append(color)
    for name, (xs, ys, edges) in points.items():
        if xs:
            ax.scatter(xs, ys, marker=PHASE_MARKERS[name], s=36, facecolors="white",
                       edgecolors=edges, linewidths=1.2, zorder=3, gid=f"phase_{name}")
            # The legend's entry in black: the marker's shape names the phase,
            # its colour the run.
            ax.scatter([], [], marker=PHASE_MARKERS[name], s=36, facecolors="white",
                       edgecolors="black", linewidths=1.0, label=f"start of {name}",
                       gid="legend")


def _traction_limits(ax, runs, colors):
    """Each run's traction limit over time (the series' ``traction_limit``),
    dashed in the run's colour; one legend entry."""
    for run, color in zip(runs, colors):
        ax.plot(run.series["time"], run.series["traction_limit"], linestyle="--",
                linewidth=1.0, color=color, gid="traction_limit")
    ax.plot([], [], linestyle="--", linewidth=1.0, color="0.3", gid="legend",
            label="traction limit (eq 28), dashed")


def _distance_crossings(ax, runs, yname, colors):
    """Where each run covers the run's distance: at its traversal time, its
    speed there (velocity) or the distance (displacement); a filled diamond
    in the run's colour. Runs that do not cover it are not marked."""
    xs, ys, fills = [], [], []
    for run, color in zip(runs, colors):
        if run.traversal_time is None:
            continue
        xs.append(run.traversal_time)
        ys.append(run.speed_at_distance if yname == "speed" else run.settings.distance)
        fills.append(color)
    if xs:
        ax.scatter(xs, ys, marker="D", s=30, c=fills, edgecolors="black", linewidths=0.6,
                   zorder=4, gid="distance_crossing",
                   label=f"{runs[0].settings.distance:.2f} m covered")


def plot_acceleration(runs, ax=None, labels=None):
    """Acceleration [m/s^2] against time [s], one curve per run (paper fig. 6)."""
    return plot_runs(runs, "acceleration", ax=ax, labels=labels)


def plot_velocity(runs, ax=None, labels=None):
    """Velocity [m/s] against time [s], one curve per run (paper fig. 7)."""
    return plot_runs(runs, "velocity", ax=ax, labels=labels)


def plot_displacement(runs, ax=None, labels=None):
    """Displacement [m] against time [s], one curve per run, and the run's
    distance as a dotted line (paper fig. 8)."""
    return plot_runs(runs, "displacement", ax=ax, labels=labels)


def plot_speed_diagram(runs, ax=None, labels=None):
    """Engine speed [rpm] against vehicle speed [m/s], one curve per run
    (paper fig. 9; paper fig. 4 for the phases)."""
    return plot_runs(runs, "speed_diagram", ax=ax, labels=labels)


def plot_run(result, kind: str = "overview", ax=None, **kwargs):
    """Plot one run. ``kind`` is one of :data:`KINDS` (returns the Axes) or
    ``"overview"``: all four on one Figure (returns the Figure; ``ax`` must
    then be None)."""
    if kind == "overview":
        if ax is not None:
            raise ValueError("kind='overview' draws four axes of its own; pass ax=None, "
                             f"or one of the kinds {', '.join(KINDS)} to draw on ax")
        fig = Figure(figsize=(11.0, 8.0), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(2, 2).ravel()
        for axis, name in zip(axes, KINDS):
            plot_runs([result], name, ax=axis, **kwargs)
        return fig
    return plot_runs([result], kind, ax=ax, **kwargs)


def plot_figures(runs, labels=None) -> dict:
    """The paper's figures 6-9 for ``runs``, each on its own Figure: a dict
    from :data:`PAPER_FIGURES`' names to Axes."""
    return {name: plot_runs(runs, kind, labels=labels)
            for name, kind in PAPER_FIGURES.items()}


def plot_sweep(sweep, optimum=None, ax=None):
    """Traversal time [s] against gearbox ratio [-] over a sweep, the ratios
    whose runs slip shaded; with ``optimum`` (an
    :class:`cvtsim.analysis.optimum.OptimumResult`) the analytical, traction-limited and
    least-time ratios are marked by vertical lines and points. Returns the Axes.
    """
    ax = new_axes() if ax is None else ax
    ratio = np.asarray(sweep.gearbox_ratio, dtype=float)
    order = np.argsort(ratio, kind="stable")
    ratio = ratio[order]
    time = np.asarray(sweep.traversal_time, dtype=float)[order]
    slip = np.asarray(sweep.wheel_slip, dtype=bool)[order]
    distance = sweep.settings.distance
    # The time jumps where the tyres begin (or stop) slipping: the curve is
    # broken there (a NaN between the two samples), not joined across.
    breaks = np.flatnonzero(slip[1:] != slip[:-1]) + 1
    ax.plot(np.insert(ratio, breaks, np.nan), np.insert(time, breaks, np.nan), marker=".",
            color="C0", gid="sweep", label=f"traversal time of {distance:.2f} m")

    onset = None
    if optimum is not None and optimum.traction_limited_ratio is not None:
        onset = optimum.traction_limited_ratio
    for first, last in _true_runs(slip):
        left = ratio[first] if first == 0 else 0.5 * (ratio[first - 1] + ratio[first])
        if onset is not None and first > 0 and ratio[first - 1] <= onset <= ratio[first]:
            left = onset
        right = ratio[last] if last == len(ratio) - 1 else 0.5 * (ratio[last] + ratio[last + 1])
        ax.axvspan(left, right, color="C3", alpha=0.15, linewidth=0, gid="slip",
                   label="wheel slip" if first == _true_runs(slip)[0][0] else None)

    if optimum is not None:
        marks = (
            ("analytic_ratio", "analytical (eq 8)", optimum.analytic_ratio,
             optimum.analytic_traversal_time, "--", "C2"),
            ("traction_limited_ratio", "traction-limited", optimum.traction_limited_ratio,
             optimum.traction_limited_traversal_time, "-", "C3"),
            ("min_time_ratio", "least time", optimum.min_time_ratio,
             optimum.min_time_traversal_time, ":", "k"),
        )
        for gid, name, x, y, style, color in marks:
            if x is None:
                continue
            text = f"{name} {x:.3f}" + ("" if y is None else f": {y:.3f} s")
            ax.axvline(x, linestyle=style, color=color, linewidth=1.2, gid=gid, label=text)
            if y is not None:
                ax.scatter([x], [y], color=color, zorder=3, s=30, gid=gid + "_point")
    ax.set_xlabel("gearbox ratio [-]")
    ax.set_ylabel(f"traversal time of {distance:.2f} m [s]")
    ax.set_title("Traversal time against gearbox ratio")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_traction(curves, ax=None):
    """Why a ratio slips: a :class:`cvtsim.analysis.traction_curves.TractionCurves`,
    eq 15's power-limited acceleration against vehicle speed for each
    gearbox ratio (gripping tyres, up to its top speed), with the traction
    limit of eq 28 that it must stay under. Where a curve crosses the limit
    the tyres slip (marked); the traction-limited ratio is the one whose curve
    just touches it. Returns the Axes.
    """
    ax = new_axes() if ax is None else ax
    for k, curve in enumerate(curves.curves):
        text = f"gearbox ratio {curve.gearbox_ratio:.3f}" + (
            f" ({curve.label})" if curve.label else "")
        color = f"C{k % 10}"
        ax.plot(curve.speed, curve.acceleration, color=color, gid="power_limited", label=text)
        if curve.onset_speed is not None:
            ax.scatter([curve.onset_speed], [curve.onset_acceleration], marker="x", color=color,
                       zorder=3, gid="slip_onset", label=f"slip from {curve.onset_speed:.3g} m/s")
    ax.plot(curves.limit_speed, curves.traction_limit, color="k", linestyle="--",
            gid="traction_limit", label="traction limit (eq 28)")
    ax.set_xlabel("vehicle speed [m/s]")
    ax.set_ylabel("acceleration [m/s^2]")
    ax.set_title("Power-limited acceleration (eq 15) against the traction limit (eq 28)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def _true_runs(mask) -> list[tuple[int, int]]:
    """(first, last) index of each block of consecutive True values."""
    out = []
    start = None
    for k, value in enumerate(mask):
        if value and start is None:
            start = k
        elif not value and start is not None:
            out.append((start, k - 1))
            start = None
    if start is not None:
        out.append((start, len(mask) - 1))
    return out


def plot_compare(compare, kind: str = "velocity", ax=None):
    """One curve per vehicle of a :class:`cvtsim.analysis.compare.CompareResult`: solid at
    its traction-limited ratio, dashed at the named ratio. Returns the Axes."""
    ax = new_axes() if ax is None else ax
    solid = [(e.label, e.at_traction_limit) for e in compare.entries
             if e.at_traction_limit is not None]
    if solid:
        plot_runs([r for _, r in solid], kind, ax=ax, mark_phases=False, traction_limit=False,
                  labels=[f"{label}, traction-limited" for label, _ in solid])
    plot_runs([e.at_named_ratio for e in compare.entries], kind, ax=ax, mark_phases=False,
              linestyle="--", traction_limit=False,
              labels=[f"{e.label}, named ratio" for e in compare.entries])
    if kind == "displacement" and solid:
        # Both calls drew the distance line; keep one.
        lines = [line for line in ax.lines if line.get_gid() == "distance"]
        for line in lines[1:]:
            line.remove()
        ax.legend(fontsize="small")
    return ax


# -- tuning studies (cvtsim.analysis.tuning.tune computes; these draw) ------------------------------------

def _event_axes(count: int):
    """A Figure of ``count`` Axes side by side (two a row), and the Axes."""
    cols = min(2, count)
    rows = -(-count // cols)
    fig = Figure(figsize=(FIGSIZE[0] * (0.75 if cols > 1 else 1) * cols,
                          FIGSIZE[1] * 0.85 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(rows, cols, k + 1) for k in range(count)]
    return fig, axes


def _metric_label(event) -> str:
    return f"{event.kind.replace('_', ' ')}: {event.metric.replace('_', ' ')} [{event.unit}]"


def plot_tune_map(data):
    """Each event's metric over two design inputs (a
    :meth:`cvtsim.analysis.tuning.result.TuneResult.map_data`): colour, the designs whose run
    in that event spins the tyres hatched, the infeasible ones greyed, the
    best design (star) and the current one (cross) marked. Returns the Figure."""
    events = data["events"]
    fig, axes = _event_axes(len(events))
    x, y = data["x"], data["y"]
    for ax, event in zip(axes, events):
        metric = np.ma.masked_invalid(data["metric"][event.kind])
        mesh = ax.pcolormesh(x, y, metric, shading="nearest", gid="metric",
                             cmap="viridis" if event.larger_is_better else "viridis_r")
        fig.colorbar(mesh, ax=ax, label=_metric_label(event))
        slip = data["slip"][event.kind].astype(float)
        if slip.any() and len(x) > 1 and len(y) > 1:
            ax.contourf(x, y, slip, levels=[0.5, 1.5], colors="none", hatches=["///"],
                        gid="slip")
        ax.contour(x, y, data["feasible"].astype(float), levels=[0.5], colors="w",
                   linewidths=1.0)
        if data["best"] is not None:
            ax.scatter(*data["best"], marker="*", s=160, color="C3", edgecolor="k", zorder=3,
                       gid="best", label="best design")
        ax.scatter(*data["current"], marker="X", s=80, color="w", edgecolor="k", zorder=3,
                   gid="current", label="current design")
        ax.set_xlabel(data["x_name"])
        ax.set_ylabel(data["y_name"])
        ax.set_title(f"{event.kind.replace('_', ' ')} (hatched: wheel slip)", fontsize="medium")
        ax.legend(fontsize="small", loc="best")
    return fig


def plot_tune_pareto(data, ax=None):
    """Two events' metrics over a study's feasible designs (a
    :meth:`cvtsim.analysis.tuning.result.TuneResult.pareto_data`), the Pareto front's designs
    joined, the best and current designs marked. Returns the Axes."""
    ax = new_axes() if ax is None else ax
    a, b = data["events"]
    x, y = np.asarray(data["x"]), np.asarray(data["y"])
    feasible = np.asarray(data["feasible"], bool)
    ax.scatter(x[feasible], y[feasible], s=8, color="0.7", gid="designs",
               label="feasible designs")
    front = np.asarray(data["front"], dtype=int)
    order = front[np.argsort(x[front])]
    ax.plot(x[order], y[order], marker="o", markersize=4, color="C0", gid="front",
            label=f"Pareto front ({front.size} designs, all events)")
    if data["best"] is not None:
        ax.scatter([x[data["best"]]], [y[data["best"]]], marker="*", s=160, color="C3",
                   edgecolor="k", zorder=3, gid="best", label="best design")
    ax.scatter([x[data["current"]]], [y[data["current"]]], marker="X", s=80, color="w",
               edgecolor="k", zorder=3, gid="current", label="current design")
    ax.set_xlabel(_metric_label(a))
    ax.set_ylabel(_metric_label(b))
    ax.set_title("The designs between two events")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_tune_runs(runs):
    """The best and the current design's run in each event (a
    :meth:`cvtsim.analysis.tuning.result.TuneResult.event_runs`): speed against distance,
    solid for the best, dashed for the current. Returns the Figure."""
    fig, axes = _event_axes(len(runs))
    for ax, (kind, pairs) in zip(axes, runs.items()):
        for k, (label, run) in enumerate(pairs):
            series = run.series
            ratio = run.gearbox_ratio
            ax.plot(series["distance"], series["speed"], color=f"C{k}",
                    linestyle="-" if label == "best" else "--", gid=f"run_{label}",
                    label=f"{label} design (gearbox ratio {ratio:.3f})")
        ax.set_xlabel("distance [m]")
        ax.set_ylabel("speed [m/s]")
        ax.set_title(kind.replace("_", " "), fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    return fig


__all__ = ["KINDS", "PAPER_FIGURES", "new_axes", "plot_acceleration",
           "plot_compare", "plot_displacement", "plot_figures", "plot_run", "plot_runs",
           "plot_speed_diagram", "plot_sweep", "plot_tune_map", "plot_tune_pareto",
           "plot_tune_runs", "plot_velocity", "run_label"]
