"""The coast after the lift as a coast-down test: the vehicle's coast model,
a log's coast stretch prepared for the fit, its residuals and its figures.

With the clutch out (the engine back at idle, the centrifugal clutch open)
the car slows on its road load alone (:func:`cvtsim.physics.dynamics.coast_speed`):

    M_eff dv/dt = -(f_r M g cos(theta) + M g sin(theta) + R_hx + 1/2 rho C_D A v^2),

eqs 11 and 12 with eq 1's grade and hitch terms. ``M_eff`` counts the parts
still turning with the wheels: the wheels and axles (I_w), the driveshaft
(I_d, at N_f) and the secondary pulley with the gearbox (I_t, at N_gearbox
N_f), as :func:`cvtsim.physics.dynamics.shaft_inertia` charges them; not the
engine and the primary pulley (I_e), which the open clutch leaves at idle.

The constant part of the deceleration is rolling resistance (and the
grade), the part growing with v^2 is drag: a coast over a wide range of
speeds tells them apart, a short one cannot (:func:`coast_warning`).

Each coast's speed at its start is fitted too (one value a coast, from the
logged speed there), so that a noisy first sample does not bias the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.calibration.channels import PreparedChannel, estimate_noise
from cvtsim.constants import road_speed_from_wheel_rpm, wheel_rpm_from_road_speed
from cvtsim.errors import FitError
from cvtsim.io.logs import Log
from cvtsim.params.vehicle import Vehicle
from cvtsim.physics.dynamics import coast_speed, effective_mass, shaft_inertia
from cvtsim.physics.resistance import aerodynamic_drag, grade_resistance, rolling_resistance

#: The inputs of the road load: freeing one of them turns the coast on by default.
ROAD_LOAD_INPUTS = ("rolling_resistance_coefficient", "drag_coefficient", "frontal_area")
#: The channels a coast is compared on (the speed, the wheel speed).
COAST_CHANNELS = ("speed", "wheel_speed_rpm")
#: A coast's fitted initial speed lies within this of the logged one [m/s].
INITIAL_SPEED_RANGE = 2.0
#: The logged speed at a coast's start: the straight line through the
#: samples over this long from it, at the start [s].
INITIAL_SPAN = 0.5
#: A coast too short to tell rolling resistance from drag: the standard
#: error of either is above this fraction of its value, so that its
#: two-standard-error interval spans a factor of three (0.5 to 1.5 times
#: it): the coast then tells the order of the value, no more. (Their
#: correlation is no test: the constant and the v^2 deceleration are both
#: positive over any coast, so it is beyond 0.93 even on a coast from 16 to
#: 2 m/s that gives both to 1 %.)
COAST_RELATIVE_ERROR = 0.25


def coast_terms(vehicle: Vehicle) -> tuple[float, float, float]:
    """``(F_0 [N], c [kg/m], M_eff [kg])`` of the vehicle's coast: the road
    load that does not change with speed (eq 12 on the grade, the grade
    force, the hitch's R_hx), eq 11's D_A / V^2, and the mass with the parts
    still turning with the wheels (``overall_ratio`` 0: not the engine and
    primary, left behind the open clutch)."""
    if vehicle.hitch_force_growth != 0.0:
        raise FitError("hitch_force_growth", vehicle.hitch_force_growth,
                       "the coast-down model takes a constant hitch force: must be 0 to use the coast")
    weight = vehicle.weight
    resistance = (rolling_resistance(weight, vehicle.rolling_resistance_coefficient, vehicle.grade)
                  + grade_resistance(weight, vehicle.grade) + vehicle.hitch_force_longitudinal)
    drag_factor = aerodynamic_drag(1.0, vehicle.air_density, vehicle.drag_coefficient,
                                   vehicle.frontal_area)
    inertia = shaft_inertia(vehicle.gearbox_ratio, vehicle.transmission_inertia,
                            vehicle.wheel_inertia, vehicle.driveshaft_inertia,
                            vehicle.final_drive_ratio)
    return (float(resistance), float(drag_factor),
            float(effective_mass(vehicle.mass, inertia, vehicle.tyre_radius)))


def vehicle_coast_speed(vehicle: Vehicle, elapsed, initial_speed):
    """The vehicle's speed [m/s] ``elapsed`` seconds into a coast from
    ``initial_speed`` [m/s] (:func:`coast_terms`, :func:`~cvtsim.physics.dynamics.coast_speed`)."""
    resistance, drag_factor, mass = coast_terms(vehicle)
    return coast_speed(elapsed, initial_speed, resistance, drag_factor, mass)


@dataclass(frozen=True)
class PreparedCoast:
    """A log's coast stretch: its speed channels' samples in it, each with
    the noise of that channel in the pull, and the logged speed at its start."""

    source: str
    start: float  #: [s, the log's clock]
    end: float  #: [s, the log's clock]
    channels: tuple  #: PreparedChannel each (speed, wheel_speed_rpm)
    initial_speed: float  #: the logged speed at the start [m/s]

    @property
    def samples(self) -> int:
        return sum(len(ch.values) for ch in self.channels)

    def model(self, channel: PreparedChannel, vehicle: Vehicle, initial_speed: float) -> np.ndarray:
        """The coast model's value of ``channel`` at its samples."""
        v = vehicle_coast_speed(vehicle, channel.time - self.start, initial_speed)
        if channel.name == "wheel_speed_rpm":
            return wheel_rpm_from_road_speed(v, vehicle.tyre_radius)
        return v

    def residuals(self, vehicle: Vehicle, initial_speed: float) -> np.ndarray:
        """Log less model over the noise, channel after channel."""
        return np.concatenate([(ch.values - self.model(ch, vehicle, initial_speed)) / ch.sigma
                               for ch in self.channels])


def log_coast(log: Log) -> tuple | None:
    """The coast ``(start, end)`` after the run's lift, or None."""
    pull = log.run_pull
    return None if pull is None else pull.coast


def coast_choice(given, logs, free) -> bool | str:
    """Whether the fit uses the coasts: ``given`` (True, False or "only"),
    else where a run has a coast and a road-load input is free. A run
    without a coast where one is asked for is refused, naming it."""
    if given is None:
        return any(n in ROAD_LOAD_INPUTS for n in free) and \
            any(log_coast(log) is not None for log in logs)
    if given not in (True, False, "only"):
        raise FitError("use_coast", given, "must be True, False or 'only' (the coasts alone)")
    if given:
        for log in logs:
            if log_coast(log) is None:
                pull = log.run_pull
                why = ("its run is given by a window" if pull is None else
                       f"pull {log.pull + 1} is cut by the end of the log" if not pull.complete else
                       f"no coast follows the lift of pull {log.pull + 1}")
                raise FitError("use_coast", given, f"{log.source}: {why} (cvtsim log LOG lists "
                               "each pull's coast); fit without the coast (--no-use-coast)")
    return given


def prepare_coast(log: Log, channels, noise: dict, pull_channels, tyre_radius: float
                  ) -> PreparedCoast | None:
    """The coast after the run's lift on the speed channels among
    ``channels`` (None without a coast or such a channel), each weighted by
    its noise in the pull (``pull_channels``; else given in ``noise`` or
    estimated over the coast)."""
    found = log_coast(log)
    if found is None:
        return None
    start, end = found
    sigmas = {ch.name: ch.sigma for ch in pull_channels}
    out = []
    for name in COAST_CHANNELS:
        if name not in channels or not log.has(name):
            continue
        t, v = log.time(name), log.values(name)
        keep = (t >= start) & (t <= end)
        if keep.sum() < 2:
            continue
        sigma = noise.get(name, sigmas.get(name))
        if sigma is None:
            sigma = estimate_noise(t[keep], v[keep], log.quantum.get(name, 0.0))
        out.append(PreparedChannel(name, t[keep], v[keep], float(sigma)))
    if not out:
        return None
    first = out[0]
    near = first.time <= start + INITIAL_SPAN
    level = float(first.values[0])
    if near.sum() >= 3:
        level = float(np.polyval(np.polyfit(first.time[near] - start, first.values[near], 1), 0.0))
    if first.name == "wheel_speed_rpm":
        level = float(road_speed_from_wheel_rpm(level, tyre_radius))
    return PreparedCoast(log.source, float(start), float(end), tuple(out), level)


def initial_speed_bounds(coast: PreparedCoast) -> tuple[float, float]:
    """Where a coast's fitted initial speed may lie [m/s]."""
    return (max(coast.initial_speed - INITIAL_SPEED_RANGE, 0.1),
            coast.initial_speed + INITIAL_SPEED_RANGE)


def mean_deceleration(t, v) -> float | None:
    """The slope of the straight line through speed samples, less [m/s^2]."""
    if len(t) < 2 or np.ptp(t) <= 0:
        return None
    return -float(np.polyfit(t, v, 1)[0])


def coast_overlay(coast: PreparedCoast, vehicle: Vehicle, initial_speed: float,
                  run_start: float) -> dict:
    """A coast against the model: the logged speed (the wheel speed times
    the tyre radius without a speed) and the model's at its samples and on
    a fine grid, times since the run's start [s]; the speeds at its ends,
    and the mean deceleration of each."""
    ch = coast.channels[0]
    measured = ch.values if ch.name == "speed" else road_speed_from_wheel_rpm(ch.values,
                                                                              vehicle.tyre_radius)
    at = vehicle_coast_speed(vehicle, ch.time - coast.start, initial_speed)
    grid = np.linspace(coast.start, coast.end, 200)
    model = vehicle_coast_speed(vehicle, grid - coast.start, initial_speed)
    e = measured - at
    return {"start": coast.start - run_start, "end": coast.end - run_start,
            "time": ch.time - run_start, "speed": measured, "at_samples": at,
            "simulated_time": grid - run_start, "simulated_speed": model,
            "speed_source": ch.name, "initial_speed": float(initial_speed),
            "final_speed": float(model[-1]), "samples": coast.samples,
            "rms_speed_error": float(math.sqrt(np.mean(e * e))),
            "measured_deceleration": mean_deceleration(ch.time, measured),
            "simulated_deceleration": mean_deceleration(ch.time, at)}


def coast_figures(overlay: dict) -> dict:
    """A coast overlay's figures for JSON (no series)."""
    return {k: overlay[k] for k in ("start", "end", "speed_source", "initial_speed", "final_speed",
                                    "samples", "rms_speed_error", "measured_deceleration",
                                    "simulated_deceleration")}


def coast_line(overlay: dict) -> str:
    """One line of text: the coast's stretch, speeds and decelerations."""
    def num(x):
        return "-" if x is None else f"{x:.3f}"
    return (f"coast from {overlay['start']:.2f} s to {overlay['end']:.2f} s after the start, "
            f"{overlay['initial_speed']:.1f} to {overlay['final_speed']:.1f} m/s: mean "
            f"deceleration log {num(overlay['measured_deceleration'])}, model "
            f"{num(overlay['simulated_deceleration'])} m/s^2; RMS speed error "
            f"{overlay['rms_speed_error']:.3g} m/s")


def drag_area(free, values, standard_errors, covariance, vehicle: Vehicle) -> tuple | None:
    """``(C_D A [m^2], its standard error)`` where the drag coefficient or
    the frontal area is free (None otherwise): the product of the fitted
    and fixed values, its error from the free ones' covariance (plain units)."""
    if not any(n in free for n in ("drag_coefficient", "frontal_area")):
        return None
    value = {"drag_coefficient": vehicle.drag_coefficient, "frontal_area": vehicle.frontal_area}
    value.update({n: v for n, v in zip(free, values) if n in value})
    other = {"drag_coefficient": value["frontal_area"], "frontal_area": value["drag_coefficient"]}
    grad = np.array([other.get(n, 0.0) for n in free])
    if any(math.isinf(e) for n, e in zip(free, standard_errors) if n in other):
        return value["drag_coefficient"] * value["frontal_area"], math.inf
    variance = float(grad @ covariance @ grad)
    return value["drag_coefficient"] * value["frontal_area"], math.sqrt(max(variance, 0.0))


def coast_warning(free, values, standard_errors, correlation, area, overlays) -> str | None:
    """One line where the coasts are too short to tell rolling resistance
    from drag (rolling resistance and a drag input free): the standard error
    of either is above :data:`COAST_RELATIVE_ERROR` of its value."""
    if "rolling_resistance_coefficient" not in free or area is None or not overlays:
        return None
    i = free.index("rolling_resistance_coefficient")
    j = free.index("drag_coefficient" if "drag_coefficient" in free else "frontal_area")
    relative = {"rolling resistance": standard_errors[i] / abs(values[i]) if values[i] else math.inf,
                "drag area": area[1] / area[0] if area[0] else math.inf}
    why = [f"the {k}'s standard error is " + (f"{r:.0%} of it" if r < 10 else "over ten times it")
           for k, r in relative.items() if r > COAST_RELATIVE_ERROR]
    if not why:
        return None
    top = max(o["initial_speed"] for o in overlays)
    low = min(o["final_speed"] for o in overlays)
    which = "coast" if len(overlays) == 1 else "coasts"
    return (f"the {which} from {top:.1f} to {low:.1f} m/s {'is' if len(overlays) == 1 else 'are'} "
            f"too short to tell rolling resistance from drag: {' and '.join(why)} (correlation "
            f"{float(correlation[i, j]):+.3f}); a coast from a higher speed down to a lower one "
            "separates the constant deceleration from the one growing with v^2, or fix one of them")


def road_load_pair(free, i: int, j: int) -> bool:
    """Whether inputs ``i`` and ``j`` of ``free`` are rolling resistance and
    a drag input, which a coast tells apart however they correlate."""
    pair = {free[i], free[j]}
    return "rolling_resistance_coefficient" in pair and bool(pair & {"drag_coefficient", "frontal_area"})
