"""The report's section on the CVT from its parts, where the vehicle has
them (``[cvt.parts]``, docs/cvt-parts.md): the shift curve at full throttle
as a figure (``shift_curve``, drawn by :mod:`cvtsim.viz.cvt_plots`) and a
table (``shift_curve.csv``, and on the page), with the engagement speed at
rest and the paper's equivalent engagement and shift speeds, as
``cvtsim cvt`` prints them (:func:`cvtsim.analysis.cvt_curve.cvt_curve`).
"""

from __future__ import annotations

import csv
import html
import io
from dataclasses import dataclass

from cvtsim.analysis.cvt_curve import CvtCurve, cvt_curve
from cvtsim.report.tables import cell, html_table

#: The section's figure and its caption.
CVT_FIGURES = {
    "shift_curve": "The CVT's shift curve from its parts at full throttle (eq C3): engine "
                   "speed against road speed at the gearbox ratio, beside the paper's "
                   "engagement_speed and shift_speed; a cross where the belt would slip "
                   "(eq B5)",
}

#: The table's columns: the row's key, its heading (with its unit), its digits.
COLUMNS = (("cvt_ratio", "cvt ratio [-]", 4), ("engine_speed_rpm", "engine speed [rpm]", 1),
           ("road_speed", "road speed [m/s]", 3), ("primary_force", "primary force [N]", 1),
           ("secondary_force", "secondary force [N]", 1), ("belt_slips", "belt slips", 0))


def has_parts(vehicle) -> bool:
    """Whether the report of ``vehicle`` has the CVT's section."""
    return vehicle.cvt_parts is not None


def planned_files() -> list[str]:
    """The names of the files the section writes (its figure's are the report's)."""
    return ["shift_curve.csv"]


def curve_csv(curve: CvtCurve) -> str:
    """The shift curve's table, one row a travel from the low stop to the
    high stop; headers ``name [unit]`` as the report's other tables."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([heading for _, heading, _ in COLUMNS])
    for row in curve.rows:
        writer.writerow([("true" if row[key] else "false") if key == "belt_slips"
                         else f"{row[key]:.10g}" for key, _, _ in COLUMNS])
    return buffer.getvalue()


@dataclass(frozen=True)
class CvtSection:
    """The CVT section of a report: the vehicle's :class:`CvtCurve`."""

    curve: CvtCurve

    @classmethod
    def of(cls, vehicle) -> "CvtSection":
        return cls(cvt_curve(vehicle))

    def figures(self) -> dict:
        """The section's figure by name (an Axes)."""
        from cvtsim.viz.cvt_plots import plot_shift_curve  # noqa: PLC0415

        return {"shift_curve": plot_shift_curve(self.curve)}

    def texts(self) -> dict:
        """The section's files by name, their text."""
        return {"shift_curve.csv": curve_csv(self.curve)}

    def html(self, embedded: dict) -> str:
        """The section of the page; ``embedded`` holds its figure (base64 PNG)."""
        from cvtsim.report.page import figure_html  # noqa: PLC0415

        c = self.curve
        speeds = [
            ["engagement speed at rest (eq P7)", cell(c.engagement_speed, 1),
             cell(c.paper_engagement_speed, 1)],
            ["shift speed, the mean over the shift", cell(c.shift_speed, 1),
             cell(c.paper_shift_speed, 1)],
            ["shift begins at (eq C3, the low stop)", cell(c.shift_start, 1), "-"],
            ["shift ends at (eq C3, the high stop)", cell(c.shift_end, 1), "-"],
        ]
        rows = [[cell(row[key], digits) for key, _, digits in COLUMNS] for row in c.rows]
        figure = "".join(figure_html(name, caption, embedded[name])
                         for name, caption in CVT_FIGURES.items() if name in embedded)
        return f"""<h2>The CVT from its parts</h2>
<p>The shift curve at full throttle from the CVT's parts (docs/cvt-parts.md), at
gearbox ratio {html.escape(f"{c.gearbox_ratio:.4g}")}; the run's interpolant is within
{html.escape(f"{c.fit_error:.2f}")} rpm of it (eq R2). Table: shift_curve.csv.</p>
{html_table(["", "from the parts [rpm]", "the paper's model [rpm]"], speeds)}
{html_table([heading for _, heading, _ in COLUMNS], rows)}
{figure}
"""


__all__ = ["COLUMNS", "CVT_FIGURES", "CvtSection", "curve_csv", "has_parts",
           "planned_files"]
