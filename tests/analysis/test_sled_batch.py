"""The vectorised sled pull (sled_batch.sled_pull_batch) against the
reference pull of tests/sled_reference.py, which integrates the same model one
design at a time with scipy's solve_ivp; and the one-design sled_pull, the
batch pull of one design."""

import json

import numpy as np
import pytest

from cvtsim.analysis.events import sled, sled_batch
from cvtsim.errors import ParameterError
from cvtsim.params.vehicle import RunSettings
from cvtsim.simulate import simulate
from tests.support import sled_reference


#: Random designs: any input may vary per row, as in simulate_batch.
def random_designs(rng, n):
    return {
        "gearbox_ratio": rng.uniform(6.0, 14.0, n),
        "hitch_force_longitudinal": rng.uniform(0.0, 400.0, n),
        "hitch_force_growth": rng.uniform(5.0, 60.0, n),
        "mass": rng.uniform(200.0, 300.0, n),
        "static_friction": rng.uniform(0.7, 1.0, n),
        "kinetic_friction": rng.uniform(0.45, 0.7, n),
        "shift_speed": rng.uniform(3000.0, 3700.0, n),
        "hitch_height": rng.uniform(0.0, 0.4, n),
    }


@pytest.mark.slow
def test_the_batch_agrees_with_one_design_at_a_time(reference):
    # Both integrate the same rates with the same events; solve_ivp (RK45,
    # rtol 1e-8) and the batch's DOP853 (rtol 1e-9) differ by about 1e-8
    # relative on these designs; 1e-6 leaves room for the way each steps
    # through the phase kinks. A wrong pull (the hitch at the wrong distance,
    # a missed event) moves the distance by far more.
    car = reference.replace(traction_check="force")
    rng = np.random.default_rng(3)
    designs = random_designs(rng, 8)
    batch = sled_batch.sled_pull_batch(car, designs)
    assert len(batch) == 8
    for i in range(8):
        row = {k: float(v[i]) for k, v in designs.items() if k != "gearbox_ratio"}
        one = sled_reference.sled_pull(car.replace(**row), float(designs["gearbox_ratio"][i]))
        assert batch.stalled[i] == one.stalled and batch.wheel_slip[i] == one.wheel_slip, i
        assert batch.distance_pulled[i] == pytest.approx(one.distance_pulled, rel=1e-6), i
        assert batch.time[i] == pytest.approx(one.time, rel=1e-6), i
        assert batch.top_speed[i] == pytest.approx(one.top_speed, rel=1e-6), i
        assert batch.final_hitch_force[i] == pytest.approx(one.final_hitch_force, rel=1e-6)
    assert batch.stalled.all()
    assert batch.inputs["mass"] is not None and np.array_equal(batch.gearbox_ratio,
                                                               designs["gearbox_ratio"])


@pytest.mark.slow
def test_the_papers_traction_check_too(reference):
    # The reference file's "paper" check (eq 28) behind a growing sled: one
    # ratio grips throughout, the other slides (tolerance as above).
    car = reference.replace(hitch_force_longitudinal=300.0, hitch_force_growth=40.0)
    batch = sled_batch.sled_pull_batch(car, [7.0, 10.0])
    for i, ratio in enumerate((7.0, 10.0)):
        one = sled_reference.sled_pull(car, ratio)
        assert batch.wheel_slip[i] == one.wheel_slip == (ratio == 10.0)
        assert batch.distance_pulled[i] == pytest.approx(one.distance_pulled, rel=1e-6)
        assert batch.time[i] == pytest.approx(one.time, rel=1e-6)


@pytest.mark.slow
def test_a_speed_held_on_a_phase_boundary(reference):
    # Gripping, the car falls back through the end of shifting, where eq 15
    # of the shifting phase is positive and overdrive's negative: the speed
    # stays on the boundary (the reference's step control chatters across it in
    # thousands of steps), then the growing pull brings it down.
    car = reference.replace(traction_check="force", hitch_force_longitudinal=42.47,
                            hitch_force_growth=13.16)
    one = sled_reference.sled_pull(car, 12.15)
    batch = sled_batch.sled_pull_batch(car, [12.15])
    assert batch.stalled[0] and one.stalled
    assert batch.distance_pulled[0] == pytest.approx(one.distance_pulled, rel=1e-6)
    assert batch.time[0] == pytest.approx(one.time, rel=1e-6)


def test_a_pull_the_car_cannot_start_against(reference):
    car = reference.replace(traction_check="force")
    batch = sled_batch.sled_pull_batch(car, {"gearbox_ratio": [8.0, 8.0],
                                         "hitch_force_longitudinal": [1500.0, 100.0],
                                         "hitch_force_growth": [20.0, 20.0]})
    assert batch.cannot_start.tolist() == [True, False]
    assert batch.distance_pulled[0] == 0.0 and batch.time[0] == 0.0
    assert batch.stalled.tolist() == [True, True] and batch.distance_pulled[1] > 0
    one = sled_reference.sled_pull(car.replace(hitch_force_longitudinal=1500.0), 8.0)
    assert "cannot start" in one.message


def test_max_time_ends_a_pull_that_has_not_stalled(reference):
    car = reference.replace(hitch_force_longitudinal=22.0)  # (a pull with something to pull)
    batch = sled_batch.sled_pull_batch(car, [8.0, 9.0], RunSettings(max_time=2.0))
    assert not batch.stalled.any() and np.all(batch.time == 2.0)
    one = sled_reference.sled_pull(car, 9.0, RunSettings(max_time=2.0))
    assert batch.distance_pulled[1] == pytest.approx(one.distance_pulled, rel=1e-6)


@pytest.mark.slow
def test_exports(reference, tmp_path):
    batch = sled_batch.sled_pull_batch(reference.replace(hitch_force_growth=30.0),
                                   {"gearbox_ratio": [7.0, 9.0], "shift_speed": [3400, 3600]})
    text = batch.to_csv()
    head, first, second = text.splitlines()
    assert head.startswith("gearbox_ratio [-],shift_speed [rpm],distance_pulled [m]")
    assert first.split(",")[:2] == ["7", "3400"]
    data = json.loads(batch.to_json())
    assert [p["shift_speed_rpm"] for p in data["pulls"]] == [3400, 3600]
    assert data["pulls"][1]["distance_pulled"] == pytest.approx(batch.distance_pulled[1])
    path = tmp_path / "pulls.csv"
    batch.to_csv(path)
    with pytest.raises(FileExistsError):
        batch.to_csv(path)
    assert path.read_text() == text


def test_bad_designs_are_refused(reference):
    with pytest.raises(ParameterError, match="hitch_force_growth"):
        sled_batch.sled_pull_batch(reference, {"gearbox_ratio": [8.0], "hitch_force_growth": [-1.0]})
    with pytest.raises(ParameterError, match="not_an_input"):
        sled_batch.sled_pull_batch(reference, {"not_an_input": [1.0]})


def test_the_one_design_pull_is_the_batch_of_one(reference):
    car = reference.replace(traction_check="force", hitch_force_longitudinal=300.0,
                            hitch_force_growth=40.0)
    one = sled.sled_pull(car, 8.03)
    batch = sled_batch.sled_pull_batch(car, [8.03])
    assert (one.distance_pulled, one.time, one.top_speed, one.stalled, one.wheel_slip,
            one.final_hitch_force) == (batch.distance_pulled[0], batch.time[0],
                                       batch.top_speed[0], batch.stalled[0],
                                       batch.wheel_slip[0], batch.final_hitch_force[0])
    series = one.series
    assert series["time"][-1] == one.time and series["distance"][-1] == one.distance_pulled
    assert np.all(np.diff(series["time"]) >= 0.0) and series["wheel_slip"].any()
    assert series["speed"].max() <= one.top_speed


def test_gripping_tyres_held_by_the_governor_do_not_slip(reference):
    # Issue 18, item 1: a pull that reached the governor was reported with
    # wheel slip (the governor's hold on gripping tyres counted as a slide),
    # with either traction check and against a light hitch; the run and the
    # recorded series said no.
    for check in ("paper", "force"):
        car = reference.replace(traction_check=check, hitch_force_longitudinal=22.0)
        settings = RunSettings(max_time=60.0)
        batch = sled_batch.sled_pull_batch(car, [7.0, 6.5], settings)
        run = simulate(car, 7.0)
        assert run.top_speed_limit == "governor" and not run.wheel_slip
        assert batch.top_speed[0] == pytest.approx(run.top_speed, rel=1e-6)
        assert batch.wheel_slip.tolist() == [False, False]
        one = sled.sled_pull(car, 7.0, settings)
        assert not one.wheel_slip and not one.series["wheel_slip"].any()


def test_a_pull_with_nothing_to_pull_is_refused_at_once(reference):
    # Issue 18, item 5: with no hitch force the pull ran to max_time (9.6 km,
    # and past 120 s of computing at max_time = 1e5 s) as if it were a pull.
    with pytest.raises(ParameterError, match=r"^hitch_force_longitudinal = 0: nothing to pull: "):
        sled.sled_pull(reference, 8.0, RunSettings(max_time=1e5))
    with pytest.raises(ParameterError, match=r"nothing to pull \(design row 1\)"):
        sled_batch.sled_pull_batch(reference, {"gearbox_ratio": [8.0, 8.0],
                                               "hitch_force_longitudinal": [100.0, -5.0]})
    assert sled_batch.sled_pull_batch(reference.replace(hitch_force_growth=1.0), [8.0],
                                      RunSettings(max_time=1.0)).time[0] == 1.0
