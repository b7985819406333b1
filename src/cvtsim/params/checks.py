"""The checks of what a caller hands the API beside a vehicle file: a run's
gearbox ratio (one, or a sweep's many), validated as the file's would be, and
a vehicle and run settings that are cvtsim's own.
"""

from __future__ import annotations

import math

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.params.magnitudes import check_magnitudes
from cvtsim.params.reading import is_number, read_scalar
from cvtsim.params.vehicle import RunSettings, Vehicle


def check_gearbox_ratio(value, vehicle: "Vehicle | None" = None) -> float:
    """A run's gearbox ratio, validated as the vehicle file's would be: a
    positive finite number, or a string such as ``"8.0"``; ``None`` is
    refused (pass the vehicle's own ratio instead). With ``vehicle``, also
    refuses a ratio that makes the vehicle's figures overflow.

    >>> check_gearbox_ratio("8.0")
    8.0
    >>> check_gearbox_ratio(0)
    Traceback (most recent call last):
    ...
    cvtsim.errors.ParameterError: gearbox_ratio = 0: must be greater than zero
    """
    ratio = read_scalar("gearbox_ratio", value, "ratio")
    if not math.isfinite(ratio):
        raise ParameterError("gearbox_ratio", value, "must be a finite number")
    if not ratio > 0:
        raise ParameterError("gearbox_ratio", value, "must be greater than zero")
    if vehicle is not None:
        check_magnitudes(check_vehicle(vehicle), ratio)
    return ratio


def check_gearbox_ratios(values, vehicle: "Vehicle | None" = None) -> np.ndarray:
    """Many gearbox ratios at once (a sweep's), as :func:`check_gearbox_ratio`
    checks one: a 1-D float array, or :class:`ParameterError` naming the
    first bad one. Strings are read one by one.

    >>> check_gearbox_ratios([7, "8.0", 9.5])
    array([7. , 8. , 9.5])
    """
    if isinstance(values, (str, bytes)) or is_number(values):
        values = [values]
    try:
        array = np.asarray(values)
    except (TypeError, ValueError):  # ragged input
        raise ParameterError("gearbox_ratio", values, "must be numbers") from None
    if array.size == 0:
        raise ParameterError("gearbox_ratio", values, "needs at least one ratio")
    if not isinstance(values, np.ndarray) and array.dtype.kind in "fiu" and any(
            isinstance(x, (bool, np.bool_))
            for x in np.asarray(values, dtype=object).ravel().tolist()):
        array = np.asarray(values, dtype=object)  # numpy would read True as 1.0
    if array.dtype.kind in "fiu":  # numbers: checked at once
        ratios = array.astype(float).ravel()
        bad = ~(np.isfinite(ratios) & (ratios > 0))
        if bad.any():
            check_gearbox_ratio(array.ravel()[np.argmax(bad)].item())  # raises, in words
    else:
        ratios = np.array([check_gearbox_ratio(item) for item in array.ravel().tolist()],
                          dtype=float)
    if vehicle is not None:
        # Every figure checked grows or shrinks with the ratio: the extremes decide.
        for ratio in {float(ratios.min()), float(ratios.max())}:
            check_magnitudes(check_vehicle(vehicle), ratio)
    return ratios


def check_vehicle(value) -> "Vehicle":
    """``value`` if it is a :class:`Vehicle`, else :class:`ParameterError` naming ``vehicle``."""
    if not isinstance(value, Vehicle):
        raise ParameterError(
            "vehicle", value, "must be a cvtsim Vehicle (vehiclefile.load_vehicle(path).vehicle "
            "or vehiclefile.reference_vehicle())")
    return value


def check_settings(value) -> "RunSettings":
    """``value`` if it is a :class:`RunSettings` (``None``: the defaults), else
    :class:`ParameterError` naming ``settings``."""
    if value is None:
        return RunSettings()
    if not isinstance(value, RunSettings):
        raise ParameterError("settings", value, "must be a cvtsim RunSettings, or None")
    return value
