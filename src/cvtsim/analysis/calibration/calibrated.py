"""The calibrated vehicle file: the vehicle file with the fitted inputs'
values in place of its own, each with its standard error, written whole or
not at all."""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources
from pathlib import Path

from cvtsim.analysis.calibration.fitting import FitResult
from cvtsim.errors import FitError
from cvtsim.io.files import write_new_file
from cvtsim.io.partsfile import written_out
from cvtsim.io.vehiclefile import FIELD_SECTION, field_location, field_unit, parse_vehicle
from cvtsim.io.vehiclelines import SECTION, set_key


def calibrated_vehicle_text(result: FitResult, source_text: str, source_name: str) -> str:
    """The vehicle file ``source_text`` with the fitted inputs' values
    replaced (or added to their section), each with a comment giving its
    standard error and the value it replaced, a header naming the logs, and
    ", calibrated" after its ``name``."""
    lines = written_out(source_text.splitlines(), result.free)  # a part's catalogue entry
    header = [
        f"# Calibrated with cvtsim fit: {', '.join(result.free)} fitted to the log(s) "
        f"{', '.join(result.sources)}",
        f"# (RMS speed error {_fmt(result.rms_speed_error)} m/s over {result.samples} samples); "
        f"the other inputs are those of {source_name}.",
        "",
    ]
    for name, value, se in zip(result.free, result.values, result.standard_errors):
        section = FIELD_SECTION.get(name) or field_location(name).rsplit(".", 1)[0]
        number = f"{value:.9g}"
        comment = f"# fitted, standard error {se:.3g} {field_unit(name)}"
        unwritable = set_key(lines, section, name, number, comment)
        if unwritable is not None:
            raise FitError(name, unwritable.strip(), f"cannot rewrite this line of {source_name}")
    for k, line in enumerate(lines):
        if SECTION.match(line):
            break
        m = re.match(r'^(\s*name\s*=\s*)"([^"\\]*)"(.*)$', line)
        if m and not m.group(2).endswith(", calibrated"):
            lines[k] = f'{m.group(1)}"{m.group(2)}, calibrated"{m.group(3)}'
    text = "\n".join(header + lines) + "\n"
    # The file must read back to the fitted values.
    loaded = parse_vehicle(tomllib.loads(text), source="calibrated vehicle")
    for name, value in zip(result.free, result.values):
        got = loaded.vehicle.input_value(name)
        if not math.isclose(got, value, rel_tol=1e-8, abs_tol=1e-12):  # pragma: no cover
            raise FitError(name, got, f"the calibrated file does not read back to {value:.9g}")
    return text


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def write_calibrated_vehicle(result: FitResult, path, vehicle_path=None, *, force: bool = False) -> None:
    """Write the calibrated vehicle file to ``path``: the vehicle file
    ``vehicle_path`` (None: the packaged reference) with the fitted values.
    Never over an existing file unless ``force``; written whole or not at all."""
    path = Path(path)
    if path.is_dir():
        raise FitError("out", str(path), "is a directory; give a file name")
    if path.exists() and not force:
        raise FitError("out", str(path), "file exists; use --force (force=True) to overwrite it")
    if vehicle_path is None:
        source_text = resources.files("cvtsim").joinpath("data", "reference.toml").read_text("utf-8")
        source_name = "the reference vehicle"
    else:
        source_text = Path(vehicle_path).read_text(encoding="utf-8")
        source_name = str(vehicle_path)
    write_new_file(path, calibrated_vehicle_text(result, source_text, source_name), overwrite=force)
