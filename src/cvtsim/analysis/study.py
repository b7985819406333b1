"""Choosing the gearbox ratio: sweeps, the paper's optimum and comparisons.

The paper (section V) simulates a range of gearbox ratios and keeps the most
aggressive one whose run has no wheel slip; it compares it with the analytical
estimate of eq 8 by the 150 ft traversal time. This module does that without
the user guessing a range:

* :func:`sweep` runs a list of ratios and tabulates each run's figures;
* :func:`traction_limited_ratio` finds the most aggressive ratio with no wheel
  slip, by bisection on the slip onset, to ``1e-3`` in ratio;
* :func:`min_time_ratio` finds the ratio of least traversal time, which may lie
  past the slip onset (the paper's slip model is crude, its own words, so this
  is shown beside the paper's answer, not instead of it);
* :func:`optimize` puts the three together, as the paper's Table I and its
  8.54 % improvement;
* :func:`compare` runs several vehicles side by side.

Every function returns a result object that exports to CSV/JSON and plots
through :mod:`cvtsim.viz.plots` (imported only when ``plot`` is called, so this
module never imports matplotlib).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass, field, fields, replace

import numpy as np

from cvtsim.analysis.estimate import analytic_ratio as _analytic_ratio
from cvtsim.model.model import Model
from cvtsim.results.run import RunResult, json_ready, require_pandas, write_or_return
from cvtsim.simulate import BatchSummary, default_solver, simulate, simulate_batch
from cvtsim.model import phases
from cvtsim.model.limits import cannot_start_message, slip_onset, top_speed
from cvtsim.model.limits import onset_phase as limits_onset_phase
from cvtsim.params.vehicle import ParameterError, RunSettings, Vehicle
from cvtsim.io.vehiclefile import field_unit

#: The paper's resolution of the traction-limited ratio (issue 3: "to 1e-3 in
#: ratio"); gear ratios are not made finer than that [-].
RATIO_TOLERANCE = 1e-3


def ratio_tolerance(ratio: float) -> float:
    """The default resolution of a ratio search around ``ratio``:
    :data:`RATIO_TOLERANCE`, and for a ratio below 1 the same share of it
    (1e-3 relative): behind a final drive of 1000, a gearbox ratio of 0.008
    resolved to 1e-3 would be 12 % off."""
    return RATIO_TOLERANCE * min(1.0, float(ratio))

#: Most ratios one sweep may hold. A run takes milliseconds to tens of
#: milliseconds, so 1e5 runs are already minutes to an hour; more is a typo.
MAX_RATIOS = 100_000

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

#: The coarse sweep of :func:`min_time_ratio`: this many ratios spaced
#: geometrically over [centre / span, centre * span]. With 33 points over a
#: factor of 9 neighbours are 7 % apart, fine enough to see the one minimum a
#: traversal time has in practice, coarse enough to run in seconds.
COARSE_POINTS = 33
COARSE_SPAN = 3.0
#: If the coarse minimum lies at an end of the bracket, the bracket is moved by
#: a factor of ``COARSE_SPAN`` that way, at most this many times.
COARSE_EXTENSIONS = 3

#: The exact solver's dense sweep of the slip region before the refinement:
#: this many ratios spaced geometrically from the first slipping ratio to the
#: coarse sweep's upper end. Past the onset the traversal time is not smooth
#: (it jumps where the slide ends in another phase), so a minimum there can
#: sit between coarse points that are all slower (issue 10, item 5: a
#: 400-point sweep of the whole range beat the refined coarse minimum by up
#: to 1.4 %). A batch's cost is in its slides: a car whose runs slide for
#: tens of seconds takes seconds for these 400.
DENSE_POINTS = 400

#: Points of each level of the refinement around the coarse minimum: every
#: level narrows the bracket to the best point's neighbours, a fifth of its
#: width, until neighbours are at most the ratio tolerance apart.
ZOOM_POINTS = 11

#: Runs slower than this multiple of the best time known before the coarse
#: sweep cannot be the minimum, so they are cut off there (their traversal
#: time is then "not covered", i.e. worse); this keeps very mild ratios, which
#: take long to reach their top speed, from dominating the search time.
SEARCH_TIME_FACTOR = 2.0

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"


# -- parsing ratios ------------------------------------------------------------

def parse_ratios(text: str) -> np.ndarray:
    """Gearbox ratios from ``"START:STOP:STEP"`` or ``"R1,R2,..."``.

    A range includes STOP when it falls on the grid (within 1e-9 of a step,
    float rounding of the decimal input); a list keeps the order given.

    >>> parse_ratios("7:8:0.25").tolist()
    [7.0, 7.25, 7.5, 7.75, 8.0]
    >>> parse_ratios("8.03, 7.23").tolist()
    [8.03, 7.23]

    Raises :class:`ParameterError` (field ``ratios``) for an empty text, a
    value that is not a number, a ratio that is not positive, a reversed
    range, a step that is not positive or more than :data:`MAX_RATIOS` ratios.
    """
    allowed_form = ("'START:STOP:STEP' (e.g. '6:10:0.1') or a comma-separated list "
                    "'R1,R2,...' of positive gearbox ratios")
    if not isinstance(text, str):
        raise ParameterError("ratios", text, "must be text: " + allowed_form)
    body = text.strip()
    if not body:
        raise ParameterError("ratios", text, "is empty; give " + allowed_form)

    def number(item, what):
        item = item.strip()
        if not re.fullmatch(_NUMBER, item):
            raise ParameterError("ratios", text,
                                 f"{what} {item!r} is not a number; give " + allowed_form)
        value = float(item)
        if not math.isfinite(value):
            raise ParameterError("ratios", text, f"{what} must be finite")
        return value

    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3:
            raise ParameterError("ratios", text,
                                 "a range needs exactly three parts, START:STOP:STEP")
        start, stop, step = (number(p, w) for p, w in zip(parts, ("START", "STOP", "STEP")))
        if start <= 0:
            raise ParameterError("ratios", text,
                                 f"START = {start:g}: gearbox ratios must be greater than zero")
        if stop < start:
            raise ParameterError("ratios", text,
                                 f"reversed range: STOP = {stop:g} is below START = {start:g}")
        if step <= 0:
            raise ParameterError("ratios", text,
                                 f"STEP = {step:g}: the step must be greater than zero")
        # 1e-9 of a step absorbs the rounding of decimal inputs such as 0.1.
        steps = (stop - start) / step
        if not steps < MAX_RATIOS:  # also catches an infinite count (a tiny step)
            raise ParameterError("ratios", text,
                                 f"gives more than {MAX_RATIOS} ratios; at most "
                                 f"{MAX_RATIOS} are allowed")
        count = math.floor(steps + 1e-9) + 1
        if count > MAX_RATIOS:
            raise ParameterError("ratios", text,
                                 f"gives {count} ratios; at most {MAX_RATIOS} are allowed")
        ratios = start + step * np.arange(count, dtype=float)
        if abs(steps - (count - 1)) <= 1e-9:
            ratios[-1] = stop
        return ratios

    items = body.split(",")
    if len(items) > MAX_RATIOS:
        raise ParameterError("ratios", text,
                             f"gives {len(items)} ratios; at most {MAX_RATIOS} are allowed")
    values = []
    for item in items:
        if not item.strip():
            raise ParameterError("ratios", text, "has an empty item; give " + allowed_form)
        value = number(item, "ratio")
        if value <= 0:
            raise ParameterError("ratios", text,
                                 f"ratio {value:g}: gearbox ratios must be greater than zero")
        values.append(value)
    return np.array(values, dtype=float)


def as_ratios(ratios) -> np.ndarray:
    """Ratios from text (see :func:`parse_ratios`) or any sequence of numbers."""
    if isinstance(ratios, str):
        return parse_ratios(ratios)
    try:
        array = np.atleast_1d(np.asarray(ratios, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError("ratios", ratios, "must be numbers (positive gearbox ratios)") from None
    if array.ndim != 1 or array.size == 0:
        raise ParameterError("ratios", ratios, "must be a non-empty list of gearbox ratios")
    if array.size > MAX_RATIOS:
        raise ParameterError("ratios", f"{array.size} ratios", f"at most {MAX_RATIOS} are allowed")
    if not np.all(np.isfinite(array)) or not np.all(array > 0):
        raise ParameterError("ratios", ratios, "gearbox ratios must be finite and greater than zero")
    return array


# -- sweep -----------------------------------------------------------------------

#: Columns of a sweep: nomenclature name and unit, in CSV order.
SWEEP_COLUMNS = (
    ("gearbox_ratio", "-"),
    ("traversal_time", "s"),
    ("speed_at_distance", "m/s"),
    ("top_speed", "m/s"),
    ("time_to_top_speed", "s"),
    ("distance_to_top_speed", "m"),
    ("wheel_slip", "-"),
    ("slip_time", "s"),
    ("status", "-"),
)


@dataclass(frozen=True)
class SweepResult(BatchSummary):
    """The summary figures of one run per gearbox ratio (the arrays of
    :class:`~cvtsim.simulate.BatchSummary`, one entry a ratio), with the
    vehicle, run settings and solver they came from. Times [s], distances [m],
    speeds [m/s]; NaN where a figure does not exist (a run that does not cover
    the distance; a top speed only approached)."""

    vehicle: Vehicle = field(default=None, repr=False)
    settings: RunSettings = field(default=None, repr=False)
    solver: str = "stepping"

    @classmethod
    def from_batch(cls, batch: BatchSummary, vehicle, settings, solver) -> "SweepResult":
        values = {f.name: getattr(batch, f.name) for f in fields(BatchSummary)}
        return cls(**values, vehicle=vehicle, settings=settings, solver=solver)

    def __len__(self):
        return len(self.gearbox_ratio)

    def varied(self) -> tuple[str, ...]:
        """The inputs the sweep varied besides the gearbox ratio, in order."""
        return tuple(k for k in self.inputs if k != "gearbox_ratio")

    def headings(self) -> tuple[tuple[str, str], ...]:
        """(name, unit) of each column: the varied inputs (by their vehicle
        file keys), then :data:`SWEEP_COLUMNS`."""
        from cvtsim.params.fields import field_info  # noqa: PLC0415

        return tuple((k, field_info(k).unit) for k in self.varied()) + SWEEP_COLUMNS

    def columns(self) -> dict:
        """Every column by its name (see :meth:`headings`)."""
        out = {name: self.inputs[name] for name in self.varied()}
        out.update((name, getattr(self, name)) for name, _ in SWEEP_COLUMNS)
        return out

    def rows(self) -> list[dict]:
        """One dict a design, JSON-ready (``None`` where a figure does not
        exist; engine speeds keyed ``_rpm``, as in the vehicle's JSON)."""
        from cvtsim.params.metadata import ENGINE_SPEED_FIELDS  # noqa: PLC0415

        cols = self.columns()
        keys = [name + "_rpm" if name in ENGINE_SPEED_FIELDS else name
                for name, _ in self.headings()]
        # Column by column (numpy's tolist, NaN and infinity as None): a
        # sweep of 10,000 designs is written in milliseconds.
        lists = []
        for name, _ in self.headings():
            col = np.asarray(cols[name])
            values = col.tolist()
            if col.dtype.kind == "f":
                bad = ~np.isfinite(col)
                if bad.any():
                    for k in np.nonzero(bad)[0].tolist():
                        values[k] = None
            lists.append(values)
        return [dict(zip(keys, row)) for row in zip(*lists)]

    def to_json(self, indent: int | None = 2) -> str:
        """The sweep as JSON; with ``indent``, one run a line (each run
        written compactly, which keeps a large sweep fast to write)."""
        head = json_ready({
            "solver": self.solver,
            "distance": self.settings.distance,
            "time_step": self.settings.time_step if self.solver == "stepping" else None,
        })
        rows = self.rows()
        if indent is None:
            return json.dumps({**head, "runs": rows})
        pad = " " * indent
        lines = [f"{pad}{json.dumps(k)}: {json.dumps(v)}," for k, v in head.items()]
        # One encoder call for every run (json's C encoder; a call a run costs
        # ten times more), then a line each: the runs are flat objects of
        # numbers, booleans, null and fixed words, so "}, {" only ever
        # separates two of them.
        runs = json.dumps(rows)[1:-1].replace("}, {", "},\n" + pad * 2 + "{")
        body = f"{pad}\"runs\": [\n{pad * 2}{runs}\n{pad}]" if rows else f'{pad}"runs": []'
        return "{\n" + "\n".join(lines) + "\n" + body + "\n}"

    def to_csv(self, path=None, *, overwrite: bool = False) -> str | None:
        """One row a ratio, header ``name [unit]``; empty cells where a figure
        does not exist. Returns the text when ``path`` is None."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        headings = self.headings()
        cols = self.columns()
        writer.writerow([f"{name} [{unit}]" for name, unit in headings])
        for k in range(len(self)):
            writer.writerow([_csv_cell(json_ready(_scalar(cols[name][k])))
                             for name, _ in headings])
        return _write_or_return(buffer.getvalue(), path, overwrite)

    def to_pandas(self):
        """One row a ratio as a :class:`pandas.DataFrame`, the columns of the
        CSV without their units (those are in ``frame.attrs["units"]``); NaN
        where a figure does not exist. Needs pandas (optional)."""
        pandas = require_pandas("SweepResult.to_pandas")
        cols = self.columns()
        frame = pandas.DataFrame({name: np.asarray(cols[name]) for name, _ in self.headings()})
        frame.attrs["units"] = dict(self.headings())
        return frame

    def best(self) -> int | None:
        """Index of the least traversal time, or None if no run covered the distance."""
        times = np.where(np.isfinite(self.traversal_time), self.traversal_time, np.inf)
        if not np.any(np.isfinite(times)):
            return None
        return int(np.argmin(times))

    def plot(self, **kwargs):
        """Draw with :func:`cvtsim.viz.plots.plot_sweep`; returns the Figure."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_sweep(self, **kwargs))


def sweep(vehicle: Vehicle, ratios=None, settings: RunSettings | None = None,
          solver: str | None = None, progress=None, designs: dict | None = None,
          executor=None, scheduler=None) -> SweepResult:
    """Run ``vehicle`` at every gearbox ratio in ``ratios`` (text as for
    :func:`parse_ratios`, or numbers), or at every design of ``designs``
    (input name -> array, as :func:`cvtsim.simulate.simulate_batch` takes
    them; ``ratios`` then adds the gearbox ratio to them).

    ``progress``, if given, is called with the number of runs finished so far;
    a large batch runs through ``executor`` (or a dask ``scheduler``'s
    address), see :func:`cvtsim.solvers.executor.get_executor`.
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    designs = dict(designs or {})
    if ratios is not None:
        designs["gearbox_ratio"] = as_ratios(ratios)
    if not designs:
        raise ParameterError("ratios", None, "give the gearbox ratios or the designs to run")
    if scheduler is not None:
        from cvtsim.solvers.executor import get_executor  # noqa: PLC0415

        with get_executor(scheduler=scheduler) as cluster:
            batch = simulate_batch(vehicle, designs, settings, solver, progress=progress,
                                   executor=cluster)
    else:
        batch = simulate_batch(vehicle, designs, settings, solver, progress=progress,
                               executor=executor)
    return SweepResult.from_batch(batch, vehicle, settings, solver)


# -- the traction-limited ratio --------------------------------------------------

FOUND = "found"
NEVER_SLIPS = "never_slips"
SLIPS_AT_EVERY_RATIO = "slips_at_every_ratio"
CANNOT_START_AT_ANY_RATIO = "cannot_start_at_any_ratio"


def slips(vehicle: Vehicle, gearbox_ratio: float, settings: RunSettings | None = None) -> bool:
    """Whether a run at ``gearbox_ratio`` slips (eq 15's acceleration exceeds
    eq 28's limit) before it ends, or its tyres spin at rest on grip that
    cannot move the car (it cannot start for slip). A run ends at the
    distance of ``settings`` or at its top speed, whichever comes last: a car
    whose top speed is never reached (eq 15 falls smoothly to zero) and that
    covers the distance before the onset does not slip in its run, as the
    run itself shows (issue 10, item 4). Only the gripping stretch up to the
    onset is integrated (no slide)."""
    model = Model.of(vehicle, float(gearbox_ratio))
    onset = slip_onset(model)
    if onset is None:
        return top_speed(model)[1] == "none" and float(phases.grip(model, 0, 0.0)[1]) > 0.0
    from cvtsim.model.limits import GOVERNOR, HOLD, ONSET, _batch_of_one  # noqa: PLC0415
    from cvtsim.model.accuracy import DEFAULT_ACCURACY  # noqa: PLC0415
    from cvtsim.solvers.exact.quadrature import grip  # noqa: PLC0415

    settings = settings or RunSettings()
    zero = np.zeros(1)
    seg = grip(_batch_of_one(model), zero, zero, zero, settings.distance, DEFAULT_ACCURACY)
    if int(seg.kind[0]) != ONSET or not seg.t_end[0] < settings.max_time:
        return False
    return bool(np.isnan(seg.traversal[0]) or int(seg.top_kind[0]) in (GOVERNOR, HOLD))


@dataclass(frozen=True)
class TractionLimit:
    """The most aggressive gearbox ratio whose run has no wheel slip.

    ``ratio`` grips and ``slipping_ratio`` (at most ``tolerance`` above it)
    slips; both are ``None`` when there is no such pair in the searched range:
    ``status`` is ``"never_slips"`` (no slip up to ``search_range[1]``) or
    ``"slips_at_every_ratio"`` (slip down to ``search_range[0]``, or at every
    ratio at which the car can start) or ``"cannot_start_at_any_ratio"`` (no
    slip, because the car does not move at any ratio up to ``search_range[1]``). ``onset_speed`` [m/s] is where the run at
    ``slipping_ratio`` starts to slip, ``onset_phase`` in which phase.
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

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent)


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
    start = _analytic_ratio(vehicle)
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
        if slipping is not None:
            model = Model.of(vehicle, slipping)
            onset_speed = slip_onset(model)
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
    def run_slips(ratios):  # (a run that cannot start does not grip either)
        batch = simulate_batch(vehicle, np.asarray(ratios, dtype=float), settings)
        return (np.asarray(batch.wheel_slip, dtype=bool)
                | (np.asarray(batch.status) == "cannot_start"))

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
    return outcome(FOUND,
                   f"no wheel slip at {lo:.6g}; slip from {hi:.6g} on{note}",
                   ratio=float(lo), slipping=float(hi), run=run)


def _solver_traction_limit(vehicle: Vehicle, settings: RunSettings,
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
        return run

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
    first = slipping.slips[0]
    model = Model.of(vehicle, hi)
    return replace(
        traction, ratio=lo, slipping_ratio=hi, onset_speed=float(first.start_speed),
        onset_phase=limits_onset_phase(model, first.start_speed),
        evaluations=traction.evaluations + count, run=simulate(vehicle, lo, settings, "stepping"),
        message=(f"no wheel slip at {lo:.6g}; slip from {hi:.6g} on, in the stepping "
                 f"solver's runs (its steps pass over the shortest slides: the model's onset, "
                 f"eq 15 against eq 28, lies lower, at {model_onset_ratio:.6g})"))


# -- the ratio of least traversal time ----------------------------------------------

@dataclass(frozen=True)
class MinimumTime:
    """The gearbox ratio of least traversal time, and how it was found.

    ``sweep`` is the coarse sweep the search began with (its slower runs are
    cut off once they exceed ``SEARCH_TIME_FACTOR`` times the best time known
    beforehand, so their other figures may be missing); ``evaluations`` counts
    every run.
    """

    ratio: float | None
    traversal_time: float | None
    wheel_slip: bool | None
    bracket: tuple[float, float]
    evaluations: int
    sweep: SweepResult = field(repr=False, compare=False)
    message: str = ""

    def summary(self) -> dict:
        return json_ready({"min_time_ratio": self.ratio, "traversal_time": self.traversal_time,
                       "wheel_slip": self.wheel_slip, "bracket": list(self.bracket),
                       "evaluations": self.evaluations, "message": self.message})


def min_time_ratio(vehicle: Vehicle, settings: RunSettings | None = None,
                   solver: str | None = None, *, traction: TractionLimit | None = None,
                   tolerance: float | None = None, progress=None) -> MinimumTime:
    """The gearbox ratio of least traversal time, slip or no slip.

    A coarse sweep of :data:`COARSE_POINTS` ratios spaced geometrically over a
    factor of :data:`COARSE_SPAN` either side of the traction-limited ratio
    (eq 8's if traction never limits), moved outward while its best point is at
    an end; with the exact solver, a dense sweep of :data:`DENSE_POINTS`
    ratios over the slip region (from the first slipping ratio to the coarse
    sweep's end); then a grid search between the best point's neighbours, narrowed
    level by level (:data:`ZOOM_POINTS` a level) to ``tolerance`` in ratio.
    The time is piecewise smooth in the ratio but may jump (at the slip onset,
    and inside the slip region where the slip ends in another phase), which
    is why sampled grids are used rather than a bracketing minimiser. When the
    slip onset falls between the neighbours, each side of it is searched on
    its own, and the grip side's end, the traction-limited ratio itself, is a
    candidate too. The least time over every run made wins.

    A solver that samples the run (the paper's time stepping) can step over a
    slip that lasts less than a step, so just above the onset it may report a
    run without slip, and a least-time ratio a little above the
    traction-limited one without slip.

    ``traction`` is a :class:`TractionLimit` already found for the same
    vehicle (else it is found here); ``progress`` is called with the number of
    runs of the search finished so far, after every run of the stepping solver
    and after every batch of the exact one (the total is not known in
    advance: about :data:`COARSE_POINTS` plus :data:`ZOOM_POINTS` per level
    of the zoom).
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    if traction is None:
        traction = traction_limited_ratio(vehicle, settings, solver, tolerance=tolerance)
    centre = traction.ratio if traction.found else traction.start_ratio
    if tolerance is None:
        tolerance = ratio_tolerance(centre)
    known = []  # (ratio, traversal_time, wheel_slip)
    if traction.run is not None and traction.run.traversal_time is not None:
        known.append((traction.ratio, traction.run.traversal_time, False))
    if not known:
        run = simulate(vehicle, centre, settings, solver)
        if run.traversal_time is not None:
            known.append((centre, run.traversal_time, run.wheel_slip))
    search = settings
    if known:
        cutoff = SEARCH_TIME_FACTOR * min(t for _, t, _ in known)
        if cutoff < settings.max_time:
            search = replace(settings, max_time=max(cutoff, 10 * settings.time_step))
    evaluations = len(known)

    def batch(ratios):
        nonlocal evaluations
        done = evaluations
        prog = None if progress is None else (lambda count: progress(done + count))
        evaluations += len(ratios)
        return simulate_batch(vehicle, ratios, search, solver, progress=prog)

    lo_edge, hi_edge = centre / COARSE_SPAN, centre * COARSE_SPAN
    grid = np.geomspace(lo_edge, hi_edge, COARSE_POINTS)
    coarse = batch(grid)
    for _ in range(COARSE_EXTENSIONS):
        times = _times(coarse.traversal_time)
        k = int(np.argmin(times))
        if not np.isfinite(times[k]):
            break
        if k == 0:
            extra = np.geomspace(lo_edge / COARSE_SPAN, lo_edge, COARSE_POINTS)[:-1]
            lo_edge = extra[0]
        elif k == len(grid) - 1:
            extra = np.geomspace(hi_edge, hi_edge * COARSE_SPAN, COARSE_POINTS)[1:]
            hi_edge = extra[-1]
        else:
            break
        more = batch(extra)
        coarse = _merge(coarse, more)
        grid = coarse.gearbox_ratio
    sweep_result = SweepResult.from_batch(coarse, vehicle, search, solver)
    if solver == "exact":
        # The slip region, searched globally (see DENSE_POINTS); the
        # refinement then starts from the best point of both sweeps.
        start_dense = traction.slipping_ratio if traction.found else float(grid[0])
        if start_dense < float(grid[-1]):
            dense = batch(np.geomspace(start_dense, float(grid[-1]), DENSE_POINTS))
            coarse = _merge(coarse, dense)
            grid = coarse.gearbox_ratio

    candidates = list(known)
    candidates += [(float(g), float(t), bool(s)) for g, t, s in
                   zip(coarse.gearbox_ratio, _times(coarse.traversal_time), coarse.wheel_slip)]
    times = _times(coarse.traversal_time)
    k = int(np.argmin(times))
    if not np.isfinite(times[k]) and not known:
        return MinimumTime(None, None, None, (float(grid[0]), float(grid[-1])), evaluations,
                           sweep_result, "no run covered the distance at any ratio searched")
    lo = float(grid[max(k - 1, 0)])
    hi = float(grid[min(k + 1, len(grid) - 1)])

    pieces = [(lo, hi)]
    if traction.found and lo < traction.ratio < hi:
        # The grip side ends at the traction-limited ratio, the slip side
        # begins at the first slipping ratio: each is smooth on its own.
        pieces = [(lo, traction.ratio), (traction.slipping_ratio, hi)]

    def zoom(a, b):
        """Grid search narrowing on the best point until the grid's spacing
        is at most ``tolerance``. Unlike a bracketing minimiser it compares
        sampled times only, so a jump in the time (the slip ending before or
        after a phase change, say) cannot lead it astray by more than one
        grid cell per level."""
        while True:
            grid = np.linspace(a, b, ZOOM_POINTS)
            summary = batch(grid)
            times = _times(summary.traversal_time)
            candidates.extend((float(g), float(t), bool(s))
                              for g, t, s in zip(grid, times, summary.wheel_slip))
            if not np.any(np.isfinite(times)):
                return
            k = int(np.argmin(times))
            if grid[1] - grid[0] <= tolerance:
                return
            a, b = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, len(grid) - 1)])

    for a, b in pieces:
        if b - a > tolerance:
            zoom(a, b)

    finite = [c for c in candidates if math.isfinite(c[1])]
    if not finite:
        return MinimumTime(None, None, None, (lo, hi), evaluations, sweep_result,
                           "no run covered the distance at any ratio searched")
    # Ties (equal times, e.g. a flat optimum) go to the smaller ratio.
    best = min(finite, key=lambda c: (c[1], c[0]))
    return MinimumTime(best[0], best[1], best[2], (lo, hi), evaluations, sweep_result,
                       "least traversal time found" + (" (with wheel slip)" if best[2] else ""))


def _times(values):
    values = np.asarray(values, dtype=float)
    return np.where(np.isfinite(values), values, np.inf)


def _merge(a: BatchSummary, b: BatchSummary) -> BatchSummary:
    cols = {name: np.concatenate([va, b.columns()[name]]) for name, va in a.columns().items()}
    order = np.argsort(cols["gearbox_ratio"], kind="stable")
    return BatchSummary(**{name: value[order] for name, value in cols.items()})


# -- optimize ------------------------------------------------------------------------

@dataclass(frozen=True)
class OptimumResult:
    """The three gearbox ratios of issue 3 and the traversal time [s] at each.

    ``improvement_percent`` is (t_analytic - t_traction_limited) / t_analytic
    * 100, the paper's 8.54 % (None if either time is missing).
    """

    analytic_ratio: float
    traction_limited_ratio: float | None
    min_time_ratio: float | None
    analytic_traversal_time: float | None
    traction_limited_traversal_time: float | None
    min_time_traversal_time: float | None
    improvement_percent: float | None
    traction: TractionLimit = field(repr=False, compare=False)
    minimum: MinimumTime = field(repr=False, compare=False)
    vehicle: Vehicle = field(repr=False, compare=False)
    settings: RunSettings = field(repr=False, compare=False)
    solver: str = "stepping"
    analytic_run: RunResult | None = field(default=None, repr=False, compare=False)

    @property
    def sweep(self) -> SweepResult:
        return self.minimum.sweep

    @property
    def traction_limited_run(self) -> RunResult | None:
        return self.traction.run

    def summary(self) -> dict:
        return json_ready({
            "analytic_ratio": self.analytic_ratio,
            "traction_limited_ratio": self.traction_limited_ratio,
            "min_time_ratio": self.min_time_ratio,
            "analytic_traversal_time": self.analytic_traversal_time,
            "traction_limited_traversal_time": self.traction_limited_traversal_time,
            "min_time_traversal_time": self.min_time_traversal_time,
            "improvement_percent": self.improvement_percent,
            "min_time_wheel_slip": self.minimum.wheel_slip,
            "traction_limit_status": self.traction.status,
            "traction_limit_message": self.traction.message,
            "slipping_ratio": self.traction.slipping_ratio,
            "slip_onset_speed": self.traction.onset_speed,
            "slip_onset_phase": self.traction.onset_phase,
            "ratio_tolerance": self.traction.tolerance,
            "distance": self.settings.distance,
            "solver": self.solver,
            "time_step": self.settings.time_step if self.solver == "stepping" else None,
        })

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent)

    def to_csv(self, path=None, *, overwrite: bool = False) -> str | None:
        """One row an optimum (analytic, traction_limited, min_time): its
        gearbox ratio and traversal time; empty cells where there is none.
        Returns the text when ``path`` is None, else writes the file."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["optimum [-]", "gearbox_ratio [-]", "traversal_time [s]"])
        for name in ("analytic", "traction_limited", "min_time"):
            writer.writerow([name, _csv_cell(getattr(self, f"{name}_ratio")),
                             _csv_cell(getattr(self, f"{name}_traversal_time"))])
        return _write_or_return(buffer.getvalue(), path, overwrite)

    def table(self) -> str:
        """The optimum as text for the terminal."""
        def f(x, spec):
            return "-" if x is None else format(x, spec)
        lines = [
            f"{'':<24}{'gearbox ratio':>15}{'traversal time [s]':>20}",
            f"{'analytic (eq 8)':<24}{f(self.analytic_ratio, '.4f'):>15}"
            f"{f(self.analytic_traversal_time, '.4f'):>20}",
            f"{'traction-limited':<24}{f(self.traction_limited_ratio, '.4f'):>15}"
            f"{f(self.traction_limited_traversal_time, '.4f'):>20}",
            f"{'least time':<24}{f(self.min_time_ratio, '.4f'):>15}"
            f"{f(self.min_time_traversal_time, '.4f'):>20}",
            f"improvement of the traction-limited ratio over eq 8: {self.improvement_text()}",
        ]
        return "\n".join(lines)

    def improvement_text(self) -> str:
        """``improvement_percent`` as text ("1.37 %"), or "none" with the reason."""
        if self.improvement_percent is not None:
            return f"{self.improvement_percent:.2f} %"
        if self.analytic_traversal_time is None:
            why = "the run at eq 8's ratio does not cover the distance"
        elif not self.traction.found:
            why = self.traction.message
        else:
            why = "the run at the traction-limited ratio does not cover the distance"
        return f"none ({why})"

    def plot(self, **kwargs):
        """Draw with :func:`cvtsim.viz.plots.plot_sweep`, the optima marked;
        returns the Figure."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_sweep(self.sweep, optimum=self, **kwargs))


def optimize(vehicle: Vehicle, settings: RunSettings | None = None,
             solver: str | None = None, *, progress=None) -> OptimumResult:
    """The analytical, traction-limited and least-time gearbox ratios, their
    traversal times and the paper's improvement figure (issue 3's
    ``cvtsim optimize``). No range is needed from the user."""
    settings = settings or RunSettings()
    solver = solver or default_solver()
    analytic = _analytic_ratio(vehicle)
    analytic_run = simulate(vehicle, analytic, settings, solver)
    traction = traction_limited_ratio(vehicle, settings, solver)
    model_slipping = traction.slipping_ratio
    runs = 0  # the runs of the searches before the least-time one, for progress

    def counted(count):
        nonlocal runs
        runs = max(runs, count)
        if progress is not None:
            progress(count)

    if solver == "stepping":
        # One solver for both searches (see _solver_traction_limit).
        traction = _solver_traction_limit(vehicle, settings, traction, counted)
    done = runs
    minimum = min_time_ratio(vehicle, settings, solver, traction=traction,
                             progress=None if progress is None else
                             (lambda count: progress(done + count)))
    if solver == "stepping" and traction.found and minimum.wheel_slip is False \
            and minimum.ratio > traction.ratio:
        # A stepping run without slip above the grip/slip pair (the stepping
        # runs' slip need not be monotonic in the ratio): the traction limit
        # is searched again from there, so that no ratio the least-time
        # search ran without slip lies above it.
        done = runs + minimum.evaluations
        traction = _solver_traction_limit(vehicle, settings, traction,
                                          None if progress is None else
                                          (lambda count: progress(done + count)),
                                          grips_at=minimum.ratio,
                                          model_slipping=model_slipping)
        t_run = traction.run.traversal_time if traction.run is not None else None
        if t_run is not None and (minimum.traversal_time is None
                                  or t_run < minimum.traversal_time):
            minimum = replace(minimum, ratio=traction.ratio, traversal_time=t_run,
                              wheel_slip=False, message="least traversal time found")
    t_analytic = analytic_run.traversal_time
    t_traction = traction.run.traversal_time if traction.found else None
    improvement = None
    if t_analytic is not None and t_traction is not None:
        improvement = (t_analytic - t_traction) / t_analytic * 100.0
    return OptimumResult(
        analytic_ratio=analytic,
        traction_limited_ratio=traction.ratio,
        min_time_ratio=minimum.ratio,
        analytic_traversal_time=t_analytic,
        traction_limited_traversal_time=t_traction,
        min_time_traversal_time=minimum.traversal_time,
        improvement_percent=improvement,
        traction=traction, minimum=minimum, vehicle=vehicle, settings=settings,
        solver=solver, analytic_run=analytic_run,
    )


# -- the report's sweep --------------------------------------------------------------

#: Ratios of the report's sweep between START and STOP when no step is given:
#: spaced geometrically (as the least-time search's coarse sweep, 7 % apart
#: over its factor of 9), before the points about the onset and the optimum.
SWEEP_POINTS = 33

#: Relative offsets of the extra ratios either side of the slip onset and of
#: the least-time ratio: from 5e-5 (0.0004 at a ratio of 8, inside the
#: search's 1e-3) to 4 %, roughly geometric, so the curve is resolved where it
#: bends or jumps and the 7 % grid takes over beyond.
DENSE_OFFSETS = (5e-5, 2e-4, 1e-3, 4e-3, 0.015, 0.04)


def parse_sweep_ratios(text: str) -> np.ndarray:
    """The base ratios of the report's sweep from ``"START:STOP"``
    (:data:`SWEEP_POINTS` ratios spaced geometrically, both ends included),
    ``"START:STOP:STEP"`` or ``"R1,R2,..."`` (as :func:`parse_ratios`).
    Raises :class:`ParameterError` (field ``sweep_ratios``)."""
    try:
        if isinstance(text, str) and text.count(":") == 1:
            start, stop = parse_ratios(text.replace(":", ",")).tolist()
            if not stop > start:
                raise ParameterError("ratios", text, f"reversed range: STOP = {stop:g} is not "
                                     f"above START = {start:g}")
            return np.geomspace(start, stop, SWEEP_POINTS)
        ratios = parse_ratios(text)
        if np.unique(ratios).size < 2:
            raise ParameterError("ratios", text, "a sweep needs at least two different ratios; "
                                 "give " + "'START:STOP:STEP' (e.g. '6:10:0.1')")
        return ratios
    except ParameterError as error:
        allowed = str(error.allowed).replace(
            "'START:STOP:STEP' (e.g. '6:10:0.1')",
            "'START:STOP' (33 ratios spaced geometrically), 'START:STOP:STEP' (e.g. '6:10:0.1')")
        raise ParameterError("sweep_ratios", text, allowed) from None


def sweep_ratios(optimum: OptimumResult, ratios=None) -> np.ndarray:
    """The gearbox ratios of the report's sweep of traversal time, sorted:
    ``ratios`` (text as :func:`parse_sweep_ratios`, or numbers; default
    :data:`SWEEP_POINTS` spaced geometrically over the range of the
    least-time search's coarse sweep), and within their range the
    traction-limited ratio and the first slipping one (the onset lies
    between them), the least-time ratio, and each of these times
    ``1 -/+`` every :data:`DENSE_OFFSETS`: so the sweep shows the jump at the
    onset where it is and resolves the curve about the optimum."""
    if ratios is None:
        coarse = np.asarray(optimum.sweep.gearbox_ratio, dtype=float)
        base = np.geomspace(coarse.min(), coarse.max(), SWEEP_POINTS)
    elif isinstance(ratios, str):
        base = parse_sweep_ratios(ratios)
    else:
        base = as_ratios(ratios)
    lo, hi = float(base.min()), float(base.max())
    offsets = np.asarray(DENSE_OFFSETS, dtype=float)
    extra = []
    for centre in (optimum.traction_limited_ratio, optimum.min_time_ratio):
        if centre is not None:
            extra += [centre, *(centre * (1 - offsets)), *(centre * (1 + offsets))]
    if optimum.traction.slipping_ratio is not None:
        extra.append(optimum.traction.slipping_ratio)
    extra = np.asarray(extra, dtype=float)
    extra = extra[(extra >= lo) & (extra <= hi)]
    out = np.unique(np.concatenate([base, extra]))
    # The same ratio reached twice (the least-time ratio is often the
    # traction-limited one) differs in its last bits: keep one.
    keep = np.concatenate([[True], np.diff(out) > 1e-12 * out[1:]])
    return out[keep]


# -- compare ------------------------------------------------------------------------

#: Figures of each run shown side by side by :func:`compare`: name and unit
#: (a sweep's columns but the ratio and the status).
COMPARE_FIGURES = SWEEP_COLUMNS[1:-1]


@dataclass(frozen=True)
class CompareEntry:
    label: str
    vehicle: Vehicle = field(repr=False)
    settings: RunSettings = field(repr=False)
    analytic_ratio: float
    traction: TractionLimit = field(repr=False)
    named_ratio: float
    at_traction_limit: RunResult | None = field(repr=False)
    at_named_ratio: RunResult = field(repr=False)
    minimum: MinimumTime | None = field(default=None, repr=False)  #: the least-time ratio


@dataclass(frozen=True)
class CompareResult:
    """Several vehicles, each at its own traction-limited ratio and at a named
    ratio; ``differences`` maps every input (vehicle and run settings) that is
    not the same for all of them to its value per label."""

    entries: tuple[CompareEntry, ...]
    differences: dict
    gearbox_ratio: float | None  #: the named ratio, None = each vehicle's own
    solver: str

    @property
    def labels(self) -> list[str]:
        return [e.label for e in self.entries]

    def summary(self) -> dict:
        vehicles = []
        for e in self.entries:
            vehicles.append({
                "label": e.label,
                "analytic_ratio": e.analytic_ratio,
                "traction_limited_ratio": e.traction.ratio,
                "traction_limit_status": e.traction.status,
                "at_traction_limited_ratio": _figures(e.at_traction_limit),
                "named_ratio": e.named_ratio,
                "at_named_ratio": _figures(e.at_named_ratio),
                "min_time_ratio": e.minimum.ratio if e.minimum else None,
                "min_time_traversal_time": e.minimum.traversal_time if e.minimum else None,
                "min_time_wheel_slip": e.minimum.wheel_slip if e.minimum else None,
            })
        return json_ready({"gearbox_ratio": self.gearbox_ratio, "solver": self.solver,
                       "differences": self.differences, "vehicles": vehicles})

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.summary(), indent=indent)

    def to_csv(self, path=None, *, overwrite: bool = False) -> str | None:
        """One row a vehicle and ratio (its traction-limited one, then the
        named one) with the figures of :data:`COMPARE_FIGURES` and the inputs
        that differ. Returns the text when ``path`` is None."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        inputs = list(self.differences)
        writer.writerow(["label [-]", "ratio_kind [-]", "gearbox_ratio [-]"]
                        + [f"{name} [{unit}]" for name, unit in COMPARE_FIGURES]
                        + [f"{name} [{field_unit(name)}]" for name in inputs])
        for e in self.entries:
            for kind, ratio, run in (("traction_limited", e.traction.ratio, e.at_traction_limit),
                                     ("named", e.named_ratio, e.at_named_ratio)):
                figures = _figures(run)
                writer.writerow([e.label, kind, _csv_cell(ratio)]
                                + [_csv_cell(_scalar(figures.get(name))) for name, _ in COMPARE_FIGURES]
                                + [_csv_cell(_scalar(self.differences[k][e.label])) for k in inputs])
        return _write_or_return(buffer.getvalue(), path, overwrite)

    def table(self) -> str:
        """The inputs that differ (with their units) and the results, one
        column a vehicle; a long label is shown as a letter, with a key."""
        labels = self.labels
        heads = [label if len(label) <= COMPARE_LABEL_WIDTH else chr(ord("A") + k)
                 if k < 26 else f"#{k + 1}" for k, label in enumerate(labels)]
        key = [f"{h}: {label}" for h, label in zip(heads, labels) if h != label]
        rows = [("input", *heads)]
        if self.differences:
            for name, values in self.differences.items():
                rows.append((f"{name} [{field_unit(name)}]",
                             *(_text(values[label]) for label in labels)))
        else:
            rows.append(("(all inputs the same)", *("" for _ in labels)))

        def ratio_rows(title, ratios, runs):
            rows.append(None)
            rows.append((title, *("" for _ in labels)))
            rows.append(("  gearbox ratio [-]", *(_fixed(r, 4) for r in ratios)))
            for name, unit in COMPARE_FIGURES:
                unit_text = "" if name == "wheel_slip" else f" [{unit}]"
                rows.append((f"  {name.replace('_', ' ')}{unit_text}",
                             *(_fixed(_figures(run).get(name), COMPARE_DECIMALS[name])
                               for run in runs)))

        rows.append(None)
        rows.append(("analytic ratio, eq 8 [-]", *(_fixed(e.analytic_ratio, 4)
                                                   for e in self.entries)))
        ratio_rows("at the traction-limited ratio",
                   [e.traction.ratio if e.traction.found else None for e in self.entries],
                   [e.at_traction_limit for e in self.entries])
        unfound = [e for e in self.entries if not e.traction.found]
        if unfound:
            rows.append(("  (none found)", *(_traction_status_text(e.traction)
                                             if not e.traction.found else ""
                                             for e in self.entries)))
        rows.append(None)
        rows.append(("at the least-time ratio", *("" for _ in labels)))
        rows.append(("  gearbox ratio [-]", *(_fixed(e.minimum.ratio if e.minimum else None, 4)
                                              for e in self.entries)))
        rows.append(("  traversal time [s]",
                     *(_fixed(e.minimum.traversal_time if e.minimum else None, 4)
                       for e in self.entries)))
        rows.append(("  wheel slip", *(_text(e.minimum.wheel_slip) if e.minimum else "-"
                                       for e in self.entries)))
        title = ("at --ratio" if self.gearbox_ratio is not None
                 else "at each vehicle's own gearbox_ratio")
        ratio_rows(title, [e.named_ratio for e in self.entries],
                   [e.at_named_ratio for e in self.entries])
        real = [r for r in rows if r is not None]
        widths = [max(len(str(r[i])) for r in real) for i in range(len(labels) + 1)]
        out = key + [""] if key else []
        for r in rows:
            if r is None:
                out.append("")
                continue
            out.append("  ".join([str(r[0]).ljust(widths[0])]
                                 + [str(c).rjust(w) for c, w in zip(r[1:], widths[1:])]).rstrip())
        return "\n".join(out)

    def plot(self, **kwargs):
        """Draw with :func:`cvtsim.viz.plots.plot_compare`; returns the Figure."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_compare(self, **kwargs))


#: A label longer than this is shown as a letter in :meth:`CompareResult.table`.
COMPARE_LABEL_WIDTH = 14
#: Decimals of each figure in :meth:`CompareResult.table` (a column's digits line up).
COMPARE_DECIMALS = {"traversal_time": 4, "speed_at_distance": 3, "top_speed": 3,
                    "time_to_top_speed": 3, "distance_to_top_speed": 2, "wheel_slip": 0,
                    "slip_time": 3}
#: Why there is no traction-limited ratio, in words.
TRACTION_STATUS_TEXT = {NEVER_SLIPS: "never slips", SLIPS_AT_EVERY_RATIO: "always slips",
                        CANNOT_START_AT_ANY_RATIO: "cannot start"}


def _traction_status_text(traction: TractionLimit) -> str:
    """Why there is no traction-limited ratio, in a word or two: a car that
    cannot start at the highest ratio without slip says so."""
    if traction.run is not None and traction.run.status == "cannot_start":
        return "cannot start"
    return TRACTION_STATUS_TEXT.get(traction.status, traction.status)


def compare(vehicles, gearbox_ratio: float | None = None,
            solver: str | None = None) -> CompareResult:
    """Each ``(label, Vehicle, RunSettings)`` of ``vehicles`` at its own
    traction-limited ratio and at ``gearbox_ratio`` (each vehicle's own
    ``gearbox_ratio`` input when None), and which inputs differ."""
    vehicles = list(vehicles)
    if len(vehicles) < 1:
        raise ParameterError("vehicles", vehicles, "give at least one vehicle to compare")
    if gearbox_ratio is not None:
        if (isinstance(gearbox_ratio, bool) or not isinstance(gearbox_ratio, (int, float))
                or not math.isfinite(gearbox_ratio) or gearbox_ratio <= 0):
            raise ParameterError("gearbox_ratio", gearbox_ratio, "must be a positive number")
        gearbox_ratio = float(gearbox_ratio)
    solver = solver or default_solver()
    seen = set()
    entries = []
    for item in vehicles:
        try:
            label, vehicle, settings = item
        except (TypeError, ValueError):
            raise ParameterError("vehicles", item,
                                 "each entry must be (label, Vehicle, RunSettings)") from None
        if not isinstance(vehicle, Vehicle):
            raise ParameterError("vehicles", label, "the second item must be a Vehicle")
        if settings is not None and not isinstance(settings, RunSettings):
            raise ParameterError("vehicles", label, "the third item must be a RunSettings or "
                                 "None (a ratio for all goes in gearbox_ratio=)")
        settings = settings or RunSettings()
        label = str(label)
        if label in seen:
            raise ParameterError("vehicles", label, "labels must be unique")
        seen.add(label)
        traction = traction_limited_ratio(vehicle, settings, solver)
        named = vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio
        at_named = simulate(vehicle, named, settings, solver)
        minimum = min_time_ratio(vehicle, settings, solver, traction=traction)
        entries.append(CompareEntry(label, vehicle, settings, _analytic_ratio(vehicle),
                                    traction, named, traction.run if traction.found else None,
                                    at_named, minimum))
    return CompareResult(tuple(entries), _differences(entries), gearbox_ratio, solver)


def _inputs(entry: CompareEntry) -> dict:
    out = dict(entry.vehicle.to_dict())
    for f in fields(entry.settings):
        out[f.name] = getattr(entry.settings, f.name)
    return out


def _differences(entries) -> dict:
    inputs = [(e.label, _inputs(e)) for e in entries]
    if len(inputs) < 2:
        return {}
    out = {}
    for name in inputs[0][1]:
        values = [d.get(name) for _, d in inputs]
        if any(v != values[0] for v in values[1:]):
            out[name] = {label: d.get(name) for label, d in inputs}
    return out


def _figures(run: RunResult | None) -> dict:
    if run is None:
        return {}
    return {name: getattr(run, name) for name, _ in COMPARE_FIGURES}


def _fixed(value, decimals: int) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{decimals}f}"


def _text(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"  # an input as given, to six digits (0.00485, 226.8, 1e-05)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return str(value)


# -- helpers ------------------------------------------------------------------------

def _scalar(value):
    if isinstance(value, np.generic):
        return value.item()
    return value


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


def _write_or_return(text: str, path, overwrite: bool = False):
    return write_or_return(text, path, overwrite)
