"""Reading the values given to a :class:`~cvtsim.params.vehicle.Vehicle` or
:class:`~cvtsim.params.vehicle.RunSettings`: a number in the field's unit or a
string with a unit becomes a float, eq 16's coefficients a tuple of floats, and
a choice input one of its readings.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.params.metadata import CHOICE, CHOICES, COEFFICIENTS, PARTS, PROFILE
from cvtsim.units import parse_quantity


def check_choice(name: str, value) -> str:
    """A choice input's value, one of :data:`~cvtsim.params.metadata.CHOICES` ``[name]``.

    >>> check_choice("inertia_model", "per_shaft")
    'per_shaft'
    """
    allowed = CHOICES[name]
    if not isinstance(value, str) or value not in allowed:
        raise ParameterError(name, value, "must be one of " + ", ".join(
            f'"{a}"' for a in allowed))
    return value


def is_number(value) -> bool:
    """Whether ``value`` is a real number (a bool, numpy's too, is not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def read_scalar(name: str, value, kind: str) -> float:
    """A field's value as a float: a number, or a string with a unit.

    >>> read_scalar("tyre_radius", "11.5 in", "length")
    0.2921
    """
    if type(value) is float:  # the common case, first
        return value
    if isinstance(value, str):
        return parse_quantity(value, kind, name)
    if not is_number(value):
        raise ParameterError(name, value, "must be a number, or a string with a unit")
    try:
        return float(value)
    except OverflowError:  # an integer too big for a float
        return math.inf


@functools.cache
def _scalar_kinds(cls) -> tuple[tuple[str, str], ...]:
    """``(name, kind)`` of each field of the dataclass ``cls`` that holds a quantity."""
    return tuple((f.name, f.metadata["kind"]) for f in dataclasses.fields(cls)
                 if f.metadata["kind"] not in (COEFFICIENTS, CHOICE, PROFILE, PARTS))


def read_scalars(obj) -> None:
    """Replace each quantity field of the frozen dataclass ``obj`` that is not
    a float by its value as one (:func:`read_scalar`)."""
    for name, kind in _scalar_kinds(type(obj)):
        value = getattr(obj, name)
        if type(value) is not float:
            object.__setattr__(obj, name, read_scalar(name, value, kind))


def read_coefficients(value) -> tuple[float, ...]:
    """``torque_polynomial`` as a tuple of floats (eq 16's coefficients).

    >>> read_coefficients([-1.4879e-6, 0.0083945, 8])
    (-1.4879e-06, 0.0083945, 8.0)
    """
    allowed = ("must be a list of numbers, eq 16's coefficients (N m vs rpm, highest "
               "power first), e.g. [-1.4879e-6, 8.3945e-3, 7.8578]")
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise ParameterError("torque_polynomial", value, allowed)
    value = tuple(value)
    if not all(is_number(c) for c in value):
        raise ParameterError("torque_polynomial", value, allowed)
    out = []
    for c in value:
        try:
            out.append(float(c))
        except OverflowError:
            out.append(math.inf)
    return tuple(out)
