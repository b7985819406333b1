"""A grid of designs: its order, its checks (once a combination, the design's
row named), its limit, its chunks and the tally of a streamed sweep."""

import numpy as np
import pytest

from cvtsim.analysis import grid as grid_module
from cvtsim.analysis.grid import MAX_DESIGNS, DesignGrid, SweepTally, collect, sweep_grid
from cvtsim.analysis.sweep import sweep
from cvtsim.errors import ParameterError
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.solvers.executor import SerialExecutor


def test_designs_are_numbered_as_a_meshgrid_with_the_first_axis_slowest():
    axes = {"gearbox_ratio": [7.0, 8.0, 9.0], "mass": [220.0, 250.0], "shift_speed": [3400.0,
                                                                                        3600.0]}
    grid = DesignGrid(axes)
    mesh = np.meshgrid(*axes.values(), indexing="ij")
    whole = grid.designs()
    assert len(grid) == 12
    for name, a in zip(axes, mesh):
        np.testing.assert_array_equal(whole[name], a.ravel())
        np.testing.assert_array_equal(grid.designs(slice(5, 9))[name], a.ravel()[5:9])


def test_a_grid_past_the_limit_is_refused_without_building_it():
    axes = {"gearbox_ratio": np.ones(4001), "shift_speed": np.ones(801), "mass": np.ones(101)}
    with pytest.raises(ParameterError) as error:
        DesignGrid(axes)
    assert f"at most {MAX_DESIGNS:,} designs" in str(error.value)
    with pytest.raises(ParameterError):
        DesignGrid({"mass": []})


def test_check_names_the_first_bad_design_by_its_row():
    grid = DesignGrid({"gearbox_ratio": [7.0, 8.0], "shift_speed": [3400.0, 3900.0]})
    with pytest.raises(ParameterError) as error:
        grid.check(reference_vehicle())
    assert "(design row 1)" in str(error.value)
    assert grid.designs(slice(1, 2))["shift_speed"].tolist() == [3900.0]
    with pytest.raises(ParameterError, match=r"design row 2\)"):
        DesignGrid({"gearbox_ratio": [7.0, -1.0], "mass": [220.0, 250.0]}).check(
            reference_vehicle())


def test_the_chunks_are_the_whole_sweep(monkeypatch):
    monkeypatch.setattr(grid_module, "SHARE", 3)
    car = reference_vehicle()
    grid = DesignGrid({"gearbox_ratio": [7.0, 7.5, 8.0, 8.5], "mass": [220.0, 250.0]})
    seen = []
    parts = list(sweep_grid(car, grid, executor=SerialExecutor(), progress=seen.append))
    assert [len(p) for p in parts] == [3, 3, 2] and seen == [3, 6, 8]
    whole = sweep(car, designs=grid.designs())
    joined = collect(parts, car, whole.settings, whole.solver)
    np.testing.assert_allclose(joined.traversal_time, whole.traversal_time, rtol=0, atol=1e-12)
    assert joined.to_csv() == whole.to_csv()
    tally = SweepTally()
    for part in parts:
        tally.add(part)
    assert tally.count == 8 and tally.stuck == 0
    assert tally.best.gearbox_ratio.tolist() == [whole.gearbox_ratio[whole.best()]]


def test_the_tally_counts_where_the_car_cannot_start():
    car = reference_vehicle().replace(grade="35 deg")
    result = sweep(car, [3.0, 5.0, 30.0])
    tally = SweepTally.of(result)
    stuck = result.gearbox_ratio[result.status == "cannot_start"]
    assert tally.stuck == stuck.size > 0
    assert (tally.stuck_low, tally.stuck_high) == (stuck.min(), stuck.max())
