"""The report's tables: Table I of the paper (a row a run: :func:`table_row`),
as Markdown (``table1.md``) and CSV (``table1.csv``), and any table of the
page as HTML (:func:`html_table`)."""

from __future__ import annotations

import csv
import html
import io
import math

from cvtsim.constants import FOOT
from cvtsim.results.run import RunResult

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


def table_row(label: str, run: RunResult) -> dict:
    return {"ratio_name": label, "gearbox_ratio": run.gearbox_ratio, "top_speed": run.top_speed,
            "distance_to_top_speed": run.distance_to_top_speed,
            "time_to_top_speed": run.time_to_top_speed,
            "traversal_time": run.traversal_time, "wheel_slip": run.wheel_slip}


def distance_heading(distance: float) -> str:
    feet = distance / FOOT
    # Say "150 ft" when the distance is a whole number of feet (to 1 mm).
    if abs(feet - round(feet)) * FOOT < 1e-3:
        return f"{round(feet)} ft ({distance:.2f} m) traversal time [s]"
    return f"{distance:.2f} m traversal time [s]"


def cell(value, digits=3) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if math.isfinite(value) else "-"
    return str(value)


def table_markdown(rows, heading) -> str:
    headings = [h if h is not None else heading for _, _, h in TABLE_COLUMNS]
    lines = ["| " + " | ".join(headings) + " |",
             "| " + " | ".join("---" for _ in headings) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(
            cell(row[name], 4 if name == "gearbox_ratio" else 3)
            for name, _, _ in TABLE_COLUMNS) + " |")
    return ("Table I: vehicle performance against gearbox ratio "
            "(after Verulkar et al. 2018, Table I)\n\n" + "\n".join(lines) + "\n")


def table_csv(rows) -> str:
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


def html_table(headings, rows) -> str:
    """A table of the page: a heading row, then a row a list of cells (each
    shown as text, escaped)."""
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in headings) + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)
