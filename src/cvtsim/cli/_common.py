"""What the ``cvtsim`` commands share: :class:`CliError` (a user error in one
line, exit status 2), the options (:func:`vehicle_argument`,
:func:`ratio_option`, :func:`csv_options`, ...), :class:`QuantityParam`,
loading the vehicle (:func:`load`), the checks of the files a command writes,
printing and writing a result (:func:`emit`) and the progress bar.

Light to import (click only): the rest of cvtsim is imported inside the
helpers that use it."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys

import click

#: Exit status of every user error (as click's usage errors).
EXIT_USER_ERROR = 2

#: The solvers ``--solver`` offers and the default, as
#: :data:`cvtsim.simulate.SOLVERS` and :func:`cvtsim.simulate.default_solver`
#: (a test holds them equal); written here so that the options can be built
#: without importing the solvers.
SOLVER_NAMES = ("exact", "stepping")
DEFAULT_SOLVER = "exact"


class CliError(click.ClickException):
    """A user error found by the command line itself (an option's value, a
    file that exists). The message is one line naming the option, the value
    and what is allowed."""

    exit_code = EXIT_USER_ERROR


# -- options and loading ------------------------------------------------------

class QuantityParam(click.ParamType):
    """An option value of a kind of quantity (see :data:`cvtsim.units.KINDS`):
    a plain number in the kind's SI unit, or a number with a unit ("150 ft").
    Converted to a float; must be finite and greater than zero."""

    def __init__(self, kind: str):
        self.kind = kind
        self.name = kind.replace("_", " ")

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        from cvtsim.errors import UnitError  # noqa: PLC0415
        from cvtsim.units import KINDS, parse_quantity  # noqa: PLC0415

        option = option_name(param)
        try:
            number = parse_quantity(value, self.kind, option)
        except UnitError as error:
            raise CliError(f"{option} = {value}: {error.allowed}") from None
        if not number > 0:
            raise CliError(f"{option} = {value}: must be greater than zero "
                           f"({KINDS[self.kind].description})")
        return number


def option_name(param) -> str:
    """The longest spelling of an option (``--dt``), for messages."""
    if param is None:
        return "value"
    opts = getattr(param, "opts", None) or [param.name]
    return max(opts, key=len)


def vehicle_argument(command):
    """The optional VEHICLE argument: a vehicle file; default the packaged
    reference vehicle."""
    return click.argument("vehicle", required=False, metavar="[VEHICLE]")(command)


def json_option(command):
    """``--json``: print one JSON object instead of the readable text."""
    return click.option(
        "--json", "as_json", is_flag=True, help="Print one JSON object instead of text."
    )(command)


def ratio_option(command):
    """``--ratio``: the gearbox ratio, instead of the file's."""
    return click.option(
        "--ratio", type=QuantityParam("ratio"), default=None, metavar="R",
        help="Gearbox ratio N_gearbox (default: the file's driveline.gearbox_ratio).",
    )(command)


def run_settings_options(command):
    """``--distance`` and ``--dt``, overriding the file's [run] section."""
    command = click.option(
        "--dt", "time_step", type=QuantityParam("time"), default=None, metavar="DT",
        help="Time step of the stepping solver, e.g. '0.5 ms' or 0.0005 (s) "
             "(default: the file's run.time_step).",
    )(command)
    return click.option(
        "--distance", type=QuantityParam("length"), default=None, metavar="D",
        help="Length of the run, e.g. '150 ft' or 45.72 (m) (default: the file's run.distance).",
    )(command)


def csv_options(help_text: str):
    """``--csv FILE`` (what it writes: ``help_text``) and ``--force`` to
    overwrite it; check with :func:`check_new_file`, write with :func:`emit`."""
    def decorate(command):
        command = click.option("--force", is_flag=True,
                               help="Overwrite the --csv file if it exists.")(command)
        return click.option("--csv", "csv_path", metavar="FILE", default=None,
                            help=help_text + " '-' prints it instead of the text.")(command)
    return decorate


def solver_option(command):
    """``--solver``: one of :data:`cvtsim.simulate.SOLVERS`."""
    return click.option(
        "--solver", type=click.Choice(SOLVER_NAMES), default=None,
        help=f"How to integrate the run (default: {DEFAULT_SOLVER}).",
    )(command)


def set_option(command):
    """``--set KEY=VALUE``, repeatable: any input of the vehicle file (or of
    its [run] section) set for this command, the value as the file writes it."""
    return click.option(
        "--set", "sets", multiple=True, metavar="KEY=VALUE",
        help="Set any input of the vehicle file (or its name), e.g. --set shift_speed=3400 or "
             "--set 'mass=250 kg' (a plain number in SI/rpm, or a value with a unit); "
             "repeatable.",
    )(command)


def key_value(text: str, option: str, allowed: str) -> tuple[str, str]:
    """``KEY=VALUE`` of an option such as ``--set``, each side stripped;
    refused in one line (``allowed``: the forms it takes) if either is empty."""
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key or not value:
        raise CliError(f"{option} = {text}: must be {allowed}")
    return key, value


#: The ``--set`` key that names the vehicle (the vehicle file's ``name``):
#: not an input, so set apart from the others (:func:`set_name`).
NAME_KEY = "name"


def parse_sets(sets) -> dict:
    """``--set`` pairs as ``{field: value}``, each value read as the vehicle
    file reads it (:func:`cvtsim.io.vehiclefile.parse_input`); the vehicle's
    name (:data:`NAME_KEY`) is not among them (see :func:`set_name`)."""
    from cvtsim.io.vehiclefile import parse_input  # noqa: PLC0415

    out = {}
    for key, value in _set_pairs(sets):
        if key != NAME_KEY:
            out[key] = parse_input(key, value)
    return out


def set_name(sets) -> str | None:
    """The vehicle's name that ``--set name=...`` gives (the last one), or None."""
    names = [value for key, value in _set_pairs(sets) if key == NAME_KEY]
    return names[-1] if names else None


def _set_pairs(sets):
    return [key_value(text, "--set", "KEY=VALUE, e.g. shift_speed=3400 or 'tyre_radius=11 in'")
            for text in sets or ()]


def load(vehicle_path: str | None, ratio: float | None = None, sets=None):
    """The vehicle file (None: the reference vehicle), with ``--set`` and
    ``--ratio`` applied: a :class:`~cvtsim.io.vehiclefile.LoadedVehicle`."""
    from cvtsim.io.vehiclefile import load_vehicle  # noqa: PLC0415

    overrides = parse_sets(sets)
    if ratio is not None:
        overrides["gearbox_ratio"] = ratio
    loaded = load_vehicle(vehicle_path, overrides=overrides or None)
    name = set_name(sets)
    return loaded if name is None else loaded._replace(name=name)


#: Which option sets which RunSettings field, and its kind, for messages.
RUN_OPTIONS = {"distance": ("--distance", "length"), "time_step": ("--dt", "time")}


def apply_run_options(settings, **options):
    """``settings`` (a :class:`~cvtsim.params.vehicle.RunSettings`) with the options
    that were given (None: keep the file's)."""
    from cvtsim.errors import ParameterError  # noqa: PLC0415
    from cvtsim.units import KINDS  # noqa: PLC0415

    changes = {k: v for k, v in options.items() if v is not None}
    try:
        return dataclasses.replace(settings, **changes)
    except ParameterError as error:
        option, kind = RUN_OPTIONS.get(error.field, (error.field, "time"))
        value = changes.get(error.field, error.value)
        raise CliError(f"{option} = {value:g} {KINDS[kind].symbol}: {error.allowed}") from None


def check_solver(solver: str | None) -> str:
    """The solver to use (``--solver`` is a choice, so any given is known)."""
    return DEFAULT_SOLVER if solver is None else solver


def stdin_is_terminal() -> bool:
    return sys.stdin is not None and sys.stdin.isatty()


#: The word that names the packaged vehicle among a command's files.
REFERENCE_WORD = "reference"


#: ``--csv -``: the CSV goes to standard output instead of a file.
STDOUT = "-"


def check_new_file(path: str, force: bool, option: str) -> None:
    """Refuse to overwrite ``path`` unless ``force`` or the user agrees (asked
    only when stdin is a terminal). ``-`` is standard output."""
    if path == STDOUT:
        return
    if path == "":
        raise CliError(f"{option} = '': give a file name (or - for standard output)")
    if os.path.isdir(path):
        raise CliError(f"{option} = {path}: is a directory; give a file name")
    if force or not os.path.exists(path):
        return
    if stdin_is_terminal():
        if click.confirm(f"{path} exists. Overwrite it?", default=False, err=True):
            return
        raise CliError(f"{option} = {path}: file exists and was not overwritten")
    raise CliError(f"{option} = {path}: file exists; use --force to overwrite it")


def check_csv(csv_path: str | None, force: bool, as_json: bool) -> None:
    """``--csv``, before any work: a new file (or ``--force``), or ``-`` for
    standard output, which ``--json`` cannot share."""
    if csv_path is None:
        return
    if csv_path == STDOUT and as_json:
        raise CliError("--csv = -: --json prints to standard output too; choose one")
    check_new_file(csv_path, force, "--csv")


def write_text(path: str, text: str, option: str) -> None:
    """Write ``text`` to ``path`` (already checked: replaced if it exists),
    whole or not at all; an OS error becomes a :class:`CliError`."""
    from cvtsim.io.files import write_new_file  # noqa: PLC0415

    try:
        write_new_file(path, text, overwrite=True)
    except OSError as error:
        raise CliError(f"{option} = {path}: cannot write ({error.strerror or error})") from None


def emit(result, as_json: bool, text, csv_path: str | None, what: str) -> None:
    """Print a result as JSON or as ``text()``, and write its CSV to
    ``csv_path`` (already checked with :func:`check_new_file`) if given;
    ``--csv -`` prints the CSV alone instead."""
    if csv_path == STDOUT:
        click.echo(result.to_csv(), nl=False)
        return
    if csv_path is not None:
        write_text(csv_path, result.to_csv(), "--csv")
    if as_json:
        click.echo(result.to_json())
        return
    click.echo(text())
    if csv_path is not None:
        click.echo(f"\n{what} written to {csv_path}")


def echo_json(data) -> None:
    """Print one JSON object (no NaN: JSON has none)."""
    click.echo(json.dumps(data, indent=2, allow_nan=False))



def fixed(value, decimals: int) -> str:
    """A table cell with a fixed number of decimals, so that a column's digits
    line up ("-" where there is no value)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{decimals}f}"


def parse_ratios_option(text: str, option: str = "--ratios"):
    from cvtsim.analysis.ratios import parse_ratios  # noqa: PLC0415
    from cvtsim.errors import ParameterError  # noqa: PLC0415

    try:
        return parse_ratios(text)
    except ParameterError as error:
        raise CliError(f"{option} = {text}: {error.allowed}") from None


class _Bar:
    """A click progress bar on stderr, shown only when stderr is a terminal
    (``is_shown``); otherwise it does nothing."""

    def __init__(self, length: int, label: str, shown: bool):
        self.is_shown = shown
        self.pos = 0
        self._bar = (click.progressbar(length=length, label=label, file=sys.stderr)
                     if shown else None)

    @property
    def length(self) -> int:
        return self._bar.length if self._bar else 0

    @length.setter
    def length(self, value: int) -> None:
        if self._bar:
            self._bar.length = value

    def update(self, steps: int) -> None:
        self.pos += steps
        if self._bar and steps:
            self._bar.update(steps)

    def __enter__(self):
        if self._bar:
            self._bar.__enter__()
        return self

    def finish(self) -> None:
        """Show the bar full: the work is done (its length was an estimate)."""
        if self._bar:
            self._bar.length = max(self.pos, 1)
            self._bar.update(max(self.pos, 1) - self._bar.pos)

    def __exit__(self, *exc):
        if self._bar:
            return self._bar.__exit__(*exc)
        return None


def progress_bar(length: int, label: str, enabled: bool = True) -> _Bar:
    """A progress bar on stderr (shown only where stderr is a terminal) for
    the commands that take seconds; ``update`` it as the work goes."""
    return _Bar(length, label, enabled and sys.stderr is not None and sys.stderr.isatty())
