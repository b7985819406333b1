"""The right-hand side of the sliding tyres' system (eq 28 with mu_k for the
vehicle speed, r times eq 29 for the tyre surface speed, ds/dt = v), for
rows of designs each in its own CVT phase, composed from
:func:`cvtsim.model.phases.slide`; and the event functions that the integrator of
:mod:`.sliding` locates on it (eq 29 at a boundary, the wheels spinning up;
the slip margin is :func:`cvtsim.model.limits.slip_margin`)."""

from __future__ import annotations

import numpy as np

from cvtsim.model import phases
from cvtsim.physics.cvt import GOVERNED


def sliding_rates(model, q, held=None, locked=None, parked=None):
    """The right-hand side of the sliding system (eq 28 with mu_k, r times
    eq 29, ds/dt = v) for rows with tyre-surface phases ``q``, the surface
    speed held (rate zero) where ``held`` and moving with the vehicle speed
    where ``locked``, the car standing (vehicle speed and distance held)
    where ``parked``: a function ``rates(z, out=None) -> (out, raw)`` of
    states ``z`` (shape (3, n): vehicle speed, tyre surface speed, distance),
    with ``raw`` r times eq 29 itself (whose sign ends the governor's hold).
    Rows are taken phase by phase, so that each phase's formula is evaluated
    alone; the split is worked out once, for all the stages of a step."""
    first, last = int(q.min()), int(q.max())
    groups = None
    if first != last:
        groups = []
        for p in range(first, last + 1):
            k = np.nonzero(q == p)[0]
            if k.size:
                groups.append((k, model.take(k), p))
    held = held if held is not None and held.any() else None
    locked = locked if locked is not None and locked.any() else None
    parked = parked if parked is not None and parked.any() else None

    def rates(z, out=None):
        out = np.empty_like(z) if out is None else out
        if groups is None:
            raw = _slide_phase(model, z, first, out)
        else:
            raw = np.empty(z.shape[1])
            for k, sub, p in groups:
                part = np.empty((3, k.size))
                raw[k] = _slide_phase(sub, z[:, k], p, part)
                out[:, k] = part
        if held is not None:
            out[1, held] = 0.0
        if parked is not None:
            out[0, parked] = 0.0
            out[2, parked] = 0.0
        if locked is not None:
            out[1, locked] = out[0, locked]
        return out, raw

    return rates


def rates_at(model, z, q):
    """:func:`sliding_rates` at states ``z``, with nothing held or locked."""
    return sliding_rates(model, q)(z)


def _slide_phase(model, z, phase, out):
    """The sliding rates of rows with the surface speed in ``phase`` into
    ``out`` (eq 28 with mu_k, r times eq 29 held by the governor, ds/dt =
    v); returns r times eq 29 itself (whose sign ends the governor's hold)."""
    a, raw = phases.slide(model, phase, z[0], z[1])
    out[0] = a
    out[1] = 0.0 if phase == GOVERNED else raw
    out[2] = z[0]
    return raw


def spin(model, y, phase):
    """r eq 29 at the surface speed minus eq 28 with mu_k, at states ``y``
    (shape (n, 3)): whether sliding wheels at the vehicle speed would spin up."""
    out, raw = rates_at(model, y.T, phase)
    return raw - out[0]


def surface_rate_at(model, v, speed, phase):
    """r times eq 29 of ``phase`` with the surface speed at ``speed``."""
    z = np.stack([v, speed, np.zeros_like(v)])
    return rates_at(model, z, phase)[1]
