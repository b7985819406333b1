"""The stepping solver's launch from parts (``clutch_model = "parts"``,
docs/cvt-parts.md, eqs K1-K5): the right-hand side of
:mod:`cvtsim.model.launch` stepped as the paper steps the car, with an
explicit step of the added state, the engine's speed.

Each step evaluates the launch at its start and advances the vehicle speed
and distance by eqs 9 and 10, the tyre surface speed and the engine's speed
(and the energy integrals) by their rates times the step. The tyres' and
the clutch's changes are judged at each step's start, as the paper's solver
judges the slip: the car starts, the tyres slip, the clutch engages; the
tyres grip again and the clutch locks where a step's end passes them (the
lock at the end of the step in which the primary's speed reaches the
engine's). The run goes on from the lock with the paper's steps.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cvtsim.model import launch as eqs
from cvtsim.model.launch import DISTANCE, ENGINE, GRIP, REST, SLIDE, SPEED, STATE, SURFACE
from cvtsim.results.run import SlipSpan


class SteppedLaunch(NamedTuple):
    """A stepped launch: its steps (``time``, ``states`` ``(n, STATE)``,
    ``modes``, ``acceleration``), where it ended (``steps`` taken, the
    state), whether the clutch locked, the tyres sliding then (and since
    ``slide_from``, ``(t, s, v)``), and its finished slides."""

    time: np.ndarray
    states: np.ndarray
    modes: np.ndarray
    acceleration: np.ndarray
    steps: int
    locked: bool
    sliding: bool
    slide_from: tuple | None
    slides: list


def step_launch(model, dt: float, max_steps: int) -> SteppedLaunch:
    """Step the launch of ``model`` (one run) from rest until the clutch
    locks, the car stops again, or ``max_steps``."""
    m = model
    z = eqs.initial_state(m, 1).T  # (STATE, 1)
    engaged = z[ENGINE] >= eqs.constants(m).engagement_omega
    mode = np.array([REST])
    times, states, modes, accel = [], [], [], []
    slides, slide_from = [], None
    locked = False
    step = 0
    while step < max_steps:
        t = step * dt
        g = eqs.event_values(m, mode, engaged, z)
        if mode[0] == REST and g[eqs.START, 0] >= 0.0:
            mode = np.array([GRIP])
        if mode[0] == GRIP and g[eqs.ONSET, 0] > 0.0:
            mode = np.array([SLIDE])
            slide_from = (t, float(z[DISTANCE, 0]), float(z[SPEED, 0]))
        rates = eqs.launch_rates(m, mode, engaged, z)
        times.append(t)
        states.append(z[:, 0].copy())
        modes.append(int(mode[0]))
        accel.append(float(rates[SPEED, 0]))
        a = rates[SPEED]
        new = z + rates * dt  # (the explicit step; eq 10 for the distance below)
        new[DISTANCE] = z[DISTANCE] + z[SPEED] * dt + 0.5 * a * dt * dt
        step += 1
        if mode[0] != REST and new[SPEED, 0] < 0.0:  # the car stops again
            new[SPEED] = new[SURFACE] = 0.0
            mode = np.array([REST])
        if mode[0] == SLIDE and new[SURFACE, 0] <= new[SPEED, 0]:  # the tyres grip
            new[SURFACE] = new[SPEED]
            mode = np.array([GRIP])
            slides.append(SlipSpan(slide_from[0], step * dt, slide_from[1],
                                   float(new[DISTANCE, 0]), slide_from[2], float(new[SPEED, 0])))
            slide_from = None
        engaged = engaged | (new[ENGINE] >= eqs.constants(m).engagement_omega)
        z = new
        if mode[0] != REST and float(eqs.primary_speed(m, z[SURFACE, 0])) >= z[ENGINE, 0]:
            locked = True
            break
    times.append(step * dt)
    states.append(z[:, 0].copy())
    modes.append(int(mode[0]))
    accel.append(accel[-1] if accel else 0.0)
    return SteppedLaunch(np.array(times), np.array(states).reshape(-1, STATE), np.array(modes),
                         np.array(accel), step, locked, bool(mode[0] == SLIDE), slide_from,
                         slides)


__all__ = ["SteppedLaunch", "step_launch"]
