"""Vehicle files for the tests: the packaged reference file's text, edited
variants of it written to a folder, and the one-line error a bad file gives."""

import re
from importlib import resources

import pytest

from cvtsim.errors import VehicleFileError
from cvtsim.io.vehiclefile import load_vehicle

REFERENCE_TEXT = resources.files("cvtsim").joinpath("data", "reference.toml").read_text()


def variant(tmp_path, *edits, append="", name="car.toml"):
    """The reference file with lines ``key = ...`` replaced: each edit is
    (key, new line or "" to delete)."""
    text = REFERENCE_TEXT
    for key, line in edits:
        text, n = re.subn(rf"^{re.escape(key)}\s*=.*$", line, text, count=1, flags=re.M)
        assert n == 1, key
    path = tmp_path / name
    path.write_text(text + append)
    return path


def with_table(tmp_path, table: str, keep_polynomial=False, name="car.toml"):
    edits = [] if keep_polynomial else [("torque_polynomial", "")]
    text = REFERENCE_TEXT
    for key, line in edits:
        text = re.sub(rf"^{key}\s*=.*$", line, text, flags=re.M)
    text = text.replace("[cvt]", f"[engine.torque_table]\n{table}\n\n[cvt]", 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def error_of(path) -> VehicleFileError:
    with pytest.raises(VehicleFileError) as caught:
        load_vehicle(path)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    return caught.value
