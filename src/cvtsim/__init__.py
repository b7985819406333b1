"""cvtsim: choose the gearbox ratio behind a centrifugal CVT for the quickest
straight-line run without wheel slip (Verulkar et al., IJRASET 6(XI), 2018).

The functions a user needs are here, each imported on first use, so that
``import cvtsim`` (and ``cvtsim --help``) loads neither numpy nor matplotlib,
and a name loads only what it needs (``cvtsim.simulate`` no matplotlib)::

    >>> import cvtsim
    >>> car = cvtsim.reference_vehicle()
    >>> round(cvtsim.simulate(car, 8.0).traversal_time, 2)
    5.07
"""

import sys
from importlib import import_module
from types import ModuleType

__version__ = "0.1.0"

#: Each public name and the module it comes from.
API = {
    "Vehicle": "cvtsim.params.vehicle",
    "RunSettings": "cvtsim.params.vehicle",
    "ParameterError": "cvtsim.errors",
    "load_vehicle": "cvtsim.io.vehiclefile",
    "reference_vehicle": "cvtsim.io.vehiclefile",
    "simulate": "cvtsim.simulate",
    "simulate_batch": "cvtsim.simulate",
    "optimize": "cvtsim.analysis.optimum",
    "sweep": "cvtsim.analysis.sweep",
    "compare": "cvtsim.analysis.compare",
    "sled_pull": "cvtsim.analysis.events.sled",
    "steepest_grade": "cvtsim.analysis.events.hill",
    "load_study": "cvtsim.io.studyfile",
    "tune": "cvtsim.analysis.tuning.tune",
    "read_log": "cvtsim.io.logs",
    "compare_log": "cvtsim.analysis.calibration.overlay",
    "fit": "cvtsim.analysis.calibration.fitting",
    "write_calibrated_vehicle": "cvtsim.analysis.calibration.calibrated",
    "write_report": "cvtsim.report.build",
}

__all__ = [*API, "__version__"]


def __getattr__(name):
    if name in API:
        value = getattr(import_module(API[name]), name)
        globals()[name] = value  # (once: later look-ups find it here)
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)


class _Package(ModuleType):
    """The package's module: the first import of a submodule that has a
    public name's name (``cvtsim.simulate``) would set that attribute to the
    submodule; here it stays the function (the submodule is in
    ``sys.modules["cvtsim.simulate"]``)."""

    def __setattr__(self, name, value):
        if (name in API and isinstance(value, ModuleType)
                and value.__name__ == f"{__name__}.{name}"):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
