"""--set on every command, sweep --vary (a grid of any inputs) and
--scheduler: each row the single run with that design's inputs; the grid's
size, its ranges and keys, its rows streamed in chunks, and Ctrl-C."""

import csv
import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import cvtsim
from cvtsim.analysis import grid as grid_module
from cvtsim.analysis.grid import DesignGrid
from cvtsim.analysis.sweep import sweep
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.simulate import simulate
from tests.support.cli import invoke, user_error


def test_set_changes_the_run_as_the_file_would(capsys):
    code, out, _ = invoke(capsys, "run", "--json", "--set", "mass=600 lb",
                          "--set", "shift_speed=3400", "--set", "inertia_model=per_shaft")
    assert code == 0
    car = reference_vehicle().replace(mass="600 lb", shift_speed=3400.0,
                                      inertia_model="per_shaft")
    assert json.loads(out)["traversal_time"] == simulate(car).traversal_time


@pytest.mark.slow
@pytest.mark.parametrize("command", [["run"], ["estimate"], ["vehicle"], ["optimize"],
                                     ["sweep", "--ratios", "8"], ["compare", "reference", "baja2025"]])
def test_every_command_takes_set(capsys, command):
    assert invoke(capsys, *command, "--set", "mass=230", "--json")[0] == 0


@pytest.mark.parametrize("args, message", [
    (["--set", "mas=3"], "mas = 3: unknown input; did you mean mass?"),
    (["--set", "mass"], "--set = mass: must be KEY=VALUE"),
    (["--set", "mass=3 m"], "mass = '3 m': must be a mass"),
    (["--set", "traction_check=grip"], 'traction_check = grip: must be one of "force", "paper"'),
])
def test_a_bad_set_is_one_line(capsys, args, message):
    assert message in user_error(capsys, "run", *args)


def test_vary_gives_a_grid_whose_rows_are_single_runs(capsys, tmp_path):
    path = tmp_path / "grid.csv"
    code, out, _ = invoke(capsys, "sweep", "--ratios", "7.5,8.5", "--vary",
                          "shift_speed=3400:3600:200", "--vary", "static_friction=0.8,0.9",
                          "--csv", str(path))
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    assert len(rows) == 8
    assert list(rows[0])[:3] == ["shift_speed [rpm]", "static_friction [-]", "gearbox_ratio [-]"]
    car = reference_vehicle()
    for row in rows:
        run = simulate(car.replace(shift_speed=float(row["shift_speed [rpm]"]),
                                   static_friction=float(row["static_friction [-]"])),
                       float(row["gearbox_ratio [-]"]))
        # The CSV's 10 significant digits, and the batch's agreement with a
        # single run (1e-9 s: tests/test_batch.py).
        assert float(row["traversal_time [s]"]) == pytest.approx(run.traversal_time, rel=1e-9)
    combos = {(r["gearbox_ratio [-]"], r["shift_speed [rpm]"], r["static_friction [-]"])
              for r in rows}
    assert len(combos) == 8


def test_vary_rows_carry_their_inputs_in_json(capsys):
    code, out, _ = invoke(capsys, "sweep", "--vary", "mass=220 kg,250 kg", "--json")
    assert code == 0
    runs = json.loads(out)["runs"]
    assert [r["mass"] for r in runs] == [220.0, 250.0]
    assert all(r["gearbox_ratio"] == reference_vehicle().gearbox_ratio for r in runs)
    code, out, _ = invoke(capsys, "sweep", "--vary", "shift_speed=3400,3500", "--json")
    assert [r["shift_speed_rpm"] for r in json.loads(out)["runs"]] == [3400.0, 3500.0]


@pytest.mark.parametrize("args, message", [
    ([], "sweep needs --ratios or --vary"),
    (["--vary", "shift_speed"], "--vary = shift_speed: must be KEY=START:STOP:STEP"),
    (["--vary", "traction_check=force"], "traction_check cannot vary"),
    (["--vary", "distance=10,20"], "distance cannot vary"),
    (["--ratios", "8", "--vary", "gearbox_ratio=7,8"], "give the ratios once"),
    (["--vary", "shift_speed=3000:3900:100"], "(design row 9)"),
    (["--vary", "shift_speed=3400:3500"], "must be START:STOP:STEP"),
])
def test_bad_vary_is_one_line(capsys, args, message):
    assert message in user_error(capsys, "sweep", *args)


@pytest.mark.slow
def test_a_named_scheduler_runs_the_batch_there(capsys):
    """A LocalCluster's address: the same rows as the local run."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        code, out, _ = invoke(capsys, "sweep", "--ratios", "6:10:0.001", "--json",
                              "--scheduler", cluster.scheduler_address)
    assert code == 0
    there = json.loads(out)["runs"]
    code, out, _ = invoke(capsys, "sweep", "--ratios", "6:10:0.001", "--json")
    here = json.loads(out)["runs"]
    assert len(there) == len(here) == 4001
    np.testing.assert_allclose([r["traversal_time"] for r in there],
                               [r["traversal_time"] for r in here], rtol=0, atol=1e-12)


# -- issue 18: the size of a grid, its ranges, its keys, its output, Ctrl-C -------

def test_a_grid_past_ten_million_designs_is_refused_up_front(capsys, tmp_path, monkeypatch):
    """324 million designs: refused before any work (it grew to 21 GB)."""
    monkeypatch.chdir(tmp_path)
    line = user_error(capsys, "sweep", "--ratios", "6:10:0.001", "--vary",
                      "shift_speed=3000:3800:1", "--vary", "mass=200:300:1", "--csv", "big.csv")
    assert "323,684,901 designs (4001 gearbox_ratio x 801 shift_speed x 101 mass)" in line
    assert "at most 10,000,000 designs" in line and "hours of work" in line
    assert os.listdir(tmp_path) == []


def test_more_rows_than_are_printed_go_to_a_file(capsys):
    line = user_error(capsys, "sweep", "--ratios", "6:10:0.001", "--vary", "mass=200:300:0.25")
    assert "1,604,401 designs: at most 1,000,000 are printed" in line
    assert "--csv FILE" in line


@pytest.mark.parametrize("spec, values", [
    ("grade=0:0.1:0.05", [0.0, 0.05, 0.1]),
    ("grade=-2deg:2deg:1deg", np.radians([-2.0, -1.0, 0.0, 1.0, 2.0])),
    ("hitch_force_vertical=-100:100:50", [-100.0, -50.0, 0.0, 50.0, 100.0]),
])
def test_a_vary_range_takes_what_the_input_allows(capsys, spec, values):
    """A START at or below zero was refused as if it were a gearbox ratio."""
    code, out, err = invoke(capsys, "sweep", "--vary", spec, "--json")
    assert code == 0, err
    key = spec.split("=")[0]
    assert [run[key] for run in json.loads(out)["runs"]] == pytest.approx(values, abs=1e-15)


@pytest.mark.parametrize("args, message", [
    (["--vary", "mass=-100:100:100"], "mass = -100: must be greater than zero (design row 0)"),
    (["--vary", "gearbox_ratio=-1:1:1"], "gearbox_ratio = -1: must be greater than zero "
                                         "(design row 0)"),
    (["--vary", "mass=200:300:0"], "STEP = 0: the step must be greater than zero"),
    (["--vary", "mass=1:1000000:1"], "gives more than 100000 values"),
])
def test_a_vary_range_is_refused_by_what_the_input_refuses(capsys, args, message):
    assert message in user_error(capsys, "sweep", *args)


def test_a_vary_key_given_twice_is_refused(capsys):
    """It silently replaced the first: one design where three were meant."""
    line = user_error(capsys, "sweep", "--vary", "mass=200,250", "--vary", "mass=300")
    assert "--vary = mass=300: mass is given twice (also --vary mass=200,250)" in line


def test_a_sweep_streamed_in_chunks_is_the_whole_sweep(capsys, tmp_path, monkeypatch):
    """Rows written a chunk at a time (two designs a worker here): the file,
    the JSON and the least-time row of the whole sweep in one batch."""
    monkeypatch.setattr(grid_module, "SHARE", 2)
    args = ["sweep", "--ratios", "7:8:0.25", "--vary", "mass=220,250,280"]
    whole = sweep(reference_vehicle(), designs=DesignGrid(
        {"gearbox_ratio": [7.0, 7.25, 7.5, 7.75, 8.0], "mass": [220.0, 250.0, 280.0]}).designs())
    path = tmp_path / "grid.csv"
    code, out, err = invoke(capsys, *args, "--csv", str(path))
    assert code == 0, err
    assert path.read_text() == whole.to_csv()
    assert f"15 rows written to {path}" in out
    best = [line for line in out.splitlines() if line.endswith("<- least time")]
    code, text, _ = invoke(capsys, *args)
    assert best == [line for line in text.splitlines() if line.endswith("<- least time")]
    assert "15 designs" in out and "15 designs" in text
    code, out, _ = invoke(capsys, *args, "--json")
    runs = json.loads(out)["runs"]
    assert [r["mass"] for r in runs] == whole.inputs["mass"].tolist()
    np.testing.assert_allclose([r["traversal_time"] for r in runs], whole.traversal_time,
                               rtol=0, atol=1e-12)
    code, out, _ = invoke(capsys, *args, "--csv", "-")
    assert out == whole.to_csv()


def test_the_sweep_table_explains_its_columns_and_aligns_the_varied_ones(capsys):
    code, out, _ = invoke(capsys, "sweep", "--ratios", "8", "--vary", "shift_speed=3400,3600")
    lines = out.splitlines()
    head = next(line for line in lines if "ratio" in line and "time [s]" in line)
    rows = [line for line in lines if re.match(r"^\s*\d{4} ", line)]
    assert len(rows) == 2
    end = head.index("shift_speed [rpm]") + len("shift_speed [rpm]")
    assert all(row[end - 4:end] in ("3400", "3600") for row in rows)  # right-aligned
    assert any(line.startswith("v_dist: speed at the distance") for line in lines)
    assert any("t_top and s_top" in line for line in lines)


@pytest.mark.slow
def test_ctrl_c_stops_a_large_sweep_at_once_and_leaves_no_file(tmp_path):
    """SIGINT to a sweep of 440,011 designs writing its CSV: it exits within
    5 s (with status 1 and one line) and no file, not even part of one, is
    left; it took 291 s."""
    command = [sys.executable, "-m", "cvtsim", "sweep", "--ratios", "6:10:0.0001",
               "--vary", "mass=200:300:10", "--csv", "big.csv"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(Path(cvtsim.__file__).parents[1])] + sys.path))
    process = subprocess.Popen(command, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any(
                p.suffix == ".tmp" and p.stat().st_size for p in tmp_path.iterdir()):
            time.sleep(0.05)  # until the rows are being written
        assert process.poll() is None
        time.sleep(0.5)
        process.send_signal(signal.SIGINT)
        sent = time.monotonic()
        out, err = process.communicate(timeout=60)
        took = time.monotonic() - sent
    finally:
        process.kill()
    assert took < 5, took
    assert process.returncode in (1, 130)
    assert err.strip().splitlines() == ["cvtsim: aborted"]
    assert list(tmp_path.iterdir()) == []
