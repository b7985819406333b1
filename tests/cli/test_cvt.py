"""cvtsim cvt: the CVT from its parts on the command line, its table, its
JSON keys, its plot, --set reaching the parts, and its errors (one line,
exit 2)."""

import json

import pytest

from cvtsim.analysis.cvt_curve import ROW_KEYS, cvt_curve
from cvtsim.io.vehiclefile import load_vehicle
from tests.support.cli import invoke, user_error

BAJA = load_vehicle("baja2025").vehicle


def test_cvt_prints_the_engagement_speed_and_the_shift_curve(capsys):
    code, out, err = invoke(capsys, "cvt", "baja2025")
    assert code == 0, err
    curve = cvt_curve(BAJA)
    assert f"engagement speed at rest   {curve.engagement_speed:.1f} rpm" in out
    assert "engagement_speed = 2100.0 rpm" in out and "shift_speed = 3400.0 rpm" in out
    assert f"shift begins at            {curve.shift_start:.1f} rpm" in out
    table = out[out.index("cvt ratio"):].splitlines()[2:2 + 11]
    assert [float(line.split()[0]) for line in table] == [
        round(row["cvt_ratio"], 4) for row in curve.rows]


def test_cvt_json_has_the_issues_keys(capsys):
    code, out, _ = invoke(capsys, "cvt", "baja2025", "--json", "--points", "5")
    data = json.loads(out)
    assert code == 0
    assert data["engagement_speed_rpm"] == pytest.approx(2103.6, abs=0.1)
    assert 3200 < data["shift_speed_rpm"] < 3500
    assert len(data["shift_curve"]) == 5 and set(data["shift_curve"][0]) == set(ROW_KEYS)
    first, last = data["shift_curve"][0], data["shift_curve"][-1]
    assert first["cvt_ratio"] == pytest.approx(3.9, abs=2e-3)
    assert last["cvt_ratio"] == pytest.approx(0.9, abs=2e-3)
    assert first["road_speed"] < last["road_speed"]


def test_set_reaches_the_parts_by_name_by_place_and_by_catalogue(capsys):
    speeds = []
    for sets in ((), ("--set", "helix_angle=28 deg"), ("--set", "cvt.parts.helix_angle=28deg"),
                 ("--set", "helix=gx9-28")):
        code, out, err = invoke(capsys, "cvt", "baja2025", "--json", *sets)
        assert code == 0, err
        speeds.append(json.loads(out)["shift_start_rpm"])
    assert speeds[1] == speeds[2] == speeds[3] > speeds[0]


def test_the_plot_is_drawn(capsys, tmp_path):
    path = tmp_path / "shift.png"
    code, out, err = invoke(capsys, "cvt", "baja2025", "--plot", str(path))
    assert code == 0, err
    assert path.stat().st_size > 1000 and f"drawn to {path}" in out
    assert "file exists" in user_error(capsys, "cvt", "baja2025", "--plot", str(path))


@pytest.mark.parametrize("args, words", [
    (("cvt",), "has no [cvt.parts] table"),
    (("cvt", "baja2025", "--plot", "shift.txt"), "must end in .png"),
    (("cvt", "baja2025", "--set", "helix=gx9-99"), 'must name one of "gx9-'),
    (("cvt", "baja2025", "--set", "helix_angle=95 deg"), "helix_angle"),
    (("cvt", "--set", "helix_angle=28 deg"), "has no [cvt.parts] table"),
])
def test_errors_are_one_line(capsys, args, words):
    assert words in user_error(capsys, *args)
