"""The ``cvtsim`` command: a thin shell over the Python API.

Commands are registered on the :func:`cli` group. To add one, write a
function with ``@cli.command()``, take the vehicle with
:func:`vehicle_argument`, load it with :func:`load`, and let errors rise:
:func:`main` turns every user error (:class:`VehicleFileError`,
:class:`ParameterError`, a bad option, :class:`CliError`) into one line on
stderr, ``cvtsim: error: ...``, and exit status 2.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import warnings

import click

from cvtsim import __version__

# The rest of cvtsim (numpy, scipy, matplotlib, pint behind it) is imported
# inside the commands, each only what it uses, so that ``cvtsim --help``
# answers at once and ``cvtsim run`` never loads matplotlib
# (benchmarks/bench_startup.py times it).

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


# -- entry point --------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``) and
    return the exit status: 0 on success, 2 on a user error."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning(warnings.showwarning)
        return _main(argv)


def _show_warning(default):
    """cvtsim's warnings as one line, ``cvtsim: warning: ...``; others as Python shows them."""
    def show(message, category, filename, lineno, file=None, line=None):
        from cvtsim.params.vehicle import CvtsimWarning  # noqa: PLC0415  (only when warning)

        if issubclass(category, CvtsimWarning):
            click.echo(f"cvtsim: warning: {' '.join(str(message).split())}", err=True)
        else:
            default(message, category, filename, lineno, file, line)
    return show


def _main(argv):
    try:
        result = cli.main(args=argv, prog_name="cvtsim", standalone_mode=False)
    except _NO_ARGS_IS_HELP as error:  # plain "cvtsim": its help
        click.echo(error.ctx.get_help() if error.ctx else error.format_message())
        return 0
    except click.ClickException as error:
        return _fail(error.format_message(), error.exit_code)
    except click.Abort:
        click.echo("cvtsim: aborted", err=True)
        return 1
    except ValueError as error:  # ParameterError and VehicleFileError are ValueErrors
        if _is_user_error(error):
            return _fail(str(error))
        raise
    return result if isinstance(result, int) else 0


def _is_user_error(error: BaseException) -> bool:
    """Whether ``error`` is cvtsim's report of bad input (imported here, not at
    start-up: whoever raised it has loaded these modules already)."""
    from cvtsim.params.vehicle import ParameterError  # noqa: PLC0415
    from cvtsim.io.vehiclefile import VehicleFileError  # noqa: PLC0415

    return isinstance(error, (ParameterError, VehicleFileError))


# click >= 8.2 raises this for a group called without a command; 8.1 prints
# the help itself.
_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


def _fail(message: str, status: int = EXIT_USER_ERROR) -> int:
    click.echo(f"cvtsim: error: {' '.join(str(message).split())}", err=True)
    return status


# -- shared option and loading helpers ----------------------------------------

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
        from cvtsim.units import KINDS, UnitError, parse_quantity  # noqa: PLC0415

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
        help="Set any input of the vehicle file, e.g. --set shift_speed=3400 or "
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


def parse_sets(sets) -> dict:
    """``--set`` pairs as ``{field: value}``, each value read as the vehicle
    file reads it (:func:`cvtsim.io.vehiclefile.parse_input`)."""
    from cvtsim.io.vehiclefile import parse_input  # noqa: PLC0415

    out = {}
    for text in sets or ():
        key, value = key_value(text, "--set", "KEY=VALUE, e.g. shift_speed=3400 or "
                               "'tyre_radius=11 in'")
        out[key] = parse_input(key, value)
    return out


def load(vehicle_path: str | None, ratio: float | None = None, sets=None):
    """The vehicle file (None: the reference vehicle), with ``--set`` and
    ``--ratio`` applied: a :class:`~cvtsim.io.vehiclefile.LoadedVehicle`."""
    from cvtsim.io.vehiclefile import load_vehicle  # noqa: PLC0415

    overrides = parse_sets(sets)
    if ratio is not None:
        overrides["gearbox_ratio"] = ratio
    return load_vehicle(vehicle_path, overrides=overrides or None)


#: Which option sets which RunSettings field, and its kind, for messages.
RUN_OPTIONS = {"distance": ("--distance", "length"), "time_step": ("--dt", "time")}


def apply_run_options(settings, **options):
    """``settings`` (a :class:`~cvtsim.params.vehicle.RunSettings`) with the options
    that were given (None: keep the file's)."""
    from cvtsim.units import KINDS  # noqa: PLC0415
    from cvtsim.params.vehicle import ParameterError  # noqa: PLC0415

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


def _stdin_is_terminal() -> bool:
    return sys.stdin is not None and sys.stdin.isatty()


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
    if _stdin_is_terminal():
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
    from cvtsim.results.run import write_new_file  # noqa: PLC0415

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


# -- formatting ---------------------------------------------------------------

def _fixed(value, decimals: int) -> str:
    """A table cell with a fixed number of decimals, so that a column's digits
    line up ("-" where there is no value)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{decimals}f}"


def _speed(value) -> str:
    if value is None:
        return "-"
    return f"{value:.3f} m/s ({value * 3.6:.2f} km/h, {value / 0.44704:.2f} mph)"


def format_run(result, name: str) -> str:
    """The readable summary of a :class:`~cvtsim.results.run.RunResult`."""
    settings = result.settings
    step = f", time step {settings.time_step * 1000:g} ms" if result.solver == "stepping" else ""
    lines = [
        f"{name}",
        f"gearbox ratio {result.gearbox_ratio:g}, {result.solver} solver{step}, "
        f"distance {settings.distance:.2f} m ({settings.distance / 0.3048:.1f} ft)",
        "",
    ]
    if not result.completed:
        lines += [f"status: {result.status}: {result.message}", ""]
    if result.traversal_time is not None:
        lines.append(f"traversal time      {result.traversal_time:.4f} s")
    else:
        lines.append("traversal time      - (the distance is not covered)")
    lines.append(f"speed at distance   {_speed(result.speed_at_distance)}")
    if result.top_speed_limit == "none":
        lines.append("top speed           - (the car does not move)")
    else:
        limit = {"governor": "governor-limited", "resistance": "resistance-limited",
                 "phase_boundary": "held at a phase boundary"}.get(
            result.top_speed_limit, result.top_speed_limit)
        lines.append(f"top speed           {_speed(result.top_speed)}, {limit}")
        if result.time_to_top_speed is not None:
            lines.append(f"  reached after     {result.time_to_top_speed:.4f} s and "
                         f"{result.distance_to_top_speed:.3f} m")
        else:
            lines.append("  reached after     - (only approached)")
    if result.wheel_slip:
        first = result.slips[0] if result.slips else None
        where = (f", first at {first.start_time:.4f} s ({first.start_distance:.3f} m)"
                 if first else "")
        lines.append(f"wheel slip          yes: {result.slip_time:.4f} s in "
                     f"{len(result.slips)} interval(s){where}")
    else:
        lines.append("wheel slip          no")
    if result.phases:
        lines += ["", f"{'phase':<11} {'start [s]':>10} {'end [s]':>10} "
                      f"{'start [m/s]':>12} {'end [m/s]':>10} {'end [m]':>9}"]
        for p in result.phases:
            lines.append(f"{p.name:<11} {p.start_time:>10.4f} {p.end_time:>10.4f} "
                         f"{p.start_speed:>12.4f} {p.end_speed:>10.4f} {p.end_distance:>9.3f}")
    return "\n".join(lines)


def format_estimate(estimate, name: str) -> str:
    """The readable form of an :class:`~cvtsim.analysis.estimate.AnalyticEstimate`."""
    e = estimate
    return "\n".join([
        f"{name}",
        f"analytic ratio (eq 8)        {e.analytic_ratio:.4f}",
        "",
        "inputs:",
        f"  static_friction            {e.static_friction:g}",
        f"  rear_axle_load (eq 4)      {e.rear_axle_load:.6g} N",
        f"  available_tractive_force   {e.available_tractive_force:.6g} N (eq 5)",
        f"  tyre_radius                {e.tyre_radius:.6g} m",
        f"  engine_torque              {e.engine_torque:.6g} N m at {e.engine_speed:g} rpm",
        f"  efficiency                 {e.efficiency:.6g}",
        f"  overall_ratio (eq 7)       {e.overall_ratio:.6g}",
        f"  cvt_ratio (low)            {e.cvt_ratio:g}",
        f"  final_drive_ratio          {e.final_drive_ratio:g}",
    ])


def vehicle_dict(loaded) -> dict:
    """Name, every vehicle input and the run settings, SI (engine speeds ``_rpm``)."""
    return {
        "name": loaded.name,
        **loaded.vehicle.to_dict(),
        **dataclasses.asdict(loaded.settings),
    }


def format_vehicle(loaded) -> str:
    """The resolved vehicle, by section of the vehicle file, in SI."""
    from cvtsim.units import KINDS  # noqa: PLC0415
    from cvtsim.params.vehicle import ENGINE_SPEED_FIELDS  # noqa: PLC0415
    from cvtsim.io.vehiclefile import SCHEMA  # noqa: PLC0415

    values = vehicle_dict(loaded)
    lines = [loaded.name]
    width = max(len(k) for keys in SCHEMA.values() for k in keys) + 5
    for section, keys in SCHEMA.items():
        lines += ["", f"[{section}]"]
        for key, kind in keys.items():
            field = key + "_rpm" if key in ENGINE_SPEED_FIELDS else key
            if field not in values:
                continue  # torque_table: the file's, already fitted into torque_polynomial
            value = values[field]
            if isinstance(value, list):
                shown = "[" + ", ".join(f"{c:.6g}" for c in value) + "]  (N m vs rpm)"
            elif isinstance(value, str):  # a choice of reading
                shown = value
            else:
                symbol = KINDS[kind].symbol
                shown = f"{value:.6g} {symbol}".rstrip()
            lines.append(f"{key:<{width}}{shown}")
    return "\n".join(lines)


def format_vehicle_toml(loaded) -> str:
    """The resolved vehicle as a vehicle file (TOML) that loads back to the
    same vehicle and run settings: plain numbers in SI (engine speeds in rpm,
    angles in rad), each with its unit in a comment."""
    from cvtsim.params.vehicle import ENGINE_SPEED_FIELDS  # noqa: PLC0415
    from cvtsim.io.vehiclefile import SCHEMA, field_unit  # noqa: PLC0415

    values = vehicle_dict(loaded)
    lines = ["# The resolved vehicle (cvtsim vehicle --toml): every input as a plain number",
             "# in SI (engine speeds in rpm, angles in rad); a vehicle file as it stands.",
             "", f"name = {json.dumps(loaded.name)}"]
    for section, keys in SCHEMA.items():
        lines += ["", f"[{section}]"]
        for key in keys:
            field = key + "_rpm" if key in ENGINE_SPEED_FIELDS else key
            if field not in values:
                continue  # torque_table: the file's, already fitted into torque_polynomial
            value = values[field]
            if isinstance(value, list):
                shown = "[" + ", ".join(repr(float(c)) for c in value) + "]"
            elif isinstance(value, str):  # a choice of reading
                shown = json.dumps(value)
            else:
                shown = repr(float(value))  # repr: the exact float, valid TOML
            unit = field_unit(key)
            lines.append(f"{key} = {shown}" + ("" if unit == "-" else f"  # {unit}"))
    return "\n".join(lines)


# -- commands -----------------------------------------------------------------

@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="cvtsim")
def cli():
    """Simulate a SAE Baja car's straight-line run with a centrifugal CVT
    (Verulkar et al., IJRASET 6(XI), 2018) and choose its gearbox ratio.

    VEHICLE is a TOML vehicle file; without one, every command uses the
    paper's car, packaged with cvtsim.

    \b
    Examples:
      cvtsim run
      cvtsim run my_car.toml --ratio 7.5 --json
      cvtsim estimate my_car.toml
      cvtsim optimize
      cvtsim sweep --ratios 6:10:0.25
      cvtsim report --out review
      cvtsim compare reference my_car.toml
      cvtsim vehicle --json
    """


@cli.command()
@vehicle_argument
@ratio_option
@run_settings_options
@solver_option
@csv_options("Write the time series to FILE (header: name [unit]).")
@json_option
@set_option
def run(vehicle, sets, ratio, distance, time_step, solver, csv_path, force, as_json):
    """Simulate one straight-line run and print its summary: traversal time,
    speed at the distance, top speed, wheel slip and the CVT phases.

    \b
    Examples:
      cvtsim run
      cvtsim run my_car.toml --ratio 7.5 --distance "150 ft" --dt "0.5 ms"
      cvtsim run --solver stepping --csv run.csv --json
    """
    from cvtsim.simulate import simulate  # noqa: PLC0415

    solver = check_solver(solver)
    loaded = load(vehicle, ratio, sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    check_csv(csv_path, force, as_json)
    result = simulate(loaded.vehicle, None, settings, solver)
    emit(result, as_json, lambda: format_run(result, loaded.name), csv_path, "time series")


@cli.command()
@vehicle_argument
@json_option
@set_option
def estimate(vehicle, sets, as_json):
    """Print the analytical gearbox ratio of eq 8 (the traction limit at the
    end of the clutching phase) and the inputs it used.

    \b
    Examples:
      cvtsim estimate
      cvtsim estimate my_car.toml --json
    """
    from cvtsim.analysis.estimate import analytic_estimate  # noqa: PLC0415

    loaded = load(vehicle, sets=sets)
    result = analytic_estimate(loaded.vehicle)
    if as_json:
        echo_json(result.to_dict())
    else:
        click.echo(format_estimate(result, loaded.name))


@cli.command("vehicle")
@vehicle_argument
@json_option
@click.option("--toml", "as_toml", is_flag=True,
              help="Print a vehicle file (TOML) that loads back to the same vehicle.")
@set_option
def vehicle_command(vehicle, sets, as_json, as_toml):
    """Print the resolved vehicle: every input by its nomenclature name, in SI
    (engine speeds in rpm; in JSON their keys end in _rpm), and the run settings.

    \b
    Examples:
      cvtsim vehicle
      cvtsim vehicle my_car.toml --json
      cvtsim vehicle my_car.toml --toml > resolved.toml
    """
    if as_json and as_toml:
        raise CliError("--toml: --json prints the vehicle too; choose one")
    loaded = load(vehicle, sets=sets)
    if as_json:
        echo_json(vehicle_dict(loaded))
    elif as_toml:
        click.echo(format_vehicle_toml(loaded))
    else:
        click.echo(format_vehicle(loaded))


# -- choosing the ratio (sweep, optimize, report, compare) ----------------------

def _parse_ratios_option(text: str, option: str = "--ratios"):
    from cvtsim.analysis import study  # noqa: PLC0415
    from cvtsim.params.vehicle import ParameterError  # noqa: PLC0415

    try:
        return study.parse_ratios(text)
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


def _progress(length: int, enabled: bool):
    """A progress bar on stderr for work that takes more than a moment; none
    when stderr is not a terminal, for JSON output or for a few runs."""
    if not enabled or length < 20 or not sys.stderr.isatty():
        return None, None
    bar = progress_bar(length, "simulating")
    return bar, lambda count: bar.update(count - bar.pos)


def format_sweep(result, name: str, every_row: bool = True) -> str:
    """One row a gearbox ratio (``every_row`` false: the least-time row only,
    when the rows went to a file)."""
    from cvtsim.params.vehicle import field_info  # noqa: PLC0415

    varied = result.varied()
    heads = "".join(f" {name + ' [' + field_info(name).unit + ']':>{max(12, len(name) + 4)}}"
                    for name in varied)
    lines = [name, f"{len(result)} designs, {result.solver} solver, distance "
             f"{result.settings.distance:.5g} m", "",
             f"{heads.lstrip()}{' ' if heads else ''}"
             f"{'ratio':>8} {'time [s]':>9} {'v_dist [m/s]':>12} {'v_top [m/s]':>11} "
             f"{'t_top [s]':>9} {'s_top [m]':>9} {'slip':>5} {'slip [s]':>8}"]
    best = result.best()
    for k, row in enumerate(result.rows()):
        if not every_row and k != best:
            continue
        mark = "  <- least time" if k == best else ""
        cells = "".join(f" {result.inputs[n][k]:>{max(12, len(n) + 4)}.6g}" for n in varied)
        lines.append(
            f"{cells.lstrip()}{' ' if cells else ''}"
            f"{row['gearbox_ratio']:>8.4f} {_fixed(row['traversal_time'], 4):>9} "
            f"{_fixed(row['speed_at_distance'], 3):>12} {_fixed(row['top_speed'], 3):>11} "
            f"{_fixed(row['time_to_top_speed'], 3):>9} "
            f"{_fixed(row['distance_to_top_speed'], 2):>9} "
            f"{'yes' if row['wheel_slip'] else 'no':>5} {_fixed(row['slip_time'], 3):>8}{mark}")
    stuck = [row["gearbox_ratio"] for row in result.rows() if row.get("status") == "cannot_start"]
    if stuck:
        lines += ["", f"the car cannot start at {len(stuck)} of {len(result)} ratios "
                      f"(from {min(stuck):.4f} to {max(stuck):.4f}; `cvtsim run` at one says why)"]
    return "\n".join(lines)


def parse_vary(texts) -> dict:
    """``--vary KEY=START:STOP:STEP`` (or ``KEY=V1,V2,...``), repeatable, as
    ``{field: values}`` (each value read as the vehicle file reads it)."""
    from cvtsim.analysis import study  # noqa: PLC0415
    from cvtsim.params.vehicle import ParameterError, field_info  # noqa: PLC0415
    from cvtsim.io.vehiclefile import parse_input  # noqa: PLC0415

    out = {}
    for text in texts or ():
        key, spec = key_value(text, "--vary", "KEY=START:STOP:STEP or KEY=V1,V2,..., "
                              "e.g. shift_speed=3200:3800:100")
        info = field_info(key)
        if info.kind in ("coefficients", "choice") or info.owner.__name__ != "Vehicle":
            raise CliError(f"--vary = {text}: {key} cannot vary from design to design "
                           "(a vehicle input that is a number can)")
        try:
            if ":" in spec and "," not in spec:
                parts = spec.split(":")
                if len(parts) != 3:
                    raise ParameterError(key, spec, "must be START:STOP:STEP")
                start, stop, step = (parse_input(key, x) for x in parts)
                values = study.parse_ratios(f"{start!r}:{stop!r}:{step!r}")
            else:
                values = [parse_input(key, x) for x in spec.split(",") if x.strip()]
        except ParameterError as error:
            raise CliError(f"--vary = {text}: {error.allowed}") from None
        out[key] = values
    return out


@cli.command("sweep")
@vehicle_argument
@click.option("--ratios", default=None, metavar="START:STOP:STEP|R1,R2,...",
              help="Gearbox ratios: a range with its step (stop included) or a list "
                   "(short for --vary gearbox_ratio=...).")
@click.option("--vary", "vary", multiple=True, metavar="KEY=START:STOP:STEP|KEY=V1,V2,...",
              help="Vary any numeric vehicle input over a range (stop included) or a list; "
                   "repeatable: every combination is run (a grid).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run a large batch on a dask.distributed cluster at ADDRESS "
                   "(needs pip install 'cvtsim[dask]'); default: local processes.")
@run_settings_options
@solver_option
@csv_options("Write one row a design to FILE (header: name [unit]).")
@json_option
@set_option
def sweep_command(vehicle, sets, ratios, vary, scheduler, distance, time_step, solver,
                  csv_path, force, as_json):
    """Run every design of the sweep and tabulate each run: traversal time,
    speed at the distance, top speed with the time and distance to reach it,
    and whether (and how long) the tyres slipped. Each row carries the inputs
    it varied.

    \b
    Examples:
      cvtsim sweep --ratios 6:10:0.25
      cvtsim sweep my_car.toml --ratios 7,7.5,8,8.5 --json
      cvtsim sweep --ratios 5:12:0.001 --csv sweep.csv
      cvtsim sweep --ratios 6:10:0.5 --vary shift_speed=3200:3800:100
      cvtsim sweep --vary "mass=220 kg,250 kg" --set traction_check=force
    """
    import numpy as np  # noqa: PLC0415

    from cvtsim.analysis import study  # noqa: PLC0415

    solver = check_solver(solver)
    grid = parse_vary(vary)
    if ratios is not None:
        if "gearbox_ratio" in grid:
            raise CliError("--ratios and --vary gearbox_ratio=...: give the ratios once")
        grid = {"gearbox_ratio": _parse_ratios_option(ratios), **grid}
    if not grid:
        raise CliError("sweep needs --ratios or --vary KEY=...: what should vary?")
    loaded = load(vehicle, sets=sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    check_csv(csv_path, force, as_json)
    # The grid of every combination, one row a design (the first key slowest).
    axes = np.meshgrid(*[np.asarray(v, dtype=float) for v in grid.values()], indexing="ij")
    designs = {k: a.ravel() for k, a in zip(grid, axes)}
    count = axes[0].size
    bar, update = _progress(count, enabled=not as_json)
    from cvtsim.solvers.exact.batch import keep_freed_heap  # noqa: PLC0415
    from cvtsim.solvers.executor import ProcessExecutor  # noqa: PLC0415

    keep_freed_heap()  # (this command's own process: see keep_freed_heap)
    run = dict(designs=designs, settings=settings, solver=solver, scheduler=scheduler,
               executor=None if scheduler else ProcessExecutor())
    if bar is None:
        result = study.sweep(loaded.vehicle, **run)
    else:
        with bar:
            result = study.sweep(loaded.vehicle, progress=update, **run)
    every_row = csv_path is None  # the rows went to a file: show the best only
    emit(result, as_json, lambda: format_sweep(result, loaded.name, every_row), csv_path,
         f"{len(result)} rows")


def format_optimum(result, name: str) -> str:
    lines = [name, f"{result.solver} solver, distance {result.settings.distance:.5g} m", "",
             result.table()]
    t = result.traction
    if not t.found:
        lines += ["", f"traction-limited ratio: {t.message}"]
    if t.found and t.onset_speed is not None:
        lines += ["", f"just past the traction-limited ratio ({t.slipping_ratio:.4f}) the tyres "
                      f"slip from {t.onset_speed:.4g} m/s, in the {t.onset_phase} phase"]
    if result.min_time_ratio is not None and result.minimum.wheel_slip:
        lines.append("the least-time ratio spins the tyres: the paper's slip model is crude "
                     "(its own words), so prefer the traction-limited ratio")
    return "\n".join(lines)


@cli.command("optimize")
@vehicle_argument
@run_settings_options
@solver_option
@csv_options("Write the three optima (ratio, traversal time) to FILE.")
@json_option
@set_option
def optimize_command(vehicle, sets, distance, time_step, solver, csv_path, force, as_json):
    """Find the gearbox ratio: the analytical estimate (eq 8), the most
    aggressive ratio whose run has no wheel slip (the paper's answer, by
    bisection on the slip onset to 1e-3), and the ratio of least traversal
    time, with the traversal time at each and the improvement of the
    traction-limited ratio over eq 8's. No range to guess.

    \b
    Examples:
      cvtsim optimize
      cvtsim optimize my_car.toml --json
      cvtsim optimize --solver stepping --dt "1 ms"
    """
    from cvtsim.analysis import study  # noqa: PLC0415

    solver = check_solver(solver)
    loaded = load(vehicle, sets=sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    check_csv(csv_path, force, as_json)
    # The stepping solver takes seconds: show the search move (its length is
    # not known in advance; about one coarse sweep and six levels of zoom).
    bar = progress_bar(1 + study.COARSE_POINTS + 6 * study.ZOOM_POINTS, "searching",
               enabled=solver == "stepping" and not as_json)

    def progress(count):
        bar.length = max(bar.length, count)
        bar.update(count - bar.pos)

    with bar:
        result = study.optimize(loaded.vehicle, settings, solver,
                                progress=progress if bar.is_shown else None)
        bar.finish()
    emit(result, as_json, lambda: format_optimum(result, loaded.name), csv_path, "optima")


# report's options for logged runs, shared with compare-log (cli_log is light to import).
from cvtsim.cli.log import report_log_options, report_logs  # noqa: E402


@cli.command("report")
@vehicle_argument
@click.option("--ratios", default=None, metavar="R1,R2,...",
              help="More gearbox ratios to show beside the analytical and traction-limited ones.")
@click.option("--out", "out_dir", default="cvtsim-report", show_default=True, metavar="DIR",
              help="Folder to write the report into (created if missing).")
@click.option("--sweep-ratios", "sweep_ratios", default=None,
              metavar="START:STOP[:STEP]|R1,R2,...",
              help="Gearbox ratios of the traversal-time sweep: START:STOP (33 spaced "
                   "geometrically), a range with its step or a list, as sweep's --ratios; "
                   "ratios close to the slip onset and the least-time ratio are added inside "
                   "it (default: the least-time search's range).")
@run_settings_options
@solver_option
@click.option("--force", is_flag=True, help="Replace the report's files in DIR if they exist.")
@click.option("--study", "study_path", default=None, metavar="STUDY.toml",
              help="Add a tuning study (cvtsim tune) to the report: its figures and its best "
                   "design beside the current one (the study's vehicle, without VEHICLE).")
@set_option
@report_log_options
def report_command(vehicle, sets, ratios, out_dir, distance, time_step, solver, force,
                   sweep_ratios, logs, channel, unit, window, fit_free, study_path=None):
    """Write a design-review report into DIR: the paper's Table I for the
    analytical and traction-limited ratios (and any in --ratios), its figures
    6-9, traversal time against ratio with the slip region shaded, each figure
    as PNG and SVG, and one self-contained report.html.

    \b
    Examples:
      cvtsim report
      cvtsim report my_car.toml --ratios 7.5,8.5 --out review
      cvtsim report --sweep-ratios 6:11 --out review
      cvtsim report my_car.toml --log run3.csv --out review
      cvtsim report my_car.toml --log run3.csv --fit-free engagement_speed,shift_speed
    """
    from cvtsim.report import build as report_module  # noqa: PLC0415 - matplotlib: only here

    from cvtsim.params.vehicle import ParameterError  # noqa: PLC0415

    solver = check_solver(solver)
    extra = None if ratios is None else _parse_ratios_option(ratios)
    if sweep_ratios is not None:
        from cvtsim.analysis.study import parse_sweep_ratios  # noqa: PLC0415

        try:
            sweep_ratios = parse_sweep_ratios(sweep_ratios)
        except ParameterError as error:
            raise CliError(f"--sweep-ratios = {sweep_ratios}: {error.allowed}") from None
    study = None
    if study_path is not None:
        from cvtsim.io.studyfile import load_study  # noqa: PLC0415

        study = load_study(study_path, overrides=parse_sets(sets) or None)
        if vehicle is None:
            vehicle = study.vehicle_source
    loaded = load(vehicle, sets=sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    logs, fit_free = report_logs(logs, channel, unit, window, fit_free)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise CliError(f"--out = {out_dir}: exists and is not a folder")
    try:
        report_module.check_out_dir(out_dir)
    except ParameterError as error:
        raise CliError(f"--out = {out_dir!r}: {error.allowed}") from None
    existing = [name for name in report_module.planned_files(logs is not None,
                                                             fit_free is not None)
                + (report_module.study_files() if study else [])
                if os.path.exists(os.path.join(out_dir, name))]
    if existing and not force:
        first = os.path.join(out_dir, existing[0])
        if not (_stdin_is_terminal() and click.confirm(
                f"{out_dir} holds a report ({len(existing)} files, e.g. {first}). Replace it?",
                default=False, err=True)):
            raise CliError(f"--out = {out_dir}: {first} exists; use --force to replace the "
                           "report's files, or choose another folder")
    source = "the reference vehicle (packaged with cvtsim)" if vehicle is None else vehicle
    tuned = None
    if study is not None:
        from cvtsim.analysis.tuning.tune import tune  # noqa: PLC0415

        # Every grid design in every event: the maps show the infeasible too.
        tuned = tune(study, screen=False)
    bar = progress_bar(length=1, label="writing the report")
    try:
        with bar:
            def progress(done, total):
                bar.length = total
                bar.update(done - bar.pos)

            result = report_module.write_report(
                loaded.vehicle, settings, extra, out_dir, solver, overwrite=True,
                title=f"cvtsim report: {loaded.name}", source=source,
                progress=progress if bar.is_shown else None, sweep_ratios=sweep_ratios,
                logs=logs, fit_free=fit_free, name=loaded.name, study=tuned)
    except OSError as error:
        raise CliError(f"--out = {out_dir}: cannot write ({error.strerror or error})") from None
    click.echo(f"report written to {result.html}")
    for path in result.paths.values():
        click.echo(f"  {path}")


#: The word that names the packaged vehicle among compare's files.
REFERENCE_WORD = "reference"


@cli.command("compare")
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
    did to the results. The word 'reference' stands for the packaged vehicle.

    \b
    Examples:
      cvtsim compare reference my_car.toml
      cvtsim compare old.toml new.toml --ratio 8 --json
    """
    from cvtsim.analysis import study  # noqa: PLC0415

    solver = check_solver(solver)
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
    result = study.compare(entries, gearbox_ratio=ratio, solver=solver)
    emit(result, as_json, result.table, csv_path, "comparison")


# The built-in vehicles' commands (vehicles, init) live in their own module.
from cvtsim.cli.vehicles import register as _register_vehicle_commands  # noqa: E402

_register_vehicle_commands(cli)

# The log commands (compare-log, fit) are in cli_log.
from cvtsim.cli.log import register as _register_log_commands  # noqa: E402

_register_log_commands(cli)

# The events (sled, hill) are in cli_events.
from cvtsim.cli.events import register as _register_event_commands  # noqa: E402

_register_event_commands(cli)

# The tuning command (tune) is in cli_tune.
from cvtsim.cli.tune import register as _register_tune_commands  # noqa: E402

_register_tune_commands(cli)
