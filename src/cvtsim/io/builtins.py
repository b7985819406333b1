"""The vehicles packaged with cvtsim, by name.

Wherever a vehicle file is taken, a built-in's name may stand instead:
``cvtsim run baja2025``, ``load_vehicle("reference")``. A name is a plain
string equal to one of :data:`BUILTINS`' keys; to read a file that happens to
be called so, give its path (``./baja2025``).

>>> sorted(builtin_vehicles())
['baja2025', 'reference']
>>> is_builtin("baja2025"), is_builtin("baja2025.toml")
(True, False)
"""

from __future__ import annotations

from importlib import resources
from typing import NamedTuple


class Builtin(NamedTuple):
    """A packaged vehicle: its file in ``cvtsim/data`` and one line about it."""

    file: str
    description: str


#: The built-in vehicles; the first is the default of every command.
BUILTINS: dict[str, Builtin] = {
    "reference": Builtin(
        "reference.toml",
        "the paper's car (Verulkar et al. 2018): Briggs & Stratton M19, Gaged GX9 CVT, "
        "227 kg; two inputs calibrated to the paper's results"),
    "baja2025": Builtin(
        "baja2025.toml",
        "a modern Baja car: Kohler CH440 (Baja SAE chart), 3.9-0.9 CVT, 275 kg measured "
        "chassis, typical inertias"),
}

#: The built-in read when no vehicle is named.
DEFAULT = "reference"


def builtin_vehicles() -> dict:
    """Each built-in's name and its packaged file (a path-like object)."""
    return {name: resources.files("cvtsim").joinpath("data", b.file)
            for name, b in BUILTINS.items()}


def descriptions() -> dict[str, str]:
    """Each built-in's name and its one-line description."""
    return {name: b.description for name, b in BUILTINS.items()}


def is_builtin(name) -> bool:
    """Whether ``name`` (a plain string, not a path object) names a built-in."""
    return isinstance(name, str) and name in BUILTINS


def source(name: str) -> str:
    """How messages show a built-in's file: ``cvtsim/data/<file>``."""
    return f"cvtsim/data/{BUILTINS[name].file}"


def read_bytes(name: str) -> bytes:
    """The packaged TOML text of a built-in, as bytes."""
    return builtin_vehicles()[name].read_bytes()
