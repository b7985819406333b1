"""What each of the page's requests answers, composed from the Python API
(every figure from the model, none restated here), as JSON-ready dicts:

- :func:`run_data`: one run by the exact solver (:func:`cvtsim.simulate`):
  its summary (as ``cvtsim run --json``) and its time series;
- :func:`sweep_data`: traversal time against gearbox ratio over the ratio
  slider's range (:func:`cvtsim.sweep`, :data:`SWEEP_RATIOS` ratios; as
  ``cvtsim sweep --json`` gives its rows), which ratios slip, and eq 8's;
- :func:`optimum_data`: the three optima, as ``cvtsim optimize --json``;
- :func:`cvt_data`: the CVT's shift curve from its parts, as ``cvtsim cvt``
  (:func:`cvtsim.analysis.cvt_curve.cvt_curve`).

The sweep and the optima do not depend on the vehicle's own gearbox ratio:
they are kept for the last few cars (:class:`RatioFreeCache`), so that
moving the ratio slider redraws the run alone.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np

from cvtsim.analysis.cvt_curve import cvt_curve
from cvtsim.analysis.estimate import analytic_ratio
from cvtsim.analysis.optimum import optimize
from cvtsim.analysis.sweep import sweep
from cvtsim.app.vehicles import input_values, ratio_range
from cvtsim.io.vehiclefile import LoadedVehicle
from cvtsim.physics.cvt import PHASES
from cvtsim.simulate import simulate

#: The solver of every request: the exact one (cvtsim's default).
SOLVER = "exact"

#: The ratios of the page's sweep, spaced geometrically over the ratio
#: slider's range: the curve's shape and the slip region at a glance, and
#: within the 300 ms a redraw may take on a 2-core machine
#: (benchmarks/bench_app.py); the optima come from :func:`optimum_data`'s
#: searches, not from this grid.
SWEEP_RATIOS = 80

#: The columns of the run's time series the page draws.
SERIES = ("time", "distance", "speed", "acceleration", "traction_limit", "engine_speed",
          "cvt_ratio", "phase", "wheel_slip")


class RatioFreeCache:
    """The last :attr:`size` results of a computation that does not depend
    on the vehicle's gearbox ratio, keyed by the car without it and the run
    settings. Safe across the server's threads."""

    size = 8

    def __init__(self, compute):
        self._compute = compute
        self._kept: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def __call__(self, loaded: LoadedVehicle) -> dict:
        key = (loaded.vehicle.with_ratio(1.0), loaded.settings)
        with self._lock:
            if key in self._kept:
                self._kept.move_to_end(key)
                return self._kept[key]
        data = self._compute(loaded)
        with self._lock:
            self._kept[key] = data
            while len(self._kept) > self.size:
                self._kept.popitem(last=False)
        return data

    def clear(self) -> None:
        with self._lock:
            self._kept.clear()


def run_result(loaded: LoadedVehicle):
    """The run of the car at its own gearbox ratio, by :data:`SOLVER`."""
    return simulate(loaded.vehicle, None, loaded.settings, SOLVER)


def run_data(loaded: LoadedVehicle) -> dict:
    """The run (see the module): ``summary`` as ``cvtsim run --json`` gives
    it, ``series`` (the columns :data:`SERIES`, SI; ``phase`` a number, the
    index into ``phase_names``), and every input of the car (``inputs``)."""
    result = run_result(loaded)
    series = {name: np.asarray(result.series[name]).tolist() for name in SERIES}
    return {"name": loaded.name, "summary": result.summary(), "series": series,
            "phase_names": list(PHASES), "inputs": input_values(loaded.vehicle)}


def _sweep(loaded: LoadedVehicle) -> dict:
    low, high = ratio_range(loaded.vehicle)
    result = sweep(loaded.vehicle, np.geomspace(low, high, SWEEP_RATIOS), loaded.settings,
                   SOLVER)
    best = result.best()
    return {"name": loaded.name, "analytic_ratio": analytic_ratio(loaded.vehicle),
            "rows": result.rows(), "least_time_row": best}


def _optimum(loaded: LoadedVehicle) -> dict:
    return {"name": loaded.name, **optimize(loaded.vehicle, loaded.settings, SOLVER).summary()}


#: The sweep and the optima, kept for the last few cars.
sweep_cached = RatioFreeCache(_sweep)
optimum_cached = RatioFreeCache(_optimum)


def sweep_data(loaded: LoadedVehicle) -> dict:
    """The sweep (see the module): ``rows``, one a ratio, each as
    ``cvtsim sweep --json`` writes its runs (``gearbox_ratio``,
    ``traversal_time``, ``wheel_slip``, ``status``, ...), the least-time
    row's index and eq 8's ratio."""
    return sweep_cached(loaded)


def optimum_data(loaded: LoadedVehicle) -> dict:
    """The analytic (eq 8), traction-limited and least-time ratios and
    their times, as ``cvtsim optimize --json``."""
    return optimum_cached(loaded)


def cvt_data(loaded: LoadedVehicle) -> dict:
    """The CVT's shift curve from its parts (a vehicle without parts is
    refused, naming ``cvt_parts``), as ``cvtsim cvt --json``."""
    return cvt_curve(loaded.vehicle).to_dict()


def csv_text(loaded: LoadedVehicle) -> str:
    """The run's time series as ``cvtsim run --csv`` writes it."""
    return run_result(loaded).to_csv()
