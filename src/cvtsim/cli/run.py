"""One vehicle on the command line: ``cvtsim run`` (one straight-line run),
``cvtsim estimate`` (the analytical ratio of eq 8) and ``cvtsim vehicle``
(the resolved vehicle). Registered on the ``cvtsim`` group by
:func:`register`."""

from __future__ import annotations

import dataclasses
import json
import math

import click

from cvtsim.cli._common import (
    CliError,
    apply_run_options,
    check_csv,
    check_solver,
    csv_options,
    echo_json,
    emit,
    json_option,
    load,
    ratio_option,
    run_settings_options,
    set_option,
    solver_option,
    vehicle_argument,
)
from cvtsim.constants import FOOT, KMH_PER_M_S, M_S_PER_MPH


def _speed(value) -> str:
    if value is None:
        return "-"
    return f"{value:.3f} m/s ({value * KMH_PER_M_S:.2f} km/h, {value / M_S_PER_MPH:.2f} mph)"


def format_run(result, name: str) -> str:
    """The readable summary of a :class:`~cvtsim.results.run.RunResult`."""
    settings = result.settings
    step = f", time step {settings.time_step * 1000:g} ms" if result.solver == "stepping" else ""
    lines = [
        f"{name}",
        f"gearbox ratio {result.gearbox_ratio:g}, {result.solver} solver{step}, "
        f"distance {settings.distance:.2f} m ({settings.distance / FOOT:.1f} ft)",
        "",
    ]
    if not result.completed:
        lines += [f"status: {result.status}: {result.message}", ""]
    if result.traversal_time is not None:
        lines.append(f"traversal time      {result.traversal_time:.4f} s")
    elif result.status == "front_lift":
        lines.append("traversal time      - (the run ended where the front wheels lift)")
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
        elif result.status == "front_lift":
            lines.append("  reached after     - (the front wheels lift first)")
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
    lock = result.clutch_lock
    if lock is not None:
        lines.append(f"clutch locked       at {lock.time:.4f} s, {lock.distance:.3f} m, "
                     f"{lock.speed:.4f} m/s, engine {lock.engine_speed:.1f} rpm (flare speed "
                     f"{lock.flare_speed:.1f} rpm; slip heat {lock.slip_heat:.1f} J)")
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
    from cvtsim.io.vehiclefile import SCHEMA  # noqa: PLC0415
    from cvtsim.params.metadata import ENGINE_SPEED_FIELDS  # noqa: PLC0415
    from cvtsim.units import KINDS  # noqa: PLC0415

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
    from cvtsim.io.vehiclefile import SCHEMA, field_unit  # noqa: PLC0415
    from cvtsim.params.metadata import ENGINE_SPEED_FIELDS  # noqa: PLC0415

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
        if section == "cvt" and loaded.vehicle.cvt_parts is not None:
            lines += parts_toml(loaded.vehicle.cvt_parts)
    return "\n".join(lines)


def parts_toml(parts) -> list[str]:
    """The ``[cvt.parts]`` table of :func:`format_vehicle_toml`: every field
    of the three parts (catalogue entries resolved) as plain SI numbers, each
    with its unit in a comment."""
    lines = ["", "[cvt.parts]"]
    for part in (parts.primary, parts.secondary, parts.belt):
        for f in dataclasses.fields(part):
            value = getattr(part, f.name)
            shown = ("[" + ", ".join(repr(float(c)) for c in value) + "]"
                     if isinstance(value, tuple) else repr(float(value)))
            unit = f.metadata["unit"]
            lines.append(f"{f.name} = {shown}" + ("" if unit == "-" else f"  # {unit}"))
    return lines


#: Most rows ``run --rate`` writes (a run of 100 s at 10 kHz).
MAX_RATE_ROWS = 1_000_000


class RateParam(click.ParamType):
    """A sampling rate: ``50Hz``, ``50 Hz``, ``2 kHz`` or a plain number (Hz);
    finite and greater than zero."""

    name = "rate"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        text = str(value).strip().lower().replace(" ", "")
        scale = 1000.0 if text.endswith("khz") else 1.0
        number = text[:-3] if text.endswith("khz") else text[:-2] if text.endswith("hz") else text
        try:
            rate = float(number) * scale
        except ValueError:
            rate = float("nan")
        if not (rate > 0 and math.isfinite(rate)):
            raise CliError(f"--rate = {value}: must be a sampling rate greater than zero, "
                           "e.g. 50Hz, '2 kHz' or 50 (Hz)")
        return rate


def at_rate(result, rate: float):
    """``result`` (a :class:`~cvtsim.results.run.RunResult`) with its time
    series at ``rate`` [Hz], its times ``k / rate`` from 0 to the run's end:
    the state (distance and speed by cubic Hermite interpolation with their
    derivatives, the tyre surface speed, the phase and the slip of the
    sample before) interpolated from the solver's series, as the log
    overlay does (:class:`cvtsim.analysis.calibration.trace.SimTrace`), and
    every other column computed from it by the model, as the solvers do."""
    import numpy as np  # noqa: PLC0415

    from cvtsim.analysis.calibration.trace import SimTrace  # noqa: PLC0415
    from cvtsim.model.model import Model  # noqa: PLC0415
    from cvtsim.model.phases import series_columns  # noqa: PLC0415

    times = np.asarray(result.series["time"], dtype=float)
    end = float(times[-1])
    count = math.floor(end * rate + 1e-9) + 1
    if count > MAX_RATE_ROWS:
        raise CliError(f"--rate = {rate:g} Hz: gives {count:,} rows over the run's "
                       f"{end:.6g} s; at most {MAX_RATE_ROWS:,}")
    t = np.arange(count) / rate
    state = SimTrace(result, end).evaluate(t)
    before = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
    slipping = np.asarray(result.series["wheel_slip"], dtype=bool)[before]
    model = Model.of(result.vehicle, result.gearbox_ratio)
    series = series_columns(model, t, state["distance"], state["speed"],
                            state["wheel_speed"], state["phase"], slipping)
    return dataclasses.replace(result, series=series)


@click.command()
@vehicle_argument
@ratio_option
@run_settings_options
@solver_option
@csv_options("Write the time series to FILE (header: name [unit]).")
@click.option("--rate", type=RateParam(), default=None, metavar="RATE",
              help="Write the --csv time series at RATE, e.g. 50Hz (its times k/RATE, "
                   "interpolated from the run, to lay over a logger's samples); default: "
                   "the solver's own steps.")
@json_option
@set_option
def run(vehicle, sets, ratio, distance, time_step, solver, csv_path, force, rate, as_json):
    """Simulate one straight-line run and print its summary: traversal time,
    speed at the distance, top speed, wheel slip and the CVT phases.

    \b
    Examples:
      cvtsim run
      cvtsim run my_car.toml --ratio 7.5 --distance "150 ft" --dt "0.5 ms"
      cvtsim run --solver stepping --csv run.csv --json
      cvtsim run --csv run.csv --rate 50Hz
    """
    from cvtsim.simulate import simulate  # noqa: PLC0415

    solver = check_solver(solver)
    if rate is not None and csv_path is None:
        raise CliError(f"--rate = {rate:g} Hz: applies to the --csv time series; give "
                       "--csv FILE")
    loaded = load(vehicle, ratio, sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    check_csv(csv_path, force, as_json)
    result = simulate(loaded.vehicle, None, settings, solver)
    written = result if rate is None else at_rate(result, rate)
    emit(written, as_json, lambda: format_run(result, loaded.name), csv_path, "time series")


@click.command()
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


@click.command("vehicle")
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

def register(group: click.Group) -> None:
    """Add ``run``, ``estimate`` and ``vehicle`` to the ``cvtsim`` command group."""
    group.add_command(run)
    group.add_command(estimate)
    group.add_command(vehicle_command)
