"""Issue 18, item 3: the front wheels lifting under acceleration, as the
scanner finds it (eq 1's front share at eq 15's acceleration), against a
hand computation."""

import math

import pytest
from scipy.optimize import brentq

from cvtsim.constants import GRAVITY
from cvtsim.model import phases
from cvtsim.model.lift import front_lift_message, grip_front_load
from cvtsim.model.limits import front_lift, slip_onset
from cvtsim.model.model import Model
from cvtsim.physics.cvt import CLUTCHING


def test_the_front_wheels_lift_where_eq_1_at_the_phases_acceleration_says(reference):
    # On 25 deg the reference car's front axle carries, at rest,
    # W [(L - b) cos(theta) - h sin(theta)] / L; the load transfer M a h / L
    # takes it all at a* = g [(L - b) cos(theta) - h sin(theta)] / h = 7.00 m/s^2
    # (the drag's moment at walking pace adds 0.1 N). At ratio 14 the clutching
    # phase's eq 15 reaches that at 0.613 m/s, before the tyres slip.
    theta = math.radians(25.0)
    car = reference.replace(grade=theta)
    model = Model.of(car, 14.0)
    a_star = GRAVITY * ((1.5 - 0.8732) * math.cos(theta) - 0.5 * math.sin(theta)) / 0.5
    assert a_star == pytest.approx(7.00, abs=5e-3)
    lift = front_lift(model)
    assert lift == pytest.approx(0.613, abs=5e-4)
    assert slip_onset(model) is None or slip_onset(model) > lift
    # The same speed from eq 1 by hand: the root of M a(v) h / L + D(v) h_a / L
    # = W_f at rest, eq 15's a(v) in the clutching phase, by Brent.
    at_rest = car.weight * ((1.5 - 0.8732) * math.cos(theta) - 0.5 * math.sin(theta)) / 1.5

    def unloaded(v):
        a = float(phases.grip(model, CLUTCHING, v, margin=False))
        drag = 0.5 * car.air_density * car.drag_coefficient * car.frontal_area * v * v
        return at_rest - (car.mass * a * car.cg_height + drag * car.aero_center_height) / 1.5

    hand = brentq(unloaded, 1e-6, model.boundaries[0], xtol=1e-14)
    assert lift == pytest.approx(hand, abs=1e-9)
    a = float(phases.grip(model, CLUTCHING, lift, margin=False))
    assert a == pytest.approx(a_star, rel=1e-3)  # (less the drag's small moment)
    assert abs(float(grip_front_load(model, CLUTCHING, lift))) < 1e-6
    text = front_lift_message(model, lift, a, CLUTCHING)
    assert text.startswith("the front wheels lift at 0.613 m/s, in the clutching phase: the "
                           "load transfer of 7 m/s^2")
    assert "(eq 1" in text


def test_no_lift_on_level_ground_or_at_the_optimum(reference):
    for ratio in (7.23, 8.0314, 16.0):
        assert front_lift(Model.of(reference, ratio)) is None
