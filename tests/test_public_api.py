"""``import cvtsim``: the user's API, each name imported on first use."""

import importlib
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

import cvtsim

ROOT = Path(__file__).resolve().parent.parent


def fresh(code: str) -> str:
    """What ``code`` prints in a fresh Python process."""
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True).stdout.strip()


@pytest.mark.parametrize("name", [n for n in cvtsim.__all__ if n != "__version__"])
def test_every_public_name_resolves_to_its_module_object(name):
    module = importlib.import_module(cvtsim.API[name])
    assert getattr(cvtsim, name) is getattr(module, name)
    assert callable(getattr(cvtsim, name))


def test_the_public_names():
    assert cvtsim.__all__ == [
        "Vehicle", "RunSettings", "ParameterError", "load_vehicle", "reference_vehicle",
        "simulate", "simulate_batch", "optimize", "sweep", "compare", "sled_pull",
        "steepest_grade", "load_study", "tune", "read_log", "compare_log", "fit",
        "write_calibrated_vehicle", "write_report", "__version__"]
    assert dir(cvtsim) == sorted(cvtsim.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        cvtsim.nothing  # noqa: B018


HEAVY = ("numpy", "matplotlib", "scipy.optimize", "pint")


def test_import_cvtsim_loads_nothing_heavy():
    loaded = fresh("import sys, cvtsim\n"
                   f"print([m for m in {HEAVY!r} if m in sys.modules])\n"
                   "print(any(m.startswith('pint.') for m in sys.modules))")
    assert loaded.splitlines() == ["[]", "False"]


def test_a_name_loads_only_what_it_needs():
    loaded = fresh("import sys, cvtsim\n"
                   "car = cvtsim.reference_vehicle()\n"
                   "cvtsim.simulate(car, 8.0); cvtsim.simulate_batch(car, [7.0, 8.0])\n"
                   "print(sorted({m.split('.')[0] for m in sys.modules} & {'matplotlib', 'pandas'}))")
    assert loaded == "[]"


def test_simulate_stays_the_function_beside_its_module():
    """The submodule cvtsim.simulate has the function's name: the package's
    attribute is the function however the submodule was first imported."""
    out = fresh("import cvtsim, sys\n"
                "import cvtsim.analysis.optimum\n"
                "print(callable(cvtsim.simulate), cvtsim.simulate.__module__,\n"
                "      type(sys.modules['cvtsim.simulate']).__name__)")
    assert out == "True cvtsim.simulate module"
    car = cvtsim.reference_vehicle()
    assert cvtsim.simulate(car, 8.0).traversal_time == cvtsim.simulate_batch(
        car, [8.0]).traversal_time[0]


def test_the_version_is_written_once():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"]
    assert project["project"]["dynamic"] == ["version"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "cvtsim.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", cvtsim.__version__)
    from cvtsim.cli.main import cli

    out = CliRunner().invoke(cli, ["--version"]).output
    assert out == f"cvtsim, version {cvtsim.__version__}\n"
