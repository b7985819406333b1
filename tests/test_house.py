"""The house rules that the import linter does not hold: no private name used
across modules, no source file over its size, every module with a docstring.

(`lint-imports` holds the layers, the absence of import circles and the
private modules; see pyproject's ``[tool.importlinter]``.)"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "src" / "cvtsim"
MODULES = sorted(SRC.rglob("*.py"))
#: About 500 lines a module at most (issue: "small modules with one concern each").
MAX_LINES = 520

pytestmark = pytest.mark.skipif(not SRC.is_dir(), reason="the sources are beside the tests in a checkout")


def _name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _cross_module_private_uses(path: Path) -> list[str]:
    """``from cvtsim.x import _y`` and ``x._y`` where ``x`` is another cvtsim
    module bound by an import, in one source file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = _name(path)
    modules = {}  # local name -> cvtsim module it is bound to
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("cvtsim"):
            for alias in node.names:
                target = f"{node.module}.{alias.name}"
                if (SRC.parent / (target.replace(".", "/") + ".py")).is_file() or \
                        (SRC.parent / target.replace(".", "/")).is_dir():
                    modules[alias.asname or alias.name] = target
                elif _private(alias.name) and node.module != here:
                    found.append(f"{here}: from {node.module} import {alias.name}")
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("cvtsim") and alias.asname:
                    modules[alias.asname] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in modules and _private(node.attr)
                and modules[node.value.id] != here):
            found.append(f"{here}: {modules[node.value.id]}.{node.attr}")
    return found


def test_no_private_name_is_used_across_modules():
    found = [use for path in MODULES for use in _cross_module_private_uses(path)]
    assert not found, "\n".join(found)


def test_the_private_name_check_finds_one(tmp_path):
    # The check itself: a module using another's private function is caught.
    fake = SRC / "_house_check_example.py"
    assert not fake.exists()
    text = "from cvtsim.model.limits import _secret\nfrom cvtsim.model import phases\nphases._hidden\n"
    path = tmp_path / "example.py"
    path.write_text(text)
    tree_uses = _cross_module_private_uses.__wrapped__(path) if hasattr(
        _cross_module_private_uses, "__wrapped__") else None
    assert tree_uses is None  # not wrapped: call through a copy placed in the package
    copy = SRC / "model" / "_house_check_example.py"
    try:
        copy.write_text(text)
        uses = _cross_module_private_uses(copy)
    finally:
        copy.unlink()
    assert uses == ["cvtsim.model._house_check_example: from cvtsim.model.limits import _secret",
                    "cvtsim.model._house_check_example: cvtsim.model.phases._hidden"]


@pytest.mark.parametrize("path", MODULES, ids=lambda p: _name(p))
def test_each_module_is_small_and_says_what_it_is(path):
    text = path.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_LINES, f"{_name(path)}: {len(text.splitlines())} lines"
    assert ast.get_docstring(ast.parse(text)), f"{_name(path)} has no docstring"
