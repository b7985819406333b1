"""The simulation API: one run, or the summary figures of a batch of designs
(any input may vary from design to design), with a choice of solver.

``solver="stepping"`` is the paper's method (eqs 9-10, ``settings.time_step``);
``solver="exact"`` integrates the same model exactly (see
:mod:`cvtsim.solvers.exact`) and is the default.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from cvtsim.errors import CvtsimWarning, ParameterError
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.model import CHOICE_INPUTS, INPUTS, Model
from cvtsim.params.checks import check_gearbox_ratio, check_settings, check_vehicle
from cvtsim.params.parts import PART_INPUTS
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.run import BatchSummary, RunResult
from cvtsim.solvers.exact import simulate_exact, summarize_model
from cvtsim.solvers.stepping import simulate_stepping

SOLVERS = ("exact", "stepping")


def default_solver() -> str:
    """The solver used when none is named."""
    return "exact"


def check_constant_hitch(vehicle, designs=None):
    """The solvers take a constant hitch: a pull growing with distance is a
    sled pull (:func:`cvtsim.analysis.events.sled.sled_pull`)."""
    growth = vehicle.hitch_force_growth
    if isinstance(designs, dict) and "hitch_force_growth" in designs:
        growth = np.max(np.abs(np.asarray(designs["hitch_force_growth"], dtype=float)))
    if growth != 0.0:
        raise ParameterError("hitch_force_growth", float(growth),
                             "a pull growing with distance is run by the sled pull "
                             "(cvtsim.analysis.events.sled.sled_pull); a run takes 0 here")


#: The inputs that take a car off eq 28's assumptions (level ground, no hitch).
OFF_LEVEL_INPUTS = ("grade", "hitch_force_longitudinal", "hitch_force_vertical",
                    "hitch_force_growth")


def warn_paper_traction(vehicle, designs=None) -> None:
    """Warn (:class:`~cvtsim.errors.CvtsimWarning`) when the paper's traction
    check is asked for where it does not hold: eq 28 is derived for level
    ground with no hitch, and with ``traction_check = "paper"`` on a grade
    or behind a hitch (the vehicle's, or any design's of ``designs``, a
    mapping of inputs to arrays) its limit is not the tyres' (it rises
    uphill and behind a sled, and downhill the car is slower than on level
    ground). The force check holds there."""
    if vehicle.traction_check != "paper":
        return
    designs = designs if isinstance(designs, dict) else {}
    off = [name for name in OFF_LEVEL_INPUTS
           if np.any(np.asarray(designs.get(name, getattr(vehicle, name)), dtype=float) != 0.0)]
    if off:
        warnings.warn(
            f'traction_check = "paper" with {", ".join(off)} not 0: eq 28 holds on level '
            "ground with no hitch only, so its traction limit is not the tyres' here (it "
            'rises uphill and behind a hitch); traction_check = "force" is the check that '
            "holds here", CvtsimWarning, stacklevel=3)


def _check_solver(solver):
    solver = default_solver() if solver is None else solver
    if solver not in SOLVERS:
        raise ParameterError("solver", solver, f"must be one of {', '.join(SOLVERS)}")
    return solver


def simulate(vehicle: Vehicle, gearbox_ratio: float | None = None,
             settings: RunSettings | None = None, solver: str | None = None) -> RunResult:
    """Simulate one straight-line run of ``vehicle`` at ``gearbox_ratio``
    (its own ratio by default). Bad arguments raise :class:`ParameterError`
    naming the argument, as the vehicle file's checks do."""
    solver = _check_solver(solver)
    vehicle = check_vehicle(vehicle)
    check_constant_hitch(vehicle)
    warn_paper_traction(vehicle)
    settings = RunSettings() if settings is None else check_settings(settings)
    if gearbox_ratio is not None:
        gearbox_ratio = check_gearbox_ratio(gearbox_ratio, vehicle)
    if solver == "stepping":
        return simulate_stepping(vehicle, gearbox_ratio, settings)
    return simulate_exact(vehicle, gearbox_ratio, settings)


def designs_of(vehicle: Vehicle, designs, check: bool = True) -> dict:
    """A batch's designs as ``{input name: 1-d array}``, one entry a design,
    every row checked as a vehicle would be.

    ``designs`` is None (the vehicle's own gearbox ratio, one design), an
    array of gearbox ratios, or a mapping from input names (the vehicle file's
    keys, e.g. ``gearbox_ratio``, ``shift_speed``, ``static_friction``,
    ``mass``) to arrays that broadcast together (a grid: give them shapes
    like ``(n, 1)`` and ``(1, m)``). Values are plain numbers in the file's
    units (SI, rpm). Each distinct combination of the inputs that vary,
    other than the gearbox ratio, is validated as a :class:`Vehicle`; a bad
    one raises :class:`ParameterError` naming the input, the value and the
    design's row. ``check=False`` skips that validation (for a caller that
    has validated every design already).
    """
    if designs is None:
        designs = {"gearbox_ratio": [vehicle.gearbox_ratio]}
    elif not isinstance(designs, dict):
        designs = {"gearbox_ratio": designs}
    names = list(designs)
    for name in names:
        if name in PART_INPUTS and vehicle.cvt_parts is not None:
            continue  # a part's input (helix_angle, flyweight_mass, ...)
        if name not in INPUTS or name == "torque_polynomial" or name in CHOICE_INPUTS:
            allowed = "must be an input of the vehicle (a key of the vehicle file)"
            raise ParameterError(name, "(in designs)", allowed)
    try:
        arrays = [np.asarray(designs[k], dtype=float) for k in names]
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
    except (TypeError, ValueError) as exc:
        raise ParameterError("designs", ", ".join(names),
                             f"must be arrays of numbers that broadcast together ({exc})")
    n = int(np.prod(shape)) if shape else 1
    columns = {k: np.broadcast_to(a, shape).reshape(n) for k, a in zip(names, arrays)}
    for k, col in columns.items():
        bad = np.nonzero(~np.isfinite(col))[0]
        if bad.size:
            raise ParameterError(k, float(col[bad[0]]),
                                 f"must be a finite number (design row {bad[0]})")
    ratio = columns.get("gearbox_ratio")
    if ratio is not None and (ratio <= 0).any():
        i = int(np.nonzero(ratio <= 0)[0][0])
        raise ParameterError("gearbox_ratio", float(ratio[i]),
                             f"must be greater than zero (design row {i})")
    others = [k for k in names if k != "gearbox_ratio"]
    if others and check:
        table = np.stack([columns[k] for k in others], axis=1)
        unique, first = np.unique(table, axis=0, return_index=True)
        for row, i in zip(unique, first):
            try:
                vehicle.replace(**dict(zip(others, (float(x) for x in row))))
            except ParameterError as exc:
                raise ParameterError(exc.field, exc.value,
                                     f"{exc.allowed} (design row {int(i)})") from None
    return columns


def simulate_batch(vehicle: Vehicle, designs=None, settings: RunSettings | None = None,
                   solver: str | None = None, progress=None, executor=None,
                   workers: int | None = None, checked: bool = False) -> BatchSummary:
    """Summary figures for every design of a batch (see :func:`designs_of`:
    an array of gearbox ratios, or a mapping of any inputs to arrays).

    Row by row the figures are those of :func:`simulate` with that design's
    inputs set. A large batch is shared out through ``executor`` (None: this
    process, or ``workers`` local worker processes; a dask scheduler's address or
    client; see :func:`cvtsim.solvers.executor.get_executor`). ``progress``, if
    given, is called with the number of designs finished so far, as pieces of
    the batch finish. The stepping solver runs one design at a time and keeps
    only its summary. ``checked=True`` says that the caller has validated
    every design as a vehicle already (:func:`designs_of` with ``check``).
    """
    solver = _check_solver(solver)
    vehicle = check_vehicle(vehicle)
    check_constant_hitch(vehicle, designs)
    settings = RunSettings() if settings is None else check_settings(settings)
    columns = designs_of(vehicle, designs, check=not checked)
    warn_paper_traction(vehicle, columns)
    n = len(next(iter(columns.values())))
    if solver == "stepping":
        return _stepping_batch(vehicle, columns, n, settings, progress)
    model = Model.of(vehicle, designs=columns)
    if progress is None or n < 2 * DEFAULT_ACCURACY.process_min:
        summary = summarize_model(model, settings, workers=workers, executor=executor)
        if progress is not None:
            progress(n)
        return summary
    piece = max(2 * DEFAULT_ACCURACY.process_min, -(-n // 20))
    parts = []
    for start in range(0, n, piece):
        parts.append(summarize_model(model.take(slice(start, start + piece)), settings,
                                     workers=workers, executor=executor))
        progress(min(n, start + piece))
    return BatchSummary.concatenate(parts)


def _stepping_batch(vehicle, columns, n, settings, progress):
    """One stepping run a design, its summary kept and its series dropped."""
    runs = []
    for i in range(n):
        changes = {k: float(v[i]) for k, v in columns.items() if k != "gearbox_ratio"}
        car = vehicle.replace(**changes) if changes else vehicle
        ratio = float(columns["gearbox_ratio"][i]) if "gearbox_ratio" in columns else None
        run = simulate_stepping(car, ratio, settings, record=False)
        runs.append(dataclasses.replace(run, slips=()))
        if progress is not None:
            progress(i + 1)
    ratios = columns.get("gearbox_ratio", np.full(n, vehicle.gearbox_ratio))
    inputs = {"gearbox_ratio": np.asarray(ratios, dtype=float)}
    inputs.update((k, np.asarray(v, dtype=float)) for k, v in columns.items())
    return BatchSummary.from_runs(ratios, runs, inputs)
