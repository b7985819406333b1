"""The CLI of issue 3: sweep, optimize, report and compare."""

import json
import os
import re

import numpy as np
import pytest

from cvtsim.analysis.optimum import optimize
from cvtsim.analysis.sweep import sweep
from cvtsim.io.vehiclefile import load_vehicle, reference_vehicle
from tests.support.cli import invoke, user_error, variant

OPTIMUM_KEYS = ("analytic_ratio", "traction_limited_ratio", "min_time_ratio",
                "analytic_traversal_time", "traction_limited_traversal_time",
                "min_time_traversal_time", "improvement_percent")


def test_sweep_json_has_a_row_per_ratio_matching_the_api(capsys):
    code, out, err = invoke(capsys, "sweep", "--ratios", "7:8:0.5", "--json")
    assert code == 0, err
    data = json.loads(out)
    rows = data["runs"]
    ratios = [row["gearbox_ratio"] for row in rows]
    np.testing.assert_allclose(ratios, [7.0, 7.5, 8.0])
    api = sweep(reference_vehicle(), [7.0, 7.5, 8.0])
    np.testing.assert_allclose([row["traversal_time"] for row in rows], api.traversal_time,
                               rtol=1e-12)
    for row in rows:
        for key in ("traversal_time", "speed_at_distance", "top_speed", "time_to_top_speed",
                    "distance_to_top_speed", "wheel_slip", "slip_time"):
            assert key in row
    assert err == ""  # no progress bar when stderr is not a terminal


def test_sweep_text_marks_the_least_time_and_writes_csv(capsys, tmp_path):
    path = tmp_path / "sweep.csv"
    code, out, _ = invoke(capsys, "sweep", "--ratios", "7,8,9", "--csv", str(path))
    assert code == 0
    assert out.count("<- least time") == 1
    header = path.read_text().splitlines()[0]
    assert "gearbox_ratio [-]" in header and "traversal_time [s]" in header
    assert len(path.read_text().splitlines()) == 4
    # a second time refuses to overwrite (stdin is not a terminal here)
    line = user_error(capsys, "sweep", "--ratios", "7,8,9", "--csv", str(path))
    assert "--csv" in line and "--force" in line


@pytest.mark.parametrize("text, words", [
    ("", "--ratios"),
    ("-7:8:0.5", "-7"),
    ("0,7,8", "0"),
    ("9:7:0.5", "reversed"),
    ("7:9:0", "step"),
    ("7:9:-0.5", "step"),
    ("seven", "seven"),
])
def test_sweep_bad_ranges(capsys, text, words):
    line = user_error(capsys, "sweep", "--ratios", text)
    assert "--ratios" in line
    assert words in line


def test_optimize_json_keys_and_values(capsys):
    code, out, err = invoke(capsys, "optimize", "--json")
    assert code == 0, err
    data = json.loads(out)
    for key in OPTIMUM_KEYS:
        assert key in data
    # the traction-limited ratio grips, 1e-3 above it slips (bisection tolerance)
    assert data["analytic_ratio"] < data["traction_limited_ratio"]
    assert data["improvement_percent"] == pytest.approx(
        (data["analytic_traversal_time"] - data["traction_limited_traversal_time"])
        / data["analytic_traversal_time"] * 100, rel=1e-12)


def test_optimize_text(capsys):
    code, out, _ = invoke(capsys, "optimize")
    assert code == 0
    for words in ("analytic (eq 8)", "traction-limited", "least time", "improvement"):
        assert words in out


@pytest.mark.slow
def test_report_writes_every_file_and_refuses_to_overwrite(capsys, tmp_path):
    out_dir = tmp_path / "review"
    code, out, err = invoke(capsys, "report", "--out", str(out_dir), "--ratios", "7.5")
    assert code == 0, err
    for name in ("report.html", "table1.md", "table1.csv", "fig6_acceleration.png",
                 "fig9_speed_diagram.svg", "sweep_traversal_time.png"):
        assert (out_dir / name).is_file(), name
    assert "7.5000" in (out_dir / "table1.md").read_text()
    before = (out_dir / "report.html").stat().st_mtime_ns
    line = user_error(capsys, "report", "--out", str(out_dir))
    assert "--out" in line and "--force" in line
    assert (out_dir / "report.html").stat().st_mtime_ns == before
    code, _, err = invoke(capsys, "report", "--out", str(out_dir), "--force")
    assert code == 0, err


def test_report_out_must_be_a_folder(capsys, tmp_path):
    path = tmp_path / "file"
    path.write_text("mine")
    line = user_error(capsys, "report", "--out", str(path))
    assert "--out" in line
    assert path.read_text() == "mine"


def test_report_bad_ratio(capsys, tmp_path):
    line = user_error(capsys, "report", "--out", str(tmp_path / "r"), "--ratios", "7,-1")
    assert "--ratios" in line
    assert not os.path.exists(tmp_path / "r" / "report.html")


@pytest.mark.slow
def test_compare_reference_with_a_heavier_car(capsys, tmp_path):
    heavy = variant(tmp_path, ("mass", 'mass = "260 kg"'), ("name", 'name = "heavy"'))
    code, out, err = invoke(capsys, "compare", "reference", heavy, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert list(data["differences"]) == ["mass"]
    labels = [v["label"] for v in data["vehicles"]]
    assert labels[1] == "heavy"
    # more mass, more traction to use before slipping: a more aggressive limit
    first, second = data["vehicles"]
    assert second["traction_limited_ratio"] > first["traction_limited_ratio"]
    code, out, _ = invoke(capsys, "compare", "reference", heavy)
    assert code == 0 and re.search(r"^mass", out, re.M)


def test_compare_the_same_vehicle_twice(capsys):
    line = user_error(capsys, "compare", "reference", "reference")
    assert "twice" in line


def test_compare_missing_file(capsys, tmp_path):
    line = user_error(capsys, "compare", "reference", str(tmp_path / "none.toml"))
    assert "none.toml" in line


@pytest.mark.slow
def test_optimize_and_compare_write_csv_without_overwriting(capsys, tmp_path):
    path = tmp_path / "optima.csv"
    code, _, err = invoke(capsys, "optimize", "--csv", str(path))
    assert code == 0, err
    assert path.read_text().splitlines()[0] == "optimum [-],gearbox_ratio [-],traversal_time [s]"
    line = user_error(capsys, "optimize", "--csv", str(path))
    assert "--csv" in line
    other = tmp_path / "compare.csv"
    heavy = variant(tmp_path, ("mass", 'mass = "260 kg"'), ("name", 'name = "heavy"'))
    code, _, err = invoke(capsys, "compare", "reference", heavy, "--csv", str(other))
    assert code == 0, err
    assert len(other.read_text().splitlines()) == 5  # header + 2 vehicles x 2 ratios


# -- files, progress and what is printed -------------------------------------------

@pytest.mark.parametrize("out_dir, words", [("", "empty"), ("/", "root folder")])
def test_report_refuses_empty_and_root_folders(capsys, out_dir, words, monkeypatch):
    from cvtsim.report import build as report

    monkeypatch.setattr(report, "optimize", lambda *a, **k: pytest.fail("computed"))
    line = user_error(capsys, "report", "--out", out_dir)
    assert line.startswith(f"cvtsim: error: --out = {out_dir!r}: ") and words in line


def test_sweep_csv_to_a_file_prints_the_best_row_only(capsys, tmp_path):
    path = tmp_path / "sweep.csv"
    code, out, err = invoke(capsys, "sweep", "--ratios", "7:9:0.25", "--csv", str(path))
    assert code == 0, err
    rows = [line for line in out.splitlines() if re.match(r"^\s+\d+\.\d{4}\s", line)]
    assert len(rows) == 1 and rows[0].endswith("<- least time")
    assert f"9 rows written to {path}" in out
    assert len(path.read_text().splitlines()) == 10


def test_csv_dash_writes_to_standard_output(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = invoke(capsys, "sweep", "--ratios", "7,8", "--csv", "-")
    assert code == 0, err
    assert out == sweep(reference_vehicle(), [7.0, 8.0]).to_csv()
    assert os.listdir(tmp_path) == []  # no file called "-"
    line = user_error(capsys, "sweep", "--ratios", "7,8", "--csv", "-", "--json")
    assert "--csv = -" in line and "--json" in line


def test_sweep_columns_have_fixed_decimals(capsys):
    code, out, _ = invoke(capsys, "sweep", "--ratios", "7:9:0.5")
    rows = [line.split() for line in out.splitlines() if re.match(r"^\s+\d+\.\d{4}\s", line)]
    assert len(rows) == 5
    for column in (1, 2, 3, 4, 5, 7):
        decimals = {len(row[column].split(".")[1]) for row in rows}
        assert len(decimals) == 1, (column, decimals)  # one number of decimals a column


def test_compare_refuses_a_file_with_itself(capsys, tmp_path, monkeypatch):
    car = variant(tmp_path, ("mass", 'mass = "260 kg"'))
    monkeypatch.chdir(tmp_path)
    name = os.path.basename(car)
    line = user_error(capsys, "compare", name, "./" + name)
    assert "twice" in line and name in line
    (tmp_path / "link.toml").symlink_to(car)
    assert "twice" in user_error(capsys, "compare", car, "link.toml")


@pytest.mark.slow
def test_compare_output_is_readable(capsys, tmp_path):
    measured = variant(tmp_path, ("primary_inertia", 'primary_inertia = "0.0116 kg*m^2"'),
                       ("transmission_inertia", 'transmission_inertia = "0.00485 kg*m^2"'),
                       ("name", 'name = "measured inertias"'))
    code, out, err = invoke(capsys, "compare", "reference", measured)
    assert code == 0, err
    assert "transmission_inertia [kg m^2]" in out and "0.00485" in out  # not 0.0049
    assert "never_slips" not in out and "never slips" in out
    assert "at the least-time ratio" in out
    loaded = optimize(load_vehicle(measured).vehicle)
    assert f"{loaded.min_time_ratio:.4f}" in out
    assert max(len(line) for line in out.splitlines()) <= 100
    # A built-in headed by the name it is given by (it was a letter, "A").
    assert "reference: Verulkar et al. 2018 SAE Baja car (reference)" in out
    assert re.search(r"^input +reference +B$", out, re.M)


def test_optimize_says_why_there_is_no_improvement(capsys, tmp_path):
    measured = variant(tmp_path, ("primary_inertia", 'primary_inertia = "0.0116 kg*m^2"'),
                       ("transmission_inertia", 'transmission_inertia = "0.00485 kg*m^2"'))
    code, out, err = invoke(capsys, "optimize", measured)
    assert code == 0, err
    line, = [line for line in out.splitlines() if line.startswith("improvement")]
    assert "- %" not in line
    assert re.search(r": none \(the tyres do not slip at any gearbox ratio up to [\d.]+: "
                     r"traction does not limit the ratio\)$", line), line


def _on_a_terminal(monkeypatch):
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)


@pytest.mark.slow
def test_stepping_optimize_shows_progress_on_a_terminal(capsys, monkeypatch):
    _on_a_terminal(monkeypatch)
    code, out, err = invoke(capsys, "optimize", "--solver", "stepping", "--dt", "5 ms")
    assert code == 0
    shown = [int(p) for p in re.findall(r"(\d+)%", err)]
    assert shown[-1] == 100 and len(set(shown)) > 10  # it moves, to the end
    assert shown == sorted(shown)
    assert "searching" in err and "searching" not in out


@pytest.mark.slow
def test_report_shows_progress_on_a_terminal(capsys, monkeypatch, tmp_path):
    _on_a_terminal(monkeypatch)
    code, out, err = invoke(capsys, "report", "--out", str(tmp_path / "r"), "--solver",
                            "stepping", "--dt", "5 ms")
    assert code == 0
    shown = [int(p) for p in re.findall(r"(\d+)%", err)]
    assert shown[-1] == 100 and len(set(shown)) > 10 and shown == sorted(shown)


@pytest.mark.slow
def test_no_progress_bar_off_a_terminal(capsys, tmp_path):
    code, _, err = invoke(capsys, "optimize", "--solver", "stepping", "--dt", "5 ms")
    assert code == 0 and err == ""
