import numpy as np
import pytest

from cvtsim.solvers import dop853 as tableau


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


def test_the_continuous_extension_is_of_seventh_order():
    """One step of h of y' = -y + sin(t) (two copies, rows with h = 0.2 and
    0.1), its extension at interior points against the exact solution. The
    extension's error is O(h^8): halving h shrinks it about 256-fold, and at
    h = 0.2 it is below 1e-10; a wrong coefficient in extra_stages or
    extension leaves an O(h) error (above 1e-4 here)."""
    n, n_all = tableau.N_STAGES, tableau.N_STAGES_EXTENDED
    h = np.array([0.2, 0.1])
    t0 = 0.3
    y0 = np.array([[1.0, 1.0]])  # (components, rows)

    def exact(t):  # y(t0) = 1
        c = 1.0 - 0.5 * (np.sin(t0) - np.cos(t0))
        return c * np.exp(-(t - t0)) + 0.5 * (np.sin(t) - np.cos(t))

    def rates(z, out, stage):
        out[...] = -z + np.sin(t0 + tableau.C[stage] * h)

    K = np.empty((n_all, 1, 2))
    rates(y0, K[0], 0)
    for s in range(1, n):
        rates(y0 + (tableau.A[s, :s] @ K[:s].reshape(s, -1)).reshape(1, 2) * h, K[s], s)
    y1 = y0 + (tableau.B @ K[:n].reshape(n, -1)).reshape(1, 2) * h
    K[n] = -y1 + np.sin(t0 + h)
    stage = iter(range(n + 1, n_all))
    tableau.extra_stages(K, y0, h, lambda z, out: rates(z, out, next(stage)))
    F = tableau.extension(K, y0.T, y1.T, h)
    x = np.array([0.25, 0.5, 0.8])
    errors = np.array([[abs(tableau.dense(y0.T[j:j + 1], F[:, j:j + 1], np.array([xi]))[0, 0]
                            - exact(t0 + xi * h[j])) for xi in x] for j in range(2)])
    assert errors[0].max() < 1e-10
    assert 100.0 < errors[0].max() / errors[1].max() < 600.0
