"""The sled pull as a problem of the vectorised DOP853 event driver
(:func:`cvtsim.solvers.events_driver.integrate`): a batch of designs pulled
from rest against ``R_hx + k s``, each with its own step and its own pull,
gripping, sliding and held on CVT phase boundaries in turn (the right-hand
side of :mod:`.pull_rates`), until each stalls, covers a distance or runs out
of time (:func:`pull`)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cvtsim.analysis.events.pull_rates import (
    GRIP,
    GRIP_HELD,
    HELD,
    LOCKED,
    SLIDE,
    Pull,
    onset_margin,
    rates,
    side_rate,
    sliding,
)
from cvtsim.errors import ParameterError
from cvtsim.model import phases
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.limits import illinois
from cvtsim.model.model import Model
from cvtsim.params.checks import check_settings, check_vehicle
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import designs_of, warn_paper_traction
from cvtsim.solvers.events_driver import Event, integrate
from cvtsim.solvers.exact.launch import launch_batch

#: Below this speed [m/s] a sled pull has stalled (the car's speed back to zero:
#: as the pull grows the car creeps to a stop only asymptotically).
STALL_SPEED = 1e-3
#: Eq 15 must be this far back within the traction limit for sliding tyres to
#: grip again [m/s^2] (the exact solver's margin).
DEFAULT_REGRIP = DEFAULT_ACCURACY.regrip_margin

#: The batch sled pull's integration (DOP853, each design with its own step):
#: relative and absolute tolerances on (speed, surface speed, distance), the
#: first and the longest step [s].
BATCH_RTOL = 1e-9
BATCH_ATOL = 1e-10
BATCH_FIRST_STEP = 1e-4
BATCH_MAX_STEP = 0.5
#: A batch stops after this many steps of its slowest design (none has come
#: near it; a design still running then is reported as not stalled).
BATCH_MAX_ITERATIONS = 200_000
#: Where a recorded pull is sampled within each step, besides its end (as
#: fractions of the step).
RECORD_POINTS = (0.25, 0.5, 0.75)

#: The events of a pull, by their position in the driver's list: the stall,
#: the slip onset, the surface speed back at the car's, eq 15 back within the
#: traction limit (no sliding speed), a held speed let go below or above its
#: boundary, a (surface) speed reaching the phase boundary above or below,
#: the distance, and the front wheels lifting (eq 1's front load at zero).
STALL, ONSET, REGRIP, SETTLE, RELEASE_DOWN, RELEASE_UP, UP, DOWN, GOAL, LIFT = range(10)


class Pulled(NamedTuple):
    """What :func:`pull` finds: ``figures``, the fields of a
    :class:`cvtsim.analysis.events.sled_batch.SledPullBatch` by name (one
    entry a design, ``front_lift`` among them: the pull ended where eq 1's
    front axle load fell to zero), whether each design covered the distance
    (``reached``), and with ``record`` each design's samples ``(time,
    distance, speed, surface speed, sliding)``."""

    figures: dict
    reached: np.ndarray
    samples: list | None


def _crossed(g0, g1, sense):
    """Sign changes as scipy's solve_ivp reads them (a zero at either end
    counts), rising (sense 1) or falling (-1)."""
    return ((g0 <= 0.0) & (g1 >= 0.0)) if sense > 0 else ((g0 >= 0.0) & (g1 <= 0.0))


def check_something_to_pull(vehicle, columns) -> None:
    """Refuse a sled pull with nothing to pull: a hitch force that neither
    pulls back at rest (``hitch_force_longitudinal`` at most 0) nor grows
    with distance (``hitch_force_growth`` 0) never stalls the car, and the
    pull would only run to ``max_time``."""
    n = len(next(iter(columns.values())))
    f0, k = (np.broadcast_to(np.asarray(columns.get(name, getattr(vehicle, name)), dtype=float),
                             (n,)) for name in ("hitch_force_longitudinal", "hitch_force_growth"))
    idle = np.nonzero((k == 0.0) & (f0 <= 0.0))[0]
    if idle.size == 0:
        return
    i = int(idle[0])
    row = (f" (design row {i})" if "hitch_force_longitudinal" in columns
           or "hitch_force_growth" in columns else "")
    raise ParameterError(
        "hitch_force_longitudinal", float(f0[i]),
        f"nothing to pull{row}: with hitch_force_growth = 0 a sled pull needs "
        "hitch_force_longitudinal above 0, else the car never stalls; give the sled's pull "
        "at rest or its growth with distance")


def pull(vehicle, designs, settings, rtol=BATCH_RTOL, atol=BATCH_ATOL, distance=None,
         record=False, sled=False) -> Pulled:
    """The sled pull of every design of a batch (``designs`` as in
    :func:`cvtsim.simulate.simulate_batch`), each ending where it stalls, at
    ``settings.max_time``, where its front wheels lift (eq 1's front axle
    load at zero, :func:`cvtsim.model.phases.front_load`) or, given
    ``distance``, where it covers it. A
    ``sled`` pull with nothing to pull is refused
    (:func:`check_something_to_pull`)."""
    vehicle = check_vehicle(vehicle)
    settings = RunSettings() if settings is None else check_settings(settings)
    columns = designs_of(vehicle, designs)
    if sled:
        check_something_to_pull(vehicle, columns)
    warn_paper_traction(vehicle, columns)
    n = len(next(iter(columns.values())))
    inputs = {"gearbox_ratio": np.asarray(columns.get(
        "gearbox_ratio", np.full(n, float(vehicle.gearbox_ratio))), dtype=float)}
    inputs.update((k, np.asarray(v, dtype=float)) for k, v in columns.items())
    if "gearbox_ratio" not in columns:
        columns = {"gearbox_ratio": inputs["gearbox_ratio"], **columns}
    designs = Pull(vehicle, columns)
    final0 = designs.pull(0.0).copy()
    growth = designs.growth.copy()

    # At rest: eq 15 against the pull; tyres that slip at rest slide. With the
    # launch from parts, where the clutch locks (or the car stalls first).
    y = np.zeros((3, n))
    t0 = np.zeros(n)
    start = None
    if vehicle.clutch_model == "parts":
        start = launch_batch(designs.base, np.inf, float(settings.max_time), DEFAULT_ACCURACY,
                             record)
        y, t0 = start.y[:, :3].T.copy(), start.t.copy()
    m0 = designs.model(y[2])
    a0 = rates(m0, np.full(n, GRIP), y)[0]
    marg = onset_margin(m0, y[0])
    mode = np.where(marg > 0.0, SLIDE, GRIP)
    if start is not None:
        mode = np.where(start.sliding, SLIDE, GRIP)
    f = rates(m0, mode, y)
    no_start = (a0 <= 0.0) | ((mode == SLIDE) & (f[0] <= 0.0))
    if start is not None:  # (the launch says whether the car starts, and stalls)
        no_start = start.cannot_start.copy()
        # (stalled while the clutch slipped, or standing at the lock, its
        # spinning tyres unable to move it on)
        stalled_early = ~no_start & (~start.locked | ((y[0] <= 0.0) & (f[0] <= 0.0)))
    mode[(mode == SLIDE) & (f[1] < f[0])] = LOCKED
    f = rates(m0, mode, y)
    front = phases.front_load(m0, y[0], f[0])
    lifts = ~no_start & (front <= 0.0)  # (at once, as it moves off)

    rows = np.nonzero(~no_start & ~lifts)[0]
    designs.keep(rows)
    y, f, marg, mode, front = y[:, rows], f[:, rows], marg[rows], mode[rows], front[rows]
    bounds = Model.of(vehicle, designs=columns).bounds()[rows]  # (k, 5)
    q = np.asarray(phases.phase_at(designs.model(y[2]), y[1]), dtype=int)
    problem = _Pulling(designs, mode, q, marg, bounds, n, settings.max_time,
                       np.inf if distance is None else float(distance), record)
    problem.front = front
    problem.slid[rows] = sliding(mode)
    problem.stalled[:] = no_start
    problem.lifted[:] = lifts
    if start is not None:
        _from_launch(problem, start, stalled_early, record)
        keep = ~stalled_early[rows]
        rows, y, f = rows[keep], y[:, keep], f[:, keep]
        problem.keep(keep)
    if record:
        for j, row in enumerate(rows):
            problem.samples[row].append((float(t0[row]), float(y[2, j]), float(y[0, j]),
                                         float(y[1, j]), bool(mode[rows][j] != GRIP)
                                         if start is None else bool(start.sliding[row])))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        integrate(problem, t0[rows], y.T, f.T, float(settings.max_time),
                  BATCH_FIRST_STEP, rtol, atol, rows=rows, max_steps=BATCH_MAX_ITERATIONS)
    s_out = problem.s_out
    figures = {"distance_pulled": s_out, "time": problem.t_out, "top_speed": problem.top,
               "stalled": problem.stalled, "wheel_slip": problem.slid,
               "final_hitch_force": final0 + growth * s_out, "cannot_start": no_start,
               "inputs": inputs, "settings": settings, "front_lift": problem.lifted}
    return Pulled(figures, problem.reached, problem.samples)


def _from_launch(problem, start, stalled, record) -> None:
    """The launch from parts in the pull's results: its slides, its samples,
    and the designs that stalled while the clutch slipped."""
    problem.slid |= start.slide_time > 0.0
    problem.stalled |= stalled
    problem.s_out[stalled], problem.t_out[stalled] = start.y[stalled, 2], start.t[stalled]
    problem.top[:] = np.maximum(problem.top, start.top_speed)
    if record:
        for i, pieces in enumerate(start.samples):
            for t, z, mode in pieces:
                problem.samples[i].extend(zip(t.tolist(), z[:, 2].tolist(), z[:, 0].tolist(),
                                              z[:, 1].tolist(), (mode == 2).tolist()))


class _Pulling:
    """The designs being pulled as a problem of
    :mod:`cvtsim.solvers.events_driver`: their results, one entry a design of
    the batch, and the state of those still being pulled (compacted as they
    finish) beside the driver's times, states and rates."""

    #: Its events (:data:`STALL` ...), as an error names them.
    event_names = ("the pull's stall", "the pull's slip onset", "the pull's grip",
                   "the pull's grip with no sliding speed", "the pull's held speed let go below",
                   "the pull's held speed let go above", "the pull's phase boundary above",
                   "the pull's phase boundary below", "the pull's distance",
                   "the pull's front wheels lifting")

    def __init__(self, designs, mode, q, marg, bounds, n, t_end, goal, record):
        self.designs, self.mode, self.q, self.marg, self.bounds = designs, mode, q, marg, bounds
        self.front = np.zeros(len(q))  # eq 1's front axle load, one a row (set by pull)
        # r eq 29 below and above a held row's boundary
        self.raw_lo, self.raw_hi = np.zeros(len(q)), np.zeros(len(q))
        self.t_end, self.goal = t_end, goal
        self.s_out, self.t_out, self.top = np.zeros(n), np.zeros(n), np.zeros(n)
        self.stalled = np.zeros(n, dtype=bool)
        self.lifted = np.zeros(n, dtype=bool)
        self.slid = np.zeros(n, dtype=bool)
        self.reached = np.zeros(n, dtype=bool)
        self.record = record
        self.samples = [[] for _ in range(n)] if record else None

    # -- the driver's hooks -----------------------------------------------------------
    def step_cap(self, t, y, f):
        return BATCH_MAX_STEP

    def stage_rates(self):
        designs, mode, q = self.designs, self.mode, self.q

        def stage(z, out):
            m = designs.model(z[2])
            rates(m, mode, z, out=out, q=q)
            return m

        return stage

    def extension_rates(self, rows):
        designs, mode, q = self.designs, self.mode[rows], self.q[rows]
        return lambda z, out: rates(designs.model(z[2], rows), mode, z, out=out, q=q)

    def events(self, step):
        a, designs = step.a, self.designs
        y, y1, f, f1 = step.y.T, step.y1.T, step.f.T, step.f1.T  # (3, k) views
        m1 = step.end
        self.marg1 = marg1 = onset_margin(m1, y1[0], self.mode, self.q)
        self.front1 = front1 = phases.front_load(m1, y1[0], f1[0])
        ya, y1a, ma, qa = y[:, a], y1[:, a], self.mode[a], self.q[a]
        marg = self.marg
        held_a = np.nonzero((ma == HELD) | (ma == GRIP_HELD))[0]
        lo1, hi1 = self.raw_lo[a].copy(), self.raw_hi[a].copy()
        if held_a.size:
            mh = m1.take(a[held_a])
            vb, ub = y1a[0, held_a], y1a[1, held_a]
            gh = ma[held_a] == GRIP_HELD
            lo1[held_a] = side_rate(mh, vb, ub, qa[held_a], gh)
            hi1[held_a] = side_rate(mh, vb, ub, qa[held_a] + 1, gh)
        self.lo1, self.hi1 = lo1, hi1
        # The boundaries of a sliding surface speed's phase (ve, shifting's
        # start and end, the governed speed: bounds() 1 to 4).
        bq = self.bounds[a]
        interior = np.arange(1, 5)
        up_b = np.where(np.isin(qa + 1, interior), bq[np.arange(a.size), np.minimum(qa + 1, 4)],
                        np.inf)
        down_b = np.where(np.isin(qa, interior), bq[np.arange(a.size), qa], -np.inf)
        slide_a = ma == SLIDE
        moving = slide_a | (ma == GRIP)
        held = (ma == HELD) | (ma == GRIP_HELD)
        goal = self.goal

        def front_at(z, r):
            m = designs.model(z[:, 2], a[r])
            return phases.front_load(m, z[:, 0], rates(m, ma[r], z.T, q=qa[r])[0])

        def margin_at(z, r):
            return onset_margin(designs.model(z[:, 2], a[r]), z[:, 0], ma[r], qa[r])

        def side_at(up):
            return lambda z, r: side_rate(designs.model(z[:, 2], a[r]), z[:, 0], z[:, 1],
                                          qa[r] + up, ma[r] == GRIP_HELD)

        def crossed(g0, g1, sense, whose=None):
            c = _crossed(g0, g1, sense)
            return c if whose is None else c & whose

        g0, g1 = ya[1] - up_b, y1a[1] - up_b
        u0, u1 = ya[1] - down_b, y1a[1] - down_b
        events = [
            Event(crossed(ya[0] - STALL_SPEED, y1a[0] - STALL_SPEED, -1),
                  ya[0] - STALL_SPEED, y1a[0] - STALL_SPEED, lambda z, r: z[:, 0] - STALL_SPEED),
            Event(crossed(marg[a], marg1[a], 1, (ma == GRIP) | (ma == GRIP_HELD)),
                  marg[a], marg1[a], margin_at),
            Event(crossed(ya[1] - ya[0], y1a[1] - y1a[0], -1, slide_a | (ma == HELD)),
                  ya[1] - ya[0], y1a[1] - y1a[0], lambda z, r: z[:, 1] - z[:, 0]),
            Event(crossed(marg[a] - DEFAULT_REGRIP, marg1[a] - DEFAULT_REGRIP, -1, ma == LOCKED),
                  marg[a] - DEFAULT_REGRIP, marg1[a] - DEFAULT_REGRIP,
                  lambda z, r: margin_at(z, r) - DEFAULT_REGRIP),
            Event(crossed(self.raw_lo[a], lo1, -1, held), self.raw_lo[a], lo1, side_at(0)),
            # released upwards only once eq 29 above turns positive
            Event((self.raw_hi[a] <= 0.0) & (hi1 > 0.0) & held, self.raw_hi[a], hi1, side_at(1)),
            # a boundary reached from below, or from above
            Event((g0 < 0.0) & (g1 >= 0.0) & moving, g0, g1, lambda z, r: z[:, 1] - up_b[r]),
            Event((u0 >= 0.0) & (u1 < 0.0) & moving, u0, u1, lambda z, r: z[:, 1] - down_b[r]),
            Event(crossed(ya[2] - goal, y1a[2] - goal, 1), ya[2] - goal, y1a[2] - goal,
                  lambda z, r: z[:, 2] - goal),
            Event(crossed(self.front[a], front1[a], -1), self.front[a], front1[a], front_at),
        ]
        # The top speed: where the acceleration turns negative in the step.
        self.peak = (f[0, a] > 0.0) & (f1[0, a] <= 0.0)
        return events, (self.peak | True) if self.record else self.peak

    def located(self, step, x_end):
        """Each design's top speed, where its acceleration turns negative."""
        r = np.nonzero(self.peak)[0]
        if r.size == 0:
            return
        a, f, f1 = step.a, step.f.T, step.f1.T
        ma, qa = self.mode[a], self.q[a]

        def accel_at(x):
            z = step.at(x, r).T
            return rates(self.designs.model(z[2], a[r]), ma[r], z, q=qa[r])[0]

        xp = np.minimum(illinois(accel_at, f[0, a[r]], f1[0, a[r]]), x_end[r])
        rr = step.rows[a[r]]
        self.top[rr] = np.maximum(self.top[rr], step.at(xp, r)[:, 0])

    def advance(self, step, x_end, which, y_next):
        a, rows = step.a, step.rows
        yn = y_next.T  # (3, accepted) view
        ma, qa = self.mode[a], self.q[a]
        self.top[rows[a]] = np.maximum(self.top[rows[a]], yn[0])
        mode_next, q_next = ma.copy(), qa.copy()
        done = np.zeros(a.size, dtype=bool)
        f_next = step.f1[a].copy()
        marg_next = self.marg1[a].copy()
        front_next = self.front1[a].copy()
        lo_next, hi_next = self.lo1, self.hi1
        ev_rows = np.zeros(0, dtype=int) if which is None else np.nonzero(which >= 0)[0]
        if ev_rows.size:
            w = which[ev_rows]
            done[ev_rows[w == STALL]] = True
            self.stalled[rows[a[ev_rows[w == STALL]]]] = True
            done[ev_rows[w == GOAL]] = True
            self.reached[rows[a[ev_rows[w == GOAL]]]] = True
            done[ev_rows[w == LIFT]] = True
            self.lifted[rows[a[ev_rows[w == LIFT]]]] = True
            change = ev_rows[(w > STALL) & (w < GOAL)]
            if change.size:
                yc, fs, new, qn, mg, lo_c, hi_c, fr = self._change(a, change, which[change],
                                                                 yn[:, change], ma[change],
                                                                 qa[change])
                yn[:, change] = yc
                mode_next[change], q_next[change] = new, qn
                f_next[change] = fs.T
                marg_next[change] = mg
                front_next[change] = fr
                lo_next, hi_next = lo_next.copy(), hi_next.copy()
                lo_next[change], hi_next[change] = lo_c, hi_c
                self.slid[rows[a[change]]] |= sliding(new)
        if self.record:
            self._sample(step, x_end, y_next, ma)
        self.mode[a], self.q[a] = mode_next, q_next
        self.marg[a] = marg_next
        self.front[a] = front_next
        self.raw_lo[a], self.raw_hi[a] = lo_next, hi_next
        self.done_a = done
        return f_next

    def _change(self, a, change, wc, yc, ma, qa):
        """The designs ``change`` (of the accepted ``a``) at an event that
        changes their tyres' mode or phase (``wc``): their states ``yc``
        (3, len(change)) set on it, their rates, modes, phases, onset
        margins, the rates either side of a boundary they are held on and
        their front axle loads."""
        mc = self.designs.model(yc[2], a[change])
        mg = onset_margin(mc, yc[0])
        new, qn = ma.copy(), qa.copy()
        # Grip events: the wheels at the car's speed.
        gripping = np.isin(wc, (ONSET, REGRIP, SETTLE))
        yc[1, gripping] = yc[0, gripping]
        slide = (wc == ONSET) | ((wc == REGRIP) & (mg > DEFAULT_REGRIP))
        new[gripping] = np.where(slide[gripping], SLIDE, GRIP)
        # Boundary events: the (surface) speed on the boundary.
        bc = self.bounds[a[change]]
        on_b = np.isin(wc, (UP, DOWN))
        idx = np.arange(change.size)
        yc[1, wc == UP] = bc[idx[wc == UP], qa[wc == UP] + 1]
        yc[1, wc == DOWN] = bc[idx[wc == DOWN], qa[wc == DOWN]]
        grip_b = on_b & (new == GRIP)
        yc[0, grip_b] = yc[1, grip_b]
        below = np.where(wc == UP, qa, qa - 1)
        lo_c = np.zeros(change.size)
        hi_c = np.zeros(change.size)
        if on_b.any():
            r = np.nonzero(on_b)[0]
            sub = mc.take(r)
            gr = new[r] == GRIP
            lo_c[r] = side_rate(sub, yc[0, r], yc[1, r], below[r], gr)
            hi_c[r] = side_rate(sub, yc[0, r], yc[1, r], below[r] + 1, gr)
        hold = on_b & (lo_c > 0.0) & (hi_c <= 0.0)
        new[hold] = np.where(new[hold] == GRIP, GRIP_HELD, HELD)
        qn[hold] = below[hold]
        qn[on_b & ~hold] = np.where(wc[on_b & ~hold] == UP, below[on_b & ~hold] + 1,
                                    below[on_b & ~hold])
        # Released: moving on, below or above the boundary.
        off = (wc == RELEASE_DOWN) | (wc == RELEASE_UP)
        new[off] = np.where(new[off] == GRIP_HELD, GRIP, SLIDE)
        qn[wc == RELEASE_UP] = qa[wc == RELEASE_UP] + 1
        # Sliding anew: with no sliding speed where eq 29 would slow the
        # wheels below the car.
        qn[gripping] = np.asarray(phases.phase_at(mc, yc[1]), dtype=int)[gripping]
        # Gripping on into a phase where eq 15 is beyond the traction limit
        # at once (it jumps there): the tyres slip on the boundary.
        mg = onset_margin(mc, yc[0], new, qn)
        jump = ~gripping & (new == GRIP) & (mg > 0.0)
        if jump.any():
            new[jump] = SLIDE
            qn[jump] = np.asarray(phases.phase_at(mc, yc[1]), dtype=int)[jump]
            mg[jump] = onset_margin(mc, yc[0])[jump]
        fresh = (gripping | jump) & (new == SLIDE)
        fs = rates(mc, new, yc, q=qn)
        lock = fresh & (fs[1] < fs[0])
        if lock.any():
            new[lock] = LOCKED
            fs = rates(mc, new, yc, q=qn)
        return yc, fs, new, qn, mg, lo_c, hi_c, phases.front_load(mc, yc[0], fs[0])

    def _sample(self, step, x_end, y_next, ma):
        """A recorded pull's samples of the step: on its continuous
        extension within it, and its end."""
        a, rows, ha = step.a, step.rows, step.ha
        x_end = np.ones(a.size) if x_end is None else x_end
        t0 = step.t[a]
        inside = [(t0 + x * x_end * ha, step.at(x * x_end, np.arange(a.size)))
                  for x in RECORD_POINTS] if step.F is not None else []
        t1 = t0 + x_end * ha
        for j in range(a.size):
            slides = bool(sliding(ma[j]))
            out = self.samples[rows[a[j]]]
            for tx, z in inside:
                out.append((float(tx[j]), float(z[j, 2]), float(z[j, 0]), float(z[j, 1]), slides))
            out.append((float(t1[j]), float(y_next[j, 2]), float(y_next[j, 0]),
                        float(y_next[j, 1]), slides))

    def done(self, step, which):
        a = step.a
        gone = np.zeros(len(self.q), dtype=bool)
        gone[a[self.done_a | (step.t[a] >= self.t_end)]] = True
        return gone

    def finish(self, positions, rows, t, y):
        self.s_out[rows], self.t_out[rows] = y[:, 2], t

    def keep(self, keep):
        self.mode, self.q, self.marg = self.mode[keep], self.q[keep], self.marg[keep]
        self.front = self.front[keep]
        self.raw_lo, self.raw_hi = self.raw_lo[keep], self.raw_hi[keep]
        self.bounds = self.bounds[keep]
        self.designs.keep(keep)


__all__ = ["Pulled", "pull", "check_something_to_pull", "STALL_SPEED", "DEFAULT_REGRIP",
           "BATCH_RTOL", "BATCH_ATOL"]
