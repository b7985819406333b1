"""Choosing the gearbox ratio on the command line: ``cvtsim sweep`` (a grid of
designs) and ``cvtsim optimize`` (the three optima). Registered on the
``cvtsim`` group by :func:`register`."""

from __future__ import annotations

import contextlib
import sys

import click

from cvtsim.cli._common import (
    STDOUT,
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


#: What the sweep table's short headings stand for, printed under it.
SWEEP_LEGEND = ("v_dist: speed at the distance; v_top: top speed, reached after t_top "
                "and s_top\nslip: whether the tyres slipped; slip [s]: for how long")

#: Most designs a sweep prints as text or JSON: their rows are held in memory
#: until the last is done (a row of JSON is about a kilobyte there); more go
#: to ``--csv FILE``, written a chunk at a time.
MAX_PRINTED_DESIGNS = 1_000_000


def format_sweep(result, name: str, every_row: bool = True, tally=None) -> str:
    """One row a design (``every_row`` false: the least-time row only, when
    the rows went to a file). ``tally`` (a
    :class:`~cvtsim.analysis.grid.SweepTally`; default, that of ``result``)
    gives the count, the least-time design and where the car cannot start."""
    from cvtsim.analysis.grid import SweepTally  # noqa: PLC0415
    from cvtsim.params.fields import field_info  # noqa: PLC0415

    tally = SweepTally.of(result) if tally is None else tally
    shown = result if every_row else tally.best
    varied = result.varied()
    heads = [f"{n} [{field_info(n).unit}]" for n in varied]
    rows = [] if shown is None else shown.rows()
    cells = [[f"{shown.inputs[n][k]:.6g}" for n in varied] for k in range(len(rows))]
    widths = [max([len(h)] + [len(c[j]) for c in cells]) for j, h in enumerate(heads)]
    lead = "".join(f"{h:>{w}} " for h, w in zip(heads, widths))
    lines = [name, f"{tally.count} designs, {result.solver} solver, distance "
             f"{result.settings.distance:.5g} m", "",
             f"{lead}{'ratio':>8} {'time [s]':>9} {'v_dist [m/s]':>12} {'v_top [m/s]':>11} "
             f"{'t_top [s]':>9} {'s_top [m]':>9} {'slip':>5} {'slip [s]':>8}"]
    best = shown.best() if every_row and shown is not None else 0
    for k, row in enumerate(rows):
        mark = "  <- least time" if k == best else ""
        values = "".join(f"{c:>{w}} " for c, w in zip(cells[k], widths))
        lines.append(
            f"{values}"
            f"{row['gearbox_ratio']:>8.4f} {fixed(row['traversal_time'], 4):>9} "
            f"{fixed(row['speed_at_distance'], 3):>12} {fixed(row['top_speed'], 3):>11} "
            f"{fixed(row['time_to_top_speed'], 3):>9} "
            f"{fixed(row['distance_to_top_speed'], 2):>9} "
            f"{'yes' if row['wheel_slip'] else 'no':>5} {fixed(row['slip_time'], 3):>8}{mark}")
    lines += ["", SWEEP_LEGEND]
    if tally.stuck:
        lines += ["", f"the car cannot start at {tally.stuck} of {tally.count} ratios "
                      f"(from {tally.stuck_low:.4f} to {tally.stuck_high:.4f}; `cvtsim run` "
                      "at one says why)"]
    if tally.lifted:
        lines += ["", f"the front wheels lift at {tally.lifted} of {tally.count} ratios "
                      f"(from {tally.lifted_low:.4f} to {tally.lifted_high:.4f}; `cvtsim run` "
                      "at one says why)"]
    return "\n".join(lines)


def parse_vary(texts) -> dict:
    """``--vary KEY=START:STOP:STEP`` (or ``KEY=V1,V2,...``), repeatable, as
    ``{field: values}`` (each value read as the vehicle file reads it; a range
    of any sign: what the input allows is checked with the vehicle). A key
    given twice is refused."""
    from cvtsim.analysis.ratios import value_range  # noqa: PLC0415
    from cvtsim.errors import ParameterError  # noqa: PLC0415
    from cvtsim.io.vehiclefile import parse_input  # noqa: PLC0415
    from cvtsim.params.fields import field_info  # noqa: PLC0415

    out, given = {}, {}
    for text in texts or ():
        key, spec = key_value(text, "--vary", "KEY=START:STOP:STEP or KEY=V1,V2,..., "
                              "e.g. shift_speed=3200:3800:100")
        info = field_info(key)
        if info.kind in ("coefficients", "choice", "profile") or info.owner.__name__ == \
                "RunSettings":  # (a part's number may vary: helix_angle, ...)
            raise CliError(f"--vary = {text}: {key} cannot vary from design to design "
                           "(a vehicle input that is a number can)")
        if key in out:
            raise CliError(f"--vary = {text}: {key} is given twice (also --vary {given[key]}); "
                           f"give all its values once, e.g. {key}=V1,V2,...")
        try:
            if ":" in spec and "," not in spec:
                parts = spec.split(":")
                if len(parts) != 3:
                    raise ParameterError(key, spec, "must be START:STOP:STEP")
                start, stop, step = (parse_input(key, x) for x in parts)
                values = value_range(start, stop, step, field=key, text=spec)
            else:
                values = [parse_input(key, x) for x in spec.split(",") if x.strip()]
        except ParameterError as error:
            raise CliError(f"--vary = {text}: {error.allowed}") from None
        out[key], given[key] = values, text
    return out


def _sweep_grid(ratios, vary):
    """The grid of ``--ratios`` and ``--vary`` (the ratios first, varying
    slowest), refused in one line past :data:`cvtsim.analysis.grid.MAX_DESIGNS`."""
    from cvtsim.analysis.grid import DesignGrid  # noqa: PLC0415
    from cvtsim.errors import ParameterError  # noqa: PLC0415

    axes = parse_vary(vary)
    if ratios is not None:
        if "gearbox_ratio" in axes:
            raise CliError("--ratios and --vary gearbox_ratio=...: give the ratios once")
        axes = {"gearbox_ratio": parse_ratios_option(ratios), **axes}
    if not axes:
        raise CliError("sweep needs --ratios or --vary KEY=...: what should vary?")
    try:
        return DesignGrid(axes)
    except ParameterError as error:
        raise CliError(f"--ratios/--vary: {error.value}: {error.allowed}") from None


@click.command("sweep")
@vehicle_argument
@click.option("--ratios", default=None, metavar="START:STOP:STEP|R1,R2,...",
              help="Gearbox ratios: a range with its step (stop included) or a list "
                   "(short for --vary gearbox_ratio=...).")
@click.option("--vary", "vary", multiple=True, metavar="KEY=START:STOP:STEP|KEY=V1,V2,...",
              help="Vary any numeric vehicle input over a range (stop included) or a list; "
                   "repeatable, a key once: every combination is run (a grid, at most "
                   "10,000,000 designs).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run a large batch on a dask.distributed cluster at ADDRESS "
                   "(needs pip install 'cvtsim[dask]'); default: local processes.")
@run_settings_options
@solver_option
@csv_options("Write one row a design to FILE (header: name [unit]), as the rows are done.")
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
    from cvtsim.analysis.grid import SweepTally, collect, sweep_grid  # noqa: PLC0415
    from cvtsim.cli.streaming import csv_stream  # noqa: PLC0415

    solver = check_solver(solver)
    grid = _sweep_grid(ratios, vary)
    held = csv_path is None or as_json  # the rows printed: held until the last is done
    if held and len(grid) > MAX_PRINTED_DESIGNS:
        raise CliError(f"--ratios/--vary: {len(grid):,} designs: at most "
                       f"{MAX_PRINTED_DESIGNS:,} are printed as text or JSON (held in memory "
                       "until the last is done); write them with --csv FILE")
    loaded = load(vehicle, sets=sets)
    settings = apply_run_options(loaded.settings, distance=distance, time_step=time_step)
    check_csv(csv_path, force, as_json)
    bar, update = _progress(len(grid), enabled=not as_json)
    from cvtsim.solvers.exact.batch import keep_freed_heap  # noqa: PLC0415
    from cvtsim.solvers.executor import ProcessExecutor  # noqa: PLC0415

    keep_freed_heap()  # (this command's own process: see keep_freed_heap)
    parts = sweep_grid(loaded.vehicle, grid, settings, solver, scheduler=scheduler,
                       executor=None if scheduler else ProcessExecutor(), progress=update)
    tally, kept, part = SweepTally(), [], None
    with bar if bar is not None else contextlib.nullcontext():
        if csv_path is None:
            kept = list(parts)
        else:
            with csv_stream(csv_path) as out:
                for part in parts:
                    out.write(part.to_csv())
                    tally.add(part)
                    if held:
                        kept.append(part)
    if csv_path == STDOUT:
        return
    # (The rows went to a file: the last chunk stands for the sweep's solver
    # and inputs, the tally for its rows.)
    result = collect(kept, loaded.vehicle, settings, solver) if kept else part
    if as_json:
        click.echo(result.to_json())
        return
    click.echo(format_sweep(result, loaded.name, every_row=csv_path is None,
                            tally=None if csv_path is None else tally))
    if csv_path is not None:
        click.echo(f"\n{tally.count} rows written to {csv_path}")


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
