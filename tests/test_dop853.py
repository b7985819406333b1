import numpy as np
import pytest

from cvtsim.solvers.exact import dop853 as tableau


def test_the_tableau_is_scipys():
    scipy_table = pytest.importorskip("scipy.integrate._ivp.dop853_coefficients")
    for name in ("N_STAGES", "N_STAGES_EXTENDED", "INTERPOLATOR_POWER"):
        assert getattr(tableau, name) == getattr(scipy_table, name)
    for name in ("A", "B", "C", "E3", "E5", "D"):
        assert np.array_equal(getattr(tableau, name), getattr(scipy_table, name)), name


def test_the_tableau_is_consistent():
    # order conditions any Runge-Kutta tableau must meet (to rounding: the
    # coefficients are 16-17-digit decimals of rationals, 1e-14 is far above
    # their rounding and far below any misprint)
    n = tableau.N_STAGES
    a, b, c = tableau.A[:n, :n], tableau.B, tableau.C[:n]
    assert np.allclose(a.sum(axis=1), c, rtol=0, atol=1e-14)  # row sums are the nodes
    assert abs(b.sum() - 1.0) < 1e-14
    assert abs(b @ c - 0.5) < 1e-14
    assert abs(b @ c**7 - 1.0 / 8.0) < 1e-14  # 8th order: integrates t^7 exactly
