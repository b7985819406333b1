"""The three gearbox ratios of ``cvtsim optimize`` (:func:`optimize`,
:class:`OptimumResult`): the analytical estimate (eq 8), the traction-limited
ratio and the ratio of least traversal time, the traversal time at each and
the paper's improvement figure (its Table I and 8.54 %)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from cvtsim.analysis.estimate import analytic_ratio
from cvtsim.analysis.min_time import MinimumTime, min_time_ratio
from cvtsim.analysis.sweep import SweepResult
from cvtsim.analysis.traction_limit import TractionLimit, solver_traction_limit, traction_limited_ratio
from cvtsim.params.vehicle import RunSettings, Vehicle
from cvtsim.results.export import Column, Exportable, json_ready, text_cell
from cvtsim.results.run import RunResult
from cvtsim.simulate import default_solver, simulate


@dataclass(frozen=True)
class OptimumResult(Exportable):
    """The three gearbox ratios of issue 3 and the traversal time [s] at each.

    ``improvement_percent`` is (t_analytic - t_traction_limited) / t_analytic
    * 100, the paper's 8.54 % (None if either time is missing).
    """

    analytic_ratio: float
    traction_limited_ratio: float | None
    min_time_ratio: float | None
    analytic_traversal_time: float | None
    traction_limited_traversal_time: float | None
    min_time_traversal_time: float | None
    improvement_percent: float | None
    traction: TractionLimit = field(repr=False, compare=False)
    minimum: MinimumTime = field(repr=False, compare=False)
    vehicle: Vehicle = field(repr=False, compare=False)
    settings: RunSettings = field(repr=False, compare=False)
    solver: str = "stepping"
    analytic_run: RunResult | None = field(default=None, repr=False, compare=False)

    @property
    def sweep(self) -> SweepResult:
        return self.minimum.sweep

    @property
    def traction_limited_run(self) -> RunResult | None:
        return self.traction.run

    def summary(self) -> dict:
        return json_ready({
            "analytic_ratio": self.analytic_ratio,
            "traction_limited_ratio": self.traction_limited_ratio,
            "min_time_ratio": self.min_time_ratio,
            "analytic_traversal_time": self.analytic_traversal_time,
            "traction_limited_traversal_time": self.traction_limited_traversal_time,
            "min_time_traversal_time": self.min_time_traversal_time,
            "improvement_percent": self.improvement_percent,
            "min_time_wheel_slip": self.minimum.wheel_slip,
            "traction_limit_status": self.traction.status,
            "traction_limit_message": self.traction.message,
            "slipping_ratio": self.traction.slipping_ratio,
            "slip_onset_speed": self.traction.onset_speed,
            "slip_onset_phase": self.traction.onset_phase,
            "ratio_tolerance": self.traction.tolerance,
            "distance": self.settings.distance,
            "solver": self.solver,
            "time_step": self.settings.time_step if self.solver == "stepping" else None,
        })

    def json_data(self) -> dict:
        return self.summary()

    def table(self) -> list[Column]:
        """One row an optimum (analytic, traction_limited, min_time): its
        gearbox ratio and traversal time; empty CSV cells where there is none."""
        names = ("analytic", "traction_limited", "min_time")
        return [Column("optimum", "-", list(names), text_cell),
                Column("gearbox_ratio", "-", [getattr(self, f"{n}_ratio") for n in names]),
                Column("traversal_time", "s",
                       [getattr(self, f"{n}_traversal_time") for n in names])]

    def text_table(self) -> str:
        """The optimum as text for the terminal."""
        def f(x, spec):
            return "-" if x is None else format(x, spec)
        lines = [
            f"{'':<24}{'gearbox ratio':>15}{'traversal time [s]':>20}",
            f"{'analytic (eq 8)':<24}{f(self.analytic_ratio, '.4f'):>15}"
            f"{f(self.analytic_traversal_time, '.4f'):>20}",
            f"{'traction-limited':<24}{f(self.traction_limited_ratio, '.4f'):>15}"
            f"{f(self.traction_limited_traversal_time, '.4f'):>20}",
            f"{'least time':<24}{f(self.min_time_ratio, '.4f'):>15}"
            f"{f(self.min_time_traversal_time, '.4f'):>20}",
            f"improvement of the traction-limited ratio over eq 8: {self.improvement_text()}",
        ]
        return "\n".join(lines)

    def improvement_text(self) -> str:
        """``improvement_percent`` as text ("1.37 %"), or "none" with the reason."""
        if self.improvement_percent is not None:
            return f"{self.improvement_percent:.2f} %"
        if self.analytic_traversal_time is None:
            why = "the run at eq 8's ratio does not cover the distance"
        elif not self.traction.found:
            why = self.traction.message
        else:
            why = "the run at the traction-limited ratio does not cover the distance"
        return f"none ({why})"

    def plot(self, **kwargs):
        """Draw with :func:`cvtsim.viz.plots.plot_sweep`, the optima marked;
        returns the Figure."""
        from cvtsim.viz import plots  # noqa: PLC0415

        return plots.figure_of(plots.plot_sweep(self.sweep, optimum=self, **kwargs))


def optimize(vehicle: Vehicle, settings: RunSettings | None = None,
             solver: str | None = None, *, progress=None) -> OptimumResult:
    """The analytical, traction-limited and least-time gearbox ratios, their
    traversal times and the paper's improvement figure (issue 3's
    ``cvtsim optimize``). No range is needed from the user."""
    settings = settings or RunSettings()
    solver = solver or default_solver()
    analytic = analytic_ratio(vehicle)
    analytic_run = simulate(vehicle, analytic, settings, solver)
    traction = traction_limited_ratio(vehicle, settings, solver)
    model_slipping = traction.slipping_ratio
    runs = 0  # the runs of the searches before the least-time one, for progress

    def counted(count):
        nonlocal runs
        runs = max(runs, count)
        if progress is not None:
            progress(count)

    if solver == "stepping":
        # One solver for both searches (see solver_traction_limit).
        traction = solver_traction_limit(vehicle, settings, traction, counted)
    done = runs
    minimum = min_time_ratio(vehicle, settings, solver, traction=traction,
                             progress=None if progress is None else
                             (lambda count: progress(done + count)))
    if solver == "stepping" and traction.found and minimum.wheel_slip is False \
            and minimum.ratio > traction.ratio:
        # A stepping run without slip above the grip/slip pair (the stepping
        # runs' slip need not be monotonic in the ratio): the traction limit
        # is searched again from there, so that no ratio the least-time
        # search ran without slip lies above it.
        done = runs + minimum.evaluations
        traction = solver_traction_limit(vehicle, settings, traction,
                                         None if progress is None else
                                         (lambda count: progress(done + count)),
                                         grips_at=minimum.ratio,
                                         model_slipping=model_slipping)
        t_run = traction.run.traversal_time if traction.run is not None else None
        if t_run is not None and (minimum.traversal_time is None
                                  or t_run < minimum.traversal_time):
            minimum = replace(minimum, ratio=traction.ratio, traversal_time=t_run,
                              wheel_slip=False, message="least traversal time found")
    t_analytic = analytic_run.traversal_time
    t_traction = traction.run.traversal_time if traction.found else None
    improvement = None
    if t_analytic is not None and t_traction is not None:
        improvement = (t_analytic - t_traction) / t_analytic * 100.0
    return OptimumResult(
        analytic_ratio=analytic,
        traction_limited_ratio=traction.ratio,
        min_time_ratio=minimum.ratio,
        analytic_traversal_time=t_analytic,
        traction_limited_traversal_time=t_traction,
        min_time_traversal_time=minimum.traversal_time,
        improvement_percent=improvement,
        traction=traction, minimum=minimum, vehicle=vehicle, settings=settings,
        solver=solver, analytic_run=analytic_run,
    )

