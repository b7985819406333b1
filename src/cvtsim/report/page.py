"""The report's page (``report.html``): the optimum, Table I, the figures
with their captions and the vehicle's inputs, and a tuning study's section;
self-contained, each figure embedded as a base64 PNG."""

from __future__ import annotations

import html
from datetime import datetime, timezone

from cvtsim import __version__
from cvtsim.report.tables import TABLE_COLUMNS, cell, html_table
from cvtsim.viz import plots

#: Names of the figures, in the order the page shows them.
FIGURES = tuple(plots.PAPER_FIGURES) + ("sweep_traversal_time", "traction_margin")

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

#: The study's figures, in the order the page shows them, and their captions.
STUDY_FIGURES = {
    "tune_map": "Each event's metric over two design inputs, the designs whose run spins "
                "the tyres hatched (inside the white line: feasible), the best design "
                "starred and the current one crossed",
    "tune_pareto": "The designs between the first two events, the Pareto front between all "
                   "the events joined",
    "tune_runs": "Speed against distance in each event: the best design (solid) against "
                 "the current one (dashed)",
    "tune_slip_map": "The slip probability over the samples of the uncertain inputs, "
                     "across the design grid, with the slip limit (the 5 % contour or line), "
                     "the nominal best crossed and the robust best starred",
    "tune_robust_times": "The first event's time over the samples: the nominal best "
                         "against the robust best, the quantiles dashed",
    "tune_sensitivity": "Sobol' indices at the robust best: total (wide bars, with their "
                        "intervals) and first order (narrow) of each event's time and slip "
                        "to each uncertain input",
}


def figure_html(name: str, caption: str, png: str) -> str:
    """A figure of the page: ``png`` (base64) with its ``caption``, under the
    id ``name``."""
    esc = html.escape
    return (f'<figure id="{name}"><img alt="{esc(caption)}" '
            f'src="data:image/png;base64,{png}">'
            f"<figcaption>{esc(caption)}</figcaption></figure>")


def input_rows(vehicle, settings, solver) -> list[list[str]]:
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


def html_page(title, vehicle, settings, solver, optimum, rows, heading, embedded,
               source=None, log_section: str = "", cvt_section: str = "") -> str:
    """The page: the optimum, Table I (``rows``, its time column headed
    ``heading``), the figures (``embedded``: name -> base64 PNG), the inputs
    and, where given, the logs' section (``log_section``, HTML) and the
    CVT's parts' (``cvt_section``, before the inputs)."""
    esc = html.escape
    o = optimum
    optimum_rows = [
        ["analytical (eq 8)", cell(o.analytic_ratio, 4), cell(o.analytic_traversal_time)],
        ["traction-limited (most aggressive without wheel slip)",
         cell(o.traction_limited_ratio, 4), cell(o.traction_limited_traversal_time)],
        ["least traversal time" + (" (with wheel slip)" if o.minimum.wheel_slip else ""),
         cell(o.min_time_ratio, 4), cell(o.min_time_traversal_time)],
    ]
    table_headings = [h if h is not None else heading for _, _, h in TABLE_COLUMNS]
    table_rows = [[cell(r[name], 4 if name == "gearbox_ratio" else 3)
                   for name, _, _ in TABLE_COLUMNS] for r in rows]
    inputs = input_rows(vehicle, settings, solver)
    made = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    vehicle_file = (f"Vehicle file: <code>{esc(str(source))}</code>." if source
                    else "Vehicle: given through the Python API (no file).")
    figures = "\n".join(figure_html(name, CAPTIONS[name], embedded[name]) for name in FIGURES)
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
{html_table(["", "gearbox ratio [-]", heading], optimum_rows)}
<p>Improvement of the traction-limited ratio over the analytical one:
<strong>{esc(improvement)}</strong> (the paper reports 8.54 % for its car).
{esc(o.traction.message[:1].upper() + o.traction.message[1:])}.</p>

<h2>Table I</h2>
{html_table(table_headings, table_rows)}

<h2>Figures</h2>
{figures}
{cvt_section}
<h2>Vehicle inputs</h2>
{html_table(["input", "value", "unit"], inputs)}
</body>
</html>
"""


def study_section(result, embedded) -> str:
    """A tuning study's section of the page: its best design beside the
    current one, and its figures (``embedded``: name -> base64 PNG)."""
    from cvtsim.io.studyparts import input_unit, shown_value  # noqa: PLC0415

    def shown(name, value):  # a catalogue's entry by its name
        value = shown_value(name, value)
        return value if isinstance(value, str) else f"{value:.6g}"

    esc = html.escape
    s = result.study
    rows = []
    for name in result.inputs:
        best = "-" if result.best is None else shown(name, result.inputs[name][result.best])
        rows.append([f"{name} [{input_unit(name)}]", best,
                     shown(name, result.inputs[name][result.current])])
    for e in s.events:
        for label, values, digits in ((f"{e.kind}: {e.metric} [{e.unit}]",
                                       result.metrics[e.kind], 4),
                                      (f"{e.kind}: points (of {e.weight:g})",
                                       result.points[e.kind], 2)):
            rows.append([label] + [cell(None if k is None else values[k], digits)
                                   for k in (result.best, result.current)])
        rows.append([f"{e.kind}: wheel slip"] + [
            "-" if k is None else ("yes" if result.wheel_slip[e.kind][k] else "no")
            for k in (result.best, result.current)])
    rows.append(["score"] + [cell(None if k is None else result.score[k], 2)
                             for k in (result.best, result.current)])
    figures = "\n".join(figure_html(name, STUDY_FIGURES[name], data)
                        for name, data in embedded.items())
    counts = (f"{len(result)} designs ({int((result.origin == 'grid').sum())} on the grid, "
              f"{int((result.origin == 'refined').sum())} refined, "
              f"{int(result.feasible.sum())} feasible), points: {s.normalisation}; "
              f"{len(result.pareto)} designs on the Pareto front (tune.csv, tune.json).")
    return f"""<h2>Tuning study: {esc(s.name)}</h2>
<p>Study file: <code>{esc(s.source)}</code>; vehicle: {esc(s.vehicle_name)}. {esc(counts)}</p>
{html_table(["", "best design", "current design"], rows)}
{robust_section(result)}
{figures}

"""


def robust_section(result) -> str:
    """A study's robust choice beside its nominal best (empty without an
    ``[uncertain]`` table): slip probabilities, times and scores reached on
    NN % of days, and what to measure first."""
    from cvtsim.analysis.uncertainty.result import percent  # noqa: PLC0415
    from cvtsim.analysis.uncertainty.stats import level_name  # noqa: PLC0415

    r = result.robust
    if r is None:
        return ""
    u, c, ks = r.uncertainty, r.stats.columns, (r.nominal_best, r.best)
    rows = [[f"{name}"] + [cell(None if k is None else r.inputs[name][k], 4) for k in ks]
            for name in r.inputs]
    for e in result.study.events:
        rows.append([f"{e.kind}: slip probability"] + [
            "-" if k is None else percent(c[f"{e.kind}_slip_probability"][k]) for k in ks])
        rows += [[f"{e.kind}: {e.metric} {level_name(q)} [{e.unit}]"] + [
            cell(None if k is None else c[f"{e.kind}_{level_name(q)}"][k], 4) for k in ks]
            for q in u.quantiles]
    rows.append(["score, expected"] + [cell(None if k is None else c["score_expected"][k], 2)
                                       for k in ks])
    limited = next((result.study.event(k) for k, _ in r.limits), result.study.events[0])
    words = r.headline(limited) or ""
    first = ", then ".join(r.measure_first())
    return f"""<h3>Under uncertainty</h3>
<p>{u.samples} samples ({u.sampling}, seed {u.seed}) of {html.escape(", ".join(u.names))};
objective: {html.escape(u.objective)}. {html.escape(words)}.</p>
{html_table(["", "nominal best", "robust best"], rows)}
<p>Measure first: {html.escape(first or "-")}.</p>
"""
