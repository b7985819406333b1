"""Figures of logged runs against the model: the overlay of speed, distance,
engine speed and wheel speed over time, and the shift curve (engine speed against
vehicle speed) with the model's CVT phases. They draw
:class:`cvtsim.analysis.calibration.overlay.LogComparison` and
:class:`~cvtsim.analysis.calibration.fitting.FitResult`
objects and compute nothing.

As :mod:`cvtsim.viz.plots`: Agg-backed figures, never ``pyplot``; each function
takes ``ax=None`` or an Axes and returns the Axes it drew on (``overview``
returns the Figure); curves carry a ``gid``: ``"measured"``,
``"simulated"``, ``"simulated:<phase>"`` on the shift curve, and on the
speed panel the coast after the lift, ``"measured:coast"`` and
``"simulated:coast"``.
"""

from __future__ import annotations

import io
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cvtsim.io.files import write_new_file
from cvtsim.physics.cvt import PHASES

#: Single-axes kinds: what is on each axis.
KINDS = {
    "speed": ("time [s]", "speed [m/s]", "Speed: log against model"),
    "distance": ("time [s]", "distance [m]", "Distance: log against model"),
    "engine_speed": ("time [s]", "engine speed [rpm]", "Engine speed: log against model"),
    "wheel_speed": ("time [s]", "wheel speed [rpm]", "Wheel speed: log against model"),
    "shift": ("vehicle speed [m/s]", "engine speed [rpm]", "Shift curve: log against model"),
}
_MODEL_KEY = {"speed": "speed", "distance": "distance", "engine_speed": "engine_speed",
              "wheel_speed": "wheel_speed_rpm"}
_LOG_KEY = {"speed": "speed", "distance": "distance", "engine_speed": "engine_speed_rpm",
            "wheel_speed": "wheel_speed_rpm"}
#: The overview's panels, in the order they are made, and where each goes
#: on its 3 x 2 grid (the shift curve across the bottom row).
OVERVIEW = (("speed", (0, 0)), ("distance", (0, 1)), ("engine_speed", (1, 0)),
            ("shift", (2, slice(None))), ("wheel_speed", (1, 1)))
PHASE_COLOURS = {"clutching": "tab:red", "low": "tab:orange", "shifting": "tab:green",
                 "overdrive": "tab:blue", "governed": "tab:purple"}


def _new_axes(figsize=(7.0, 4.5)):
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def plot_comparison(comparison, kind: str = "overview", ax=None):
    """Draw a :class:`~cvtsim.analysis.calibration.overlay.LogComparison`: ``kind`` is one of
    :data:`KINDS` or ``"overview"`` (all five on one Figure, :data:`OVERVIEW`)."""
    if kind == "overview":
        fig = Figure(figsize=(11.0, 10.5), layout="constrained")
        FigureCanvasAgg(fig)
        grid = fig.add_gridspec(3, 2)
        for k, where in OVERVIEW:
            plot_comparison(comparison, k, ax=fig.add_subplot(grid[where]))
        fig.suptitle(f"{comparison.name}: logged runs against the model")
        return fig
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: must be 'overview' or one of {', '.join(KINDS)}")
    ax = ax if ax is not None else _new_axes()
    xlabel, ylabel, title = KINDS[kind]
    several = len(comparison.overlays) > 1
    for k, o in enumerate(comparison.overlays):
        label = f" ({o.source})" if several else ""
        if kind == "shift":
            _shift(ax, o, label, first=k == 0)
            continue
        channel = _LOG_KEY[kind]
        if channel in o.measured:
            t, v = o.measured[channel]
            what = "log, integrated speed" if (kind == "distance" and
                                               o.distance_source != "distance") else "log"
            ax.plot(t, v, ".", ms=3, alpha=0.6, gid="measured", label=f"{what}{label}")
        ax.plot(o.simulated["time"], o.simulated[_MODEL_KEY[kind]], "-", lw=1.5, gid="simulated",
                label=f"model{label}")
        if kind == "speed" and o.coast is not None:
            c = o.coast
            ax.plot(c["time"], c["speed"], ".", ms=3, alpha=0.6, color="0.4", gid="measured:coast",
                    label=f"log, coast{label}")
            ax.plot(c["simulated_time"], c["simulated_speed"], "--", lw=1.5, color="tab:red",
                    gid="simulated:coast", label=f"model, coast{label}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")
    return ax


def _shift(ax, overlay, label, first):
    curve = overlay.shift_curve
    if "measured_speed" in curve:
        ax.plot(curve["measured_speed"], curve["measured_engine_speed"], ".", ms=3, alpha=0.6,
                color="0.4", gid="measured", label=f"log{label}")
    phase = curve["simulated_phase"]
    for index, name in enumerate(PHASES):
        mask = phase == index
        if not mask.any():
            continue
        ax.plot(curve["simulated_speed"][mask], curve["simulated_engine_speed"][mask], "-", lw=2,
                color=PHASE_COLOURS[name], gid=f"simulated:{name}",
                label=f"model, {name}" if first else None)


#: Residual figure: each channel's label with its unit.
RESIDUAL_LABELS = {"speed": "speed [m/s]", "distance": "distance [m]",
                   "wheel_speed_rpm": "wheel speed [rpm]",
                   "engine_speed_rpm": "engine speed [rpm]",
                   "acceleration": "acceleration [m/s^2]"}


def plot_residuals(comparison):
    """The errors of a :class:`~cvtsim.analysis.calibration.overlay.LogComparison`: each
    channel's residual (log less model, :meth:`LogOverlay.residuals`) against
    time, one Axes a channel the logs have, one curve a log (``gid``
    ``"residual"``) about a zero line (``"zero"``). Returns the Figure."""
    residuals = [o.residuals() for o in comparison.overlays]
    names = [c for c in RESIDUAL_LABELS if any(c in r for r in residuals)]
    fig = Figure(figsize=(7.0, 1.2 + 1.8 * max(len(names), 1)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(max(len(names), 1), 1, sharex=True, squeeze=False)[:, 0]
    several = len(comparison.overlays) > 1
    for ax, name in zip(axes, names):
        for o, r in zip(comparison.overlays, residuals):
            if name in r:
                t, e = r[name]
                ax.plot(t, e, ".", ms=3, alpha=0.7, gid="residual",
                        label=o.source if several else None)
        ax.axhline(0.0, color="0.3", linewidth=0.8, gid="zero")
        ax.set_ylabel(RESIDUAL_LABELS[name])
        ax.grid(True, alpha=0.3)
        if several:
            ax.legend(fontsize="small")
    axes[-1].set_xlabel("time since the run's start [s]")
    fig.suptitle(f"{comparison.name}: log less model")
    return fig


def plot_fit(result, kind: str = "overview", ax=None):
    """Draw a :class:`~cvtsim.analysis.calibration.fitting.FitResult`: its logs against the
    fitted vehicle (as :func:`plot_comparison`)."""
    drawn = plot_comparison(result.comparison, kind=kind, ax=ax)
    fitted = ", ".join(f"{n} = {v:.4g}" for n, v in zip(result.free, result.values))
    if kind == "overview":
        drawn.suptitle(f"{result.comparison.name}, fitted: {fitted}", fontsize="medium")
    return drawn


def save_figure(figure, path) -> None:
    """Save a Figure (or an Axes' figure) to ``path`` whole or not at all
    (:func:`cvtsim.io.files.write_new_file`, replacing any file there); the
    format follows the extension (png, svg, pdf)."""
    figure = getattr(figure, "figure", figure)
    path = Path(path)
    suffix = path.suffix.lstrip(".").lower() or "png"
    buffer = io.BytesIO()
    figure.savefig(buffer, format=suffix, dpi=100)
    write_new_file(path, buffer.getvalue(), overwrite=True)
