"""The README's tuning example: what `cvtsim tune examples/tune-baja2025.toml`
prints, line by line, to the printed digits."""


import pytest

from tests.support.cli import invoke
from tests.support.paths import ROOT

README = ROOT / "README.md"


@pytest.mark.slow
@pytest.mark.skipif(not README.is_file(), reason="the README is beside the tests in a checkout")
def test_the_tuning_example_shows_what_tune_prints(capsys):
    text = README.read_text(encoding="utf-8")
    shown = text.split("```sh\ncvtsim tune examples/tune-baja2025.toml\n```\n\n```\n", 1)[1]
    shown = shown.split("```", 1)[0].rstrip("\n").splitlines()
    assert shown[-1] == "..."
    code, out, _ = invoke(capsys, "tune", str(ROOT / "examples" / "tune-baja2025.toml"))
    assert code == 0
    lines = out.rstrip("\n").splitlines()
    assert shown[:-1] == lines[:len(shown) - 1]
    assert len(lines) > len(shown) - 1  # more Pareto rows follow the "..."
