"""The README's headline: what `cvtsim optimize` prints for the reference
vehicle, to the printed digits (7.2300, 8.0314, 5.0633 s, 1.37 %)."""


import pytest

from tests.support.cli import invoke
from tests.support.paths import ROOT

README = ROOT / "README.md"


@pytest.mark.skipif(not README.is_file(), reason="the README is beside the tests in a checkout")
def test_the_quick_start_shows_what_optimize_prints(capsys):
    text = README.read_text(encoding="utf-8")
    shown = text.split("```sh\npip install . && cvtsim optimize\n```\n\n```\n", 1)[1]
    shown = shown.split("```", 1)[0]
    code, out, _ = invoke(capsys, "optimize")
    assert code == 0
    assert shown.strip() == out.strip()
    for figure in ("7.2300", "8.0314", "5.0633", "1.37 %", "5.1334"):
        assert figure in out
