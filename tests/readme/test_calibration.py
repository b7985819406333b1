"""The README's walkthrough "log -> overlay -> fit -> report -> tune" gives
the figures it shows: its log is made as written, and each command's printed
lines are in what the command prints."""

from __future__ import annotations

import re

import pytest

from tests.support.cli import invoke
from tests.support.paths import ROOT

README = ROOT / "README.md"
pytestmark = pytest.mark.skipif(not README.is_file(),
                                reason="the README is beside the tests in a checkout")


def _section() -> str:
    text = README.read_text(encoding="utf-8")
    return text.split("## Calibrating to a logged run", 1)[1].split("\n## ", 1)[0]


def _blocks(section: str):
    """(command block, output block) pairs: each ```sh block and the plain
    ``` block right after it (if any)."""
    return re.findall(r"```sh\n(.*?)```\n\n(?:```\n(.*?)```)?", section, flags=re.S)


def _shown_lines(output: str) -> list[str]:
    return [line.strip() for line in output.splitlines() if line.strip() and line.strip() != "..."]


def _args(command: str) -> list[str]:
    words = command.replace("\\\n", " ").split()
    assert words[0] == "cvtsim"
    return words[1:]


@pytest.fixture(scope="module")
def walkthrough(tmp_path_factory):
    folder = tmp_path_factory.mktemp("walk")
    blocks = _blocks(_section())
    make_log = blocks[0][0]
    assert make_log.startswith('python -c "')
    code = make_log[len('python -c "'):].rstrip().rstrip('"')
    import os
    import shutil

    (folder / "examples").mkdir()
    shutil.copy(README.parent / "examples" / "tune-reference.toml", folder / "examples")
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        exec(compile(code, "README", "exec"), {})  # the README's own line makes run.csv
        yield folder, blocks[1:]
    finally:
        os.chdir(cwd)


@pytest.mark.slow
def test_each_command_prints_what_the_readme_shows(walkthrough, capsys, monkeypatch):
    from cvtsim.report import build as report

    monkeypatch.setattr(report, "FIGURE_FORMATS", ("png",))  # quicker; the same figures
    folder, blocks = walkthrough
    commands = [c.strip() for c, _ in blocks]
    kinds = [c.split()[1] for c in commands]
    # the walkthrough in its order: overlay, fit (twice), report, tune
    assert kinds == ["compare-log", "fit", "fit", "report", "optimize", "tune"], kinds
    for command, output in blocks:
        code, out, err = invoke(capsys, *_args(command.strip()))
        assert code == 0, (command, err)
        printed = [line.strip() for line in out.splitlines()]
        for line in _shown_lines(output):
            assert line in printed, (command, line)
    assert (folder / "overlay.png").is_file() and (folder / "my_car_calibrated.toml").is_file()
    assert (folder / "review" / "report.html").is_file()
    assert (folder / "review" / "log_shift_curve.png").is_file()


def test_the_reports_figures_in_the_text_are_the_calibrated_cars(walkthrough, capsys):
    folder, _ = walkthrough
    if not (folder / "my_car_calibrated.toml").is_file():
        pytest.skip("made by the walkthrough's fit")
    section = _section()
    said = re.search(r"the log's 45.72 m take (\S+) s and the model's\s+(\S+) s, at an RMS "
                     r"speed error of (\S+) m/s", section)
    assert said, "the README's sentence on the report's figures"
    code, out, _ = invoke(capsys, "compare-log", "my_car_calibrated.toml", "run.csv")
    assert code == 0
    log_time, model_time, rms = said.groups()
    assert re.search(rf"time to 45.72 m \[s\]\s+{re.escape(log_time)}\s+{re.escape(model_time)}",
                     out)
    assert f"RMS speed error         {rms} m/s" in out
