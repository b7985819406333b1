"""The exact solver's whole run, for a batch of designs: gripping stretches
(:mod:`.quadrature`), slides (:mod:`.sliding`) and, rarely, a slowdown from
above the top speed (:mod:`.decel`), in turn until no design slips on; and
the split of a large batch over an executor. A run whose front wheels lift
(in any of them) ends there."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from cvtsim.model.limits import DECEL, GOVERNOR, HOLD, LIFT, NONE, ONSET, is_one_of
from cvtsim.results.run import CANNOT_START, COMPLETED, DISTANCE_NOT_COVERED, FRONT_LIFT
from cvtsim.solvers.exact.decel import decel
from cvtsim.solvers.exact.launch import LaunchBatch, launch_batch
from cvtsim.solvers.exact.quadrature import Segment, grip, grip_blocks
from cvtsim.solvers.exact.sliding import slide_batch


@dataclass
class Outcome:
    """Summary figures for every design, and for single runs what a series needs."""

    traversal: np.ndarray
    speed_at_distance: np.ndarray
    top_speed: np.ndarray
    top_kind: np.ndarray
    time_to_top: np.ndarray
    distance_to_top: np.ndarray
    slip_time: np.ndarray
    status: np.ndarray
    end_time: np.ndarray
    #: per design (single runs only): [("grip", segment, row), ("slip", record), ...]
    parts: dict
    first: Segment
    #: runs stopped by ``Accuracy.max_slides``
    unresolved: np.ndarray
    #: where the front wheels lift (NaN: they do not, within the run): the
    #: time, the vehicle speed and the tyre surface speed [s, m/s], and
    #: whether the tyres were sliding then
    lift: "Lifts"
    #: the launch from parts (``clutch_model = "parts"``), else None
    launch: "LaunchBatch | None" = None


@dataclass
class Lifts:
    """Where each design's front wheels lift, as the run's pieces find it."""

    time: np.ndarray
    speed: np.ndarray
    surface_speed: np.ndarray
    sliding: np.ndarray

    @classmethod
    def none(cls, n):
        """No design's front wheels lift (yet)."""
        return cls(np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan),
                   np.zeros(n, dtype=bool))

    def found(self, rows, time, speed, surface_speed, sliding=False):
        """The designs ``rows`` lift at ``time``, ``speed`` and ``surface_speed``."""
        self.time[rows], self.speed[rows] = time, speed
        self.surface_speed[rows], self.sliding[rows] = surface_speed, sliding


def solve(model, settings, acc, record=False) -> Outcome:
    """Every design of ``model`` (a batch) from rest: gripping stretches by
    quadrature, slides by the vectorised DOP853, again and again until none
    slips on (or ``settings.max_time``)."""
    n = len(model)
    distance, max_time = settings.distance, settings.max_time
    # (A series needs the quadrature objects; a sweep runs in blocks.)
    grip_pass = grip if record else grip_blocks
    zeros = np.zeros(n)
    start, w_first = None, None
    if model.clutch_model == "parts":  # the launch as the clutch does it, to the lock
        start = launch_batch(model, distance, max_time, acc, record)
        seg = grip_pass(model, start.y[:, 0], start.t, start.y[:, 2], distance, acc)
        w_first = _from_launch(seg, start)
    else:
        seg = grip_pass(model, zeros, zeros, zeros, distance, acc)
    traversal = seg.traversal.copy()
    v_dist = seg.speed_at_distance.copy()
    lifts = Lifts.none(n)
    k = np.nonzero(seg.kind == LIFT)[0]
    lifts.found(k, seg.t_end[k], seg.top[k], seg.top[k])
    finite = is_one_of(seg.kind, GOVERNOR, HOLD)
    t_top = np.where(finite, seg.t_end, np.nan)
    s_top = np.where(finite, seg.s_end, np.nan)
    slides_at = []  # (designs, start, end) of each round of slides
    parts = {i: [("grip", seg, i)] for i in range(n)} if record else {}
    if start is not None and record:
        for i in range(n):
            alone = start.sliding[i] or not start.locked[i]
            parts[i] = [("launch", start, i)] + ([] if alone else parts[i])
    # Ratios that slip: sliding, then gripping again, until none slips on.
    idx = np.nonzero(seg.kind == ONSET)[0]
    t, s, v = seg.t_end[idx], seg.s_end[idx], seg.top[idx]
    w = None if w_first is None else w_first[idx]
    unresolved = np.zeros(n, dtype=bool)
    slides = 0
    while idx.size:
        # A gripping stretch may end (and a slide begin) past max_time: the
        # run is over there.
        # So may one that begins once the run is over: the distance covered
        # and the top speed reached (or never reached in finite time).
        pending_top = is_one_of(seg.top_kind[idx], GOVERNOR, HOLD) & np.isnan(t_top[idx])
        late = ~(t < max_time) | (~np.isnan(traversal[idx]) & ~pending_top)
        if late.any():
            idx, t, s, v = idx[~late], t[~late], s[~late], v[~late]
            pending_top = pending_top[~late]
            w = None if w is None else w[~late]
            if idx.size == 0:
                break
        slides += 1
        if slides > acc.max_slides:
            # A guard, never met in the tests: a run is never left to hang.
            unresolved[idx] = True
            break
        run = slide_batch(model.take(idx), t, s, v, distance, max_time, acc, record,
                          ends_at_distance=~pending_top, w0=w)
        w = None
        slides_at.append((idx, t, run.t_end))
        new = np.isnan(traversal[idx]) & ~np.isnan(run.traversal)
        traversal[idx[new]] = run.traversal[new]
        v_dist[idx[new]] = run.speed_at_distance[new]
        if record:
            for j, i in enumerate(idx):
                parts[i].append(("slip", SlipRecord(
                    float(t[j]), float(s[j]), float(v[j]), float(run.t_end[j]),
                    float(run.s_end[j]), float(run.v_end[j]), run.steps[j],
                    bool(run.timed_out[j]), bool(run.lifted[j]))))
        k = np.nonzero(run.lifted)[0]
        lifts.found(idx[k], run.t_end[k], run.v_end[k], run.w_end[k], True)
        keep = ~run.timed_out & ~run.lifted
        idx, run_t, run_s, run_v = idx[keep], run.t_end[keep], run.s_end[keep], run.v_end[keep]
        if idx.size == 0:
            break
        nxt = grip_pass(model.take(idx), run_v, run_t, run_s, distance, acc)
        for j in np.nonzero(nxt.kind == DECEL)[0]:
            # The slide (eq 28 leaves drag out) carried the car past its top
            # speed: it slows down towards it, gripping. Rare: one at a time.
            i = idx[j]
            dec = decel(model.row(i), float(run_t[j]), float(run_s[j]),
                        float(run_v[j]), distance, max_time, acc,
                        float(seg.top_speed[i]), int(seg.top_kind[i]))
            if np.isnan(traversal[i]) and dec.traversal is not None:
                traversal[i], v_dist[i] = dec.traversal, dec.speed_at_distance
            if dec.t_top is not None:
                t_top[i], s_top[i] = dec.t_top, dec.s_top
            if dec.lifted:
                lifts.found(i, dec.t_end, dec.v_end, dec.v_end)
            if record:
                parts[i].append(("decel", dec))
        new = np.isnan(traversal[idx]) & ~np.isnan(nxt.traversal)
        traversal[idx[new]] = nxt.traversal[new]
        v_dist[idx[new]] = nxt.speed_at_distance[new]
        k = np.nonzero(nxt.kind == LIFT)[0]
        lifts.found(idx[k], nxt.t_end[k], nxt.top[k], nxt.top[k])
        fin = is_one_of(nxt.kind, GOVERNOR, HOLD)
        t_top[idx[fin]] = nxt.t_end[fin]
        s_top[idx[fin]] = nxt.s_end[fin]
        if record:
            for j, i in enumerate(idx):
                if nxt.kind[j] != DECEL:
                    parts[i].append(("grip", nxt, j))
        again = nxt.kind == ONSET
        idx, t, s, v = idx[again], nxt.t_end[again], nxt.s_end[again], nxt.top[again]

    cannot = seg.top_kind == NONE
    if start is not None:
        cannot = cannot | start.cannot_start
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
    # A top speed reached in finite time but not reached (a slide that lasts
    # to max_time): the run goes on to max_time, as the stepping solver's.
    end[is_one_of(seg.top_kind, GOVERNOR, HOLD) & np.isnan(t_top) & ~cannot] = max_time
    end = np.minimum(end, max_time)
    # The front wheels lifting ends the run there, if it comes before the
    # run's end: within max_time, and before the distance or with a top
    # speed reachable in finite time still to come (a design stops being
    # integrated where it lifts, so its top speed is not reached then). Such
    # a run does not complete: it has no traversal time.
    lifted = (~(lifts.time >= max_time) & ~np.isnan(lifts.time)
              & (np.isnan(traversal) | is_one_of(seg.top_kind, GOVERNOR, HOLD)))
    status[lifted] = FRONT_LIFT
    end[lifted] = lifts.time[lifted]
    traversal[lifted] = v_dist[lifted] = np.nan
    lifts.time[~lifted] = np.nan
    # The run ends at the distance or the top speed, whichever comes last: a
    # slide still going on then counts up to there.
    slip_time = np.zeros(n)
    for i, t0, t1 in slides_at:
        slip_time[i] += np.maximum(np.minimum(t1, end[i]) - t0, 0.0)
    if start is not None:  # the tyres' slides while the clutch slipped
        slip_time += start.slide_time
    return Outcome(traversal, v_dist, top_speed, seg.top_kind, t_top, s_top,
                   slip_time, status, end, parts, seg, unresolved, lifts, start)


def _from_launch(seg, start):
    """Fold the launch into the first gripping stretch ``seg``, which ran
    from the lock: a design whose tyres slid at the lock slides on from
    there (its stretch ends at once, at the onset), one that could not start
    stands; the distance, where the launch covered it. Returns the tyre
    surface speed each design's first slide starts at."""
    sliding = start.sliding & start.locked
    stuck = start.cannot_start | ~start.locked
    for r in (sliding, stuck):
        seg.kind[r] = ONSET if r is sliding else NONE
        seg.top[r] = start.y[r, 0]
        seg.t_end[r], seg.s_end[r] = start.t[r], start.y[r, 2]
        seg.traversal[r] = seg.speed_at_distance[r] = np.nan
    seg.top_kind[stuck & start.cannot_start] = NONE
    seg.top_speed[stuck & start.cannot_start] = 0.0
    within = ~np.isnan(start.traversal)
    seg.traversal[within] = start.traversal[within]
    seg.speed_at_distance[within] = start.speed_at_distance[within]
    return np.where(sliding, start.y[:, 1], start.y[:, 0])


@dataclass
class SlipRecord:
    t0: float
    s0: float
    v0: float
    t_end: float
    s_end: float
    v_end: float
    steps: list
    timed_out: bool = False  #: still sliding at max_time
    lifted: bool = False  #: ended where the front wheels lift


#: The summary arrays of :class:`Outcome`, in the order :func:`solve_share` gives them.
SUMMARY = ("traversal", "speed_at_distance", "top_speed", "top_kind", "time_to_top",
           "distance_to_top", "slip_time", "status")


#: Freed heap the C allocator keeps for reuse, rather than returning it to the
#: system [bytes] (glibc's M_TOP_PAD): a batch allocates and frees arrays of
#: up to a few MB thousands of times, and with glibc's default each free at
#: the heap's top gives the pages back, to be faulted in again (zeroed) by the
#: next array: about 20,000 page faults, an eighth of the time of a batch of
#: 10,000 designs.
HEAP_PAD = 64 << 20
_heap_kept = []


def keep_freed_heap() -> None:
    """Ask glibc to keep :data:`HEAP_PAD` of freed heap, for the rest of
    this process (a no-op where the C library is not glibc, and after the
    first call).

    An option for a process that runs batches, which the library never sets
    itself (the ``cvtsim`` command sets it for its own process): it is the
    host's allocator, for all its work, and it cannot be set back. glibc has
    no call that reads M_TOP_PAD (the host's own value, from
    ``MALLOC_TOP_PAD_`` or ``GLIBC_TUNABLES``, is not known), and setting it
    also stops glibc from raising its mmap threshold as it goes, for good.
    Worker processes forked afterwards keep it too."""
    if _heap_kept:
        return
    _heap_kept.append(True)
    import ctypes  # noqa: PLC0415 (only for a batch)
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt if hasattr(libc, "gnu_get_libc_version") else None
    except (OSError, AttributeError):
        mallopt = None
    if mallopt is not None:
        mallopt(-2, HEAP_PAD)  # M_TOP_PAD (malloc.h)


def freed_heap_kept() -> bool:
    """Whether :func:`keep_freed_heap` was called in this process."""
    return bool(_heap_kept)


def solve_share(model, settings, acc):
    """One share of a batch: the summary arrays of :func:`solve`, in pieces
    of at most ``acc.chunk`` designs (so that memory is bounded and the time
    per design does not grow with the batch)."""
    n = len(model)
    if n >= acc.process_min:
        from cvtsim.solvers.executor import one_blas_thread  # noqa: PLC0415 (only for a large batch)

        with one_blas_thread():
            return _solve_share(model, settings, acc)
    return _solve_share(model, settings, acc)


def _solve_share(model, settings, acc):
    n = len(model)
    if n <= acc.chunk:
        out = solve(model, settings, acc)
        return tuple(getattr(out, name) for name in SUMMARY)
    parts = [_solve_share(model.take(slice(i, i + acc.chunk)), settings, acc)
             for i in range(0, n, acc.chunk)]
    return tuple(np.concatenate([part[j] for part in parts]) for j in range(len(SUMMARY)))


def solve_summary(model, settings, acc, executor=None):
    """The summary arrays of :func:`solve` for every design. A large batch
    (``acc.process_min`` designs or more) is cut into interleaved shares (each
    takes every k-th design, so that the designs that slip, which cost the
    most, are shared evenly), run through ``executor`` (a
    :class:`cvtsim.solvers.executor.Executor`; None: in this process). A design's
    figures do not depend on its share beyond the last bits (a root polish
    or a step's events stop when the last design of the batch is done: for
    the 10,000-ratio sweep, in one process or two, at most 5e-15 s)."""
    n = len(model)
    if executor is None or n < acc.process_min:
        return solve_share(model, settings, acc)
    # A share a worker at least, and no share much above acc.chunk designs (so
    # that a cluster's many workers all get some).
    ways = max(1, executor.parallelism, -(-n // acc.chunk) if executor.parallelism > 2 else 1)
    shares = [model.take(slice(k, None, ways)) for k in range(ways)]
    parts = executor.map(partial(solve_share, settings=settings, acc=acc), shares)
    merged = []
    for j in range(len(SUMMARY)):
        whole = np.empty(n, dtype=parts[0][j].dtype)
        for k, part in enumerate(parts):
            whole[k::ways] = part[j]
        merged.append(whole)
    return tuple(merged)
