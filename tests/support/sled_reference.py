"""A reference for the sled pull, for the tests: the same model as the batch
pull (:mod:`cvtsim.analysis.events.pulling`) integrated one design at a time
by scipy's ``solve_ivp`` (RK45 at its own tolerances), gripping and sliding
in turn, the model rebuilt with the hitch force at the current distance at
every evaluation; the slip onset, the grip again, the stall and the top speed
are its own located events."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from cvtsim.analysis.events.pulling import DEFAULT_REGRIP, STALL_SPEED
from cvtsim.analysis.events.sled import SledPull
from cvtsim.model import phases
from cvtsim.model.model import INPUTS, Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.physics.cvt import OVERDRIVE


def _with_hitch(base: Model, pull: float) -> Model:
    """The one-run model ``base`` with the hitch's pull ``pull`` [N]: every
    parameter folded again by the model (grade force, eq 1's moment)."""
    values = {name: getattr(base, name) for name in INPUTS}
    values["hitch_force_longitudinal"] = float(pull)
    return Model(base.vehicle, values, None)


def _grip_accel(m, v):
    """Eq 15 with gripping tyres (the governor's hold in the governed phase)."""
    p = int(phases.phase_at(m, v))
    return float(phases.grip(m, p, v, margin=False)), p


def sled_pull(vehicle: Vehicle, gearbox_ratio: float | None = None,
              settings: RunSettings | None = None, *, rtol: float = 1e-8,
              atol: float = 1e-10) -> SledPull:
    """Pull a sled whose resistance grows with distance, ``R_hx + k s``, from
    rest until the car stalls (its speed back below :data:`STALL_SPEED`, or
    eq 15 not positive at rest) or ``settings.max_time``.

    Integrated by scipy's ``solve_ivp`` (RK45 at ``rtol``/``atol``), gripping
    (:func:`phases.grip`) and sliding (:func:`phases.slide`, with the
    governor's hold) in turn, the model rebuilt with the hitch force at the
    current distance at every evaluation; the slip onset (eq 15 above the
    traction limit), the grip again (surface speed back to the vehicle's),
    the stall and the top speed (the acceleration turning negative) are
    located events. Phase changes are not events: the
    step-size control resolves their kinks.
    """
    settings = settings or RunSettings()
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    base = Model.of(vehicle, ratio)
    f0, k = float(vehicle.hitch_force_longitudinal), float(vehicle.hitch_force_growth)
    t_end = settings.max_time

    def model_at(s):
        return _with_hitch(base, f0 + k * max(s, 0.0))

    def grip_rhs(t, y):
        a, _ = _grip_accel(model_at(y[2]), max(y[0], 0.0))
        return [a, a, y[0]]

    locked = [False]  # sliding with no sliding speed: the wheels follow the car

    def slide_rhs(t, y):
        m = model_at(y[2])
        p = int(phases.phase_at(m, y[1]))
        a, rate = phases.slide(m, p, y[0], y[1])
        rate = float(phases.governor_hold(p, float(rate)))
        return [float(a), float(a) if locked[0] else rate, y[0]]

    def onset(t, y):
        m = model_at(y[2])
        v = max(y[0], 0.0)
        p = int(phases.phase_at(m, v))
        return float(phases.grip(m, min(p, OVERDRIVE), v)[1])
    onset.terminal, onset.direction = True, 1

    def stall(t, y):
        return y[0] - STALL_SPEED
    stall.terminal, stall.direction = True, -1

    def regrip(t, y):
        return y[1] - y[0]
    regrip.terminal, regrip.direction = True, -1

    def settle(t, y):  # locked: eq 15 back within the limit
        return onset(t, y) - DEFAULT_REGRIP
    settle.terminal, settle.direction = True, -1

    # The top speed: where the car's acceleration turns negative (not an end).
    def grip_peak(t, y):
        return grip_rhs(t, y)[0]
    grip_peak.direction = -1

    def slide_peak(t, y):
        return slide_rhs(t, y)[0]
    slide_peak.direction = -1
    peaks = []

    ts, ss, vs, ws, slipping = [0.0], [0.0], [0.0], [0.0], [False]
    t, y, sliding, slid, stalled = 0.0, np.zeros(3), False, False, False
    message = ""
    m0 = model_at(0.0)
    if _grip_accel(m0, 0.0)[0] <= 0.0:
        stalled, message = True, "cannot start: eq 15 is not positive at rest against the pull"
    elif onset(0.0, y) > 0.0:
        sliding = True
        if float(phases.slide(m0, 0, 0.0, 0.0)[0]) <= 0.0:
            stalled = True
            message = "cannot start: the tyres spin at rest and their sliding grip cannot move the car"
    for _ in range(10_000):
        if stalled or t >= t_end:
            break
        events = ([settle if locked[0] else regrip, stall, slide_peak] if sliding
                  else [onset, stall, grip_peak])
        sol = solve_ivp(slide_rhs if sliding else grip_rhs, (t, t_end), y, events=events,
                        rtol=rtol, atol=atol, max_step=0.05)
        peaks.extend(np.asarray(sol.y_events[2]).reshape(-1, 3)[:, 0])
        ts.extend(sol.t[1:])
        ss.extend(sol.y[2, 1:])
        vs.extend(sol.y[0, 1:])
        ws.extend(sol.y[1, 1:])
        slipping.extend([sliding] * (sol.t.size - 1))
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status != 1:  # reached t_end (or failed)
            if sol.status < 0:
                message = f"the integrator failed: {sol.message}"
            break
        if sol.t_events[1].size:  # stall
            stalled = True
            break
        y[1] = y[0]
        if sliding and locked[0]:  # eq 15 back within the limit: grip
            sliding, locked[0] = False, False
        elif sliding:  # the surface speed back at the vehicle's
            sliding = onset(t, y) > DEFAULT_REGRIP
        else:  # slip onset
            sliding = True
        if sliding:
            locked[0] = False
            rhs = slide_rhs(t, y)
            # Eq 29 slowing the wheels below the car (the sliding drive weaker
            # than the gripping one): they slide with no sliding speed.
            locked[0] = rhs[1] < rhs[0]
        slid = slid or sliding
    s_final = float(y[2])
    if not message:
        message = (f"stalled after {s_final:.4g} m against {f0 + k * s_final:.1f} N"
                   if stalled else f"still moving at max_time = {t_end:.6g} s")
    series = {"time": np.asarray(ts), "distance": np.asarray(ss), "speed": np.asarray(vs),
              "wheel_speed": np.asarray(ws), "wheel_slip": np.asarray(slipping),
              "hitch_force": f0 + k * np.asarray(ss)}
    top = float(max(np.max(vs), max(peaks, default=0.0)))
    return SledPull(ratio, s_final, t, top, stalled, bool(slid or any(slipping)),
                    f0 + k * s_final, message, series)
