"""The launch from parts at its events (clutch_model = "parts"): the car
starting on a grade steep enough that the start's located root lies a
rounding below zero, where the launch once found the start again and again
without end (the hill of the built-in car with belt_friction = 0.8, pulled at
24.727 deg), and its neighbours either side."""

import numpy as np
import pytest

from cvtsim.io.vehiclefile import load_vehicle
from cvtsim.model import launch
from cvtsim.model.accuracy import DEFAULT_ACCURACY
from cvtsim.model.model import Model
from cvtsim.solvers.exact.launch import launch_batch

CAR = load_vehicle("baja2025").vehicle.replace(clutch_model="parts", belt_friction=0.8)
#: The grade that hung [deg], and the neighbours the hill's search tried about it.
GRADES = (24.717, 24.727, 24.736)


def _record(samples):
    """A recorded launch's samples joined: times, states ``(n, STATE)``, modes."""
    return (np.concatenate([t for t, _, _ in samples]),
            np.concatenate([z for _, z, _ in samples]),
            np.concatenate([m for _, _, m in samples]))


def test_the_car_starts_on_the_grade_that_hung_and_its_neighbours_alike():
    model = Model.of(CAR, designs={"grade": np.radians(GRADES)})
    run = launch_batch(model, 45.72, 600.0, DEFAULT_ACCURACY, record=True)
    assert run.locked.all() and not run.stalled.any() and not run.cannot_start.any()
    starts = []
    for i, samples in enumerate(run.samples):
        times, states, modes = _record(samples)
        # Each starts gripping, slips, and the clutch locks while the tyres
        # slide: each mode once, in that order (the start not found again).
        at = np.nonzero(np.diff(modes))[0]
        assert [(modes[j], modes[j + 1]) for j in at] == [(launch.REST, launch.GRIP),
                                                         (launch.GRIP, launch.SLIDE)]
        assert run.sliding[i]
        # (a step's last sample is at its end: the event that ended it)
        starts.append(times[at[0]])
        # The start is where the clutch's drive meets the resistances at rest
        # (eq K5 against rolling and grade, some 1226 N): to 1e-9 of them, at
        # the drive's rate there (about 1e4 N/s) about 1e-7 s, far within a
        # step (the located root comes to a rounding, about 1e-16 of them).
        one = model.take([i])
        drive = launch.launch_forces(one, states[at[0]][:, None], np.array([True]))[2]
        assert np.ravel(drive)[0] == pytest.approx(np.ravel(launch.pull_at(one, 0.0))[0],
                                                   rel=1e-9)
    # The engine's run-up does not depend on the car (eq K4), and the drive
    # grows with it: a steeper grade starts the car later.
    assert starts[0] < starts[1] < starts[2]
