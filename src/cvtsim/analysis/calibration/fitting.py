"""The fit of chosen vehicle inputs to one or more logs (``cvtsim fit``):
scipy's bounded ``least_squares`` (:func:`cvtsim.analysis.calibration.problem.solve`);
standard errors and correlations come from its Jacobian at the solution,
scaled by the reduced chi-square (so a misjudged noise level does not make
them wrong, only the relative weights of the channels).

What the logs show is used: the idle speed read before each run (its mean
over the logs) is the fit's idle speed unless given (or free), and so the
lower bound of ``engagement_speed``; the default bounds of the engine
speeds are narrowed to the logs' (:func:`~cvtsim.analysis.calibration.bounds.log_bounds`).
A fit that is lost (a reduced chi-square above :data:`LOST_CHI_SQUARE`, or
an input ending on its bound) says so first, in one line, with the likely
reasons (:attr:`FitResult.lost`).

The coast after each run's lift adds its residuals where a road-load input
is free (``use_coast``, :mod:`~cvtsim.analysis.calibration.coast`); the
drag area C_D A is reported where the drag coefficient or the frontal area
is free, and a coast too short to tell rolling resistance from drag is said.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.calibration.bounds import check_free, log_bounds
from cvtsim.analysis.calibration.channels import check_channels
from cvtsim.analysis.calibration.coast import (
    coast_choice,
    coast_figures,
    coast_warning,
    drag_area,
    log_coast,
    road_load_pair,
)
from cvtsim.analysis.calibration.overlay import LogComparison, comparison_at
from cvtsim.analysis.calibration.problem import Problem, as_logs, solve
from cvtsim.constants import BAJA_DISTANCE, LOG_CHANNEL_UNITS
from cvtsim.errors import FitError, ParameterError
from cvtsim.io.vehiclefile import field_unit
from cvtsim.params.vehicle import Vehicle
from cvtsim.physics.cvt import PHASES
from cvtsim.results.export import Column, Exportable, significant_cell, text_cell

#: Two inputs whose estimates correlate more than this cannot be told apart.
CORRELATION_LIMIT = 0.95
#: Singular values below this fraction of the largest: a singular Jacobian.
SINGULAR_RCOND = 1e-8
#: A fit whose reduced chi-square is above this is far from the logs: lost.
LOST_CHI_SQUARE = 100.0


@dataclass(frozen=True)
class FitResult(Exportable):
    """Vehicle inputs fitted to logs (``cvtsim fit``).

    ``values`` and ``standard_errors`` are in the vehicle file's plain units
    (SI, engine speeds in rpm); ``correlation`` is between the free inputs,
    in ``free`` order; ``start_times`` is each log's fitted start [s, the
    log's clock]; ``comparison`` the logs against the fitted vehicle.
    """

    free: tuple
    initial: tuple
    values: tuple
    standard_errors: tuple
    bounds: tuple
    correlation: np.ndarray
    start_times: tuple
    vehicle: Vehicle
    comparison: LogComparison
    samples: int
    channels: dict  #: channel -> {"samples", "noise", "rms_residual"} over all logs
    reduced_chi_square: float
    warnings: tuple
    success: bool
    message: str
    evaluations: int
    sources: tuple
    idle_speed: float | None = None  #: the fit's idle speed [rpm]
    idle_source: str = "file"  #: "log", "given" or "file"
    use_coast: bool | str = False  #: whether the coasts were fitted too ("only": they alone)
    #: ``(C_D A [m^2], its standard error)`` where a drag input is free, else None
    drag_area: tuple | None = None

    @property
    def rms_speed_error(self) -> float | None:
        return self.comparison.rms_speed_error

    @property
    def lost(self) -> str | None:
        """One line saying the fit is lost, with the likely reasons; None
        when it is not."""
        why = []
        if self.reduced_chi_square > LOST_CHI_SQUARE:
            why.append(f"its reduced chi-square is {self.reduced_chi_square:.3g} (above "
                       f"{LOST_CHI_SQUARE:g}: the model is far from the logs)")
        at = [n for n, v, (lo, hi) in zip(self.free, self.values, self.bounds)
              if min(v - lo, hi - v) <= 1e-6 * (hi - lo)]
        if at:
            why.append(f"{', '.join(at)} ended on {'its' if len(at) == 1 else 'their'} bound")
        if not why:
            return None
        beyond = (f", or {'it lies' if len(at) == 1 else 'they lie'} beyond "
                  f"{'its' if len(at) == 1 else 'their'} default bounds (--bound "
                  f"{at[0]}=LOWER:UPPER)") if at else ""
        return ("the fit is lost: " + " and ".join(why) + "; likely a wrong run (check the "
                "pull with cvtsim log LOG, then --run or --window), a wrong channel map "
                "(--channel) or a channel in another unit (--unit)" + beyond)

    def fitted(self) -> dict:
        return {n: {"value": v, "standard_error": e}
                for n, v, e in zip(self.free, self.values, self.standard_errors)}

    def summary(self) -> dict:
        return {
            "fitted": self.fitted(),
            "rms_speed_error": self.rms_speed_error,
            "samples": self.samples,
            "initial": dict(zip(self.free, self.initial)),
            "bounds": {n: list(b) for n, b in zip(self.free, self.bounds)},
            "units": {n: field_unit(n) for n in self.free},
            "correlation": [list(map(float, row)) for row in self.correlation],
            "start_times": dict(zip(self.sources, self.start_times)),
            "channels": self.channels,
            "reduced_chi_square": self.reduced_chi_square,
            "warnings": list(self.warnings),
            "success": self.success,
            "message": self.message,
            "evaluations": self.evaluations,
            "logs": [o.figures() for o in self.comparison.overlays],
            "idle_speed": {"value": self.idle_speed, "source": self.idle_source},
            **self._coast_summary(),
        }

    def _coast_summary(self) -> dict:
        """The keys a fit with a coast or a free drag input adds (none otherwise)."""
        out = {}
        if self.drag_area is not None:
            out["drag_area"] = {"value": self.drag_area[0], "standard_error": self.drag_area[1],
                                "unit": "m^2"}
        if self.use_coast:
            out["use_coast"] = self.use_coast
            out["coasts"] = [dict(coast_figures(o.coast), source=o.source)
                             for o in self.comparison.overlays if o.coast is not None]
        return out

    def json_data(self) -> dict:
        return self.summary()

    def table(self) -> list[Column]:
        """One row a free input: name, unit, initial, value, standard error, bounds."""
        return [Column("input", None, list(self.free), text_cell),
                Column("unit", None, [field_unit(n) for n in self.free], text_cell),
                Column("initial", None, list(self.initial), significant_cell(8)),
                Column("value", None, list(self.values), significant_cell(8)),
                Column("standard_error", None, list(self.standard_errors), significant_cell(4)),
                Column("lower", None, [lo for lo, _ in self.bounds], significant_cell(8)),
                Column("upper", None, [hi for _, hi in self.bounds], significant_cell(8))]

    def text_table(self) -> str:
        """The fitted inputs as readable text."""
        width = max([len(n) for n in self.free] + [5])
        lines = [f"{'input':<{width}}  {'start':>12}  {'fitted':>12}  {'std. error':>11}  unit"]
        for n, x0, v, e in zip(self.free, self.initial, self.values, self.standard_errors):
            lines.append(f"{n:<{width}}  {x0:>12.6g}  {v:>12.6g}  {e:>11.3g}  {field_unit(n)}")
        if self.drag_area is not None:
            start = self.comparison.vehicle.replace(**dict(zip(self.free, self.initial)))
            area0 = start.drag_coefficient * start.frontal_area
            lines.append(f"{'drag area C_D A':<{width}}  {area0:>12.6g}  {self.drag_area[0]:>12.6g}  "
                         f"{self.drag_area[1]:>11.3g}  m^2")
        if len(self.free) > 1:
            lines += ["", "correlation"]
            for n, row in zip(self.free, self.correlation):
                lines.append(f"  {n:<{width}}  " + "  ".join(f"{c:>6.3f}" for c in row))
        return "\n".join(lines)

    def plot(self, kind: str = "overview", **kwargs):
        """Forward to :func:`cvtsim.viz.log_plots.plot_fit`."""
        from cvtsim.viz import log_plots as plots_log  # noqa: PLC0415

        return plots_log.plot_fit(self, kind=kind, **kwargs)


def fit(vehicle: Vehicle, logs, free, *, bounds: dict | None = None, channels=None,
        noise: dict | None = None, name: str = "vehicle", distance: float = BAJA_DISTANCE,
        multistart: bool = True, idle_speed: float | None = None,
        use_coast: bool | str | None = None) -> FitResult:
    """Fit the ``free`` inputs (names of :class:`Vehicle` fields) of
    ``vehicle`` to one or more logs (:class:`cvtsim.io.logs.Log`) of that car.

    ``bounds`` maps an input to ``(lower, upper)`` in plain units (default
    :func:`default_bounds`); ``channels`` limits the residuals to some
    channels (default: all the logs have); ``noise`` gives a channel's noise
    (standard deviation, in its unit) instead of estimating it;
    ``multistart=False`` fits from the vehicle's values only (see
    :func:`~cvtsim.analysis.calibration.problem.solve`); ``idle_speed``
    [rpm] is the fit's idle (default: read from the logs). ``use_coast``
    adds the coast after each run's lift (True: each run must have one; the
    default None: where a run has one and a road-load input is free;
    ``"only"``: the coasts alone, a coast-down test).
    """
    logs = as_logs(logs)
    free = check_free(free)
    if not free:
        raise FitError("free", "", "name at least one vehicle input to fit")
    vehicle, idle_source, idle_warnings = _with_idle(vehicle, logs, free, idle_speed)
    all_bounds = []
    for n in free:
        b = (bounds or {}).get(n)
        if b is None:
            b = log_bounds(vehicle, n, logs, free)
        lo, hi = float(b[0]), float(b[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise FitError(f"bounds.{n}", f"{lo:g}:{hi:g}", "must be finite with lower < upper")
        for end in (lo, hi):
            try:
                vehicle.replace(**{n: end})
            except ParameterError as error:
                raise FitError(f"bounds.{n}", f"{lo:g}:{hi:g}",
                               f"the vehicle refuses {n} = {end:g} ({error})") from None
        all_bounds.append((lo, hi))
    for n in (bounds or {}):
        if n not in free:
            raise FitError("bounds", n, "bounds given for an input that is not free")
    use_coast = coast_choice(use_coast, logs, free)
    problem = Problem(vehicle, logs, free, tuple(all_bounds), check_channels(channels), noise,
                      coast=bool(use_coast), pull=use_coast != "only")
    if use_coast and len(problem.coasts) < sum(log_coast(log) is not None for log in logs):
        raise FitError("use_coast", use_coast, "the coast is compared on the speed or the wheel "
                       "speed: fit to one of them too (--use)")
    solution = solve(problem, multistart)
    x = solution.x
    jac = problem.jacobian(x)
    r = problem.residuals(x)
    m, n_par = jac.shape
    zeros = sum(ch.zero_time is not None for prep in problem.prepared for ch in prep) \
        if problem.pull else 0
    dof = max(m - n_par - zeros, 1)  # each distance's zero is fitted too
    chi2 = float(r @ r) / dof
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    warnings = []
    singular = sv <= SINGULAR_RCOND * sv[0] if sv.size and sv[0] > 0 else np.ones(sv.shape, bool)
    inv = np.where(singular, 0.0, 1.0 / np.where(singular, 1.0, sv) ** 2)
    cov_x = (vt.T * inv) @ vt * chi2
    k = problem.n_inputs
    scales = np.array(problem.scales)
    se = np.sqrt(np.maximum(np.diag(cov_x)[:k], 0.0)) * scales
    if singular.any():
        # one warning for every direction the logs do not determine
        involved, start = set(), False
        for idx in np.flatnonzero(singular):
            weights = np.abs(vt[idx, :k])
            inputs = np.flatnonzero(weights > 0.1 * max(weights.max(), 1e-300))
            involved.update(int(j) for j in inputs)
            start = start or len(inputs) == 0
        names = [free[j] for j in sorted(involved)] + (["the run's start"] if start else [])
        warnings.append("singular Jacobian: the logs do not determine "
                        + (", ".join(names[:-1]) + " and " if len(names) > 1 else "")
                        + names[-1] + " (their standard errors are not meaningful)")
        for j in involved:
            se[j] = math.inf
    sd = np.sqrt(np.maximum(np.diag(cov_x), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr_all = cov_x / np.outer(sd, sd)
    corr_all = np.where(np.isfinite(corr_all), corr_all, 0.0)
    np.fill_diagonal(corr_all, 1.0)
    corr = corr_all[:k, :k]
    for i in range(k):
        for j in range(i + 1, k):
            if abs(corr[i, j]) > CORRELATION_LIMIT and not (use_coast and road_load_pair(free, i, j)):
                warnings.append(f"{free[i]} and {free[j]} cannot be told apart from these logs "
                                f"(correlation {corr[i, j]:+.3f}): fix one, or add a channel "
                                "or a log that separates them")
        for j in range(k, k + problem.n_starts):
            if abs(corr_all[i, j]) > CORRELATION_LIMIT:
                warnings.append(f"{free[i]} cannot be told apart from the start of "
                                f"{problem.logs[j - k].source} (correlation {corr_all[i, j]:+.3f})")
    values = problem.inputs(x)
    for n, (lo, hi) in zip(free, all_bounds):
        if min(values[n] - lo, hi - values[n]) <= 1e-6 * (hi - lo):
            warnings.append(f"{n} = {values[n]:.6g} {field_unit(n)} is at its bound "
                            f"({lo:.6g} to {hi:.6g}); its standard error is not meaningful")
    channel_stats = {}
    offset = 0
    for prep in problem.prepared if problem.pull else ():
        for ch in prep:
            part = r[offset:offset + len(ch.values)]
            offset += len(ch.values)
            stat = channel_stats.setdefault(ch.name, {"samples": 0, "sum": 0.0, "noise": []})
            stat["samples"] += len(part)
            stat["sum"] += float(np.sum((part * ch.sigma) ** 2))
            stat["noise"].append(ch.sigma)
    channels_out = {c: {"samples": s["samples"], "unit": LOG_CHANNEL_UNITS[c],
                        "noise": float(np.mean(s["noise"])),
                        "rms_residual": math.sqrt(s["sum"] / s["samples"])}
                    for c, s in channel_stats.items()}
    comparison = comparison_at(problem, x, name, distance, coast=bool(use_coast))
    values_free = tuple(values[n] for n in free)
    area = drag_area(free, values_free, se, cov_x[:k, :k] * np.outer(scales, scales),
                     comparison.vehicle)
    if use_coast:
        short = coast_warning(free, values_free, se, corr, area,
                              [o.coast for o in comparison.overlays if o.coast is not None])
        warnings += [short] if short else []
    warnings += _slip_warnings(problem.trace(x[:k]).run, free) + idle_warnings
    return FitResult(
        use_coast=use_coast, drag_area=area,
        idle_speed=vehicle.idle_speed, idle_source=idle_source,
        free=free, initial=tuple(float(v) for v in problem.initial),
        values=values_free, standard_errors=tuple(float(e) for e in se),
        bounds=tuple(all_bounds), correlation=corr, start_times=tuple(problem.starts(x)),
        vehicle=comparison.vehicle, comparison=comparison, samples=int(m), channels=channels_out,
        reduced_chi_square=chi2, warnings=tuple(warnings), success=bool(solution.success),
        message=str(solution.message), evaluations=problem.evaluations,
        sources=tuple(log.source for log in logs))


def _with_idle(vehicle: Vehicle, logs, free, given) -> tuple:
    """``(vehicle, where its idle came from, warnings)``: the vehicle with
    the idle ``given``, else the logs' (their mean), unless it is free or
    the logs show none. A free ``engagement_speed`` at or below the logs'
    idle starts half-way to the engine's top."""
    if given is not None:
        try:
            return vehicle.replace(idle_speed=float(given)), "given", []
        except ParameterError as error:
            raise FitError("idle_speed", given, error.allowed) from None
    idles = [log.idle_speed for log in logs if log.idle_speed is not None]
    if "idle_speed" in free or not idles:
        return vehicle, "file", []
    idle = float(np.mean(idles))
    changes = {"idle_speed": idle}
    if vehicle.engagement_speed <= idle + 1.0 and "engagement_speed" in free:
        tops = [log.run_pull.engine_top for log in logs
                if log.run_pull is not None and log.run_pull.engine_top]
        upper = min(tops + [vehicle.shift_speed])
        changes["engagement_speed"] = 0.5 * (idle + upper)
    try:
        return vehicle.replace(**changes), "log", []
    except ParameterError:
        return vehicle, "file", [f"the logs idle at {idle:.0f} rpm, which the vehicle refuses "
                                 f"({', '.join(f'{k} = {v:.0f}' for k, v in changes.items())}): "
                                 f"its own idle_speed, {vehicle.idle_speed:.0f} rpm, is used "
                                 "(free engagement_speed, or give the idle)"]


#: Inputs that act only through the clutching phase's clutch torque (eqs
#: 17-24), which a slide of the tyres in that phase makes moot.
_CLUTCHING_INPUTS = ("engagement_speed", "idle_clutch_torque")


def _slip_warnings(run, free) -> list[str]:
    """The fitted run slides in the clutching phase: the sliding locks the
    clutch, so the engagement speed and the clutch torque hardly matter."""
    clutching = next((p for p in run.phases if p.name == PHASES[0]), None)
    if clutching is None or not run.slips or run.slips[0].start_time >= clutching.end_time:
        return []
    out = []
    for name in _CLUTCHING_INPUTS:
        if name in free:
            out.append(f"the fitted car's tyres slide from {run.slips[0].start_time:.3f} s, in the "
                       f"clutching phase, which locks the clutch: the logs say little about {name} "
                       "whatever its standard error (a fit from other values may end far from it)")
    return out
