"""The ``cvtsim`` command: a thin shell over the Python API.

:func:`cli` is the command group; each group of commands lives in its own
module (:mod:`cvtsim.cli.run`, :mod:`cvtsim.cli.ratios`, ...), built from the
options and helpers of :mod:`cvtsim.cli._common`, and is added here by its
``register``. To add a command, write it with ``@click.command()`` in such a
module, take the vehicle with ``vehicle_argument``, load it with ``load``,
register it, and let errors rise: :func:`main` turns every user error
(:class:`VehicleFileError`, :class:`ParameterError`, a bad option,
``CliError``) into one line on stderr, ``cvtsim: error: ...``, and exit
status 2.
"""

from __future__ import annotations

import warnings

import click

from cvtsim import __version__
from cvtsim.cli import (
    app,
    compare,
    cvt,
    events,
    log,
    logs_inspect,
    ratios,
    report,
    risk,
    run,
    tune,
    vehicles,
)
from cvtsim.cli._common import EXIT_USER_ERROR

# The rest of cvtsim (numpy, scipy, matplotlib, pint behind it) is imported
# inside the commands, each only what it uses, so that ``cvtsim --help``
# answers at once and ``cvtsim run`` never loads matplotlib
# (benchmarks/bench_startup.py times it).


# -- entry point --------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``) and
    return the exit status: 0 on success, 2 on a user error."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning(warnings.showwarning)
        return _main(argv)


def _show_warning(default):
    """cvtsim's warnings as one line, ``cvtsim: warning: ...``, each once in a
    command (wherever it was raised); others as Python shows them."""
    shown = set()

    def show(message, category, filename, lineno, file=None, line=None):
        from cvtsim.errors import CvtsimWarning  # noqa: PLC0415  (only when warning)

        if issubclass(category, CvtsimWarning):
            text = " ".join(str(message).split())
            if text not in shown:
                shown.add(text)
                click.echo(f"cvtsim: warning: {text}", err=True)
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
    from cvtsim.errors import (
        ParameterError,  # noqa: PLC0415
        VehicleFileError,  # noqa: PLC0415
    )

    return isinstance(error, (ParameterError, VehicleFileError))


# click >= 8.2 raises this for a group called without a command; 8.1 prints
# the help itself.
_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


def _fail(message: str, status: int = EXIT_USER_ERROR) -> int:
    click.echo(f"cvtsim: error: {' '.join(str(message).split())}", err=True)
    return status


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


# Every group of commands, each in its module, added to the group.
for _commands in (run, ratios, report, compare, vehicles, log, logs_inspect, events, tune, cvt,
                  risk, app):
    _commands.register(cli)
