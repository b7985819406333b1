"""--set on every command, sweep --vary (a grid of any inputs) and
--scheduler: each row the single run with that design's inputs."""

import csv
import io
import json

import numpy as np
import pytest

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
                                     ["sweep", "--ratios", "8"], ["compare", "reference"]])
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
