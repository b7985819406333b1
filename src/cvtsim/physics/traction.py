"""Weight transfer and the traction limit (paper eqs 1-5, 27, 28): the rear
axle load of eq 1 and its front share.

The driven axle is the rear one. ``W`` is the weight [N], ``b`` the distance
of the centre of gravity from the front axle, ``L`` the wheelbase, ``h`` the
centre-of-gravity height, ``h_a`` the height of the aerodynamic force, all SI.
All functions take scalars or numpy arrays.
"""

from __future__ import annotations

import numpy as np

from cvtsim.constants import GRAVITY


def moment_at_rest(weight, cg_to_front_axle, grade=0.0, cg_height=0.0,
                   hitch_force_longitudinal=0.0, hitch_height=0.0,
                   hitch_force_vertical=0.0, hitch_to_rear_axle=0.0, wheelbase=0.0):
    """The numerator of eq 1 without its d'Alembert and drag terms [N m]:

    W b cos(theta) + R_hx h_h + R_hz (d_h + L) + W h sin(theta).
    """
    return (weight * cg_to_front_axle * np.cos(grade)
            + hitch_force_longitudinal * hitch_height
            + hitch_force_vertical * (hitch_to_rear_axle + wheelbase)
            + weight * cg_height * np.sin(grade))


def with_drag_moment(moment, drag_force, aero_center_height):
    """A moment about the front contact patch plus the drag's, D_A h_a
    (eq 27's aerodynamic term) [N m]."""
    return moment + drag_force * aero_center_height


def static_moment(weight, cg_to_front_axle, drag_force=0.0, aero_center_height=0.0,
                  grade=0.0, cg_height=0.0, hitch_force_longitudinal=0.0,
                  hitch_height=0.0, hitch_force_vertical=0.0, hitch_to_rear_axle=0.0,
                  wheelbase=0.0):
    """The numerator of eq 1 without its d'Alembert term [N m]:

    W b cos(theta) + R_hx h_h + R_hz (d_h + L) + D_A h_a + W h sin(theta).
    """
    return with_drag_moment(
        moment_at_rest(weight, cg_to_front_axle, grade, cg_height, hitch_force_longitudinal,
                       hitch_height, hitch_force_vertical, hitch_to_rear_axle, wheelbase),
        drag_force, aero_center_height)


def rear_axle_load(acceleration, weight, cg_to_front_axle, wheelbase, cg_height,
                   drag_force=0.0, aero_center_height=0.0, grade=0.0,
                   hitch_force_longitudinal=0.0, hitch_height=0.0,
                   hitch_force_vertical=0.0, hitch_to_rear_axle=0.0):
    """Dynamic rear axle load W_r, paper eq 1 [N].

    With no grade and no hitch it is eq 27, and with no drag eq 2:
    W_r = W (b/L + a_x h / (g L)) + D_A h_a / L.

    >>> round(float(rear_axle_load(0.0, 2000.0, 0.9, 1.5, 0.5)), 6)
    1200.0
    >>> round(float(rear_axle_load(GRAVITY, 2000.0, 0.9, 1.5, 0.5)), 6)
    1866.666667
    """
    moment = static_moment(weight, cg_to_front_axle, drag_force, aero_center_height,
                           grade, cg_height, hitch_force_longitudinal, hitch_height,
                           hitch_force_vertical, hitch_to_rear_axle, wheelbase)
    return rear_axle_load_at(moment, weight / GRAVITY, acceleration, cg_height, wheelbase)


def rear_axle_load_at(moment, mass, acceleration, cg_height, wheelbase):
    """Eq 1 from its moment: W_r = (moment + M a_x h) / L [N], ``moment`` from
    :func:`static_moment`."""
    return (moment + mass * acceleration * cg_height) / wheelbase


def front_axle_load(acceleration, weight, cg_to_front_axle, wheelbase, cg_height,
                    drag_force=0.0, aero_center_height=0.0, grade=0.0,
                    hitch_force_longitudinal=0.0, hitch_height=0.0,
                    hitch_force_vertical=0.0, hitch_to_rear_axle=0.0):
    """Dynamic front axle load W_f, eq 1's front share [N]: what the road
    carries, W cos(theta) + R_hz, less the rear axle load of eq 1
    (:func:`rear_axle_load`, the same arguments),

        W_f = [W (L - b) cos(theta) - R_hx h_h - R_hz d_h - D_A h_a
               - M a_x h - W h sin(theta)] / L.

    The front wheels lift where it falls to zero: at rest with no hitch and
    no drag on the grade tan(theta) = (L - b) / h, and sooner under
    acceleration (the load transfer M a_x h / L).

    >>> round(float(front_axle_load(0.0, 2000.0, 0.9, 1.5, 0.5)), 6)
    800.0
    >>> theta = np.arctan((1.5 - 0.9) / 0.5)  # (50.2 deg)
    >>> abs(float(front_axle_load(0.0, 2000.0, 0.9, 1.5, 0.5, grade=theta))) < 1e-9
    True
    """
    rear = rear_axle_load(acceleration, weight, cg_to_front_axle, wheelbase, cg_height,
                          drag_force, aero_center_height, grade, hitch_force_longitudinal,
                          hitch_height, hitch_force_vertical, hitch_to_rear_axle)
    return front_axle_load_at(rear, weight, grade, hitch_force_vertical)


def front_axle_load_at(rear_load, weight, grade=0.0, hitch_force_vertical=0.0):
    """Eq 1's front share from the rear axle load: W_f = W cos(theta) + R_hz
    - W_r [N] (the road carries the weight's normal component and the
    hitch's vertical force, axle by axle)."""
    return weight * np.cos(grade) + hitch_force_vertical - rear_load


def _is_zero(x) -> bool:
    # (a plain number only: an array, even a zero one, takes the general
    # formula, which gives the same values with an op more)
    return isinstance(x, (float, int)) and x == 0.0


def traction_limited_rear_axle_load(friction, moment, wheelbase, cg_height, resistance=0.0):
    """W_r when the whole traction is used [N]: eq 1's load at the
    acceleration the tyres' full force ``mu W_r`` gives,
    W_r = (moment - resistance h) / (L - mu h).

    With ``resistance`` = 0 it is eq 4 (eq 27 with eq 3), W_r = moment / (L - mu h)
    (W b / (L - mu h) on level ground with no drag). ``resistance`` is every
    force against the car but the tyres' (see :func:`traction_limit`): the car
    then accelerates at (mu W_r - resistance) / M, and eq 1 gives
    W_r = (moment + (mu W_r - resistance) h) / L. ``moment`` from
    :func:`static_moment`.
    """
    if not _is_zero(resistance):
        moment = moment - resistance * cg_height
    return moment * (1.0 / (wheelbase - friction * cg_height))


def available_tractive_force(friction, moment, wheelbase, cg_height, resistance=0.0):
    """F_xr(available) = mu W_r, eq 5 (with eq 27's drag moment, the force
    behind eq 28) [N], W_r from :func:`traction_limited_rear_axle_load`.

    >>> round(available_tractive_force(0.9, 2000.0 * 0.9, 1.5, 0.5), 4)
    1542.8571
    """
    return friction * traction_limited_rear_axle_load(friction, moment, wheelbase, cg_height,
                                                      resistance)


def traction_limit(friction, moment, wheelbase, cg_height, weight, resistance=0.0):
    """The most acceleration the driven tyres allow [m/s^2]: what their full
    force (:func:`available_tractive_force`) leaves over the resistances,
    over the mass.

    With ``resistance`` = 0 it is the paper's eq 28,

        a_max = (W b + D_A h_a) / (L - mu h) * mu g / W,

    that is eq 3, M a = mu W_r, with eq 27's load: the whole tyre force goes
    into accelerating the car. That holds on level ground with no hitch and
    no resistance (section II derives it so); on a grade the load's moment
    rises with W h sin(theta) and nothing takes g sin(theta) away, so the
    limit rises on a hill, and behind a sled it can exceed mu g.

    With ``resistance`` the sum of every other force against the car (drag,
    rolling resistance, grade W sin(theta), the hitch's pull R_hx), it is the
    physical limit: the driven tyres push F = M a + resistance (the car's
    force balance) against mu W_r, with W_r = (moment + M a h) / L from eq 1
    at that acceleration. F <= mu W_r is, with L > mu h,

        a <= (mu moment - L resistance) / (M (L - mu h)),

    which is eq 28 less L resistance / (M (L - mu h)); on a bare grade, eq 28
    less g sin(theta) (its W h sin(theta) term and the grade force combine).
    ``moment`` is :func:`static_moment` (with the drag's moment).

    >>> round(traction_limit(0.9, 2000.0 * 0.9, 1.5, 0.5, 2000.0), 4)
    7.5677
    >>> round(traction_limit(0.9, 2000.0 * 0.9, 1.5, 0.5, 2000.0, resistance=100.0), 4)
    6.867
    """
    force = available_tractive_force(friction, moment, wheelbase, cg_height, resistance)
    if not _is_zero(resistance):
        force = force - resistance
    return force * (GRAVITY / weight)
