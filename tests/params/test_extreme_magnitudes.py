"""Issue 18, item 19: a vehicle of extreme but valid magnitudes finishes its
run in bounded time, or is refused in one line naming the field, its value
and what is allowed. A mass of 1e-40 kg (or 1e-50, 1e-31) in the reference car
passed every range check and hung the exact solver: drag's moment outweighed
the weight's in eq 1 at speeds of 1e-15 m/s, far below what the solvers
resolve, and its slides of 1e-25 s never ended."""

import signal
import warnings

import pytest
from hypothesis import HealthCheck, given, settings

from cvtsim.errors import ParameterError
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.params.magnitudes import MIN_DRAG_SPEED
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate
from tests.support.alarm import with_guard
from tests.support.cli import user_error
from tests.support.strategies import extreme_changes

#: As the fuzz tests': max_time bounds the longest legitimate run.
RUN = RunSettings(time_step=2e-3, max_time=60.0)
HANG_GUARD = 10  # [s]


@pytest.mark.parametrize("mass", [1e-50, 1e-40, 1e-31, 1e-20, 1e-8])
def test_a_car_too_light_for_its_drag_is_refused_in_one_line(reference, mass):
    with pytest.raises(ParameterError) as caught:
        reference.replace(mass=mass)
    error = caught.value
    assert error.field == "mass" and error.value == mass
    assert "\n" not in str(error)
    # The least allowed: the weight equal to the drag at 1 mm/s.
    least = 0.5 * reference.air_density * reference.drag_coefficient * reference.frontal_area \
        * MIN_DRAG_SPEED ** 2 / 9.81
    assert f"must be at least {least:.3g} kg for this drag" in str(error)
    assert reference.replace(mass=1.01 * least).mass == 1.01 * least


def test_drag_inputs_that_dwarf_the_weight_are_blamed(reference):
    with pytest.raises(ParameterError, match=r"^frontal_area = 1e\+40: makes drag \(eq 11\) "
                       r"equal the weight at 7\.27e-19 m/s, .* must be at most .* m\^2"):
        reference.replace(frontal_area=1e40)
    # No drag at all: nothing to weigh the car against.
    assert reference.replace(mass=1e-40, drag_coefficient=0.0).mass == 1e-40


def test_the_command_line_refuses_a_tiny_mass_in_one_line(capsys):
    assert user_error(capsys, "run", "--set", "mass=1e-50 kg").startswith(
        "cvtsim: error: mass = 1e-50: makes drag (eq 11) equal the weight at ")


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="needs SIGALRM")
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(extreme_changes(reference_vehicle()))
def test_extreme_magnitudes_finish_or_are_refused_in_one_line(changes):
    reference = reference_vehicle()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (implausible values are warned, not refused)
        try:
            vehicle = with_guard(lambda: reference.replace(**changes), HANG_GUARD)
        except ParameterError as error:
            message = str(error)
            assert "\n" not in message and message.startswith(f"{error.field} = ")
            return
        for solver in ("exact", "stepping"):
            run = with_guard(lambda: simulate(vehicle, None, RUN, solver), HANG_GUARD)
            assert float(run.series["time"][-1]) <= RUN.max_time + RUN.time_step
