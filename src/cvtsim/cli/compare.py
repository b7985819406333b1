"""``cvtsim compare``: vehicles side by side, each at its own optima. Registered
on the ``cvtsim`` group by :func:`register`."""

from __future__ import annotations

import os

import click

from cvtsim.cli._common import (
    REFERENCE_WORD,
    CliError,
    check_csv,
    check_solver,
    csv_options,
    emit,
    json_option,
    load,
    ratio_option,
    set_option,
    solver_option,
)


@click.command("compare")
@click.argument("vehicles", nargs=-1, required=True, metavar="VEHICLE...")
@ratio_option
@solver_option
@csv_options("Write one row a vehicle and ratio to FILE.")
@json_option
@set_option
def compare_command(vehicles, sets, ratio, solver, csv_path, force, as_json):
    """Run each vehicle at its own traction-limited ratio, at its least-time
    ratio and at --ratio (each file's own gearbox_ratio without it), and print
    them side by side: the inputs that differ, with their units, and what they
    did to the results. A built-in's name ('reference', 'baja2025') stands for
    that car.

    \b
    Examples:
      cvtsim compare reference my_car.toml
      cvtsim compare old.toml new.toml --ratio 8 --json
    """
    from cvtsim.analysis.compare import compare  # noqa: PLC0415

    solver = check_solver(solver)
    if len(vehicles) < 2:
        raise CliError(f"VEHICLE... = {' '.join(vehicles)}: compare needs two or more "
                       "vehicles (e.g. cvtsim compare reference my_car.toml); "
                       "cvtsim optimize shows one")
    entries = []
    seen = {}  # resolved path (or the reference word) -> as given
    for path in vehicles:
        key = path if path == REFERENCE_WORD else os.path.realpath(path)
        if key in seen:
            same = "" if seen[key] == path else f" (the same file as {seen[key]})"
            raise CliError(f"VEHICLE = {path}: given twice{same}; compare different vehicles")
        seen[key] = path
        loaded = load(None if path == REFERENCE_WORD else path, sets=sets)
        label = loaded.name
        if any(label == e[0] for e in entries):
            label = path  # two files with the same name = ...: tell them apart by path
        entries.append((label, loaded.vehicle, loaded.settings))
    check_csv(csv_path, force, as_json)
    result = compare(entries, gearbox_ratio=ratio, solver=solver)
    emit(result, as_json, result.text_table, csv_path, "comparison")


def register(group: click.Group) -> None:
    """Add ``compare`` to the ``cvtsim`` command group."""
    group.add_command(compare_command)
