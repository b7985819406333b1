import math
import random

import pytest

from cvtsim.solvers.brent import brentq

scipy_optimize = pytest.importorskip("scipy.optimize")

FUNCTIONS = [
    lambda x: x - 0.3,
    lambda x: (x - 1.7) ** 3,
    lambda x: math.cos(x) - x,
    lambda x: math.exp(x) - 3.0,
    lambda x: x ** 3 - 2.0 * x - 5.0,
    lambda x: math.tanh(50.0 * (x - 0.77)),
    lambda x: math.atan(x - 0.5) + 1e-3 * math.sin(40.0 * x),
]


def _outcome(solver, f, a, b, xtol, rtol):
    try:
        return solver(f, a, b, xtol=xtol, rtol=rtol)
    except RuntimeError:
        return "no convergence"


@pytest.mark.parametrize("k", range(len(FUNCTIONS)))
def test_same_root_as_scipy_to_the_last_bit(k):
    # the solvers polish every root with it; scipy.optimize.brentq was used
    # before, and every figure must stay the same, so the two must agree exactly
    f = FUNCTIONS[k]
    rng = random.Random(k)
    checked = 0
    while checked < 100:
        a, b = rng.uniform(-5.0, 0.2), rng.uniform(0.8, 6.0)
        if f(a) * f(b) >= 0.0:
            continue
        for xtol, rtol in ((1e-13, 1e-15), (2e-12, 8.881784197001252e-16), (1e-6, 1e-10)):
            assert (_outcome(brentq, f, a, b, xtol, rtol)
                    == _outcome(scipy_optimize.brentq, f, a, b, xtol, rtol))
        checked += 1


def test_an_end_that_is_a_root_and_a_bracket_without_a_sign_change():
    assert brentq(lambda x: x - 1.0, 1.0, 2.0) == 1.0
    assert brentq(lambda x: x - 2.0, 1.0, 2.0) == 2.0
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
