"""The exact solver's sliding tyres (paper IV.D): the two-state system of
vehicle speed (eq 28 with mu_k) and tyre surface speed (r times eq 29),
distance alongside, integrated for many designs at once.

An explicit Runge-Kutta method of order 8 (DOP853, the vectorised event
driver of :mod:`cvtsim.solvers.events_driver`), each design with its own step
size, in pieces inside which the tyre surface speed keeps its
CVT phase (so the right-hand side is smooth in each): events located on the
method's continuous extension end a piece where the surface speed is back
down to the vehicle speed (grip), where it crosses a phase boundary, where
the governor releases the wheels, where the front wheels lift (eq 1's front
axle load at the sliding car's acceleration falls to zero: the run ends
there), and record the distance. The same reading
of the model also covers two rarer cases the stepping solver meets as a
chatter:

* wheels held at a phase boundary that eq 29 cannot cross (positive below,
  negative above it, e.g. a poor fixed-ratio CVT efficiency at the end of
  shifting), as the governor holds them;
* tyres sliding with no sliding speed (eq 15 above eq 28 but eq 29 slowing the
  wheels below the vehicle: the sliding drive is weaker than the gripping
  one in the clutching phase), the car at eq 28 with ``mu_k``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from cvtsim.model import phases
from cvtsim.model.limits import illinois, slip_margin
from cvtsim.physics.cvt import GOVERNED
from cvtsim.solvers.dop853 import dense
from cvtsim.solvers.events_driver import Event, integrate
from cvtsim.solvers.exact.rates import rates_at, sliding_rates, spin, surface_rate_at


def _step_cap(model, y, f, raw, q, bounds, held, locked, parked, acc):
    """The longest step each row may take so that no event can come and go
    within it: ``acc.max_step``, or, for a row sliding proper (neither held
    at a boundary, nor with no sliding speed, nor standing), up to
    ``acc.event_reach`` times the time each of its events would take to
    reach zero at its present rate: grip (the sliding speed), the surface
    speed's phase boundaries, the car at rest, and at the governor the
    release of the wheels (eq 29 there, whose rate is its slope in the
    vehicle speed times the car's acceleration). A slide settling slowly
    towards a steady state then takes long steps instead of thousands of
    ``max_step`` ones (a slide to max_time = 600 s took 11,842)."""
    cap = np.full(len(q), acc.max_step)
    free = ~held & ~locked & ~parked
    if not free.any():
        return cap
    r = np.nonzero(free)[0]
    # (every row free, as mostly: views, not copies)
    rows = slice(None) if r.size == len(q) else r
    v, w, qr, fv, fw = y[rows, 0], y[rows, 1], q[rows], f[rows, 0], f[rows, 1]
    dv, dw = np.abs(fv), np.abs(fw)
    below = qr < GOVERNED
    lo = bounds[r, np.minimum(qr, 4)]
    hi = bounds[r, np.minimum(qr + 1, 4)]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        reach = np.minimum.reduce([
            np.abs(w - v) / np.abs(fw - fv),  # grip
            np.where(below & (qr > 0), (w - lo) / dw, np.inf),  # down a phase
            np.where(below, (hi - w) / dw, np.inf),  # up a phase
            v / dv,  # to rest
        ])
        top = np.nonzero(~below)[0]
        if top.size:
            # The governor lets go where eq 29 at the governed speed turns
            # negative: its rate from a difference in the vehicle speed.
            k = r[top]
            step = 1e-6 * np.maximum(v[top], 1.0)
            slope = (surface_rate_at(model.take(k), v[top] + step, w[top], qr[top]) - raw[k]) / step
            reach[top] = np.minimum(reach[top], np.abs(raw[k]) / np.abs(slope * f[k, 0]))
    reach = np.where(np.isnan(reach), 0.0, reach)
    cap[rows] = np.maximum(acc.max_step, np.minimum(acc.event_reach * reach, acc.max_free_step))
    return cap


@dataclass
class SlipBatch:
    t_end: np.ndarray
    s_end: np.ndarray
    v_end: np.ndarray
    traversal: np.ndarray
    speed_at_distance: np.ndarray
    timed_out: np.ndarray
    steps: list | None  #: per row: (phase, t_old, h, x_end, y_old, F) of each step
    #: the slide ended where the front wheels lift (eq 1's front load at zero)
    lifted: np.ndarray | None = None
    w_end: np.ndarray | None = None  #: the tyre surface speed at the end [m/s]


def slide_batch(model, t0, s0, v0, distance, max_time, acc, record=False, ends_at_distance=None,
                w0=None):
    """:func:`_slide_batch`, quietly: a trial step that overflows is rejected
    (its error estimate is not finite), not reported."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _slide_batch(model, t0, s0, v0, distance, max_time, acc, record,
                            ends_at_distance, w0)


def _slide_batch(full, t0, s0, v0, distance, max_time, acc, record=False,
                 ends_at_distance=None, w0=None):
    """Integrate the sliding tyres of many designs at once from their onsets
    (t0, s0, v0) until they grip again (or max_time).

    An explicit Runge-Kutta method of order 8 (DOP853: scipy's coefficients,
    error estimate and step-size control, per ratio) with events located on
    its 7th-order continuous extension (:func:`cvtsim.solvers.events_driver.integrate`):
    the surface speed back down to the
    vehicle speed (grip), the surface speed crossing a phase boundary (the
    right-hand side then changes formula, so a step never straddles one), the
    governor releasing the wheels, and the distance (recorded, not terminal).
    The arrays hold only the designs still sliding. The rows of
    ``ends_at_distance`` (a mask, by row) stop at the step that covers the
    distance, as if timed out: their run is over there (their top speed is
    not reached in finite time), and what the slide does after it is no
    part of the run (a slide to ``max_time`` at the longest step would cost
    thousands of steps). The tyre surface speeds start at ``w0`` (by
    default the vehicle speeds: a slide's onset).
    """
    slide = _Slide(full, t0, s0, v0, distance, max_time, acc, record, ends_at_distance, w0)
    integrate(slide, slide.t_out.copy(), slide.y_out.copy(), slide.f0, max_time, acc.first_step,
              acc.rtol, acc.atol)
    return SlipBatch(slide.t_out, slide.y_out[:, 2].copy(), slide.y_out[:, 0].copy(),
                     slide.traversal, slide.v_dist, slide.timed, slide.steps, slide.lifted,
                     slide.y_out[:, 1].copy())


class _Slide:
    """The sliding tyres as a problem of :mod:`cvtsim.solvers.events_driver`:
    the results by row of the batch, and the state of the rows still sliding
    (compacted as rows finish) beside the driver's times, states and rates."""

    #: Its events, as an error names them (by their place in :meth:`events`).
    event_names = ("the slide's grip", "the slide's surface speed up a phase",
                   "the slide's surface speed down a phase", "the slide's release by the governor",
                   "the slide's held wheels let go below", "the slide's held wheels let go above",
                   "the slide's grip with no sliding speed", "the slide's wheels spinning up",
                   "the slide's car coming to rest", "the slide's front wheels lifting")

    def __init__(self, full, t0, s0, v0, distance, max_time, acc, record, ends_at_distance,
                 w0=None):
        m = len(full)
        bounds_all = full.bounds()
        # Results, by row of the batch.
        self.t_out = np.array(t0, dtype=float)
        w0 = v0 if w0 is None else w0
        self.y_out = np.stack([v0, np.minimum(w0, bounds_all[:, 4]), s0], axis=1).astype(float)
        self.traversal = np.full(m, np.nan)
        self.v_dist = np.full(m, np.nan)
        self.timed = np.zeros(m, dtype=bool)
        self.lifted = np.zeros(m, dtype=bool)
        self.steps = [[] for _ in range(m)] if record else None
        self.record, self.distance, self.max_time, self.acc = record, distance, max_time, acc
        # The state of the rows still sliding.
        self.bounds = bounds_all
        y = self.y_out
        self.q = q = np.asarray(full.phase(y[:, 1]), dtype=int).reshape(m)
        self.model = model = full
        self.held = np.zeros(m, dtype=bool)  # surface speed held at the boundary above phase q
        # The car standing, its tyres spinning: sliding friction that cannot move
        # it (eq 28 with mu_k <= 0 at rest) holds it at rest rather than driving
        # it backwards (the stepping solver's speed stops at zero too). At rest
        # eq 28 depends on nothing that changes, so the car stands for good.
        f, self.raw = rates_at(model, y.T, q)
        f = f.T  # (rows, 3), as y
        self.parked = parked = (y[:, 0] <= 0.0) & (f[:, 0] <= 0.0)
        f[parked, 0] = f[parked, 2] = 0.0
        # Where eq 29 would slow the wheels below the vehicle at the onset (the
        # sliding drive is weaker than the gripping one: in the clutching phase the
        # clutch locks, eq 24 gives way to eq 16 at the fixed-ratio efficiency),
        # the tyres grip and slip again at once: they slide with no sliding speed,
        # the car at eq 28 with mu_k (the limit of the stepping solver's
        # alternation), until eq 15 is back within eq 28 or eq 29 spins the wheels
        # up after all.
        # (Only at an onset: wheels that start ahead of the car, as a launch
        # from parts may leave them, slide proper.)
        self.locked = locked = (f[:, 1] < f[:, 0]) & (q != GOVERNED) & (y[:, 1] <= y[:, 0])
        if locked.any():
            f[locked, 1] = f[locked, 0]
        self.f0 = f
        # Eq 1's front axle load at the sliding car's acceleration, by row
        # still sliding (above zero where a slide begins: the gripping
        # stretch before it ended at the onset, where the car accelerated
        # harder, eq 28 with mu rather than mu_k, with its front wheels down).
        self.front = phases.front_load(model, y[:, 0], f[:, 0])
        self.reached = s0 >= distance
        self.ends = (np.zeros(m, dtype=bool) if ends_at_distance is None
                     else np.array(ends_at_distance, dtype=bool))
        self.gripped = self.lifting = None

    # -- the driver's hooks -----------------------------------------------------------
    def step_cap(self, t, y, f):
        return _step_cap(self.model, y, f, self.raw, self.q, self.bounds, self.held,
                         self.locked, self.parked, self.acc)

    def stage_rates(self):
        rates = sliding_rates(self.model, self.q, self.held, self.locked, self.parked)
        return lambda z, out: rates(z, out=out)[1]

    def extension_rates(self, rows):
        me = self.model if rows.size == len(self.q) else self.model.take(rows)
        return sliding_rates(me, self.q[rows], self.held[rows], self.locked[rows],
                             self.parked[rows])

    def events(self, step):
        a, taken = step.a, step.taken
        model, q, raw, raw1 = self.model, self.q, self.raw, step.end
        ya, y1a, f, f1 = step.ya, step.y1a, step.f, step.f1
        qa = q[taken]
        self.lo_b = lo_b = self.bounds[a, np.maximum(qa, 0)]
        self.hi_b = hi_b = self.bounds[a, np.minimum(qa + 1, 4)]
        gap0, gap1 = ya[:, 1] - ya[:, 0], y1a[:, 1] - y1a[:, 0]
        ha_, la_, pa_ = self.held[a], self.locked[a], self.parked[a]
        cross = np.zeros((len(a), 10), dtype=bool)
        # Grip: the surface speed back down to the vehicle speed (from a gap
        # of zero too: wheels that stop spinning up as soon as they start).
        cross[:, 0] = ~la_ & (((gap0 >= 0.0) & (gap1 < 0.0)) | ((gap0 > 0.0) & (gap1 == 0.0)))
        cross[:, 1] = ~ha_ & (qa < GOVERNED) & (ya[:, 1] < hi_b) & (y1a[:, 1] >= hi_b)
        cross[:, 2] = (~ha_ & (qa > 0) & (qa < GOVERNED) & (ya[:, 1] > lo_b)
                       & (y1a[:, 1] <= lo_b))
        cross[:, 3] = (qa == GOVERNED) & (raw[taken] > 0.0) & (raw1[taken] <= 0.0)
        # Held at a boundary: released when eq 29 of the phase below turns
        # negative there (down) or that of the phase above turns positive (up).
        below0 = below1 = above0 = above1 = np.zeros(len(a))
        if ha_.any():
            hr = np.nonzero(ha_)[0]
            gh, qh, bh = model.take(a[hr]), qa[hr], hi_b[hr]
            below0, below1 = np.zeros(len(a)), np.zeros(len(a))
            above0, above1 = np.zeros(len(a)), np.zeros(len(a))
            below0[hr] = surface_rate_at(gh, ya[hr, 0], bh, qh)
            below1[hr] = surface_rate_at(gh, y1a[hr, 0], bh, qh)
            above0[hr] = surface_rate_at(gh, ya[hr, 0], bh, qh + 1)
            above1[hr] = surface_rate_at(gh, y1a[hr, 0], bh, qh + 1)
            cross[hr, 4] = (below0[hr] > 0.0) & (below1[hr] <= 0.0)
            cross[hr, 5] = (above0[hr] <= 0.0) & (above1[hr] > 0.0)
        # Sliding with no sliding speed: ends where eq 15 is back within eq 28
        # (grip) or where eq 29 would spin the wheels up (sliding proper).
        margin0 = margin1 = spin0 = spin1 = np.zeros(len(a))
        if la_.any():
            lr = np.nonzero(la_)[0]
            margin0, margin1 = np.zeros(len(a)), np.zeros(len(a))
            margin0[lr] = slip_margin(model.take(a[lr]), ya[lr, 0], qa[lr])
            margin1[lr] = slip_margin(model.take(a[lr]), y1a[lr, 0], qa[lr])
            spin0, spin1 = raw[a] - f[a, 0], raw1[a] - f1[a, 0]
            cross[lr, 6] = (margin0[lr] > 0.0) & (margin1[lr] <= 0.0)
            cross[lr, 7] = (spin0[lr] <= 0.0) & (spin1[lr] > 0.0)
        # The car comes to rest (eq 28 with mu_k braking it: too little grip
        # against the resistances).
        cross[:, 8] = ~pa_ & (ya[:, 0] > 0.0) & (y1a[:, 0] <= 0.0)
        # The front wheels lift (eq 1's front load at the car's acceleration).
        self.front1 = front1 = phases.front_load(model, step.y1[:, 0], step.f1[:, 0])
        front0, front1 = self.front[taken], front1[taken]
        cross[:, 9] = (front0 > 0.0) & (front1 <= 0.0)
        distance = self.distance
        self.hit = ~self.reached[taken] & (ya[:, 2] < distance) & (y1a[:, 2] >= distance)
        need = self.hit | self.record
        # Events linear in the state are located on their own polynomial.
        events = [
            Event(cross[:, 0], gap0, gap1, linear=(1, 0)),
            Event(cross[:, 1], ya[:, 1] - hi_b, y1a[:, 1] - hi_b, linear=(1, None)),
            Event(cross[:, 2], ya[:, 1] - lo_b, y1a[:, 1] - lo_b, linear=(1, None)),
            Event(cross[:, 3], raw[a], raw1[a],
                  lambda z, r: rates_at(model.take(a[r]), z.T, qa[r])[1]),
            Event(cross[:, 4], below0, below1,
                  lambda z, r: surface_rate_at(model.take(a[r]), z[:, 0], hi_b[r], qa[r])),
            Event(cross[:, 5], above0, above1,
                  lambda z, r: surface_rate_at(model.take(a[r]), z[:, 0], hi_b[r], qa[r] + 1)),
            Event(cross[:, 6], margin0, margin1,
                  lambda z, r: slip_margin(model.take(a[r]), z[:, 0], qa[r])),
            Event(cross[:, 7], spin0, spin1, lambda z, r: spin(model.take(a[r]), z, qa[r])),
            Event(cross[:, 8], ya[:, 0], y1a[:, 0], linear=(0, None)),
            Event(cross[:, 9], front0, front1, lambda z, r: self._front_at(a[r], z)),
        ]
        return events, need

    def _front_at(self, rows, z):
        """Eq 1's front axle load of the rows ``rows`` (positions) at states
        ``z`` (shape (len(rows), 3)), with the sliding car's acceleration."""
        me = self.model.take(rows)
        out = sliding_rates(me, self.q[rows], self.held[rows], self.locked[rows],
                            self.parked[rows])(z.T)[0]
        return phases.front_load(me, z[:, 0], out[0])

    def located(self, step, x_end):
        """The distance, where a step covers it (recorded, not an event)."""
        r = np.nonzero(self.hit)[0]
        if r.size == 0:
            return
        ya, F, ha, a, distance = step.ya, step.F, step.ha, step.a, self.distance
        x = illinois(partial(dense, ya[r, 2] - distance, F[:, r, 2]),
                     ya[r, 2] - distance, step.y1a[r, 2] - distance)
        now = x <= x_end[r]
        rr = r[now]
        ra = step.rows[step.taken]
        self.traversal[ra[rr]] = step.t[a[rr]] + x[now] * ha[rr]
        self.v_dist[ra[rr]] = dense(ya[rr], F[:, rr], x[now])[:, 0]
        self.reached[a[rr]] = True

    def advance(self, step, x_end, which, y_next):
        a, taken = step.a, step.taken
        if which is None:
            self.raw[taken] = step.end[taken]
            self.front[taken] = self.front1[taken]
            return step.f1[taken]
        model, bounds, acc = self.model, self.bounds, self.acc
        ev = which >= 0  # (the rows whose rates change: their events, as located)
        qa, ha_, la_, pa_ = self.q[a], self.held[a], self.locked[a], self.parked[a]
        # Gripping again: the vehicle speed is the surface speed (to the
        # bit: wheels held at a boundary grip exactly on it).
        r = np.nonzero(which == 0)[0]
        y_next[r, 0] = y_next[r, 1]
        if self.record:
            ya, ra, F = step.ya, step.rows[taken], step.F
            for j in range(len(a)):
                self.steps[ra[j]].append((int(qa[j]) + int(ha_[j]), float(step.t[a[j]]),
                                          float(step.ha[j]), float(x_end[j]), ya[j].copy(),
                                          F[:, j].copy()))
        q_next = qa.copy()
        held_next = ha_.copy()
        up, down, release = which == 1, which == 2, which == 3
        q_next[up] += 1
        q_next[down] -= 1
        q_next[release] = GOVERNED - 1
        y_next[up, 1] = bounds[a[up], q_next[up]]
        y_next[down, 1] = bounds[a[down], q_next[down] + 1]
        y_next[release, 1] = bounds[a[release], 4]
        # A phase of no width (shift speed = governed speed: no overdrive) is
        # passed through at once.
        empty = up & (q_next < GOVERNED)
        while empty.any():
            r = np.nonzero(empty)[0]
            through = bounds[a[r], q_next[r] + 1] <= y_next[r, 1]
            q_next[r[through]] += 1
            empty[r[~through]] = False
            empty &= q_next < GOVERNED
        # A boundary the surface speed cannot cross (eq 29 jumps from positive
        # below it to negative above it, e.g. where the CVT efficiency drops):
        # the wheels are held there, as the governor holds them (the stepping
        # solver chatters across it).
        for moving, lower in ((up & (q_next < GOVERNED) & ~la_, q_next - 1),
                              (down & ~la_, q_next)):
            r = np.nonzero(moving)[0]
            if r.size == 0:
                continue
            gr, vr, br = model.take(a[r]), y_next[r, 0], y_next[r, 1]
            stuck = ((surface_rate_at(gr, vr, br, lower[r]) > 0.0)
                     & (surface_rate_at(gr, vr, br, lower[r] + 1) <= 0.0))
            q_next[r[stuck]] = lower[r[stuck]]
            held_next[r[stuck]] = True
        off_down, off_up = which == 4, which == 5
        held_next[off_down | off_up] = False
        q_next[off_up] += 1
        locked_next = la_ & (which != 7)
        parked_next = pa_.copy()
        stop = which == 8
        if stop.any():
            r = np.nonzero(stop)[0]
            y_next[r, 0] = 0.0
            at_rest = phases.slide(model.take(a[r]), 0, np.zeros(r.size), np.zeros(r.size))[0]
            parked_next[r] = at_rest <= 0.0
            locked_next[r] &= ~parked_next[r]
        # A phase change of a locked row changes eq 15, eq 28 and eq 29's
        # formulas: it may grip there (eq 15 within eq 28) or spin up at once.
        moved = locked_next & ((which == 1) | (which == 2))
        if moved.any():
            r = np.nonzero(moved)[0]
            gr = model.take(a[r])
            at = slip_margin(gr, y_next[r, 0], q_next[r]) <= 0.0
            which[r[at]] = 6
            spins = ~at & (spin(gr, y_next[r], q_next[r]) > 0.0)
            locked_next[r[spins]] = False
        # Back to no sliding speed while eq 15 still exceeds eq 28: the tyres
        # go on sliding (section IV.D), with no sliding speed, rather than
        # grip and slip again at once.
        r = np.nonzero(which == 0)[0]
        if r.size:
            vg = y_next[r, 0]
            gr = model.take(a[r])
            qv = np.asarray(phases.phase_at(gr, vg), dtype=int)
            on = np.nonzero(slip_margin(gr, vg, qv) > acc.regrip_margin)[0]
            if on.size:
                r = r[on]
                which[r] = -1
                y_next[r, 1] = y_next[r, 0]
                q_next[r] = qv[on]
                held_next[r] = False
                locked_next[r] = True
        self.q[a] = q_next
        self.held[a] = held_next
        self.locked[a] = locked_next
        self.parked[a] = parked_next
        f_next = step.f1[a].copy()
        self.raw[a] = step.end[a]
        r = np.nonzero(ev)[0]
        if r.size:
            mr = model if r.size == len(self.q) else model.take(a[r])
            out, self.raw[a[r]] = sliding_rates(mr, q_next[r], held_next[r],
                                                locked_next[r], parked_next[r])(y_next[r].T)
            f_next[r] = out.T
        self.front[a] = self.front1[a]
        if r.size:
            self.front[a[r]] = phases.front_load(mr, y_next[r, 0], f_next[r, 0])
        return f_next

    def done(self, step, which):
        a, taken, t = step.a, step.taken, step.t
        k = len(self.q)
        gripped = np.zeros(k, dtype=bool)
        lifting = np.zeros(k, dtype=bool)
        if which is not None:
            gripped[a] = (which == 0) | (which == 6)
            lifting[a] = which == 9  # (the run ends there)
        gone = gripped | lifting
        # A standing car whose wheels no longer change (held by the governor or
        # at a boundary, or with no sliding speed, or settled where eq 29 is
        # zero to within regrip_margin) or speed up (eq 29 of the surface
        # speed alone, at rest: they never come back down to grip) stands so
        # until max_time.
        if self.parked.any():
            still = self.parked[a] & ((self.q[a] == GOVERNED) | self.held[a] | self.locked[a]
                                      | (self.raw[a] > -self.acc.regrip_margin))
            t[a[still]] = self.max_time
        gone[taken] |= (t[taken] >= self.max_time) | (self.ends[taken] & self.reached[taken])
        self.gripped, self.lifting = gripped, lifting
        return gone

    def finish(self, positions, rows, t, y):
        self.t_out[rows] = t
        self.y_out[rows] = y
        self.lifted[rows] = self.lifting[positions]
        self.timed[rows] = ~self.gripped[positions] & ~self.lifting[positions]

    def keep(self, keep):
        self.bounds, self.q, self.raw = self.bounds[keep], self.q[keep], self.raw[keep]
        self.reached, self.ends, self.front = self.reached[keep], self.ends[keep], self.front[keep]
        self.held, self.locked, self.parked = self.held[keep], self.locked[keep], self.parked[keep]
        if keep.any():
            self.model = self.model.take(keep)
