"""Synthetic logs of a session as a team's logger writes it: the engine
idling for tens of seconds, a short roll, pulls that end where the driver
lifts, a coast with the clutch out, braking to rest, a GPS that has a fix,
never gets one or gets one mid-log; to test the pull finder, the channels'
trust and the fit against known inputs and known pulls.

A session is a plan of steps, each a tuple:

- ``("idle", seconds)``: at rest, the engine at the vehicle's idle;
- ``("roll", seconds, top speed [m/s])``: a roll at walking pace (the
  driver eases the clutch in and stands again), the engine just off idle;
- ``("pull", seconds to the lift, seconds of coast)``: full throttle from
  rest (the model's run, by the stepping solver at a fine step), then the
  lift: the engine falls to idle (time constant :data:`LIFT_TIME_CONSTANT`),
  the car coasts on its road load alone (rolling resistance, eq 12, and
  drag, eq 11, on its mass and the parts turning with the wheels:
  :func:`~cvtsim.analysis.calibration.coast.vehicle_coast_speed`, the
  model the fit uses) for the coast's seconds, then brakes to rest at
  :data:`BRAKING`. A coast of ``None`` ends the log at the lift (a pull cut
  by the end of the log).

The samples are noised and quantised as :mod:`~cvtsim.analysis.calibration.synthetic`'s
are, and written by its :func:`~cvtsim.analysis.calibration.synthetic.format_log`.

>>> from cvtsim.io.vehiclefile import reference_vehicle
>>> s = session_samples(reference_vehicle(), [("idle", 3.0), ("pull", 2.0, 1.0), ("idle", 2.0)])
>>> [(round(a, 3), round(b, 3)) for a, b in s["pulls"]]
[(3.0, 5.0)]
"""

from __future__ import annotations

import numpy as np

from cvtsim.analysis.calibration.coast import vehicle_coast_speed
from cvtsim.analysis.calibration.synthetic import DEFAULT_NOISE, DEFAULT_QUANTUM
from cvtsim.constants import wheel_rpm_from_road_speed
from cvtsim.params.vehicle import RunSettings, Vehicle

#: The engine falls to idle after the lift with this time constant [s].
LIFT_TIME_CONSTANT = 0.15
#: Braking to rest after a coast [m/s^2].
BRAKING = 4.0
#: The fine step the session is built on [s].
FINE_STEP = 1e-3


def _coast(vehicle: Vehicle, v0: float, seconds: float) -> np.ndarray:
    """The coasting speed on the fine grid: the coast-down model the fit uses
    (:func:`~cvtsim.analysis.calibration.coast.vehicle_coast_speed`)."""
    return vehicle_coast_speed(vehicle, np.arange(int(round(seconds / FINE_STEP))) * FINE_STEP, v0)


def _truth(vehicle: Vehicle, plan) -> dict:
    """The true speed, wheel speed, engine speed on the fine grid, and the
    pulls, coasts and rolls (start, end) [s]."""
    from cvtsim.simulate import simulate  # noqa: PLC0415

    v, w, n = [], [], []
    pulls, coasts, rolls = [], [], []
    idle = vehicle.idle_speed
    now = 0.0
    for step in plan:
        kind, seconds = step[0], float(step[1])
        k = int(round(seconds / FINE_STEP))
        if kind == "idle":
            v.append(np.zeros(k)), w.append(np.zeros(k)), n.append(np.full(k, idle))
        elif kind == "roll":
            s = np.arange(k) / k
            bump = step[2] * np.sin(np.pi * s) ** 2
            v.append(bump), w.append(bump), n.append(idle + 250.0 * np.sin(np.pi * s))
            rolls.append((now, now + seconds))
        elif kind == "pull":
            run = simulate(vehicle, settings=RunSettings(distance=1e5, max_time=seconds,
                                                         time_step=2.5e-4), solver="stepping")
            st = run.series["time"]
            fine = np.arange(k) * FINE_STEP
            for out, name in ((v, "speed"), (w, "wheel_speed"), (n, "engine_speed")):
                out.append(np.interp(fine, st, run.series[name]))
            lift = now + seconds
            pulls.append((now, lift))
            coast = step[2]
            if coast is None:
                now += seconds
                break
            v_lift = float(np.interp(seconds, st, run.series["speed"]))
            n_lift = float(np.interp(seconds, st, run.series["engine_speed"]))
            coasting = _coast(vehicle, v_lift, coast)
            v_end = coasting[-1] if len(coasting) else v_lift
            steps = np.arange(1, int(v_end / BRAKING / FINE_STEP) + 2)
            braking = np.maximum(v_end - BRAKING * FINE_STEP * steps, 0.0)
            after = np.r_[coasting, braking]
            since = np.arange(len(after)) * FINE_STEP
            v.append(after), w.append(after)
            n.append(idle + (n_lift - idle) * np.exp(-since / LIFT_TIME_CONSTANT))
            coasts.append((lift, lift + coast))
            seconds += len(after) * FINE_STEP
        else:
            raise ValueError(f"step {step!r}: the steps are 'idle', 'roll' and 'pull'")
        now += seconds
    return {"speed": np.concatenate(v), "wheel": np.concatenate(w), "engine": np.concatenate(n),
            "pulls": pulls, "coasts": coasts, "rolls": rolls}


def session_samples(vehicle: Vehicle, plan, *, rate: float = 50.0, gps: str = "fix",
                    gps_fix_time: float | None = None, status: bool = True,
                    noise: dict | None = None, quantum: dict | None = None,
                    seed: int = 0) -> dict:
    """The samples of a session's log (``{"time": [s], channel: values,
    "pulls": [(start, lift)], "coasts": [(start, end)], "rolls": [...]}``),
    every channel at ``rate`` [Hz] (``format_log``'s ``rates`` thins them).

    ``gps`` is ``"fix"`` (a fix throughout), ``"never"`` (no fix: the speed
    reads 0.0) or ``"later"`` (a fix from ``gps_fix_time``, 0.0 before);
    ``status`` adds the GPS's ``gps_quality`` and ``gps_satellites``.
    """
    rng = np.random.default_rng(seed)
    noise = DEFAULT_NOISE if noise is None else noise
    quantum = DEFAULT_QUANTUM if quantum is None else quantum
    truth = _truth(vehicle, plan)
    fine_t = np.arange(len(truth["speed"])) * FINE_STEP
    offset = float(rng.uniform(0, 1.0 / rate))
    t = np.arange(offset, fine_t[-1], 1.0 / rate)
    speed = np.interp(t, fine_t, truth["speed"])
    wheel = wheel_rpm_from_road_speed(np.interp(t, fine_t, truth["wheel"]), vehicle.tyre_radius)
    engine = np.interp(t, fine_t, truth["engine"])

    def noised(name, values):
        values = values + rng.normal(0.0, noise.get(name, 0.0), len(t))
        step = quantum.get(name, 0.0)
        return np.maximum(np.round(values / step) * step if step else values, 0.0)

    out = {"time": t, "pulls": truth["pulls"], "coasts": truth["coasts"], "rolls": truth["rolls"],
           "engine_speed_rpm": noised("engine_speed_rpm", engine),
           "wheel_speed_rpm": np.where(wheel > 0, noised("wheel_speed_rpm", wheel), 0.0)}
    has_fix = np.full(len(t), gps == "fix")
    if gps == "later":
        has_fix = t >= gps_fix_time
    elif gps not in ("fix", "never"):
        raise ValueError(f"gps = {gps!r}: must be 'fix', 'never' or 'later'")
    out["speed"] = np.where(has_fix, noised("speed", speed), 0.0)
    # an accelerometer filtered over 40 ms, as synthetic_samples' is
    ahead = np.interp(t + 0.02, fine_t, truth["speed"])
    behind = np.interp(t - 0.02, fine_t, truth["speed"])
    out["acceleration"] = (ahead - behind) / 0.04 + rng.normal(0.0, noise.get("acceleration", 0.0),
                                                                 len(t))
    if status:
        out["gps_quality"] = np.where(has_fix, 1.0, 0.0)
        out["gps_satellites"] = np.where(has_fix, 9.0, 0.0)
    return out
