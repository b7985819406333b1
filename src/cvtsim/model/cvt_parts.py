"""The CVT's parts folded into a :class:`~cvtsim.model.model.Model`
(docs/cvt-parts.md, "The run from parts"): with ``cvt_model = "parts"``,
the shift curve's interpolant (eq R2, :mod:`cvtsim.physics.parts.shift_fit`)
of each design, the ratios of the parts' stops, and the road speeds at which
the shift begins and ends.

A design's parts are the vehicle's ``cvt_parts`` with the part inputs the
design names (``helix_angle``, ``flyweight_mass``, ...: any field of
:mod:`cvtsim.params.parts`) set to the design's values.
"""

from __future__ import annotations

import functools

import numpy as np

from cvtsim.errors import ParameterError
from cvtsim.params.parts import PART_INPUTS
from cvtsim.physics import cvt
from cvtsim.physics.parts.shift_fit import fit_shift_curve, fitted_engine_speed


@functools.lru_cache(maxsize=256)
def cached_fit(parts, torque_polynomial):
    """:func:`~cvtsim.physics.parts.shift_fit.fit_shift_curve`, kept for parts met again."""
    return fit_shift_curve(parts, torque_polynomial)


def design_parts(model) -> list:
    """The parts of each design of ``model``: one entry (the vehicle's, with
    the part inputs the model holds as floats) or one a design."""
    base = model.cvt_parts
    if base is None:
        raise ParameterError("cvt_parts", None, "the vehicle has no [cvt.parts]")
    given = {name: model.__dict__[name] for name in PART_INPUTS if name in model.__dict__}
    per_row = {k: v for k, v in given.items() if np.ndim(v) >= 1}
    fixed = {k: v for k, v in given.items() if k not in per_row}
    if fixed:
        base = base.replace(**fixed)
    if not per_row:
        return [base]
    n = len(next(iter(per_row.values())))
    return [base.replace(**{k: float(v[i]) for k, v in per_row.items()}) for i in range(n)]


def stacked(values):
    """One float when every design shares it, else an array, one a design."""
    first = values[0]
    if all(v == first for v in values[1:]):
        return first
    return np.array(values, dtype=float)


def fold_shift(model) -> None:
    """Fold the parts' shift into ``model`` (``cvt_model = "parts"``): the
    interpolant of each design (``shift_secondary_low``,
    ``shift_secondary_high``, ``shift_coefficients``), its error
    (``shift_fit_error``, rpm) and the ratios of the stops, which replace
    ``cvt_low_ratio`` and ``cvt_high_ratio``. Raises :class:`ParameterError`
    where the curve begins at or below ``engagement_speed`` or ends above
    ``governed_speed``."""
    fits = [cached_fit(p, tuple(model.torque_polynomial)) for p in design_parts(model)]
    degree = max(len(f.coefficients) for f in fits)
    coefficients = [f.coefficients + (0.0,) * (degree - len(f.coefficients)) for f in fits]
    model.shift_secondary_low = stacked([f.secondary_low for f in fits])
    model.shift_secondary_high = stacked([f.secondary_high for f in fits])
    model.shift_coefficients = tuple(stacked([c[k] for c in coefficients])
                                     for k in range(degree))
    model.shift_fit_error = max(f.error for f in fits)
    model.cvt_low_ratio = stacked([f.low_ratio for f in fits])
    model.cvt_high_ratio = stacked([f.high_ratio for f in fits])
    start = shift_engine_speed(model, model.shift_secondary_low)
    end = shift_engine_speed(model, model.shift_secondary_high)
    if np.any(start <= model.engagement_speed):
        raise ParameterError("engagement_speed", model.engagement_speed,
                             f"must be below the parts' shift curve, which begins at "
                             f"{float(np.min(start)):.6g} rpm")
    if np.any(end > model.governed_speed):
        raise ParameterError("governed_speed", model.governed_speed,
                             f"must be at least the engine speed at the end of the parts' "
                             f"shift curve, {float(np.max(end)):.6g} rpm")


def shift_engine_speed(model, secondary_speed):
    """Eq R2 with the model's interpolant: the engine speed [rpm] at the
    secondary's speed ``n_s`` [rpm]."""
    return fitted_engine_speed(secondary_speed, model.shift_secondary_low,
                               model.shift_secondary_high, model.shift_coefficients)


def shift_boundaries(model, gearbox_ratio):
    """Eq R3: the road speeds at which the parts' shift begins and ends [m/s],
    the secondary's speeds at the stops through the gearbox and final drive."""
    through = cvt.overall_ratio(1.0, gearbox_ratio, model.final_drive_ratio)
    return (cvt.road_speed_at(model.shift_secondary_low, through, model.tyre_radius),
            cvt.road_speed_at(model.shift_secondary_high, through, model.tyre_radius))


def shifting_drive(model, road_speed):
    """The parts' shifting phase at a tyre surface speed [m/s] (eqs R1-R2):
    ``(engine_speed, cvt_ratio)``, the road speed held within the shift."""
    m = model
    through = cvt.overall_ratio(1.0, m.gearbox_ratio, m.final_drive_ratio)
    n_s = cvt.engine_speed_at(road_speed, through, m.tyre_radius)
    n_s = np.minimum(np.maximum(n_s, m.shift_secondary_low), m.shift_secondary_high)
    speed = shift_engine_speed(m, n_s)
    if isinstance(road_speed, float) and np.ndim(speed) == 0:
        speed, n_s = float(speed), float(n_s)
    return speed, speed / n_s


__all__ = ["design_parts", "fold_shift", "shift_boundaries",
           "shift_engine_speed", "shifting_drive"]
