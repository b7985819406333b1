"""The model at one instant, phase by phase: the one place where the leaf
functions of :mod:`engine`, :mod:`cvt`, :mod:`resistance`, :mod:`traction`
and :mod:`dynamics` are composed into eq 15 (gripping tyres) and eqs 28-29
(sliding tyres). Both solvers, the studies and the figures call these.

The per-phase functions (:func:`drive`, :func:`grip`, :func:`slide`) take the
phase as an int and evaluate only that phase's formulas; the others
(:func:`drive_state`, :func:`road_state`, :func:`series_columns`, ...) take
the phase per entry and dispatch to them. All work on floats (one run) and on
arrays: a :class:`cvtsim.model.model.Model` of one design a row with speeds of shape
``(n,)``, or ``model.take(rows, column=True)`` with speeds ``(k, m)``.

The reading of the paper's wheel slip (section IV.D) used throughout:

* The tyres grip while the power-limited acceleration (eq 15) does not exceed
  the traction limit of eq 28 with the static friction ``mu``.
* Once it does, the tyres slide. The vehicle then accelerates at eq 28 with
  the kinetic friction ``mu_k`` (as the paper says, drag and rolling
  resistance are left out of this acceleration), and the driven wheels speed
  up by eq 29. The engine speed and the CVT ratio follow the wheels' surface
  speed ``omega_w r``, not the vehicle speed. In the clutching phase sliding
  locks the clutch: the torque becomes eq 16's and the CVT's fixed-ratio
  efficiency applies. At the governed speed the governor holds the wheels.
* The tyres grip again when the wheels' surface speed has come back down to the
  vehicle speed (the sliding speed is zero), provided the power-limited
  acceleration is then within the traction limit; otherwise they go on sliding.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from cvtsim.model import cvt_parts
from cvtsim.physics import cvt, dynamics, engine, resistance, traction
from cvtsim.physics.cvt import CLUTCHING, GOVERNED, LOW, OVERDRIVE, SHIFTING


class DriveState(NamedTuple):
    """What the engine and CVT deliver at a tyre surface speed."""

    phase: object  #: a :class:`cvt.Phase` number (or an array of them)
    engine_speed: object  #: [rpm]
    cvt_ratio: object  #: N_CVT [-]
    overall_ratio: object  #: N_tf [-]
    torque: object  #: engine (or clutch, eq 24) torque [N m]
    efficiency: object  #: eta_tf [-]
    tractive_force: object  #: eq 6 [N]
    inertia: object  #: eq 13 bracket [kg m^2]
    effective_mass: object  #: eq 15 denominator [kg]


class RoadState(NamedTuple):
    """Resistances and traction at a vehicle speed."""

    drag_force: object  #: eq 11 [N]
    rolling_resistance_force: object  #: eq 12 [N]
    other_resistance: object  #: grade and hitch [N]
    moment: object  #: numerator of eqs 1, 4 and 28 [N m]
    traction_limit: object  #: eq 28 with mu [m/s^2]
    sliding_friction_force: object  #: mu_k W_r, eq 5 with mu_k [N]
    sliding_acceleration: object  #: eq 28 with mu_k [m/s^2]


def _clip(x, lo, hi):
    if isinstance(x, float) and isinstance(lo, float) and isinstance(hi, float):
        return min(max(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


def phase_at(model, road_speed):
    """The phase at a tyre surface speed [m/s] (a :class:`cvt.Phase` number)."""
    ve, vs1, vs2, vmax = model.boundaries
    # "* 1": numpy adds booleans as a logical or.
    return ((road_speed >= ve) * 1 + (road_speed >= vs1) * 1 + (road_speed >= vs2) * 1
            + (road_speed >= vmax) * 1)


# -- one phase --------------------------------------------------------------------

def transmission(model, phase: int, road_speed, sliding: bool = False):
    """Engine and CVT in ``phase`` at a tyre surface speed ``omega_w r`` [m/s]
    (paper IV.A-C: eqs 16-26, eq 13): ``(engine_speed, cvt_ratio,
    overall_ratio, torque, efficiency, inertia)``.

    Sliding in the clutching phase locks the clutch: eq 16's torque at the
    fixed-ratio efficiency instead of eq 24 at the clutching one.
    """
    m = model
    u = road_speed
    if phase == SHIFTING:
        if m.cvt_model == "parts":  # the parts' shift curve (eqs R1-R2)
            speed, cvt_ratio = cvt_parts.shifting_drive(m, u)
            torque = engine.engine_torque(speed, m.torque_polynomial)
        else:  # eq 26 at the shift speed
            _, vs1, vs2, _ = m.boundaries
            cvt_ratio = cvt.shifting_cvt_ratio(_clip(u, vs1, vs2), m.shift_speed,
                                               m.gearbox_ratio, m.tyre_radius,
                                               m.final_drive_ratio)
            speed, torque = m.shift_speed, m.torque_shift
        ratio = cvt.overall_ratio(cvt_ratio, m.gearbox_ratio, m.final_drive_ratio)
        if m.inertia_unlinked is None:  # eq 13 at the shifting ratio (the paper's)
            inertia = dynamics.equivalent_inertia(ratio, m.primary_inertia,
                                                  m.transmission_inertia, m.wheel_inertia,
                                                  m.driveshaft_inertia, m.final_drive_ratio)
        else:
            inertia = m.inertia_unlinked
        return speed, cvt_ratio, ratio, torque, m.efficiency_shifting, inertia
    low = phase < SHIFTING
    cvt_ratio = m.cvt_low_ratio if low else m.cvt_high_ratio
    ratio = m.low_ratio if low else m.high_ratio
    inertia = m.inertia_low if low else m.inertia_high
    efficiency = m.efficiency_fixed
    if phase == CLUTCHING:
        speed = cvt.clutching_engine_speed(u, m.idle_speed, m.engagement_speed,
                                           m.boundaries[0])
        if m.inertia_unlinked is not None:
            inertia = m.inertia_unlinked
        if sliding:
            torque = engine.engine_torque(speed, m.torque_polynomial)
        else:
            torque = cvt.clutch_torque(speed, m.clutch_coefficients)
            efficiency = m.efficiency_clutching
    elif phase == GOVERNED:
        speed, torque = m.governed_speed, m.torque_governed
    else:
        speed = cvt.engine_speed_at(u, ratio, m.tyre_radius)
        torque = engine.engine_torque(speed, m.torque_polynomial)
    return speed, cvt_ratio, ratio, torque, efficiency, inertia


def drive(model, phase: int, road_speed, sliding: bool = False) -> DriveState:
    """:func:`transmission` with the tractive force at the tyres (eq 6) and
    eq 15's mass (rotating inertia included, eq 13)."""
    m = model
    speed, cvt_ratio, ratio, torque, efficiency, inertia = transmission(m, phase, road_speed,
                                                                        sliding)
    if phase == SHIFTING and m.mass_unlinked is None:
        mass = dynamics.effective_mass(m.mass, inertia, m.tyre_radius)
    elif phase in (CLUTCHING, SHIFTING) and m.mass_unlinked is not None:
        mass = m.mass_unlinked
    else:
        mass = m.mass_low if phase < SHIFTING else m.mass_high
    force = dynamics.tractive_force(torque, ratio, efficiency, m.tyre_radius)
    return DriveState(phase, speed, cvt_ratio, ratio, torque, efficiency, force, inertia, mass)


def drag_and_moment(model, speed):
    """Eq 11's drag at a vehicle speed and eq 1's moment with it [N, N m]."""
    m = model
    drag = resistance.aerodynamic_drag(speed, m.air_density, m.drag_coefficient,
                                       m.frontal_area)
    return drag, traction.with_drag_moment(m.moment_at_rest, drag, m.aero_center_height)


def front_load(model, speed, acceleration):
    """Eq 1's front axle load [N] at a vehicle speed and the car's
    acceleration (:func:`traction.front_axle_load`): the front wheels lift
    where it falls to zero."""
    m = model
    _, moment = drag_and_moment(m, speed)
    rear = traction.rear_axle_load_at(moment, m.mass, acceleration, m.cg_height, m.wheelbase)
    return traction.front_axle_load_at(rear, m.weight, m.grade, m.hitch_force_vertical)


def checked_resistance(model, drag):
    """Every force against the car but the tyres' drive, as the traction check
    counts it [N]: with ``traction_check = "force"`` drag, rolling resistance,
    grade and hitch (the car's force balance, :func:`traction.traction_limit`);
    with ``"paper"`` none (eq 28 as printed)."""
    if model.traction_check == "paper":
        return 0.0
    return drag + (model.rolling_force + model.other_force)


def grip(model, phase: int, speed, margin: bool = True):
    """Eq 15 with gripping tyres in ``phase`` (an int; once governed, held by
    :func:`governor_hold`) at vehicle speed ``speed``, and with ``margin``
    also the slip margin, eq 15 less the traction limit (the tyres slip where
    it is positive) [m/s^2]: the one place either is worked out."""
    m = model
    d = drive(m, phase, speed)
    drag, moment = drag_and_moment(m, speed)
    a = dynamics.acceleration(d.tractive_force, drag, m.rolling_force, d.effective_mass,
                              m.other_force)
    a = governor_hold(phase, a)
    if not margin:
        return a
    limit = traction.traction_limit(m.static_friction, moment, m.wheelbase, m.cg_height,
                                    m.weight, checked_resistance(m, drag))
    return a, a - limit


def sliding_grip(model, moment, resist):
    """Sliding tyres' friction force, mu_k times the rear load of eq 1 at the
    car's acceleration [N], and that acceleration: the force less the
    resistances, over the mass (eq 28 with mu_k when they are left out, as
    the paper does) [m/s^2]."""
    m = model
    friction = traction.available_tractive_force(m.kinetic_friction, moment, m.wheelbase,
                                                 m.cg_height, resist)
    return friction, dynamics.acceleration(friction, 0.0, 0.0, m.mass, resist)


def slide(model, phase: int, speed, road_speed):
    """Sliding tyres with the surface speed ``road_speed`` in ``phase``: the
    vehicle's acceleration and the surface's, r times eq 29 (before the
    governor's hold) [m/s^2].

    The tyres pass ``mu_k`` times the rear axle load of eq 1 at the car's
    acceleration; the car moves at the traction limit with ``mu_k``
    (:func:`traction.traction_limit`: eq 28 with ``mu_k`` as the paper
    reads IV.D, or with the resistances still acting on the sliding car),
    and that friction force, times r, brakes the wheels in eq 29.
    """
    m = model
    _, _, ratio, torque, efficiency, inertia = transmission(m, phase, road_speed, True)
    drag, moment = drag_and_moment(m, speed)
    friction, a = sliding_grip(m, moment, checked_resistance(m, drag))
    # r times eq 29 (the inertia folded with r: surface = r alpha).
    surface = dynamics.wheel_angular_acceleration(torque, ratio, efficiency, friction,
                                                  m.tyre_radius, inertia / m.tyre_radius)
    return a, surface


def governor_hold(phase: int, rate):
    """The governor's rule: at the governed speed it holds the speed while
    the drive would push beyond it, and lets it fall where the drive cannot
    hold it (``rate`` at most zero in the governed phase). The same rule for
    the car with gripping tyres (``rate`` eq 15, :func:`grip`) and for the
    wheels' surface while they slide (``rate`` r times eq 29, :func:`slide`)."""
    if phase != GOVERNED:
        return rate
    if isinstance(rate, float):
        return min(rate, 0.0)
    return np.minimum(rate, 0.0)


# -- phases per entry -------------------------------------------------------------

def by_phase(fn, model, phase, *arrays):
    """``fn(model, p, *arrays)`` evaluated group by group for the entries of
    each phase in ``phase`` (an int, or an array shaped like the arrays);
    ``fn`` returns a tuple of arrays (or floats) shaped like its inputs.

    The model's designs are taken along with the entries when it is a batch
    whose rows match them (``phase`` of shape ``(n,)``)."""
    if np.ndim(phase) == 0:
        return fn(model, int(phase), *arrays)
    phase = np.asarray(phase)
    shape = phase.shape
    arrays = [np.broadcast_to(np.asarray(a, dtype=float), shape) for a in arrays]
    rows = model.n is not None and model.per_design and phase.ndim == 1
    out = None
    for p in np.unique(phase):
        k = np.nonzero(phase == p)[0] if phase.ndim == 1 else phase == p
        sub = model.take(k) if rows else model
        res = fn(sub, int(p), *(a[k] for a in arrays))
        if out is None:
            out = [np.empty(shape, dtype=np.result_type(x, float)) for x in res]
        for whole, part in zip(out, res):
            whole[k] = part
    return tuple(out) if out is not None else tuple(np.empty(shape) for _ in range(9))


def drive_state(model, road_speed, slipping=False, phase=None) -> DriveState:
    """:func:`drive` at tyre surface speeds with phases per entry (by default
    each speed's own) and sliding per entry."""
    if phase is None:
        phase = phase_at(model, road_speed)
    if np.ndim(phase) == 0 and np.ndim(slipping) == 0:
        return drive(model, int(phase), road_speed, bool(slipping))
    # Sliding and gripping as phases of their own (10 + p: sliding in p).
    key = np.asarray(phase) + 10 * np.asarray(slipping, dtype=int)

    def one(m, k, u):
        return drive(m, k % 10, u, k >= 10)

    shape = np.broadcast_shapes(np.shape(key), np.shape(road_speed))
    values = by_phase(one, model, np.broadcast_to(key, shape), road_speed)
    return DriveState(np.broadcast_to(phase, shape).astype(int), *values[1:])


def road_state(model, speed) -> RoadState:
    """Resistances and traction limits at a vehicle speed [m/s]
    (eqs 1, 11, 12, 27, 28; the sliding car's friction force and
    acceleration as :func:`slide` has them)."""
    m = model
    drag, moment = drag_and_moment(m, speed)
    resist = checked_resistance(m, drag)
    limit = traction.traction_limit(m.static_friction, moment, m.wheelbase, m.cg_height,
                                    m.weight, resist)
    sliding, sliding_a = sliding_grip(m, moment, resist)
    return RoadState(drag, m.rolling_force, m.other_force, moment, limit, sliding, sliding_a)


def power_limited_acceleration(model, speed, drive=None, road=None):
    """Eq 15 at vehicle speeds with gripping tyres [m/s^2], each in its own
    phase (or the phases of ``drive``, a :class:`DriveState`); zero once
    governed. ``road`` is accepted for symmetry and not needed."""
    phase = phase_at(model, speed) if drive is None else drive.phase
    return by_phase(lambda m, p, v: (grip(m, p, v, margin=False),), model, phase, speed)[0]


def sliding_state(model, speed, road_speed):
    """Sliding tyres at vehicle speed ``speed`` and surface speed
    ``road_speed``: (eq 28 with mu_k, r times eq 29 with the governor's
    hold, the drive at the surface speed, the road at the vehicle speed)."""
    phase = phase_at(model, road_speed)

    def one(m, p, v, u):
        a, rate = slide(m, p, v, u)
        return a, governor_hold(p, rate)

    a, rate = by_phase(one, model, phase, speed, road_speed)
    return a, rate, drive_state(model, road_speed, True, phase), road_state(model, speed)


#: Time-series columns that :func:`series_columns` derives, in CSV order after
#: time, distance, speed, wheel speed, acceleration and phase.
DERIVED_COLUMNS = ("engine_speed", "cvt_ratio", "overall_ratio", "tractive_force",
                   "tyre_force", "drag_force", "rolling_resistance_force", "grade_force",
                   "hitch_force", "rear_axle_load", "traction_limit")


def series_columns(model, t, s, v, vw, phase, slipping, acceleration=None) -> dict:
    """A run's time series from its states (time, distance, vehicle speed,
    tyre surface speed, phase of the surface speed, sliding), every column
    of :data:`cvtsim.results.run.SERIES_COLUMNS`: while sliding, the drive at the
    tyre surface speed and eq 28 with mu_k; while gripping, the drive at the
    vehicle speed and eq 15 (or ``acceleration``, where the solver has it
    already). One builder for both solvers."""
    t, s, v, vw = (np.asarray(x, dtype=float) for x in (t, s, v, vw))
    phase = np.asarray(phase, dtype=int)
    slipping = np.asarray(slipping, dtype=bool)
    n = len(t)
    rd = road_state(model, v)
    d = drive_state(model, np.where(slipping, vw, v), slipping, phase)

    def accel(m, key, x, xw):
        p = key % 10
        if key >= 10:
            return (slide(m, p, x, xw)[0],)
        return (grip(m, p, x, margin=False),)

    if acceleration is not None:
        a = np.asarray(acceleration, dtype=float)
    else:
        a, = by_phase(accel, model, phase + 10 * slipping, v, vw) if n else (np.empty(0),)
    # The driven tyres' force on the road: the car's force balance while they
    # grip (mass times acceleration plus every resistance), mu_k times the
    # rear load while they slide.
    grade = resistance.grade_resistance(model.weight, model.grade)
    tyre = np.where(slipping, rd.sliding_friction_force,
                    model.mass * a + rd.drag_force + rd.rolling_resistance_force
                    + rd.other_resistance)
    cols = {
        "engine_speed": d.engine_speed, "cvt_ratio": d.cvt_ratio,
        "overall_ratio": d.overall_ratio, "tractive_force": d.tractive_force,
        "tyre_force": tyre,
        "drag_force": rd.drag_force, "rolling_resistance_force": rd.rolling_resistance_force,
        "grade_force": grade, "hitch_force": model.hitch_force_longitudinal,
        "rear_axle_load": traction.rear_axle_load_at(rd.moment, model.mass, a,
                                                     model.cg_height, model.wheelbase),
        "traction_limit": rd.traction_limit,
    }
    series = {"time": t, "distance": s, "speed": v, "wheel_speed": vw,
              "acceleration": np.asarray(a, dtype=float), "phase": phase}
    for name in DERIVED_COLUMNS:
        series[name] = np.broadcast_to(np.asarray(cols[name], dtype=float), (n,)).copy()
    series["wheel_slip"] = slipping
    return series


__all__ = ["CLUTCHING", "LOW", "SHIFTING", "OVERDRIVE", "GOVERNED", "DriveState", "RoadState",
           "phase_at", "drive", "grip", "slide", "governor_hold", "by_phase", "drive_state",
           "road_state", "power_limited_acceleration", "sliding_state", "series_columns",
           "drag_and_moment", "front_load"]
