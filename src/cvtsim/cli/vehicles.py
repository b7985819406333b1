"""The built-in vehicles on the command line: ``cvtsim vehicles`` lists them,
``cvtsim init`` starts a vehicle file from one. Registered on the ``cvtsim``
group by :func:`register`."""

from __future__ import annotations

import json
import os
import re

import click

from cvtsim.cli._common import STDOUT, CliError
from cvtsim.io import builtins
from cvtsim.io.files import write_new_file

#: The line of a packaged file that names its vehicle.
_NAME_LINE = re.compile(r'^name = ".*"[^\n]*$', re.MULTILINE)


@click.command("vehicles")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
def vehicles_command(as_json):
    """List the built-in vehicles: the name to give in place of a vehicle
    file, and what each one is.

    \b
    Examples:
      cvtsim vehicles
      cvtsim run baja2025
      cvtsim init my_car.toml --from baja2025
    """
    described = builtins.descriptions()
    if as_json:
        rows = [{"name": name, "description": text, "default": name == builtins.DEFAULT}
                for name, text in described.items()]
        click.echo(json.dumps({"vehicles": rows}, indent=2))
        return
    width = max(len(name) for name in described)
    for name, text in described.items():
        mark = " (default)" if name == builtins.DEFAULT else ""
        click.echo(f"{name:<{width}}  {text}{mark}")


@click.command("init")
@click.argument("path", metavar="NAME.toml")
@click.option("--from", "builtin", default=builtins.DEFAULT, show_default=True,
              metavar="BUILTIN", help="The built-in vehicle to start from (see cvtsim vehicles).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
def init_command(path, builtin, as_json):
    """Write a starter vehicle file NAME.toml: a copy of a built-in vehicle's
    file, every value with its source in a comment, to edit for your car.
    An existing file is never overwritten.

    \b
    Examples:
      cvtsim init my_car.toml
      cvtsim init my_car.toml --from baja2025
      cvtsim run my_car.toml
    """
    if not builtins.is_builtin(builtin):
        raise CliError(f"--from = {builtin}: not a built-in vehicle; the built-ins are "
                       f"{', '.join(builtins.BUILTINS)} (cvtsim vehicles)")
    if path == "":
        raise CliError("NAME.toml = '': give a file name")
    if path == STDOUT:
        raise CliError(f"NAME.toml = {path}: cvtsim init writes a file, not to standard "
                       "output; give a file name (cvtsim vehicle --toml prints a vehicle file)")
    if os.path.isdir(path):
        raise CliError(f"NAME.toml = {path}: is a folder; give a file name")
    if os.path.lexists(path):
        raise CliError(f"NAME.toml = {path}: file exists; cvtsim init never overwrites a "
                       "file: choose another name")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise CliError(f"NAME.toml = {path}: the folder {folder} does not exist")
    text = starter_text(builtin, _stem(path))
    try:
        write_new_file(path, text)
    except FileExistsError:
        raise CliError(f"NAME.toml = {path}: file exists; cvtsim init never overwrites a "
                       "file: choose another name") from None
    except OSError as error:
        raise CliError(f"NAME.toml = {path}: cannot write ({error.strerror or error})") from None
    if as_json:
        click.echo(json.dumps({"written": path, "from": builtin}, indent=2))
    else:
        click.echo(f"{path} written, from the built-in vehicle {builtin}; edit it, then: "
                   f"cvtsim run {path}")


def _stem(path: str) -> str:
    base = os.path.basename(path)
    stem = base[:-5] if base.lower().endswith(".toml") else base
    return stem or base


def starter_text(builtin: str, name: str) -> str:
    """The packaged file of ``builtin`` with a header saying where it comes
    from, and its ``name`` line naming the new vehicle ``name``."""
    text = builtins.read_bytes(builtin).decode("utf-8")
    header = (f"# A vehicle file started by `cvtsim init` from the built-in vehicle "
              f"'{builtin}'.\n"
              "# Change each value to your car's and its comment to your value's source;\n"
              "# the comments below are the built-in's. Check it with `cvtsim vehicle "
              "FILE`.\n#\n")
    line = f"name = {json.dumps(name, ensure_ascii=False)}  # labels reports and comparisons"
    text, count = _NAME_LINE.subn(lambda _: line, text, count=1)
    if count == 0:
        text = f"{line}\n\n{text}"
    return header + text


def register(group: click.Group) -> None:
    """Add ``vehicles`` and ``init`` to the ``cvtsim`` command group."""
    group.add_command(vehicles_command)
    group.add_command(init_command)
