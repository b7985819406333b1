"""The report's section on logged runs (``cvtsim report --log``): the logs
against the model (speed, distance and engine speed over time, the shift
curve with the model's CVT phases, each channel's residual, and the error
figures of ``cvtsim compare-log``), and, with inputs to fit, the fit's table
(``cvtsim fit``). Computed here through :mod:`cvtsim.analysis.calibration`, drawn by
:mod:`cvtsim.viz.log_plots`, written by :func:`cvtsim.report.build.write_report`.

With a fit, the report is of the calibrated vehicle: the fitted values take
the place of the file's in everything else the report shows (the optimum,
Table I, the figures, the inputs table); the page says so.

Files (beside the report's own): ``log_comparison.json`` (what
``cvtsim compare-log --json`` prints, against the vehicle reported on),
``fit.json`` when fitted (what ``cvtsim fit --json`` prints) and the figures
:data:`LOG_FIGURES`.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from pathlib import Path

from cvtsim.analysis.calibration.bounds import check_free
from cvtsim.analysis.calibration.fitting import FitResult, fit
from cvtsim.analysis.calibration.overlay import LogComparison, compare_log
from cvtsim.errors import ParameterError
from cvtsim.io.logs import Log, read_log
from cvtsim.io.vehiclefile import field_unit
from cvtsim.params.vehicle import Vehicle
from cvtsim.report.page import figure_html
from cvtsim.report.tables import html_table
from cvtsim.viz import log_plots as plots_log

#: The section's figures, in page order.
LOG_FIGURES = ("log_speed", "log_distance", "log_engine_speed", "log_shift_curve",
               "log_residuals")

CAPTIONS = {
    "log_speed": "Speed against time: the logs against the model",
    "log_distance": "Distance against time: the logs against the model (a log without a "
                    "distance channel: its speed integrated)",
    "log_engine_speed": "Engine speed against time: the logs against the model",
    "log_shift_curve": "Shift curve: engine speed against vehicle speed, the model's CVT "
                       "phases in colour",
    "log_residuals": "The errors: each channel's residual (log less model) against time",
}

_KIND = {"log_speed": "speed", "log_distance": "distance", "log_engine_speed": "engine_speed",
         "log_shift_curve": "shift"}


def planned_files(fit: bool = False) -> list[str]:
    """The section's data files (the figures' are the report's to name)."""
    return ["log_comparison.json"] + (["fit.json"] if fit else [])


@dataclass(frozen=True)
class LogSection:
    """The logs against the vehicle reported on: ``comparison`` (a
    :class:`~cvtsim.analysis.calibration.overlay.LogComparison`), ``fit`` (a
    :class:`~cvtsim.analysis.calibration.fitting.FitResult`, or None) and ``vehicle``, the
    vehicle the rest of the report studies (the fitted one after a fit)."""

    comparison: LogComparison
    fit: FitResult | None
    vehicle: Vehicle

    @property
    def sources(self) -> tuple[str, ...]:
        return tuple(o.source for o in self.comparison.overlays)

    def texts(self) -> dict:
        """The data files: name -> text."""
        out = {"log_comparison.json": self.comparison.to_json() + "\n"}
        if self.fit is not None:
            out["fit.json"] = self.fit.to_json() + "\n"
        return out

    def figures(self) -> dict:
        """Each of :data:`LOG_FIGURES`, drawn: name -> Axes or Figure."""
        drawn = {name: plots_log.plot_comparison(self.comparison, kind)
                 for name, kind in _KIND.items()}
        drawn["log_residuals"] = plots_log.plot_residuals(self.comparison)
        return drawn

    def html(self, embedded: dict) -> str:
        """The section of the page; ``embedded`` maps a figure's name to its
        base64 PNG."""
        esc = html.escape
        parts = ["<h2>Logged runs against the model</h2>"]
        logs = ", ".join(f"<code>{esc(s)}</code>" for s in self.sources)
        if self.fit is not None:
            parts.append(
                f"<p>The vehicle is calibrated to {logs}: {esc(', '.join(self.fit.free))} "
                "fitted by bounded least squares (table below). Everything else on this page "
                "(the optimum, Table I, the figures, the inputs) is of the calibrated "
                "vehicle, and the logs are compared with it.</p>")
        else:
            parts.append(f"<p>{logs} against the vehicle's simulated run, each log's start "
                         "fitted (nothing else).</p>")
        parts.append(html_table(*_error_rows(self.comparison)))
        if self.fit is not None:
            parts += _fit_parts(self.fit)
        for name in LOG_FIGURES:
            parts.append(figure_html(name, CAPTIONS[name], embedded[name]))
        return "\n".join(parts)


def as_logs(logs) -> list[Log]:
    """Logs (:class:`~cvtsim.io.logs.Log`) or paths to read with the default
    channels and units; at least one, none twice."""
    items = [logs] if isinstance(logs, (Log, str, Path)) else list(logs)
    if not items:
        raise ParameterError("logs", "[]", "give at least one log")
    out = [item if isinstance(item, Log) else read_log(item) for item in items]
    sources = [log.source for log in out]
    for k, source in enumerate(sources):
        if source in sources[:k]:
            raise ParameterError("logs", source, "given twice")
    return out


def check_fit_free(free) -> tuple[str, ...] | None:
    """The inputs to fit (a comma list or names), checked; None for none."""
    if free is None:
        return None
    names = [n.strip() for n in free.split(",")] if isinstance(free, str) else list(free)
    names = [n for n in names if n]
    if not names:
        raise ParameterError("fit_free", free, "name at least one vehicle input to fit, "
                             "e.g. shift_speed")
    try:
        return check_free(names)
    except ValueError as error:
        raise ParameterError("fit_free", getattr(error, "value", free),
                             str(getattr(error, "allowed", error))) from None


def log_section(vehicle: Vehicle, logs, fit_free=None, *, name: str = "vehicle",
                distance: float = 45.72) -> LogSection:
    """The logs against ``vehicle`` or, with ``fit_free`` (input names), the
    fit of those inputs to the logs and the logs against the fitted vehicle."""
    logs = as_logs(logs)
    free = check_fit_free(fit_free)
    if free is None:
        comparison = compare_log(vehicle, logs, name=name, distance=distance)
        return LogSection(comparison, None, vehicle)
    result = fit(vehicle, logs, free, name=name, distance=distance)
    return LogSection(result.comparison, result, result.vehicle)


def _num(value, spec) -> str:
    return "-" if value is None else format(value, spec)


def _error_rows(comparison):
    heads = ["log", "run start [s]", "run length [s]", "speed from", "RMS speed error [m/s]",
             "RMS engine speed error [rpm]"]
    distance = comparison.overlays[0].distance
    heads += [f"time to {distance:.5g} m, log [s]", "model [s]",
              "engine speed shifting, log [rpm]", "model [rpm]"]
    source = {"speed": "logged speed", "wheel_speed_rpm": "wheel speed x tyre_radius",
              "none": "none"}
    rows = [[o.source, _num(o.start_time, ".3f"), _num(o.duration, ".2f"),
             source[o.speed_source], _num(o.rms_speed_error, ".4g"),
             _num(o.rms_engine_speed_error, ".4g"), _num(o.measured_time_to_distance, ".3f"),
             _num(o.simulated_time_to_distance, ".3f"),
             _num(o.measured_shifting_engine_speed, ".0f"),
             _num(o.simulated_shifting_engine_speed, ".0f")] for o in comparison.overlays]
    return heads, rows


def _fit_parts(fit) -> list[str]:
    esc = html.escape
    rows = [[n, f"{x0:.6g}", f"{v:.6g}", f"{e:.3g}", field_unit(n)]
            for n, x0, v, e in zip(fit.free, fit.initial, fit.values, fit.standard_errors)]
    parts = ["<h3>Fitted inputs</h3>",
             html_table(["input", "start", "fitted", "std. error", "unit"], rows)]
    if len(fit.free) > 1:
        parts.append(html_table(["correlation", *fit.free],
                            [[n, *(f"{c:.3f}" for c in row)]
                             for n, row in zip(fit.free, fit.correlation)]))
    rms = "-" if fit.rms_speed_error is None else f"{fit.rms_speed_error:.4g} m/s"
    parts.append(f"<p>RMS speed error {esc(rms)} over {fit.comparison.speed_samples} speed "
                 f"samples (reduced chi-square {fit.reduced_chi_square:.3g} over {fit.samples} "
                 f"samples of all channels); {fit.evaluations} simulated runs."
                 + ("" if fit.success else f" The fit did not converge: {esc(fit.message)}.")
                 + "</p>")
    if fit.warnings:
        parts.append("<ul>" + "".join(f"<li>{esc(w)}</li>" for w in fit.warnings) + "</ul>")
    return parts

