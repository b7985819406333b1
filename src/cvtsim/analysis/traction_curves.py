"""Why a ratio slips: eq 15's power-limited acceleration over vehicle speed
for each gearbox ratio (gripping tyres, up to its top speed) against eq 28's
traction limit, computed here and drawn by :func:`cvtsim.viz.plots.plot_traction`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.model import limits, phases
from cvtsim.model.model import Model
from cvtsim.params.vehicle import Vehicle

#: Points per phase of each curve.
POINTS = 200


@dataclass(frozen=True)
class TractionCurve:
    """One ratio's curve: speeds [m/s] and eq 15 [m/s^2], NaN between phases;
    the slip onset (speed, eq 28 there) or None."""

    gearbox_ratio: float
    label: str | None
    speed: np.ndarray
    acceleration: np.ndarray
    onset_speed: float | None
    onset_acceleration: float | None


@dataclass(frozen=True)
class TractionCurves:
    """Eq 15 for each ratio and eq 28 over the speeds they reach."""

    curves: tuple[TractionCurve, ...]
    limit_speed: np.ndarray
    traction_limit: np.ndarray  #: eq 28 at ``limit_speed`` [m/s^2]

    def plot(self, ax=None):
        """Forward to :func:`cvtsim.viz.plots.plot_traction`."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.plot_traction(self, ax=ax)


def traction_curves(vehicle: Vehicle, ratios, labels=None) -> TractionCurves:
    """Eq 15 against eq 28 for each gearbox ratio of ``ratios``."""
    ratios = [float(r) for r in np.atleast_1d(ratios)]
    labels = [None] * len(ratios) if labels is None else list(labels)
    curves = []
    highest = 0.0
    for ratio, name in zip(ratios, labels):
        model = Model.of(vehicle, ratio)
        top, _, _ = limits.top_speed(model)
        highest = max(highest, top)
        bounds = (0.0,) + tuple(float(b) for b in model.boundaries)
        speeds, accel = [], []
        for index in range(4):
            lo, hi = bounds[index], min(bounds[index + 1], top)
            if hi <= lo:
                break
            v = np.linspace(lo, hi, POINTS)
            speeds += [v, [np.nan]]
            accel += [phases.grip(model, index, v, margin=False), [np.nan]]
        onset = limits.slip_onset(model)
        a_onset = None if onset is None else float(model.road(onset).traction_limit)
        curves.append(TractionCurve(
            ratio, name, np.concatenate(speeds) if speeds else np.zeros(0),
            np.concatenate(accel) if accel else np.zeros(0), onset, a_onset))
    v = np.linspace(0.0, highest, POINTS)
    limit = Model.of(vehicle, ratios[0]).road(v).traction_limit if ratios else np.zeros(0)
    return TractionCurves(tuple(curves), v, np.broadcast_to(limit, v.shape).copy())
