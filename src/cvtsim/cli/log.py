"""The log commands of ``cvtsim``: ``compare-log`` (a logged run against the
model) and ``fit`` (vehicle inputs fitted to logged runs). Registered on the
:func:`cvtsim.cli.main.cli` group by :func:`register`; they use the helpers of
:mod:`cvtsim.cli._common` and its error handling (one line, exit status 2)."""

from __future__ import annotations

import click

from cvtsim.cli._common import (
    REFERENCE_WORD,
    CliError,
    QuantityParam,
    check_new_file,
    load,
    set_option,
    write_text,
)
from cvtsim.constants import LOG_CHANNELS as CHANNELS


def _pairs(values, option: str, what: str) -> dict:
    """``("a=B", ...)`` -> ``{"a": "B"}``; a malformed one is a CliError."""
    out = {}
    for text in values:
        name, sep, value = text.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise CliError(f"{option} = {text}: must be NAME={what}")
        if name in out:
            raise CliError(f"{option} = {text}: {name} is given twice")
        out[name] = value
    return out


def channel_pairs(values, option: str, what: str) -> dict:
    """``--channel``/``--unit`` pairs keyed by a known channel name (for
    ``--channel``, the GPS status channels too)."""
    from cvtsim.io.logtrust import STATUS_CHANNELS  # noqa: PLC0415

    mapping = _pairs(values, option, what)
    known = CHANNELS + (STATUS_CHANNELS if option == "--channel" else ())
    for name, value in mapping.items():
        if name not in known:
            raise CliError(f"{option} = {name}={value}: unknown channel {name!r}; the channels "
                           f"are {', '.join(known)}")
    return mapping


def _window(text):
    """``START:END`` in the log's time [s] (either may be empty)."""
    from cvtsim.errors import UnitError  # noqa: PLC0415
    from cvtsim.units import parse_quantity  # noqa: PLC0415

    if text is None:
        return None
    start, sep, end = text.partition(":")
    if not sep:
        raise CliError(f"--window = {text}: must be START:END in the log's time, e.g. 12.5:19 "
                       "(s) or '12.5 s:19 s'; either may be left out")
    out = []
    for part in (start, end):
        part = part.strip()
        if not part:
            out.append(None)
            continue
        try:
            out.append(parse_quantity(part if not _is_number(part) else float(part), "time",
                                      "--window"))
        except UnitError as error:
            raise CliError(f"--window = {text}: {error.allowed}") from None
    if out[0] is not None and out[1] is not None and not out[1] > out[0]:
        raise CliError(f"--window = {text}: the end must come after the start")
    return tuple(out)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _channels_option(text, option: str):
    from cvtsim.analysis.calibration.channels import FIT_CHANNELS  # noqa: PLC0415

    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    for n in names:
        if n not in FIT_CHANNELS:
            raise CliError(f"{option} = {text}: unknown channel {n!r}; the channels are "
                           f"{', '.join(FIT_CHANNELS)}")
    if not names:
        raise CliError(f"{option} = {text}: name at least one channel")
    return tuple(names)


def _load_vehicle(path, sets=()):
    """The vehicle file (or the reference car), with ``--set`` applied."""
    return load(None if path == REFERENCE_WORD else path, sets=sets)


def run_option(text):
    """``--run N`` (1 for the first pull) or ``all``; None for the default."""
    if text is None:
        return None
    if text.strip().lower() == "all":
        return "all"
    try:
        number = int(text)
    except ValueError:
        number = 0
    if number < 1:
        raise CliError(f"--run = {text}: must be a pull's number (1 for the first; cvtsim log LOG "
                       "lists them) or all")
    return number


def read_logs(paths, channel, unit, window, run=None):
    """The logs at ``paths``, read with the log options (``--run all``: each
    log's every complete pull, as a log of its own)."""
    from cvtsim.io.logs import pull_logs, read_log  # noqa: PLC0415

    channels = channel_pairs(channel, "--channel", "COLUMN")
    units = channel_pairs(unit, "--unit", "UNIT")
    win, run = _window(window), run_option(run)
    if run is not None and win is not None and win[0] is not None:
        raise CliError(f"--run = {run}: a --window with a start sets the run; give one or the other")
    logs = []
    for k, path in enumerate(paths):
        if path in paths[:k]:
            raise CliError(f"LOG = {path}: given twice")
        log = read_log(path, channels=channels, units=units, window=win,
                       run=run if isinstance(run, int) else None)
        logs += pull_logs(log) if run == "all" else [log]
    return logs


def _check_outputs(force, **paths):
    """The files a command writes, before any work: each new (or ``force``),
    and a ``--plot`` of a format it can draw."""
    for option, path in paths.items():
        if path is not None:
            if option == "--plot":
                _check_plot_format(path)
            check_new_file(path, force, option)


def _check_plot_format(path):
    suffix = path.rsplit(".", 1)[-1].lower() if "." in path else ""
    if suffix not in ("png", "svg", "pdf"):
        raise CliError(f"--plot = {path}: must end in .png, .svg or .pdf")


def _save_plot(result, path):
    from cvtsim.viz.log_plots import save_figure  # noqa: PLC0415

    try:
        save_figure(result.plot(), path)
    except OSError as error:
        raise CliError(f"--plot = {path}: cannot write ({error.strerror or error})") from None


def _num(value, fmt="{:.4g}", unit=""):
    return "-" if value is None else fmt.format(value) + unit


def format_comparison(comparison) -> str:
    """The readable figures of a :class:`~cvtsim.analysis.calibration.overlay.LogComparison`."""
    from cvtsim.analysis.calibration.coast import coast_line  # noqa: PLC0415

    lines = [f"{comparison.name} against {len(comparison.overlays)} log(s)"]
    for o in comparison.overlays:
        speed = {"speed": "the logged speed", "wheel_speed_rpm": "the wheel speed x tyre_radius",
                 "none": "none"}[o.speed_source]
        lines += [
            "",
            f"{o.source}: run from {o.start_time:.3f} s on the log's clock, {o.duration:.2f} s long; "
            f"speed from {speed}",
            f"  {'':<32}{'log':>12}{'model':>12}",
            f"  {'time to ' + format(o.distance, '.5g') + ' m [s]':<32}"
            f"{_num(o.measured_time_to_distance, '{:.3f}'):>12}"
            f"{_num(o.simulated_time_to_distance, '{:.3f}'):>12}",
            f"  {'engine speed, shifting [rpm]':<32}"
            f"{_num(o.measured_shifting_engine_speed, '{:.0f}'):>12}"
            f"{_num(o.simulated_shifting_engine_speed, '{:.0f}'):>12}",
            f"  RMS speed error         {_num(o.rms_speed_error, '{:.4g}', ' m/s')}",
            f"  RMS engine speed error  {_num(o.rms_engine_speed_error, '{:.4g}', ' rpm')}",
        ]
        if o.coast is not None:
            lines.append(f"  {coast_line(o.coast)}")
    if len(comparison.overlays) > 1:
        lines += ["", f"RMS speed error over all logs {_num(comparison.rms_speed_error, '{:.4g}', ' m/s')}"]
    return "\n".join(lines)


def format_fit(result) -> str:
    """The readable result of a :class:`~cvtsim.analysis.calibration.fitting.FitResult`."""
    lines = [f"warning: {result.lost}"] if result.lost else []
    lines += [f"{result.comparison.name}: {', '.join(result.free)} fitted to "
              f"{', '.join(result.sources)}", "", result.text_table(), ""]
    for name, stat in result.channels.items():
        lines.append(f"  {name:<18} {stat['samples']:>6} samples, noise {stat['noise']:.3g} "
                     f"{stat['unit']}, RMS residual {stat['rms_residual']:.3g} {stat['unit']}")
    lines += [
        f"RMS speed error {_num(result.rms_speed_error, '{:.4g}', ' m/s')} over "
        f"{result.comparison.speed_samples} speed samples (reduced chi-square "
        f"{result.reduced_chi_square:.3g} over {result.samples} samples of all channels); "
        f"{result.evaluations} simulated runs",
    ]
    from cvtsim.analysis.calibration.coast import coast_line  # noqa: PLC0415

    for o in result.comparison.overlays:
        lines.append(f"  {o.source}: run starts at {o.start_time:.3f} s; time to "
                     f"{o.distance:.5g} m: log {_num(o.measured_time_to_distance, '{:.3f}')} s, "
                     f"model {_num(o.simulated_time_to_distance, '{:.3f}')} s")
        if result.use_coast and o.coast is not None:
            lines.append(f"  {o.source}: {coast_line(o.coast)}"
                         + (" (the coast alone fitted)" if result.use_coast == "only" else ""))
    if not result.success:
        lines.append(f"the fit did not converge: {result.message}")
    if result.idle_source != "file":
        lines.append(f"idle speed {result.idle_speed:.0f} rpm, "
                     + ("read from the log(s)" if result.idle_source == "log" else "given"))
    for w in result.warnings:
        lines.append(f"warning: {w}")
    return "\n".join(lines)


def log_notes(logs) -> list[str]:
    """One line each: what the reading of ``logs`` did not trust, and a run
    cut by the end of its log."""
    lines = []
    for log in logs:
        lines += [f"note: {log.source}: {note}" for note in log.notes]
        pull = log.run_pull
        if pull is not None and not pull.complete:
            lines.append(f"note: {log.source}: the run (pull {log.pull + 1}) is cut by the end of "
                         "the log: the driver had not lifted when the logger stopped")
    return lines


def _log_options(command):
    command = click.option(
        "--run", "run", default=None, metavar="N|all",
        help="Which pull of the log is the run (cvtsim log LOG lists them): its number, 1 for "
             "the first, or all (every complete pull, fitted together); default: the first "
             "complete pull.")(command)
    command = click.option(
        "--window", default=None, metavar="START:END",
        help="The run's time window on the log's clock, e.g. 12.5:19 (s); default: the pull "
             "(--run), from where the wheels leave zero to where the driver lifts.")(command)
    return log_read_options(command)


def log_read_options(command):
    """The options that say how to read a log: ``--channel`` and ``--unit``."""
    command = click.option(
        "--unit", multiple=True, metavar="CHANNEL=UNIT",
        help="A channel's unit where the header gives none or a wrong one, e.g. speed=mph.")(command)
    return click.option(
        "--channel", multiple=True, metavar="CHANNEL=COLUMN",
        help=f"Which column holds a channel ({', '.join(CHANNELS)}, gps_quality, "
             "gps_satellites), e.g. wheel_speed_rpm=RPM2; a ratio for a sensor counting a "
             "secondary or a gear, e.g. wheel_speed_rpm=RPM2*0.5.")(command)


@click.command("compare-log")
@click.argument("vehicle", metavar="VEHICLE")
@click.argument("logs", nargs=-1, required=True, metavar="LOG...")
@_log_options
@click.option("--distance", default=None, metavar="D",
              help="The distance of the time-to-distance figure, e.g. '150 ft' "
                   "(default: the file's run.distance).")
@click.option("--csv", "csv_path", default=None, metavar="FILE",
              help="Write every measured sample beside the model's value to FILE.")
@click.option("--plot", "plot_path", default=None, metavar="FILE",
              help="Draw speed, distance, engine speed, wheel speed and the shift curve to FILE "
                   "(.png, .svg, .pdf).")
@click.option("--force", is_flag=True, help="Overwrite the --csv and --plot files if they exist.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
@set_option
def compare_log_command(vehicle, logs, channel, unit, window, run, distance, csv_path, plot_path,
                        force, as_json, sets):
    """Overlay logged runs on the model's run of VEHICLE ('reference': the
    packaged car): speed and distance over time, and the shift curve (engine
    speed against vehicle speed) with the model's CVT phases; print the RMS
    speed error, the time to the distance and the engine speed in the
    shifting phase. Each log's start is fitted, nothing else.

    \b
    Examples:
      cvtsim compare-log my_car.toml run3.csv
      cvtsim compare-log my_car.toml rc_export.log --channel engine_speed_rpm=RPM --plot run3.png
      cvtsim compare-log baja2025 tune4.log --set helix_angle=28deg --set cvt_model=parts
    """
    from cvtsim.analysis.calibration.overlay import compare_log  # noqa: PLC0415

    loaded = _load_vehicle(vehicle, sets)
    length = loaded.settings.distance if distance is None else \
        QuantityParam("length").convert(distance, _param("--distance"), None)
    parsed = read_logs(logs, channel, unit, window, run)
    _check_outputs(force, **{"--csv": csv_path, "--plot": plot_path})
    result = compare_log(loaded.vehicle, parsed, name=loaded.name, distance=length)
    if csv_path is not None:
        write_text(csv_path, result.to_csv(), "--csv")
    _finish(result, as_json, format_comparison, parsed, plot_path,
            (("samples", csv_path), ("figure", plot_path)))


def _param(name):
    return click.Option([name])


def _bounds_map(values, free) -> dict:
    from cvtsim.errors import UnitError  # noqa: PLC0415
    from cvtsim.io.vehiclefile import FIELD_SECTION, SCHEMA  # noqa: PLC0415
    from cvtsim.units import parse_quantity  # noqa: PLC0415

    out = {}
    for name, text in _pairs(values, "--bound", "LOWER:UPPER").items():
        if name not in free:
            raise CliError(f"--bound = {name}={text}: {name} is not among --free")
        kind = SCHEMA[FIELD_SECTION[name]][name]
        lo, sep, hi = text.partition(":")
        if not sep:
            raise CliError(f"--bound = {name}={text}: must be {name}=LOWER:UPPER")
        try:
            b = tuple(parse_quantity(float(p) if _is_number(p) else p.strip(), kind, "--bound")
                      for p in (lo, hi))
        except UnitError as error:
            raise CliError(f"--bound = {name}={text}: {error.allowed}") from None
        if not b[0] < b[1]:
            raise CliError(f"--bound = {name}={text}: the lower bound must be below the upper")
        out[name] = b
    return out


@click.command("fit")
@click.argument("vehicle", metavar="VEHICLE")
@click.argument("logs", nargs=-1, required=True, metavar="LOG...")
@click.option("--free", required=True, metavar="A,B,...",
              help="The vehicle inputs to fit, e.g. engagement_speed,shift_speed,"
                   "rolling_resistance_coefficient.")
@click.option("--bound", multiple=True, metavar="INPUT=LOWER:UPPER",
              help="A free input's bounds, e.g. engagement_speed=1700:2100 (default: a range about "
                   "the file's value that the vehicle allows).")
@click.option("--use", "use", default=None, metavar="CHANNELS",
              help="Fit to these channels only, e.g. speed,engine_speed_rpm (default: all the "
                   "logs have).")
@_log_options
@click.option("--use-coast/--no-use-coast", "use_coast", default=None,
              help="Fit the coast after each run's lift too (a coast-down test: it tells "
                   "rolling resistance from drag); default: on where a run has a coast and "
                   "rolling_resistance_coefficient, drag_coefficient or frontal_area is free.")
@click.option("--coast-only", is_flag=True,
              help="Fit the coasts alone, not the pulls (free only road-load inputs).")
@click.option("--idle-speed", "idle_speed", default=None, metavar="SPEED",
              help="The fit's idle speed, e.g. 1900 (rpm) or '1900 rpm' (default: read from "
                   "the logs before the run).")
@click.option("--out", "out_path", default=None, metavar="FILE",
              help="Write the calibrated vehicle file (TOML) to FILE.")
@click.option("--plot", "plot_path", default=None, metavar="FILE",
              help="Draw the logs against the fitted model to FILE (.png, .svg, .pdf).")
@click.option("--force", is_flag=True, help="Overwrite the --out and --plot files if they exist.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
@set_option
def fit_command(vehicle, logs, free, bound, use, channel, unit, window, run, use_coast, coast_only,
                idle_speed, out_path, plot_path, force, as_json, sets):
    """Fit vehicle inputs of VEHICLE ('reference': the packaged car) to one
    or more logged runs of that car by bounded least squares, on every
    channel the logs have, weighted by each channel's noise. Prints each
    input's value, standard error and their correlation (and says when two
    cannot be told apart); --out writes the calibrated vehicle file.

    \b
    Examples:
      cvtsim fit my_car.toml run3.csv --free engagement_speed,shift_speed
      cvtsim fit my_car.toml run3.csv run4.csv --free shift_speed,tyre_radius --out calibrated.toml
      cvtsim fit my_car.toml session.csv --free rolling_resistance_coefficient,drag_coefficient --use-coast
    """
    from cvtsim.analysis.calibration.bounds import check_free  # noqa: PLC0415
    from cvtsim.analysis.calibration.calibrated import write_calibrated_vehicle  # noqa: PLC0415
    from cvtsim.analysis.calibration.fitting import fit  # noqa: PLC0415

    names = [n.strip() for n in free.split(",") if n.strip()]
    if not names:
        raise CliError(f"--free = {free}: name at least one vehicle input, e.g. shift_speed")
    try:
        names = check_free(names)
    except ValueError as error:
        raise CliError(f"--free = {free}: {getattr(error, 'value', '')}: "
                       f"{getattr(error, 'allowed', error)}") from None
    bounds = _bounds_map(bound, names)
    if idle_speed is not None:
        idle_speed = QuantityParam("engine_speed").convert(idle_speed, _param("--idle-speed"), None)
    use_channels = _channels_option(use, "--use")
    if coast_only:
        if use_coast is False:
            raise CliError("--coast-only: fits the coasts alone; it cannot go with --no-use-coast")
        use_coast = "only"
    if sets and out_path is not None:
        raise CliError(f"--set = {sets[0]}: --out writes the vehicle file's own inputs with the "
                       "fitted ones; put the --set inputs in the file first, or leave out --out")
    loaded = _load_vehicle(vehicle, sets)
    parsed = read_logs(logs, channel, unit, window, run)
    _check_outputs(force, **{"--out": out_path, "--plot": plot_path})
    result = fit(loaded.vehicle, parsed, names, bounds=bounds, channels=use_channels,
                 name=loaded.name, distance=loaded.settings.distance, idle_speed=idle_speed,
                 use_coast=use_coast)
    if out_path is not None:
        try:
            write_calibrated_vehicle(result, out_path,
                                     None if vehicle == REFERENCE_WORD else vehicle, force=True)
        except OSError as error:
            raise CliError(f"--out = {out_path}: cannot write ({error.strerror or error})") from None
    _finish(result, as_json, format_fit, parsed, plot_path,
            (("calibrated vehicle", out_path), ("figure", plot_path)))


def _finish(result, as_json, text, parsed, plot_path, written) -> None:
    """The end of compare-log and fit: the figure drawn (``--plot``), then the
    result as JSON, or as ``text(result)`` with the logs' notes and the files
    written (``written``: (what, path or None) pairs)."""
    if plot_path is not None:
        _save_plot(result, plot_path)
    if as_json:
        click.echo(result.to_json())
        return
    click.echo(text(result))
    for line in log_notes(parsed):
        click.echo(line)
    for what, path in written:
        if path is not None:
            click.echo(f"{what} written to {path}")


def report_log_options(command):
    """``cvtsim report``'s options for logged runs: ``--log`` (repeatable),
    ``--fit-free`` and compare-log's ``--channel``, ``--unit``, ``--window``."""
    command = click.option(
        "--fit-free", "fit_free", default=None, metavar="A,B,...",
        help="Fit these vehicle inputs to the --log runs first (as cvtsim fit --free, with "
             "its default bounds, on every channel): the report is then of the calibrated "
             "vehicle, with the fit's table.")(command)
    command = _log_options(command)
    return click.option(
        "--log", "logs", multiple=True, metavar="LOG",
        help="A logged run of the car (CSV or RaceCapture export; repeatable): the report adds "
             "it against the model, as compare-log does.")(command)


def report_logs(logs, channel, unit, window, fit_free, run=None):
    """``(logs read, inputs to fit)`` for ``cvtsim report`` (None for either
    when not given); every problem a one-line CliError or LogError."""
    from cvtsim.errors import ParameterError  # noqa: PLC0415

    if not logs:
        for option, given in (("--channel", channel), ("--unit", unit), ("--window", window),
                              ("--run", run), ("--fit-free", fit_free)):
            if given or isinstance(given, str):  # an empty --window or --fit-free too
                shown = given if isinstance(given, str) else " ".join(given)
                raise CliError(f"{option} = {shown}: applies to logged runs; give them with --log")
        return None, None
    free = None
    if fit_free is not None:
        from cvtsim.report.logs import check_fit_free  # noqa: PLC0415

        try:
            free = check_fit_free(fit_free)
        except ParameterError as error:
            which = "" if error.value == fit_free else f"{error.value}: "
            raise CliError(f"--fit-free = {fit_free}: {which}{error.allowed}") from None
    return read_logs(list(logs), channel, unit, window, run), free


def register(group) -> None:
    """Add the log commands to a click group."""
    group.add_command(compare_log_command)
    group.add_command(fit_command)
