"""The exact solver's launch from parts (``clutch_model = "parts"``): the
engine free on its own inertia while the primary slips, the car driven by
the clutch's torque (the right-hand side of :mod:`cvtsim.model.launch`),
integrated for many designs at once by the vectorised DOP853 of
:mod:`cvtsim.solvers.events_driver`, from rest until the clutch locks.

Events located on the method's continuous extension change what drives each
row (:data:`cvtsim.model.launch.ENGAGE` ...): the clutch engaging (its torque
steps up from zero at eq P7's speed), the car starting, the tyres slipping
and gripping again, the car stopping (its launch ends there: a sled that
stalls it), and the clutch locking, which ends the row's launch; the
distance is recorded where a launch covers it. The run
goes on from the lock (:mod:`.batch`): gripping by quadrature, or sliding
from the tyre surface speed the launch left.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from cvtsim.model import launch as eqs
from cvtsim.model.launch import DISTANCE, GRIP, LOCK, REST, SLIDE, SPEED, SURFACE
from cvtsim.model.limits import illinois
from cvtsim.solvers.dop853 import dense
from cvtsim.solvers.events_driver import Event, integrate

#: Where a recorded launch is sampled within each step, besides its end.
RECORD_POINTS = (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875)


@dataclass
class LaunchBatch:
    """Each design's launch: where it ended (``t``, ``y`` the state of
    :mod:`cvtsim.model.launch`), whether the clutch locked (else the car
    could not start, or max_time came first), whether the car stopped
    again before it (its launch ends there), whether the tyres were
    sliding then, the time they slid, the highest vehicle speed (at the
    steps' ends, and at the samples of a recorded launch), the distance's
    time and speed (NaN:
    not within the launch), and with ``record`` each row's samples ``(t,
    states, modes)`` and slides ``(t0, t1, s0, s1, v0, v1)``."""

    t: np.ndarray
    y: np.ndarray
    locked: np.ndarray
    stalled: np.ndarray
    sliding: np.ndarray
    cannot_start: np.ndarray
    slide_time: np.ndarray
    top_speed: np.ndarray
    traversal: np.ndarray
    speed_at_distance: np.ndarray
    samples: list | None
    slides: list | None


def launch_batch(model, distance, max_time, acc, record=False) -> LaunchBatch:
    """Every design of ``model`` from rest until its clutch locks (or
    ``max_time``); a design whose clutch cannot start the car at the flare
    speed (:func:`cvtsim.model.launch.cannot_start`) stays at rest."""
    problem = _Launch(model, distance, acc, record)
    go = np.nonzero(~problem.stuck)[0]
    if go.size:
        sub = _Launch(model.take(go), distance, acc, record, problem, go, max_time)
        integrate(sub, np.zeros(go.size), eqs.initial_state(sub.model, go.size), sub.f0,
                  max_time, acc.first_step, acc.rtol, acc.atol, rows=go)
    return LaunchBatch(problem.t_out, problem.y_out, problem.locked_out, problem.stalled_out,
                       problem.sliding_out,
                       problem.stuck, problem.slide_time, problem.top, problem.traversal,
                       problem.v_dist,
                       problem.samples if record else None, problem.slides if record else None)


class _Launch:
    """The launch as a problem of :mod:`cvtsim.solvers.events_driver`: the
    results by row of the batch (on ``parent``, the problem of the whole
    batch, when this one integrates the rows ``rows`` of it), and each
    running row's tyres (``mode``) and clutch (``engaged``)."""

    event_names = eqs.EVENT_NAMES

    def __init__(self, model, distance, acc, record, parent=None, rows=None, max_time=None):
        n = len(model)
        self.model, self.distance, self.acc, self.record = model, distance, acc, record
        y = eqs.initial_state(model, n)
        if parent is None:  # the results, by row of the batch
            self.t_out = np.zeros(n)
            self.y_out = y.copy()
            self.locked_out = np.zeros(n, dtype=bool)
            self.stalled_out = np.zeros(n, dtype=bool)
            self.sliding_out = np.zeros(n, dtype=bool)
            self.slide_time = np.zeros(n)
            self.top = np.zeros(n)
            self.traversal = np.full(n, np.nan)
            self.v_dist = np.full(n, np.nan)
            self.stuck = np.asarray(np.broadcast_to(eqs.cannot_start(model)[0], (n,)))
            self.samples = [[] for _ in range(n)]
            self.slides = [[] for _ in range(n)]
            return
        self.out, self.rows_now, self.max_time = parent, np.asarray(rows), max_time
        self.engaged = y[:, eqs.ENGINE] >= eqs.constants(model).engagement_omega
        self.mode = np.full(n, REST)
        self.slide_at = [None] * n
        self.locking = np.zeros(n, dtype=bool)
        self.stalling = np.zeros(n, dtype=bool)
        g = eqs.event_values(model, self.mode, self.engaged, y.T)
        self._settle(np.arange(n), y, g, np.zeros(n))
        self.f0 = eqs.launch_rates(model, self.mode, self.engaged, y.T).T.copy()
        self.g = eqs.event_values(model, self.mode, self.engaged, y.T).T
        if record:
            for j, i in enumerate(rows):
                parent.samples[i].append((np.zeros(1), y[j:j + 1].copy(), self.mode[j:j + 1].copy()))

    def _settle(self, r, y, g, t=None):
        """The tyres of rows ``r`` (positions) after an event, at states ``y``
        (their rows) with event values ``g`` (``(6, len(r))``): a standing car
        whose drive passes the resistances starts; gripping tyres past the
        traction limit slide."""
        mode = self.mode
        start = (mode[r] == REST) & (g[eqs.START] >= 0.0)
        mode[r[start]] = GRIP
        onset = (mode[r] == GRIP) & (g[eqs.ONSET] > 0.0)
        mode[r[onset]] = SLIDE
        if onset.any():
            for j in np.nonzero(onset)[0]:
                self.slide_at[r[j]] = (float(t[j]), float(y[j, DISTANCE]), float(y[j, SPEED]))

    # -- the driver's hooks -----------------------------------------------------------
    def step_cap(self, t, y, f):
        return self.acc.max_step

    def stage_rates(self):
        model, mode, engaged = self.model, self.mode, self.engaged

        def rates(z, out):
            eqs.launch_rates(model, mode, engaged, z, out)
        return rates

    def extension_rates(self, rows):
        model = self.model if rows.size == len(self.mode) else self.model.take(rows)
        mode, engaged = self.mode[rows], self.engaged[rows]

        def rates(z, out):
            eqs.launch_rates(model, mode, engaged, z, out)
        return rates

    def _values(self, a, z):
        """The event functions of the accepted rows ``a`` at states ``z``
        (rows first), ``(6, len(a))``."""
        model = self.model if a.size == len(self.mode) else self.model.take(a)
        return eqs.event_values(model, self.mode[a], self.engaged[a], z.T)

    def events(self, step):
        a = step.a
        mode, engaged = self.mode[a], self.engaged[a]
        g0 = self.g[a].T
        self.g1 = g1 = self._values(a, step.y1a)
        applies = [~engaged, mode == REST, mode == GRIP, mode == SLIDE, mode == GRIP,
                   mode != REST]
        events = []
        for j, on in enumerate(applies):
            crossed = on & (g0[j] < 0.0) & (g1[j] >= 0.0)
            events.append(Event(crossed, g0[j], g1[j],
                                partial(self._event_at, a, j)))
        y0, y1 = step.ya[:, DISTANCE], step.y1a[:, DISTANCE]
        self.hit = (y0 < self.distance) & (y1 >= self.distance)
        need = self.hit.copy()
        if self.record:
            need[:] = True
        return events, need

    def _event_at(self, a, j, z, r):
        """Event ``j`` of the accepted rows ``a[r]`` at states ``z``."""
        return self._values(a[r], z)[j]

    def located(self, step, x_end):
        a, ha = step.a, step.ha
        out, rows = self.out, step.rows[a]
        r = np.nonzero(self.hit)[0]
        if r.size:
            g0 = step.ya[r, DISTANCE] - self.distance
            g1 = step.y1a[r, DISTANCE] - self.distance
            x = illinois(partial(dense, g0, step.F[:, r, DISTANCE]), g0, g1)
            now = x <= x_end[r]
            rr = r[now]
            out.traversal[rows[rr]] = step.t[a[rr]] + x[now] * ha[rr]
            out.v_dist[rows[rr]] = dense(step.ya[rr], step.F[:, rr], x[now])[:, SPEED]
        if self.record:
            for j in range(a.size):
                x = np.array([p * x_end[j] for p in RECORD_POINTS] + [x_end[j]])
                z = step.at(x, np.full(x.size, j))
                out.samples[rows[j]].append((step.t[a[j]] + x * ha[j], z,
                                             np.full(x.size, self.mode[a[j]])))
                out.top[rows[j]] = max(out.top[rows[j]], float(z[:, SPEED].max()))

    def advance(self, step, x_end, which, y_next):
        a, taken = step.a, step.taken
        rows = step.rows[a]
        self.out.top[rows] = np.maximum(self.out.top[rows], y_next[:, SPEED])
        if which is None:
            self.g[taken] = self.g1.T
            return step.f1[taken]
        ev = np.nonzero(which >= 0)[0]
        t_at = step.t[a] + x_end * step.ha
        if ev.size:
            r, code = a[ev], which[ev]
            self.engaged[r[code == eqs.ENGAGE]] = True
            # (The event says that its function reached zero: the row takes
            # its new mode from the event, not from the sign of the function
            # at the located root, which may lie a rounding below zero and
            # would have the event re-found at once, step after step.)
            self.mode[r[code == eqs.START]] = GRIP
            regrip = np.nonzero(code == eqs.REGRIP)[0]
            if regrip.size:
                i, ri = ev[regrip], r[regrip]
                y_next[i, SURFACE] = y_next[i, SPEED]
                # Where gripping would need more than the static limit (eq 15
                # past it) the slide goes on, the wheels at the car's speed,
                # rather than ending and starting again at once.
                margin = eqs.event_values(self.model.take(ri), np.full(ri.size, GRIP),
                                          self.engaged[ri], y_next[i].T)[eqs.ONSET]
                grips = margin <= 0.0
                self._slid(ri[grips], t_at[i[grips]], y_next[i[grips]])
                self.mode[ri[grips]] = GRIP
            stall = code == eqs.STALL
            y_next[ev[stall], SPEED] = y_next[ev[stall], SURFACE] = 0.0
            onset = code == eqs.ONSET
            self.mode[r[onset]] = SLIDE
            for j in np.nonzero(onset)[0]:
                self.slide_at[r[j]] = (float(t_at[ev[j]]), float(y_next[ev[j], DISTANCE]),
                                       float(y_next[ev[j], SPEED]))
            model = self.model.take(r)
            g = eqs.event_values(model, self.mode[r], self.engaged[r], y_next[ev].T)
            self._settle(r, y_next[ev], g, t_at[ev])
        model = self.model if a.size == len(self.mode) else self.model.take(a)
        self.g[a] = eqs.event_values(model, self.mode[a], self.engaged[a], y_next.T).T
        return eqs.launch_rates(model, self.mode[a], self.engaged[a], y_next.T).T

    def _slid(self, r, t, y):
        """The slides of rows ``r`` (positions) end at times ``t``, states ``y``."""
        for j, i in enumerate(r):
            t0, s0, v0 = self.slide_at[i]
            self.slide_time_add(i, float(t[j]) - t0)
            if self.record:
                self.out.slides[self._row(i)].append(
                    (t0, float(t[j]), s0, float(y[j, DISTANCE]), v0, float(y[j, SPEED])))
            self.slide_at[i] = None

    def slide_time_add(self, i, dt):
        self.out.slide_time[self._row(i)] += dt

    def _row(self, i):
        return self.rows_now[i]

    def done(self, step, which):
        self.locking[:] = self.stalling[:] = False
        if which is not None:
            self.locking[step.a] = which == LOCK
            self.stalling[step.a] = which == eqs.STALL
        # (step.t holds the times after the step)
        return self.locking | self.stalling | (step.t >= self.max_time)

    def finish(self, positions, rows, t, y):
        out = self.out
        out.t_out[rows], out.y_out[rows] = t, y
        out.locked_out[rows] = self.locking[positions]
        out.stalled_out[rows] = self.stalling[positions]
        out.sliding_out[rows] = self.mode[positions] == SLIDE
        for j, i in enumerate(positions):
            if self.slide_at[i] is not None:
                self._slid(np.array([i]), np.array([t[j]]), y[j:j + 1])

    def keep(self, keep):
        self.model = self.model.take(keep)
        self.mode, self.engaged = self.mode[keep], self.engaged[keep]
        self.g, self.locking, self.stalling = self.g[keep], self.locking[keep], self.stalling[keep]
        self.slide_at = [x for x, k in zip(self.slide_at, keep) if k]
        self.rows_now = self.rows_now[keep]


__all__ = ["LaunchBatch", "launch_batch"]
