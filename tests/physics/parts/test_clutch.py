"""The primary as a centrifugal clutch (docs/cvt-parts.md, eqs K1-K3): the
slipping clutch's torque against a hand calculation, zero below the
engagement, and the flare speed where it meets the engine's torque."""

import math

import numpy as np
import pytest

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.physics.engine import engine_torque
from cvtsim.physics.parts import clutch

CAR = load_vehicle("baja2025").vehicle
PARTS = CAR.cvt_parts


def test_clutch_torque_by_hand_at_3000_rpm():
    # The built-in GX9's ramp: 13 deg at 0, 19 deg at 5 mm = x_g, so at x_g
    # kappa = tan 19 deg and r_f = r_f0 + 5 mm (tan 13 + tan 19) / 2 (the
    # slope is linear between the two); the spring 300.25 N + k 5 mm.
    p, b = PARTS.primary, PARTS.belt
    assert p.primary_engagement_travel == 0.005 and p.ramp_travel[1] == 0.005
    kappa = math.tan(p.ramp_angle[1])
    r_f = p.flyweight_radius + 0.005 * (math.tan(p.ramp_angle[0]) + kappa) / 2
    spring = p.primary_spring_preload + p.primary_spring_rate * 0.005
    omega = 3000 * 2 * math.pi / 60
    clamp = 8 * p.flyweight_mass * omega**2 * r_f * kappa - spring
    by_hand = 2 * b.belt_friction * clamp * b.primary_low_radius / math.cos(b.sheave_half_angle)
    got = float(clutch.clutch_torque(omega, clutch.clutch_constants(PARTS)))
    assert got == pytest.approx(by_hand, rel=1e-12)
    assert 3.0 < got < 5.0  # (0.13 of friction: a weak clutch, see the docs)


def test_no_torque_below_the_engagement_and_a_step_up_at_it():
    c = clutch.clutch_constants(PARTS)
    omega_e = c.engagement_omega
    below = clutch.clutch_torque(np.array([0.0, 150.0, omega_e * (1 - 1e-9)]), c)
    assert np.all(below == 0.0)
    # At eq P7's speed the sheave is carried to the belt, where the flyweights
    # already beat the spring (P7's hardest travel is not x_g): T_c steps up.
    assert float(clutch.clutch_torque(omega_e, c)) > 0.5


@pytest.mark.parametrize("friction", [0.5, 0.8, 1.2])
def test_flare_speed_is_where_the_clutch_meets_the_engine(friction):
    c = clutch.clutch_constants(PARTS)._replace(friction=friction)
    flare = float(clutch.flare_speed(c, CAR.torque_polynomial, CAR.governed_speed))
    omega = flare / RPM_PER_RAD_S
    engine = float(engine_torque(flare, CAR.torque_polynomial))
    assert float(clutch.clutch_torque(omega, c)) == pytest.approx(engine, rel=1e-10)
    # Below it the engine wins (it speeds up), above it the clutch does.
    assert float(clutch.clutch_torque(omega * 0.999, c)) < float(
        engine_torque(flare * 0.999, CAR.torque_polynomial))
    assert float(clutch.clutch_torque(omega * 1.001, c)) > float(
        engine_torque(flare * 1.001, CAR.torque_polynomial))


def test_more_friction_flares_lower_and_none_below_the_governor_at_0_13():
    c = clutch.clutch_constants(PARTS)
    flares = [float(clutch.flare_speed(c._replace(friction=mu), CAR.torque_polynomial,
                                       CAR.governed_speed)) for mu in (0.5, 0.8, 1.2)]
    assert flares[0] > flares[1] > flares[2]
    assert math.isnan(float(clutch.flare_speed(c, CAR.torque_polynomial, CAR.governed_speed)))
