"""The CVT from its parts, as ``cvtsim cvt`` and the report show it: the
engagement speed at rest (eq P7), the static shift curve at full throttle
(eq C3) as a table of the CVT ratio, the engine speed, the road speed at the
vehicle's gearbox ratio (eq C4) and the two pulleys' clamping forces, and
the paper's equivalents: the engagement speed, and the mean engine speed
over the shift as the shift speed; and the clutch at rest: the flare speed
(eq K3) and the torque the slipping clutch passes there (docs/cvt-parts.md).

The mean is over the road speed from the shift's start to its end (the
secondary's speed, which the road speed is at any gearbox ratio), taken
exactly on the run's interpolant of the curve (eq R2): for a Chebyshev
series ``sum c_k T_k`` on ``[-1, 1]`` it is ``sum over even k of
c_k / (1 - k^2)``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.errors import ParameterError
from cvtsim.model.launch import least_friction
from cvtsim.physics.parts import belt as belt_eqs
from cvtsim.physics.parts import clutch, shift
from cvtsim.physics.parts.shift_fit import fit_shift_curve

#: Rows of the shift curve's table, from the low stop to the high stop.
DEFAULT_POINTS = 11

#: The keys of each row of :attr:`CvtCurve.rows` (``shift_curve`` in JSON).
ROW_KEYS = ("cvt_ratio", "engine_speed_rpm", "road_speed", "primary_force",
            "secondary_force", "belt_slips")


class CvtCurve(NamedTuple):
    """A vehicle's CVT from its parts (see the module)."""

    gearbox_ratio: float  #: the ratio the road speeds are at
    engagement_speed: float  #: eq P7 [rpm]
    shift_speed: float  #: the mean engine speed over the shift [rpm]
    shift_start: float  #: eq C3 at the low stop [rpm]
    shift_end: float  #: eq C3 at the high stop [rpm]
    fit_error: float  #: eq R2's largest distance from eq C3 [rpm]
    paper_engagement_speed: float  #: the vehicle's engagement_speed [rpm]
    paper_shift_speed: float  #: the vehicle's shift_speed [rpm]
    rows: list  #: the table, a dict of :data:`ROW_KEYS` a row
    #: eq K3 at rest below the governed speed [rpm], None where there is none
    flare_speed: float | None = None
    #: the slipping clutch's torque there (eq K2) [N m], or at the governed speed
    flare_torque: float | None = None
    #: the belt friction at which the flare speed is the shift's start [-]
    least_friction: float | None = None

    def to_dict(self) -> dict:
        """The figures by their JSON keys (``shift_curve``: the rows)."""
        return {"gearbox_ratio": self.gearbox_ratio,
                "engagement_speed_rpm": self.engagement_speed,
                "shift_speed_rpm": self.shift_speed,
                "shift_start_rpm": self.shift_start, "shift_end_rpm": self.shift_end,
                "shift_fit_error_rpm": self.fit_error,
                "paper_engagement_speed_rpm": self.paper_engagement_speed,
                "paper_shift_speed_rpm": self.paper_shift_speed,
                "flare_speed_rpm": self.flare_speed, "flare_torque": self.flare_torque,
                "least_launch_friction": self.least_friction,
                "shift_curve": self.rows}


def mean_engine_speed(coefficients) -> float:
    """The mean over ``[-1, 1]`` of a Chebyshev series [its unit]:
    ``sum over even k of c_k / (1 - k^2)``.

    >>> mean_engine_speed((3000.0, 50.0, 30.0))  # 3000 + 30 * (-1/3)
    2990.0
    """
    return float(sum(c / (1.0 - k * k) for k, c in enumerate(coefficients) if k % 2 == 0))


def cvt_curve(vehicle, points: int = DEFAULT_POINTS) -> CvtCurve:
    """The :class:`CvtCurve` of ``vehicle`` (which has ``cvt_parts``) at its
    gearbox ratio, the table at ``points`` travels from the low stop to the
    high stop."""
    parts = vehicle.cvt_parts
    if parts is None:
        raise ParameterError("cvt_parts", None, "the vehicle has no [cvt.parts] table: "
                             "give its CVT's parts (docs/cvt-parts.md)")
    poly = vehicle.torque_polynomial
    travel = np.linspace(shift.low_stop_travel(parts), shift.high_stop_travel(parts), points)
    curve = shift.shift_curve(parts, poly, travel)
    state = shift.cvt_state(parts, travel)
    primary = belt_eqs.clamping_force_ratio(state.primary_wrap,
                                            state.secondary_wrap) * curve.secondary_force
    road = shift.shift_road_speed(curve, vehicle.gearbox_ratio, vehicle.tyre_radius,
                                  vehicle.final_drive_ratio)
    rows = [dict(zip(ROW_KEYS, (float(n), float(e), float(v), float(fp), float(fs), bool(s))))
            for n, e, v, fp, fs, s in zip(curve.ratio, curve.engine_speed, road, primary,
                                          curve.secondary_force, curve.slipping)]
    fit = fit_shift_curve(parts, poly)
    c = clutch.clutch_constants(parts)
    flare = float(clutch.flare_speed(c, poly, vehicle.governed_speed))
    at = vehicle.governed_speed if np.isnan(flare) else flare
    torque = float(clutch.clutch_torque(at / RPM_PER_RAD_S, c))
    start = float(curve.engine_speed[0]) if vehicle.cvt_model == "parts" else float(
        vehicle.shift_speed)
    least = least_friction(c, poly, start)
    return CvtCurve(float(vehicle.gearbox_ratio), float(shift.engagement_speed(parts)),
                    mean_engine_speed(fit.coefficients), float(curve.engine_speed[0]),
                    float(curve.engine_speed[-1]), fit.error, float(vehicle.engagement_speed),
                    float(vehicle.shift_speed), rows, None if np.isnan(flare) else flare,
                    torque, least)


__all__ = ["CvtCurve", "DEFAULT_POINTS", "ROW_KEYS", "cvt_curve", "mean_engine_speed"]
