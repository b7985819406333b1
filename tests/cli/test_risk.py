"""``cvtsim risk``: one design's slip probability, time distribution and
sensitivity in text, JSON and CSV; its errors in one line."""

from __future__ import annotations

import json

from tests.support.cli import invoke, user_error

VARY = ("--vary-uncertain", "static_friction=normal:0.9:0.05")


def test_text_json_and_csv(capsys, tmp_path):
    code, out, _ = invoke(capsys, "risk", "--ratio", "7.6", *VARY, "--samples", "64",
                          "--sensitivity", "16")
    assert code == 0
    assert "slip probability" in out and "measure first: static_friction" in out
    code, out, _ = invoke(capsys, "risk", "--ratio", "7.6", *VARY, "--samples", "64",
                          "--sensitivity", "0", "--json")
    data = json.loads(out)
    assert data["gearbox_ratio"] == 7.6 and data["samples"] == 64
    assert set(data["slip_probability"]) == {"value", "low", "high", "confidence", "interval"}
    assert data["slip_probability"]["low"] <= data["slip_probability"]["value"] \
        <= data["slip_probability"]["high"]
    assert {"mean", "p10", "p50", "p90", "histogram", "unit"} <= set(data["traversal_time"])
    assert data["sensitivity"] is None
    code, out, _ = invoke(capsys, "risk", "--ratio", "7.6", *VARY, "--samples", "16",
                          "--sensitivity", "0", "--csv", "-")
    lines = out.splitlines()
    assert lines[0] == "static_friction [-],traversal_time [s],wheel_slip,completed,valid"
    assert len(lines) == 17


def test_a_file_and_the_same_seed_the_same_answer(capsys, tmp_path):
    path = tmp_path / "days.toml"
    path.write_text("[uncertain]\nsamples = 32\nseed = 4\nsensitivity = 0\n"
                    "static_friction = {uniform = [0.8, 1.0]}\n")
    runs = [invoke(capsys, "risk", "--ratio", "7.6", "--uncertain", str(path), "--json")[1]
            for _ in range(2)]
    assert runs[0] == runs[1]
    other = invoke(capsys, "risk", "--ratio", "7.6", "--uncertain", str(path), "--seed", "5",
                   "--json")[1]
    assert json.loads(other)["seed"] == 5


def test_errors(capsys):
    assert "--uncertain" in user_error(capsys, "risk")
    assert "--vary-uncertain = mass" in user_error(capsys, "risk", "--vary-uncertain", "mass")
    assert "cannot be uncertain" in user_error(capsys, "risk", "--vary-uncertain",
                                               "gearbox_ratio=normal:8:1")
    assert "no-such-file.toml: no such file" in user_error(capsys, "risk", "--uncertain",
                                                           "no-such-file.toml")
