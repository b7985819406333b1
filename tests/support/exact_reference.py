"""A reference for the exact solver's sliding integration, for the tests:
the same two-state system of section IV.D integrated with scipy's
``solve_ivp`` (DOP853, its own events), one design at a time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from cvtsim.model import phases
from cvtsim.physics.cvt import GOVERNED


def _sliding_rhs(model, phase):
    """Vehicle and tyre-surface accelerations while sliding with the surface
    speed in ``phase``: eq 28 with mu_k, and r times eq 29."""
    def rates(v, vw):
        return phases.slide(model, phase, v, vw)

    return rates


@dataclass
class SlipRun:
    t_end: float
    s_end: float
    v_end: float
    traversal: float | None
    speed_at_distance: float | None
    pieces: list  #: (phase, t0, t1, dense solution or None for a locked piece)
    timed_out: bool


def slip_reference(model, t0, s0, v0, distance, max_time, acc):
    """Integrate the sliding tyres from the onset (t0, s0, v0) until they grip."""
    bounds = (0.0,) + tuple(float(x) for x in model.boundaries)
    vmax = bounds[4]
    phase = int(phases.phase_at(model, v0))
    y = np.array([v0, min(v0, vmax), s0])
    t = t0
    pieces = []
    traversal = speed = None
    while True:
        rates = _sliding_rhs(model, phase)
        if phase == GOVERNED:
            # The governor holds the wheels while eq 29 would speed them up.
            def rhs(_, z, rates=rates):
                av, aw = rates(z[0], vmax)
                return [av, 0.0, z[0]]

            def release(_, z, rates=rates):
                return rates(z[0], vmax)[1]

            release.terminal, release.direction = True, -1
            events = [release]
        else:
            def rhs(_, z, rates=rates):
                av, aw = rates(z[0], z[1])
                return [av, aw, z[0]]

            def down(_, z, lo=bounds[phase]):
                return z[1] - lo

            def up(_, z, hi=bounds[phase + 1]):
                return z[1] - hi

            down.terminal, down.direction = True, -1
            up.terminal, up.direction = True, 1
            events = [up] + ([down] if phase > 0 else [])

        def grip(_, z):
            return z[1] - z[0]

        def reach(_, z):
            return z[2] - distance

        grip.terminal, grip.direction = True, -1
        reach.terminal, reach.direction = False, 1
        events = [grip, reach] + events
        sol = solve_ivp(rhs, (t, max_time), y, method="DOP853", rtol=acc.rtol,
                        atol=acc.atol, events=events, dense_output=True)
        if traversal is None and sol.t_events[1].size:
            traversal = float(sol.t_events[1][0])
            speed = float(sol.y_events[1][0][0])
        t1 = float(sol.t[-1])
        pieces.append((phase, t, t1, sol.sol))
        y = sol.y[:, -1].copy()
        if sol.status != 1:  # max_time
            return SlipRun(t1, y[2], y[0], traversal, speed, pieces, True)
        if sol.t_events[0].size:
            y = sol.y_events[0][0].copy()
            return SlipRun(t1, y[2], y[0], traversal, speed, pieces, False)
        # A phase change of the surface speed.
        if phase == GOVERNED:
            phase, y[1] = GOVERNED - 1, vmax
        elif sol.t_events[2].size:
            phase += 1
            y = sol.y_events[2][0].copy()
            y[1] = bounds[phase]
        else:
            y = sol.y_events[3][0].copy()
            y[1] = bounds[phase]
            phase -= 1
        t = t1
