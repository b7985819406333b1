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


@pytest.mark.slow  # a fit: seconds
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


@pytest.mark.slow  # a fit: seconds
def test_a_parts_bound_is_cut_to_a_valid_vehicle():
    # baja2025's GX9 with a 28 deg helix: 0.8 times it (22.4 deg) ends the
    # shift curve above the governed speed, so the fit's default lower bound
    # is the shallowest helix that stays below it (found to 2^-12 of the
    # 5.6 deg half-range), and every trial vehicle within is valid
    from cvtsim.errors import ParameterError  # noqa: PLC0415

    car = CAR.replace(gearbox_ratio=8.32, helix_angle=math.radians(28.0))
    lo, hi = default_bounds(car, "helix_angle")
    assert hi == pytest.approx(math.radians(28.0) * 1.25, rel=1e-12)
    assert math.radians(22.4) < lo < math.radians(28.0)
    Model.of(car.replace(helix_angle=lo))
    with pytest.raises(ParameterError, match="governed_speed"):
        Model.of(car.replace(helix_angle=lo - 2 * math.radians(5.6) / 2 ** 12))
    # a car whose bounds are all valid keeps them as they were
    assert default_bounds(CAR, "helix_angle") == pytest.approx(
        (CAR.input_value("helix_angle") * 0.8, CAR.input_value("helix_angle") * 1.25), rel=1e-12)


def test_a_fit_on_its_bound_says_how_to_widen_it():
    # a real 28 deg helix fits a log as about 43 deg (the model moves the
    # shift speed with the helix too far): from 28 deg the fit ends on its
    # upper bound, and the one line says how to let it go further
    from types import SimpleNamespace  # noqa: PLC0415

    from cvtsim.analysis.calibration.fitting import FitResult  # noqa: PLC0415

    on_bound = SimpleNamespace(reduced_chi_square=5.8, free=("helix_angle",), values=(0.6109,),
                               bounds=((0.4469, 0.6109),))
    lost = FitResult.lost.fget(on_bound)
    assert lost.startswith("the fit is lost: helix_angle ended on its bound; likely a wrong run")
    assert lost.endswith(", or it lies beyond its default bounds (--bound "
                         "helix_angle=LOWER:UPPER)")
    inside = SimpleNamespace(reduced_chi_square=5.8, free=("helix_angle",), values=(0.55,),
                             bounds=((0.4469, 0.6109),))
    assert FitResult.lost.fget(inside) is None
