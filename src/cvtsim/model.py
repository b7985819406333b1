"""The whole vehicle model at one instant: what the drive delivers at a tyre
speed, and what the road lets the car do with it.

This is the one place where the per-equation functions of :mod:`engine`,
:mod:`cvt`, :mod:`resistance`, :mod:`traction` and :mod:`dynamics` are put
together. Both solvers call it, so they integrate the same model.

Everything here works on Python floats (fast, for the time-stepping loop) and
on numpy arrays (for batches of gearbox ratios or speeds); the gearbox ratio
may be an array too.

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

from dataclasses import dataclass
from functools import cached_property
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np

from . import cvt
from .cvt import CLUTCHING, GOVERNED, SHIFTING
from .dynamics import (acceleration, effective_mass, equivalent_inertia,
                       tractive_force, wheel_angular_acceleration)
from .engine import engine_torque
from .resistance import aerodynamic_drag, grade_resistance, rolling_resistance
from .traction import available_tractive_force, static_moment, traction_limit
from .vehicle import GRAVITY, Vehicle


def _select(index, choices):
    """``choices[index]`` elementwise; ``choices`` are functions of no
    argument, and for a scalar ``index`` only the chosen one is called."""
    if isinstance(index, (int, np.integer)):
        return choices[index]()
    return np.choose(index, [choice() for choice in choices])  # (choose broadcasts)


def _where(condition, if_true, if_false):
    if isinstance(condition, (bool, np.bool_)):
        return if_true if condition else if_false
    return np.where(condition, if_true, if_false)


def _where_lazy(condition, if_true, if_false):
    """:func:`_where` of two functions of no argument; for a scalar
    ``condition`` only the chosen one is called."""
    if isinstance(condition, (bool, np.bool_)):
        return if_true() if condition else if_false()
    return np.where(condition, if_true(), if_false())


def _not(x):
    if isinstance(x, (bool, np.bool_)):
        return not x
    return np.logical_not(x)


def _clip(x, lo, hi):
    if isinstance(x, float) and isinstance(lo, float) and isinstance(hi, float):
        return min(max(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


class DriveState(NamedTuple):
    """What the engine and CVT deliver at a tyre surface speed."""

    phase: int  #: index into :data:`cvt.PHASES`
    engine_speed: float  #: [rpm]
    cvt_ratio: float  #: N_CVT [-]
    overall_ratio: float  #: N_tf [-]
    torque: float  #: engine (or clutch, eq 24) torque [N m]
    efficiency: float  #: eta_tf [-]
    tractive_force: float  #: eq 6 [N]
    inertia: float  #: eq 13 bracket [kg m^2]
    effective_mass: float  #: eq 15 denominator [kg]


class RoadState(NamedTuple):
    """Resistances and traction at a vehicle speed."""

    drag_force: float  #: eq 11 [N]
    rolling_resistance_force: float  #: eq 12 [N]
    other_resistance: float  #: grade and hitch [N]
    moment: float  #: numerator of eqs 4 and 28 [N m]
    traction_limit: float  #: eq 28 with mu [m/s^2]
    sliding_friction_force: float  #: mu_k W_r, eq 28 with mu_k, times M [N]
    sliding_acceleration: float  #: eq 28 with mu_k [m/s^2]


@dataclass(frozen=True)
class Model:
    """A vehicle with a gearbox ratio (a float or an array of them), and the
    constants that follow from it."""

    vehicle: Vehicle
    gearbox_ratio: object

    def __post_init__(self):
        v = self.vehicle
        g = self.gearbox_ratio
        set_ = object.__setattr__
        set_(self, "boundaries", cvt.phase_boundaries(v, g))
        set_(self, "low_ratio", cvt.overall_ratio(v.cvt_low_ratio, g, v.final_drive_ratio))
        set_(self, "high_ratio", cvt.overall_ratio(v.cvt_high_ratio, g, v.final_drive_ratio))
        set_(self, "clutch_coefficients", cvt.clutch_torque_coefficients(
            v.idle_clutch_torque, v.idle_speed, v.engagement_speed, v.torque_polynomial))
        set_(self, "efficiency_clutching", float(cvt.phase_efficiency(CLUTCHING, v)))
        set_(self, "efficiency_fixed", float(cvt.phase_efficiency(cvt.LOW, v)))
        set_(self, "efficiency_shifting", float(cvt.phase_efficiency(SHIFTING, v)))
        set_(self, "weight", v.weight)
        set_(self, "drag_factor", aerodynamic_drag(1.0, v.air_density, v.drag_coefficient,
                                                   v.frontal_area))
        set_(self, "rolling_force", float(rolling_resistance(
            v.weight, v.rolling_resistance_coefficient, v.grade)))
        set_(self, "other_force", float(grade_resistance(v.weight, v.grade))
             + v.hitch_force_longitudinal)
        set_(self, "moment_at_rest", float(static_moment(
            v.weight, v.cg_to_front_axle, 0.0, v.aero_center_height, v.grade, v.cg_height,
            v.hitch_force_longitudinal, v.hitch_height, v.hitch_force_vertical,
            v.hitch_to_rear_axle, v.wheelbase)))

    @classmethod
    def of(cls, vehicle: Vehicle, gearbox_ratio=None) -> "Model":
        ratio = vehicle.gearbox_ratio if gearbox_ratio is None else gearbox_ratio
        if not isinstance(ratio, float):
            ratio = np.asarray(ratio, dtype=float)
            if ratio.ndim == 0:
                ratio = float(ratio)
        return cls(vehicle, ratio)

    # -- the drive ------------------------------------------------------------
    def phase(self, road_speed):
        """Phase index at a tyre surface speed (see :data:`cvt.PHASES`)."""
        ve, vs1, vs2, vmax = self.boundaries
        # "* 1": numpy adds booleans as a logical or.
        return ((road_speed >= ve) * 1 + (road_speed >= vs1) * 1 + (road_speed >= vs2) * 1
                + (road_speed >= vmax) * 1)

    def drive(self, road_speed, slipping=False, phase=None) -> DriveState:
        """Engine and CVT state at a tyre surface speed ``omega_w r`` [m/s]
        (paper IV.A-C: eqs 16-26)."""
        v = self.vehicle
        ve, vs1, vs2, vmax = self.boundaries
        if phase is None:
            phase = self.phase(road_speed)
        r = v.tyre_radius
        low, high = self.low_ratio, self.high_ratio
        # (Each branch is a function: with the phase given as an int, only
        # that phase's formulas are evaluated.)
        engine_speed = _select(phase, (
            lambda: cvt.clutching_engine_speed(road_speed, v.idle_speed, v.engagement_speed,
                                               ve),
            lambda: cvt.engine_speed_at(road_speed, low, r),
            lambda: v.shift_speed,
            lambda: cvt.engine_speed_at(road_speed, high, r),
            lambda: v.governed_speed,
        ))

        def shifting():
            return cvt.shifting_cvt_ratio(_clip(road_speed, vs1, vs2), v.shift_speed,
                                          self.gearbox_ratio, r, v.final_drive_ratio)

        def low_cvt():
            return v.cvt_low_ratio

        def high_cvt():
            return v.cvt_high_ratio

        cvt_ratio = _select(phase, (low_cvt, low_cvt, shifting, high_cvt, high_cvt))
        if isinstance(phase, (int, np.integer)) and phase != SHIFTING:
            # A fixed CVT ratio: N_tf, eq 13's inertia and eq 15's mass are constants.
            ratio, inertia, mass = self._fixed_ratio_terms[phase > SHIFTING]
        else:
            ratio = cvt.overall_ratio(cvt_ratio, self.gearbox_ratio, v.final_drive_ratio)
            inertia, mass = self._inertia_terms(ratio)
        belt_slipping = (phase == CLUTCHING) & _not(slipping)
        torque = _where_lazy(belt_slipping,
                             lambda: cvt.clutch_torque(engine_speed, self.clutch_coefficients),
                             lambda: engine_torque(engine_speed, v.torque_polynomial))
        efficiency = _where(belt_slipping, self.efficiency_clutching,
                            _where(phase == SHIFTING, self.efficiency_shifting,
                                   self.efficiency_fixed))
        return DriveState(
            phase, engine_speed, cvt_ratio, ratio, torque, efficiency,
            tractive_force(torque, ratio, efficiency, r), inertia, mass,
        )

    def _inertia_terms(self, ratio):
        """Eq 13's bracket and eq 15's denominator at an overall ratio."""
        v = self.vehicle
        inertia = equivalent_inertia(ratio, v.primary_inertia, v.transmission_inertia,
                                     v.wheel_inertia, v.driveshaft_inertia,
                                     v.final_drive_ratio)
        return inertia, effective_mass(v.mass, inertia, v.tyre_radius)

    @cached_property
    def _fixed_ratio_terms(self):
        """(N_tf, eq 13's bracket, eq 15's denominator) at the CVT's low ratio
        and in overdrive, worked out once (performance only)."""
        return tuple((ratio, *self._inertia_terms(ratio))
                     for ratio in (self.low_ratio, self.high_ratio))

    # -- the road ---------------------------------------------------------------
    def road(self, speed) -> RoadState:
        """Resistances and traction limits at a vehicle speed [m/s]
        (eqs 11, 12, 27, 28)."""
        v = self.vehicle
        drag = self.drag_factor * speed * speed
        moment = self.moment_at_rest + drag * v.aero_center_height
        limit = traction_limit(v.static_friction, moment, v.wheelbase, v.cg_height,
                               self.weight)
        sliding = available_tractive_force(v.kinetic_friction, moment, v.wheelbase,
                                           v.cg_height)
        return RoadState(drag, self.rolling_force, self.other_force, moment, limit,
                         sliding, sliding / v.mass)

    def rear_axle_load(self, road, acceleration):
        """Dynamic rear axle load W_r, eq 1 (eq 27 on level ground) [N]."""
        v = self.vehicle
        return (road.moment + v.mass * acceleration * v.cg_height) / v.wheelbase

    def power_limited_acceleration(self, speed, drive=None, road=None):
        """Eq 15 at a vehicle speed with gripping tyres [m/s^2]; zero once governed."""
        d = self.drive(speed) if drive is None else drive
        r = self.road(speed) if road is None else road
        a = acceleration(d.tractive_force, r.drag_force, r.rolling_resistance_force,
                         d.effective_mass, r.other_resistance)
        return _where(d.phase == GOVERNED, 0.0 * a, a)

    def slip_margin(self, speed):
        """Power-limited minus traction-limited acceleration (eq 15 - eq 28)
        [m/s^2]; the tyres slip where it is positive."""
        return self.power_limited_acceleration(speed) - self.road(speed).traction_limit

    def sliding_rates(self, speed, road_speed, road=None):
        """Vehicle and tyre-surface accelerations while sliding [m/s^2]:
        eq 28 with mu_k, and r times eq 29."""
        v = self.vehicle
        rd = self.road(speed) if road is None else road
        d = self.drive(road_speed, slipping=True)
        alpha = wheel_angular_acceleration(d.torque, d.overall_ratio, d.efficiency,
                                           rd.sliding_friction_force, v.tyre_radius,
                                           d.inertia)
        surface = alpha * v.tyre_radius
        # The governor holds the engine, so the wheels, at the governed speed.
        surface = _where((d.phase == GOVERNED) & (surface > 0), 0.0 * surface, surface)
        return rd.sliding_acceleration, surface, d, rd

    # -- lean array forms of eq 15 and the sliding rates, for the exact solver -------
    @cached_property
    def _folded(self):
        """Constants the lean kernels share, worked out once: N_tf V while
        shifting (eq 26 times the gearbox and final drive ratios), the
        inertia charged with N_tf^2 and the rest of eq 13's bracket, rpm per
        m/s of tyre speed in low and in overdrive (eq 25), 1 / V_e^2 (eq 20)
        and the engine torque at the shift and the governed speeds (eq 16)."""
        v = self.vehicle
        r = v.tyre_radius
        ve = self.boundaries[0]
        return SimpleNamespace(
            shift_ratio=v.shift_speed * r / cvt.RPM_PER_RAD_S,
            rot=v.primary_inertia + v.transmission_inertia,
            j_fixed=v.driveshaft_inertia * v.final_drive_ratio ** 2 + v.wheel_inertia,
            k_low=cvt.RPM_PER_RAD_S * self.low_ratio / r,
            k_high=cvt.RPM_PER_RAD_S * self.high_ratio / r,
            inv_ve2=1.0 / (ve * ve),
            torque_shift=engine_torque(v.shift_speed, v.torque_polynomial),
            torque_governed=engine_torque(v.governed_speed, v.torque_polynomial))

    def _shifting_terms(self, u):
        """While shifting, at tyre speed ``u``: N_tf (eq 26) and eq 13's
        bracket, as the lean kernels fold them."""
        folded = self._folded
        _, vs1, vs2, _ = self.boundaries
        ratio = folded.shift_ratio / np.minimum(np.maximum(u, vs1), vs2)
        j = ratio * ratio
        j *= folded.rot
        j += folded.j_fixed
        return ratio, j

    def _kernel_engine_speed(self, phase):
        """The engine speed [rpm] at tyre speed ``u`` as a function, in the
        clutching phase (eq 20) and at the fixed ratios (eq 25), as the lean
        kernels fold it; None in the other phases."""
        folded = self._folded
        if phase == CLUTCHING:
            idle = self.vehicle.idle_speed
            span, inv_ve2 = self.vehicle.engagement_speed - idle, folded.inv_ve2
            return lambda u: idle + span * (u * u * inv_ve2)
        if phase in (cvt.LOW, cvt.OVERDRIVE):
            k = folded.k_low if phase == cvt.LOW else folded.k_high
            return lambda u: k * u
        return None

    def grip_kernel(self, phase: int):
        """:meth:`power_limited_acceleration` and :meth:`slip_margin` with the
        phase held at ``phase`` (an int), as two functions over the model's
        constants: ``accel(u)`` (eq 15) and ``accel_margin(u) -> (eq 15,
        eq 15 - eq 28)``.

        The same equations as :meth:`drive`, :meth:`road` and eq 15 with the
        constants folded once (eq 28 as ``a_0 + a_2 D_A``, the tractive force
        as the torque times one gain, while shifting the overall ratio as
        ``N_s r / (60 / 2 pi) / V``), so they agree to rounding, not to the
        bit (the tests check 1e-12). Performance only.
        """
        cache = self.__dict__.setdefault("_grip_kernels", {})
        if phase in cache:
            return cache[phase]
        v = self.vehicle
        r = v.tyre_radius
        rr = r * r
        (low, _, m_low), (high, _, m_high) = self._fixed_ratio_terms
        drag_factor = self.drag_factor
        mu, mass = v.static_friction, v.mass
        # Eq 28: mu (W b + D_A h_a) / (L - mu h) g / W = limit_0 + limit_2 D_A.
        limit_scale = mu / (v.wheelbase - mu * v.cg_height) * GRAVITY / self.weight
        limit_0 = self.moment_at_rest * limit_scale
        limit_2 = v.aero_center_height * limit_scale
        resist = self.rolling_force + self.other_force
        poly = v.torque_polynomial
        eta_c, eta_f, eta_s = (self.efficiency_clutching, self.efficiency_fixed,
                               self.efficiency_shifting)
        folded = self._folded
        drive_shift = folded.torque_shift * eta_s / r
        drive_governed = folded.torque_governed * high * eta_f / r
        shifting_terms = self._shifting_terms
        engine_speed = self._kernel_engine_speed(phase)

        if phase == CLUTCHING:
            gain, clutch = low * eta_c / r, self.clutch_coefficients

            def force_mass(u):
                return cvt.clutch_torque(engine_speed(u), clutch) * gain, m_low
        elif phase == SHIFTING:
            def force_mass(u):
                ratio, em = shifting_terms(u)
                em *= 1.0 / rr
                em += mass
                return ratio * drive_shift, em
        elif phase == GOVERNED:
            def force_mass(u):
                return drive_governed, m_high
        else:
            gain, em = (low * eta_f / r, m_low) if phase < SHIFTING else (high * eta_f / r, m_high)

            def force_mass(u):
                return engine_torque(engine_speed(u), poly) * gain, em

        governed = phase == GOVERNED

        def accel_drag(u):
            drag = drag_factor * (u * u)
            force, em = force_mass(u)
            a = (force - drag - resist) / em
            return (0.0 * a if governed else a), drag

        def accel(u):
            return accel_drag(u)[0]

        def accel_margin(u):
            a, drag = accel_drag(u)
            return a, a - (limit_0 + limit_2 * drag)

        cache[phase] = accel, accel_margin
        return accel, accel_margin

    def sliding_kernel(self, phase: int):
        """:meth:`sliding_rates` with the tyre surface speed held in ``phase``
        (an int), as a function ``rates(speed, road_speed, out) -> raw`` over
        the model's constants: it writes eq 28 with mu_k into ``out[0]``, r
        times eq 29 into ``out[1]`` (zero in the governed phase, where the
        governor holds the wheels) and the speed into ``out[2]``, and returns
        r times eq 29 itself (whose sign ends the governor's hold).

        The same equations as :meth:`road`, :meth:`drive` and eq 29 with the
        constants folded once: the sliding friction force as
        ``F_0 + F_2 v^2`` (eq 28's moment), and while shifting the overall
        ratio as ``N_s r / (60 / 2 pi) / V`` (eq 26 times the gearbox and
        final drive). So they agree to rounding, not to the bit (the tests
        check 1e-12 of the terms). Performance only.
        """
        cache = self.__dict__.setdefault("_sliding_kernels", {})
        if phase in cache:
            return cache[phase]
        v = self.vehicle
        r = v.tyre_radius
        (low, j_low, _), (high, j_high, _) = self._fixed_ratio_terms
        mu_k = v.kinetic_friction
        base = v.wheelbase - mu_k * v.cg_height
        # mu_k (W b + D_A h_a) / (L - mu_k h), with D_A = drag_factor V^2; times r.
        f0 = mu_k * self.moment_at_rest / base * r
        f2 = mu_k * self.drag_factor * v.aero_center_height / base * r
        per_mass = 1.0 / (v.mass * r)
        poly = v.torque_polynomial
        eta_f, eta_s = self.efficiency_fixed, self.efficiency_shifting
        folded = self._folded
        drive_shift = folded.torque_shift * eta_s
        drive_governed = folded.torque_governed * high * eta_f
        shifting_terms = self._shifting_terms
        engine_speed = self._kernel_engine_speed(phase)

        if phase == SHIFTING:
            def surface(uw, friction_r):
                ratio, j = shifting_terms(uw)
                s = ratio * drive_shift
                s -= friction_r
                s /= j
                return s
        elif phase == GOVERNED:
            def surface(uw, friction_r):
                return (drive_governed - friction_r) / j_high
        else:
            gain, j = (low * eta_f, j_low) if phase < SHIFTING else (high * eta_f, j_high)

            def surface(uw, friction_r):
                return (engine_torque(engine_speed(uw), poly) * gain - friction_r) / j

        governed = phase == GOVERNED

        def rates(u, uw, out):
            friction_r = u * u
            friction_r *= f2
            friction_r += f0
            raw = surface(uw, friction_r)
            raw *= r
            out[0] = friction_r * per_mass
            if governed:
                out[1] = 0.0
            else:
                out[1] = raw
            out[2] = u
            return raw

        cache[phase] = rates
        return rates

    # -- a fast scalar form, for the time-stepping loop ---------------------------
    def scalar_kernel(self):
        """The per-step quantities of :meth:`drive`, :meth:`road`,
        :meth:`power_limited_acceleration` and :meth:`sliding_rates` for a
        float gearbox ratio, as two closures over the run's constants:

        * ``grip(v) -> (a, phase, traction_limit, engine_speed, tractive_force)``:
          eq 15 at vehicle speed ``v`` with gripping tyres (not yet zeroed when
          governed), the phase, eq 28 with mu, and the engine speed and
          tractive force (eqs 6, 16-26) behind eq 15;
        * ``slide(v, vw) -> (a, a_w, phase, engine_speed, tractive_force)``:
          eq 28 with mu_k, r times eq 29 (zero at the governor while it would be
          positive), and the drive at the tyre surface speed ``vw``.

        They do the same floating-point operations in the same order as the
        general functions (so they give the same results to the last bit; the
        tests check this) but skip the branches of the phases not in use, the
        numpy dispatch and the result tuples. Performance only.
        """
        if not isinstance(self.gearbox_ratio, float):
            raise TypeError("scalar_kernel needs a float gearbox ratio")
        v = self.vehicle
        ve, vs1, vs2, vmax = self.boundaries
        r = v.tyre_radius
        rr = r * r
        mass = v.mass
        g_ratio, nf = self.gearbox_ratio, v.final_drive_ratio
        low, high = self.low_ratio, self.high_ratio
        idle, span = v.idle_speed, v.engagement_speed - v.idle_speed
        shift, governed = v.shift_speed, v.governed_speed
        k_low = cvt.RPM_PER_RAD_S * low
        k_high = cvt.RPM_PER_RAD_S * high
        shift_num = shift * r
        shift_den = cvt.RPM_PER_RAD_S * g_ratio * nf
        ca, cb, cc = self.clutch_coefficients
        poly = tuple(v.torque_polynomial)
        quadratic = len(poly) == 3
        p2, p1, p0 = poly if quadratic else (0.0, 0.0, 0.0)

        def torque_of(n):
            if quadratic:
                return (p2 * n + p1) * n + p0
            result = 0.0 * n
            for c in poly:
                result = result * n + c
            return result

        rot = v.primary_inertia + v.transmission_inertia
        shaft_term = v.driveshaft_inertia * nf * nf
        wheel = v.wheel_inertia

        def mass_of(ratio):
            return mass + (rot * ratio * ratio + shaft_term + wheel) / rr

        def inertia_of(ratio):
            return rot * ratio * ratio + shaft_term + wheel

        m_low, m_high = mass_of(low), mass_of(high)
        j_low, j_high = inertia_of(low), inertia_of(high)
        eta_c, eta_f, eta_s = (self.efficiency_clutching, self.efficiency_fixed,
                               self.efficiency_shifting)
        torque_shift, torque_governed = torque_of(shift), torque_of(governed)
        drag_factor, moment0, h_a = self.drag_factor, self.moment_at_rest, v.aero_center_height
        rolling, other = self.rolling_force, self.other_force
        mu, mu_k = v.static_friction, v.kinetic_friction
        grip_base = v.wheelbase - mu * v.cg_height
        slide_base = v.wheelbase - mu_k * v.cg_height
        weight = self.weight

        def grip(u):
            drag = drag_factor * u * u
            moment = moment0 + drag * h_a
            limit = mu * (moment / grip_base) * GRAVITY / weight
            if u < ve:
                n = idle + span * (u / ve) ** 2
                force = ((ca * n + cb) * n + cc) * low * eta_c / r
                return (force - drag - rolling - other) / m_low, 0, limit, n, force
            if u < vs1:
                n = k_low * u / r
                torque = (p2 * n + p1) * n + p0 if quadratic else torque_of(n)
                force = torque * low * eta_f / r
                return (force - drag - rolling - other) / m_low, 1, limit, n, force
            if u < vs2:
                ratio = shift_num / (shift_den * min(max(u, vs1), vs2)) * g_ratio * nf
                force = torque_shift * ratio * eta_s / r
                em = mass + (rot * ratio * ratio + shaft_term + wheel) / rr
                return (force - drag - rolling - other) / em, 2, limit, shift, force
            if u < vmax:
                n = k_high * u / r
                torque = (p2 * n + p1) * n + p0 if quadratic else torque_of(n)
                force = torque * high * eta_f / r
                return (force - drag - rolling - other) / m_high, 3, limit, n, force
            force = torque_governed * high * eta_f / r
            return (force - drag - rolling - other) / m_high, 4, limit, governed, force

        def slide(u, uw):
            drag = drag_factor * u * u
            moment = moment0 + drag * h_a
            friction = mu_k * (moment / slide_base)
            if uw < ve:
                n = idle + span * (uw / ve) ** 2
                torque, ratio, eta, j, phase = torque_of(n), low, eta_f, j_low, 0
            elif uw < vs1:
                n = k_low * uw / r
                torque, ratio, eta, j, phase = torque_of(n), low, eta_f, j_low, 1
            elif uw < vs2:
                n = shift
                ratio = shift_num / (shift_den * min(max(uw, vs1), vs2)) * g_ratio * nf
                torque, eta, j, phase = torque_shift, eta_s, inertia_of(ratio), 2
            elif uw < vmax:
                n = k_high * uw / r
                torque, ratio, eta, j, phase = torque_of(n), high, eta_f, j_high, 3
            else:
                n = governed
                torque, ratio, eta, j, phase = torque_governed, high, eta_f, j_high, 4
            surface = (torque * ratio * eta - friction * r) / j * r
            if phase == 4 and surface > 0:
                surface = 0.0
            return friction / mass, surface, phase, n, torque * ratio * eta / r

        return grip, slide
