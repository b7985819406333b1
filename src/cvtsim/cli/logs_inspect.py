"""``cvtsim log LOG``: what a log holds, as cvtsim reads it (the columns and
the channel each maps to, units, rates, gaps and samples dropped, which
channels are trusted and why not, the idle speed, every pull numbered):
the first step of a calibration, before ``compare-log`` and ``fit``.
Registered on the :func:`cvtsim.cli.main.cli` group by :func:`register`."""

from __future__ import annotations

import click

from cvtsim.cli.log import channel_pairs, log_read_options


@click.command("log")
@click.argument("log_path", metavar="LOG")
@log_read_options
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
def log_command(log_path, channel, unit, as_json):
    """Show what LOG (a CSV or a RaceCapture export) holds as cvtsim reads
    it: each column and the channel it maps to, units, rates, gaps and
    samples dropped, which channels are trusted and why not, the idle speed,
    and every pull found (numbered, for --run) with its start, end,
    duration, top speed and distance.

    \b
    Examples:
      cvtsim log run3.csv
      cvtsim log rc_export.log --channel wheel_speed_rpm=RPM2 --json
    """
    from cvtsim.analysis.calibration.inspection import inspect_log  # noqa: PLC0415
    from cvtsim.io.logs import read_log  # noqa: PLC0415

    log = read_log(log_path, channels=channel_pairs(channel, "--channel", "COLUMN"),
                   units=channel_pairs(unit, "--unit", "UNIT"))
    result = inspect_log(log)
    click.echo(result.to_json() if as_json else result.text())


def register(group) -> None:
    """Add ``cvtsim log`` to a click group."""
    group.add_command(log_command)
