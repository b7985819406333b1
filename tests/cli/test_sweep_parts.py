"""cvtsim sweep --vary over a part's number (with cvt_model = "parts"):
each row its single run; the ramp's tables and the run settings refused."""

import json

import pytest

from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.simulate import simulate
from tests.support.cli import invoke, user_error


def test_a_sweep_over_helix_angles_is_its_single_runs(capsys):
    code, out, _ = invoke(capsys, "sweep", "baja2025", "--set", "cvt_model=parts",
                          "--vary", "helix_angle=33deg,38deg", "--ratios", "7", "--json")
    assert code == 0
    rows = json.loads(out)["runs"]
    assert len(rows) == 2
    loaded = load_vehicle("baja2025")
    for row in rows:
        car = loaded.vehicle.replace(cvt_model="parts", helix_angle=row["helix_angle"])
        assert row["traversal_time"] == pytest.approx(
            simulate(car, 7.0, loaded.settings).traversal_time, abs=1e-9)


@pytest.mark.parametrize("spec", ["ramp_angle=10deg,12deg", "distance=10,20"])
def test_what_cannot_vary_is_refused(capsys, spec):
    line = user_error(capsys, "sweep", "baja2025", "--vary", spec, "--ratios", "7")
    assert "cannot vary from design to design" in line
