"""The exact solver's gripping stretches: time and distance as integrals over
speed.

While the tyres grip, the run is an autonomous ODE in the vehicle speed alone,
``dv/dt = a(v)`` with ``a`` the power-limited acceleration of eq 15, and
within each CVT phase (eqs 16-26) ``a`` is a smooth function of ``v``. The
phase boundaries are known speeds, so time and distance are integrals in
speed,

    t(v) = integral dv / a(v),        s(v) = integral v dv / a(v),

taken phase by phase between exact boundaries with Gauss-Legendre quadrature.
Each phase ``[lo, b]`` is mapped by ``v = c - (c - lo) exp(-w)``, so that
``dv = (c - v) dw`` and the integrands become ``(c - v) / a(v)`` and
``v (c - v) / a(v)``:

* where ``a`` falls to zero inside the phase (a top speed ``v*`` limited by
  the resistances), ``c = v*``: the integrand is smooth in ``w`` and ``w``
  runs to infinity (the time to ``v*`` is infinite; the distance is covered
  in finite time);
* otherwise ``c = b + min(delta, b - lo)`` with ``delta = a(b) / -a'(b)`` the
  distance to where ``a`` would reach zero just past the phase's end. When
  ``a`` is tiny there (a root just beyond the end), ``c`` sits on that root and
  the panels in ``w`` are graded towards it; when it is not, the map is
  nearly linear. Panels where ``dt/dw`` varies steeply are halved until they
  converge (a car that barely moves off).

The traversal time solves ``s(v) = distance`` by Newton's method inside the
panel holding the distance. All of it is vectorised over the designs of a
batch, each with its own inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np
from numpy.polynomial.legendre import leggauss, legvander

from cvtsim.model.limits import (
    GOVERNOR,
    HOLD,
    LIFT,
    ONSET,
    RESISTANCE,
    accel,
    in_phases,
    is_one_of,
    scan,
)
from cvtsim.model.model import Model
from cvtsim.physics.cvt import SHIFTING


@lru_cache(maxsize=16)
def legendre_rows(n):
    """Rows of the discrete Legendre transform at n Gauss-Legendre nodes that
    give the coefficients of degree 0, n - 2 and n - 1 of the interpolant."""
    x, w = leggauss(n)
    k = np.array([0, n - 2, n - 1])
    return ((2 * k + 1) / 2.0)[:, None] * (w[:, None] * legvander(x, n - 1)[:, k]).T


@lru_cache(maxsize=16)
def gauss_legendre(n):
    """Nodes and weights of n-point Gauss-Legendre quadrature on [-1, 1]."""
    return leggauss(n)


@dataclass
class _Phase:
    """The quadrature of (ratio, phase) pairs of a batch: each pair one phase
    of the run at one ratio."""

    p: np.ndarray  #: (k,) the pairs' phases
    rows: np.ndarray  #: (k,) the pairs' rows (designs) in the batch
    model: Model  #: (k rows) the pairs' designs
    lo: np.ndarray  #: (k, 1) start speed
    c: np.ndarray  #: (k, 1) centre of the map v = c - (c - lo) exp(-w)
    span: np.ndarray  #: (k, 1) c - lo
    root: np.ndarray  #: (k, 1) whether the phase ends at a root of eq 15 (c = v*)
    a1: np.ndarray  #: (k, 1) a'(v*) (root rows)
    a2: np.ndarray  #: (k, 1) a''(v*) (root rows)
    edges: np.ndarray  #: (k, P + 1) panel edges in w
    t: np.ndarray  #: (k, P) time in each panel
    s: np.ndarray  #: (k, P) distance in each panel
    switch: float
    tail: float

    def integrand(self, w, rows=slice(None)):
        """dt/dw, ds/dw and v at w (shape (k', m)) for a subset of rows."""
        c, span, root = self.c[rows], self.span[rows], self.root[rows]
        e = span * np.exp(-w)  # c - v, without cancellation
        v = c - e
        a, = in_phases(accel, self.model.take(rows), v, self.p[rows])
        if root.any():
            # Near v* eq 15 is lost in rounding; use a = a1 (v - v*) + a2/2 (v - v*)^2.
            taylor = e * (-self.a1[rows] + 0.5 * self.a2[rows] * e)
            a = np.where(root & (e < self.switch * span), taylor, a)
        qt = e / a
        return qt, v * qt, v

    def integrate_to(self, wa, wb, rows=slice(None), gl=None):
        """Time and distance from wa to wb (shape (k',)), and dt/dw, ds/dw at wb."""
        x, wt = gl
        half = 0.5 * (wb - wa)
        w = np.concatenate([(0.5 * (wa + wb))[:, None] + half[:, None] * x, wb[:, None]],
                           axis=1)
        qt, qs, _ = self.integrand(w, rows)
        return ((qt[:, :-1] * wt).sum(axis=-1) * half, (qs[:, :-1] * wt).sum(axis=-1) * half,
                qt[:, -1], qs[:, -1])

    def integrate(self, wa, wb, rows=slice(None), gl=None, spread=False):
        """Time and distance from wa to wb (shape (k', m)), GL per entry; with
        ``spread``, also the ratio of the largest to the smallest dt/dw at
        each entry's nodes."""
        x, wt = gl
        half = 0.5 * (wb - wa)
        w = (0.5 * (wa + wb))[..., None] + half[..., None] * x
        shape = w.shape
        qt, qs, _ = self.integrand(w.reshape(shape[0], -1), rows)
        qt, qs = qt.reshape(shape), qs.reshape(shape)
        out = (qt * wt).sum(axis=-1) * half, (qs * wt).sum(axis=-1) * half
        if spread:
            with np.errstate(divide="ignore", invalid="ignore"):
                # How far dt/dw varies over each panel, and how much of it its
                # two highest Legendre coefficients (from the nodes) carry.
                ratio = qt.max(axis=-1) / qt.min(axis=-1)  # (dt/dw > 0 while gripping)
                c = qt @ legendre_rows(x.size).T
                tail = (np.abs(c[..., 1]) + np.abs(c[..., 2])) / np.abs(c[..., 0])
            out += (np.maximum(ratio, np.where(tail > self.tail, np.inf, 1.0)),)
        return out

    def subset(self, k):
        """The pairs ``k`` (indices) as a _Phase of their own."""
        return _Phase(self.p[k], self.rows[k], self.model.take(k), self.lo[k],
                      self.c[k], self.span[k], self.root[k], self.a1[k], self.a2[k],
                      self.edges[k], self.t[k], self.s[k], self.switch, self.tail)

    def refine(self, gl, acc):
        """Panels on which dt/dw varies by more than ``acc.refine_spread`` are
        halved, and halved again, until the two halves add up to the whole to
        ``acc.refine_tol`` (relative to the pair's time and distance in the
        phase): eq 15 nearly zero near a phase's start (a car that barely
        moves off), which the map does not grade towards. Returns the pairs
        so refined as a _Phase of their own (with as many panels as the most
        refined needs, the rest zero-width), or None; they are removed from
        this one."""
        suspect = self.spread > acc.refine_spread
        rows = np.nonzero(suspect.any(axis=1))[0]
        if rows.size == 0:
            return None
        scale_t = acc.refine_tol * (np.abs(self.t[rows]).sum(axis=1) + 1e-3)
        scale_s = acc.refine_tol * (np.abs(self.s[rows]).sum(axis=1) + 1e-3)
        # Panels as flat lists: (pair among rows, wa, wb, t, s).
        P = self.edges.shape[1] - 1
        pair = np.repeat(np.arange(rows.size), P)
        wa, wb = self.edges[rows, :-1].ravel(), self.edges[rows, 1:].ravel()
        t, s = self.t[rows].ravel(), self.s[rows].ravel()
        todo = suspect[rows].ravel()
        done = [(pair[~todo], wa[~todo], wb[~todo], t[~todo], s[~todo])]
        pair, wa, wb, t, s = pair[todo], wa[todo], wb[todo], t[todo], s[todo]
        for _ in range(acc.refine_levels):
            if pair.size == 0:
                break
            mid = 0.5 * (wa + wb)
            ends = np.stack([wa, mid, wb], axis=1)
            tt, ss = self.integrate(ends[:, :-1], ends[:, 1:], rows=rows[pair], gl=gl)
            ok = ((np.abs(tt.sum(axis=1) - t) <= scale_t[pair])
                  & (np.abs(ss.sum(axis=1) - s) <= scale_s[pair]))
            last = _ == acc.refine_levels - 1
            # A pair with refine_panels panels already stops there: where eq 15
            # is a rounding error away from zero (a car that cannot quite move
            # off) the halves never agree to refine_tol.
            panels = np.bincount(pair, minlength=rows.size)[pair]
            for x_ in done:
                panels += np.bincount(x_[0], minlength=rows.size)[pair]
            ok |= panels >= acc.refine_panels
            for half, (a_, b_) in enumerate(((wa, mid), (mid, wb))):
                keep = ok | last
                done.append((pair[keep], a_[keep], b_[keep], tt[keep, half], ss[keep, half]))
            again = ~ok
            pair = np.concatenate([pair[again], pair[again]])
            wa, wb = np.concatenate([wa[again], mid[again]]), np.concatenate([mid[again], wb[again]])
            t, s = np.concatenate([tt[again, 0], tt[again, 1]]), np.concatenate([ss[again, 0], ss[again, 1]])
        pair, wa, wb, t, s = (np.concatenate(x) for x in zip(*done))
        order = np.lexsort((wa, pair))
        pair, wa, wb, t, s = pair[order], wa[order], wb[order], t[order], s[order]
        counts = np.bincount(pair, minlength=rows.size)
        width = int(counts.max())
        slot = np.arange(pair.size) - np.repeat(np.cumsum(counts) - counts, counts)
        out = self.subset(rows)
        w_end = self.edges[rows, -1:]
        out.edges = np.repeat(w_end, width + 1, axis=1)
        out.edges[pair, slot] = wa
        out.t = np.zeros((rows.size, width))
        out.s = np.zeros((rows.size, width))
        out.t[pair, slot], out.s[pair, slot] = t, s
        keep = np.setdiff1d(np.arange(len(self.p)), rows)
        rest = self.subset(keep)
        self.__dict__.update(rest.__dict__)
        return out


def _phase_quadrature(model, p, rows, lo, b, root, acc, gl):
    """Set up and integrate the phases ``p`` over [lo, b] of ``rows`` (pairs)."""
    g = model.take(rows)
    lo, b, root = lo[:, None], b[:, None], root[:, None]
    length = b - lo
    h = acc.slope_step * length
    xs = np.concatenate([b, b - h, b - 2.0 * h], axis=1)
    av, = in_phases(accel, g, xs, p)
    # One-sided (the phase formula may not extend smoothly past b).
    slope = (3.0 * av[:, :1] - 4.0 * av[:, 1:2] + av[:, 2:]) / (2.0 * h)
    curv = (av[:, :1] - 2.0 * av[:, 1:2] + av[:, 2:]) / (h * h)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(slope < 0.0, av[:, :1] / -slope, np.inf)
    c = np.where(root, b, b + np.minimum(delta, length))
    span = c - lo
    with np.errstate(divide="ignore"):
        w_end = np.where(root, acc.root_span, np.log(span / np.where(root, 1.0, c - b)))
    P = acc.root_panels if root.any() else (
        acc.parts_shift_panels if model.cvt_model == "parts" and np.any(p == SHIFTING)
        else acc.panels)
    k = np.arange(P + 1)
    uniform = k / P
    graded = (2.0 ** k - 1.0) / (2.0 ** P - 1.0)
    edges = w_end * np.where(root, graded, uniform)
    ph = _Phase(p, rows, g, lo, c, span, root, slope, curv, edges, None, None,
                acc.root_switch, acc.refine_tail)
    ph.t, ph.s, ph.spread = ph.integrate(edges[:, :-1], edges[:, 1:], gl=gl, spread=True)
    refined = ph.refine(gl, acc)
    return [x for x in (ph, refined) if x is not None and len(x.p)]


@dataclass
class Segment:
    """A gripping stretch of the run for each ratio of a batch."""

    top: np.ndarray  #: speed at which the stretch ends [m/s]
    kind: np.ndarray  #: a limits.Stop
    t_end: np.ndarray  #: time at that speed (inf for RESISTANCE)
    s_end: np.ndarray
    traversal: np.ndarray  #: time at the distance, NaN if not within the stretch
    speed_at_distance: np.ndarray
    phases: list  #: the _Phase objects
    t0: np.ndarray
    s0: np.ndarray
    v0: np.ndarray
    top_speed: np.ndarray  #: eq 15's top speed from v0 (ignoring slip)
    top_kind: np.ndarray


def grip(model, v0, t0, s0, distance, acc):
    """Integrate gripping runs from speeds ``v0`` (times ``t0``, distances ``s0``)
    until they slip, their front wheels lift or they reach their top speed;
    vectorised over the designs of ``model``."""
    n = len(model)
    gl = gauss_legendre(acc.nodes)
    bounds = model.bounds()
    top, kind, onset, lift = scan(model, v0, acc)
    slips = ~np.isnan(onset)
    stop = np.where(slips, onset, top)
    stop_kind = np.where(slips, ONSET, kind)
    # The front wheels lifting first (the scan finds it below the onset and
    # the top) ends the stretch there.
    lifts = ~np.isnan(lift)
    if lifts.any():
        stop = np.where(lifts, lift, stop)
        stop_kind = np.where(lifts, LIFT, stop_kind)
    phases = []
    # Every (ratio, phase) pair the stretch passes through, at once (by phase).
    lo = np.maximum(bounds[:, :4], v0[:, None])
    b = np.minimum(bounds[:, 1:], stop[:, None])
    phase, rows = np.nonzero((b > lo).T)
    lo, b = lo[rows, phase], b[rows, phase]
    root = (stop_kind[rows] == RESISTANCE) & (b == stop[rows])
    # Pairs that end at a root and pairs that do not get panels of their own.
    for sel in (root, ~root):
        if not sel.any():
            continue
        phases += _phase_quadrature(model, phase[sel], rows[sel], lo[sel], b[sel],
                                    root[sel], acc, gl)
    nP = max([acc.panels, acc.root_panels] + [ph.t.shape[1] for ph in phases])
    T = np.zeros((n, 4, nP))
    S = np.zeros((n, 4, nP))
    for ph in phases:
        P = ph.t.shape[1]
        T[ph.rows, ph.p, :P] = ph.t
        S[ph.rows, ph.p, :P] = ph.s
    cum_t = t0[:, None] + np.cumsum(T.reshape(n, -1), axis=1)
    cum_s = s0[:, None] + np.cumsum(S.reshape(n, -1), axis=1)
    t_end = cum_t[:, -1].copy()
    s_end = cum_s[:, -1].copy()
    traversal = np.full(n, np.nan)
    v_dist = np.full(n, np.nan)

    # -- the distance inside the stretch: Newton in the panel that holds it
    inside = (cum_s[:, -1] >= distance) & (s0 < distance)
    if inside.any():
        j = np.argmax(cum_s >= distance, axis=1)
        for ph in phases:
            i = np.nonzero(inside[ph.rows] & (j[ph.rows] // nP == ph.p))[0]
            if i.size == 0:
                continue
            r = ph.rows[i]
            k = j[r] % nP
            wa, wb = ph.edges[i, k], ph.edges[i, k + 1]
            p = ph.p[i]
            s_a = cum_s[r, j[r]] - S[r, p, k]
            t_a = cum_t[r, j[r]] - T[r, p, k]
            frac = np.clip((distance - s_a) / S[r, p, k], 0.0, 1.0)
            # From rest (the first panel of a run that starts at v = 0) s grows
            # as w^2: a linear guess deep inside that panel overshoots, and
            # Newton then only halves its way back (1e-6 m came out 12 % long).
            rest = (wa == 0.0) & (ph.lo[i, 0] == 0.0)
            w = wa + (wb - wa) * np.where(rest, np.sqrt(frac), frac)
            t_at = np.empty(i.size)
            # The designs still converging (each iterates until it has).
            act = np.arange(i.size)
            before = np.full(i.size, np.nan)  # each design's previous move in w
            for _ in range(max(1, acc.newton)):
                # The integral to w and the integrand at w in one evaluation.
                w_a, w_b, w_k = wa[act], wb[act], w[act]
                t_part, s_part, qt, qs = ph.integrate_to(w_a, w_k, rows=i[act], gl=gl)
                step = (s_a[act] + s_part - distance) / qs
                w_new = np.clip(w_k - step, w_a, w_b)
                moved = np.abs(w_new - w_k)
                # The time at the new w to first order in the (last, tiny) step.
                t_at[act] = t_part + qt * (w_new - w_k)
                w[act] = w_new
                # Converged once the move, or the next one as Newton's quadratic
                # convergence predicts it (m_next = m^3 / m_before^2), is within
                # newton_tol: the first-order time above is then as close.
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                    next_move = moved * (moved / before[act]) ** 2  # (NaN: no move before)
                going = ~((moved <= acc.newton_tol * np.abs(w_new))
                          | (next_move <= acc.newton_tol * np.abs(w_new)))
                if not going.any():
                    break
                before[act] = moved
                act = act[going]
            traversal[r] = t_a + t_at
            v_dist[r] = (ph.c[i] - ph.span[i] * np.exp(-w[:, None]))[:, 0]
    done = s0 >= distance
    # -- beyond the stretch at constant speed (governor, hold, or v* to rounding)
    const = (~inside & ~done & is_one_of(stop_kind, GOVERNOR, HOLD, RESISTANCE) & (stop > 0))
    traversal[const] = t_end[const] + (distance - s_end[const]) / stop[const]
    v_dist[const] = stop[const]
    t_end[stop_kind == RESISTANCE] = np.inf
    s_end[stop_kind == RESISTANCE] = np.inf
    return Segment(stop, stop_kind, t_end, s_end, traversal, v_dist, phases, t0, s0, v0,
                    top, kind)



def grip_blocks(model, v0, t0, s0, distance, acc):
    """:func:`grip` block by block (``acc.block`` designs), without the
    quadrature objects a series needs."""
    n = len(model)
    if n <= acc.block:
        return grip(model, v0, t0, s0, distance, acc)
    segs = [grip(model.take(b), v0[b], t0[b], s0[b], distance, acc)
            for b in (slice(i, i + acc.block) for i in range(0, n, acc.block))]
    cat = {f.name: np.concatenate([getattr(s, f.name) for s in segs])
           for f in fields(Segment) if f.name != "phases"}
    return Segment(phases=[], **cat)

