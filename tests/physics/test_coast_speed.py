"""The coast with the clutch out, ``dynamics.coast_speed``: its closed form
against a numeric integration of M_eff dv/dt = -(F_0 + c v^2), and its
energy balance (the kinetic energy lost is the road load's work)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from cvtsim.physics.dynamics import coast_speed

MASS = 238.0  # the reference car with its wheels' inertia [kg]

#: (F_0 [N], c [kg/m], v_0 [m/s]): the reference car's road load (89 N of
#: rolling resistance, c = 0.33 kg/m), with no drag, no rolling resistance,
#: and downhill (F_0 < 0) from below and above its terminal speed.
CASES = [(89.0, 0.33, 16.0), (89.0, 0.33, 4.0), (89.0, 0.0, 10.0), (0.0, 0.33, 12.0),
         (-60.0, 0.33, 5.0), (-60.0, 0.33, 25.0), (-60.0, 0.0, 3.0), (89.0, 0.33, 0.0)]


def _numeric(force, c, v0, t):
    """solve_ivp (rtol 1e-10) to rest or to t[-1]; the speeds at t before rest."""
    def rate(_, v):
        return [-(force + c * v[0] * v[0]) / MASS]

    def rest(_, v):
        return v[0]
    rest.terminal, rest.direction = True, -1
    sol = solve_ivp(rate, (0.0, t[-1]), [v0], method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True, events=rest if force > 0 else None)
    end = sol.t[-1]
    return sol.sol(t[t <= end])[0], end


@pytest.mark.parametrize("force, c, v0", CASES)
def test_the_closed_form_is_the_integrated_equation(force, c, v0):
    t = np.linspace(0.0, 60.0, 241)
    numeric, end = _numeric(force, c, v0, t)
    exact = coast_speed(t, v0, force, c, MASS)
    # DOP853's local error of 1e-10 grows over its steps: 1e-8 relative
    # (5e-9 m/s near rest) is far inside what a wrong branch or a sign would give
    np.testing.assert_allclose(exact[t <= end], numeric, rtol=1e-8, atol=5e-9)
    if force > 0:  # at rest once stopped: no backwards rolling on level ground
        assert np.all(exact[t > end + 1e-6] == 0.0)
        assert end < 60.0


@pytest.mark.parametrize("force, c, v0", CASES[:6])
def test_the_kinetic_energy_lost_is_the_road_loads_work(force, c, v0):
    for t_end in (3.0, 12.0):
        v_end = float(coast_speed(t_end, v0, force, c, MASS))
        work, _ = quad(lambda t: (force + c * coast_speed(t, v0, force, c, MASS) ** 2)
                       * coast_speed(t, v0, force, c, MASS), 0.0, t_end, epsabs=0.0,
                       epsrel=1e-13, limit=200)
        lost = 0.5 * MASS * (v0 * v0 - v_end * v_end)
        assert lost == pytest.approx(work, rel=1e-9)


def test_arrays_broadcast_as_scalars_do():
    t = np.array([0.0, 1.0, 5.0, 30.0])
    forces = np.array([[89.0], [0.0], [-60.0]])
    grid = coast_speed(t, 12.0, forces, 0.33, MASS)
    assert grid.shape == (3, 4)
    for i, f in enumerate(forces[:, 0]):
        assert list(grid[i]) == [float(coast_speed(x, 12.0, f, 0.33, MASS)) for x in t]
    assert list(grid[:, 0]) == [12.0, 12.0, 12.0]
