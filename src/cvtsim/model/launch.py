"""The launch as the centrifugal clutch does it (``clutch_model = "parts"``,
docs/cvt-parts.md, "The launch from parts", eqs K1-K5): the parts' clutch
folded into a :class:`~cvtsim.model.model.Model`, and the right-hand side of
the slipping launch that both solvers integrate.

While the primary slips the engine is free on its own inertia, ``I_e
dw_e/dt = T_e(w_e) - T_c(w_e)`` (eq K4, ``I_e`` the vehicle's
``primary_inertia``: the engine with the primary pulley), and the car is
driven by the clutch's torque T_c (eqs K1-K2) through the low ratio at the
fixed-ratio efficiency, the parts behind the belt (secondary, gearbox,
driveshaft, wheels) each at its own speed (eq K5). The tyres grip (eq 15
with that drive), slide (eqs 28-29 with it) or hold the car at rest, as in
the rest of the run. The clutch locks where the primary's speed through the
low ratio, ``w_p = omega_w r N_tf / r``, meets the engine's.

The state, components first (``(STATE, k)`` for k rows): vehicle speed,
tyre surface speed, distance, engine speed [rad/s], and the energy
integrals the balance of the launch is checked with: the engine's work,
the clutch's slip heat, the resistances' work, the driveline's losses and
the sliding tyres' heat [J].
"""

from __future__ import annotations

import numpy as np

from cvtsim.constants import RPM_PER_RAD_S
from cvtsim.errors import ParameterError
from cvtsim.model import cvt_parts, phases
from cvtsim.physics import dynamics, engine, resistance, traction
from cvtsim.physics.parts.clutch import (
    ClutchConstants,
    clutch_constants,
    clutch_torque,
    flare_speed,
)

#: The tyres during the launch: the car standing (the clutch's drive below
#: the resistances at rest), gripping, sliding.
REST, GRIP, SLIDE = 0, 1, 2

#: The launch's state components (see the module).
SPEED, SURFACE, DISTANCE, ENGINE, ENGINE_WORK, SLIP_HEAT, RESISTANCE_WORK, DRIVELINE_LOSS, \
    TYRE_HEAT = range(9)
STATE = 9

#: The launch's events, each a function rising through zero (see
#: :func:`event_values`): the clutch engaging (the engine at eq P7's speed),
#: the car starting, the tyres slipping, gripping again, the car stopping,
#: the clutch locking.
ENGAGE, START, ONSET, REGRIP, STALL, LOCK = range(6)
#: The same, as an error names them.
EVENT_NAMES = ("the launch's clutch engaging", "the launch's car starting",
               "the launch's tyres slipping", "the launch's tyres gripping again",
               "the launch's car stopping", "the launch's clutch locking")


def fold_launch(model) -> None:
    """Fold the parts' clutch into ``model`` (``clutch_model = "parts"``):
    the constants of eqs K1-K3 of each design (``clutch_constants``), the
    flare speed (``flare_speed``, rpm), the inertia and mass behind the
    belt (``launch_inertia``, ``launch_mass``), and as ``engagement_speed``
    the parts' engagement at rest (eq P7), below which the paper's clutching
    phase (V < V_e) is never reached after the clutch locks. Raises
    :class:`ParameterError` where the engine has no inertia, or where the
    clutch would not hold the engine before the CVT shifts (no flare speed
    below the shift's start)."""
    m = model
    if np.any(np.asarray(m.primary_inertia) <= 0.0):
        raise ParameterError("primary_inertia", float(np.min(m.primary_inertia)),
                             "must be above zero with clutch_model = \"parts\": the engine "
                             "turns on its own inertia while the clutch slips (eq K4)")
    each = [clutch_constants(p) for p in cvt_parts.design_parts(m)]
    c = ClutchConstants(*(cvt_parts.stacked([e[k] for e in each])
                          for k in range(len(ClutchConstants._fields))))
    m.clutch_constants = tuple(c)
    m.engagement_speed = c.engagement_omega * RPM_PER_RAD_S
    shift_start = (cvt_parts.shift_engine_speed(m, m.shift_secondary_low)
                   if m.cvt_model == "parts" else m.shift_speed)
    m.flare_speed = flare_speed(c, m.torque_polynomial, shift_start)
    bad = np.isnan(np.atleast_1d(m.flare_speed))
    if bad.any():
        i = int(np.nonzero(bad)[0][0])
        row = f" (design row {i})" if np.size(m.flare_speed) > 1 else ""
        friction = float(np.ravel(np.broadcast_to(c.friction, bad.shape))[i])
        least = least_friction(c, m.torque_polynomial, shift_start, i)
        raise ParameterError(
            "belt_friction", friction,
            f"must be at least {least:.3g} with clutch_model = \"parts\"{row}: below it the "
            f"slipping clutch's torque (eqs K1-K2) stays under the engine's up to the "
            f"shift's start, {float(np.ravel(np.broadcast_to(shift_start, bad.shape))[i]):.0f}"
            " rpm, so the clutch would not lock before the CVT shifts")
    if np.ndim(m.flare_speed) == 0:
        m.flare_speed = float(m.flare_speed)
    m.launch_inertia = dynamics.shaft_inertia(m.gearbox_ratio, m.transmission_inertia,
                                              m.wheel_inertia, m.driveshaft_inertia,
                                              m.final_drive_ratio)
    m.launch_mass = dynamics.effective_mass(m.mass, m.launch_inertia, m.tyre_radius)


def least_friction(c: ClutchConstants, torque_polynomial, speed, row: int = 0) -> float:
    """The belt friction at which the clutch's torque (eq K2, linear in
    mu) meets the engine's at ``speed`` [rpm]: the least that makes the
    flare speed at most ``speed``."""
    pick = ClutchConstants(*(float(np.ravel(x)[row if np.size(x) > 1 else 0]) for x in c))
    speed = float(np.ravel(speed)[row if np.size(speed) > 1 else 0])
    per_unit = float(clutch_torque(speed / RPM_PER_RAD_S, pick._replace(friction=1.0)))
    return float(engine.engine_torque(speed, torque_polynomial)) / per_unit


def constants(model) -> ClutchConstants:
    """The model's clutch constants (eqs K1-K3)."""
    return ClutchConstants(*model.clutch_constants)


def clutch_torque_at(model, omega):
    """Eqs K1-K2: the slipping clutch's torque [N m] at engine speeds ``omega`` [rad/s]."""
    return clutch_torque(omega, constants(model))


def primary_speed(model, surface_speed):
    """The primary's speed behind the gripping belt [rad/s]: the tyre surface
    speed through the low ratio (eq 25 with N_CVT,low)."""
    return surface_speed * model.low_ratio / model.tyre_radius


def launch_forces(model, z, engaged):
    """At states ``z`` (``(STATE, k)``): the engine's torque at full throttle
    (eq 16), the clutch's (eqs K1-K2, zero until ``engaged``) [N m], the
    drive it gives at the tyres (eq 6 at the low ratio and the fixed-ratio
    efficiency) [N] and the primary's speed [rad/s]."""
    m = model
    omega = z[ENGINE]
    torque = engine.engine_torque(omega * RPM_PER_RAD_S, m.torque_polynomial)
    c = constants(m)
    clutch = np.where(engaged, clutch_torque(np.maximum(omega, c.engagement_omega), c), 0.0)
    drive = dynamics.tractive_force(clutch, m.low_ratio, m.efficiency_fixed, m.tyre_radius)
    return torque, clutch, drive, primary_speed(m, z[SURFACE])


def pull_at(model, s):
    """The resistances at rest but drag: rolling, grade and hitch, the
    hitch's pull growing with distance as a sled's (``R_hx + k s``) [N]."""
    # other_force holds R_hx (with the grade): the growing part comes on top.
    return (model.rolling_force + model.other_force
            + resistance.hitch_force(0.0, model.hitch_force_growth, s))


def launch_rates(model, mode, engaged, z, out=None):
    """The launch's right-hand side at states ``z`` (``(STATE, k)``), each
    row's tyres in ``mode`` (:data:`REST`, :data:`GRIP`, :data:`SLIDE`) and
    its clutch ``engaged`` or not: eq K4 for the engine; eq 15 with the
    clutch's drive and the mass behind the belt (eq K5) while gripping;
    eq 28 with mu_k and r times eq 29 with the clutch's torque while
    sliding; the car held while standing; and the powers of the energy
    integrals."""
    m = model
    out = np.empty_like(z) if out is None else out
    v, w = z[SPEED], z[SURFACE]
    torque, clutch, drive, omega_p = launch_forces(m, z, engaged)
    drag, moment = phases.drag_and_moment(m, v)
    other = pull_at(m, z[DISTANCE]) - m.rolling_force
    grip_a = dynamics.acceleration(drive, drag, m.rolling_force, m.launch_mass, other)
    resist = drag + m.rolling_force + other
    checked = resist if m.traction_check != "paper" else np.zeros_like(resist)
    friction = traction.available_tractive_force(m.kinetic_friction, moment, m.wheelbase,
                                                 m.cg_height, checked)
    slide_a = dynamics.acceleration(friction, 0.0, 0.0, m.mass, checked)
    surface = dynamics.wheel_angular_acceleration(clutch, m.low_ratio, m.efficiency_fixed,
                                                  friction, m.tyre_radius,
                                                  m.launch_inertia / m.tyre_radius)
    sliding = mode == SLIDE
    moving = mode != REST
    # (A car whose sliding tyres cannot move it against the resistances
    # stands, its wheels spinning, rather than rolling back.)
    slide_a = np.where((v <= 0.0) & (slide_a <= 0.0), 0.0, slide_a)
    out[SPEED] = np.where(sliding, slide_a, np.where(moving, grip_a, 0.0))
    out[SURFACE] = np.where(sliding, surface, out[SPEED])
    out[DISTANCE] = v
    out[ENGINE] = (torque - clutch) / m.primary_inertia
    out[ENGINE_WORK] = torque * z[ENGINE]
    out[SLIP_HEAT] = clutch * (z[ENGINE] - omega_p)
    out[RESISTANCE_WORK] = np.where(sliding, checked, resist) * v * moving
    out[DRIVELINE_LOSS] = (1.0 - m.efficiency_fixed) * clutch * omega_p
    out[TYRE_HEAT] = np.where(sliding, friction * (w - v), 0.0)
    return out


def event_values(model, mode, engaged, z):
    """The launch's event functions at states ``z`` (``(STATE, k)``), shape
    ``(6, k)``, each counted where it rises through zero in its rows' mode
    (see :data:`ENGAGE` ...): the engine speed less eq P7's; at rest, the
    clutch's drive less the resistances; gripping, the slip margin (eq 15
    less the traction limit, as :func:`cvtsim.model.phases.grip`); sliding,
    the vehicle speed less the surface speed; gripping, the car's speed
    falling to zero (its negative); moving, the primary's speed less the
    engine's (the clutch locks)."""
    m = model
    v = z[SPEED]
    _, _, drive, omega_p = launch_forces(m, z, engaged)
    drag, moment = phases.drag_and_moment(m, v)
    rest = pull_at(m, z[DISTANCE])
    a = launch_rates(m, np.full(v.shape, GRIP), engaged, z)[SPEED]
    limit = traction.traction_limit(m.static_friction, moment, m.wheelbase, m.cg_height,
                                    m.weight, 0.0 if m.traction_check == "paper"
                                    else drag + rest)
    return np.stack([z[ENGINE] - constants(m).engagement_omega + 0.0 * v,
                     drive - rest, a - limit, v - z[SURFACE], -v, omega_p - z[ENGINE]])


def initial_state(model, n: int):
    """The launch's state at rest, ``(n, STATE)``: the car standing, the
    engine at idle."""
    y = np.zeros((n, STATE))
    y[:, ENGINE] = np.broadcast_to(model.idle_speed, (n,)) / RPM_PER_RAD_S
    return y


def cannot_start(model):
    """Whether the car cannot start, one a design: the clutch's drive at
    the flare speed (the most it passes with the car at rest) is at most the
    resistances at rest, or the tyres' grip at rest is (they spin, and
    sliding grips less still); with the clutch's torque there [N m], its
    drive [N] and the tyres' grip at rest [N]."""
    m = model
    c = constants(m)
    torque = clutch_torque(np.asarray(m.flare_speed) / RPM_PER_RAD_S, c)
    drive = dynamics.tractive_force(torque, m.low_ratio, m.efficiency_fixed, m.tyre_radius)
    rest = pull_at(m, 0.0)
    grip = traction.available_tractive_force(m.static_friction, m.moment_at_rest, m.wheelbase,
                                             m.cg_height, 0.0 if m.traction_check == "paper"
                                             else rest)
    return (drive <= rest) | (grip <= rest), torque, drive, grip


def launch_verdict(model) -> str:
    """Why the parts' launch starts the car or not, in one line (one run)."""
    stuck, torque, drive, grip = (np.ravel(x)[0] for x in cannot_start(model))
    resist = float(pull_at(model, 0.0))
    head = (f"the clutch slips at {float(model.flare_speed):,.0f} rpm and passes "
            f"{torque:.3g} N m, {drive:.1f} N at the tyres")
    if not stuck:
        return (f"starts: {head} against {resist:.1f} N of rolling, grade and hitch "
                "resistance at rest")
    if drive <= resist:
        return (f"cannot start: {head}, not more than the {resist:.1f} N of rolling, grade "
                "and hitch resistance at rest")
    return (f"cannot start: {head}, but the tyres grip only {grip:.1f} N at rest against "
            f"{resist:.1f} N of rolling, grade and hitch resistance: they spin")


def launch_columns(model, series, times, states, modes, lock_time) -> None:
    """Set the time-series columns of the rows of ``series`` (a dict of
    :func:`cvtsim.model.phases.series_columns`) up to ``lock_time`` from the
    launch: its states ``states`` (``(n, STATE)``) and tyre ``modes`` at
    ``times`` (every such row among them), rather than the paper's
    clutching phase: the engine's speed, the clutch's drive at the low
    ratio, the acceleration, the tyres' force and the rear axle load."""
    m = model
    t = series["time"]
    rows = np.nonzero((t <= lock_time) & (series["phase"] == 0))[0]
    if rows.size == 0:
        return
    order = np.argsort(times, kind="stable")
    times, states, modes = times[order], states[order], modes[order]
    at = np.clip(np.searchsorted(times, t[rows]), 0, len(times) - 1)
    z, mode = states[at].T, modes[at]
    engaged = z[ENGINE] > constants(m).engagement_omega
    rates = launch_rates(m, mode, engaged, z)
    _, _, drive, _ = launch_forces(m, z, engaged)
    road = phases.road_state(m, z[SPEED])
    resist = road.drag_force + pull_at(m, z[DISTANCE])
    a = rates[SPEED]
    series["engine_speed"][rows] = z[ENGINE] * RPM_PER_RAD_S
    series["cvt_ratio"][rows] = m.cvt_low_ratio
    series["overall_ratio"][rows] = m.low_ratio
    series["tractive_force"][rows] = drive
    series["acceleration"][rows] = a
    series["phase"][rows] = 0
    series["tyre_force"][rows] = np.where(mode == SLIDE, road.sliding_friction_force,
                                          np.where(mode == REST, np.minimum(drive, resist),
                                                   m.mass * a + resist))
    series["rear_axle_load"][rows] = traction.rear_axle_load_at(road.moment, m.mass, a,
                                                                m.cg_height, m.wheelbase)
