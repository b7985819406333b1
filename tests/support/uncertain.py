"""Uncertain inputs for the tests: an :class:`~cvtsim.io.uncertainfile.Uncertainty`
from a dict laid out as the ``[uncertain]`` table, and a small robust study."""

from __future__ import annotations

from cvtsim.io.studyfile import parse_study
from cvtsim.io.uncertainfile import parse_uncertain
from cvtsim.io.vehiclefile import reference_vehicle


def uncertainty(table: dict, vehicle=None):
    """``table`` (the ``[uncertain]`` table's keys) read for ``vehicle``
    (default: the reference vehicle)."""
    return parse_uncertain(table, reference_vehicle() if vehicle is None else vehicle)


def robust_study(sd: float, samples: int = 64, limit: float = 0.05, **uncertain):
    """The reference car's gearbox ratio from 6 to 8.5 for the acceleration
    event, the tyres not to spin nominally nor on more than ``limit`` of
    the days, the static friction normal around 0.9 with spread ``sd``."""
    table = {"samples": samples, "seed": 3, "sensitivity": 0,
             "static_friction": {"normal": [0.9, sd], "low": 0.71}}
    table.update(uncertain)
    return parse_study({
        "vehicle": "reference",
        "inputs": {"gearbox_ratio": {"start": 6.0, "stop": 8.5, "step": 0.25,
                                     "resolution": 0.01}},
        "constraints": {"no_wheel_slip": ["acceleration"], "max_slip_probability": limit},
        "events": {"acceleration": {"weight": 75}},
        "refine": {"cells": 1},
        "uncertain": table,
    })
