"""``cvtsim risk``: one design's slip probability, time distribution and
sensitivity over uncertain inputs, a thin shell over
:func:`cvtsim.analysis.uncertainty.risk.risk`. Registered on the ``cvtsim``
group by :func:`register`."""

from __future__ import annotations

import click

from cvtsim.cli._common import (
    CliError,
    check_csv,
    csv_options,
    emit,
    fixed,
    json_option,
    key_value,
    load,
    ratio_option,
    set_option,
    vehicle_argument,
)

#: The width of the text histogram's longest bar.
BAR = 40


@click.command("risk")
@vehicle_argument
@ratio_option
@click.option("--uncertain", "uncertain_path", metavar="FILE", default=None,
              help="A TOML file with an [uncertain] table (a study file will do): the "
                   "inputs not known exactly and how to sample them.")
@click.option("--vary-uncertain", "vary", multiple=True, metavar="KEY=DIST",
              help="An uncertain input, e.g. static_friction=normal:0.9:0.08, "
                   "'mass=uniform:220 kg:235 kg', engagement_speed=triangular:1700:1800:1950 "
                   "or drag_coefficient=lognormal:0.8:0.1; repeatable (added to --uncertain's).")
@click.option("--samples", type=click.IntRange(1, 1_000_000), default=None,
              help="How many samples (default: the file's, else 512).")
@click.option("--seed", type=click.IntRange(0), default=None,
              help="The samples' seed (default: the file's, else 0).")
@click.option("--sensitivity", type=click.IntRange(0, 65536), default=None, metavar="N",
              help="Base samples of the Sobol' indices (0: none; default: the file's, else 128).")
@csv_options("Write one row a sample (its inputs, time, slip flag) to FILE.")
@click.option("--workers", type=click.IntRange(1, 256), default=None,
              help="Worker processes for large batches (default: one per CPU).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run the samples on a dask.distributed scheduler, e.g. tcp://127.0.0.1:8786.")
@json_option
@set_option
def risk_command(vehicle, sets, ratio, uncertain_path, vary, samples, seed, sensitivity,
                 csv_path, force, workers, scheduler, as_json):
    """One design over uncertain inputs: the run from rest at the gearbox
    ratio (or --ratio) on every sample, the probability that the tyres spin
    (with its confidence interval), the traversal time's distribution, and
    the Sobol' indices of the time and of the slip to each input, ranked:
    what to measure first.

    \b
    Examples:
      cvtsim risk --ratio 8.03 --vary-uncertain static_friction=normal:0.9:0.05
      cvtsim risk baja2025 --uncertain examples/robust-reference.toml --json
      cvtsim risk --vary-uncertain static_friction=uniform:0.8:1.0 --samples 2048 --csv -
    """
    import dataclasses  # noqa: PLC0415

    from cvtsim.analysis.uncertainty.risk import risk  # noqa: PLC0415
    from cvtsim.io.uncertainfile import (  # noqa: PLC0415
        Uncertainty,
        load_uncertain,
        parse_distribution_text,
    )

    check_csv(csv_path, force, as_json)
    if uncertain_path is None and not vary:
        raise CliError("--uncertain: give a file with an [uncertain] table, or "
                       "--vary-uncertain KEY=DIST (e.g. static_friction=normal:0.9:0.08)")
    if workers is not None and scheduler is not None:
        raise CliError(f"--workers = {workers}: applies to local worker processes only, "
                       "not with --scheduler")
    loaded = load(vehicle, ratio, sets)
    car = loaded.vehicle
    spec = load_uncertain(uncertain_path, car) if uncertain_path else Uncertainty(())
    inputs = {i.name: i for i in spec.inputs}
    for text in vary:
        key, value = key_value(text, "--vary-uncertain", "KEY=DIST, e.g. "
                               "static_friction=normal:0.9:0.08")
        inputs[key] = parse_distribution_text(key, value, car)
    changes = {k: v for k, v in (("samples", samples), ("seed", seed),
                                 ("sensitivity", sensitivity)) if v is not None}
    spec = dataclasses.replace(spec, inputs=tuple(inputs.values()), **changes)
    result = risk(car, spec, None, loaded.settings, executor=scheduler, workers=workers,
                  name=loaded.name)
    emit(result, as_json, lambda: format_risk(result), csv_path, "samples")


def format_risk(result) -> str:
    """The readable summary of a :class:`~cvtsim.analysis.uncertainty.result.RiskResult`."""
    from cvtsim.analysis.uncertainty.result import percent  # noqa: PLC0415

    u = result.uncertainty
    data = result.json_data()
    lines = [result.name, f"gearbox ratio {result.gearbox_ratio:.4f}, run from rest over "
             f"{u.samples} samples ({u.sampling}, seed {u.seed}) of:"]
    width = max(len(i.name) for i in u.inputs)
    lines += [f"  {i.name:<{width}}  {i.describe()}" for i in u.inputs]
    for a, b, rho in u.correlation:
        lines.append(f"  rank correlation {a} ~ {b}: {rho:g}")
    low, high = result.slip_interval
    lines += ["", f"  slip probability    {percent(result.slip_probability)} "
                  f"({100 * u.confidence:g} % interval {percent(low)} to {percent(high)}, "
                  f"{u.interval})",
              f"  cannot start        {percent(data['cannot_start'])}",
              f"  did not finish      {percent(data['not_completed'])}"]
    if data["valid_samples"] < u.samples:
        lines.append(f"  not a vehicle       {u.samples - data['valid_samples']} samples "
                     "(left out)")
    time = data["traversal_time"]
    levels = ", ".join(f"{k} {fixed(time[k], 4)}" for k in time if k.startswith("p"))
    lines.append(f"  traversal time [s]  mean {fixed(time['mean'], 4)}; {levels}")
    lines += histogram_lines(result.counts, result.edges)
    if result.sensitivity is not None:
        lines += [""] + sensitivity_lines(result.sensitivity)
    return "\n".join(lines)


def histogram_lines(counts, edges) -> list[str]:
    """The time histogram as text bars."""
    if not len(counts):
        return []
    top = max(int(max(counts)), 1)
    return [f"    {edges[k]:8.4f}-{edges[k + 1]:.4f} s {c:>6} {'#' * round(BAR * c / top)}"
            .rstrip() for k, c in enumerate(counts)]


def sensitivity_lines(sensitivity) -> list[str]:
    """The Sobol' indices as a table (total, first order in brackets) and
    the inputs ranked: what to measure first."""
    outputs = list(sensitivity.indices)
    width = max(len(n) for n in sensitivity.inputs)
    cols = [max(len(o), 13) for o in outputs]
    lines = [f"Sobol' indices, total (first order), {sensitivity.runs} runs:",
             f"  {'':<{width}}  " + "  ".join(f"{o:>{w}}" for o, w in zip(outputs, cols))]
    for name in sensitivity.inputs:
        cells = [f"{sensitivity.indices[o][name]['ST']:.2f} "
                 f"({sensitivity.indices[o][name]['S1']:.2f})" for o in outputs]
        lines.append(f"  {name:<{width}}  " + "  ".join(f"{c:>{w}}"
                                                        for c, w in zip(cells, cols)))
    lines.append("measure first: " + ", then ".join(sensitivity.measure_first()))
    return lines


def register(group: click.Group) -> None:
    """Add ``risk`` to the ``cvtsim`` command group."""
    group.add_command(risk_command)
