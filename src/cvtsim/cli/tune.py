"""``cvtsim tune STUDY.toml``: a thin shell over :func:`cvtsim.analysis.tuning.tune.tune`.
Registered on the ``cvtsim`` group by :func:`register`."""

from __future__ import annotations

import math

import click

from cvtsim.cli import _common as cli

#: Pareto designs listed in the text (all are in --json and --csv).
PARETO_SHOWN = 15


@click.command("tune")
@click.argument("study_path", metavar="STUDY.toml")
@click.option("--csv", "csv_path", metavar="FILE", default=None,
              help="Write one row a design (inputs, every event's metric, slip flag and "
                   "points, score) to FILE. '-' prints it instead of the text.")
@click.option("--force", is_flag=True, help="Overwrite the --csv file if it exists.")
@click.option("--workers", type=click.IntRange(1, 256), default=None,
              help="Worker processes for large batches (default: one per CPU).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
@click.option("--vehicle", "vehicle", metavar="VEHICLE", default=None,
              help="Tune this vehicle (a file, or a built-in's name) instead of the one the "
                   "study names, e.g. a car calibrated by cvtsim fit.")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Set any input of the study's vehicle, e.g. --set shift_speed=3400 or "
                   "--set 'mass=250 kg'; repeatable.")
def tune_command(study_path, csv_path, force, workers, as_json, vehicle, sets):
    """Tune the drivetrain for the events: evaluate every combination of the
    study's design inputs in every event, refine the best designs to each
    input's resolution, and print the best design beside the vehicle's
    current one, event by event, and the Pareto front between the events.
    The study file format is in the user guide (docs/tuning.md).

    \b
    Examples:
      cvtsim tune examples/tune-baja2025.toml
      cvtsim tune examples/tune-reference.toml --csv designs.csv
      cvtsim tune my_study.toml --set mass=260kg --json
      cvtsim tune examples/tune-reference.toml --vehicle my_car_calibrated.toml
    """
    from cvtsim.analysis.tuning.tune import tune  # noqa: PLC0415
    from cvtsim.io.studyfile import load_study  # noqa: PLC0415

    cli.check_csv(csv_path, force, as_json)
    if vehicle is not None:
        import os  # noqa: PLC0415

        from cvtsim.io.builtins import BUILTINS, is_builtin  # noqa: PLC0415

        if not is_builtin(vehicle) and not os.path.isfile(vehicle):
            raise cli.CliError(f"--vehicle = {vehicle}: no such vehicle file, and not a "
                               f"built-in ({', '.join(BUILTINS)})")
    study = load_study(study_path, overrides=cli.parse_sets(sets) or None, vehicle=vehicle)
    bar = cli.progress_bar(length=max(1, study.grid_size * len(study.events)), label="tuning",
                   enabled=not as_json)
    with bar:
        def progress(done, total):
            bar.length = total
            bar.update(done - bar.pos)

        from cvtsim.solvers.exact.batch import keep_freed_heap  # noqa: PLC0415
        from cvtsim.solvers.executor import available_cpus  # noqa: PLC0415

        keep_freed_heap()  # (this command's own process: see keep_freed_heap)
        result = tune(study, progress=progress if bar.is_shown else None,
                      workers=workers or available_cpus())
        bar.finish()
    cli.emit(result, as_json, lambda: format_tune(result), csv_path, "designs")


def _cell(name: str, value) -> str:
    """A design input's value in the text: a catalogue's entry by its name,
    an engine speed to the rpm, the others to 4 decimals."""
    from cvtsim.io.studyparts import input_unit, shown_value  # noqa: PLC0415

    shown = shown_value(name, value)
    if isinstance(shown, str):
        return shown
    return cli.fixed(shown, 0 if input_unit(name) == "rpm" else 4)


def format_tune(result) -> str:
    """The best design beside the current one, event by event, and the Pareto front."""
    from cvtsim.analysis.tuning.scoring import above_weight, metric_name  # noqa: PLC0415
    from cvtsim.io.studyparts import input_unit  # noqa: PLC0415

    s = result.study
    n_grid = int((result.origin == "grid").sum())
    n_refined = int((result.origin == "refined").sum())
    lines = [s.name, f"{s.vehicle_name}; {n_grid} grid designs, {n_refined} refined, "
             f"{len(result)} in all with the current design ({int(result.feasible.sum())} "
             f"feasible); points: {s.normalisation}", ""]
    best, cur = result.best, result.current
    width = 34
    lines.append(f"{'':<{width}} {'best':>12} {'current':>12}")

    def row(label, b, c):
        lines.append(f"{label:<{width}} {b:>12} {c:>12}")

    def value(k, fn):
        return "-" if k is None else fn(k)

    for name in result.inputs:
        row(f"{name} [{input_unit(name)}]",
            value(best, lambda k: _cell(name, result.inputs[name][k])),
            _cell(name, result.inputs[name][cur]))
    for e in s.events:
        m = result.metrics[e.kind]
        row(f"{e.kind}: {e.metric.replace('_', ' ')} [{e.unit}]",
            value(best, lambda k: cli.fixed(m[k], 4)), cli.fixed(m[cur], 4))
        slip = result.wheel_slip[e.kind]
        row("  wheel slip", value(best, lambda k: "yes" if slip[k] else "no"),
            "yes" if slip[cur] else "no")
        row(f"  points (of {e.weight:g})",
            value(best, lambda k: cli.fixed(result.points[e.kind][k], 2)),
            cli.fixed(result.points[e.kind][cur], 2))
        if e.kind == "hill_climb" and result.steepest_grades:
            g = result.steepest_grades
            row("  steepest grade [deg]",
                cli.fixed(None if g.get("best") is None else math.degrees(g["best"]), 2),
                cli.fixed(None if g.get("current") is None else math.degrees(g["current"]), 2))
    total = sum(e.weight for e in s.events)
    row(f"score (of {total:g})", value(best, lambda k: cli.fixed(result.score[k], 2)),
        cli.fixed(result.score[cur], 2))
    if not result.feasible[cur]:
        lines.append(f"the current design is not feasible: {result.violation[cur]}")
        over = above_weight(s, result.points, cur)
        if over:
            lines.append(f"its points above the weight ({', '.join(over)}): it does better "
                         "there than the best feasible design, which sets the points")
    if best is None:
        lines.append("no design is feasible: " + _why_none(result))
        return "\n".join(lines + robust_lines(result))

    weighted = [e for e in s.events if e.weight > 0]
    front = sorted(result.pareto, key=lambda k: -result.score[k])
    lines += ["", f"Pareto front between {', '.join(e.kind for e in weighted)}: "
              f"{len(front)} designs" + (f" (the {PARETO_SHOWN} best shown; all in --csv "
                                         "and --json)" if len(front) > PARETO_SHOWN else "")]
    heads = [f"{n} [{input_unit(n)}]" for n in result.inputs]
    heads += [f"{metric_name(e)} [{e.unit}]" for e in weighted] + ["score"]
    widths = [max(10, len(h)) for h in heads]
    lines.append("  ".join(f"{h:>{w}}" for h, w in zip(heads, widths)))
    for k in front[:PARETO_SHOWN]:
        cells = [_cell(n, result.inputs[n][k]) for n in result.inputs]
        cells += [cli.fixed(result.metrics[e.kind][k], 4) for e in weighted]
        cells.append(cli.fixed(result.score[k], 2) + ("  <- best" if k == best else ""))
        lines.append("  ".join(f"{c:>{w}}" for c, w in zip(cells, widths)))
    return "\n".join(lines + robust_lines(result))


def robust_lines(result) -> list[str]:
    """A study's robust choice beside its nominal best, if it has an
    ``[uncertain]`` table: the slip probabilities, the events' figures
    reached on NN % of days, the objective, and what to measure first."""
    from cvtsim.analysis.uncertainty.result import percent  # noqa: PLC0415
    from cvtsim.analysis.uncertainty.stats import level_name  # noqa: PLC0415
    from cvtsim.io.studyparts import input_unit  # noqa: PLC0415

    r = result.robust
    if r is None:
        return []
    u, s = r.uncertainty, result.study
    limits = ", ".join(f"{k} at most {percent(p)}" for k, p in r.limits) or "none"
    lines = ["", f"Under uncertainty: {u.samples} samples ({u.sampling}, seed {u.seed}) of "
             f"{', '.join(u.names)}; objective: {u.objective}; slip limits: {limits}"]
    rows = (r.nominal_best, r.best)
    width = 34
    lines.append(f"{'':<{width}} {'nominal best':>12} {'robust best':>12}")

    def row(label, fn):
        lines.append(f"{label:<{width}} " + " ".join(
            f"{'-' if k is None else fn(k):>12}" for k in rows))

    for name in r.inputs:
        row(f"{name} [{input_unit(name)}]", lambda k: _cell(name, r.inputs[name][k]))
    c = r.stats.columns
    for e in s.events:
        row(f"{e.kind}: slip probability", lambda k: percent(c[f"{e.kind}_slip_probability"][k]))
        for q in u.quantiles:
            key = f"{e.kind}_{level_name(q)}"
            row(f"  {e.metric.replace('_', ' ')} {level_name(q)} [{e.unit}]",
                lambda k: cli.fixed(c[key][k], 4))
        row("  did not finish", lambda k: percent(c[f"{e.kind}_not_completed"][k]))
    row("score, expected", lambda k: cli.fixed(c["score_expected"][k], 2))
    for q in u.quantiles:
        row(f"score {level_name(q)}", lambda k: cli.fixed(c[f"score_{level_name(q)}"][k], 2))
    if r.best is None:
        lines.append("no design meets the slip limits")
    limited = next((s.event(k) for k, _ in r.limits), s.events[0])
    headline = r.headline(limited)
    if headline:
        lines.append(headline)
    first = r.measure_first()
    if first:
        lines.append("measure first: " + ", then ".join(first))
    return lines


def _why_none(result) -> str:
    reasons = {}
    for v in result.violation:
        reasons[v] = reasons.get(v, 0) + 1
    common = sorted(reasons.items(), key=lambda kv: -kv[1])[:3]
    return "; ".join(f"{count} designs: {text}" for text, count in common)


def register(group: click.Group) -> None:
    """Add ``tune`` to the ``cvtsim`` command group."""
    group.add_command(tune_command)
