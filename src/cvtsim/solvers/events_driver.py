"""One vectorised DOP853 integrator with located events, for a batch of rows
each with its own step size: the exact solver's sliding tyres
(:mod:`cvtsim.solvers.exact.sliding`) and the sled pull
(:mod:`cvtsim.analysis.events.pulling`) are problems that it integrates.

The method is :mod:`cvtsim.solvers.dop853`'s (its tableau, error estimate,
step control and 7th-order continuous extension). A problem gives the
right-hand side, the events of each accepted step (their values at the
step's two ends, the rows whose event function changes sign as it counts,
and how to evaluate it in between) and what becomes of a row at its events;
the driver takes the steps, locates every crossed event on the continuous
extension by the Illinois method, ends each row's step at its first event,
and drops the rows that are done.

A problem is an object with these methods (``k`` the rows still running,
states and rates of shape ``(k, components)``):

* ``step_cap(t, y, f)``: the longest step each row may take (or one for all);
* ``stage_rates()``: a function ``rates(z, out)`` putting the right-hand side
  at the states ``z`` (components first, ``(components, k)``) into ``out``,
  for the stages of the step about to be taken; what it returns at the step's
  end is the step's :attr:`Step.end`;
* ``extension_rates(rows)``: the same for the extra stages of the continuous
  extension of some of the accepted rows (``rows``, their positions among the
  ``k``);
* ``events(step)``: a list of :class:`Event` (a row's event is the position of
  the first of its events in the list) and a mask of the accepted rows that
  need the continuous extension for something else (or None);
* ``located(step, x_end)``: anything else to find on the extension before the
  step ends (a top speed, a distance covered), ``x_end`` where each accepted
  row's step ends;
* ``advance(step, x_end, which, y_next)``: what becomes of the accepted rows
  (``which``: the event ending each row's step, -1 for none; ``x_end`` and
  ``which`` None for a step with no event anywhere), their new states set in
  ``y_next`` in place; returns their new rates;
* ``done(step, which)``: which of the ``k`` rows are done after the step;
* ``finish(positions, rows, t, y)``: the results of rows that are done (their
  positions among the ``k``, their rows of the batch, their times and states);
* ``keep(keep)``: keep only the rows of the mask ``keep`` in the problem's own
  per-row arrays.

A problem may name its events (``event_names``, by position in the list), for
the one error the driver raises: a row whose steps end at an event more than
:data:`STILL_EVENTS` times in a row, each within :data:`STILL_TIME` of where
it began, is making no progress (an event re-found at the time it was found,
or a chatter of events at ever shorter intervals), and ends the integration
with a :class:`~cvtsim.errors.NoProgressError` naming the row and the event
rather than a loop that never ends.
"""

from __future__ import annotations

from functools import partial
from typing import Callable, NamedTuple

import numpy as np

from cvtsim.errors import NoProgressError
from cvtsim.model.limits import illinois
from cvtsim.solvers import dop853 as dop
from cvtsim.solvers.dop853 import dense

A = dop.A[:dop.N_STAGES, :dop.N_STAGES]
B = dop.B

#: A step that ends at an event within this time of its start [s] (relative
#: to the time itself past 1 s) makes no progress: about 4500 of a double's
#: units at 1 s, far below any step the error control takes.
STILL_TIME = 1e-12
#: How many steps in a row a row may end at an event without progress before
#: the driver gives up on it (:class:`~cvtsim.errors.NoProgressError`): a few
#: events may come at one time (an engagement that starts the car that slips
#: at once), never this many.
STILL_EVENTS = 50


class Event(NamedTuple):
    """An event of a step's accepted rows: ``crossed``, the rows (a mask) whose
    event function changes sign within the step as the event counts it;
    ``g0`` and ``g1``, its values at the step's start and end (one a row);
    and how to evaluate it in between: ``state(z, rows)`` at the states ``z``
    (``(len(rows), components)``) of the accepted ``rows`` on the continuous
    extension, or, for an event linear in the state, ``linear = (j, i)``: its
    value at the start plus the extension's change of component ``j``, less
    that of component ``i`` (None: nothing less)."""

    crossed: np.ndarray
    g0: np.ndarray
    g1: np.ndarray
    state: Callable | None = None
    linear: tuple | None = None


class Step:
    """An accepted step of some of the rows still running, as a problem sees
    it: ``a`` the accepted rows' positions among the ``k`` rows (``taken``
    the same, or a slice of all when every row was accepted), ``rows`` the
    rows of the batch, ``t``, ``y`` and ``f`` the times, states and rates at
    the step's start, ``hs`` the steps tried, ``y1`` and ``f1`` the states
    and rates at their ends, ``end`` what the rates returned there, and once
    the continuous extension is worked out, ``F`` its coefficients (for the
    accepted rows)."""

    def __init__(self, a, taken, rows, t, y, f, hs, y1, f1, end):
        self.a, self.taken, self.rows = a, taken, rows
        self.t, self.y, self.f, self.hs = t, y, f, hs
        self.y1, self.f1, self.end = y1, f1, end
        self.ya, self.y1a, self.ha = y[taken], y1[taken], hs[taken]
        self.F = None

    def at(self, x, r):
        """The states ``(len(r), components)`` on the continuous extension of
        the accepted rows ``r`` at ``x`` (one a row, in [0, 1])."""
        return dense(self.ya[r], self.F[:, r], x)


def _on_dense(gfun, y_old, F, rows):
    """``x -> gfun(z(x), rows)`` with ``z`` the continuous extension of the
    steps of ``rows`` (their states and coefficients taken once)."""
    return lambda x: gfun(dense(y_old, F, x), rows)


def locate(step, events, x_end, which):
    """The first crossed event of each accepted row, on the continuous
    extension: ``x_end`` and ``which`` (by accepted row) lowered and set in
    place where an event comes before the step's end (the earlier in the
    list where two come at once)."""
    F, ya = step.F, step.ya
    for code, ev in enumerate(events):
        r = np.nonzero(ev.crossed)[0]
        if r.size == 0:
            continue
        if ev.linear is not None:
            j, i = ev.linear
            slope = F[:, r, j] if i is None else F[:, r, j] - F[:, r, i]
            x = illinois(partial(dense, ev.g0[r], slope), ev.g0[r], ev.g1[r])
        else:
            x = illinois(_on_dense(ev.state, ya[r], F[:, r], r), ev.g0[r], ev.g1[r])
        first = x < x_end[r]
        x_end[r[first]] = x[first]
        which[r[first]] = code


def no_progress(problem, row, code, t):
    """The error of a row of the batch (``row``) whose event ``code`` keeps
    ending its steps at the time ``t`` [s] without progress."""
    names = getattr(problem, "event_names", ())
    name = names[code] if 0 <= code < len(names) else f"event {code}"
    return NoProgressError(
        "event", name,
        f"found {STILL_EVENTS + 1} times in a row within {STILL_TIME:g} s of the step's start "
        f"at t = {t:.9g} s for design row {row}: the integration makes no progress there "
        "(its modes chatter at the event)")


def integrate(problem, t, y, f, t_end, first_step, rtol, atol, rows=None, max_steps=None):
    """Integrate ``problem`` (see the module) for rows with times ``t``,
    states ``y`` and rates ``f`` (``(rows, components)``) until each is done
    or reaches ``t_end``; ``rows`` their rows of the batch (by default 0, 1,
    ...). A row's first step is ``first_step``; ``rtol`` and ``atol`` are the
    error control's tolerances. After ``max_steps`` steps the rows still
    running are finished where they are."""
    t = np.array(t, dtype=float)
    y = np.array(y, dtype=float)
    f = np.array(f, dtype=float)
    m, c = y.shape
    rows = np.arange(m) if rows is None else np.asarray(rows)
    h = np.full(m, float(first_step))
    rejected = np.zeros(m, dtype=bool)
    n_stages, n_all = dop.N_STAGES, dop.N_STAGES_EXTENDED
    # The stages, components first (stage, component, row) so that each
    # component is contiguous, in one buffer reused by every step.
    buffer = np.empty(n_all * c * m)
    # Each row's steps in a row ended at an event without progress.
    still = np.zeros(m, dtype=int)
    steps = 0
    while rows.size and (max_steps is None or steps < max_steps):
        steps += 1
        k = rows.size
        hs = np.minimum(np.minimum(h, problem.step_cap(t, y, f)), t_end - t)
        K = buffer[:n_all * c * k].reshape(n_all, c, k)
        flat = K.reshape(n_all, c * k)
        Y = np.ascontiguousarray(y.T)
        K[0] = f.T

        def state(coefficients, stages):
            """Y + h (coefficients . K[:stages])."""
            z = (coefficients @ flat[:stages]).reshape(c, k)
            z *= hs
            z += Y
            return z

        rates = problem.stage_rates()
        for s in range(1, n_stages):
            rates(state(A[s, :s], s), K[s])
        Y1 = state(B, n_stages)
        end = rates(Y1, K[n_stages])
        # (A step that overflows, a formula taken far beyond its range, has
        # no error estimate: it is rejected.)
        a, grow = dop.accept(flat, Y, Y1, hs, h, rejected, rtol, atol)
        if a.size == 0:
            continue
        # (every row accepted, as on most steps: views, not copies)
        taken = slice(None) if a.size == k else a
        step = Step(a, taken, rows, t, y, f, hs, Y1.T, K[n_stages].T, end)
        events, need = problem.events(step)
        need = np.zeros(a.size, dtype=bool) if need is None else need.copy()
        for ev in events:
            need |= ev.crossed
        if need.any():
            x_end = np.ones(a.size)
            which = np.full(a.size, -1)
            e = np.nonzero(need)[0]
            # The extra stages of the continuous extension, components first
            # as the step's own.
            Kc = K[:, :, a[e]]
            dop.extra_stages(Kc, np.ascontiguousarray(step.ya[e].T), step.ha[e],
                             problem.extension_rates(a[e]))
            step.F = np.zeros((dop.INTERPOLATOR_POWER, a.size, c))
            step.F[:, e] = dop.extension(Kc, step.ya[e], step.y1a[e], step.ha[e])
            locate(step, events, x_end, which)
            problem.located(step, x_end)
            y_next = step.y1a.copy()
            r = np.nonzero(which >= 0)[0]
            if r.size:
                y_next[r] = step.at(x_end[r], r)
            f_next = problem.advance(step, x_end, which, y_next)
            moved = x_end * step.ha
            idle = (which >= 0) & (moved <= STILL_TIME * np.maximum(1.0, np.abs(t[a])))
            still[a] = np.where(idle, still[a] + 1, 0)
            t[a] = t[a] + moved
            if still[a].max() > STILL_EVENTS:
                j = int(np.argmax(still[a]))
                raise no_progress(problem, int(rows[a[j]]), int(which[j]), float(t[a[j]]))
        else:
            # A quiet step (most of them): no event within it; the step's end
            # is the new state.
            x_end = which = None
            y_next = step.y1a
            f_next = problem.advance(step, None, None, y_next)
            t[taken] = t[taken] + step.ha
            still[taken] = 0
        y[taken] = y_next
        f[taken] = f_next
        h[taken] = step.ha * grow
        gone = problem.done(step, which)
        if gone.any():
            done = np.nonzero(gone)[0]
            problem.finish(done, rows[done], t[done], y[done])
            keep = ~gone
            rows, t, y, f = rows[keep], t[keep], y[keep], f[keep]
            h, rejected, still = h[keep], rejected[keep], still[keep]
            problem.keep(keep)
    if rows.size:  # out of steps: where they got to
        problem.finish(np.arange(rows.size), rows, t, y)


__all__ = ["STILL_EVENTS", "STILL_TIME", "Event", "Step", "integrate", "locate", "no_progress"]
