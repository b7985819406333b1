"""Issue 18's messages that misled and the command line's smaller faults: a
compare of one vehicle, ``init -``, compare's labels, ``--set name=...``,
``report --out`` into a folder of other files, ``--plot``'s format checked
before the work, and ``run --rate``."""

import csv
import io
import json

import numpy as np
import pytest

from cvtsim.analysis.calibration import fitting, overlay
from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.simulate import simulate
from tests.support.cli import invoke, user_error


def test_compare_needs_two_vehicles(capsys):
    """One was compared with nothing: "(all inputs the same)"."""
    line = user_error(capsys, "compare", "reference")
    assert "compare needs two or more vehicles" in line


def test_init_dash_is_refused_and_writes_nothing(capsys, tmp_path, monkeypatch):
    """It wrote a file called "-", where --csv - means standard output."""
    monkeypatch.chdir(tmp_path)
    line = user_error(capsys, "init", "-")
    assert "NAME.toml = -: cvtsim init writes a file, not to standard output" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_compare_heads_a_builtin_by_its_name(capsys):
    """Built-ins were headed "A" and "B" (their names are long)."""
    code, out, err = invoke(capsys, "compare", "reference", "baja2025")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[:2] == ["reference: Verulkar et al. 2018 SAE Baja car (reference)",
                         "baja2025: Modern SAE Baja car, Kohler CH440 (baja2025)"]
    assert lines[3].split() == ["input", "reference", "baja2025"]


def test_set_names_the_vehicle(capsys):
    code, out, err = invoke(capsys, "run", "--set", "name=my car", "--set", "mass=250")
    assert code == 0, err
    assert out.splitlines()[0] == "my car"
    code, out, _ = invoke(capsys, "vehicle", "--json", "--set", "name=my car")
    assert json.loads(out)["name"] == "my car"


def test_report_refuses_a_folder_of_other_files_before_any_work(capsys, tmp_path,
                                                                 monkeypatch):
    """``--out .`` in a project folder strewed the report's files among its own."""
    from cvtsim.report import build as report

    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_car.toml").write_text("")
    monkeypatch.setattr(report, "optimize", lambda *a, **k: pytest.fail("computed"))
    line = user_error(capsys, "report", "--out", ".")
    assert "--out = .: holds other files (1, e.g. my_car.toml) and no report" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_car.toml"]


@pytest.mark.parametrize("command", ["compare-log", "fit"])
def test_a_plot_of_an_unknown_format_is_refused_before_the_work(capsys, tmp_path, monkeypatch,
                                                                command):
    log = tmp_path / "run.csv"
    log.write_text(format_log(synthetic_samples(reference_vehicle(), duration=3.0, seed=1)))
    for module, name in ((overlay, "compare_log"), (fitting, "fit")):
        monkeypatch.setattr(module, name, lambda *a, **k: pytest.fail("computed"))
    extra = ["--free", "shift_speed"] if command == "fit" else []
    line = user_error(capsys, command, "reference", str(log), *extra,
                      "--plot", str(tmp_path / "x.txt"))
    assert "must end in .png, .svg or .pdf" in line


def test_run_csv_at_a_fixed_rate(capsys, tmp_path):
    """The exact solver's steps are irregular; --rate 50Hz gives rows at k/50 s,
    interpolated from the exact run, to lay over a logger's samples."""
    path = tmp_path / "run.csv"
    code, out, err = invoke(capsys, "run", "--csv", str(path), "--rate", "50Hz")
    assert code == 0, err
    rows = list(csv.reader(io.StringIO(path.read_text())))
    run = simulate(reference_vehicle())
    assert rows[0] == run.to_csv().splitlines()[0].split(",")
    end = run.series["time"][-1]
    t = np.array([float(r[0]) for r in rows[1:]])
    assert t.size == int(np.floor(end * 50 + 1e-9)) + 1
    np.testing.assert_allclose(t, np.arange(t.size) / 50, rtol=0, atol=1e-12)
    speed = np.array([float(r[2]) for r in rows[1:]])
    np.testing.assert_allclose(speed, np.interp(t, run.series["time"], run.series["speed"]),
                               rtol=0, atol=1e-3)
    assert {r[5] for r in rows[1:]} == {"clutching", "low", "shifting", "overdrive"}
    assert "traversal time      5.0" in out  # the summary is the run's own


@pytest.mark.parametrize("args, message", [
    (["--rate", "50Hz"], "--rate = 50 Hz: applies to the --csv time series"),
    (["--csv", "x.csv", "--rate", "0"], "--rate = 0: must be a sampling rate greater than zero"),
    (["--csv", "x.csv", "--rate", "fast"], "--rate = fast: must be a sampling rate"),
])
def test_a_bad_rate_is_one_line(capsys, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert message in user_error(capsys, "run", *args)
