"""The time series of one exact run, sampled from the exact solution:
``samples`` points per quadrature panel and per slip piece, plus every phase
change, the distance and the end of the run. The columns come from
:func:`cvtsim.model.phases.series_columns`, as the stepping solver's do."""

from __future__ import annotations

import numpy as np

from cvtsim.model import phases
from cvtsim.model.launch import SLIDE
from cvtsim.model.limits import GOVERNOR, HOLD, LIFT, NONE, RESISTANCE
from cvtsim.physics.cvt import PHASES
from cvtsim.results.run import SlipSpan
from cvtsim.solvers.dop853 import dense
from cvtsim.solvers.exact.quadrature import gauss_legendre


def _sliding_at(rec, time):
    """(phase, tyre surface speed) of slide ``rec`` at ``time``, from the
    step holding it (its continuous extension), or None."""
    if rec is None or not rec.steps:
        return None
    for p_, t_old, h, x_end, y_old, F in rec.steps:
        if t_old <= time <= t_old + x_end * h:
            frac = (time - t_old) / h if h > 0 else 0.0
            z = dense(y_old[None, :], F[:, None, :], np.array([frac]))
            return int(p_), float(z[0, 1])
    return None


def _grip_to(model, cols, end):
    """The row at time ``end`` of a gripping run from its last row of
    ``cols``: dv/dt = eq 15, ds/dt = v, integrated to rounding."""
    from scipy.integrate import solve_ivp  # noqa: PLC0415

    t0, s0, v0 = float(cols[0][-1]), float(cols[1][-1]), float(cols[2][-1])

    def rates(_, z):
        p = int(phases.phase_at(model, z[0]))
        return [float(phases.grip(model, p, z[0], margin=False)) if p < 4 else 0.0, z[0]]

    sol = solve_ivp(rates, (t0, end), [v0, s0], method="DOP853", rtol=1e-12, atol=1e-12)
    v, s = float(sol.y[0, -1]), float(sol.y[1, -1])
    return end, s, v, v, int(phases.phase_at(model, v)), False


def build_series(model, parts, out, settings, acc, samples):
    """Rows (t, s, v, vw, phase, slipping) along the run, as arrays in time
    order, the slip spans and the phase starts (name, t, s, v)."""
    end = float(out.end_time[0])
    gl = gauss_legendre(acc.nodes)
    chunks = []  # (t, s, v, vw, phase, slipping) arrays
    starts = []
    slips = []

    def start(p, t, s, v):
        name = PHASES[p]
        if not starts or starts[-1][0] != name:
            starts.append((name, float(t), float(s), float(v)))

    def add(t, s, v, vw, p, slipping):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = t.size

        def full(x, dtype=float):
            return x if np.ndim(x) else np.full(n, x, dtype=dtype)

        chunks.append((t, full(s), full(v), full(vw), full(p, int), full(slipping, bool)))

    last_slip = None
    for kind, *what in parts:
        if kind == "launch":  # the clutch slipping (clutch_model = "parts")
            run, i = what
            start(0, 0.0, 0.0, 0.0)
            for t_, z, mode in run.samples[i]:
                add(t_, z[:, 2], z[:, 0], z[:, 1], 0, mode == SLIDE)
            slips.extend(SlipSpan(*x) for x in run.slides[i])
            continue
        if kind == "slip":
            rec = what[0]
            last_slip = rec
            if rec.steps:
                phase = np.array([st[0] for st in rec.steps])
                t_old = np.array([st[1] for st in rec.steps])
                h = np.array([st[2] for st in rec.steps])
                x_end = np.array([st[3] for st in rec.steps])
                y_old = np.stack([st[4] for st in rec.steps])
                F = np.stack([st[5] for st in rec.steps], axis=1)
                for p_, t_, y_ in zip(phase, t_old, y_old):
                    start(int(p_), t_, y_[2], y_[0])
                for frac in (0.0, 1.0 / 3.0, 2.0 / 3.0):
                    z = dense(y_old, F, frac * x_end)
                    add(t_old + frac * x_end * h, z[:, 2], z[:, 0], z[:, 1], phase, True)
            if slips and slips[-1].end_time == rec.t0:  # (a launch's slide goes on)
                first = slips.pop()
                slips.append(SlipSpan(first.start_time, rec.t_end, first.start_distance,
                                      rec.s_end, first.start_speed, rec.v_end))
            else:
                slips.append(SlipSpan(rec.t0, rec.t_end, rec.s0, rec.s_end, rec.v0, rec.v_end))
            if (rec.timed_out or rec.lifted) and rec.steps:
                # Still sliding at max_time (or where the front wheels lift):
                # the last row is the slide's end.
                z = dense(y_old[-1:], F[:, -1:], x_end[-1:])
                add(rec.t_end, z[:, 2], z[:, 0], z[:, 1], phase[-1:], True)
                continue
            add(rec.t_end, rec.s_end, rec.v_end, rec.v_end, int(phases.phase_at(model, rec.v_end)),
                False)
            continue
        if kind == "decel":
            dec = what[0]
            for p_, ta, tb, sol in dec.pieces:
                z0 = sol(ta)
                start(p_, ta, z0[1], z0[0])
                ts = np.linspace(ta, min(tb, end), samples + 1)
                z = sol(ts)
                add(ts, z[1], z[0], z[0], p_, False)
            if dec.t_top is not None and dec.t_top < end:
                ts = np.linspace(dec.t_top, end, samples + 1)
                p_ = int(phases.phase_at(model, dec.v_end))
                start(p_, dec.t_top, dec.s_top, dec.v_end)
                add(ts, dec.s_top + dec.v_end * (ts - dec.t_top), dec.v_end, dec.v_end, p_,
                    False)
            continue
        seg, i = what
        t0 = float(seg.t0[i])
        s0 = float(seg.s0[i])
        lin = np.linspace(0.0, 1.0, samples + 1)
        pieces = []  # (phase, quadrature, pair, t and s from each panel's start, w)
        for ph in seg.phases:
            js = np.nonzero(ph.rows == i)[0]
            if js.size == 0:
                continue
            edges = ph.edges[js]
            w = edges[:, :-1, None] + (edges[:, 1:] - edges[:, :-1])[:, :, None] * lin
            wa = np.broadcast_to(edges[:, :-1, None], w.shape)
            tp, sp = ph.integrate(wa.reshape(js.size, -1), w.reshape(js.size, -1), rows=js,
                                  gl=gl)
            for n, j in enumerate(js):
                pieces.append((int(ph.p[j]), ph, int(j), tp[n].reshape(w.shape[1:]),
                               sp[n].reshape(w.shape[1:]), w[n]))
        for p_, ph, j, tp, sp, w in sorted(pieces, key=lambda piece: piece[0]):
            start(p_, t0, s0, float(ph.lo[j, 0]))
            t_start, s_start = [], []
            for k in range(w.shape[0]):
                t_start.append(t0)
                s_start.append(s0)
                t0 += ph.t[j, k]
                s0 += ph.s[j, k]
            tt = (np.array(t_start)[:, None] + tp).ravel()
            ss = (np.array(s_start)[:, None] + sp).ravel()
            vv = (ph.c[j] - ph.span[j] * np.exp(-w)).ravel()
            # (Refined pairs are padded with panels of no width: no samples there.)
            wide = np.repeat(ph.edges[j, 1:] > ph.edges[j, :-1], w.shape[1])
            keep = (tt <= end) & wide
            add(tt[keep], ss[keep], vv[keep], vv[keep], p_, False)
        kind_ = int(seg.kind[i])
        if kind_ == RESISTANCE:
            # The run ends at the distance: drop what lies beyond and add it exactly.
            if out.traversal[0] == out.traversal[0]:
                tr = float(out.traversal[0])
                chunks = [tuple(c[m] for c in chunk) for chunk in chunks
                          for m in [chunk[0] < tr]]
                last = next((int(c[4][-1]) for c in reversed(chunks) if c[0].size), 0)
                vd = float(out.speed_at_distance[0])
                state = _sliding_at(last_slip, tr) if tr < float(seg.t0[i]) else None
                if state is None:
                    add(tr, settings.distance, vd, vd, last, False)
                else:  # the distance was covered during the slide before
                    add(tr, settings.distance, vd, state[1], state[0], True)
        elif kind_ in (GOVERNOR, HOLD):
            v = float(seg.top[i])
            p = int(phases.phase_at(model, v))
            start(p, t0, s0, v)
            ts = np.linspace(t0, max(end, t0), samples + 1)
            add(ts, s0 + v * (ts - t0), v, v, p, False)
        elif kind_ == LIFT:
            # The front wheels lift: the run ends there, its last row.
            v = float(seg.top[i])
            p = int(phases.phase_at(model, v))
            start(p, t0, s0, v)
            add(float(seg.t_end[i]), float(seg.s_end[i]), v, v, p, False)
        elif kind_ == NONE:
            # Cannot start: either eq 15 is not positive at rest, or the tyres
            # slip at rest (and their sliding grip cannot move the car): then
            # the wheels spin where the car stands.
            spinning = model.clutch_model != "parts" and bool(phases.grip(model, 0, 0.0)[1] > 0.0)
            add(0.0, 0.0, 0.0, 0.0, 0, spinning)
            start(0, 0.0, 0.0, 0.0)
    if not starts:
        start(0, 0.0, 0.0, 0.0)
    tr = float(out.traversal[0])
    if tr == tr and tr <= end and not any((c[0] == tr).any() for c in chunks):
        # The row at the distance, wherever the run covers it (in a slide
        # that ends the run there, or in a gripping stretch that goes on to
        # a slip): the phase and slip tables end on it.
        vd = float(out.speed_at_distance[0])
        state = None
        for kind, *what in parts:
            if kind == "slip" and what[0].t0 <= tr <= what[0].t_end:
                state = _sliding_at(what[0], tr)
        if state is None:
            add(tr, settings.distance, vd, vd, int(phases.phase_at(model, vd)), False)
        else:
            add(tr, settings.distance, vd, state[1], state[0], True)
    cols = [np.concatenate([c[k] for c in chunks]) for k in range(6)]
    order = np.argsort(cols[0], kind="stable")
    cols = [c[order] for c in cols]
    k = int(np.searchsorted(cols[0], end, side="right"))
    if 0 < k < cols[0].size and cols[0][k - 1] < end and not cols[5][k - 1] \
            and cols[2][k - 1] > 0.0:
        # A gripping run that ends (at max_time) between two of its samples,
        # still short of its top speed: its last row is carried to the end
        # on eq 15 itself (a short stretch, well within one panel).
        cols = [c[:k] for c in cols]
        cols = [np.append(c, x) for c, x in zip(cols, _grip_to(model, cols, end))]
    # Adjacent panels share an end: keep one row of it (a phase change keeps
    # both sides, with their own phase).
    t, phase, slipping = cols[0], cols[4], cols[5]
    again = np.concatenate([[False], (t[1:] == t[:-1]) & (phase[1:] == phase[:-1])
                            & (slipping[1:] == slipping[:-1])])
    return [c[~again] for c in cols], slips, starts
