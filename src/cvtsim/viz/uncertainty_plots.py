"""Figures of the uncertain inputs' effects: the time distributions of a few
designs, the Sobol' indices' bars and the slip-probability map over a
study's design grid. Each draws the data it is given (from
:class:`cvtsim.analysis.uncertainty.result.RiskResult` or the robust study)
and computes nothing; each returns its Figure. Artists carry a ``gid``
(``"histogram"``, ``"quantile"``, ``"first_order"``, ``"total"``,
``"slip_probability"``, ``"limit"``)."""

from __future__ import annotations

import numpy as np

from cvtsim.viz.plots import FIGSIZE, new_axes


def plot_time_distributions(data):
    """Histograms of the traversal time: ``data["series"]`` is a list of
    ``(label, counts, edges, {"p10": t, ...})``, each drawn as a step
    histogram with its quantiles as dashed lines."""
    ax = new_axes()
    for k, (label, counts, edges, levels) in enumerate(data["series"]):
        color = f"C{k}"
        if len(counts):
            ax.stairs(counts, edges, color=color, label=label, gid="histogram",
                      fill=False, linewidth=1.5)
        for name, t in levels.items():
            if t is not None and np.isfinite(t):
                ax.axvline(t, color=color, linestyle="--", linewidth=0.8, gid="quantile")
                ax.annotate(name, (t, 1), xycoords=("data", "axes fraction"), fontsize="x-small",
                            color=color, rotation=90, va="top", ha="right")
    ax.set_xlabel(data.get("x_label", "traversal time [s]"))
    ax.set_ylabel("samples")
    ax.set_title(data.get("title", "traversal time over the samples"), fontsize="medium")
    ax.legend(fontsize="small")
    return ax.figure


def plot_sensitivity(data):
    """Bars of the Sobol' first-order (S1) and total (ST, with its interval)
    indices of each output to each input: ``data = {"inputs": [...],
    "outputs": {output: {"S1": [...], "ST": [...], "ST_conf": [...]}}}``."""
    outputs = data["outputs"]
    inputs = data["inputs"]
    ax = new_axes((FIGSIZE[0], FIGSIZE[1] * max(1.0, 0.35 * len(outputs) * len(inputs) / 3)))
    height = 0.8 / max(1, len(outputs))
    y = np.arange(len(inputs), dtype=float)
    for k, (output, v) in enumerate(outputs.items()):
        at = y + (k - (len(outputs) - 1) / 2) * height
        ax.barh(at, v["ST"], height=height, xerr=v["ST_conf"], color=f"C{k}", alpha=0.45,
                gid="total", label=f"{output.replace('_', ' ')}: total")
        ax.barh(at, v["S1"], height=height * 0.5, color=f"C{k}", gid="first_order",
                label=f"{output.replace('_', ' ')}: first order")
    ax.set_yticks(y, [name.replace("_", " ") for name in inputs])
    ax.invert_yaxis()
    ax.set_xlim(0, 1.05)
    ax.set_xlabel("Sobol' index")
    ax.set_title("What to measure first: the Sobol' indices", fontsize="medium")
    ax.legend(fontsize="x-small", loc="lower right")
    return ax.figure


def plot_slip_map(data):
    """The slip probability over a study's design grid: ``data = {"x":
    values, "x_name": ..., "y": values or None, "y_name": ..., "probability":
    (len(y), len(x)) or (len(x),), "limit": 0.05, "nominal": (x, y),
    "robust": (x, y)}``; a map with the limit's contour over two inputs, a
    curve and the limit's line over one."""
    ax = new_axes()
    x, p = np.asarray(data["x"]), np.asarray(data["probability"], dtype=float)
    limit = data.get("limit")
    marks = (("nominal", "X", "nominal best"), ("robust", "*", "robust best"))
    if data.get("y") is None:
        ax.plot(x, 100 * p, marker=".", gid="slip_probability", color="C0")
        if limit is not None:
            ax.axhline(100 * limit, color="C3", linestyle="--", gid="limit",
                       label=f"{100 * limit:g} % limit")
        for key, marker, label in marks:
            if data.get(key) is not None:
                px, pp = data[key]
                ax.scatter([px], [100 * pp], marker=marker, s=120, edgecolor="k", zorder=3,
                           gid=key, label=label)
        ax.set_ylabel("slip probability [%]")
    else:
        y = np.asarray(data["y"])
        mesh = ax.pcolormesh(x, y, 100 * np.ma.masked_invalid(p), shading="nearest",
                             cmap="magma_r", gid="slip_probability", vmin=0, vmax=100)
        ax.figure.colorbar(mesh, ax=ax, label="slip probability [%]")
        if limit is not None and len(x) > 1 and len(y) > 1 and np.nanmin(p) < limit \
                < np.nanmax(p):
            ax.contour(x, y, p, levels=[limit], colors="C2", linewidths=1.5, gid="limit")
        for key, marker, label in marks:
            if data.get(key) is not None:
                ax.scatter(*data[key], marker=marker, s=140, edgecolor="k", zorder=3, gid=key,
                           label=label)
        ax.set_ylabel(data["y_name"])
    ax.set_xlabel(data["x_name"])
    ax.set_title(data.get("title", "slip probability over the designs"), fontsize="medium")
    ax.legend(fontsize="small", loc="best")
    return ax.figure


__all__ = ["plot_sensitivity", "plot_slip_map", "plot_time_distributions"]
