"""The README's table of the two traction checks is what the model gives."""

import re
import sys

import pytest

from tests.support.paths import ROOT

sys.path.insert(0, str(ROOT / "scripts"))

import traction_checks  # noqa: E402


@pytest.mark.slow
def test_readme_table_of_the_traction_checks_is_the_models():
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Traction off level ground"):]
    section = section[:section.index("\n## ", 1)]
    shown = [line for line in section.splitlines() if line.startswith("| ")]
    computed = traction_checks.table().splitlines()
    assert shown == computed
    # And the table says something: the force check's ratio is below the
    # paper's on the hill (the figures are the model's, not typed in).
    values = traction_checks.figures()
    assert values["15 deg", "force", "paper"][0] < values["15 deg", "paper", "paper"][0]
    assert re.search(r"cannot start", section)


@pytest.mark.slow
def test_readme_table_of_the_measured_inertias_is_the_models():
    import measured_inertias  # noqa: PLC0415

    readme = (ROOT / "README.md").read_text()
    start = readme.index("| traction_check | inertia_model | traction-limited ratio")
    shown = readme[start:].split("\n\n")[0].splitlines()
    assert shown == measured_inertias.table().splitlines()
