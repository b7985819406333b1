"""The exact solver's rare case of a gripping run that starts above its top
speed (a slide, whose eq 28 leaves drag out, carried the car past it): it
slows down, gripping, with ``dv/dt = a(v) < 0`` (eq 15) integrated by
scipy's ``solve_ivp`` (DOP853), one design at a time, phase by phase, to
where its front wheels lift if they do (eq 1's front axle load at zero: the
drag's moment at speed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.model import phases
from cvtsim.model.lift import grip_front_load
from cvtsim.model.limits import GOVERNOR, HOLD, RESISTANCE


@dataclass
class Decel:
    traversal: float | None
    speed_at_distance: float | None
    t_top: float | None
    s_top: float | None
    pieces: list  #: (phase, t0, t1, dense solution of (v, s))
    t_end: float
    s_end: float
    v_end: float
    lifted: bool = False  #: ended where the front wheels lift


def decel(model, t0, s0, v0, distance, max_time, acc, top, top_kind):
    """A gripping run from above its top speed (where the slide left it):
    ``dv/dt = a(v) < 0`` (eq 15) integrated with solve_ivp (DOP853) phase by
    phase down to the top speed (approached, for a root of eq 15; reached, at
    a phase change that holds it) or to the distance."""
    from scipy.integrate import solve_ivp  # noqa: PLC0415  (rare; kept off start-up)

    bounds = (0.0,) + tuple(float(b) for b in model.boundaries)
    phase = int(phases.phase_at(model, v0))
    y = np.array([v0, s0])
    t = t0
    traversal = speed = t_top = s_top = None
    lifted = False
    pieces = []
    while True:
        def rhs(_, z, p=phase):
            return [float(phases.grip(model, p, z[0], margin=False)), z[0]]

        def down(_, z, lo=bounds[phase]):
            return z[0] - lo

        def reach(_, z):
            return z[1] - distance

        def settle(_, z):
            return z[0] - top

        def lift(_, z, p=phase):
            return float(grip_front_load(model, p, z[0]))

        down.terminal, down.direction = True, -1
        reach.terminal, reach.direction = top_kind == RESISTANCE, 1
        settle.terminal, settle.direction = True, -1
        lift.terminal, lift.direction = True, -1
        events = [reach, down] + ([settle] if top_kind in (HOLD, GOVERNOR) else []) + [lift]
        sol = solve_ivp(rhs, (t, max_time), y, method="DOP853", rtol=acc.rtol,
                        atol=acc.atol, events=events, dense_output=True)
        t1 = float(sol.t[-1])
        pieces.append((phase, t, t1, sol.sol))
        if traversal is None and sol.t_events[0].size:
            traversal = float(sol.t_events[0][0])
            speed = float(sol.y_events[0][0][0])
        y = sol.y[:, -1].copy()
        if sol.t_events[-1].size:  # the front wheels lift: the run ends there
            lifted = True
            break
        if sol.status != 1 or (top_kind == RESISTANCE and traversal is not None):
            break
        if len(events) > 2 and sol.t_events[2].size:
            t_top, s_top = t1, float(sol.y_events[2][0][1])
            if traversal is None:
                traversal = t_top + (distance - s_top) / top
                speed = top
            break
        y = sol.y_events[1][0].copy()
        y[0] = bounds[phase]
        # Down to a phase boundary that eq 15 of the phase below pushes back
        # up to: the car is held there (the top speed, if the run's top is a
        # hold; a lower one it would have settled at first).
        if float(phases.grip(model, phase - 1, y[0], margin=False)) > 0.0:
            t_top, s_top = t1, float(y[1])
            if traversal is None:
                traversal = t_top + (distance - s_top) / y[0]
                speed = float(y[0])
            break
        phase -= 1
        t = t1
    return Decel(traversal, speed, t_top, s_top, pieces, float(t1), float(y[1]), float(y[0]),
                 lifted)


