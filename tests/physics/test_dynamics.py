"""Eqs 6, 13-15 and 29."""

import pytest

from cvtsim.physics.dynamics import (
    acceleration,
    effective_mass,
    equivalent_inertia,
    tractive_force,
    wheel_angular_acceleration,
)


def test_eq6_and_eq15_by_hand():
    T, N, eta, r = 18.147, 3.9 * 8.03, 0.9506, 0.2921
    f = tractive_force(T, N, eta, r)
    assert f == pytest.approx(T * N * eta / r, rel=1e-15)
    j = equivalent_inertia(N, 1e-4, 1e-5, 0.985)
    assert j == pytest.approx(1.1e-4 * N**2 + 0.985, rel=1e-14)
    m = effective_mass(226.8, j, r)
    # eq 15 as corrected in model-notes: M + [(I_e + I_t) N_tf^2 + I_w] / r^2
    assert m == pytest.approx(226.8 + (1.1e-4 * N**2 + 0.985) / r**2, rel=1e-14)
    a = acceleration(f, 1.0, 89.0, m)
    assert a == pytest.approx((f - 90.0) / m, rel=1e-14)


def test_eq13_force_equals_mass_times_acceleration():
    # eq 13: F_x = F_6 - J a / r^2; eq 14: M a = F_x - D - R. Eq 15's a satisfies both.
    f, drag, rolling, j, r, mass = 1500.0, 20.0, 90.0, 2.0, 0.3, 230.0
    a = acceleration(f, drag, rolling, effective_mass(mass, j, r))
    fx = f - j * a / r**2
    assert mass * a == pytest.approx(fx - drag - rolling, rel=1e-13)


def test_driveshaft_term_of_eq13():
    assert equivalent_inertia(10.0, 0.0, 0.0, 0.0, driveshaft_inertia=0.5,
                              final_drive_ratio=3.0) == pytest.approx(4.5)


def test_eq29_by_hand():
    # (T N eta - F_k r) / J
    alpha = wheel_angular_acceleration(18.0, 31.3, 0.83, 1600.0, 0.2921, 1.1)
    assert alpha == pytest.approx((18.0 * 31.3 * 0.83 - 1600.0 * 0.2921) / 1.1, rel=1e-14)


def test_the_readmes_figures_for_measured_baja_inertias():
    """README: with primary 0.0116 and secondary 0.00485 kg m^2 on the
    reference car at 8.03, eq 13 adds 189 kg; per shaft 137 kg in the low
    phase and 3.7 kg while clutching or shifting (rounded as printed)."""
    from cvtsim.physics.dynamics import effective_mass, equivalent_inertia, shaft_inertia

    r, low = 0.2921, 3.9 * 8.03
    added = [effective_mass(0.0, j, r) for j in (
        equivalent_inertia(low, 0.0116, 0.00485, 0.0),
        shaft_inertia(8.03, 0.00485, 0.0, overall_ratio=low, primary_inertia=0.0116),
        shaft_inertia(8.03, 0.00485, 0.0))]
    assert [round(x) for x in added[:2]] == [189, 137]
    assert round(added[2], 1) == 3.7
