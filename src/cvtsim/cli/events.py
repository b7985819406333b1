"""The Baja events on the command line: ``cvtsim sled`` (a pull growing with
distance, to the stall) and ``cvtsim hill`` (the steepest grade climbed).
Registered on the :func:`cvtsim.cli.main.cli` group by :func:`register`; they use
the helpers of :mod:`cvtsim.cli._common` and its error handling (one line, exit
status 2)."""

from __future__ import annotations

import json
import math

import click

from cvtsim.cli._common import (
    CliError,
    QuantityParam,
    apply_run_options,
    json_option,
    load,
    ratio_option,
    set_option,
    vehicle_argument,
)


def format_sled(pull, name: str, vehicle) -> str:
    """The readable summary of a one-design :class:`cvtsim.analysis.events.sled_batch.SledPullBatch`
    of ``vehicle``."""
    ratio = float(pull.gearbox_ratio[0])
    lines = [name, f"sled pull at gearbox ratio {ratio:.4f}: "
                   f"{vehicle.hitch_force_longitudinal:.1f} N + "
                   f"{vehicle.hitch_force_growth:g} N/m x distance", ""]
    verdict = launch_line(vehicle, ratio)
    if verdict:
        lines.append(f"launch from parts: {verdict}")
    if pull.cannot_start[0]:
        if not verdict:
            lines.append("cannot start: the car does not move off against the pull "
                         "(eq 15 not positive at rest, or spinning tyres that cannot move it)")
        return "\n".join(lines)
    s, t = float(pull.distance_pulled[0]), float(pull.time[0])
    force = float(pull.final_hitch_force[0])
    if pull.stalled[0]:
        end = f"stalled after {t:.3f} s against {force:.1f} N"
    elif pull.front_lift[0]:
        end = f"the front wheels lift after {t:.3f} s against {force:.1f} N"
    else:
        end = f"still moving at max_time = {t:g} s"
    lines += [f"  distance pulled     {s:.3f} m ({end})",
              f"  top speed           {float(pull.top_speed[0]):.3f} m/s",
              f"  wheel slip          {'yes' if pull.wheel_slip[0] else 'no'}"]
    return "\n".join(lines)


def launch_line(vehicle, ratio) -> str:
    """Why the launch from parts starts the car or not (clutch_model =
    "parts", beside the paper's idle_clutch_torque), else ""."""
    if vehicle.clutch_model != "parts":
        return ""
    from cvtsim.model.launch import launch_verdict  # noqa: PLC0415
    from cvtsim.model.model import Model  # noqa: PLC0415

    return (f"{launch_verdict(Model.of(vehicle, ratio))}; the paper's launch passes only "
            f"idle_clutch_torque, {vehicle.idle_clutch_torque:.3g} N m, at rest")


def with_max_time(settings, max_time):
    """``settings`` with ``--max-time`` if given (None: the file's)."""
    if max_time is None:
        return settings
    import dataclasses  # noqa: PLC0415

    from cvtsim.errors import ParameterError  # noqa: PLC0415

    try:
        return dataclasses.replace(settings, max_time=max_time)
    except ParameterError as error:
        raise CliError(f"--max-time = {max_time:g} s: {error.allowed}") from None


@click.command("sled")
@vehicle_argument
@ratio_option
@click.option("--max-time", "max_time", type=QuantityParam("time"), default=None, metavar="T",
              help="End a pull that has not stalled by then (default: the file's run.max_time).")
@json_option
@set_option
def sled_command(vehicle, sets, ratio, max_time, as_json):
    """Pull a sled whose resistance grows with distance,
    hitch_force_longitudinal + hitch_force_growth x distance, from rest until
    the car stalls: the distance pulled, the time, the top speed and whether
    the tyres slid.

    \b
    Examples:
      cvtsim sled --set "hitch_force_longitudinal=300 N" --set hitch_force_growth=40
      cvtsim sled my_car.toml --ratio 9 --json
    """
    from cvtsim.analysis.events import sled_batch  # noqa: PLC0415

    loaded = load(vehicle, ratio, sets)
    settings = with_max_time(loaded.settings, max_time)
    car = loaded.vehicle
    pull = sled_batch.sled_pull_batch(car, [car.gearbox_ratio], settings)
    if as_json:
        row = pull.rows()[0]
        row.update(hitch_force_longitudinal=float(car.hitch_force_longitudinal),
                   hitch_force_growth=float(car.hitch_force_growth), vehicle=loaded.name)
        if car.clutch_model == "parts":
            row["launch"] = launch_line(car, float(car.gearbox_ratio))
        click.echo(json.dumps(row, indent=2))
        return
    click.echo(format_sled(pull, loaded.name, car))


@click.command("hill")
@vehicle_argument
@ratio_option
@click.option("--distance", type=QuantityParam("length"), default=None, metavar="D",
              help="How far up the grade the car must climb (default: the file's run.distance).")
@click.option("--max-grade", "max_grade", type=QuantityParam("angle"), default="60 deg",
              show_default=True, metavar="ANGLE", help="The steepest grade tried.")
@click.option("--max-time", "max_time", type=QuantityParam("time"), default=None, metavar="T",
              help="The time the car has for the distance (default: the file's run.max_time).")
@json_option
@set_option
def hill_command(vehicle, sets, ratio, distance, max_grade, max_time, as_json):
    """The steepest grade on which the car starts and climbs the distance
    at its gearbox ratio (or --ratio), and its time up that grade.

    \b
    Examples:
      cvtsim hill --ratio 9
      cvtsim hill baja2025 --distance "100 ft" --json
    """
    from cvtsim.analysis.events import hill  # noqa: PLC0415

    if max_grade >= math.pi / 2:
        raise CliError(f"--max-grade = {math.degrees(max_grade):g} deg: must be less than 90 deg")
    loaded = load(vehicle, ratio, sets)
    settings = with_max_time(apply_run_options(loaded.settings, distance=distance), max_time)
    climb = hill.steepest_grade(loaded.vehicle, None, settings, max_grade=max_grade,
                                  with_run=False)
    if as_json:
        click.echo(json.dumps({"vehicle": loaded.name, **climb.summary()}, indent=2))
        return
    lines = [loaded.name, f"hill climb at gearbox ratio {climb.gearbox_ratio:.4f}, "
                          f"distance {climb.distance:.2f} m", ""]
    if climb.grade is None:
        lines.append(f"  {climb.message}" + (" (--max-time)" if climb.timed_out else ""))
    else:
        lines.append(f"  steepest grade      {math.degrees(climb.grade):.2f} deg "
                     f"(to {math.degrees(climb.tolerance):.2g} deg)")
        lines.append(f"  {climb.message}")
    click.echo("\n".join(lines))


def register(group: click.Group) -> None:
    """Add ``sled`` and ``hill`` to the ``cvtsim`` command group."""
    group.add_command(sled_command)
    group.add_command(hill_command)
