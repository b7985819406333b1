"""The report's shift curve: a vehicle with the CVT's parts gets the
figure and the table (shift_curve.csv, and on the page), as cvtsim cvt
shows the curve; a vehicle without parts gets neither."""

from __future__ import annotations

import csv
import io

import pytest

from cvtsim.analysis.cvt_curve import cvt_curve
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.params.vehicle import RunSettings
from cvtsim.report import build as report
from cvtsim.report import cvt as report_cvt

CAR = load_vehicle("baja2025").vehicle
FAST = RunSettings(time_step=0.005)


def test_the_table_is_the_curve_of_cvtsim_cvt():
    curve = cvt_curve(CAR)
    rows = list(csv.reader(io.StringIO(report_cvt.curve_csv(curve))))
    assert rows[0] == [heading for _, heading, _ in report_cvt.COLUMNS]
    assert len(rows) == len(curve.rows) + 1
    for row, expected in zip(rows[1:], curve.rows):
        assert float(row[1]) == pytest.approx(expected["engine_speed_rpm"], rel=1e-9)
        assert row[-1] == ("true" if expected["belt_slips"] else "false")
    page = report_cvt.CvtSection(curve).html({"shift_curve": "AAAA"})
    assert "<h2>The CVT from its parts</h2>" in page and 'id="shift_curve"' in page
    assert f"{curve.engagement_speed:.1f}" in page


def test_the_files_follow_the_parts():
    plain = report.planned_files()
    with_parts = report.planned_files(parts=True)
    assert set(with_parts) - set(plain) == {"shift_curve.csv", "shift_curve.png",
                                            "shift_curve.svg"}
    assert not report_cvt.has_parts(load_vehicle("reference").vehicle)


@pytest.mark.slow
def test_a_report_of_a_car_with_parts_has_its_shift_curve(tmp_path):
    written = report.write_report(CAR, FAST, out_dir=tmp_path / "out", solver="exact")
    assert set(written.paths) == set(report.planned_files(parts=True))
    page = written.html.read_text(encoding="utf-8")
    assert page.count('<figure id="shift_curve">') == 1
    assert page.index("The CVT from its parts") < page.index("<h2>Vehicle inputs</h2>")
    assert written.paths["shift_curve.csv"].read_text() == report_cvt.curve_csv(cvt_curve(CAR))
