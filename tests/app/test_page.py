"""The page and its files: served by the app alone (nothing from another
host), the vendored plotting library with its licence, and all of them
declared as package data so that an installed cvtsim has them."""

import re
import tomllib
import warnings
from pathlib import Path

import pytest

pytest.importorskip("starlette", reason="the app needs its extra: pip install 'cvtsim[app]'")
pytest.importorskip("httpx", reason="Starlette's TestClient needs httpx: pip install httpx")

with warnings.catch_warnings():  # Starlette >= 1.1 would have httpx2 in its place
    warnings.simplefilter("ignore", DeprecationWarning)
    warnings.simplefilter("ignore", UserWarning)
    from starlette.testclient import TestClient  # noqa: E402

from cvtsim.app.server import STATIC, create_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PAGE_FILES = ("app.js", "app.css", "vendor/uPlot.iife.min.js", "vendor/uPlot.min.css")


def test_the_page_and_its_files_come_from_the_server_alone():
    with TestClient(create_app()) as client:
        page = client.get("/")
        assert page.status_code == 200 and "text/html" in page.headers["content-type"]
        for name in PAGE_FILES:
            assert f"/static/{name}" in page.text, name
            assert client.get(f"/static/{name}").status_code == 200, name
        assert client.get("/favicon.ico").status_code == 204
    # Every address the page, its script and styles name is the server's own.
    for path in STATIC.glob("*.*"):
        text = path.read_text(encoding="utf-8")
        assert not re.search(r"\b(https?:)?//[a-z0-9]", text, re.IGNORECASE), path.name
        assert "@import" not in text and "url(" not in text, path.name


def test_the_vendored_library_is_upLot_with_its_licence():
    head = (STATIC / "vendor" / "uPlot.iife.min.js").read_text(encoding="utf-8")[:80]
    assert "uPlot (v1.6.32)" in head
    assert "MIT License" in (STATIC / "vendor" / "LICENSE").read_text(encoding="utf-8")


def test_the_page_files_are_package_data():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["cvtsim"]
    package = STATIC.parents[1]
    declared = {p for pattern in patterns for p in package.glob(pattern)}
    shipped = {p for p in STATIC.rglob("*") if p.is_file()}
    assert shipped and shipped <= declared, sorted(str(p) for p in shipped - declared)
