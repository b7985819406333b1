"""Logs against the model (``cvtsim compare-log``): each log's start fitted,
nothing else; the measured channels beside the simulated ones at their
sample times, the shift curve, and the error figures; the coast after the
run's lift against the model's coast (its initial speed fitted, nothing else,
unless a fit used it)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtsim.analysis.calibration.channels import FIT_CHANNELS, PreparedChannel, check_channels
from cvtsim.analysis.calibration.coast import (
    coast_figures,
    coast_overlay,
    prepare_coast,
)
from cvtsim.analysis.calibration.problem import Problem, as_logs, solve
from cvtsim.analysis.calibration.trace import SimTrace
from cvtsim.constants import (
    BAJA_DISTANCE,
    LOG_CHANNEL_UNITS,
    road_speed_from_wheel_rpm,
    wheel_rpm_from_road_speed,
)
from cvtsim.io.logs import Log
from cvtsim.params.vehicle import Vehicle
from cvtsim.physics.cvt import PHASES, SHIFTING
from cvtsim.results.export import Column, Exportable, significant_cell, text_cell


@dataclass(frozen=True)
class LogOverlay:
    """One log against the simulated run, aligned at the run's start.

    ``measured`` maps a channel to ``(time since start [s], values)``; the
    speed is the logged one or, without it, the wheel speed times the tyre
    radius (``speed_source`` says which); the distance the logged one
    (from the start) or the measured speed integrated. ``simulated`` holds the
    simulated series (``time``, ``speed``, ``distance``, ``engine_speed``,
    ``phase``, ``wheel_speed_rpm``) over the log's run; ``at_samples`` the simulated value of each
    measured channel at its sample times.
    """

    source: str
    start_time: float  #: the run's (fitted) start on the log's clock [s]
    duration: float  #: length of the run [s]
    measured: dict
    speed_source: str  #: "speed", "wheel_speed_rpm" or "none"
    distance_source: str  #: "distance", "integrated speed" or "none"
    simulated: dict
    at_samples: dict
    rms_speed_error: float | None  #: [m/s]
    rms_engine_speed_error: float | None  #: [rpm]
    distance: float  #: the distance of the time-to-distance figures [m]
    measured_time_to_distance: float | None  #: [s]
    simulated_time_to_distance: float | None  #: [s]
    measured_shifting_engine_speed: float | None  #: mean in the model's shifting phase [rpm]
    #: the model's shift speed (from parts: its mean at the same samples) [rpm]
    simulated_shifting_engine_speed: float | None
    phases: tuple  #: the simulated run's PhaseSpans
    #: engine speed [rpm] against vehicle speed [m/s]: ``measured_speed`` and
    #: ``measured_engine_speed`` (the measured speed at each engine sample),
    #: ``simulated_speed``, ``simulated_engine_speed``, ``simulated_phase``
    shift_curve: dict
    #: the coast after the lift against the model's
    #: (:func:`~cvtsim.analysis.calibration.coast.coast_overlay`), or None
    coast: dict | None = None

    def residuals(self) -> dict:
        """Each measured channel's residual, log less model, at its samples:
        ``{channel: (time since the start [s], residual in LOG_CHANNEL_UNITS)}``."""
        return {c: (t, v - self.at_samples[c]) for c, (t, v) in self.measured.items()}

    def figures(self) -> dict:
        diff = None
        if self.measured_time_to_distance is not None and self.simulated_time_to_distance is not None:
            diff = self.simulated_time_to_distance - self.measured_time_to_distance
        return {
            "source": self.source,
            "start_time": self.start_time,
            "duration": self.duration,
            "speed_source": self.speed_source,
            "distance_source": self.distance_source,
            "rms_speed_error": self.rms_speed_error,
            "rms_engine_speed_error_rpm": self.rms_engine_speed_error,
            "distance": self.distance,
            "measured_time_to_distance": self.measured_time_to_distance,
            "simulated_time_to_distance": self.simulated_time_to_distance,
            "time_to_distance_error": diff,
            "measured_shifting_engine_speed_rpm": self.measured_shifting_engine_speed,
            "simulated_shifting_engine_speed_rpm": self.simulated_shifting_engine_speed,
            "samples": {c: int(len(v[0])) for c, v in self.measured.items()},
            **({} if self.coast is None else {"coast": coast_figures(self.coast)}),
        }


@dataclass(frozen=True)
class LogComparison(Exportable):
    """Logs against the simulated run of one vehicle (``cvtsim compare-log``)."""

    name: str
    vehicle: Vehicle
    overlays: tuple

    @property
    def rms_speed_error(self) -> float | None:
        """RMS speed error over every log's speed samples [m/s]."""
        return _pooled_rms([(o.measured.get("speed"), o.at_samples.get("speed"))
                            for o in self.overlays])

    @property
    def speed_samples(self) -> int:
        """How many speed samples :attr:`rms_speed_error` is over (the wheel
        speed's, for a log without a speed)."""
        return sum(len(o.measured["speed"][0]) for o in self.overlays if "speed" in o.measured)

    def summary(self) -> dict:
        return {"vehicle": self.name, "rms_speed_error": self.rms_speed_error,
                "logs": [o.figures() for o in self.overlays]}

    def json_data(self) -> dict:
        return self.summary()

    def table(self) -> list[Column]:
        """One row a measured sample: ``log, channel, time [s], measured,
        simulated, unit, phase`` (the simulated phase at that time)."""
        rows = {name: [] for name in ("log", "channel", "time", "measured", "simulated", "unit",
                                      "phase")}
        for o in self.overlays:
            phases = o.at_samples.get("_phase", {})
            for channel, (t, values) in o.measured.items():
                n = len(t)
                ph = phases.get(channel)
                rows["log"] += [o.source] * n
                rows["channel"] += [channel] * n
                rows["time"] += list(t)
                rows["measured"] += list(values)
                rows["simulated"] += list(o.at_samples[channel])
                rows["unit"] += [LOG_CHANNEL_UNITS[channel]] * n
                rows["phase"] += [PHASES[int(p)] for p in ph] if ph is not None else [""] * n
        return [Column("log", None, rows["log"], text_cell),
                Column("channel", None, rows["channel"], text_cell),
                Column("time", "s", rows["time"], significant_cell(6)),
                Column("measured", None, rows["measured"], significant_cell(8)),
                Column("simulated", None, rows["simulated"], significant_cell(8)),
                Column("unit", None, rows["unit"], text_cell),
                Column("phase", None, rows["phase"], text_cell)]

    def plot(self, kind: str = "overview", **kwargs):
        """Forward to :func:`cvtsim.viz.log_plots.plot_comparison`."""
        from cvtsim.viz import log_plots as plots_log  # noqa: PLC0415

        return plots_log.plot_comparison(self, kind=kind, **kwargs)


def _pooled_rms(pairs) -> float | None:
    errors = [np.asarray(m[1]) - np.asarray(s) for m, s in pairs if m is not None and len(m[1])]
    if not errors:
        return None
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(e * e)))


def _overlay(problem: Problem, vehicle: Vehicle, trace: SimTrace, log: Log, start: float,
             prep: list[PreparedChannel], distance: float, coast: dict | None = None) -> LogOverlay:
    duration = log.end_time - start
    measured, at_samples, phases_at = {}, {}, {}
    radius = vehicle.tyre_radius
    for ch in prep:
        keep = ch.time >= start
        t = ch.time[keep] - start
        v = ch.values[keep] - ch.zero(start)
        measured[ch.name] = (t, v)
        at_samples[ch.name] = trace.channel(ch.name, t, tyre_radius=radius)
        phases_at[ch.name] = trace.evaluate(t)["phase"]
    speed_source = "none"
    if "speed" in measured:
        speed_source = "speed"
    elif "wheel_speed_rpm" in measured:
        t, rpm = measured["wheel_speed_rpm"]
        measured["speed"] = (t, road_speed_from_wheel_rpm(rpm, radius))
        at_samples["speed"] = trace.channel("speed", t)
        phases_at["speed"] = trace.evaluate(t)["phase"]
        speed_source = "wheel_speed_rpm"
    distance_source = "none"
    if "distance" in measured:
        distance_source = "distance"
    elif "speed" in measured:
        t, v = measured["speed"]
        x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))]) if len(t) else t
        distance_source = "integrated speed"
        measured["distance"] = (t, x)
        at_samples["distance"] = trace.channel("distance", t)
        phases_at["distance"] = trace.evaluate(t)["phase"]
    # order the channels as FIT_CHANNELS
    measured = {c: measured[c] for c in FIT_CHANNELS if c in measured}
    at_samples = {c: at_samples[c] for c in measured}
    at_samples["_phase"] = {c: phases_at[c] for c in measured}

    grid_t = np.concatenate([trace.t[trace.t <= duration], [duration]])
    sim_values = trace.evaluate(grid_t)
    simulated = {"time": grid_t, "speed": sim_values["speed"], "distance": sim_values["distance"],
                 "engine_speed": sim_values["engine_speed"], "phase": sim_values["phase"],
                 "wheel_speed_rpm": wheel_rpm_from_road_speed(sim_values["wheel_speed"], radius)}

    rms_speed = None
    if "speed" in measured and len(measured["speed"][0]):
        e = measured["speed"][1] - at_samples["speed"]
        rms_speed = float(np.sqrt(np.mean(e * e)))
    rms_engine = None
    shifting_measured = None
    shifting_model = vehicle.shift_speed if any(
        p.name == PHASES[SHIFTING] and p.start_time <= duration for p in trace.run.phases) else None
    if "engine_speed_rpm" in measured and len(measured["engine_speed_rpm"][0]):
        t, n = measured["engine_speed_rpm"]
        e = n - at_samples["engine_speed_rpm"]
        rms_engine = float(np.sqrt(np.mean(e * e)))
        span = next((p for p in trace.run.phases if p.name == PHASES[SHIFTING]), None)
        if span is not None:
            inside = (t >= span.start_time) & (t <= min(span.end_time, duration))
            if inside.any():
                shifting_measured = float(np.mean(n[inside]))
                if vehicle.cvt_model == "parts":
                    # the parts' shift curve is no single speed: the model's
                    # mean at the same samples, beside the log's
                    shifting_model = float(np.mean(at_samples["engine_speed_rpm"][inside]))

    measured_ttd = _time_at(*measured["distance"], distance) if "distance" in measured else None
    sim_ttd = trace.time_at_distance(distance)
    if sim_ttd is not None and sim_ttd > duration:
        sim_ttd = None  # beyond the log's run: not compared
    shift_curve = {"simulated_speed": simulated["speed"],
                   "simulated_engine_speed": simulated["engine_speed"],
                   "simulated_phase": simulated["phase"]}
    if "engine_speed_rpm" in measured and "speed" in measured and len(measured["speed"][0]) > 1:
        tn, n = measured["engine_speed_rpm"]
        ts, vs = measured["speed"]
        inside = (tn >= ts[0]) & (tn <= ts[-1])
        shift_curve["measured_speed"] = np.interp(tn[inside], ts, vs)
        shift_curve["measured_engine_speed"] = n[inside]
    return LogOverlay(
        shift_curve=shift_curve,
        source=log.source, start_time=start, duration=duration, measured=measured,
        speed_source=speed_source, distance_source=distance_source, simulated=simulated,
        at_samples=at_samples, rms_speed_error=rms_speed, rms_engine_speed_error=rms_engine,
        distance=distance, measured_time_to_distance=measured_ttd,
        simulated_time_to_distance=sim_ttd, measured_shifting_engine_speed=shifting_measured,
        simulated_shifting_engine_speed=shifting_model,
        phases=tuple(p for p in trace.run.phases if p.start_time <= duration), coast=coast)


def _time_at(t, x, distance) -> float | None:
    """When a distance series first reaches ``distance`` (None if it does not)."""
    if t is None or len(t) < 2 or not np.max(x) >= distance:
        return None
    k = int(np.argmax(x >= distance))
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (distance - x[k - 1]) * (t[k] - t[k - 1]) / (x[k] - x[k - 1]))


def compare_log(vehicle: Vehicle, logs, *, name: str = "vehicle", distance: float = BAJA_DISTANCE,
                channels=None, noise: dict | None = None) -> LogComparison:
    """Each log against the vehicle's simulated run, each log's start fitted
    (nothing else): speed, distance and engine speed over time, the shift
    curve, the RMS speed error, the time to ``distance`` [m] (150 ft by
    default) and the engine speed in the shifting phase."""
    logs = as_logs(logs)
    problem = Problem(vehicle, logs, (), (), check_channels(channels), noise)
    x = solve(problem).x
    return comparison_at(problem, x, name, distance, coast=True)


def comparison_at(problem: Problem, x, name: str, distance: float,
                  coast: bool = False) -> LogComparison:
    """The logs of ``problem`` against its trial vehicle at ``x`` (with
    ``coast``, each run's coast too: from the initial speed ``problem``
    fitted, else from the logged speed at its start)."""
    vehicle = problem.trial_vehicle(problem.inputs(x))
    trace = problem.trace(x[:problem.n_inputs])
    fitted = {c.source: v0 for c, v0 in zip(problem.coasts, problem.coast_speeds(x))}
    overlays = []
    for log, t0, prep in zip(problem.logs, problem.starts(x), problem.prepared):
        found = None
        if coast:
            stretch = next((c for c in problem.coasts if c.source == log.source), None) or \
                prepare_coast(log, [ch.name for ch in prep], {}, prep, vehicle.tyre_radius)
            if stretch is not None:
                found = coast_overlay(stretch, vehicle, fitted.get(log.source, stretch.initial_speed), t0)
        overlays.append(_overlay(problem, vehicle, trace, log, t0, prep, distance, found))
    return LogComparison(name=name, vehicle=vehicle, overlays=tuple(overlays))
