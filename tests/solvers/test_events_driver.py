"""The vectorised DOP853 event driver (cvtsim.solvers.events_driver): a row
that makes no progress at its events ends in one error naming the row and
the event, never a loop; a row whose event changes its mode goes on."""

import numpy as np
import pytest

from cvtsim.errors import NoProgressError, ParameterError
from cvtsim.solvers import events_driver
from cvtsim.solvers.events_driver import Event, integrate

#: The toy problem's event: x reaching this value [-].
LEVEL = 0.5


class _Rising:
    """Rows with x' = 1 from x = 0 to t = 1, whose event is x rising through
    LEVEL. A ``sticky`` row never takes the event's mode (as the launch's
    car starting did): its state is set a rounding below the root, so the
    event is found again at once, step after step; the others stop watching
    for it once it came."""

    event_names = ("x reaching the level",)

    def __init__(self, sticky):
        self.sticky = np.array(sticky)
        self.watching = np.ones(self.sticky.size, dtype=bool)
        self.found = np.zeros(self.sticky.size, dtype=int)
        self.t_out = np.full(self.sticky.size, np.nan)
        self.x_out = np.full(self.sticky.size, np.nan)
        self.rows_now = np.arange(self.sticky.size)

    def step_cap(self, t, y, f):
        return 0.1

    def stage_rates(self):
        def rates(z, out):
            out[:] = 1.0
        return rates

    def extension_rates(self, rows):
        return self.stage_rates()

    def events(self, step):
        g0, g1 = step.ya[:, 0] - LEVEL, step.y1a[:, 0] - LEVEL
        crossed = self.watching[step.a] & (g0 < 0.0) & (g1 >= 0.0)
        return [Event(crossed, g0, g1, linear=(0, None))], None

    def located(self, step, x_end):
        pass

    def advance(self, step, x_end, which, y_next):
        if which is not None:
            r = np.nonzero(which == 0)[0]
            self.found[self.rows_now[step.a[r]]] += 1
            stuck = self.sticky[step.a[r]]
            y_next[r[stuck], 0] = np.nextafter(LEVEL, 0.0)
            self.watching[step.a[r[~stuck]]] = False
        return np.ones_like(y_next)

    def done(self, step, which):
        return step.t >= 1.0

    def finish(self, positions, rows, t, y):
        self.t_out[rows], self.x_out[rows] = t, y[:, 0]

    def keep(self, keep):
        self.sticky, self.watching = self.sticky[keep], self.watching[keep]
        self.rows_now = self.rows_now[keep]


def _run(problem):
    n = problem.sticky.size
    integrate(problem, np.zeros(n), np.zeros((n, 1)), np.ones((n, 1)), 1.0, 1e-3, 1e-9, 1e-12)


def test_a_row_whose_event_comes_again_at_once_ends_in_one_error_naming_it():
    problem = _Rising([False, True])
    with pytest.raises(NoProgressError) as caught:
        _run(problem)
    text = str(caught.value)
    assert isinstance(caught.value, ParameterError)  # (the CLI's one line, status 2)
    assert text.startswith("event = x reaching the level: ")
    assert "design row 1" in text and "t = 0.5 s" in text
    assert "\n" not in text
    # It gave up after STILL_EVENTS + 1 events without progress (the first,
    # found at the end of a step of progress, does not count), not before.
    assert problem.found[1] == events_driver.STILL_EVENTS + 2


def test_a_row_that_takes_its_event_goes_on_to_the_end():
    problem = _Rising([False, False])
    _run(problem)
    assert problem.found.tolist() == [1, 1]
    # x' = 1 from x = 0: x = t, exactly but for the steps' rounding.
    np.testing.assert_allclose(problem.t_out, 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(problem.x_out, 1.0, rtol=0, atol=1e-12)
