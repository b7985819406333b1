"""Choosing the gearbox ratio on the command line: ``cvtsim sweep`` (a grid of
designs) and ``cvtsim optimize`` (the three optima). Registered on the
``cvtsim`` group by :func:`register`."""

from __future__ import annotations

import sys

import click

from cvtsim.cli._common import (
    CliError,
    apply_run_options,
    check_csv,
    check_solver,
    csv_options,
    emit,
    fixed,
    json_option,
    key_value,
    load,
    parse_ratios_option,
    progress_bar,
    run_settings_options,
    set_option,
    solver_option,
    vehicle_argument,
)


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
    from cvtsim.params.fields import field_info  # noqa: PLC0415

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
            f"{row['gearbox_ratio']:>8.4f} {fixed(row['traversal_time'], 4):>9} "
            f"{fixed(row['speed_at_distance'], 3):>12} {fixed(row['top_speed'], 3):>11} "
            f"{fixed(row['time_to_top_speed'], 3):>9} "
            f"{fixed(row['distance_to_top_speed'], 2):>9} "
            f"{'yes' if row['wheel_slip'] else 'no':>5} {fixed(row['slip_time'], 3):>8}{mark}")
    stuck = [row["gearbox_ratio"] for row in result.rows() if row.get("status") == "cannot_start"]
    if stuck:
        lines += ["", f"the car cannot start at {len(stuck)} of {len(result)} ratios "
                      f"(from {min(stuck):.4f} to {max(stuck):.4f}; `cvtsim run` at one says why)"]
    return "\n".join(lines)


def parse_vary(texts) -> dict:
    """``--vary KEY=START:STOP:STEP`` (or ``KEY=V1,V2,...``), repeatable, as
    ``{field: values}`` (each value read as the vehicle file reads it)."""
    from cvtsim.analysis.ratios import parse_ratios  # noqa: PLC0415
    from cvtsim.io.vehiclefile import parse_input  # noqa: PLC0415
    from cvtsim.params.fields import field_info  # noqa: PLC0415
    from cvtsim.params.vehicle import ParameterError  # noqa: PLC0415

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
                values = parse_ratios(f"{start!r}:{stop!r}:{step!r}")
            else:
                values = [parse_input(key, x) for x in spec.split(",") if x.strip()]
        except ParameterError as error:
            raise CliError(f"--vary = {text}: {error.allowed}") from None
        out[key] = values
    return out


@click.command("sweep")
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

    from cvtsim.analysis.sweep import sweep  # noqa: PLC0415

    solver = check_solver(solver)
    grid = parse_vary(vary)
    if ratios is not None:
        if "gearbox_ratio" in grid:
            raise CliError("--ratios and --vary gearbox_ratio=...: give the ratios once")
        grid = {"gearbox_ratio": parse_ratios_option(ratios), **grid}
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
    run = dict(designs=designs, settings=settings, solver=solver, scheduler=scheduler)
    if bar is None:
        result = sweep(loaded.vehicle, **run)
    else:
        with bar:
            result = sweep(loaded.vehicle, progress=update, **run)
    every_row = csv_path is None  # the rows went to a file: show the best only
    emit(result, as_json, lambda: format_sweep(result, loaded.name, every_row), csv_path,
         f"{len(result)} rows")


def format_optimum(result, name: str) -> str:
    lines = [name, f"{result.solver} solver, distance {result.settings.distance:.5g} m", "",
             result.text_table()]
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


@click.command("optimize")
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
    from cvtsim.analysis.min_time import COARSE_POINTS, ZOOM_POINTS  # noqa: PLC0415
    from cvtsim.analysis.optimum import optimize  # noqa: PLC0415

    solver = check_solver(solver)
    loaded = load(vehicle, sets=sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    check_csv(csv_path, force, as_json)
    # The stepping solver takes seconds: show the search move (its length is
    # not known in advance; about one coarse sweep and six levels of zoom).
    bar = progress_bar(1 + COARSE_POINTS + 6 * ZOOM_POINTS, "searching",
               enabled=solver == "stepping" and not as_json)

    def progress(count):
        bar.length = max(bar.length, count)
        bar.update(count - bar.pos)

    with bar:
        result = optimize(loaded.vehicle, settings, solver,
                                progress=progress if bar.is_shown else None)
        bar.finish()
    emit(result, as_json, lambda: format_optimum(result, loaded.name), csv_path, "optima")


def register(group: click.Group) -> None:
    """Add ``sweep`` and ``optimize`` to the ``cvtsim`` command group."""
    group.add_command(sweep_command)
    group.add_command(optimize_command)
