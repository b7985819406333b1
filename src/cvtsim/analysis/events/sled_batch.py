"""The sled pull for a batch of designs at once (:func:`sled_pull_batch`):
vectorised DOP853, each design with its own step and its own pull, the
events located on the method's continuous extension."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.events.pull_rates import (GRIP, GRIP_HELD, HELD, LOCKED, SLIDE, Pull,
                                               onset_margin, rates, side_rate)
from cvtsim.model import phases
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Column, Exportable, flag_cell, json_ready, number_cell
from cvtsim.solvers.dop853 import dense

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

#: Per-design columns of :class:`SledPullBatch` after the varied inputs.
SLED_COLUMNS = (
    ("distance_pulled", "m"),
    ("time", "s"),
    ("top_speed", "m/s"),
    ("stalled", "-"),
    ("wheel_slip", "-"),
    ("final_hitch_force", "N"),
    ("cannot_start", "-"),
)
#: The columns of :data:`SLED_COLUMNS` that hold yes or no.
FLAG_COLUMNS = ("stalled", "wheel_slip", "cannot_start")


@dataclass(frozen=True)
class SledPullBatch(Exportable):
    """:func:`sled_pull` for every design of a batch, one array entry a
    design: ``distance_pulled`` [m], ``time`` [s] (to the stall, or
    ``max_time``), ``top_speed`` [m/s], ``stalled``, ``wheel_slip``,
    ``final_hitch_force`` [N] and ``cannot_start`` (the car does not move
    off: eq 15 not positive at rest, or spinning tyres that cannot move it);
    ``inputs`` holds the inputs that vary (name -> array), the gearbox ratio
    always among them."""

    distance_pulled: np.ndarray
    time: np.ndarray
    top_speed: np.ndarray
    stalled: np.ndarray
    wheel_slip: np.ndarray
    final_hitch_force: np.ndarray
    cannot_start: np.ndarray
    inputs: dict
    settings: RunSettings

    def __len__(self):
        return len(self.distance_pulled)

    @property
    def gearbox_ratio(self) -> np.ndarray:
        return self.inputs["gearbox_ratio"]

    def headings(self) -> tuple[tuple[str, str], ...]:
        """(name, unit) of each column: the varied inputs, then :data:`SLED_COLUMNS`."""
        from cvtsim.params.vehicle import field_info  # noqa: PLC0415

        return tuple((k, field_info(k).unit) for k in self.inputs) + SLED_COLUMNS

    def columns(self) -> dict:
        out = dict(self.inputs)
        out.update((name, getattr(self, name)) for name, _ in SLED_COLUMNS)
        return out

    def rows(self) -> list[dict]:
        """One JSON-ready dict a design (engine speeds keyed ``_rpm``)."""
        from cvtsim.params.vehicle import ENGINE_SPEED_FIELDS  # noqa: PLC0415

        cols = self.columns()
        keys = [k + "_rpm" if k in ENGINE_SPEED_FIELDS else k for k, _ in self.headings()]
        lists = [np.asarray(cols[k]).tolist() for k, _ in self.headings()]
        return [json_ready(dict(zip(keys, row))) for row in zip(*lists)]

    def json_data(self) -> dict:
        return {"max_time": self.settings.max_time, "pulls": self.rows()}

    def table(self) -> list[Column]:
        """One column a varied input, then one a figure (:data:`SLED_COLUMNS`);
        one row a design."""
        cols = self.columns()
        return [Column(k, u, cols[k], flag_cell if k in FLAG_COLUMNS else number_cell)
                for k, u in self.headings()]


def _crossed(g0, g1, sense):
    """Sign changes as scipy's solve_ivp reads them (a zero at either end
    counts), rising (sense 1) or falling (-1)."""
    return ((g0 <= 0.0) & (g1 >= 0.0)) if sense > 0 else ((g0 >= 0.0) & (g1 <= 0.0))


def sled_pull_batch(vehicle: Vehicle, designs=None, settings: RunSettings | None = None, *,
                    rtol: float = BATCH_RTOL, atol: float = BATCH_ATOL) -> SledPullBatch:
    """:func:`sled_pull` for a batch of designs at once (``designs`` as in
    :func:`cvtsim.simulate.simulate_batch`: an array of gearbox ratios, or a
    mapping of any inputs, ``hitch_force_longitudinal`` and
    ``hitch_force_growth`` among them, to arrays).

    The same model and the same events as :func:`sled_pull` (gripping,
    sliding and sliding with no sliding speed in turn; the slip onset, the
    grip again, the stall), integrated for every design at once by DOP853
    (:mod:`cvtsim.solvers.dop853`: its tableau, error estimate, step
    control and continuous extension), each design with its own step size,
    the model refolded at every stage with each design's hitch force at its
    own distance. Events are located on the continuous extension, and so is
    each design's top speed (where its acceleration turns negative).

    While the tyres slide, each step keeps the surface speed's CVT phase
    (so that the rates are smooth within it) and a phase boundary ends it.
    Sliding wheels that reach a boundary eq 29 cannot cross (positive below
    it, not above: the CVT's efficiency drops there, or the governor) are
    held on it, as the exact solver holds them, until eq 29 lets them go
    (:func:`sled_pull`'s step control chatters across it instead, to the
    same motion, in many small steps).
    """
    return pull_batch(vehicle, designs, settings, rtol, atol)[0]


def pull_batch(vehicle, designs, settings, rtol=BATCH_RTOL, atol=BATCH_ATOL, distance=None):
    """:func:`sled_pull_batch`, and whether each design covered ``distance``
    (a run to it: each design ends there, if it gets there before it stalls)."""
    from cvtsim.model.limits import illinois  # noqa: PLC0415
    from cvtsim.simulate import designs_of  # noqa: PLC0415
    from cvtsim.solvers import dop853 as dop  # noqa: PLC0415
    from cvtsim.params.vehicle import check_settings, check_vehicle  # noqa: PLC0415

    vehicle = check_vehicle(vehicle)
    settings = RunSettings() if settings is None else check_settings(settings)
    columns = designs_of(vehicle, designs)
    n = len(next(iter(columns.values())))
    inputs = {"gearbox_ratio": np.asarray(columns.get(
        "gearbox_ratio", np.full(n, float(vehicle.gearbox_ratio))), dtype=float)}
    inputs.update((k, np.asarray(v, dtype=float)) for k, v in columns.items())
    if "gearbox_ratio" not in columns:
        columns = {"gearbox_ratio": inputs["gearbox_ratio"], **columns}
    pull = Pull(vehicle, columns)
    final0 = pull.pull(0.0).copy()
    growth = pull.growth.copy()
    t_end = float(settings.max_time)

    s_out, t_out, top = np.zeros(n), np.zeros(n), np.zeros(n)
    stalled = np.zeros(n, dtype=bool)
    slid = np.zeros(n, dtype=bool)
    reached = np.zeros(n, dtype=bool)
    goal = np.inf if distance is None else float(distance)

    # At rest: eq 15 against the pull; tyres that slip at rest slide.
    y = np.zeros((3, n))
    m0 = pull.model(y[2])
    a0 = rates(m0, np.full(n, GRIP), y)[0]
    marg = onset_margin(m0, y[0])
    mode = np.where(marg > 0.0, SLIDE, GRIP)
    f = rates(m0, mode, y)
    no_start = (a0 <= 0.0) | ((mode == SLIDE) & (f[0] <= 0.0))
    mode[(mode == SLIDE) & (f[1] < f[0])] = LOCKED
    f = rates(m0, mode, y)
    slid[:] = (mode != GRIP) & ~no_start
    stalled[:] = no_start

    rows = np.nonzero(~no_start)[0]
    pull.keep(rows)
    y, f, marg, mode = y[:, rows], f[:, rows], marg[rows], mode[rows]
    bounds = Model.of(vehicle, designs=columns).bounds()[rows]  # (k, 5)
    q = np.asarray(phases.phase_at(pull.model(y[2]), y[1]), dtype=int)
    raw_lo = np.zeros(rows.size)  # r eq 29 below and above a held row's boundary
    raw_hi = np.zeros(rows.size)
    t = np.zeros(rows.size)
    h = np.full(rows.size, BATCH_FIRST_STEP)
    rejected = np.zeros(rows.size, dtype=bool)
    A, B = dop.A[:dop.N_STAGES, :dop.N_STAGES], dop.B
    n_stages, n_all = dop.N_STAGES, dop.N_STAGES_EXTENDED
    interior = np.arange(1, 5)  # ve, shifting's start and end, the governed speed in bounds()

    iterations = 0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        while rows.size and iterations < BATCH_MAX_ITERATIONS:
            iterations += 1
            k = rows.size
            hs = np.minimum(np.minimum(h, BATCH_MAX_STEP), t_end - t)
            K = np.empty((n_all, 3, k))
            K[0] = f
            flat = K.reshape(n_all, 3 * k)
            for s in range(1, n_stages):
                z = (A[s, :s] @ flat[:s]).reshape(3, k) * hs + y
                rates(pull.model(z[2]), mode, z, out=K[s], q=q)
            y1 = (B @ flat[:n_stages]).reshape(3, k) * hs + y
            m1 = pull.model(y1[2])
            rates(m1, mode, y1, out=K[n_stages], q=q)
            a, grow = dop.accept(flat, y, y1, hs, h, rejected, rtol, atol)
            if a.size == 0:
                continue
            f1 = K[n_stages]
            marg1 = onset_margin(m1, y1[0])
            ya, y1a, ma, qa, ha = y[:, a], y1[:, a], mode[a], q[a], hs[a]
            held_a = np.nonzero((ma == HELD) | (ma == GRIP_HELD))[0]
            lo1, hi1 = raw_lo[a].copy(), raw_hi[a].copy()
            if held_a.size:
                mh = m1.take(a[held_a])
                vb = y1a[0, held_a]
                ub = y1a[1, held_a]
                gh = ma[held_a] == GRIP_HELD
                lo1[held_a] = side_rate(mh, vb, ub, qa[held_a], gh)
                hi1[held_a] = side_rate(mh, vb, ub, qa[held_a] + 1, gh)
            # The boundaries of a sliding surface speed's phase.
            bq = bounds[a]
            up_b = np.where(np.isin(qa + 1, interior), bq[np.arange(a.size), np.minimum(qa + 1, 4)],
                            np.inf)
            down_b = np.where(np.isin(qa, interior), bq[np.arange(a.size), qa], -np.inf)
            sliding = ma == SLIDE
            moving = sliding | (ma == GRIP)
            held = (ma == HELD) | (ma == GRIP_HELD)
            # (event: g at the start, g at the end, rising or falling, whose)
            g = {
                0: (ya[0] - STALL_SPEED, y1a[0] - STALL_SPEED, -1, None),
                1: (marg[a], marg1[a], 1, (ma == GRIP) | (ma == GRIP_HELD)),
                2: (ya[1] - ya[0], y1a[1] - y1a[0], -1, sliding | (ma == HELD)),
                3: (marg[a] - DEFAULT_REGRIP, marg1[a] - DEFAULT_REGRIP, -1, ma == LOCKED),
                4: (raw_lo[a], lo1, -1, held),
                5: (raw_hi[a], hi1, 1, held),
                6: (ya[1] - up_b, y1a[1] - up_b, 1, moving),
                7: (ya[1] - down_b, y1a[1] - down_b, -1, moving),
                8: (ya[2] - goal, y1a[2] - goal, 1, None),
            }
            cross = {}
            for e, (g0, g1, sense, whose) in g.items():
                c = _crossed(g0, g1, sense)
                if e == 5:  # released upwards only once eq 29 above turns positive
                    c = (g0 <= 0.0) & (g1 > 0.0)
                elif e == 6:  # from below the boundary
                    c = (g0 < 0.0) & (g1 >= 0.0)
                elif e == 7:  # from above it, to below
                    c = (g0 >= 0.0) & (g1 < 0.0)
                cross[e] = c if whose is None else c & whose
            peak = (f[0, a] > 0.0) & (f1[0, a] <= 0.0)
            need = peak.copy()
            for c in cross.values():
                need |= c
            x_end = np.ones(a.size)
            which = np.full(a.size, -1)
            y_next = y1a.copy()
            if need.any():
                e_ = np.nonzero(need)[0]
                ae = a[e_]
                Kc = K[:, :, ae]
                Ye = ya[:, e_]
                dop.extra_stages(Kc, Ye, ha[e_], lambda z, out: rates(
                    pull.model(z[2], ae), ma[e_], z, out=out, q=qa[e_]))
                Yt = Ye.T
                Fe = dop.extension(Kc, Yt, y1a[:, e_].T, ha[e_])

                def at(x, r, Yt=Yt, Fe=Fe):
                    """States (3, len(r)) on the extension of rows r (of e_) at x."""
                    return dense(Yt[r], Fe[:, r], x).T

                def locate(ev, x, r, e_=e_, ae=ae):
                    z = at(x, r)
                    if ev == 0:
                        return z[0] - STALL_SPEED
                    if ev == 2:
                        return z[1] - z[0]
                    if ev == 6:
                        return z[1] - up_b[e_[r]]
                    if ev == 7:
                        return z[1] - down_b[e_[r]]
                    if ev == 8:
                        return z[2] - goal
                    mz = pull.model(z[2], ae[r])
                    if ev in (1, 3):
                        return onset_margin(mz, z[0]) - (0.0 if ev == 1 else DEFAULT_REGRIP)
                    return side_rate(mz, z[0], z[1], qa[e_[r]] + (ev == 5),
                                      ma[e_[r]] == GRIP_HELD)

                for ev, c in cross.items():
                    r = np.nonzero(c[e_])[0]
                    if r.size == 0:
                        continue
                    g0, g1 = g[ev][0][e_][r], g[ev][1][e_][r]
                    x = illinois(lambda x, r=r, ev=ev: locate(ev, x, r), g0, g1)
                    first = x < x_end[e_[r]]
                    x_end[e_[r[first]]] = x[first]
                    which[e_[r[first]]] = ev
                # The top speed: where the acceleration turns negative in the step.
                r = np.nonzero(peak[e_])[0]
                if r.size:
                    def accel_at(x, r=r, ae=ae, e_=e_):
                        z = at(x, r)
                        return rates(pull.model(z[2], ae[r]), ma[e_[r]], z, q=qa[e_[r]])[0]
                    xp = np.minimum(illinois(accel_at, f[0, ae[r]], f1[0, ae[r]]), x_end[e_[r]])
                    rr = rows[ae[r]]
                    top[rr] = np.maximum(top[rr], at(xp, r)[0])
                ev_rows = np.nonzero(which >= 0)[0]
                if ev_rows.size:
                    y_next[:, ev_rows] = at(x_end[ev_rows], np.searchsorted(e_, ev_rows))
            else:
                ev_rows = np.zeros(0, dtype=int)
            t_next = t[a] + x_end * ha
            top[rows[a]] = np.maximum(top[rows[a]], y_next[0])
            mode_next, q_next = ma.copy(), qa.copy()
            done = np.zeros(a.size, dtype=bool)
            f_next = f1[:, a].copy()
            marg_next = marg1[a].copy()
            lo_next, hi_next = lo1, hi1
            if ev_rows.size:
                w = which[ev_rows]
                done[ev_rows[w == 0]] = True
                stalled[rows[a[ev_rows[w == 0]]]] = True
                done[ev_rows[w == 8]] = True
                reached[rows[a[ev_rows[w == 8]]]] = True
                change = ev_rows[(w > 0) & (w < 8)]
                if change.size:
                    wc = which[change]
                    yc = y_next[:, change]
                    mc = pull.model(yc[2], a[change])
                    mg = onset_margin(mc, yc[0])
                    new, qn = mode_next[change].copy(), qa[change].copy()
                    # Grip events: the wheels at the car's speed.
                    gripping = np.isin(wc, (1, 2, 3))
                    yc[1, gripping] = yc[0, gripping]
                    slide = (wc == 1) | ((wc == 2) & (mg > DEFAULT_REGRIP))
                    new[gripping] = np.where(slide[gripping], SLIDE, GRIP)
                    # Boundary events: the (surface) speed on the boundary.
                    bc = bounds[a[change]]
                    on_b = np.isin(wc, (6, 7))
                    idx = np.arange(change.size)
                    yc[1, wc == 6] = bc[idx[wc == 6], qa[change][wc == 6] + 1]
                    yc[1, wc == 7] = bc[idx[wc == 7], qa[change][wc == 7]]
                    grip_b = on_b & (new == GRIP)
                    yc[0, grip_b] = yc[1, grip_b]
                    below = np.where(wc == 6, qa[change], qa[change] - 1)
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
                    qn[on_b & ~hold] = np.where(wc[on_b & ~hold] == 6, below[on_b & ~hold] + 1,
                                                below[on_b & ~hold])
                    # Released: moving on, below (4) or above (5) the boundary.
                    off = (wc == 4) | (wc == 5)
                    new[off] = np.where(new[off] == GRIP_HELD, GRIP, SLIDE)
                    qn[wc == 5] = qa[change][wc == 5] + 1
                    # Sliding anew: with no sliding speed where eq 29 would
                    # slow the wheels below the car.
                    fresh = gripping & (new == SLIDE)
                    qn[gripping] = np.asarray(phases.phase_at(mc, yc[1]), dtype=int)[gripping]
                    fs = rates(mc, new, yc, q=qn)
                    lock = fresh & (fs[1] < fs[0])
                    if lock.any():
                        new[lock] = LOCKED
                        fs = rates(mc, new, yc, q=qn)
                    y_next[:, change] = yc
                    mode_next[change], q_next[change] = new, qn
                    f_next[:, change] = fs
                    marg_next[change] = mg
                    lo_next, hi_next = lo_next.copy(), hi_next.copy()
                    lo_next[change], hi_next[change] = lo_c, hi_c
                    slid[rows[a[change]]] |= new != GRIP
            y[:, a] = y_next
            t[a] = t_next
            mode[a], q[a] = mode_next, q_next
            f[:, a] = f_next
            marg[a] = marg_next
            raw_lo[a], raw_hi[a] = lo_next, hi_next
            h[a] = ha * grow
            done |= t_next >= t_end
            if done.any():
                gone = np.zeros(k, dtype=bool)
                gone[a[done]] = True
                fin = rows[gone]
                s_out[fin], t_out[fin] = y[2, gone], t[gone]
                keep = ~gone
                rows, y, t, mode, q, f = (rows[keep], y[:, keep], t[keep], mode[keep], q[keep],
                                          f[:, keep])
                marg, h, rejected = marg[keep], h[keep], rejected[keep]
                raw_lo, raw_hi, bounds = raw_lo[keep], raw_hi[keep], bounds[keep]
                pull.keep(keep)
    if rows.size:  # out of iterations: where they got to
        s_out[rows], t_out[rows] = y[2], t
    return SledPullBatch(s_out, t_out, top, stalled, slid, final0 + growth * s_out, no_start,
                         inputs, settings), reached



__all__ = ["SledPullBatch", "sled_pull_batch", "STALL_SPEED"]
