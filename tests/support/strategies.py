"""Hypothesis strategies shared by the property tests."""

from hypothesis import assume
from hypothesis import strategies as st

from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import Vehicle


@st.composite
def vehicles(draw):
    wheelbase = draw(st.floats(1.2, 2.0))
    cg_height = draw(st.floats(0.3, 0.7))
    mu = draw(st.floats(0.3, 1.1))
    idle = draw(st.floats(1200, 1800))
    engagement = idle + draw(st.floats(50, 800))
    shift = engagement + draw(st.floats(200, 2000))
    governed = shift + draw(st.floats(0, 600))
    try:
        return Vehicle(
            mass=draw(st.floats(120, 450)), wheelbase=wheelbase,
            cg_to_front_axle=draw(st.floats(0.3, 0.7)) * (wheelbase - mu * cg_height),
            cg_height=cg_height, drag_coefficient=draw(st.floats(0.0, 1.2)),
            frontal_area=draw(st.floats(0.3, 1.5)), aero_center_height=draw(st.floats(0.0, 1.0)),
            tyre_radius=draw(st.floats(0.2, 0.35)), static_friction=mu,
            kinetic_friction=mu * draw(st.floats(0.5, 1.0)),
            rolling_resistance_coefficient=draw(st.floats(0.0, 0.15)),
            torque_polynomial=(-draw(st.floats(0.5e-6, 3e-6)), draw(st.floats(4e-3, 12e-3)),
                               draw(st.floats(2.0, 12.0))),
            idle_speed=idle, governed_speed=governed, cvt_low_ratio=draw(st.floats(2.5, 4.0)),
            cvt_high_ratio=draw(st.floats(0.6, 1.2)), engagement_speed=engagement,
            shift_speed=shift, idle_clutch_torque=draw(st.floats(3.0, 16.0)),
            gearbox_ratio=draw(st.floats(3.0, 15.0)),
            gearbox_efficiency=draw(st.floats(0.8, 1.0)),
            cv_joint_efficiency=draw(st.floats(0.9, 1.0)),
            primary_inertia=draw(st.floats(0, 0.02)), transmission_inertia=draw(st.floats(0, 0.01)),
            wheel_inertia=draw(st.floats(0.05, 2.0)), grade=draw(st.floats(-0.1, 0.3)),
        )
    except ParameterError:
        assume(False)


#: The inputs whose magnitude a run's figures scale with, for
#: :func:`extreme_changes`.
MAGNITUDE_FIELDS = (
    "mass", "tyre_radius", "frontal_area", "air_density", "drag_coefficient", "wheel_inertia",
    "primary_inertia", "transmission_inertia", "driveshaft_inertia", "idle_clutch_torque",
    "final_drive_ratio", "gearbox_ratio", "rolling_resistance_coefficient",
    "hitch_force_longitudinal",
)


@st.composite
def extreme_changes(draw, reference, orders: float = 60.0):
    """Changes to ``reference`` (a Vehicle): one to four of
    :data:`MAGNITUDE_FIELDS` scaled by up to ``orders`` orders of magnitude
    either way (an input at zero set to a power of ten instead)."""
    names = draw(st.lists(st.sampled_from(MAGNITUDE_FIELDS), min_size=1, max_size=4,
                          unique=True))
    changes = {}
    for name in names:
        scale = 10.0 ** draw(st.floats(-orders, orders))
        changes[name] = (getattr(reference, name) or 1.0) * scale
    return changes
