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
* where the vehicle has the CVT's parts, the section of
  :mod:`cvtsim.report.cvt`: the shift curve (``shift_curve`` figure,
  ``shift_curve.csv``);
* with logged runs (``logs``), the section of :mod:`cvtsim.report.logs`: the
  logs against the model (``log_*`` figures, ``log_comparison.json``) and,
  with ``fit_free``, the fit's table (``fit.json``); the report is then of
  the calibrated vehicle.

Existing files are never replaced unless ``overwrite=True``. The tables are
made by :mod:`cvtsim.report.tables`, the page by :mod:`cvtsim.report.page`,
and the folder is written whole by :mod:`cvtsim.report.folder`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from cvtsim.analysis.optimum import OptimumResult, optimize
from cvtsim.analysis.ratios import as_ratios, parse_sweep_ratios, sweep_ratios
from cvtsim.analysis.sweep import sweep
from cvtsim.analysis.traction_curves import traction_curves
from cvtsim.errors import ParameterError
from cvtsim.io.files import write_new_file
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.report import cvt as report_cvt
from cvtsim.report.folder import save_figure, write_folder
from cvtsim.report.page import FIGURES, STUDY_FIGURES, html_page, study_section
from cvtsim.report.tables import distance_heading, table_csv, table_markdown, table_row
from cvtsim.results.export import json_ready
from cvtsim.simulate import default_solver, simulate
from cvtsim.viz import plots

FIGURE_FORMATS = ("png", "svg")
#: Raster resolution: sharp on a laptop screen and in a mail at a few hundred kB.
PNG_DPI = 120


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


def planned_files(logs: bool = False, fit: bool = False, parts: bool = False) -> list[str]:
    """The names of every file a report writes, in writing order (``logs``:
    with logged runs; ``fit``: with inputs fitted to them; ``parts``: of a
    vehicle with the CVT's parts)."""
    names = ["table1.md", "table1.csv", "sweep.csv", "optimum.json"]
    names += report_cvt.planned_files() if parts else []
    names += [f"{fig}.{ext}" for fig in _figure_names(logs, parts) for ext in FIGURE_FORMATS]
    if logs:
        from cvtsim.report.logs import planned_files as log_files  # noqa: PLC0415

        names += log_files(fit)
    return names + ["report.html"]


def _figure_names(logs: bool, parts: bool = False) -> tuple[str, ...]:
    names = FIGURES + (tuple(report_cvt.CVT_FIGURES) if parts else ())
    if not logs:
        return names
    from cvtsim.report.logs import LOG_FIGURES  # noqa: PLC0415

    return names + LOG_FIGURES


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
    parts = report_cvt.has_parts(vehicle)
    names = (planned_files(logs=log_inputs is not None, fit=fit_free is not None, parts=parts)
             + (study_files() if study is not None else []))
    paths = {name: out / name for name in names}
    if not overwrite:
        for name in names:
            if paths[name].exists():
                raise FileExistsError(
                    f"{paths[name]} already exists; pass overwrite=True (cvtsim report "
                    "--force) to replace the report's files, or choose another out_dir")
    figure_names = _figure_names(log_inputs is not None, parts)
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
    rows = [table_row(label, run) for label, run in zip(labels, runs)]
    heading = distance_heading(settings.distance)
    axes = plots.plot_figures(runs, labels=labels)
    axes["sweep_traversal_time"] = plots.plot_sweep(ratio_sweep, optimum=optimum)
    axes["traction_margin"] = plots.plot_traction(traction_curves(
        vehicle, [run.gearbox_ratio for run in runs], labels=labels))
    if section is not None:
        axes.update(section.figures())
    cvt_section = report_cvt.CvtSection.of(vehicle) if parts else None
    if cvt_section is not None:
        axes.update(cvt_section.figures())
    step()

    def write(staging):
        staged = {name: staging / name for name in names}
        write_new_file(staged["table1.md"], table_markdown(rows, heading))
        write_new_file(staged["table1.csv"], table_csv(rows))
        write_new_file(staged["sweep.csv"], ratio_sweep.to_csv())
        write_new_file(staged["optimum.json"], optimum.to_json() + "\n")
        for part in (section, cvt_section):
            for name, text in ({} if part is None else part.texts()).items():
                write_new_file(staged[name], text)
        embedded = {}
        for name in figure_names:
            png = save_figure(plots.figure_of(axes[name]), staging, name, FIGURE_FORMATS,
                              PNG_DPI, step)
            if png is not None:
                embedded[name] = png
        page = html_page(title or "cvtsim report: gearbox ratio", vehicle, settings, solver,
                         optimum, rows, heading, embedded, source,
                         log_section="" if section is None else section.html(embedded),
                         cvt_section="" if cvt_section is None else cvt_section.html(embedded))
        written = names
        if study is not None:
            page = _with_study(page, study, staging)
            # (a study of one input has no map, of one event no front)
            written = [name for name in names if staged[name].exists() or name == "report.html"]
        write_new_file(staged["report.html"], page)
        return written

    names = write_folder(out, write, overwrite)
    paths = {name: out / name for name in names}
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

    def write(staging):
        page = _with_study(report.html.read_text(encoding="utf-8"), result, staging)
        write_new_file(staging / "report.html", page)
        return [name for name in study_files() + ["report.html"] if (staging / name).exists()]

    # (checked above; the page is the report's own, always replaced)
    write_folder(out, write, overwrite=True)
    paths = dict(report.paths)
    paths.update({name: out / name for name in study_files() if (out / name).exists()})
    return ReportResult(out, paths, report.optimum, report.runs, report.labels, report.table)


def _with_study(page: str, result, folder: Path) -> str:
    """Write a tuning study's files into ``folder`` and return ``page`` with
    its section, before the vehicle's inputs."""
    figures = {}
    kinds = [("tune_map", "map"), ("tune_pareto", "pareto"), ("tune_runs", "runs")]
    if result.robust is not None:
        kinds += [("tune_slip_map", "slip_map"), ("tune_robust_times", "robust_times"),
                  ("tune_sensitivity", "sensitivity")]
    for name, kind in kinds:
        try:
            figures[name] = result.plot(kind)
        except ParameterError:  # no map of one input, no front of one event
            pass
    write_new_file(folder / "tune.csv", result.to_csv())
    write_new_file(folder / "tune.json", result.to_json() + "\n")
    embedded = {}
    for name, fig in figures.items():
        png = save_figure(fig, folder, name, FIGURE_FORMATS, PNG_DPI)
        if png is not None:
            embedded[name] = png
    section = study_section(result, embedded)
    anchor = "<h2>Vehicle inputs</h2>"
    return (page.replace(anchor, section + anchor, 1) if anchor in page
            else page.replace("</body>", section + "</body>", 1))
