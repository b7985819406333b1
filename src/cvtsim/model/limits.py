"""Where a gripping run stops accelerating and where it first slips: the one
root scanner, shared by both solvers, the studies and the figures.

A gripping run visits every speed from where it starts to its top speed, so
its top speed is the first zero of eq 15 (or the governed speed, or a phase
change where eq 15 jumps to zero or below: the car is held there), and it
slips exactly where eq 15 first exceeds eq 28 below that; its front wheels
lift where eq 1's front axle load at eq 15's acceleration first falls to
zero below both (:func:`cvtsim.model.lift.grip_front_load`). All are found
for a whole batch of designs at once: every (design, phase) pair the run
passes through is sampled, and the first sign change is polished by the
Illinois method. Everything goes through :func:`cvtsim.model.phases.grip`.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from cvtsim.model import phases
from cvtsim.model.accuracy import DEFAULT_ACCURACY, Accuracy
from cvtsim.model.lift import grip_front_load
from cvtsim.model.model import INPUTS, Model
from cvtsim.physics.cvt import GOVERNED, PHASES


class Stop(IntEnum):
    """How a gripping stretch of a run ends."""

    GOVERNOR = 0  #: the governed speed in overdrive
    RESISTANCE = 1  #: eq 15 falls smoothly to zero (drag, rolling, grade, hitch)
    HOLD = 2  #: held at a phase boundary where eq 15 jumps to <= 0
    NONE = 3  #: eq 15 not positive at rest: the car cannot start
    ONSET = 4  #: the tyres begin to slip
    DECEL = 5  #: eq 15 <= 0 where the stretch starts (above its top speed)
    LIFT = 6  #: the front wheels lift (eq 1's front axle load falls to zero)


#: What each way of ending names as the top speed's limit.
LIMIT_NAMES = {Stop.GOVERNOR: "governor", Stop.RESISTANCE: "resistance",
               Stop.HOLD: "phase_boundary", Stop.NONE: "none", Stop.DECEL: "resistance"}

#: The same as plain ints (fast to compare and to store in arrays).
GOVERNOR, RESISTANCE, HOLD, NONE, ONSET, DECEL, LIFT = (int(k) for k in Stop)


def is_one_of(kind, *kinds):
    """Whether each entry of ``kind`` is one of ``kinds`` (np.isin, without
    its fixed cost on small arrays)."""
    out = kind == kinds[0]
    for k in kinds[1:]:
        out |= kind == k
    return out


def illinois(g, ga, gb, acc: Accuracy = DEFAULT_ACCURACY):
    """Root in x of g on [0, 1] (vectorised) from g(0) = ga, g(1) = gb of
    opposite signs: the Illinois variant of regula falsi."""
    a = np.zeros_like(ga)
    b = np.ones_like(gb)
    for _ in range(acc.root_iterations):
        den = gb - ga
        x = np.where(den != 0.0, b - gb * (b - a) / np.where(den != 0.0, den, 1.0), b)
        x = np.clip(x, np.minimum(a, b), np.maximum(a, b))
        gx = g(x)
        flip = np.sign(gx) != np.sign(gb)
        a, ga = np.where(flip, b, a), np.where(flip, gb, 0.5 * ga)
        b, gb = x, gx
        if np.all((gx == 0.0) | (np.abs(b - a) <= acc.root_tol)):
            break
    return b


def in_phases(fn, model, x, phase):
    """``fn(sub, p, x)`` (a tuple of arrays shaped like ``x``) for the rows of
    ``x`` (shape (k, m)), each with its own design (``model`` has k rows)
    and its own ``phase`` (shape (k,)); ``sub`` is the rows' model shaped to
    broadcast against their speeds."""
    if phase.size and (phase == phase[0]).all():
        return fn(model.take(slice(None), column=True), int(phase[0]), x)
    if np.all(phase[1:] >= phase[:-1]):  # sorted by phase: each phase a slice
        ends = np.searchsorted(phase, np.arange(GOVERNED + 2))
        groups = [(slice(ends[p], ends[p + 1]), p) for p in range(GOVERNED + 1)
                  if ends[p + 1] > ends[p]]
    else:
        groups = [(np.nonzero(phase == p)[0], p) for p in np.unique(phase)]
    out = None
    for k, p in groups:
        res = fn(model.take(k, column=True), int(p), x[k])
        if out is None:
            out = tuple(np.empty(x.shape) for _ in res)
        for whole, part in zip(out, res):
            whole[k] = part
    return out


def accel(model, phase, speed):
    """Eq 15 with the phase (an int) held, as a tuple (for :func:`in_phases`;
    :func:`cvtsim.model.phases.grip` gives eq 15 with the slip margin)."""
    return (phases.grip(model, phase, speed, margin=False),)


def grip_at(model, v, phase, which):
    """Eq 15 (``which`` = 0) or the slip margin (1) at vehicle speeds ``v``
    (one a design of ``model``) with gripping tyres, each in its own
    ``phase`` (:func:`cvtsim.model.phases.grip`)."""
    phase = np.asarray(phase)
    if phase.size and (phase == phase.flat[0]).all():
        out = phases.grip(model, int(phase.flat[0]), v)[which]
        return np.broadcast_to(np.asarray(out, dtype=float), (len(v),)).copy()
    out = np.empty(len(v))
    for p in np.unique(phase):
        k = np.nonzero(phase == p)[0]
        out[k] = phases.grip(model.take(k), int(p), v[k])[which]
    return out


def slip_margin(model, v, phase):
    """The slip margin, eq 15 - eq 28 (the tyres slip where it is positive),
    at vehicle speeds ``v`` (one a design of ``model``) with gripping tyres,
    each in its own ``phase`` [m/s^2]."""
    return grip_at(model, v, phase, 1)


def polish(model, phase, which, xl, xr, shift=0.0, acc: Accuracy = DEFAULT_ACCURACY):
    """Root of eq 15 (``which`` = 0) or of the slip margin (1), or of
    ``which(model, phase, v)`` (a function of the speed in a phase), minus
    ``shift`` in [xl, xr], where it changes sign, for designs all in ``phase``."""
    width = xr - xl

    def g(x):
        v = xl + x * width
        return (which(model, phase, v) if callable(which)
                else phases.grip(model, phase, v)[which]) - shift

    x = illinois(g, g(np.zeros_like(xl)), g(np.ones_like(xl)), acc)
    return xl + x * width


def polish_in_phases(model, which, phase, xl, xr, shift=None, acc=DEFAULT_ACCURACY):
    """:func:`polish` for roots each in its own phase (one a design of ``model``;
    ``which`` as there)."""
    root = np.empty(len(xl))
    shift = np.zeros(len(xl)) if shift is None else shift
    for p in np.unique(phase):
        k = np.nonzero(phase == p)[0]
        root[k] = polish(model.take(k), int(p), which, xl[k], xr[k], shift[k], acc)
    return root


def first_per_row(row, mask):
    """Indices of the first True of ``mask`` for each value of ``row`` (each
    row's entries in phase order), by row."""
    j = np.nonzero(mask)[0]
    return j[np.unique(row[j], return_index=True)[1]]


def may_hide_a_root(f):
    """For samples ``f`` (shape (pairs, m)) of a smooth function at evenly
    spaced points, whether it may cross zero between two samples of the same
    sign: between them it strays from the straight line through them by at
    most h^2 max|f''| / 8, and h^2 f'' is estimated by the largest second
    difference, taken four times over."""
    d2 = np.abs(f[:, :-2] - 2.0 * f[:, 1:-1] + f[:, 2:]).max(axis=1)
    near = np.minimum(np.abs(f[:, :-1]), np.abs(f[:, 1:])) <= 0.5 * d2[:, None]
    same = (f[:, :-1] > 0.0) == (f[:, 1:] > 0.0)
    return (near & same).any(axis=1)


def _refine_peaks(pairs, x, a, margin, phase, threshold, iterations: int = 40):
    """Where no sample of a pair's slip margin is above ``threshold`` but its
    largest lies between two samples close enough to it that the margin may
    reach the threshold between them (its distance below it at most twice the
    second difference there), find that peak by golden-section search between
    the neighbours and put the sample there (in place, the samples kept in
    order): a smooth margin that barely crosses between samples (the tyres at
    the limit for an instant) is not missed."""
    m = x.shape[1]
    if m < 3:
        return
    k = np.argmax(margin, axis=1)
    rows = np.arange(x.shape[0])
    km = np.clip(k, 1, m - 2)
    f0, f1, f2 = margin[rows, km - 1], margin[rows, km], margin[rows, km + 1]
    d2 = np.abs(f0 - 2.0 * f1 + f2)
    j = np.nonzero(~(margin > threshold[:, None]).any(axis=1)
                   & (threshold - margin[rows, k] <= 2.0 * d2))[0]
    if j.size == 0:
        return
    # The peak lies between the largest sample's neighbours; the sample
    # replaced is an interior one (the ends are where the stretch starts and
    # the phase boundary).
    lo = x[j, np.maximum(k[j] - 1, 0)].copy()
    hi = x[j, np.minimum(k[j] + 1, m - 1)].copy()
    k = km[j]
    sub = pairs.take(j)
    ph = phase[j]
    golden = 0.5 * (math.sqrt(5.0) - 1.0)

    def f(z):
        return in_phases(phases.grip, sub, z[:, None], ph)[1][:, 0]

    c, d = hi - golden * (hi - lo), lo + golden * (hi - lo)
    fc, fd = f(c), f(d)
    # The margin's curvature from the samples: within a bracket of width w
    # about the peak it rises at most 1/2 |f''| w^2 above the best point found.
    spacing = x[j, 1] - x[j, 0]
    curvature = d2[j] / (spacing * spacing)
    for _ in range(iterations):
        # Done, each pair: its margin found above the threshold (it slips
        # there), or too far below it to reach it within the bracket; or the
        # bracket shrunk to rounding.
        best = np.maximum(fc, fd)
        found = best > threshold[j]
        out_of_reach = best + 0.5 * curvature * (hi - lo) ** 2 < threshold[j]
        if (found | out_of_reach).all() or np.all(hi - lo <= 1e-12 * hi):
            break
        left = fc > fd  # the peak is in [lo, d]: d becomes the new c
        hi = np.where(left, d, hi)
        lo = np.where(left, lo, c)
        c, d = np.where(left, hi - golden * (hi - lo), d), np.where(left, c, lo + golden * (hi - lo))
        # One new point a pair (golden section reuses the other).
        new = f(np.where(left, c, d))
        fc, fd = np.where(left, new, fd), np.where(left, fc, new)
    xv = np.where(fc > fd, c, d)
    av, mv = in_phases(phases.grip, sub, xv[:, None], ph)
    better = mv[:, 0] > margin[j, k]
    j, k = j[better], k[better]
    x[j, k], a[j, k], margin[j, k] = xv[better], av[better, 0], mv[better, 0]


def scan(model, v_from, acc: Accuracy = DEFAULT_ACCURACY):
    """Where gripping runs from ``v_from`` (one a design) stop accelerating,
    where they first slip and where their front wheels lift:
    :func:`scan_at` with ``acc.coarse_samples`` per phase, and again with
    ``acc.samples`` for the designs where the coarse samples cannot rule out
    a sign change between them. Batches of fewer than ``acc.coarse_min``
    designs are sampled at ``acc.samples`` at once. Returns ``(top, kind,
    onset, lift)`` (see :func:`scan_at`)."""
    bounds = model.bounds()
    if acc.coarse_samples >= acc.samples or len(model) < acc.coarse_min:
        return scan_at(model, bounds, v_from, acc, acc.samples)[:4]
    top, kind, onset, lift, unsure = scan_at(model, bounds, v_from, acc, acc.coarse_samples,
                                             check=True)
    if unsure.any():
        k = np.nonzero(unsure)[0]
        top[k], kind[k], onset[k], lift[k] = scan_at(model.take(k), bounds[k], v_from[k], acc,
                                                     acc.samples)[:4]
    return top, kind, onset, lift


def scan_at(model, bounds, v_from, acc, samples, check=False):
    """Where gripping runs from ``v_from`` stop accelerating and where they
    first slip, sampling each phase at ``samples`` points.

    Returns ``(top, kind, onset, lift, unsure)``: the top speed and how it
    is reached (a :class:`Stop`: the governor, a root of eq 15, held at a
    phase change where eq 15 jumps to <= 0, cannot start, or eq 15 already
    <= 0 at ``v_from``), the first speed at which eq 15 exceeds eq 28 (NaN
    if none below the top speed), and the first at which eq 1's front axle
    load at eq 15's acceleration is at most zero (NaN if none below the top
    speed and the onset: :func:`lift_scan`). With ``check``, ``unsure`` says
    which designs have a pair whose samples of eq 15, of the margin or of
    the front load may hide a sign change (:func:`may_hide_a_root`).
    """
    n = len(model)
    top = bounds[:, 4].copy()
    kind = np.full(n, int(GOVERNOR))
    onset = np.full(n, np.nan)
    lift = np.full(n, np.nan)
    unsure = np.zeros(n, dtype=bool)
    lo = np.maximum(bounds[:, :4], v_from[:, None])
    hi = bounds[:, 1:]
    phase, row = np.nonzero((hi > lo).T)  # the pairs, by phase (each phase a slice)
    if row.size == 0:
        return top, kind, onset, lift, unsure
    lo, hi = lo[row, phase], hi[row, phase]
    x = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, samples)
    pairs = model.take(row)
    a, margin = in_phases(phases.grip, pairs, x, phase)
    threshold = np.where(v_from[row] > 0.0, acc.regrip_margin, 0.0)
    if check:
        hides_top = may_hide_a_root(a)
        hides_onset = may_hide_a_root(margin - threshold[:, None])
    _refine_peaks(pairs, x, a, margin, phase, threshold)
    # -- top speed: the first sample where eq 15 <= 0
    neg = a <= 0.0
    top_phase = np.full(n, GOVERNED)  # the phase of the pair holding the top
    j = first_per_row(row, neg.any(axis=1))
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
            below = grip_at(model.take(i[here]), lo_s[here], p_s[here] - 1, 0)
            kind[i[here[below <= 0.0]]] = DECEL
        jj, kk = j[~start], k[~start]
        if jj.size:
            root = x[jj, kk].copy()
            inexact = a[jj, kk] != 0.0
            if inexact.any():
                js, ks = jj[inexact], kk[inexact]
                root[inexact] = polish_in_phases(model.take(row[js]), 0, phase[js],
                                                 x[js, ks - 1], x[js, ks], acc=acc)
            top[row[jj]] = root
            kind[row[jj]] = RESISTANCE
        top_phase[row[j]] = phase[j]
    # -- slip onset: the first sample where the margin > 0 (after a slide:
    # > regrip_margin), below the top
    pos = margin > threshold[:, None]
    j = first_per_row(row, pos.any(axis=1) & (phase <= top_phase[row]))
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
                root[inexact] = polish_in_phases(model.take(row[js]), 1, phase[js],
                                                 x[js, ks - 1], x[js, ks], threshold[js], acc)
            r_on[mid] = root
        i = row[j]
        below = r_on < np.where(phase[j] == top_phase[i], top[i], np.inf)
        onset[i[below]] = r_on[below]
        # Tyres that slip at rest on grip that cannot move the car (their
        # sliding grip, mu_k, does not overcome grade and hitch): the wheels
        # spin and the car stays where it is. It cannot start.
        stuck = np.nonzero(below & (r_on == 0.0) & (v_from[i] == 0.0))[0]
        if stuck.size:
            k = i[stuck]
            sub = model.take(k)
            a_slide = phases.slide(sub, 0, np.zeros(k.size), np.zeros(k.size))[0]
            k = k[a_slide <= 0.0]
            onset[k], top[k], kind[k] = np.nan, 0.0, NONE
    front = lift_scan(model, pairs, row, phase, x, a, top, kind, onset, top_phase, lift, acc)
    if check:
        # Only the pairs up to the one holding the top speed, and for the
        # onset and the front lift (which ends a stretch only before the
        # onset) up to the one where the margin first exceeds zero, matter.
        onset_phase = top_phase.copy()
        if j.size:
            onset_phase[row[j]] = phase[j]
        matters = ((hides_top & (phase <= top_phase[row]))
                   | ((hides_onset | may_hide_a_root(front)) & (phase <= onset_phase[row])))
        unsure[row[matters]] = True
    return top, kind, onset, lift, unsure


def lift_scan(model, pairs, row, phase, x, a, top, kind, onset, top_phase, lift, acc):
    """Where the front wheels of gripping runs first lift: the first sample
    of each design's pairs (speeds ``x``, eq 15 ``a``, the pairs' designs
    ``pairs`` of rows ``row`` of ``model``) at which eq 1's front axle load
    (:func:`cvtsim.model.phases.front_load`) is at most zero, polished to
    its root (:func:`cvtsim.model.lift.grip_front_load`), put into ``lift``
    (in place) where it comes below the top speed and before the slip onset
    (at the onset itself the tyres slip first: where they slip from the
    start, eq 15's acceleration that would lift the front is never
    reached). Returns the front loads sampled up to the onset, each held
    beyond it at its last value there (past the onset the tyres slide, and
    eq 15 no longer moves the car)."""
    front = phases.front_load(pairs.take(slice(None), column=True), x, a)
    # The samples up to the onset, and the first beyond it (a root between
    # them may lie below it).
    before = ~(x > onset[row][:, None])
    upto = before.copy()
    upto[:, 1:] |= before[:, :-1]
    low = (front <= 0.0) & upto
    j = first_per_row(row, low.any(axis=1) & (phase <= top_phase[row]))
    if j.size:
        k = np.argmax(low[j], axis=1)
        at = x[j, k].copy()
        inexact = (k > 0) & (front[j, k] != 0.0)
        if inexact.any():
            js, ks = j[inexact], k[inexact]
            at[inexact] = polish_in_phases(model.take(row[js]), grip_front_load, phase[js],
                                           x[js, ks - 1], x[js, ks], acc=acc)
        i = row[j]
        first = ((at < np.where(phase[j] == top_phase[i], top[i], np.inf))
                 & ~(at >= onset[i]) & (kind[i] != NONE))
        lift[i[first]] = at[first]
    if before.all():
        return front
    last = np.maximum.accumulate(np.where(before, np.arange(x.shape[1]), 0), axis=1)
    return np.take_along_axis(front, last, axis=1)


# -- one run ------------------------------------------------------------------------

def batch_of_one(model):
    """A model of floats as a batch of one design."""
    if model.n is not None:
        return model
    base = model.vehicle
    designs = {k: [getattr(model, k)] for k in INPUTS
               if k != "torque_polynomial" and getattr(model, k) != getattr(base, k)}
    designs["gearbox_ratio"] = [model.gearbox_ratio]
    return Model.of(base, designs=designs)


def top_speed(model, acc: Accuracy = DEFAULT_ACCURACY, v_from: float = 0.0):
    """The highest speed a gripping run of one design reaches from rest (or
    from ``v_from``), and how it is limited.

    Returns ``(speed, limit, finite)``: ``limit`` names the :class:`Stop`
    (``"governor"``, ``"resistance"`` where eq 15 falls to zero first,
    ``"phase_boundary"`` where it is held at a phase change, ``"none"``
    when eq 15 is not positive even at rest); ``finite`` says whether the
    speed is reached in finite time (not where eq 15 falls smoothly to zero).
    """
    top, kind = scan(batch_of_one(model), np.full(1, float(v_from)), acc)[:2]
    stop = Stop(int(kind[0]))
    return float(top[0]), LIMIT_NAMES[stop], stop in (GOVERNOR, HOLD)


def slip_onset(model, acc: Accuracy = DEFAULT_ACCURACY):
    """The vehicle speed at which a gripping run of one design first slips,
    or ``None``."""
    onset = scan(batch_of_one(model), np.zeros(1), acc)[2][0]
    return None if np.isnan(onset) else float(onset)


def front_lift(model, acc: Accuracy = DEFAULT_ACCURACY):
    """The vehicle speed at which the front wheels of a gripping run of one
    design from rest first lift (eq 1's front axle load at eq 15's
    acceleration falls to zero, below the top speed and the slip onset), or
    ``None``."""
    lift = scan(batch_of_one(model), np.zeros(1), acc)[3][0]
    return None if np.isnan(lift) else float(lift)


def onset_phase(model, speed) -> str:
    """The name of the phase in which a slip that begins at ``speed`` begins."""
    return PHASES[min(int(phases.phase_at(model, speed)), len(PHASES) - 1)]


def cannot_start_message(model) -> str:
    """Why a design cannot start, in one line."""
    d = phases.drive(model, 0, 0.0)
    resist = model.rolling_force + model.other_force
    if phases.grip(model, 0, 0.0)[0] > 0.0:  # the drive moves it, the tyres do not
        a_slide = float(phases.slide(model, 0, 0.0, 0.0)[0])
        return (f"the car cannot start: at rest its tyres slip (the drive exceeds their grip), "
                f"and sliding (kinetic_friction = {float(model.kinetic_friction):.3g}) they "
                f"give {a_slide:.3g} m/s^2, not enough against {float(resist):.1f} N of "
                f"rolling, grade and hitch resistance (gearbox_ratio = "
                f"{float(model.gearbox_ratio):.4g})")
    return (f"the car cannot start: at rest the drive gives {float(d.tractive_force):.1f} N "
            f"(clutch torque {float(d.torque):.2f} N m through an overall ratio of "
            f"{float(d.overall_ratio):.3g}) against {float(resist):.1f} N "
            f"of rolling, grade and hitch resistance (gearbox_ratio = "
            f"{float(model.gearbox_ratio):.4g}, mass = {float(model.mass):.4g} kg)")
