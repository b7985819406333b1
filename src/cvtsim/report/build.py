"""The design-review report: the paper's Table I, figures 6-9, the sweep with
the three optima, and one self-contained HTML page, written to a directory.

Files (in ``out_dir``):

* ``table1.md``, ``table1.csv`` - the paper's Table I for the analytical and
  traction-limited ratios and any the user names;
* ``fig6_acceleration``, ``fig7_velocity``, ``fig8_displacement``,
  ``fig9_speed_diagram``, ``sweep_traversal_time``, ``traction_margin``
  (eq 15 against eq 28 over speed: why the ratio is limited) - each as
  ``.png`` and ``.svg``;
* ``sweep.csv`` - the sweep behind the traversal-time figure
  (:func:`cvtsim.analysis.ratios.sweep_ratios`: the least-time search's range, or the
  user's, spaced geometrically, and ratios close either side of the slip
  onset and the least-time ratio);
* ``optimum.json`` - what ``cvtsim optimize --json`` prints;
* ``report.html`` - all of the above on one page, figures embedded as base64
  PNG, so it can be mailed on its own;
* with logged runs (``logs``), the section of :mod:`cvtsim.report.logs`: the
  logs against the model (``log_*`` figures, ``log_comparison.json``) and,
  with ``fit_free``, the fit's table (``fit.json``); the report is then of
  the calibrated vehicle.

Existing files are never replaced unless ``overwrite=True``.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from cvtsim import __version__
from cvtsim.viz import plots
from cvtsim.results.run import RunResult, json_ready
from cvtsim.simulate import default_solver, simulate
from cvtsim.analysis.optimum import OptimumResult, optimize
from cvtsim.analysis.ratios import as_ratios, parse_sweep_ratios, sweep_ratios
from cvtsim.analysis.sweep import sweep
from cvtsim.analysis.traction_curves import traction_curves
from cvtsim.params.vehicle import ParameterError, RunSettings, Vehicle

#: Names of the figures, in the order the page shows them.
FIGURES = tuple(plots.PAPER_FIGURES) + ("sweep_traversal_time", "traction_margin")
FIGURE_FORMATS = ("png", "svg")
#: Raster resolution: sharp on a laptop screen and in a mail at a few hundred kB.
PNG_DPI = 120

FEET = 0.3048  #: [m], international foot

#: Table I's columns: CSV name, unit and the paper's heading.
TABLE_COLUMNS = (
    ("ratio_name", "-", "ratio"),
    ("gearbox_ratio", "-", "gearbox ratio [-]"),
    ("top_speed", "m/s", "top speed [m/s]"),
    ("distance_to_top_speed", "m", "distance to top speed [m]"),
    ("time_to_top_speed", "s", "time to top speed [s]"),
    ("traversal_time", "s", None),  # heading names the run's distance
    ("wheel_slip", "-", "wheel slip"),
)


@dataclass(frozen=True)
class ReportResult:
    """What :func:`write_report` wrote: ``paths`` maps each file's name (e.g.
    ``"fig6_acceleration.png"``, ``"report.html"``) to its path."""

    out_dir: Path
    paths: dict
    optimum: OptimumResult = field(repr=False)
    runs: tuple = field(repr=False)
    labels: tuple = ()
    table: tuple = field(default=(), repr=False)  #: Table I rows, as dicts
    sweep: object = field(default=None, repr=False)  #: the traversal-time sweep (SweepResult)
    logs: object = field(default=None, repr=False)  #: the report_log.LogSection, with logs

    @property
    def html(self) -> Path:
        return self.paths["report.html"]

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps({"out_dir": str(self.out_dir),
                           "files": {k: str(v) for k, v in self.paths.items()},
                           "optimum": self.optimum.summary(),
                           "table": json_ready(list(self.table))}, indent=indent)

    def plot(self, **kwargs):
        """The paper's figures 6-9 of the report's runs
        (:func:`cvtsim.viz.plots.plot_figures`): a dict of Figures by name."""
        axes = plots.plot_figures(list(self.runs), labels=list(self.labels), **kwargs)
        return {name: plots.figure_of(ax) for name, ax in axes.items()}


def planned_files(logs: bool = False, fit: bool = False) -> list[str]:
    """The names of every file a report writes, in writing order (``logs``:
    with logged runs; ``fit``: with inputs fitted to them)."""
    names = ["table1.md", "table1.csv", "sweep.csv", "optimum.json"]
    names += [f"{fig}.{ext}" for fig in _figure_names(logs) for ext in FIGURE_FORMATS]
    if logs:
        from cvtsim.report.logs import planned_files as log_files  # noqa: PLC0415

        names += log_files(fit)
    return names + ["report.html"]


def _figure_names(logs: bool) -> tuple[str, ...]:
    if not logs:
        return FIGURES
    from cvtsim.report.logs import LOG_FIGURES  # noqa: PLC0415

    return FIGURES + LOG_FIGURES


def check_out_dir(out_dir) -> Path:
    """``out_dir`` as a :class:`~pathlib.Path`, refused (:class:`ParameterError`)
    when empty, the root folder or an existing file."""
    text = str(out_dir)
    if not text.strip():
        raise ParameterError("out_dir", text, "must name a folder (an empty name would "
                             "write into the current folder; say '.' for that)")
    out = Path(text)
    resolved = out.resolve()
    if resolved == Path(resolved.anchor):
        raise ParameterError("out_dir", text, "must not be the root folder; name a folder "
                             "for the report")
    if out.exists() and not out.is_dir():
        raise ParameterError("out_dir", text, "exists and is not a directory")
    return out


def write_report(vehicle: Vehicle, settings: RunSettings | None = None, ratios=None,
                 out_dir="cvtsim-report", solver: str | None = None,
                 overwrite: bool = False, *, title: str | None = None,
                 source: str | None = None, progress=None,
                 sweep_ratios=None, logs=None, fit_free=None,
                 name: str | None = None, study=None) -> ReportResult:
    """Write the report for ``vehicle`` into ``out_dir`` (created if missing).

    ``ratios`` are gearbox ratios to show beside the analytical and
    traction-limited ones (text as for :func:`cvtsim.analysis.ratios.parse_ratios`, or
    numbers). Raises :class:`FileExistsError` naming the first file that
    already exists unless ``overwrite`` is true, before anything is computed.
    ``out_dir`` may not be empty or the root folder.

    The files are written into a temporary folder (beside a new ``out_dir``,
    inside an existing one) and renamed into place at the end: a new
    ``out_dir`` appears whole or not at all, and in an existing one each file
    is replaced whole (its other files are left alone). ``source`` names the vehicle file on the page;
    ``progress``, if given, is called with ``(done, total)`` steps as the
    report is made. ``sweep_ratios`` sets the traversal-time sweep's ratios
    (text as :func:`cvtsim.analysis.ratios.parse_sweep_ratios`: ``"START:STOP"``,
    ``"START:STOP:STEP"`` or a list; or numbers); ratios close to the slip
    onset and the least-time ratio are added within their range
    (:func:`cvtsim.analysis.ratios.sweep_ratios`).

    ``logs`` (:class:`cvtsim.io.logs.Log` objects or paths) adds the logged runs
    against the model (:mod:`cvtsim.report.logs`); ``fit_free`` (vehicle
    input names, or a comma list) fits those inputs to the logs first, and
    the report is then of the calibrated vehicle. Logs are read and checked
    before anything is computed or written; ``name`` labels the vehicle in
    their figures. ``study`` (a :class:`cvtsim.analysis.tuning.result.TuneResult`) adds
    the tuning study's section, figures and tables (:func:`add_study`), in
    the same staged folder.
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    extra = [] if ratios is None else [float(r) for r in as_ratios(ratios)]
    if isinstance(sweep_ratios, str):
        sweep_ratios = parse_sweep_ratios(sweep_ratios)
    elif sweep_ratios is not None:
        sweep_ratios = as_ratios(sweep_ratios)
    label = name or "vehicle"  # (``name`` is reused below)
    if fit_free is not None and logs is None:
        raise ParameterError("fit_free", fit_free, "fits inputs to logged runs: give the logs too")
    log_inputs = None
    if logs is not None:
        from cvtsim.report import logs as report_log  # noqa: PLC0415

        log_inputs = (report_log.as_logs(logs), report_log.check_fit_free(fit_free))
    out = check_out_dir(out_dir)
    names = (planned_files(logs=log_inputs is not None, fit=fit_free is not None)
             + (study_files() if study is not None else []))
    paths = {name: out / name for name in names}
    if not overwrite:
        for name in names:
            if paths[name].exists():
                raise FileExistsError(
                    f"{paths[name]} already exists; pass overwrite=True (cvtsim report "
                    "--force) to replace the report's files, or choose another out_dir")
    figure_names = _figure_names(log_inputs is not None)
    total = (2 + SWEEP_STEPS + len(extra) + len(figure_names) * len(FIGURE_FORMATS) + 1
             + (log_inputs is not None))
    done = [0]

    def step():
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    if progress is not None:
        progress(0, total)
    section = None
    if log_inputs is not None:
        section = report_log.log_section(vehicle, log_inputs[0], log_inputs[1],
                                         name=label, distance=settings.distance)
        vehicle = section.vehicle  # the calibrated one after a fit
        step()
    optimum = optimize(vehicle, settings, solver)
    step()
    labels = ["analytical (eq 8)"]
    runs = [optimum.analytic_run]
    if optimum.traction.found:
        labels.append("traction-limited")
        runs.append(optimum.traction.run)
    for ratio in extra:
        labels.append("requested")  # a ratio the user asked for (--ratios)
        runs.append(simulate(vehicle, ratio, settings, solver))
        step()

    ratio_sweep = _report_sweep(vehicle, settings, solver, optimum, sweep_ratios, step)
    rows = [_table_row(label, run) for label, run in zip(labels, runs)]
    heading = _distance_heading(settings.distance)
    axes = plots.plot_figures(runs, labels=labels)
    axes["sweep_traversal_time"] = plots.plot_sweep(ratio_sweep, optimum=optimum)
    axes["traction_margin"] = plots.plot_traction(traction_curves(
        vehicle, [run.gearbox_ratio for run in runs], labels=labels))
    if section is not None:
        axes.update(section.figures())
    step()

    # Stage inside an existing folder (the same file system, and writable if
    # the report can be written at all), else beside the folder to be made.
    home = out if out.is_dir() else out.absolute().parent
    home.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.absolute().name or 'report'}.",
                                    suffix=".tmp", dir=home))
    try:
        staged = {name: staging / name for name in names}
        _write_text(staged["table1.md"], _table_markdown(rows, heading))
        _write_text(staged["table1.csv"], _table_csv(rows))
        _write_text(staged["sweep.csv"], ratio_sweep.to_csv())
        _write_text(staged["optimum.json"], optimum.to_json() + "\n")
        for name, text in ({} if section is None else section.texts()).items():
            _write_text(staged[name], text)
        embedded = {}
        for name in figure_names:
            fig = plots.figure_of(axes[name])
            for ext in FIGURE_FORMATS:
                buffer = io.BytesIO()
                fig.savefig(buffer, format=ext, dpi=PNG_DPI)
                staged[f"{name}.{ext}"].write_bytes(buffer.getvalue())
                if ext == "png":
                    embedded[name] = base64.b64encode(buffer.getvalue()).decode("ascii")
                step()
        page = _html_page(title or "cvtsim report: gearbox ratio", vehicle, settings, solver,
                          optimum, rows, heading, embedded, source,
                          log_section="" if section is None else section.html(embedded))
        if study is not None:
            page = _with_study(page, study, staging)
            # (a study of one input has no map, of one event no front)
            names = [name for name in names if staged[name].exists() or name == "report.html"]
            paths = {name: out / name for name in names}
        _write_text(staged["report.html"], page)
        _move_into_place(staging, out, names, overwrite)
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # gone already when renamed whole
    step()
    return ReportResult(out, paths, optimum, tuple(runs), tuple(labels), tuple(rows),
                        sweep=ratio_sweep, logs=section)


#: Progress steps the report's sweep counts for (its runs are the report's
#: longest work with the stepping solver).
SWEEP_STEPS = 10


def _report_sweep(vehicle, settings, solver, optimum, ratios, step):
    """The traversal-time sweep of the report (:func:`cvtsim.analysis.ratios.sweep_ratios`),
    run with the report's settings; ``step()`` called :data:`SWEEP_STEPS`
    times as its runs finish."""
    grid = sweep_ratios(optimum, ratios)
    shown = [0]

    def advance(count):
        while shown[0] < min(SWEEP_STEPS, SWEEP_STEPS * count // len(grid)):
            shown[0] += 1
            step()

    result = sweep(vehicle, grid, settings, solver, progress=advance)
    advance(len(grid))
    return result


def _move_into_place(staging: Path, out: Path, names, overwrite: bool) -> None:
    """The staged report into ``out``: the whole folder renamed when ``out``
    does not exist yet, else file by file (each replaced whole)."""
    mask = os.umask(0)
    os.umask(mask)
    staging.chmod(0o777 & ~mask)  # mkdtemp's folder is private; a report folder is not
    for name in names:
        (staging / name).chmod(0o666 & ~mask)
    if not out.exists():
        try:
            os.rename(staging, out)
            return
        except OSError:
            if not out.is_dir():  # not made meanwhile by someone else: a real failure
                raise
    out.mkdir(parents=True, exist_ok=True)
    for name in names:
        target = out / name
        if not overwrite and target.exists():
            raise FileExistsError(f"{target} appeared while the report was made; "
                                  "pass overwrite=True to replace it")
        os.replace(staging / name, target)


# -- Table I -----------------------------------------------------------------------

def _table_row(label: str, run: RunResult) -> dict:
    return {"ratio_name": label, "gearbox_ratio": run.gearbox_ratio, "top_speed": run.top_speed,
            "distance_to_top_speed": run.distance_to_top_speed,
            "time_to_top_speed": run.time_to_top_speed,
            "traversal_time": run.traversal_time, "wheel_slip": run.wheel_slip}


def _distance_heading(distance: float) -> str:
    feet = distance / FEET
    # Say "150 ft" when the distance is a whole number of feet (to 1 mm).
    if abs(feet - round(feet)) * FEET < 1e-3:
        return f"{round(feet)} ft ({distance:.2f} m) traversal time [s]"
    return f"{distance:.2f} m traversal time [s]"


def _cell(value, digits=3) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if math.isfinite(value) else "-"
    return str(value)


def _table_markdown(rows, heading) -> str:
    headings = [h if h is not None else heading for _, _, h in TABLE_COLUMNS]
    lines = ["| " + " | ".join(headings) + " |",
             "| " + " | ".join("---" for _ in headings) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(
            _cell(row[name], 4 if name == "gearbox_ratio" else 3)
            for name, _, _ in TABLE_COLUMNS) + " |")
    return ("Table I: vehicle performance against gearbox ratio "
            "(after Verulkar et al. 2018, Table I)\n\n" + "\n".join(lines) + "\n")


def _table_csv(rows) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([f"{name} [{unit}]" for name, unit, _ in TABLE_COLUMNS])
    for row in rows:
        cells = []
        for name, _, _ in TABLE_COLUMNS:
            value = row[name]
            if value is None:
                cells.append("")
            elif isinstance(value, bool):
                cells.append("true" if value else "false")
            elif isinstance(value, float):
                cells.append(f"{value:.10g}")
            else:
                cells.append(str(value))
        writer.writerow(cells)
    return buffer.getvalue()


# -- the page ----------------------------------------------------------------------

CAPTIONS = {
    "fig6_acceleration": "Acceleration against time (paper fig. 6); each ratio's traction "
                         "limit (eq 28) dashed in its colour",
    "fig7_velocity": "Velocity against time (paper fig. 7); a diamond where each ratio covers "
                     "the run's distance",
    "fig8_displacement": "Displacement against time (paper fig. 8); a diamond where each ratio "
                         "covers the run's distance",
    "fig9_speed_diagram": "Speed diagram: engine speed against vehicle speed (paper fig. 9)",
    "sweep_traversal_time": "Traversal time against gearbox ratio; the ratios whose runs "
                            "slip shaded (from the traction-limited ratio, where the tyres "
                            "begin to slip), the three optima marked",
    "traction_margin": "Why the ratio is limited: power-limited acceleration (eq 15) against "
                       "the traction limit (eq 28) over speed; a curve above the limit spins "
                       "the tyres",
}


def _html_table(headings, rows) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in headings) + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _input_rows(vehicle, settings, solver) -> list[list[str]]:
    """The inputs table: name, value, unit; the run settings the solver uses."""
    from cvtsim.io.vehiclefile import field_unit  # noqa: PLC0415

    def shown(value):
        if isinstance(value, (list, tuple)):
            return ", ".join(f"{v:.6g}" for v in value)
        return f"{value:.6g}" if isinstance(value, float) else str(value)

    rows = [[name, shown(value), field_unit(name)] for name, value in vehicle.to_dict().items()]
    run_inputs = ("distance", "time_step", "max_time") if solver == "stepping" else (
        "distance", "max_time")  # the exact solver takes no time step
    rows += [[f"run: {name}", shown(getattr(settings, name)), field_unit(name)]
             for name in run_inputs]
    rows.append(["solver", solver, ""])
    return rows


def _html_page(title, vehicle, settings, solver, optimum, rows, heading, embedded,
               source=None, log_section: str = "") -> str:
    esc = html.escape
    o = optimum
    optimum_rows = [
        ["analytical (eq 8)", _cell(o.analytic_ratio, 4), _cell(o.analytic_traversal_time)],
        ["traction-limited (most aggressive without wheel slip)",
         _cell(o.traction_limited_ratio, 4), _cell(o.traction_limited_traversal_time)],
        ["least traversal time" + (" (with wheel slip)" if o.minimum.wheel_slip else ""),
         _cell(o.min_time_ratio, 4), _cell(o.min_time_traversal_time)],
    ]
    table_headings = [h if h is not None else heading for _, _, h in TABLE_COLUMNS]
    table_rows = [[_cell(r[name], 4 if name == "gearbox_ratio" else 3)
                   for name, _, _ in TABLE_COLUMNS] for r in rows]
    inputs = _input_rows(vehicle, settings, solver)
    made = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    vehicle_file = (f"Vehicle file: <code>{esc(str(source))}</code>." if source
                    else "Vehicle: given through the Python API (no file).")
    figures = "\n".join(
        f'<figure id="{name}"><img alt="{esc(CAPTIONS[name])}" '
        f'src="data:image/png;base64,{embedded[name]}">'
        f"<figcaption>{esc(CAPTIONS[name])}</figcaption></figure>"
        for name in FIGURES)
    improvement = o.improvement_text()
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{esc(title)}</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
th, td {{ border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }}
th {{ background: #eee; }}
td:first-child, th:first-child {{ text-align: left; }}
figure {{ margin: 1.5em 0; }}
img {{ max-width: 100%; }}
figcaption {{ font-style: italic; }}
</style>
</head>
<body>
<h1>{esc(title)}</h1>
<p>Gearbox ratio behind a centrifugal CVT for the quickest straight-line run without
wheel slip, after Verulkar, Sakat, Patil and Dhaneshwar, IJRASET 6(XI), 2018.
Made by cvtsim {esc(__version__)} with the {esc(solver)} solver on {esc(made)}.
{vehicle_file}</p>
{log_section}
<h2>Optimum</h2>
{_html_table(["", "gearbox ratio [-]", heading], optimum_rows)}
<p>Improvement of the traction-limited ratio over the analytical one:
<strong>{esc(improvement)}</strong> (the paper reports 8.54 % for its car).
{esc(o.traction.message[:1].upper() + o.traction.message[1:])}.</p>

<h2>Table I</h2>
{_html_table(table_headings, table_rows)}

<h2>Figures</h2>
{figures}

<h2>Vehicle inputs</h2>
{_html_table(["input", "value", "unit"], inputs)}
</body>
</html>
"""


def _write_text(path: Path, text: str) -> None:
    with open(path, "x", encoding="utf-8", newline="") as handle:
        handle.write(text)


# -- a tuning study's section (cvtsim report --study) ---------------------------------------

#: The study's figures, in the order the page shows them, and their captions.
STUDY_FIGURES = {
    "tune_map": "Each event's metric over two design inputs, the designs whose run spins "
                "the tyres hatched (inside the white line: feasible), the best design "
                "starred and the current one crossed",
    "tune_pareto": "The designs between the first two events, the Pareto front between all "
                   "the events joined",
    "tune_runs": "Speed against distance in each event: the best design (solid) against "
                 "the current one (dashed)",
}


def study_files() -> list[str]:
    """The names of the files :func:`add_study` writes."""
    return ["tune.csv", "tune.json"] + [f"{fig}.{ext}" for fig in STUDY_FIGURES
                                         for ext in FIGURE_FORMATS]


def add_study(report: ReportResult, result, overwrite: bool = False) -> ReportResult:
    """Add a tuning study (a :class:`cvtsim.analysis.tuning.result.TuneResult`) to a written
    report: its designs (``tune.csv``, ``tune.json``), its figures (PNG and
    SVG) and a section of ``report.html`` with the best design beside the
    current one and the figures. The files are staged in a temporary folder
    inside the report's and each renamed into place; an existing one is
    replaced only with ``overwrite``. (``write_report(..., study=)`` makes
    the whole report with its study at once.)"""
    out = report.out_dir
    if not overwrite:
        for name in study_files():
            if (out / name).exists():
                raise FileExistsError(f"{out / name} already exists; pass overwrite=True "
                                      "to replace it")
    staging = Path(tempfile.mkdtemp(prefix=".study.", suffix=".tmp", dir=out))
    try:
        page = _with_study(report.html.read_text(encoding="utf-8"), result, staging)
        _write_text(staging / "report.html", page)
        for name in study_files() + ["report.html"]:
            if (staging / name).exists():
                os.replace(staging / name, out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    paths = dict(report.paths)
    paths.update({name: out / name for name in study_files() if (out / name).exists()})
    return ReportResult(out, paths, report.optimum, report.runs, report.labels, report.table)


def _with_study(page: str, result, folder: Path) -> str:
    """Write a tuning study's files into ``folder`` and return ``page`` with
    its section, before the vehicle's inputs."""
    figures = {}
    for name, kind in (("tune_map", "map"), ("tune_pareto", "pareto"), ("tune_runs", "runs")):
        try:
            figures[name] = result.plot(kind)
        except ParameterError:  # no map of one input, no front of one event
            pass
    _write_text(folder / "tune.csv", result.to_csv())
    _write_text(folder / "tune.json", result.to_json() + "\n")
    embedded = {}
    for name, fig in figures.items():
        for ext in FIGURE_FORMATS:
            buffer = io.BytesIO()
            fig.savefig(buffer, format=ext, dpi=PNG_DPI)
            (folder / f"{name}.{ext}").write_bytes(buffer.getvalue())
            if ext == "png":
                embedded[name] = base64.b64encode(buffer.getvalue()).decode("ascii")
    section = _study_section(result, embedded)
    anchor = "<h2>Vehicle inputs</h2>"
    return (page.replace(anchor, section + anchor, 1) if anchor in page
            else page.replace("</body>", section + "</body>", 1))


def _study_section(result, embedded) -> str:
    from cvtsim.params.vehicle import field_info  # noqa: PLC0415

    esc = html.escape
    s = result.study
    rows = []
    for name in result.inputs:
        unit = field_info(name).unit
        best = "-" if result.best is None else f"{result.inputs[name][result.best]:.6g}"
        rows.append([f"{name} [{unit}]", best, f"{result.inputs[name][result.current]:.6g}"])
    for e in s.events:
        for label, values, digits in ((f"{e.kind}: {e.metric} [{e.unit}]",
                                       result.metrics[e.kind], 4),
                                      (f"{e.kind}: points (of {e.weight:g})",
                                       result.points[e.kind], 2)):
            rows.append([label] + [_cell(None if k is None else values[k], digits)
                                   for k in (result.best, result.current)])
        rows.append([f"{e.kind}: wheel slip"] + [
            "-" if k is None else ("yes" if result.wheel_slip[e.kind][k] else "no")
            for k in (result.best, result.current)])
    rows.append(["score"] + [_cell(None if k is None else result.score[k], 2)
                             for k in (result.best, result.current)])
    figures = "\n".join(
        f'<figure id="{name}"><img alt="{esc(STUDY_FIGURES[name])}" '
        f'src="data:image/png;base64,{data}">'
        f"<figcaption>{esc(STUDY_FIGURES[name])}</figcaption></figure>"
        for name, data in embedded.items())
    counts = (f"{len(result)} designs ({int((result.origin == 'grid').sum())} on the grid, "
              f"{int((result.origin == 'refined').sum())} refined, "
              f"{int(result.feasible.sum())} feasible), points: {s.normalisation}; "
              f"{len(result.pareto)} designs on the Pareto front (tune.csv, tune.json).")
    return f"""<h2>Tuning study: {esc(s.name)}</h2>
<p>Study file: <code>{esc(s.source)}</code>; vehicle: {esc(s.vehicle_name)}. {esc(counts)}</p>
{_html_table(["", "best design", "current design"], rows)}
{figures}

"""
