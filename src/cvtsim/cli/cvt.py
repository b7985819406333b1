"""``cvtsim cvt``: the CVT from its parts (docs/cvt-parts.md): the
engagement speed at rest, the static shift curve at full throttle as a
table and a plot, and the paper's equivalent engagement and shift speeds.
Registered on the :func:`cvtsim.cli.main.cli` group by :func:`register`."""

from __future__ import annotations

import json

import click

from cvtsim.cli._common import (
    CliError,
    check_new_file,
    fixed,
    json_option,
    load,
    ratio_option,
    set_option,
    vehicle_argument,
)

#: The figure formats ``--plot`` writes.
PLOT_FORMATS = ("png", "svg", "pdf")


def format_cvt(curve, name: str) -> str:
    """The readable summary of a :class:`cvtsim.analysis.cvt_curve.CvtCurve`."""
    lines = [name, f"CVT from its parts, full throttle, gearbox ratio {curve.gearbox_ratio:.4f}",
             "",
             f"  engagement speed at rest  {curve.engagement_speed:7.1f} rpm  "
             f"(the paper's model: engagement_speed = {curve.paper_engagement_speed:.1f} rpm)",
             f"  shift speed, mean         {curve.shift_speed:7.1f} rpm  "
             f"(the paper's model: shift_speed = {curve.paper_shift_speed:.1f} rpm)",
             f"  shift begins at           {curve.shift_start:7.1f} rpm, ends at "
             f"{curve.shift_end:.1f} rpm",
             f"  the run's interpolant     within {curve.fit_error:.2f} rpm of the curve (eq R2)",
             _flare_line(curve),
             "",
             "  cvt ratio  engine speed  road speed  primary force  secondary force  belt",
             "          -           rpm         m/s              N                N"]
    for row in curve.rows:
        lines.append(f"  {fixed(row['cvt_ratio'], 4):>9}  {fixed(row['engine_speed_rpm'], 1):>12}"
                     f"  {fixed(row['road_speed'], 3):>10}  {fixed(row['primary_force'], 1):>13}"
                     f"  {fixed(row['secondary_force'], 1):>15}  "
                     f"{'slips' if row['belt_slips'] else 'grips'}")
    if any(row["belt_slips"] for row in curve.rows):
        lines += ["", "  slips: the engine's torque is above the belt's capacity there (eq B5; "
                      "docs/cvt-parts.md)"]
    return "\n".join(lines)


def _flare_line(curve) -> str:
    """The clutch at rest: its flare speed (eq K3) and the torque it passes."""
    if curve.flare_speed is None:
        return (f"  flare speed at rest       - (the slipping clutch passes only "
                f"{curve.flare_torque:.2f} N m at the governed speed, below the engine's; "
                f"belt_friction {curve.least_friction:.3g} would hold it by the shift's start)")
    return (f"  flare speed at rest       {curve.flare_speed:7.1f} rpm, the slipping clutch "
            f"passing {curve.flare_torque:.2f} N m (eq K3; clutch_model = \"parts\")")


def check_plot_path(path: str | None, force: bool) -> None:
    """``--plot``, before any work: a figure format, a new file or ``--force``."""
    if path is None:
        return
    if path.rsplit(".", 1)[-1].lower() not in PLOT_FORMATS or "." not in path:
        raise CliError(f"--plot = {path}: must end in " + ", ".join(
            f".{f}" for f in PLOT_FORMATS))
    check_new_file(path, force, "--plot")


@click.command("cvt")
@vehicle_argument
@ratio_option
@click.option("--points", type=click.IntRange(2, 1001), default=11, show_default=True,
              help="Rows of the shift curve's table, from the low stop to the high stop.")
@click.option("--plot", "plot_path", default=None, metavar="FILE",
              help="Draw the shift curve to FILE (.png, .svg or .pdf).")
@click.option("--force", is_flag=True, help="Overwrite the --plot file if it exists.")
@json_option
@set_option
def cvt_command(vehicle, sets, ratio, points, plot_path, force, as_json):
    """The CVT from its parts ([cvt.parts]): the engagement speed at rest,
    the shift curve at full throttle (CVT ratio, engine speed, road speed at
    the gearbox ratio, the primary's and the secondary's clamping forces)
    and the paper's equivalents, engagement_speed and shift_speed (the mean
    engine speed over the shift). --set reaches the parts, e.g.
    --set helix_angle=28deg or --set helix=gx9-28.

    \b
    Examples:
      cvtsim cvt baja2025
      cvtsim cvt baja2025 --set "helix_angle=28 deg" --json
      cvtsim cvt baja2025 --plot shift.png
    """
    from cvtsim.analysis.cvt_curve import cvt_curve  # noqa: PLC0415

    check_plot_path(plot_path, force)
    loaded = load(vehicle, ratio, sets)
    if loaded.vehicle.cvt_parts is None:
        raise CliError(f"{vehicle or 'reference'}: has no [cvt.parts] table; "
                       "cvtsim cvt describes a CVT from its parts (docs/cvt-parts.md)")
    curve = cvt_curve(loaded.vehicle, points)
    if plot_path is not None:
        from cvtsim.viz.cvt_plots import plot_shift_curve  # noqa: PLC0415
        from cvtsim.viz.log_plots import save_figure  # noqa: PLC0415

        try:
            save_figure(plot_shift_curve(curve), plot_path)
        except OSError as error:
            raise CliError(f"--plot = {plot_path}: cannot write "
                           f"({error.strerror or error})") from None
    if as_json:
        click.echo(json.dumps({"vehicle": loaded.name, **curve.to_dict()}, indent=2))
        return
    click.echo(format_cvt(curve, loaded.name))
    if plot_path is not None:
        click.echo(f"\nshift curve drawn to {plot_path}")


def register(group: click.Group) -> None:
    """Add ``cvt`` to the ``cvtsim`` command group."""
    group.add_command(cvt_command)
