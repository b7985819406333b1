"""Eqs 1-5, 27 and 28: weight transfer and the traction limit."""

import math

import numpy as np
import pytest

from cvtsim.constants import GRAVITY
from cvtsim.physics import traction
from cvtsim.physics.traction import (
    available_tractive_force,
    rear_axle_load,
    static_moment,
    traction_limit,
    traction_limited_rear_axle_load,
)

W, B, L, H, MU = 2224.9, 0.8732, 1.5, 0.5, 0.9


def test_eq2_static_and_dynamic():
    assert rear_axle_load(0.0, W, B, L, H) == pytest.approx(W * B / L, rel=1e-14)
    assert rear_axle_load(3.0, W, B, L, H) == pytest.approx(W * (B / L + 3.0 / GRAVITY * H / L),
                                                            rel=1e-14)


def test_eq4_solves_eqs_2_and_3_together():
    load = traction_limited_rear_axle_load(MU, W * B, L, H)
    assert load == pytest.approx(W * B / (L - MU * H), rel=1e-14)
    a_max = MU * load / W * GRAVITY  # eq 3
    assert rear_axle_load(a_max, W, B, L, H) == pytest.approx(load, rel=1e-12)  # eq 2
    assert available_tractive_force(MU, W * B, L, H) == pytest.approx(MU * load, rel=1e-14)


def test_eq28_with_aero_moment_solves_eqs_27_and_3():
    drag, h_a = 80.0, 0.65
    moment = static_moment(W, B, drag_force=drag, aero_center_height=h_a)
    a_max = traction_limit(MU, moment, L, H, W)
    assert a_max == pytest.approx((W * B + drag * h_a) / (L - MU * H) * MU * GRAVITY / W, rel=1e-14)
    # eq 27 at that acceleration gives the load eq 3 needs
    load = rear_axle_load(a_max, W, B, L, H, drag_force=drag, aero_center_height=h_a)
    assert MU * load / W * GRAVITY == pytest.approx(a_max, rel=1e-12)


def test_eq1_grade_and_hitch_terms():
    theta, rhx, rhz, hh, dh = 0.1, 200.0, 150.0, 0.4, 0.3
    import math

    expected = (W * B * math.cos(theta) + rhx * hh + rhz * (dh + L) + 2.0 * W / GRAVITY * H
                + W * H * math.sin(theta)) / L
    got = rear_axle_load(2.0, W, B, L, H, grade=theta, hitch_force_longitudinal=rhx,
                         hitch_height=hh, hitch_force_vertical=rhz, hitch_to_rear_axle=dh)
    assert got == pytest.approx(expected, rel=1e-14)


def test_the_front_wheels_lift_at_rest_from_atan_of_l_less_b_over_h(reference):
    # Issue 18, item 3: the reference car's front axle load at rest (eq 1's
    # front share) falls to zero on the grade atan((L - b) / h) = 51.4 deg.
    car = reference
    lift = math.degrees(math.atan((car.wheelbase - car.cg_to_front_axle) / car.cg_height))
    assert round(lift, 1) == 51.4
    grades = np.radians([0.0, 51.3, lift, 51.5])
    front = traction.front_axle_load(0.0, car.weight, car.cg_to_front_axle, car.wheelbase,
                                     car.cg_height, grade=grades)
    assert front[0] == pytest.approx(car.weight * (1.0 - car.cg_to_front_axle / car.wheelbase))
    assert front[1] > 0.0 and abs(front[2]) < 1e-9 * car.weight and front[3] < 0.0
    # Front and rear share the weight's normal component and the hitch's
    # vertical force, at any acceleration.
    args = (car.weight, car.cg_to_front_axle, car.wheelbase, car.cg_height, 30.0, 0.4, 0.2,
            250.0, 0.3, 100.0, 0.2)
    rear = traction.rear_axle_load(3.0, *args)
    assert traction.front_axle_load(3.0, *args) + rear == pytest.approx(
        car.weight * math.cos(0.2) + 100.0)
    # ... and sooner under acceleration.
    assert traction.front_axle_load(3.0, *args) < traction.front_axle_load(0.0, *args)
