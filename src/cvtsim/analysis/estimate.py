"""The analytical first estimate of the gearbox ratio (paper eqs 4-8).

Eq 8 sets the engine's tractive effort (eq 6) equal to the tractive force the
rear tyres can carry at the traction limit (eq 5):

    N_gearbox = mu r W b / (N_CVT T_e eta_tf (L - mu h))

The paper does not say which torque and efficiency it put in. cvtsim uses the
point where the simulated drive pushes hardest: the end of the clutching
phase, where the clutch passes the engine's full torque at the engagement
speed (eq 22: ``T_e = T(N_e)``) through the CVT's low ratio, and where, as in
the clutching phase, only the gearbox and CV-joint efficiencies apply (the
CVT's loss is inside eq 24). So the estimate and the simulation differ only by
what eq 8 leaves out: rotating inertia, rolling resistance and the drag's
moment, which is the paper's own explanation of the gap.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from cvtsim.model.model import Model
from cvtsim.params.vehicle import Vehicle
from cvtsim.physics.engine import engine_torque
from cvtsim.physics.traction import available_tractive_force, traction_limited_rear_axle_load


@dataclass(frozen=True)
class AnalyticEstimate:
    """Eq 8 and the inputs it used (SI; engine speed in rpm)."""

    analytic_ratio: float  #: N_gearbox of eq 8 [-]
    overall_ratio: float  #: N_tf of eq 7 [-]
    rear_axle_load: float  #: W_r of eq 4 [N]
    available_tractive_force: float  #: eq 5 [N]
    engine_torque: float  #: T_e [N m]
    engine_speed: float  #: where T_e is taken (the engagement speed) [rpm]
    efficiency: float  #: eta_tf [-]
    cvt_ratio: float  #: N_CVT (the low ratio) [-]
    final_drive_ratio: float  #: N_f [-]
    tyre_radius: float  #: r [m]
    static_friction: float  #: mu [-]

    def to_dict(self) -> dict:
        out = asdict(self)
        out["engine_speed_rpm"] = out.pop("engine_speed")
        return out


def analytic_estimate(vehicle: Vehicle) -> AnalyticEstimate:
    """Eq 8 for a vehicle (its own gearbox ratio is not used).

    On a grade or with a hitch the load of eq 4 comes from eq 1's static
    terms, as in eq 28.
    """
    moment = Model.of(vehicle).moment_at_rest
    mu = vehicle.static_friction
    load = traction_limited_rear_axle_load(mu, moment, vehicle.wheelbase, vehicle.cg_height)
    force = available_tractive_force(mu, moment, vehicle.wheelbase, vehicle.cg_height)
    torque = float(engine_torque(vehicle.engagement_speed, vehicle.torque_polynomial))
    efficiency = vehicle.driveline_efficiency
    overall = force * vehicle.tyre_radius / (torque * efficiency)  # eq 7
    ratio = overall / (vehicle.cvt_low_ratio * vehicle.final_drive_ratio)  # eq 8
    return AnalyticEstimate(
        analytic_ratio=float(ratio), overall_ratio=float(overall),
        rear_axle_load=float(load), available_tractive_force=float(force),
        engine_torque=torque, engine_speed=vehicle.engagement_speed,
        efficiency=efficiency, cvt_ratio=vehicle.cvt_low_ratio,
        final_drive_ratio=vehicle.final_drive_ratio, tyre_radius=vehicle.tyre_radius,
        static_friction=mu,
    )


def analytic_ratio(vehicle: Vehicle) -> float:
    """The gearbox ratio of eq 8 [-]."""
    return analytic_estimate(vehicle).analytic_ratio
