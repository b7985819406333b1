"""The pulled car's right-hand side (vehicle speed, tyre surface speed,
distance) for a batch of designs, each with the hitch's pull ``R_hx + k s``
at its own distance, gripping or sliding in turn, and the event functions that
the batch pull (:mod:`.sled_batch`) locates on it: composed from
:func:`cvtsim.model.phases.grip` and :func:`cvtsim.model.phases.slide`."""

from __future__ import annotations

import numpy as np

from cvtsim.model import phases
from cvtsim.model.limits import slip_margin
from cvtsim.model.model import Model
from cvtsim.params.vehicle import Vehicle
from cvtsim.physics import resistance
from cvtsim.physics.cvt import OVERDRIVE

#: The tyres of a design in the batch sled pull: gripping, sliding (the surface
#: speed by eq 29), sliding with no sliding speed (the wheels follow the car),
#: sliding with the surface speed held on a CVT phase boundary, gripping with
#: the speed held on one.
GRIP, SLIDE, LOCKED, HELD, GRIP_HELD = 0, 1, 2, 3, 4


def sliding(mode):
    """Whether tyres in ``mode`` slide (held on a phase boundary or not): every
    mode but :data:`GRIP` and :data:`GRIP_HELD` (gripping tyres whose speed the
    governor, or a boundary, holds)."""
    return (mode != GRIP) & (mode != GRIP_HELD)


class Pull:
    """The designs still being pulled: their inputs (one entry a design where
    they vary), and their model at any distances, with the hitch's pull
    ``R_hx + k s`` there (:meth:`Model.with_hitch_force`)."""

    def __init__(self, vehicle: Vehicle, columns: dict):
        base = Model.of(vehicle, designs=columns)
        self.base = base
        self.pull0 = base.column("hitch_force_longitudinal").copy()
        self.growth = base.column("hitch_force_growth").copy()

    def keep(self, keep):
        self.pull0, self.growth = self.pull0[keep], self.growth[keep]
        self.base = self.base.take(keep)

    def pull(self, s, rows=None):
        f0, k = ((self.pull0, self.growth) if rows is None
                 else (self.pull0[rows], self.growth[rows]))
        return resistance.hitch_force(f0, k, s)

    def model(self, s, rows=None) -> Model:
        base = self.base if rows is None else self.base.take(rows)
        return base.with_hitch_force(self.pull(s, rows))


def _groups(key):
    """(index, key value) of each group of equal ``key``."""
    first = int(key[0]) if key.size else 0
    if key.size == 0 or (key == first).all():
        return [(slice(None), first)] if key.size else []
    return [(np.nonzero(key == p)[0], int(p)) for p in np.unique(key)]


def rates(m: Model, mode, y, out=None, q=None):
    """The pulled car's rates (vehicle speed, tyre surface speed, distance)
    at states ``y`` (shape (3, k)), each design gripping, sliding, sliding
    with no sliding speed, or sliding with its surface speed held at a phase
    boundary (``mode``; ``q``, the phase below the boundary, for those):
    :func:`phases.grip` and :func:`phases.slide`, both with the governor's
    hold (:func:`phases.governor_hold`)."""
    out = np.empty_like(y) if out is None else out
    v, u = y[0], y[1]
    x = np.maximum(v, 0.0)
    key = np.where(mode == GRIP, phases.phase_at(m, x), 10 * mode + phases.phase_at(m, u))
    if q is not None:  # gripping and sliding: the (surface) speed's phase is the step's
        key = np.where(mode == GRIP, q, np.where(mode == LOCKED, key, 10 * mode + q))
    for k, p in _groups(np.asarray(key, dtype=int)):
        sub = m if isinstance(k, slice) else m.take(k)
        if p < 10:
            a = phases.grip(sub, p, x[k], margin=False)
            out[0, k] = a
            out[1, k] = a
        elif p // 10 == GRIP_HELD:
            out[0, k] = 0.0
            out[1, k] = 0.0
        else:
            ph = p % 10
            a, rate = phases.slide(sub, ph, v[k], u[k])
            out[0, k] = a
            out[1, k] = (a if p // 10 == LOCKED else 0.0 if p // 10 == HELD
                         else phases.governor_hold(ph, rate))
    out[2] = v
    return out


def side_rate(m: Model, v, u, p, gripping):
    """The rate of the speed a boundary holds, in phase ``p`` (one a design):
    eq 15 where ``gripping`` (the governor holding the speed), else r times
    eq 29 at vehicle speed ``v`` and surface speed ``u`` with the governor's
    hold."""
    mode = np.where(gripping, GRIP, SLIDE)
    out = rates(m, mode, np.stack([v, u, np.zeros_like(v)]), q=np.asarray(p, dtype=int))
    return np.where(gripping, out[0], out[1])


def onset_margin(m: Model, v, mode=None, q=None):
    """The slip margin (:func:`cvtsim.model.limits.slip_margin`) that starts a
    slide in the pull: with gripping tyres at vehicle speeds ``v``, in the
    step's phase ``q`` for the designs whose ``mode`` is :data:`GRIP` (as
    their rates, :func:`rates`, take it), else in each speed's own; at the
    governed speed that of overdrive (the drive unheld)."""
    x = np.maximum(v, 0.0)
    phase = np.asarray(phases.phase_at(m, x), dtype=int)
    if q is not None:
        phase = np.where(mode == GRIP, q, phase)
    return slip_margin(m, x, np.minimum(phase, OVERDRIVE))
