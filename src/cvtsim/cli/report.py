"""``cvtsim report``: a thin shell over :func:`cvtsim.report.build.write_report`
(matplotlib is imported only when the command runs). Registered on the
``cvtsim`` group by :func:`register`."""

from __future__ import annotations

import os

import click

from cvtsim.cli._common import (
    CliError,
    apply_run_options,
    check_solver,
    load,
    parse_ratios_option,
    parse_sets,
    progress_bar,
    run_settings_options,
    set_option,
    solver_option,
    stdin_is_terminal,
    vehicle_argument,
)
from cvtsim.cli.log import report_log_options, report_logs


@click.command("report")
@vehicle_argument
@click.option("--ratios", default=None, metavar="R1,R2,...",
              help="More gearbox ratios to show beside the analytical and traction-limited ones.")
@click.option("--out", "out_dir", default="cvtsim-report", show_default=True, metavar="DIR",
              help="Folder to write the report into: new (created), empty, or holding a "
                   "report (its files replaced).")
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
                   sweep_ratios, logs, channel, unit, window, run, fit_free, study_path=None):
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
    from cvtsim.errors import ParameterError  # noqa: PLC0415
    from cvtsim.report import build as report_module  # noqa: PLC0415 - matplotlib: only here

    solver = check_solver(solver)
    extra = None if ratios is None else parse_ratios_option(ratios)
    if sweep_ratios is not None:
        from cvtsim.analysis.ratios import parse_sweep_ratios  # noqa: PLC0415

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
    logs, fit_free = report_logs(logs, channel, unit, window, fit_free, run)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise CliError(f"--out = {out_dir}: exists and is not a folder")
    try:
        report_module.check_out_dir(out_dir)
    except ParameterError as error:
        raise CliError(f"--out = {out_dir!r}: {error.allowed}") from None
    every = report_module.planned_files(logs=True, fit=True, parts=True) + \
        report_module.study_files()
    _check_not_a_stranger(out_dir, every, page=report_module.planned_files()[-1])
    existing = [name for name in report_module.planned_files(
                    logs is not None, fit_free is not None,
                    parts=loaded.vehicle.cvt_parts is not None)
                + (report_module.study_files() if study else [])
                if os.path.exists(os.path.join(out_dir, name))]
    if existing and not force:
        first = os.path.join(out_dir, existing[0])
        if not (stdin_is_terminal() and click.confirm(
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


def _check_not_a_stranger(out_dir: str, names, page: str) -> None:
    """Refuse a folder that holds files other than a report's (``names``)
    and no report ``page``: the report's many files would be strewn among
    them (``--out .``)."""
    if not os.path.isdir(out_dir):
        return
    present = sorted(name for name in os.listdir(out_dir) if not name.startswith("."))
    others = [name for name in present if name not in names]
    if others and page not in present:
        raise CliError(f"--out = {out_dir}: holds other files ({len(others)}, e.g. "
                       f"{others[0]}) and no report; the report's files go into a new or "
                       "empty folder, or one that holds a report: name one, e.g. "
                       "--out cvtsim-report")


def register(group: click.Group) -> None:
    """Add ``report`` to the ``cvtsim`` command group."""
    group.add_command(report_command)
