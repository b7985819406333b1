"""The paper's optimum (section V): the most aggressive gearbox ratio whose
run has no wheel slip, found by bisection on the slip onset to ``1e-3`` in
ratio (:func:`traction_limited_ratio`, :class:`TractionLimit`), and the same
limit as the stepping solver's runs see it (:func:`solver_traction_limit`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from cvtsim.analysis.estimate import analytic_ratio
from cvtsim.errors import ParameterError
from cvtsim.model import phases
from cvtsim.model.limits import (
    GOVERNOR,
    HOLD,
    LIFT,
    NONE,
    ONSET,
    batch_of_one,
    cannot_start_message,
    front_lift,
    scan,
    slip_onset,
)
from cvtsim.model.limits import onset_phase as limits_onset_phase
from cvtsim.model.model import Model
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Exportable, json_ready
from cvtsim.results.run import FRONT_LIFT, RunResult
from cvtsim.simulate import default_solver, simulate, simulate_batch

#: The paper's resolution of the traction-limited ratio (issue 3: "to 1e-3 in
#: ratio"); gear ratios are not made finer than that [-].
RATIO_TOLERANCE = 1e-3


def ratio_tolerance(ratio: float) -> float:
    """The default resolution of a ratio search around ``ratio``:
    :data:`RATIO_TOLERANCE`, and for a ratio below 1 the same share of it
    (1e-3 relative): behind a final drive of 1000, a gearbox ratio of 0.008
    resolved to 1e-3 would be 12 % off."""
    return RATIO_TOLERANCE * min(1.0, float(ratio))


#: Bracket search for the slip onset: from the analytical ratio, grow (or
#: shrink) by this factor per step. 1.25 keeps each step short enough that a
#: narrow band of slipping ratios is not stepped over, at a cost of a few
#: cheap slip-onset evaluations (about a millisecond each).
BRACKET_GROWTH = 1.25

#: The search for the slip onset stops this far from the analytical ratio
#: (either way): a gearbox ratio 64 times (or 1/64 of) eq 8's is no longer a
#: design candidate for the same car, so "never slips" is stated up to there.
BRACKET_SPAN = 64.0
#: How far above the slip onset [fraction of the ratio] the traction-limited
#: ratio search checks that the runs go on slipping (10 ratios): a narrower
#: slip band, the runs gripping again above it, is passed over; at most
#: MAX_BANDS of them.
BAND_CHECK = 0.01
MAX_BANDS = 8

#: What the search found (:attr:`TractionLimit.status`).
FOUND = "found"
NEVER_SLIPS = "never_slips"
SLIPS_AT_EVERY_RATIO = "slips_at_every_ratio"
CANNOT_START_AT_ANY_RATIO = "cannot_start_at_any_ratio"


def slips(vehicle: Vehicle, gearbox_ratio: float, settings: RunSettings | None = None) -> bool:
    """Whether a run at ``gearbox_ratio`` slips (eq 15's acceleration exceeds
    eq 28's limit) before it ends, or its tyres spin at rest on grip that
    cannot move the car (it cannot start for slip), or its front wheels lift
    first (eq 1's front axle load at zero: the run ends there, as one that
    cannot complete it). A run ends at the distance of ``settings`` or at
    its top speed, whichever comes last: a car whose top speed is never
    reached (eq 15 falls smoothly to zero) and that covers the distance
    before the onset does not slip in its run, as the run itself shows
    (issue 10, item 4). Only the gripping stretch up to the onset (or the
    lift) is integrated (no slide). With the launch from parts
    (``clutch_model = "parts"``) the run itself says (the tyres may slip
    while the clutch does)."""
    if vehicle.clutch_model == "parts":
        run = simulate(vehicle, float(gearbox_ratio), settings)
        return bool(run.wheel_slip or run.status in ("cannot_start", "front_lift"))
    model = Model.of(vehicle, float(gearbox_ratio))
    _, kind, onset, lift = scan(batch_of_one(model), np.zeros(1))
    if np.isnan(onset[0]) and np.isnan(lift[0]):
        return int(kind[0]) == NONE and float(phases.grip(model, 0, 0.0)[1]) > 0.0
    from cvtsim.model.accuracy import DEFAULT_ACCURACY  # noqa: PLC0415
    from cvtsim.solvers.exact.quadrature import grip  # noqa: PLC0415

    settings = settings or RunSettings()
    zero = np.zeros(1)
    seg = grip(batch_of_one(model), zero, zero, zero, settings.distance, DEFAULT_ACCURACY)
    if int(seg.kind[0]) not in (ONSET, LIFT) or not seg.t_end[0] < settings.max_time:
        return False
    return bool(np.isnan(seg.traversal[0]) or int(seg.top_kind[0]) in (GOVERNOR, HOLD))


def run_onset(vehicle, gearbox_ratio, settings):
    """Where the run at ``gearbox_ratio`` first slips: its vehicle speed
    [m/s] and phase there (None, None where it does not)."""
    run = simulate(vehicle, float(gearbox_ratio), settings)
    if not run.slips:
        return None, None
    first = run.slips[0]
    phase = next((p.name for p in run.phases if p.start_time <= first.start_time < p.end_time),
                 run.phases[-1].name if run.phases else None)
    return first.start_speed, phase


@dataclass(frozen=True)
class TractionLimit(Exportable):
    """The most aggressive gearbox ratio whose run has no wheel slip.

    ``ratio`` grips and ``slipping_ratio`` (at most ``tolerance`` above it)
    slips; both are ``None`` when there is no such pair in the searched range:
    ``status`` is ``"never_slips"`` (no slip up to ``search_range[1]``) or
    ``"slips_at_every_ratio"`` (slip down to ``search_range[0]``, or at every
    ratio at which the car can start) or ``"cannot_start_at_any_ratio"`` (no
    slip, because the car does not move at any ratio up to ``search_range[1]``).
    ``onset_speed`` [m/s] is where the run at ``slipping_ratio`` starts to
    slip, ``onset_phase`` in which phase.
    ``run`` is the verifying simulation at ``ratio``.
    """

    status: str
    message: str
    ratio: float | None
    slipping_ratio: float | None
    tolerance: float
    start_ratio: float  #: where the bracket search began (eq 8's ratio)
    search_range: tuple[float, float]
    evaluations: int  #: slip-onset evaluations used
    onset_speed: float | None
    onset_phase: str | None
    run: RunResult | None = field(default=None, repr=False, compare=False)

    @property
    def found(self) -> bool:
        return self.status == FOUND

    def summary(self) -> dict:
        return json_ready({
            "status": self.status, "message": self.message,
            "traction_limited_ratio": self.ratio, "slipping_ratio": self.slipping_ratio,
            "tolerance": self.tolerance, "start_ratio": self.start_ratio,
            "search_range": list(self.search_range), "evaluations": self.evaluations,
            "onset_speed": self.onset_speed, "onset_phase": self.onset_phase,
            "traversal_time": None if self.run is None else self.run.traversal_time,
        })

    def json_data(self) -> dict:
        return self.summary()


def traction_limited_ratio(vehicle: Vehicle, settings: RunSettings | None = None,
                           solver: str | None = None, *,
                           tolerance: float | None = None,
                           min_ratio: float | None = None,
                           max_ratio: float | None = None) -> TractionLimit:
    """The paper's optimum: the most aggressive gearbox ratio with no wheel slip.

    The bracket starts at the analytical ratio (eq 8) and grows or shrinks by
    :data:`BRACKET_GROWTH` until one end grips and the other slips, within
    [``min_ratio``, ``max_ratio``] (default: eq 8's ratio divided and
    multiplied by :data:`BRACKET_SPAN`); bisection then narrows it to
    ``tolerance`` (default: :func:`ratio_tolerance` of the ratio). The
    predicate is the slip onset of the model
    (:func:`cvtsim.model.limits.slip_onset`), so no run is simulated until
    the end, where a simulation with ``settings`` and ``solver`` checks that
    the returned ratio does not slip. Bisection assumes that above the onset
    every ratio slips (more torque at the wheels), as it does for the paper's
    car; the grip/slip pair returned is a true transition either way.
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    relative = tolerance is None  # ratio_tolerance() of the ratio bisected on
    if not relative and not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance)
                             and tolerance > 0):
        raise ParameterError("tolerance", tolerance, "must be a positive number")
    start = analytic_ratio(vehicle)
    lo_bound = start / BRACKET_SPAN if min_ratio is None else float(min_ratio)
    hi_bound = start * BRACKET_SPAN if max_ratio is None else float(max_ratio)
    if not (math.isfinite(lo_bound) and lo_bound > 0):
        raise ParameterError("min_ratio", min_ratio, "must be a positive number")
    if not (math.isfinite(hi_bound) and hi_bound > lo_bound):
        raise ParameterError("max_ratio", max_ratio, f"must be above min_ratio = {lo_bound:.6g}")
    start = min(max(start, lo_bound), hi_bound)
    if relative:
        tolerance = ratio_tolerance(start)
    count = 0

    def predicate(g):
        nonlocal count
        count += 1
        return slips(vehicle, g, settings)

    def outcome(status, message, ratio=None, slipping=None, run=None):
        onset_speed = onset_phase = None
        if slipping is not None and vehicle.clutch_model == "parts":
            onset_speed, onset_phase = run_onset(vehicle, slipping, settings)
        elif slipping is not None:
            model = Model.of(vehicle, slipping)
            # (none where the front wheels lift first: the run ends there)
            onset_speed = slip_onset(model) if front_lift(model) is None else None
            if onset_speed is not None:
                onset_phase = limits_onset_phase(model, onset_speed)
        return TractionLimit(status, message, ratio, slipping, float(tolerance), start,
                             (lo_bound, hi_bound), count, onset_speed, onset_phase, run)

    # -- bracket: grip at lo, slip at hi ---------------------------------------
    if predicate(start):
        hi = start
        lo = start
        while True:
            if lo <= lo_bound:
                return outcome(SLIPS_AT_EVERY_RATIO,
                               f"the tyres slip at every gearbox ratio down to {lo_bound:.6g}")
            lo = max(lo / BRACKET_GROWTH, lo_bound)
            if not predicate(lo):
                break
            hi = lo
    else:
        lo = start
        hi = start
        while True:
            if hi >= hi_bound:
                # No slip anywhere, but only a car that moves can be limited
                # by its tyres: most drive at rest is at the highest ratio.
                top = Model.of(vehicle, hi_bound)
                if not phases.grip(top, 0, 0.0)[0] > 0.0:
                    return outcome(CANNOT_START_AT_ANY_RATIO,
                                   f"the car cannot start at any gearbox ratio up to "
                                   f"{hi_bound:.6g} ({cannot_start_message(top)})")
                return outcome(NEVER_SLIPS,
                               f"the tyres do not slip at any gearbox ratio up to "
                               f"{hi_bound:.6g}: traction does not limit the ratio")
            hi = min(hi * BRACKET_GROWTH, hi_bound)
            if predicate(hi):
                break
            lo = hi

    # -- bisection ---------------------------------------------------------------
    while hi - lo > (ratio_tolerance(lo) if relative else tolerance):
        mid = 0.5 * (lo + hi)
        if predicate(mid):
            hi = mid
        else:
            lo = mid
    # The onset predicate counts a slip anywhere below the top speed; a run
    # ends at the distance. Where the runs slip only in a band narrower than
    # BAND_CHECK above the onset and grip again beyond it (the onset moving
    # past the distance), that band is not the traction limit: bracket and
    # bisect on runs (the exact solver's batch) from the ratio that grips
    # beyond it, while the search range lasts.
    def run_slips(ratios):  # (a run that cannot start, or lifts, does not grip either)
        batch = simulate_batch(vehicle, np.asarray(ratios, dtype=float), settings)
        return (np.asarray(batch.wheel_slip, dtype=bool)
                | np.isin(np.asarray(batch.status), ("cannot_start", "front_lift")))

    for _ in range(MAX_BANDS):
        probes = lo * (1.0 + BAND_CHECK * np.arange(1, 11) / 10.0)
        probes = probes[(probes > hi) & (probes <= hi_bound)]
        grips = ~run_slips(probes) if probes.size else np.zeros(0, dtype=bool)
        if not grips.any():
            break
        lower = upper = float(probes[np.argmax(grips)])
        while upper < hi_bound:
            upper = min(upper * BRACKET_GROWTH, hi_bound)
            if run_slips([upper])[0]:
                break
            lower = upper
        else:
            break  # no run slips above the band within the range: keep its onset
        while upper - lower > (ratio_tolerance(lower) if relative else tolerance):
            mid = 0.5 * (lower + upper)
            if run_slips([mid])[0]:
                upper = mid
            else:
                lower = mid
        lo, hi = lower, upper

    # -- verify with a simulation --------------------------------------------------
    # The predicate is the model's exact statement; a solver samples the run,
    # so it can only miss a slip, never find one the predicate does not. Should
    # a solver still report one, step down by the tolerance (a few times) to a
    # ratio that it runs without slip, and say so.
    note = ""
    if relative:
        tolerance = ratio_tolerance(lo)
    run = simulate(vehicle, lo, settings, solver)
    lowered = 0
    while run.wheel_slip:
        lowered += 1
        if lowered > 10 or lo - tolerance < lo_bound:
            raise RuntimeError(
                f"the {solver} solver reports wheel slip at gearbox ratio {lo:.6g}, "
                "where the model's slip onset (eq 15 against eq 28) finds none")
        hi, lo = lo, lo - tolerance
        run = simulate(vehicle, lo, settings, solver)
    if lowered:
        note = (f"; the {solver} solver slipped above the model's onset, so the ratio "
                f"was lowered by {lowered} x {tolerance:g} to a run without slip")
    if run.status == "cannot_start":
        return outcome(SLIPS_AT_EVERY_RATIO,
                       f"the car cannot start at {lo:.6g}, the highest gearbox ratio "
                       f"without wheel slip: it slips at every ratio at which it can "
                       f"start ({run.message})", run=run)
    lift = front_lift(Model.of(vehicle, hi))
    above = (f"slip from {hi:.6g} on" if lift is None else
             f"from {hi:.6g} on the front wheels lift first (at {lift:.4g} m/s, in the "
             f"{limits_onset_phase(Model.of(vehicle, hi), lift)} phase: eq 1)")
    return outcome(FOUND, f"no wheel slip at {lo:.6g}; {above}{note}",
                   ratio=float(lo), slipping=float(hi), run=run)


def solver_traction_limit(vehicle: Vehicle, settings: RunSettings,
                          traction: TractionLimit, progress=None,
                          grips_at: float | None = None,
                          model_slipping: float | None = None) -> TractionLimit:
    """The traction limit as the stepping solver sees it, from the model's.

    The model's onset (the predicate of :func:`traction_limited_ratio`) is
    exact; the stepping solver samples the run and can step over a slip
    shorter than a step, so just above the model's onset its runs may show
    no slip, and a search of least time with it would find ratios above "slip
    from" that do not slip. Here the grip/slip pair is moved up to where the
    stepping runs themselves start to slip (doubling steps from the model's
    pair, then bisection to the same tolerance, on the stepping runs' own
    wheel slip), so that optimize's two searches use one solver and agree;
    the onset named is where that run's first slide begins, and ``run`` the
    recorded run at the grip end. Unchanged when the stepping run at the
    model's slipping ratio slips, or when no pair was found. ``grips_at``: a
    ratio above the pair whose stepping run does not slip, to search up from
    (``model_slipping``: the model's own slipping ratio, for the message).
    """
    from cvtsim.solvers.stepping import simulate_stepping  # noqa: PLC0415

    if not traction.found:
        return traction
    model_onset_ratio = traction.slipping_ratio if model_slipping is None else model_slipping
    count = 0

    def stepping_run(g):
        nonlocal count
        count += 1
        run = simulate_stepping(vehicle, g, settings, record=False)
        if progress is not None:
            progress(count)
        # (a run that ends where its front wheels lift counts as one that slips)
        return replace(run, wheel_slip=run.wheel_slip or run.status == FRONT_LIFT)

    lo, hi = float(traction.ratio), float(traction.slipping_ratio)
    if grips_at is not None:
        lo, hi = grips_at, grips_at + traction.tolerance
    top = traction.search_range[1]
    slipping = stepping_run(hi)
    if slipping.wheel_slip and grips_at is None:
        return replace(traction, evaluations=traction.evaluations + count)
    step = traction.tolerance
    while not slipping.wheel_slip:
        if hi >= top:
            return traction  # (the model slips up there, so cannot be reached)
        lo, hi = hi, min(hi + step, top)
        step *= 2.0
        slipping = stepping_run(hi)
    while hi - lo > traction.tolerance:
        mid = 0.5 * (lo + hi)
        run = stepping_run(mid)
        if run.wheel_slip:
            hi, slipping = mid, run
        else:
            lo = mid
    first = slipping.slips[0].start_speed if slipping.slips else None  # (None: it lifts)
    model = Model.of(vehicle, hi)
    return replace(
        traction, ratio=lo, slipping_ratio=hi,
        onset_speed=None if first is None else float(first),
        onset_phase=None if first is None else limits_onset_phase(model, first),
        evaluations=traction.evaluations + count, run=simulate(vehicle, lo, settings, "stepping"),
        message=(f"no wheel slip at {lo:.6g}; slip from {hi:.6g} on, in the stepping "
                 f"solver's runs (its steps pass over the shortest slides: the model's onset, "
                 f"eq 15 against eq 28, lies lower, at {model_onset_ratio:.6g})"))

