"""The design-review report: the paper's Table I, figures 6-9, the sweep with
the three optima, and one self-contained HTML page, written to a directory.

Files (in ``out_dir``):

* ``table1.md``, ``table1.csv`` - the paper's Table I for the analytical and
  traction-limited ratios and any the user names;
* ``fig6_acceleration``, ``fig7_velocity``, ``fig8_displacement``,
  ``fig9_speed_diagram``, ``sweep_traversal_time``, ``traction_margin``
  (eq 15 against eq 28 over speed: why the ratio is limited) - each as
  ``.png`` and ``.svg``;
* ``sweep.csv`` - the sweep behind the last figure (the coarse sweep of the
  least-time search: its runs stop at twice the best time known, so the top
  speed figures of the milder ratios may be blank);
* ``optimum.json`` - what ``cvtsim optimize --json`` prints;
* ``report.html`` - all of the above on one page, figures embedded as base64
  PNG, so it can be mailed on its own.

Existing files are never replaced unless ``overwrite=True``.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from . import __version__, plots
from .results import RunResult, _clean
from .simulate import default_solver, simulate
from .study import OptimumResult, _as_ratios, optimize
from .traction_curves import traction_curves
from .vehicle import ParameterError, RunSettings, Vehicle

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

    @property
    def html(self) -> Path:
        return self.paths["report.html"]

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps({"out_dir": str(self.out_dir),
                           "files": {k: str(v) for k, v in self.paths.items()},
                           "optimum": self.optimum.summary(),
                           "table": _clean(list(self.table))}, indent=indent)

    def plot(self, **kwargs):
        """Forward to :func:`cvtsim.plots.plot_figures` for the report's runs."""
        return plots.plot_figures(list(self.runs), labels=list(self.labels), **kwargs)


def planned_files() -> list[str]:
    """The names of every file a report writes, in writing order."""
    names = ["table1.md", "table1.csv", "sweep.csv", "optimum.json"]
    names += [f"{fig}.{ext}" for fig in FIGURES for ext in FIGURE_FORMATS]
    return names + ["report.html"]


def write_report(vehicle: Vehicle, settings: RunSettings | None = None, ratios=None,
                 out_dir="cvtsim-report", solver: str | None = None,
                 overwrite: bool = False, *, title: str | None = None) -> ReportResult:
    """Write the report for ``vehicle`` into ``out_dir`` (created if missing).

    ``ratios`` are gearbox ratios to show beside the analytical and
    traction-limited ones (text as for :func:`cvtsim.study.parse_ratios`, or
    numbers). Raises :class:`FileExistsError` naming the first file that
    already exists unless ``overwrite`` is true, before anything is computed.
    """
    settings = settings or RunSettings()
    solver = solver or default_solver()
    extra = [] if ratios is None else [float(r) for r in _as_ratios(ratios)]
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError("out_dir", str(out), "exists and is not a directory")
    names = planned_files()
    paths = {name: out / name for name in names}
    if not overwrite:
        for name in names:
            if paths[name].exists():
                raise FileExistsError(
                    f"{paths[name]} already exists; pass overwrite=True (cvtsim report "
                    "--overwrite) to replace the report's files, or choose another out_dir")
    out.mkdir(parents=True, exist_ok=True)
    mode = "w" if overwrite else "x"

    optimum = optimize(vehicle, settings, solver)
    labels = ["analytical (eq 8)"]
    runs = [optimum.analytic_run]
    if optimum.traction.found:
        labels.append("traction-limited")
        runs.append(optimum.traction.run)
    for ratio in extra:
        labels.append("named")
        runs.append(simulate(vehicle, ratio, settings, solver))

    rows = [_table_row(label, run) for label, run in zip(labels, runs)]
    heading = _distance_heading(settings.distance)
    _write_text(paths["table1.md"], _table_markdown(rows, heading), mode)
    _write_text(paths["table1.csv"], _table_csv(rows), mode)
    _write_text(paths["sweep.csv"], optimum.sweep.to_csv(), mode)
    _write_text(paths["optimum.json"], optimum.to_json() + "\n", mode)

    axes = plots.plot_figures(runs, labels=labels)
    axes["sweep_traversal_time"] = optimum.plot()
    axes["traction_margin"] = traction_curves(
        vehicle, [run.gearbox_ratio for run in runs], labels=labels).plot()
    embedded = {}
    for name in FIGURES:
        fig = axes[name].figure
        for ext in FIGURE_FORMATS:
            with open(paths[f"{name}.{ext}"], mode + "b") as handle:
                fig.savefig(handle, format=ext, dpi=PNG_DPI)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=PNG_DPI)
        embedded[name] = base64.b64encode(buffer.getvalue()).decode("ascii")

    page = _html_page(title or "cvtsim report: gearbox ratio", vehicle, settings, solver,
                      optimum, rows, heading, embedded)
    _write_text(paths["report.html"], page, mode)
    return ReportResult(out, paths, optimum, tuple(runs), tuple(labels), tuple(rows))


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
    "fig6_acceleration": "Acceleration against time (paper fig. 6)",
    "fig7_velocity": "Velocity against time (paper fig. 7)",
    "fig8_displacement": "Displacement against time (paper fig. 8)",
    "fig9_speed_diagram": "Speed diagram: engine speed against vehicle speed (paper fig. 9)",
    "sweep_traversal_time": "Traversal time against gearbox ratio; wheel slip shaded, "
                            "the three optima marked",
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


def _html_page(title, vehicle, settings, solver, optimum, rows, heading, embedded) -> str:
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
    inputs = [[name, f"{value:.6g}" if isinstance(value, float) else
               (", ".join(f"{v:.6g}" for v in value) if isinstance(value, list) else str(value))]
              for name, value in vehicle.to_dict().items()]
    inputs += [[f"run: {name}", f"{getattr(settings, name):.6g}"]
               for name in ("distance", "time_step", "max_time")]
    inputs.append(["solver", solver])
    figures = "\n".join(
        f'<figure id="{name}"><img alt="{esc(CAPTIONS[name])}" '
        f'src="data:image/png;base64,{embedded[name]}">'
        f"<figcaption>{esc(CAPTIONS[name])}</figcaption></figure>"
        for name in FIGURES)
    improvement = _cell(o.improvement_percent, 2)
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
Made by cvtsim {esc(__version__)} with the {esc(solver)} solver.</p>

<h2>Optimum</h2>
{_html_table(["", "gearbox ratio [-]", heading], optimum_rows)}
<p>Improvement of the traction-limited ratio over the analytical one:
<strong>{esc(improvement)} %</strong> (the paper reports 8.54 % for its car).
{esc(o.traction.message[:1].upper() + o.traction.message[1:])}.</p>

<h2>Table I</h2>
{_html_table(table_headings, table_rows)}

<h2>Figures</h2>
{figures}

<h2>Vehicle inputs</h2>
<p>SI units; engine speeds in rpm.</p>
{_html_table(["input", "value"], inputs)}
</body>
</html>
"""


def _write_text(path: Path, text: str, mode: str) -> None:
    with open(path, mode, encoding="utf-8", newline="") as handle:
        handle.write(text)
