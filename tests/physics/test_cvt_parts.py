"""The CVT from its parts (cvtsim.physics.parts): the belt's closure, the
engagement speed at rest against a hand calculation, and each part moving
the engagement and shift speeds the way tuning guides say, over random
plausible parts and on the built-in GX9."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.params.parts import PrimaryClutch
from cvtsim.physics.parts import belt, shift

BAJA = load_vehicle("baja2025").vehicle
GX9 = BAJA.cvt_parts
TORQUE = BAJA.torque_polynomial


def test_belt_closes_to_1e_9_at_every_ratio_between_the_stops():
    state = shift.cvt_state(GX9, np.linspace(shift.low_stop_travel(GX9),
                                             shift.high_stop_travel(GX9), 201))
    b = GX9.belt
    length = belt.open_belt_length(state.primary_radius, state.secondary_radius,
                                   b.center_distance)
    assert np.max(np.abs(length / b.belt_length - 1)) < 1e-9
    assert state.ratio[0] == pytest.approx(3.9, abs=2e-3)  # the GX9's stops
    assert state.ratio[-1] == pytest.approx(0.9, abs=2e-3)
    assert np.all(np.diff(state.ratio) < 0)


@settings(max_examples=60, deadline=None)
@given(r_p=st.floats(0.01, 0.08), length=st.floats(0.7, 1.0), center=st.floats(0.2, 0.3))
def test_belt_closure_of_any_belt_that_closes(r_p, length, center):
    shortest = belt.open_belt_length(r_p, 0.0, center)
    longest = belt.open_belt_length(r_p, center - r_p, center)
    if not shortest < length < longest:
        return
    r_s = belt.secondary_pitch_radius(r_p, length, center)
    assert abs(belt.open_belt_length(r_p, r_s, center) / length - 1) < 1e-9


def straight(count=4, mass=0.1, radius=0.05, angle=math.radians(20), preload=200.0,
             rate=5000.0, gap=0.0):
    return PrimaryClutch(flyweight_count=count, flyweight_mass=mass, flyweight_radius=radius,
                         ramp_travel=[0.0], ramp_angle=[angle], primary_spring_rate=rate,
                         primary_spring_preload=preload, primary_engagement_travel=gap,
                         primary_stroke=0.019)


def test_engagement_at_rest_against_the_hand_calculation():
    """A straight ramp at angle alpha moves the flyweights out by
    dr = kappa dx, kappa = tan(alpha), as the sheave closes by dx. By virtual
    work the n flyweights' centrifugal force n m w^2 r pushes the sheave with
    F = n m w^2 r kappa. The sheave leaves fully open when F reaches the
    spring's preload F_0, so w = sqrt(F_0 / (n m r kappa)). With a travel
    x_g to the belt, the sheave must also pass every travel up to it: at x
    the spring gives F_0 + k x and the flyweights sit at r + kappa x, and
    w(x)^2 = (F_0 + k x) / (n m kappa (r + kappa x)) is a ratio of two
    linear functions, so the larger end is the engagement speed."""
    n, m, r, alpha, f0, k = 4, 0.1, 0.05, math.radians(20), 200.0, 5000.0
    kappa = math.tan(alpha)
    parts = GX9.replace(**{f: getattr(straight(n, m, r, alpha, f0, k), f)
                           for f in ("flyweight_count", "flyweight_mass", "flyweight_radius",
                                     "ramp_travel", "ramp_angle", "primary_spring_rate",
                                     "primary_spring_preload", "primary_engagement_travel")})
    hand = math.sqrt(f0 / (n * m * r * kappa)) * 60 / (2 * math.pi)
    assert shift.engagement_speed(parts) == pytest.approx(hand, rel=1e-12)
    gap = 0.004
    with_gap = parts.replace(primary_engagement_travel=gap)
    ends = [math.sqrt((f0 + k * x) / (n * m * kappa * (r + kappa * x))) * 60 / (2 * math.pi)
            for x in (0.0, gap)]
    assert shift.engagement_speed(with_gap) == pytest.approx(max(ends), rel=1e-12)


def scale(parts, **factors):
    fields = parts.to_dict()
    return parts.replace(**{k: fields[k] * f for k, f in factors.items()})


plausible = st.fixed_dictionaries({
    "flyweight_mass": st.floats(0.7, 1.4), "flyweight_radius": st.floats(0.8, 1.2),
    "primary_spring_rate": st.floats(0.6, 1.5), "primary_spring_preload": st.floats(0.7, 1.4),
    "secondary_spring_rate": st.floats(0.6, 1.5), "secondary_spring_preload": st.floats(0.6, 1.5),
    "torsion_spring_rate": st.floats(0.6, 1.5), "secondary_pretension": st.floats(0.5, 2.0),
    "helix_angle": st.floats(0.65, 1.1), "helix_radius": st.floats(0.8, 1.2),
})


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(factors=plausible, step=st.floats(1.05, 1.3))
def test_each_part_moves_the_speeds_as_tuning_guides_say(factors, step):
    parts = scale(GX9, **factors)
    engage, shift_at = shift.engagement_speed(parts), shift.shift_speed(parts, TORQUE)

    def speeds(**more):
        changed = scale(parts, **more)
        return shift.engagement_speed(changed), shift.shift_speed(changed, TORQUE)

    heavier = speeds(flyweight_mass=step)  # more flyweight mass: both lower
    assert heavier[0] < engage and heavier[1] < shift_at
    stiffer = speeds(primary_spring_rate=step)  # a stiffer primary spring: both higher
    assert stiffer[0] >= engage and stiffer[1] > shift_at
    preloaded = speeds(primary_spring_preload=step)  # more preload: both higher
    assert preloaded[0] > engage and preloaded[1] > shift_at
    steeper = speeds(helix_angle=step)  # a larger helix angle: lower
    assert steeper[1] < shift_at
    assert steeper[0] == engage  # the secondary plays no part at rest
    wound = speeds(secondary_pretension=step)  # more pretension: higher
    assert wound[1] > shift_at
    more_torque = shift.shift_speed(parts, tuple(c * step for c in TORQUE))
    assert more_torque > shift_at  # more torque through the helix: higher


def test_builtin_helix_and_pretension_move_the_shift_as_the_team_measured(capsys):
    at_38 = shift.shift_speed(GX9, TORQUE)
    at_28 = GX9.replace(helix_angle=math.radians(28))
    holes = at_28.replace(secondary_pretension=GX9.secondary.secondary_pretension
                          + 2 * math.radians(24))
    at_28_speed, holes_speed = shift.shift_speed(at_28, TORQUE), shift.shift_speed(holes, TORQUE)
    assert at_28_speed > at_38
    assert holes_speed > at_28_speed
    with capsys.disabled():
        print(f"\nGX9 shift speed: 38 deg {at_38:.0f} rpm; 28 deg {at_28_speed:.0f} rpm "
              f"(+{at_28_speed - at_38:.0f}); two more holes {holes_speed:.0f} rpm "
              f"(+{holes_speed - at_28_speed:.0f}); measured about +180 and +70")


def test_builtin_engagement_and_shift_match_the_cars_speeds():
    assert shift.engagement_speed(GX9) == pytest.approx(BAJA.engagement_speed, rel=0.01)
    assert shift.shift_speed(GX9, TORQUE) == pytest.approx(BAJA.shift_speed, rel=0.01)


def test_shift_curve_against_road_speed_follows_eq_25():
    curve = shift.shift_curve(GX9, TORQUE, points=11)
    v = shift.shift_road_speed(curve, BAJA.gearbox_ratio, BAJA.tyre_radius)
    assert np.all(np.diff(v) > 0)  # the CVT shifts up as the car gathers speed
    omega_w = v / BAJA.tyre_radius * BAJA.gearbox_ratio * curve.ratio
    assert omega_w * 60 / (2 * math.pi) == pytest.approx(curve.engine_speed, rel=1e-12)
