"""The figure of the CVT from its parts: the static shift curve (engine
speed against road speed at the vehicle's gearbox ratio) beside the paper's
model of the same CVT (its engagement and shift speeds). It draws a
:class:`cvtsim.analysis.cvt_curve.CvtCurve` (any object with its fields)
and computes nothing.

As :mod:`cvtsim.viz.plots`: an Agg-backed figure, never ``pyplot``; the
function takes ``ax=None`` or an Axes and returns the Axes it drew on; the
curves carry a ``gid``: ``"shift_curve"``, ``"shift_speed"`` (the mean),
``"paper_shift_speed"``, ``"engagement_speed"`` and ``"paper_engagement_speed"``.
"""

from __future__ import annotations

from cvtsim.viz.plots import new_axes


def plot_shift_curve(curve, ax=None):
    """The shift curve of ``curve`` (its rows' road speed and engine speed),
    the points where the belt would slip (eq B5) marked, and the engagement
    and shift speeds of the parts and of the paper's model as lines."""
    ax = new_axes() if ax is None else ax
    road = [row["road_speed"] for row in curve.rows]
    speed = [row["engine_speed_rpm"] for row in curve.rows]
    ax.plot(road, speed, "-o", color="tab:green", markersize=3, gid="shift_curve",
            label="shift curve from the parts (eq C3)")
    slips = [(v, n) for v, n, row in zip(road, speed, curve.rows) if row["belt_slips"]]
    if slips:
        ax.plot(*zip(*slips), "x", color="tab:red", gid="belt_slips",
                label="belt beyond its capacity (eq B5)")
    for value, gid, style, label in (
            (curve.shift_speed, "shift_speed", "--", "mean over the shift"),
            (curve.paper_shift_speed, "paper_shift_speed", ":", "paper's shift_speed"),
            (curve.engagement_speed, "engagement_speed", "--", "engagement at rest (eq P7)"),
            (curve.paper_engagement_speed, "paper_engagement_speed", ":",
             "paper's engagement_speed")):
        colour = "tab:blue" if "shift" in gid else "tab:orange"
        ax.axhline(value, linestyle=style, color=colour, linewidth=1, gid=gid,
                   label=f"{label}, {value:.0f} rpm")
    ax.set_xlabel(f"road speed at gearbox ratio {curve.gearbox_ratio:.4g} [m/s]")
    ax.set_ylabel("engine speed [rpm]")
    ax.set_title("The CVT's shift curve at full throttle")
    ax.set_xlim(left=0.0)
    ax.legend(fontsize="small", loc="lower right")
    return ax


__all__ = ["plot_shift_curve"]
