"""The exact solver: the model of :mod:`cvtsim.model` integrated to rounding
error instead of stepped.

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

* where ``a`` falls to zero inside the phase (drag-limited top speed ``v*``),
  ``c = v*``: the integrand is smooth in ``w`` and ``w`` runs to infinity
  (the time to ``v*`` is infinite; the distance is covered in finite time);
* otherwise ``c = b + min(delta, b - lo)`` with ``delta = a(b) / -a'(b)`` the
  distance to where ``a`` would reach zero just past the phase's end. When
  ``a`` is tiny there (a root just beyond the end), ``c`` sits on that root and
  the panels in ``w`` are graded towards it; when it is not, the map is
  nearly linear.

The traversal time solves ``s(v) = distance`` by Newton's method inside the
panel holding the distance. All of this is vectorised over gearbox ratios;
eq 15, the slip margin and the sliding rates come from the model's lean
per-phase forms (:meth:`Model.grip_kernel`, :meth:`Model.sliding_kernel`:
its equations with their constants folded, equal to rounding), and a large
batch is shared out to one worker process per CPU.

Where the tyres slip (eq 15 above eq 28, found as a root of the margin), the
two-state system of section IV.D (vehicle speed by eq 28 with ``mu_k``, tyre
surface speed by eq 29; distance alongside) is integrated by DOP853 (scipy's
8th-order Runge-Kutta coefficients, error estimate and step control, at tight
tolerances), vectorised over all the ratios that slip, each with its own step
size, in pieces inside which the tyre surface speed keeps its CVT phase (so
the right-hand side is smooth in each): events located on the method's
continuous extension end a piece where the surface speed is back down to the
vehicle speed (grip), where it crosses a phase boundary, where the governor
releases the wheels, and record the distance. The same reading of the model
also covers three rarer cases the stepping solver meets as a chatter:

* wheels held at a phase boundary that eq 29 cannot cross (positive below,
  negative above it, e.g. a poor fixed-ratio CVT efficiency at the end of
  shifting), as the governor holds them;
* tyres sliding with no sliding speed (eq 15 above eq 28 but eq 29 slowing the
  wheels below the vehicle: the sliding drive is weaker than the gripping
  one in the clutching phase), the car at eq 28 with ``mu_k``;
* a slide that carries the car past its top speed (eq 28 leaves drag out),
  after which the gripping run slows down to it (``solve_ivp``, one ratio
  at a time).

The quadrature then takes over from the speed at which the tyres grip again;
slip may recur. :func:`_slip` is the same sliding integration with
``scipy.integrate.solve_ivp``, one ratio at a time, kept as a reference for
the tests.

The reading of the model (the phase and slip rules) is the one in
:mod:`cvtsim.model`; only the integration differs from
:mod:`cvtsim.solvers.stepping`.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, fields
from functools import lru_cache, partial

import numpy as np
from numpy.polynomial.legendre import leggauss, legvander

from ..cvt import GOVERNED, PHASES
from ..dynamics import wheel_angular_acceleration
from ..model import Model
from ..results import (CANNOT_START, COMPLETED, DISTANCE_NOT_COVERED, PhaseSpan,
                       RunResult, SlipSpan)
from ..vehicle import RunSettings, Vehicle
from . import dop853_tableau as _dop
from .common import cannot_start_message

# How a grip segment ends.
GOVERNOR, DRAG, HOLD, NONE, ONSET, DECEL = range(6)
_LIMIT = {GOVERNOR: "governor", DRAG: "drag", HOLD: "drag", NONE: "none", DECEL: "drag"}


def _is(kind, *kinds):
    """Whether each entry of ``kind`` is one of ``kinds`` (np.isin, without
    its fixed cost on small arrays)."""
    out = kind == kinds[0]
    for k in kinds[1:]:
        out |= kind == k
    return out


@dataclass(frozen=True)
class Accuracy:
    """Discretisation of the exact solver. The defaults converge the traversal
    time to well below 1e-6 s (see tests/test_exact.py)."""

    #: Gauss-Legendre nodes per panel.
    nodes: int = 10
    #: Panels per phase (uniform in the mapped variable w).
    panels: int = 3
    #: Panels over which a phase ending at a drag-limited top speed is
    #: integrated, graded geometrically in w up to ``root_span``.
    root_panels: int = 5
    #: w at which the speed equals the drag-limited top speed to rounding:
    #: v* - v = (v* - lo) exp(-36) ~ 2e-16 (v* - lo).
    root_span: float = 36.0
    #: Where v* - v < root_switch (v* - lo), a(v) is taken from its Taylor
    #: expansion about v* (a(v) itself is then lost in rounding).
    root_switch: float = 1e-5
    #: Samples per phase at which eq 15 and the slip margin are checked for a
    #: sign change before the root is polished (Chandrupatla, elementwise).
    #: Within a phase eq 15 is a quadratic or quartic in v (a rational
    #: function while shifting), so a sign change can only hide between
    #: samples as a near-double root closer than 1/samples of the phase.
    samples: int = 48
    #: Samples per phase of a first, coarse look; only the ratios where these
    #: cannot rule out a sign change between them (by the second differences:
    #: see _may_hide_a_root) are sampled again at ``samples``.
    coarse_samples: int = 12
    #: Panels on which dt/dw varies by more than this factor between their
    #: nodes are checked by halving (elsewhere it varies by 2 at most).
    refine_spread: float = 3.0
    #: A halved panel is accepted when its halves add up to it within this
    #: fraction of the pair's time and distance in the phase.
    refine_tol: float = 1e-13
    #: The most halvings of one panel, and the most panels of one phase.
    refine_levels: int = 40
    refine_panels: int = 256
    #: The most Newton iterations for s(v) = distance (quadratic convergence
    #: from a linear first guess inside one panel; they stop once the whole
    #: batch has converged, so a ratio's result may differ in the last bits
    #: with the batch it is in).
    newton: int = 8
    #: Tolerances of the sliding system's integrator (per step, as solve_ivp's):
    #: traversal times to ~1e-12 s for the reference car and ~1e-10 s for the
    #: hardest random vehicles found (tests/test_exact.py).
    rtol: float = 1e-11
    atol: float = 1e-11
    #: First trial step of that integrator [s] (it adapts from there).
    first_step: float = 1e-4
    #: Its longest step [s]. Events are found from the signs at the ends of a
    #: step, so one that comes and goes within a step would be missed; while
    #: the wheels slide with no sliding speed the solution is so smooth that
    #: steps would otherwise grow to seconds.
    max_step: float = 0.05


DEFAULT_ACCURACY = Accuracy()


@lru_cache(maxsize=16)
def _legendre_rows(n):
    """Rows of the discrete Legendre transform at n Gauss-Legendre nodes that
    give the coefficients of degree 0, n - 2 and n - 1 of the interpolant."""
    x, w = leggauss(n)
    k = np.array([0, n - 2, n - 1])
    return ((2 * k + 1) / 2.0)[:, None] * (w[:, None] * legvander(x, n - 1)[:, k]).T


#: A panel whose integrand keeps more than this share in its two highest
#: Legendre coefficients is checked by halving (on the reference car's
#: panels it is 7e-9 in the median and 3e-4 at most).
_TAIL = 1e-3


@lru_cache(maxsize=16)
def _gl(n):
    x, w = leggauss(n)
    return x, w


_MODELS: dict = {}


def _model(vehicle, ratios):
    """Model.of, remembered for the last few (vehicle, ratio array) pairs: the
    solver asks for the same subsets of ratios many times."""
    ratios = np.asarray(ratios, dtype=float)
    key = (id(vehicle), ratios.shape, ratios.tobytes())
    hit = _MODELS.get(key)
    if hit is not None and hit.vehicle is vehicle:
        return hit
    model = Model.of(vehicle, ratios)
    if len(_MODELS) >= 256:
        _MODELS.clear()
    _MODELS[key] = model
    return model


# -- the model, phase by phase --------------------------------------------------

def _accel(model, speed, phase):
    """Eq 15 with the phase (an int) fixed (its formula then holds at the
    phase's ends)."""
    return model.grip_kernel(int(phase))[0](speed)


def _accel_only(model, speed, phase):
    """:func:`_accel` as a tuple (for :func:`_in_phases`)."""
    return (_accel(model, speed, phase),)


def _accel_margin(model, speed, phase):
    """Eq 15 and eq 15 - eq 28 with the phase (an int) fixed."""
    return model.grip_kernel(int(phase))[1](speed)


def _bounds(model):
    """(n, 5) array of phase start speeds 0, V_e, shift start, shift end, governed."""
    b = [np.ravel(x) for x in model.boundaries]
    return np.stack([np.zeros_like(b[0])] + b, axis=1)


def _polish(vehicle, phase, which, ratios, xl, xr, shift=0.0):
    """Root of eq 15 (``which`` = 0) or of the slip margin (1) minus
    ``shift`` in [xl, xr], where it changes sign: :func:`_illinois` on one
    model of all the ratios (scipy's elementwise find_root drops converged
    entries as it goes, so it would rebuild the model at every iteration;
    this costs a tenth of it)."""
    fn = _model(vehicle, ratios).grip_kernel(phase)[1]
    width = xr - xl

    def g(x):
        return fn(xl + x * width)[which] - shift

    x = _illinois(g, g(np.zeros_like(xl)), g(np.ones_like(xl)))
    return xl + x * width


def _in_phases(fn, vehicle, ratios, x, phase):
    """``fn(model, x, phase)`` (a tuple of arrays shaped like ``x``) for rows
    of ``x`` (shape (k, m)) with gearbox ratios ``ratios`` and each its own
    ``phase`` (shape (k,))."""
    if phase.size and (phase == phase[0]).all():
        return fn(_model(vehicle, ratios[:, None]), x, int(phase[0]))
    if np.all(phase[1:] >= phase[:-1]):  # sorted by phase: each phase a slice
        ends = np.searchsorted(phase, np.arange(GOVERNED + 2))
        groups = [(slice(ends[p], ends[p + 1]), p) for p in range(GOVERNED + 1)
                  if ends[p + 1] > ends[p]]
    else:
        groups = [(np.nonzero(phase == p)[0], p) for p in np.unique(phase)]
    out = None
    for k, p in groups:
        res = fn(_model(vehicle, ratios[k][:, None]), x[k], int(p))
        if out is None:
            out = tuple(np.empty(x.shape) for _ in res)
        for whole, part in zip(out, res):
            whole[k] = part
    return out


def _polish_in_phases(vehicle, which, ratios, phase, xl, xr, shift=None):
    """:func:`_polish` for roots each in its own phase."""
    root = np.empty(len(ratios))
    shift = np.zeros(len(ratios)) if shift is None else shift
    for p in np.unique(phase):
        k = np.nonzero(phase == p)[0]
        root[k] = _polish(vehicle, int(p), which, ratios[k], xl[k], xr[k], shift[k])
    return root


def _first_per_row(row, mask):
    """Indices of the first True of ``mask`` for each value of ``row`` (each
    row's entries in phase order), by row."""
    j = np.nonzero(mask)[0]
    return j[np.unique(row[j], return_index=True)[1]]


#: After a slide the tyres grip where the slip margin (eq 15 - eq 28) has
#: come down to zero; evaluated again at that very speed it may come out a
#: rounding error above zero, and a new slide of no length would start, over
#: and over. So a gripping stretch that follows a slide slips again only once
#: the margin exceeds this [m/s^2], a billionth of g: far below anything the
#: model resolves, far above rounding (about 1e-15 of the accelerations).
REGRIP_MARGIN = 1e-8


#: The fewest ratios for which :func:`_scan` takes a coarse look first.
COARSE_MIN = 64


def _scan(vehicle, ratios, bounds, v_from, acc):
    """Where a gripping run from ``v_from`` (per ratio) stops accelerating and
    where it first slips: :func:`_scan_at` with ``acc.coarse_samples`` per
    phase, and again with ``acc.samples`` for the ratios where the coarse
    samples cannot rule out a sign change between them. Batches of fewer than
    :data:`COARSE_MIN` ratios, where a second pass costs more than it saves,
    are sampled at ``acc.samples`` at once."""
    if acc.coarse_samples >= acc.samples or len(ratios) < COARSE_MIN:
        return _scan_at(vehicle, ratios, bounds, v_from, acc, acc.samples)[:3]
    top, kind, onset, unsure = _scan_at(vehicle, ratios, bounds, v_from, acc,
                                        acc.coarse_samples, check=True)
    if unsure.any():
        k = np.nonzero(unsure)[0]
        top[k], kind[k], onset[k] = _scan_at(vehicle, ratios[k], bounds[k], v_from[k], acc,
                                             acc.samples)[:3]
    return top, kind, onset


def _may_hide_a_root(f):
    """For samples ``f`` (shape (pairs, m)) of a smooth function at evenly
    spaced points, whether it may cross zero between two samples of the same
    sign: between them it strays from the straight line through them by at
    most h^2 max|f''| / 8, and h^2 f'' is estimated by the largest second
    difference, taken four times over."""
    d2 = np.abs(f[:, :-2] - 2.0 * f[:, 1:-1] + f[:, 2:]).max(axis=1)
    near = np.minimum(np.abs(f[:, :-1]), np.abs(f[:, 1:])) <= 0.5 * d2[:, None]
    same = (f[:, :-1] > 0.0) == (f[:, 1:] > 0.0)
    return (near & same).any(axis=1)


def _scan_at(vehicle, ratios, bounds, v_from, acc, samples, check=False):
    """Where a gripping run from ``v_from`` (per ratio) stops accelerating and
    where it first slips.

    Returns ``(top, kind, onset)``: the top speed and how it is reached
    (``GOVERNOR``, ``DRAG`` root of eq 15, ``HOLD`` at a phase change where
    eq 15 jumps to <= 0, ``NONE`` cannot start, ``DECEL`` eq 15 already <= 0
    at ``v_from``), and the first speed at which eq 15 exceeds eq 28 (NaN if
    none below the top speed). Same rules as :func:`common.top_speed` and
    :func:`common.slip_onset`.

    Every (ratio, phase) pair the run passes through is sampled at once, at
    ``samples`` points; the top speed is in a ratio's first pair (by phase)
    where eq 15 falls to <= 0, the onset in its first pair up to that one
    where the margin is > 0. With ``check``, also returns which ratios have a
    pair whose samples of eq 15 or of the margin may hide a sign change
    (:func:`_may_hide_a_root`).
    """
    n = len(ratios)
    top = bounds[:, 4].copy()
    kind = np.full(n, GOVERNOR)
    onset = np.full(n, np.nan)
    unsure = np.zeros(n, dtype=bool)
    lo = np.maximum(bounds[:, :4], v_from[:, None])
    hi = bounds[:, 1:]
    phase, row = np.nonzero((hi > lo).T)  # the pairs, by phase (each phase a slice)
    if row.size == 0:
        return top, kind, onset, unsure
    lo, hi = lo[row, phase], hi[row, phase]
    x = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, samples)
    a, margin = _in_phases(_accel_margin, vehicle, ratios[row], x, phase)
    threshold = np.where(v_from[row] > 0.0, REGRIP_MARGIN, 0.0)
    if check:
        hides_top = _may_hide_a_root(a)
        hides_onset = _may_hide_a_root(margin - threshold[:, None])
    # -- top speed: the first sample where eq 15 <= 0
    neg = a <= 0.0
    top_phase = np.full(n, GOVERNED)  # the phase of the pair holding the top
    j = _first_per_row(row, neg.any(axis=1))
    if j.size:
        k = np.argmax(neg[j], axis=1)
        start = k == 0
        i, lo_s, p_s = row[j[start]], lo[j[start]], phase[j[start]]
        top[i] = lo_s
        at_bound = lo_s == bounds[i, p_s]
        kind[i] = np.where(lo_s == 0.0, NONE, np.where(at_bound, HOLD, DECEL))
        # A run that starts on a phase boundary (a slide ended there) is held
        # there only if eq 15 of the phase below pushes it up to it; if it
        # pulls it down too, the car slows down through the boundary.
        here = np.nonzero(at_bound & (lo_s == v_from[i]) & (lo_s > 0.0))[0]
        if here.size:
            below = _grip_at(vehicle, ratios[i[here]], lo_s[here], p_s[here] - 1, 0)
            kind[i[here[below <= 0.0]]] = DECEL
        jj, kk = j[~start], k[~start]
        if jj.size:
            root = x[jj, kk].copy()
            inexact = a[jj, kk] != 0.0
            if inexact.any():
                js, ks = jj[inexact], kk[inexact]
                root[inexact] = _polish_in_phases(vehicle, 0, ratios[row[js]], phase[js],
                                                  x[js, ks - 1], x[js, ks])
            top[row[jj]] = root
            kind[row[jj]] = DRAG
        top_phase[row[j]] = phase[j]
    # -- slip onset: the first sample where the margin > 0 (after a slide:
    # > REGRIP_MARGIN), below the top
    pos = margin > threshold[:, None]
    j = _first_per_row(row, pos.any(axis=1) & (phase <= top_phase[row]))
    if j.size:
        k = np.argmax(pos[j], axis=1)
        r_on = x[j, 0].copy()
        mid = k > 0
        if mid.any():
            jm, km = j[mid], k[mid]
            root = x[jm, km].copy()
            inexact = margin[jm, km] != threshold[jm]
            if inexact.any():
                js, ks = jm[inexact], km[inexact]
                root[inexact] = _polish_in_phases(vehicle, 1, ratios[row[js]], phase[js],
                                                  x[js, ks - 1], x[js, ks], threshold[js])
            r_on[mid] = root
        i = row[j]
        below = r_on < np.where(phase[j] == top_phase[i], top[i], np.inf)
        onset[i[below]] = r_on[below]
    if check:
        # Only the pairs up to the one holding the top speed, and for the
        # onset up to the one where the margin first exceeds zero, matter.
        onset_phase = top_phase.copy()
        if j.size:
            onset_phase[row[j]] = phase[j]
        matters = ((hides_top & (phase <= top_phase[row]))
                   | (hides_onset & (phase <= onset_phase[row])))
        unsure[row[matters]] = True
    return top, kind, onset, unsure


# -- quadrature ---------------------------------------------------------------------

@dataclass
class _Phase:
    """The quadrature of (ratio, phase) pairs of a batch: each pair one phase
    of the run at one ratio."""

    p: np.ndarray  #: (k,) the pairs' phases
    rows: np.ndarray  #: (k,) the pairs' rows (ratios) in the batch
    vehicle: Vehicle
    ratios: np.ndarray  #: (k,) the pairs' gearbox ratios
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

    def integrand(self, w, rows=slice(None)):
        """dt/dw, ds/dw and v at w (shape (k', m)) for a subset of rows."""
        c, span, root = self.c[rows], self.span[rows], self.root[rows]
        e = span * np.exp(-w)  # c - v, without cancellation
        v = c - e
        a, = _in_phases(_accel_only, self.vehicle, self.ratios[rows], v, self.p[rows])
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
                c = qt @ _legendre_rows(x.size).T
                tail = (np.abs(c[..., 1]) + np.abs(c[..., 2])) / np.abs(c[..., 0])
            out += (np.maximum(ratio, np.where(tail > _TAIL, np.inf, 1.0)),)
        return out

    def subset(self, k):
        """The pairs ``k`` (indices) as a _Phase of their own."""
        return _Phase(self.p[k], self.rows[k], self.vehicle, self.ratios[k], self.lo[k],
                      self.c[k], self.span[k], self.root[k], self.a1[k], self.a2[k],
                      self.edges[k], self.t[k], self.s[k], self.switch)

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


def _phase_quadrature(vehicle, ratios, p, rows, lo, b, root, acc, gl):
    """Set up and integrate the phases ``p`` over [lo, b] of ``rows`` (pairs)."""
    g = ratios[rows]
    lo, b, root = lo[:, None], b[:, None], root[:, None]
    length = b - lo
    h = 1e-4 * length
    xs = np.concatenate([b, b - h, b - 2.0 * h], axis=1)
    av, = _in_phases(_accel_only, vehicle, g, xs, p)
    # One-sided (the phase formula may not extend smoothly past b).
    slope = (3.0 * av[:, :1] - 4.0 * av[:, 1:2] + av[:, 2:]) / (2.0 * h)
    curv = (av[:, :1] - 2.0 * av[:, 1:2] + av[:, 2:]) / (h * h)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(slope < 0.0, av[:, :1] / -slope, np.inf)
    c = np.where(root, b, b + np.minimum(delta, length))
    span = c - lo
    with np.errstate(divide="ignore"):
        w_end = np.where(root, acc.root_span, np.log(span / np.where(root, 1.0, c - b)))
    P = acc.root_panels if root.any() else acc.panels
    k = np.arange(P + 1)
    uniform = k / P
    graded = (2.0 ** k - 1.0) / (2.0 ** P - 1.0)
    edges = w_end * np.where(root, graded, uniform)
    ph = _Phase(p, rows, vehicle, g, lo, c, span, root, slope, curv, edges, None, None,
                acc.root_switch)
    ph.t, ph.s, ph.spread = ph.integrate(edges[:, :-1], edges[:, 1:], gl=gl, spread=True)
    refined = ph.refine(gl, acc)
    return [x for x in (ph, refined) if x is not None and len(x.p)]


@dataclass
class _Segment:
    """A gripping stretch of the run for each ratio of a batch."""

    top: np.ndarray  #: speed at which the stretch ends [m/s]
    kind: np.ndarray  #: GOVERNOR, DRAG, HOLD, NONE, DECEL or ONSET
    t_end: np.ndarray  #: time at that speed (inf for DRAG)
    s_end: np.ndarray
    traversal: np.ndarray  #: time at the distance, NaN if not within the stretch
    speed_at_distance: np.ndarray
    phases: list  #: the _Phase objects
    t0: np.ndarray
    s0: np.ndarray
    v0: np.ndarray
    top_speed: np.ndarray  #: eq 15's top speed from v0 (ignoring slip)
    top_kind: np.ndarray


def _grip(vehicle, ratios, v0, t0, s0, distance, acc):
    """Integrate gripping runs from speeds ``v0`` (times ``t0``, distances ``s0``)
    until they slip or reach their top speed; vectorised over ``ratios``."""
    n = len(ratios)
    gl = _gl(acc.nodes)
    bounds = _bounds(_model(vehicle, ratios))
    top, kind, onset = _scan(vehicle, ratios, bounds, v0, acc)
    slips = ~np.isnan(onset)
    stop = np.where(slips, onset, top)
    stop_kind = np.where(slips, ONSET, kind)
    phases = []
    # Every (ratio, phase) pair the stretch passes through, at once (by phase).
    lo = np.maximum(bounds[:, :4], v0[:, None])
    b = np.minimum(bounds[:, 1:], stop[:, None])
    phase, rows = np.nonzero((b > lo).T)
    lo, b = lo[rows, phase], b[rows, phase]
    root = (stop_kind[rows] == DRAG) & (b == stop[rows])
    # Pairs that end at a root and pairs that do not get panels of their own.
    for sel in (root, ~root):
        if not sel.any():
            continue
        phases += _phase_quadrature(vehicle, ratios, phase[sel], rows[sel], lo[sel], b[sel],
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
            w = wa + (wb - wa) * np.clip((distance - s_a) / S[r, p, k], 0.0, 1.0)
            for _ in range(max(1, acc.newton)):
                # The integral to w and the integrand at w in one evaluation.
                t_part, s_part, qt, qs = ph.integrate_to(wa, w, rows=i, gl=gl)
                step = (s_a + s_part - distance) / qs
                w_new = np.clip(w - step, wa, wb)
                moved = np.abs(w_new - w)
                # The time at the new w to first order in the (last, tiny) step.
                t_at = t_part + qt * (w_new - w)
                w = w_new
                if np.all(moved <= 4e-16 * np.abs(w)):
                    break
            traversal[r] = t_a + t_at
            v_dist[r] = (ph.c[i] - ph.span[i] * np.exp(-w[:, None]))[:, 0]
    done = s0 >= distance
    # -- beyond the stretch at constant speed (governor, hold, or v* to rounding)
    const = (~inside & ~done & _is(stop_kind, GOVERNOR, HOLD, DRAG) & (stop > 0))
    traversal[const] = t_end[const] + (distance - s_end[const]) / stop[const]
    v_dist[const] = stop[const]
    t_end[stop_kind == DRAG] = np.inf
    s_end[stop_kind == DRAG] = np.inf
    return _Segment(stop, stop_kind, t_end, s_end, traversal, v_dist, phases, t0, s0, v0,
                    top, kind)


# -- wheel slip (section IV.D) ---------------------------------------------------

def _sliding_rhs(model, phase):
    """Vehicle and tyre-surface accelerations while sliding with the surface
    speed in ``phase``: eq 28 with mu_k, and r times eq 29 (as
    :meth:`Model.sliding_rates`, with the phase held)."""
    r = model.vehicle.tyre_radius

    def rates(v, vw):
        rd = model.road(v)
        d = model.drive(vw, slipping=True, phase=phase)
        alpha = wheel_angular_acceleration(d.torque, d.overall_ratio, d.efficiency,
                                           rd.sliding_friction_force, r, d.inertia)
        return rd.sliding_acceleration, alpha * r

    return rates


@dataclass
class _SlipRun:
    t_end: float
    s_end: float
    v_end: float
    traversal: float | None
    speed_at_distance: float | None
    pieces: list  #: (phase, t0, t1, dense solution or None for a locked piece)
    timed_out: bool


def _slip(model, t0, s0, v0, distance, max_time, acc):
    """Integrate the sliding tyres from the onset (t0, s0, v0) until they grip."""
    bounds = (0.0,) + tuple(float(x) for x in model.boundaries)
    vmax = bounds[4]
    phase = int(model.phase(v0))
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
        from scipy.integrate import solve_ivp  # noqa: PLC0415 - heavy; rarely needed

        sol = solve_ivp(rhs, (t, max_time), y, method="DOP853", rtol=acc.rtol,
                        atol=acc.atol, events=events, dense_output=True)
        if traversal is None and sol.t_events[1].size:
            traversal = float(sol.t_events[1][0])
            speed = float(sol.y_events[1][0][0])
        t1 = float(sol.t[-1])
        pieces.append((phase, t, t1, sol.sol))
        y = sol.y[:, -1].copy()
        if sol.status != 1:  # max_time
            return _SlipRun(t1, y[2], y[0], traversal, speed, pieces, True)
        if sol.t_events[0].size:
            y = sol.y_events[0][0].copy()
            return _SlipRun(t1, y[2], y[0], traversal, speed, pieces, False)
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


# -- wheel slip, vectorised over ratios: DOP853 with located events ----------------

_A = _dop.A[:_dop.N_STAGES, :_dop.N_STAGES]
_B = _dop.B
_E3, _E5, _D = _dop.E3, _dop.E5, _dop.D
_A_EXTRA = _dop.A[_dop.N_STAGES + 1:]
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0  # as scipy's RK solvers
_ERROR_EXPONENT = -1.0 / 8.0  # DOP853's error estimator is of order 7


def _sliding_rates(model, q, held=None, locked=None):
    """The right-hand side of the sliding system (eq 28 with mu_k, r times
    eq 29, ds/dt = v) for rows with tyre-surface phases ``q``, the surface
    speed held (rate zero) where ``held`` and moving with the vehicle speed
    where ``locked``: a function ``rates(z, out=None) -> (out, raw)`` of
    states ``z`` (shape (3, n): vehicle speed, tyre surface speed, distance),
    with ``raw`` r times eq 29 itself (whose sign ends the governor's hold).
    Rows are taken phase by phase, so that each phase's formula is evaluated
    alone; the split is worked out once, for all the stages of a step."""
    first, last = int(q.min()), int(q.max())
    groups = None
    if first != last:
        ratios = np.ravel(model.gearbox_ratio)
        groups = []
        for p in range(first, last + 1):
            k = np.nonzero(q == p)[0]
            if k.size:
                groups.append((k, _model(model.vehicle, ratios[k]), p))
    held = held if held is not None and held.any() else None
    locked = locked if locked is not None and locked.any() else None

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
        if locked is not None:
            out[1, locked] = out[0, locked]
        return out, raw

    return rates


def _slide(model, z, q):
    """:func:`_sliding_rates` at states ``z``, with nothing held or locked."""
    return _sliding_rates(model, q)(z)


def _slide_phase(model, z, phase, out):
    """The sliding rates of rows with the surface speed in ``phase`` into
    ``out``; returns r times eq 29 (:meth:`Model.sliding_kernel`)."""
    return model.sliding_kernel(phase)(z[0], z[1], out)


def _spin(vehicle, ratios, y, phase):
    """r eq 29 at the surface speed minus eq 28 with mu_k, at states ``y``
    (shape (n, 3)): whether sliding wheels at the vehicle speed would spin up."""
    out, raw = _slide(_model(vehicle, ratios), y.T, phase)
    return raw - out[0]


def _grip_at(vehicle, ratios, v, phase, which):
    """Eq 15 (``which`` = 0) or eq 15 - eq 28 (1) at vehicle speeds ``v``
    with gripping tyres, each row in its own ``phase``."""
    out = np.empty(len(v))
    for p in np.unique(phase):
        k = np.nonzero(phase == p)[0]
        out[k] = _accel_margin(_model(vehicle, ratios[k]), v[k], int(p))[which]
    return out


def _margin_at(vehicle, ratios, v, phase):
    """Eq 15 - eq 28 at vehicle speed ``v`` with gripping tyres in ``phase``."""
    return _grip_at(vehicle, ratios, v, phase, 1)


def _raw_at(vehicle, ratios, v, speed, phase):
    """r times eq 29 of ``phase`` with the surface speed at ``speed``."""
    z = np.stack([v, speed, np.zeros_like(v)])
    return _slide(_model(vehicle, ratios), z, phase)[1]


def _dense(y_old, F, x):
    """DOP853's continuous extension (as scipy's Dop853DenseOutput) at x in [0, 1]
    (``y_old`` of shape (rows, components) with ``F`` (7, rows, components),
    or one component: (rows,) with (7, rows))."""
    if y_old.ndim == 2:
        x = x[:, None]
    y = np.zeros_like(y_old)
    for i, f in enumerate(F[::-1]):
        y = (y + f) * (x if i % 2 == 0 else 1.0 - x)
    return y + y_old


def _on_dense(gfun, y_old, F, rows):
    """``x -> gfun(z(x), rows)`` with ``z`` the continuous extension of the
    steps of ``rows`` (their states and coefficients taken once)."""
    return lambda x: gfun(_dense(y_old, F, x), rows)


def _illinois(g, ga, gb, iterations=48):
    """Root in x of g on [0, 1] (vectorised) from g(0) = ga, g(1) = gb of
    opposite signs: the Illinois variant of regula falsi."""
    a = np.zeros_like(ga)
    b = np.ones_like(gb)
    for _ in range(iterations):
        den = gb - ga
        x = np.where(den != 0.0, b - gb * (b - a) / np.where(den != 0.0, den, 1.0), b)
        x = np.clip(x, np.minimum(a, b), np.maximum(a, b))
        gx = g(x)
        flip = np.sign(gx) != np.sign(gb)
        a, ga = np.where(flip, b, a), np.where(flip, gb, 0.5 * ga)
        b, gb = x, gx
        if np.all((gx == 0.0) | (np.abs(b - a) <= 1e-15)):
            break
    return b


@dataclass
class _SlipBatch:
    t_end: np.ndarray
    s_end: np.ndarray
    v_end: np.ndarray
    traversal: np.ndarray
    speed_at_distance: np.ndarray
    timed_out: np.ndarray
    steps: list | None  #: per row: (phase, t_old, h, x_end, y_old, F) of each step


def _slip_batch(vehicle, ratios, t0, s0, v0, distance, max_time, acc, record=False):
    """:func:`_slide_batch`, quietly: a trial step that overflows is rejected
    (its error estimate is not finite), not reported."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _slide_batch(vehicle, ratios, t0, s0, v0, distance, max_time, acc, record)


def _slide_batch(vehicle, ratios, t0, s0, v0, distance, max_time, acc, record=False):
    """Integrate the sliding tyres of many ratios at once from their onsets
    (t0, s0, v0) until they grip again (or max_time).

    An explicit Runge-Kutta method of order 8 (DOP853: scipy's coefficients,
    error estimate and step-size control, per ratio) with events located on
    its 7th-order continuous extension: the surface speed back down to the
    vehicle speed (grip), the surface speed crossing a phase boundary (the
    right-hand side then changes formula, so a step never straddles one), the
    governor releasing the wheels, and the distance (recorded, not terminal).
    The arrays hold only the ratios still sliding.
    """
    m = len(ratios)
    full = _model(vehicle, ratios)
    bounds_all = _bounds(full)
    # Results, by row of the batch.
    t_out = np.array(t0, dtype=float)
    y_out = np.stack([v0, np.minimum(v0, bounds_all[:, 4]), s0], axis=1).astype(float)
    traversal = np.full(m, np.nan)
    v_dist = np.full(m, np.nan)
    timed = np.zeros(m, dtype=bool)
    steps = [[] for _ in range(m)] if record else None
    # The state of the rows still sliding (compacted as rows finish).
    rows = np.arange(m)
    g = np.asarray(ratios, dtype=float)
    bounds = bounds_all
    t = t_out.copy()
    y = y_out.copy()
    q = np.asarray(full.phase(y[:, 1]), dtype=int).reshape(m)
    model = full
    held = np.zeros(m, dtype=bool)  # surface speed held at the boundary above phase q
    f, raw = _slide(model, y.T, q)
    f = f.T  # (rows, 3), as y
    # Where eq 29 would slow the wheels below the vehicle at the onset (the
    # sliding drive is weaker than the gripping one: in the clutching phase the
    # clutch locks, eq 24 gives way to eq 16 at the fixed-ratio efficiency),
    # the tyres grip and slip again at once: they slide with no sliding speed,
    # the car at eq 28 with mu_k (the limit of the stepping solver's
    # alternation), until eq 15 is back within eq 28 or eq 29 spins the wheels
    # up after all.
    locked = (f[:, 1] < f[:, 0]) & (q != GOVERNED)
    if locked.any():
        f[locked, 1] = f[locked, 0]
    h = np.full(m, acc.first_step)
    rejected = np.zeros(m, dtype=bool)
    reached = s0 >= distance
    rtol, atol = acc.rtol, acc.atol
    n_stages, n_all = _dop.N_STAGES, _dop.N_STAGES_EXTENDED
    # The stages, components first (stage, component, row) so that each
    # component is contiguous, in one buffer reused by every step.
    buffer = np.empty(n_all * 3 * m)
    while rows.size:
        k = rows.size
        hs = np.minimum(np.minimum(h, acc.max_step), max_time - t)
        K = buffer[:n_all * 3 * k].reshape(n_all, 3, k)
        flat = K.reshape(n_all, 3 * k)
        Y = np.ascontiguousarray(y.T)
        K[0] = f.T

        def state(coefficients, stages):
            """Y + h (coefficients . K[:stages])."""
            z = (coefficients @ flat[:stages]).reshape(3, k)
            z *= hs
            z += Y
            return z

        rates = _sliding_rates(model, q, held, locked)
        for s in range(1, n_stages):
            rates(state(_A[s, :s], s), out=K[s])
        Y1 = state(_B, n_stages)
        raw1 = rates(Y1, out=K[n_stages])[1]
        y1, f1 = Y1.T, K[n_stages].T  # (rows, 3) views
        scale = atol + np.maximum(np.abs(Y), np.abs(Y1)) * rtol
        e5 = (_E5 @ flat[:n_stages + 1]).reshape(3, k) / scale
        e3 = (_E3 @ flat[:n_stages + 1]).reshape(3, k) / scale
        n5, n3 = (e5 * e5).sum(axis=0), (e3 * e3).sum(axis=0)
        den = n5 + 0.01 * n3
        with np.errstate(divide="ignore", invalid="ignore"):
            err = np.where(den > 0.0, hs * n5 / np.sqrt(den * 3.0), 0.0)
            # A step that overflows (a phase's formula taken far beyond the
            # phase) has no error estimate: it is rejected.
            err[~np.isfinite(den) | ~np.isfinite(Y1).all(axis=0)] = np.inf
            factor = np.where(err == 0.0, _MAX_FACTOR,
                              np.minimum(_MAX_FACTOR, _SAFETY * err ** _ERROR_EXPONENT))
        ok = err < 1.0
        if not ok.all():
            bad = ~ok
            h[bad] = hs[bad] * np.maximum(_MIN_FACTOR, _SAFETY * err[bad] ** _ERROR_EXPONENT)
            rejected |= bad
            if not ok.any():
                continue
        # -- accepted steps (a: their positions among the active rows)
        a = np.nonzero(ok)[0]
        grow = np.where(rejected[a], np.minimum(1.0, factor[a]), factor[a])
        rejected[a] = False
        ya, y1a, qa, ha = y[a], y1[a], q[a], hs[a]
        ra = rows[a]
        lo_b = bounds[a, np.maximum(qa, 0)]
        hi_b = bounds[a, np.minimum(qa + 1, 4)]
        gap0, gap1 = ya[:, 1] - ya[:, 0], y1a[:, 1] - y1a[:, 0]
        ha_ = held[a]
        la_ = locked[a]
        cross = np.zeros((len(a), 8), dtype=bool)
        # Grip: the surface speed back down to the vehicle speed (from a gap
        # of zero too: wheels that stop spinning up as soon as they start).
        cross[:, 0] = ~la_ & (((gap0 >= 0.0) & (gap1 < 0.0)) | ((gap0 > 0.0) & (gap1 == 0.0)))
        cross[:, 1] = ~ha_ & (qa < GOVERNED) & (ya[:, 1] < hi_b) & (y1a[:, 1] >= hi_b)
        cross[:, 2] = (~ha_ & (qa > 0) & (qa < GOVERNED) & (ya[:, 1] > lo_b)
                       & (y1a[:, 1] <= lo_b))
        cross[:, 3] = (qa == GOVERNED) & (raw[a] > 0.0) & (raw1[a] <= 0.0)
        # Held at a boundary: released when eq 29 of the phase below turns
        # negative there (down) or that of the phase above turns positive (up).
        below0 = below1 = above0 = above1 = np.zeros(len(a))
        if ha_.any():
            hr = np.nonzero(ha_)[0]
            gh, qh, bh = g[a[hr]], qa[hr], hi_b[hr]
            below0, below1 = np.zeros(len(a)), np.zeros(len(a))
            above0, above1 = np.zeros(len(a)), np.zeros(len(a))
            below0[hr] = _raw_at(vehicle, gh, ya[hr, 0], bh, qh)
            below1[hr] = _raw_at(vehicle, gh, y1a[hr, 0], bh, qh)
            above0[hr] = _raw_at(vehicle, gh, ya[hr, 0], bh, qh + 1)
            above1[hr] = _raw_at(vehicle, gh, y1a[hr, 0], bh, qh + 1)
            cross[hr, 4] = (below0[hr] > 0.0) & (below1[hr] <= 0.0)
            cross[hr, 5] = (above0[hr] <= 0.0) & (above1[hr] > 0.0)
        # Sliding with no sliding speed: ends where eq 15 is back within eq 28
        # (grip) or where eq 29 would spin the wheels up (sliding proper).
        margin0 = margin1 = spin0 = spin1 = np.zeros(len(a))
        if la_.any():
            lr = np.nonzero(la_)[0]
            margin0, margin1 = np.zeros(len(a)), np.zeros(len(a))
            margin0[lr] = _margin_at(vehicle, g[a[lr]], ya[lr, 0], qa[lr])
            margin1[lr] = _margin_at(vehicle, g[a[lr]], y1a[lr, 0], qa[lr])
            spin0, spin1 = raw[a] - f[a, 0], raw1[a] - f1[a, 0]
            cross[lr, 6] = (margin0[lr] > 0.0) & (margin1[lr] <= 0.0)
            cross[lr, 7] = (spin0[lr] <= 0.0) & (spin1[lr] > 0.0)
        hit = ~reached[a] & (ya[:, 2] < distance) & (y1a[:, 2] >= distance)
        x_end = np.ones(len(a))
        which = np.full(len(a), -1)
        F = None
        need = cross.any(axis=1) | hit
        if record:
            need[:] = True
        if need.any():
            e = np.nonzero(need)[0]
            # The extra stages of the continuous extension, components first
            # as the step's own.
            Kc = K[:, :, a[e]]  # (stage, component, row)
            he = ha[e]
            Ye = np.ascontiguousarray(ya[e].T)
            me = model if e.size == k else _model(vehicle, g[a[e]])
            rates_e = _sliding_rates(me, qa[e], held[a[e]], locked[a[e]])
            for s, coeffs in enumerate(_A_EXTRA, start=n_stages + 1):
                z = (coeffs[:s] @ Kc[:s].reshape(s, -1)).reshape(3, -1)
                z *= he
                z += Ye
                rates_e(z, out=Kc[s])
            Ke = Kc.transpose(0, 2, 1)  # (stage, row, component)
            he = he[:, None]
            dy = y1a[e] - ya[e]
            Fe = np.empty((_dop.INTERPOLATOR_POWER, len(e), 3))
            Fe[0] = dy
            Fe[1] = he * Ke[0] - dy
            Fe[2] = 2.0 * dy - he * (Ke[n_stages] + Ke[0])
            Fe[3:] = (_D @ Kc.reshape(n_all, -1)).reshape(-1, 3, len(e)).transpose(0, 2, 1) * he
            F = np.zeros((_dop.INTERPOLATOR_POWER, len(a), 3))
            F[:, e] = Fe
            # Events linear in the state are located on their own polynomial.
            linear = {
                0: lambda r: (gap0[r], F[:, r, 1] - F[:, r, 0]),
                1: lambda r: (ya[r, 1] - hi_b[r], F[:, r, 1]),
                2: lambda r: (ya[r, 1] - lo_b[r], F[:, r, 1]),
            }
            targets = [
                (0, None, gap0, gap1),
                (1, None, ya[:, 1] - hi_b, y1a[:, 1] - hi_b),
                (2, None, ya[:, 1] - lo_b, y1a[:, 1] - lo_b),
                (3, lambda z, r: _slide(_model(vehicle, g[a[r]]), z.T, qa[r])[1],
                 raw[a], raw1[a]),
                (4, lambda z, r: _raw_at(vehicle, g[a[r]], z[:, 0], hi_b[r], qa[r]),
                 below0, below1),
                (5, lambda z, r: _raw_at(vehicle, g[a[r]], z[:, 0], hi_b[r], qa[r] + 1),
                 above0, above1),
                (6, lambda z, r: _margin_at(vehicle, g[a[r]], z[:, 0], qa[r]),
                 margin0, margin1),
                (7, lambda z, r: _spin(vehicle, g[a[r]], z, qa[r]), spin0, spin1),
            ]
            for col, gfun, g0, g1 in targets:
                r = np.nonzero(cross[:, col])[0]
                if r.size == 0:
                    continue
                if gfun is None:
                    x = _illinois(partial(_dense, *linear[col](r)), g0[r], g1[r])
                else:
                    x = _illinois(_on_dense(gfun, ya[r], F[:, r], r), g0[r], g1[r])
                first = x < x_end[r]
                x_end[r[first]] = x[first]
                which[r[first]] = col
            r = np.nonzero(hit)[0]
            if r.size:
                x = _illinois(partial(_dense, ya[r, 2] - distance, F[:, r, 2]),
                              ya[r, 2] - distance, y1a[r, 2] - distance)
                now = x <= x_end[r]
                rr = r[now]
                traversal[ra[rr]] = t[a[rr]] + x[now] * ha[rr]
                v_dist[ra[rr]] = _dense(ya[rr], F[:, rr], x[now])[:, 0]
                reached[a[rr]] = True
        ev = which >= 0
        y_next = y1a.copy()
        if ev.any():
            r = np.nonzero(ev)[0]
            y_next[r] = _dense(ya[r], F[:, r], x_end[r])
            # Gripping again: the vehicle speed is the surface speed (to the
            # bit: wheels held at a boundary grip exactly on it).
            r = np.nonzero(which == 0)[0]
            y_next[r, 0] = y_next[r, 1]
        if record:
            for j in range(len(a)):
                steps[ra[j]].append((int(qa[j]) + int(ha_[j]), float(t[a[j]]), float(ha[j]),
                                     float(x_end[j]), ya[j].copy(), F[:, j].copy()))
        t[a] = t[a] + x_end * ha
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
        for sel, lower in ((up & (q_next < GOVERNED) & ~la_, q_next - 1), (down & ~la_, q_next)):
            r = np.nonzero(sel)[0]
            if r.size == 0:
                continue
            gr, vr, br = g[a[r]], y_next[r, 0], y_next[r, 1]
            stuck = ((_raw_at(vehicle, gr, vr, br, lower[r]) > 0.0)
                     & (_raw_at(vehicle, gr, vr, br, lower[r] + 1) <= 0.0))
            q_next[r[stuck]] = lower[r[stuck]]
            held_next[r[stuck]] = True
        off_down, off_up = which == 4, which == 5
        held_next[off_down | off_up] = False
        q_next[off_up] += 1
        locked_next = la_ & (which != 7)
        # A phase change of a locked row changes eq 15, eq 28 and eq 29's
        # formulas: it may grip there (eq 15 within eq 28) or spin up at once.
        moved = locked_next & ((which == 1) | (which == 2))
        if moved.any():
            r = np.nonzero(moved)[0]
            gr = g[a[r]]
            at = _margin_at(vehicle, gr, y_next[r, 0], q_next[r]) <= 0.0
            which[r[at]] = 6
            spin = ~at & (_spin(vehicle, gr, y_next[r], q_next[r]) > 0.0)
            locked_next[r[spin]] = False
        # Back to no sliding speed while eq 15 still exceeds eq 28: the tyres
        # go on sliding (section IV.D), with no sliding speed, rather than
        # grip and slip again at once.
        r = np.nonzero(which == 0)[0]
        if r.size:
            vg = y_next[r, 0]
            qv = np.asarray(_model(vehicle, g[a[r]]).phase(vg), dtype=int)
            on = np.nonzero(_margin_at(vehicle, g[a[r]], vg, qv) > REGRIP_MARGIN)[0]
            if on.size:
                r = r[on]
                which[r] = -1
                y_next[r, 1] = y_next[r, 0]
                q_next[r] = qv[on]
                held_next[r] = False
                locked_next[r] = True
        y[a] = y_next
        q[a] = q_next
        held[a] = held_next
        locked[a] = locked_next
        f[a], raw[a] = f1[a], raw1[a]
        if ev.any():
            r = np.nonzero(ev)[0]
            mr = model if r.size == k else _model(vehicle, g[a[r]])
            out, raw[a[r]] = _sliding_rates(mr, q_next[r], held_next[r],
                                            locked_next[r])(y_next[r].T)
            f[a[r]] = out.T
        h[a] = ha * grow
        gripped = np.zeros(k, dtype=bool)
        gripped[a] = (which == 0) | (which == 6)
        gone = gripped.copy()
        gone[a] |= t[a] >= max_time
        if gone.any():
            done = np.nonzero(gone)[0]
            t_out[rows[done]] = t[done]
            y_out[rows[done]] = y[done]
            timed[rows[done]] = ~gripped[done]
            keep = ~gone
            rows, g, bounds = rows[keep], g[keep], bounds[keep]
            t, y, q, f, raw = t[keep], y[keep], q[keep], f[keep], raw[keep]
            h, rejected, reached = h[keep], rejected[keep], reached[keep]
            held, locked = held[keep], locked[keep]
            if rows.size:
                model = _model(vehicle, g)
    return _SlipBatch(t_out, y_out[:, 2].copy(), y_out[:, 0].copy(), traversal, v_dist,
                      timed, steps)


@dataclass
class _Decel:
    traversal: float | None
    speed_at_distance: float | None
    t_top: float | None
    s_top: float | None
    pieces: list  #: (phase, t0, t1, dense solution of (v, s))
    t_end: float
    s_end: float
    v_end: float


def _decel(vehicle, ratio, t0, s0, v0, distance, max_time, acc, top, top_kind):
    """A gripping run from above its top speed (where the slide left it):
    ``dv/dt = a(v) < 0`` (eq 15) integrated with solve_ivp (DOP853) phase by
    phase down to the top speed (approached, for a root of eq 15; reached, at
    a phase change that holds it) or to the distance."""
    model = Model.of(vehicle, ratio)
    bounds = (0.0,) + tuple(float(b) for b in model.boundaries)
    phase = int(model.phase(v0))
    y = np.array([v0, s0])
    t = t0
    traversal = speed = t_top = s_top = None
    pieces = []
    while True:
        def rhs(_, z, p=phase):
            return [float(_accel(model, z[0], p)), z[0]]

        def down(_, z, lo=bounds[phase]):
            return z[0] - lo

        def reach(_, z):
            return z[1] - distance

        def settle(_, z):
            return z[0] - top

        down.terminal, down.direction = True, -1
        reach.terminal, reach.direction = top_kind == DRAG, 1
        settle.terminal, settle.direction = True, -1
        events = [reach, down] + ([settle] if top_kind in (HOLD, GOVERNOR) else [])
        from scipy.integrate import solve_ivp  # noqa: PLC0415 - heavy; rarely needed

        sol = solve_ivp(rhs, (t, max_time), y, method="DOP853", rtol=acc.rtol,
                        atol=acc.atol, events=events, dense_output=True)
        t1 = float(sol.t[-1])
        pieces.append((phase, t, t1, sol.sol))
        if traversal is None and sol.t_events[0].size:
            traversal = float(sol.t_events[0][0])
            speed = float(sol.y_events[0][0][0])
        y = sol.y[:, -1].copy()
        if sol.status != 1 or (top_kind == DRAG and traversal is not None):
            break
        if len(events) > 2 and sol.t_events[2].size:
            t_top, s_top = t1, float(sol.y_events[2][0][1])
            if traversal is None:
                traversal = t_top + (distance - s_top) / top
                speed = top
            break
        y = sol.y_events[1][0].copy()
        y[0] = bounds[phase]
        # Down to a phase boundary that eq 15 of the phase below pushes back
        # up to: the car is held there (the top speed, if the run's top is a
        # hold; a lower one it would have settled at first).
        if float(_accel(model, y[0], phase - 1)) > 0.0:
            t_top, s_top = t1, float(y[1])
            if traversal is None:
                traversal = t_top + (distance - s_top) / y[0]
                speed = float(y[0])
            break
        phase -= 1
        t = t1
    return _Decel(traversal, speed, t_top, s_top, pieces, float(t1), float(y[1]), float(y[0]))


# -- a whole run ------------------------------------------------------------------

@dataclass
class _Outcome:
    """Summary figures for every ratio, and for single runs what a series needs."""

    ratios: np.ndarray
    traversal: np.ndarray
    speed_at_distance: np.ndarray
    top_speed: np.ndarray
    top_kind: np.ndarray
    time_to_top: np.ndarray
    distance_to_top: np.ndarray
    slip_time: np.ndarray
    status: np.ndarray
    end_time: np.ndarray
    #: per ratio index (single runs only): [("grip", segment, row), ("slip", record), ...]
    parts: dict
    first: _Segment
    #: runs stopped by :data:`MAX_SLIDES`
    unresolved: np.ndarray


#: The most slides (each followed by gripping again) one run may have before
#: it is stopped as not covering the distance. Real runs have one or two.
MAX_SLIDES = 10_000


#: Ratios per block of a gripping pass: blocks of this size keep the
#: (ratios x nodes) arrays in cache.
BLOCK = 2048


def _workers():
    """The CPUs this process may use, at most 4."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform
        cpus = os.cpu_count() or 1
    return max(1, min(4, cpus))


def _grip_blocks(vehicle, ratios, v0, t0, s0, distance, acc):
    """:func:`_grip` block by block, without the quadrature objects a series
    needs."""
    n = len(ratios)
    if n <= BLOCK:
        return _grip(vehicle, ratios, v0, t0, s0, distance, acc)
    segs = [_grip(vehicle, ratios[b], v0[b], t0[b], s0[b], distance, acc)
            for b in (slice(i, i + BLOCK) for i in range(0, n, BLOCK))]
    cat = {f.name: np.concatenate([getattr(s, f.name) for s in segs])
           for f in fields(_Segment) if f.name != "phases"}
    return _Segment(phases=[], **cat)


def _solve(vehicle, ratios, settings, acc, record=False) -> _Outcome:
    ratios = np.atleast_1d(np.asarray(ratios, dtype=float)).ravel()
    n = len(ratios)
    distance, max_time = settings.distance, settings.max_time
    # (A series needs the quadrature objects; a sweep runs in blocks.)
    grip = _grip if record else _grip_blocks
    zeros = np.zeros(n)
    seg = grip(vehicle, ratios, zeros, zeros, zeros, distance, acc)
    traversal = seg.traversal.copy()
    v_dist = seg.speed_at_distance.copy()
    finite = _is(seg.kind, GOVERNOR, HOLD)
    t_top = np.where(finite, seg.t_end, np.nan)
    s_top = np.where(finite, seg.s_end, np.nan)
    slip_time = np.zeros(n)
    parts = {i: [("grip", seg, i)] for i in range(n)} if record else {}
    # Ratios that slip: sliding, then gripping again, until none slips on.
    idx = np.nonzero(seg.kind == ONSET)[0]
    t, s, v = seg.t_end[idx], seg.s_end[idx], seg.top[idx]
    unresolved = np.zeros(n, dtype=bool)
    slides = 0
    while idx.size:
        # A gripping stretch may end (and a slide begin) past max_time: the
        # run is over there.
        late = ~(t < max_time)
        if late.any():
            idx, t, s, v = idx[~late], t[~late], s[~late], v[~late]
            if idx.size == 0:
                break
        slides += 1
        if slides > MAX_SLIDES:
            # A guard, never met in the tests: a run is never left to hang.
            unresolved[idx] = True
            break
        run = _slip_batch(vehicle, ratios[idx], t, s, v, distance, max_time, acc, record)
        slip_time[idx] += run.t_end - t
        new = np.isnan(traversal[idx]) & ~np.isnan(run.traversal)
        traversal[idx[new]] = run.traversal[new]
        v_dist[idx[new]] = run.speed_at_distance[new]
        if record:
            for j, i in enumerate(idx):
                parts[i].append(("slip", _SlipRecord(
                    float(t[j]), float(s[j]), float(v[j]), float(run.t_end[j]),
                    float(run.s_end[j]), float(run.v_end[j]), run.steps[j])))
        keep = ~run.timed_out
        idx, run_t, run_s, run_v = idx[keep], run.t_end[keep], run.s_end[keep], run.v_end[keep]
        if idx.size == 0:
            break
        nxt = grip(vehicle, ratios[idx], run_v, run_t, run_s, distance, acc)
        for j in np.nonzero(nxt.kind == DECEL)[0]:
            # The slide (eq 28 leaves drag out) carried the car past its top
            # speed: it slows down towards it, gripping. Rare: one at a time.
            i = idx[j]
            dec = _decel(vehicle, float(ratios[i]), float(run_t[j]), float(run_s[j]),
                         float(run_v[j]), distance, max_time, acc,
                         float(seg.top_speed[i]), int(seg.top_kind[i]))
            if np.isnan(traversal[i]) and dec.traversal is not None:
                traversal[i], v_dist[i] = dec.traversal, dec.speed_at_distance
            if dec.t_top is not None:
                t_top[i], s_top[i] = dec.t_top, dec.s_top
            if record:
                parts[i].append(("decel", dec))
        new = np.isnan(traversal[idx]) & ~np.isnan(nxt.traversal)
        traversal[idx[new]] = nxt.traversal[new]
        v_dist[idx[new]] = nxt.speed_at_distance[new]
        fin = _is(nxt.kind, GOVERNOR, HOLD)
        t_top[idx[fin]] = nxt.t_end[fin]
        s_top[idx[fin]] = nxt.s_end[fin]
        if record:
            for j, i in enumerate(idx):
                if nxt.kind[j] != DECEL:
                    parts[i].append(("grip", nxt, j))
        again = nxt.kind == ONSET
        idx, t, s, v = idx[again], nxt.t_end[again], nxt.s_end[again], nxt.top[again]

    cannot = seg.top_kind == NONE
    status = np.full(n, COMPLETED, dtype=object)
    status[cannot] = CANNOT_START
    traversal[unresolved] = np.nan
    late = ~cannot & ~(traversal <= max_time)
    status[late] = DISTANCE_NOT_COVERED
    traversal[late | cannot] = np.nan
    v_dist[late | cannot] = np.nan
    over = ~(t_top <= max_time)
    t_top[over] = np.nan
    s_top[over] = np.nan
    top_speed = np.where(cannot, 0.0, seg.top_speed)
    end = np.fmax(traversal, t_top)
    end = np.where(np.isnan(end), np.where(cannot, 0.0, max_time), end)
    end = np.minimum(end, max_time)
    return _Outcome(ratios, traversal, v_dist, top_speed, seg.top_kind, t_top, s_top,
                    slip_time, status, end, parts, seg, unresolved)


@dataclass
class _SlipRecord:
    t0: float
    s0: float
    v0: float
    t_end: float
    s_end: float
    v_end: float
    steps: list


# -- public API ---------------------------------------------------------------------

#: From this many ratios on, :func:`summarize_exact` shares a batch out to
#: worker processes, one per CPU. Threads do not pay here: the arrays of the
#: sliding integration are too short for numpy's released GIL to make up
#: for the handovers. Below it, one process does the batch.
PROCESS_MIN = 2048


def _can_fork():
    """Whether worker processes can be forked (Linux): they then start in
    milliseconds with the model already imported."""
    return sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()


_SUMMARY = ("traversal", "speed_at_distance", "top_speed", "time_to_top",
            "distance_to_top", "slip_time", "status")


def _solve_share(vehicle, ratios, settings, acc):
    """One worker's share of a batch: the summary arrays of :func:`_solve`."""
    out = _solve(vehicle, ratios, settings, acc)
    return tuple(getattr(out, name) for name in _SUMMARY)


def _solve_summary(vehicle, ratios, settings, acc, workers):
    """The summary arrays of :func:`_solve` for every ratio, shared out to
    ``workers`` processes for a large batch. Each takes every
    ``workers``-th ratio, so that the ratios that slip (which cost the most)
    are shared evenly; every ratio's arithmetic is the same as in one
    process."""
    ratios = np.atleast_1d(np.asarray(ratios, dtype=float)).ravel()
    if workers <= 1 or len(ratios) < PROCESS_MIN or not _can_fork():
        return _solve_share(vehicle, ratios, settings, acc)
    shares = [ratios[k::workers] for k in range(workers)]
    # This process takes the first share while the workers take the others.
    with ProcessPoolExecutor(workers - 1, mp_context=mp.get_context("fork")) as pool:
        others = [pool.submit(_solve_share, vehicle, share, settings, acc)
                  for share in shares[1:]]
        parts = [_solve_share(vehicle, shares[0], settings, acc)]
        parts += [job.result() for job in others]
    merged = []
    for j in range(len(_SUMMARY)):
        whole = np.empty(len(ratios), dtype=parts[0][j].dtype)
        for k, part in enumerate(parts):
            whole[k::workers] = part[j]
        merged.append(whole)
    return tuple(merged)


def summarize_exact(vehicle: Vehicle, ratios, settings: RunSettings | None = None,
                    accuracy: Accuracy = DEFAULT_ACCURACY, workers: int | None = None):
    """Summary figures of the runs at many gearbox ratios at once (a
    :class:`cvtsim.simulate.BatchSummary`), vectorised over the ratios.

    A batch of :data:`PROCESS_MIN` ratios or more is shared out to
    ``workers`` processes (default: the CPUs, at most 4; forked, on Linux);
    in each, the first gripping stretch runs in blocks of :data:`BLOCK`
    ratios, the ratios that slip are then integrated together through the
    sliding (:func:`_slip_batch`) and vectorised again once they grip.
    """
    from ..simulate import BatchSummary  # noqa: PLC0415

    settings = settings or RunSettings()
    ratios = np.atleast_1d(np.asarray(ratios, dtype=float)).ravel()
    workers = _workers() if workers is None else workers
    (traversal, v_dist, top, t_top, s_top, slip_time,
     status) = _solve_summary(vehicle, ratios, settings, accuracy, workers)
    return BatchSummary(
        gearbox_ratio=ratios,
        traversal_time=traversal,
        speed_at_distance=v_dist,
        top_speed=top,
        time_to_top_speed=t_top,
        distance_to_top_speed=s_top,
        wheel_slip=slip_time > 0.0,
        slip_time=slip_time,
        status=status,
    )


def _opt(x):
    x = float(x)
    return None if math.isnan(x) else x


def simulate_exact(vehicle: Vehicle, gearbox_ratio: float | None = None,
                   settings: RunSettings | None = None,
                   accuracy: Accuracy = DEFAULT_ACCURACY, samples: int = 48) -> RunResult:
    """Simulate one run exactly (to rounding and the quadrature's accuracy).

    Same summary as :func:`simulate_stepping`; the time series is sampled from
    the exact solution (``samples`` points per quadrature panel and per slip
    piece, plus every phase change, the distance and the end of the run).
    """
    settings = settings or RunSettings()
    ratio = float(vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio)
    model = Model.of(vehicle, ratio)
    out = _solve(vehicle, np.array([ratio]), settings, accuracy, record=True)
    status = str(out.status[0])
    limit = _LIMIT[int(out.top_kind[0])]
    parts = out.parts[0]
    rows, slips, starts = _build_series(model, parts, out, settings, accuracy, samples)
    series = _series_columns(model, rows)
    end = float(out.end_time[0])
    spans = []
    for k, (name, t0, s0, v0) in enumerate(starts):
        t1, s1, v1 = starts[k + 1][1:] if k + 1 < len(starts) else (
            end, float(series["distance"][-1]), float(series["speed"][-1]))
        spans.append(PhaseSpan(name, t0, t1, s0, s1, v0, v1))
    return RunResult(
        vehicle=vehicle, gearbox_ratio=ratio, settings=settings, solver="exact",
        status=status,
        message=cannot_start_message(model) if status == CANNOT_START else (
            f"the tyres slipped and gripped again more than {MAX_SLIDES} times; the run "
            "was stopped there" if out.unresolved[0] else
            f"the run did not cover {settings.distance:.6g} m within max_time = "
            f"{settings.max_time:.6g} s" if status == DISTANCE_NOT_COVERED else ""),
        traversal_time=_opt(out.traversal[0]),
        speed_at_distance=_opt(out.speed_at_distance[0]),
        top_speed=float(out.top_speed[0]),
        top_speed_limit=limit,
        time_to_top_speed=_opt(out.time_to_top[0]),
        distance_to_top_speed=_opt(out.distance_to_top[0]),
        wheel_slip=bool(slips), slip_time=float(out.slip_time[0]), slips=tuple(slips),
        phases=tuple(spans), series=series,
    )


# -- the time series of one run -------------------------------------------------------

def _build_series(model, parts, out, settings, acc, samples):
    """Rows (t, s, v, vw, phase, slipping) along the run, as arrays in time
    order, the slip spans and the phase starts (name, t, s, v)."""
    end = float(out.end_time[0])
    gl = _gl(acc.nodes)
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

    for kind, *what in parts:
        if kind == "slip":
            rec = what[0]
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
                    z = _dense(y_old, F, frac * x_end)
                    add(t_old + frac * x_end * h, z[:, 2], z[:, 0], z[:, 1], phase, True)
            slips.append(SlipSpan(rec.t0, rec.t_end, rec.s0, rec.s_end, rec.v0, rec.v_end))
            add(rec.t_end, rec.s_end, rec.v_end, rec.v_end, int(model.phase(rec.v_end)),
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
                p_ = int(model.phase(dec.v_end))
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
        if kind_ == DRAG:
            # The run ends at the distance: drop what lies beyond and add it exactly.
            if out.traversal[0] == out.traversal[0]:
                tr = float(out.traversal[0])
                chunks = [tuple(c[m] for c in chunk) for chunk in chunks
                          for m in [chunk[0] < tr]]
                last = next((int(c[4][-1]) for c in reversed(chunks) if c[0].size), 0)
                vd = float(out.speed_at_distance[0])
                add(tr, settings.distance, vd, vd, last, False)
        elif kind_ in (GOVERNOR, HOLD):
            v = float(seg.top[i])
            p = int(model.phase(v))
            start(p, t0, s0, v)
            ts = np.linspace(t0, max(end, t0), samples + 1)
            add(ts, s0 + v * (ts - t0), v, v, p, False)
        elif kind_ == NONE:
            add(0.0, 0.0, 0.0, 0.0, 0, False)
            start(0, 0.0, 0.0, 0.0)
    if not starts:
        start(0, 0.0, 0.0, 0.0)
    cols = [np.concatenate([c[k] for c in chunks]) for k in range(6)]
    order = np.argsort(cols[0], kind="stable")
    cols = [c[order] for c in cols]
    # Adjacent panels share an end: keep one row of it (a phase change keeps
    # both sides, with their own phase).
    t, phase, slipping = cols[0], cols[4], cols[5]
    again = np.concatenate([[False], (t[1:] == t[:-1]) & (phase[1:] == phase[:-1])
                            & (slipping[1:] == slipping[:-1])])
    return [c[~again] for c in cols], slips, starts


def _series_columns(model, rows):
    """The model's quantities along the series, all rows in one evaluation
    (the phase as an array): while sliding, the drive at the tyre surface
    speed and eq 28 with mu_k; while gripping, the drive at the vehicle speed
    and eq 15."""
    t, s, v, vw, phase, slipping = rows
    rd = model.road(v)
    d = model.drive(np.where(slipping, vw, v), slipping=slipping, phase=phase)
    a = np.where(slipping, rd.sliding_acceleration,
                 model.power_limited_acceleration(v, drive=d, road=rd))
    n = len(t)
    cols = {name: np.broadcast_to(value, (n,)).astype(float) for name, value in (
        ("acceleration", a), ("engine_speed", d.engine_speed), ("cvt_ratio", d.cvt_ratio),
        ("overall_ratio", d.overall_ratio), ("tractive_force", d.tractive_force),
        ("drag_force", rd.drag_force),
        ("rolling_resistance_force", rd.rolling_resistance_force),
        ("rear_axle_load", model.rear_axle_load(rd, a)),
        ("traction_limit", rd.traction_limit))}
    series = {"time": t, "distance": s, "speed": v, "wheel_speed": vw,
              "acceleration": cols["acceleration"], "phase": phase}
    for name in ("engine_speed", "cvt_ratio", "overall_ratio", "tractive_force",
                 "drag_force", "rolling_resistance_force", "rear_axle_load",
                 "traction_limit"):
        series[name] = cols[name]
    series["wheel_slip"] = slipping
    return series
