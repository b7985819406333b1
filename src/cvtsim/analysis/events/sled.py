"""The sled pull of one design (:func:`sled_pull`): a hitch that pulls
``R_hx + k s`` (``hitch_force_longitudinal`` and ``hitch_force_growth``),
until the car stalls: the batch pull (:mod:`.pulling`) of one design, its
motion sampled on the integrator's continuous extension."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.events.pulling import pull
from cvtsim.model import phases
from cvtsim.model.launch import launch_verdict
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Exportable, json_ready


@dataclass(frozen=True)
class SledPull(Exportable):
    """A pull against ``R_hx + k s`` until the car stalls: ``distance_pulled``
    [m] (where the speed fell to :data:`STALL_SPEED`, or 0 if it cannot
    start), the time it took, the highest speed, whether the tyres slid and
    the final pull [N]. ``stalled`` is False when ``max_time`` ran out first."""

    gearbox_ratio: float
    distance_pulled: float
    time: float
    top_speed: float
    stalled: bool
    wheel_slip: bool
    final_hitch_force: float
    message: str
    series: dict

    def summary(self) -> dict:
        return json_ready({
            "gearbox_ratio": self.gearbox_ratio, "distance_pulled": self.distance_pulled,
            "time": self.time, "top_speed": self.top_speed, "stalled": self.stalled,
            "wheel_slip": self.wheel_slip, "final_hitch_force": self.final_hitch_force,
            "message": self.message,
        })

    def json_data(self) -> dict:
        return self.summary()


def sled_pull(vehicle: Vehicle, gearbox_ratio: float | None = None,
              settings: RunSettings | None = None) -> SledPull:
    """Pull a sled whose resistance grows with distance, ``R_hx + k s``, from
    rest until the car stalls (its speed back below :data:`STALL_SPEED`, or
    eq 15 not positive at rest) or ``settings.max_time``: the batch pull
    (:func:`cvtsim.analysis.events.pulling.pull`) of this one design, with
    its time series (time, distance, speed, wheel speed, wheel slip and the
    hitch force, sampled within every step of the integrator). A pull with
    nothing to pull (no hitch force at rest, no growth) is refused at once
    (:func:`cvtsim.analysis.events.pulling.check_something_to_pull`)."""
    settings = settings or RunSettings()
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    pulled = pull(vehicle, [ratio], settings, record=True, sled=True)
    p = {k: v[0] for k, v in pulled.figures.items() if k not in ("inputs", "settings")}
    f0, k = float(vehicle.hitch_force_longitudinal), float(vehicle.hitch_force_growth)
    s_final, t_final = float(p["distance_pulled"]), float(p["time"])
    stalled, slid = bool(p["stalled"]), bool(p["wheel_slip"])
    samples = pulled.samples[0] or [(0.0, 0.0, 0.0, 0.0, False)]
    ts, ss, vs, ws, slipping = (np.asarray(c) for c in zip(*samples))
    if p["cannot_start"]:
        message = _cannot_start(vehicle, ratio)
    else:
        message = _after_start(s_final, f0 + k * s_final, stalled, p["front_lift"], settings)
        if vehicle.clutch_model == "parts":  # why the clutch's launch starts it
            message = f"{launch_verdict(Model.of(vehicle, ratio))}; {message}"
    series = {"time": ts.astype(float), "distance": ss.astype(float),
              "speed": vs.astype(float), "wheel_speed": ws.astype(float),
              "wheel_slip": slipping.astype(bool), "hitch_force": f0 + k * ss.astype(float)}
    return SledPull(ratio, s_final, t_final, float(p["top_speed"]), stalled, slid,
                    float(p["final_hitch_force"]), message, series)


def _after_start(distance, force, stalled, lifted, settings) -> str:
    """How a pull that started ends."""
    if stalled:
        return f"stalled after {distance:.4g} m against {force:.1f} N"
    if lifted:
        return (f"the front wheels lift after {distance:.4g} m against {force:.1f} N "
                "(eq 1's front axle load falls to zero)")
    return f"still moving at max_time = {settings.max_time:.6g} s"


def _cannot_start(vehicle, ratio) -> str:
    """Why the car does not move off against the pull."""
    m = Model.of(vehicle, ratio)
    if vehicle.clutch_model == "parts":
        return launch_verdict(m)
    if float(phases.grip(m, 0, 0.0, margin=False)) <= 0.0:
        return "cannot start: eq 15 is not positive at rest against the pull"
    return "cannot start: the tyres spin at rest and their sliding grip cannot move the car"


__all__ = ["SledPull", "sled_pull"]
