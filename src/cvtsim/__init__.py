"""cvtsim: choose the gearbox ratio behind a centrifugal CVT for the quickest
straight-line run without wheel slip (Verulkar et al., IJRASET 6(XI), 2018)."""

__all__ = ["ParameterError", "RunSettings", "Vehicle"]
__version__ = "0.1.0"


def __getattr__(name):
    # Imported on first use, so that ``import cvtsim`` (and ``cvtsim --help``)
    # does not load numpy.
    if name in __all__:
        from cvtsim.params import vehicle  # noqa: PLC0415

        return getattr(vehicle, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
