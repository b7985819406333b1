"""cvtsim fit with the CVT's parts free: a numeric part input may be
fitted (its default bounds keep every trial vehicle valid), a synthetic log
of the parts car gives back its helix angle, and the calibrated vehicle file
writes the fitted part out of its catalogue entry and reads back to it."""

import dataclasses
import io
import math
import tomllib
from importlib import resources

import pytest

from cvtsim.analysis.calibration.bounds import check_free, default_bounds
from cvtsim.analysis.calibration.calibrated import calibrated_vehicle_text
from cvtsim.analysis.calibration.fitting import fit
from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.errors import FitError
from cvtsim.io.logs import read_log
from cvtsim.io.vehiclefile import load_vehicle, parse_vehicle
from cvtsim.model.model import Model
from cvtsim.physics.cvt import PHASES, SHIFTING

CAR = load_vehicle("baja2025").vehicle.replace(cvt_model="parts", gearbox_ratio=6.0)
TRUE_HELIX = math.radians(36.0)


def test_numeric_part_inputs_may_be_free_with_valid_bounds():
    assert check_free(["helix_angle", "belt_friction"]) == ("helix_angle", "belt_friction")
    for name in ("flyweight_count", "ramp_angle"):
        with pytest.raises(FitError, match="unknown vehicle input"):
            check_free([name])
    for name in ("helix_angle", "flyweight_mass", "secondary_pretension", "belt_friction",
                 "sheave_half_angle"):
        lo, hi = default_bounds(CAR, name)
        assert lo < CAR.input_value(name) < hi
        for end in (lo, hi):
            Model.of(CAR.replace(**{name: end}))  # a valid vehicle and shift at both ends


@pytest.fixture(scope="module")
def fitted():
    true = CAR.replace(helix_angle=TRUE_HELIX)
    log = read_log(io.StringIO(format_log(synthetic_samples(true, duration=6.0, seed=2))),
                   source="run.csv")
    return fit(CAR, [log], ("helix_angle",), bounds={"helix_angle": (0.55, 0.72)},
               multistart=False)


@pytest.mark.slow
def test_a_log_of_the_parts_car_gives_back_its_helix_angle(fitted):
    assert fitted.success
    (value,), (se,) = fitted.values, fitted.standard_errors
    assert abs(value - TRUE_HELIX) <= max(2 * se, 1e-4), (value, se)


def test_the_calibrated_file_writes_a_part_out_of_its_catalogue_entry():
    text = resources.files("cvtsim").joinpath("data", "baja2025.toml").read_text("utf-8")
    fake = dataclasses.make_dataclass("Fit", ["free", "values", "standard_errors", "sources",
                                              "rms_speed_error", "samples"])
    result = fake(("helix_angle",), (0.6,), (0.01,), ("run.csv",), 0.1, 100)
    out = calibrated_vehicle_text(result, text, "baja2025")
    assert '\nhelix = "gx9-38"' not in out
    assert 'helix_radius = "46.0375 mm"  # helix = "gx9-38"' in out
    assert 'helix_angle = 0.6  # fitted, standard error 0.01 rad (was "38 deg")' in out
    car = parse_vehicle(tomllib.loads(out), source="out").vehicle
    assert car.cvt_parts.secondary.helix_angle == 0.6
    assert car.cvt_parts.secondary.helix_radius == CAR.cvt_parts.secondary.helix_radius


@pytest.mark.slow  # about 2 s: a run from parts and the overlay's start fit
def test_the_overlay_of_a_parts_car_gives_its_shift_curve_not_its_shift_speed():
    # The parts' shift curve is no single speed (baja2025 at 6.0: it dips
    # and rises over the shift): the model's figure is its mean at the
    # log's samples in the shifting phase, beside the log's own mean there.
    from cvtsim.analysis.calibration.overlay import compare_log  # noqa: PLC0415

    samples = synthetic_samples(CAR, duration=3.0, seed=3)
    log = read_log(io.StringIO(format_log(samples)), source="run.csv")
    o = compare_log(CAR, [log]).overlays[0]
    t, _ = o.measured["engine_speed_rpm"]
    span = next(p for p in o.phases if p.name == PHASES[SHIFTING])
    shifting = (t >= span.start_time) & (t <= span.end_time)
    assert shifting.sum() > 50
    model = o.at_samples["engine_speed_rpm"][shifting]
    assert o.simulated_shifting_engine_speed == pytest.approx(float(model.mean()), rel=1e-12)
    # the curve's mean is not the paper's constant (3400 rpm), and the log of
    # the same car agrees with it to its noise (40 rpm scatter, 60 rpm steps)
    assert abs(o.simulated_shifting_engine_speed - CAR.shift_speed) > 50
    assert abs(o.measured_shifting_engine_speed - o.simulated_shifting_engine_speed) <= 15
