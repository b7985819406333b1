"""The design-review report: every file is written, the HTML page embeds
every figure and stands alone, Table I has its rows, and nothing is
overwritten without permission."""

from __future__ import annotations

import base64
import csv
import io
import json
import os
import re

import pytest

from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.report import build as report

SOLVER = "exact"  # the report's structure is the same for both; exact is quick
FAST = RunSettings(time_step=0.005)  # the report's structure does not depend on the step
NAMED = [9.0, 7.0]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def reference_car():
    from cvtsim.io import vehiclefile

    loaded = vehiclefile.reference_vehicle()
    return getattr(loaded, "vehicle", loaded)


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "out"  # not there yet: created
    return report.write_report(reference_car(), FAST, ratios="9,7", out_dir=out,
                               solver=SOLVER)


@pytest.mark.slow
def test_every_file_is_written(written):
    assert set(written.paths) == set(report.planned_files())
    for name, path in written.paths.items():
        assert path.parent == written.out_dir
        assert path.is_file() and path.stat().st_size > 0, name
    for figure in report.FIGURES:
        assert written.paths[f"{figure}.png"].read_bytes().startswith(PNG_SIGNATURE)
        assert b"<svg" in written.paths[f"{figure}.svg"].read_bytes()[:2000]
    assert set(report.FIGURES) == {"fig6_acceleration", "fig7_velocity", "fig8_displacement",
                                   "fig9_speed_diagram", "sweep_traversal_time",
                                   "traction_margin"}


@pytest.mark.slow
def test_html_embeds_every_figure_and_needs_nothing_else(written):
    page = written.html.read_text(encoding="utf-8")
    images = re.findall(r'<img alt="[^"]*" src="data:image/png;base64,([A-Za-z0-9+/=]+)">', page)
    assert len(images) == len(report.FIGURES)
    for data in images:
        assert base64.b64decode(data).startswith(PNG_SIGNATURE)
    for figure in report.FIGURES:
        assert f'<figure id="{figure}">' in page
    # Self-contained: no file or network reference.
    assert not re.search(r'(src|href)="(?!data:)', page)
    assert "<link" not in page and "<script" not in page


@pytest.mark.slow
def test_html_shows_the_optimum_table_and_inputs(written):
    page = written.html.read_text(encoding="utf-8")
    o = written.optimum
    assert f"{o.traction_limited_ratio:.4f}" in page
    assert f"{o.analytic_ratio:.4f}" in page
    assert f"{o.improvement_percent:.2f} %" in page
    assert page.count("<tr>") >= 4 + len(written.table) + 1 + len(reference_car().to_dict())
    for name in ("mass", "wheelbase", "torque_polynomial", "governed_speed_rpm"):
        assert f"<td>{name}</td>" in page


@pytest.mark.slow
def test_table_one_has_the_analytical_traction_limited_and_named_rows(written):
    rows = list(csv.DictReader(io.StringIO(written.paths["table1.csv"].read_text())))
    assert [r["ratio_name [-]"] for r in rows] == ["analytical (eq 8)", "traction-limited",
                                                  "requested", "requested"]
    o = written.optimum
    ratios = [float(r["gearbox_ratio [-]"]) for r in rows]
    assert ratios == pytest.approx([o.analytic_ratio, o.traction_limited_ratio, *NAMED],
                                   rel=1e-9)
    assert list(rows[0]) == ["ratio_name [-]", "gearbox_ratio [-]", "top_speed [m/s]",
                             "distance_to_top_speed [m]", "time_to_top_speed [s]",
                             "traversal_time [s]", "wheel_slip [-]"]
    for row, run in zip(rows, written.runs):
        assert float(row["traversal_time [s]"]) == pytest.approx(run.traversal_time, rel=1e-9)
        assert float(row["top_speed [m/s]"]) == pytest.approx(run.top_speed, rel=1e-9)
    assert rows[1]["wheel_slip [-]"] == "false"

    markdown = written.paths["table1.md"].read_text().splitlines()
    table = [line for line in markdown if line.startswith("|")]
    assert len(table) == 2 + len(rows)
    assert "150 ft (45.72 m) traversal time [s]" in table[0]
    assert "top speed [m/s]" in table[0] and "time to top speed [s]" in table[0]


@pytest.mark.slow
def test_optimum_json_is_what_optimize_prints(written):
    data = json.loads(written.paths["optimum.json"].read_text())
    assert data == json.loads(written.optimum.to_json())


@pytest.mark.slow
def test_figures_hold_one_curve_per_ratio(written):
    figures = written.plot()
    assert list(figures) == list(report.FIGURES[:4])
    for fig in figures.values():
        ax, = fig.axes
        assert sum(1 for line in ax.lines if line.get_gid() == "run") == len(written.runs)


@pytest.mark.slow
def test_no_file_is_overwritten_without_permission(written, monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("the existing file must be found before computing")

    monkeypatch.setattr(report, "optimize", must_not_run)
    before = {name: path.stat().st_mtime_ns for name, path in written.paths.items()}
    with pytest.raises(FileExistsError) as info:
        report.write_report(reference_car(), FAST, out_dir=written.out_dir, solver=SOLVER)
    first = written.paths[report.planned_files()[0]]
    assert str(first) in str(info.value) and "overwrite=True" in str(info.value)
    assert before == {name: path.stat().st_mtime_ns for name, path in written.paths.items()}


def test_one_existing_file_is_named_and_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.setattr(report, "optimize", lambda *a, **k: pytest.fail("computed"))
    (tmp_path / "notes.txt").write_text("the team's own file")
    (tmp_path / "report.html").write_text("an older report")
    with pytest.raises(FileExistsError, match="report.html"):
        report.write_report(reference_car(), FAST, out_dir=tmp_path, solver=SOLVER)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "report.html"]
    assert (tmp_path / "report.html").read_text() == "an older report"


def test_overwrite_true_passes_the_check(tmp_path, monkeypatch):
    class Reached(Exception):
        pass

    def reached(*args, **kwargs):
        raise Reached

    monkeypatch.setattr(report, "optimize", reached)
    (tmp_path / "report.html").write_text("an older report")
    with pytest.raises(Reached):
        report.write_report(reference_car(), FAST, out_dir=tmp_path, solver=SOLVER,
                            overwrite=True)


def test_bad_arguments_are_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ParameterError, match="ratios"):
        report.write_report(reference_car(), FAST, ratios="9:7:0.5", out_dir=tmp_path / "a",
                            solver=SOLVER)
    assert not (tmp_path / "a").exists()
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ParameterError, match="out_dir"):
        report.write_report(reference_car(), FAST, out_dir=blocker, solver=SOLVER)


# -- written whole or not at all -------------------------------------------------

def test_existing_file_message_names_the_real_option(tmp_path):
    (tmp_path / "report.html").write_text("an older report")
    with pytest.raises(FileExistsError) as info:
        report.write_report(reference_car(), FAST, out_dir=tmp_path, solver=SOLVER)
    assert "--force" in str(info.value) and "--overwrite" not in str(info.value)


@pytest.mark.parametrize("out_dir", ["", "  ", "/", "/.", "/tmp/.."])
def test_empty_and_root_folders_are_refused(out_dir, monkeypatch):
    monkeypatch.setattr(report, "optimize", lambda *a, **k: pytest.fail("computed"))
    with pytest.raises(ParameterError, match="out_dir"):
        report.write_report(reference_car(), FAST, out_dir=out_dir, solver=SOLVER)


def _interrupted(tmp_path, monkeypatch, out):
    """A report interrupted (Ctrl-C) after its figures were drawn and saved."""
    monkeypatch.setattr(report, "FIGURE_FORMATS", ("png",))  # fewer files: quicker

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "html_page", interrupt)
    with pytest.raises(KeyboardInterrupt):
        report.write_report(reference_car(), FAST, out_dir=out, solver=SOLVER, overwrite=True)


@pytest.mark.slow
def test_an_interrupted_report_leaves_nothing(tmp_path, monkeypatch):
    _interrupted(tmp_path, monkeypatch, tmp_path / "review")
    assert os.listdir(tmp_path) == []  # no half report, no temporary folder


@pytest.mark.slow
def test_an_interrupted_report_leaves_the_old_one_whole(tmp_path, monkeypatch):
    out = tmp_path / "review"
    out.mkdir()
    (out / "report.html").write_text("the old report")
    (out / "notes.txt").write_text("the team's own file")
    _interrupted(tmp_path, monkeypatch, out)
    assert os.listdir(tmp_path) == ["review"]
    assert sorted(os.listdir(out)) == ["notes.txt", "report.html"]
    assert (out / "report.html").read_text() == "the old report"


@pytest.mark.slow
def test_replacing_a_report_keeps_the_folders_other_files(tmp_path, monkeypatch):
    monkeypatch.setattr(report, "FIGURE_FORMATS", ("png",))
    out = tmp_path / "review"
    out.mkdir()
    (out / "report.html").write_text("the old report")
    (out / "notes.txt").write_text("the team's own file")
    steps = []
    result = report.write_report(reference_car(), FAST, out_dir=out, solver=SOLVER,
                                 overwrite=True, progress=lambda done, total: steps.append(
                                     (done, total)))
    assert (out / "notes.txt").read_text() == "the team's own file"
    assert (out / "report.html").read_text().startswith("<!DOCTYPE html>")
    assert sorted(os.listdir(out)) == sorted(report.planned_files() + ["notes.txt"])
    assert os.listdir(tmp_path) == ["review"]
    # progress moves step by step with the work, from 0 to its total
    total = steps[0][1]
    assert steps[0] == (0, total) and steps[-1] == (total, total)
    assert [d for d, _ in steps] == list(range(total + 1))
    assert total >= len(report.FIGURES) + 2
    assert result.html == out / "report.html"


@pytest.mark.slow
def test_a_new_folder_is_readable_like_any_other(written):
    # written through a private temporary folder, then renamed into place
    mask = os.umask(0)
    os.umask(mask)
    assert written.out_dir.stat().st_mode & 0o777 == 0o777 & ~mask


@pytest.mark.slow
def test_page_names_the_file_and_date_and_gives_units(tmp_path, monkeypatch):
    monkeypatch.setattr(report, "FIGURE_FORMATS", ("png",))
    out = report.write_report(reference_car(), FAST, out_dir=tmp_path / "r", solver="exact",
                              source="my_car.toml")
    page = out.html.read_text()
    assert "Vehicle file: <code>my_car.toml</code>" in page
    assert re.search(r"on \d{4}-\d\d-\d\d \d\d:\d\d UTC", page)
    assert "<th>unit</th>" in page
    assert "<tr><td>tyre_radius</td><td>0.2921</td><td>m</td></tr>" in page
    assert "<tr><td>idle_speed_rpm</td><td>1600</td><td>rpm</td></tr>" in page
    assert "time_step" not in page.split("<h2>Vehicle inputs</h2>")[1]  # exact: no step
