"""Designs x samples on a dask ``LocalCluster`` give the numbers of the
local run."""

from __future__ import annotations

import numpy as np
import pytest

from cvtsim.analysis.uncertainty.batch import EventCase, run_designs
from cvtsim.analysis.uncertainty.sampling import draw
from cvtsim.io.vehiclefile import reference_vehicle
from cvtsim.params.vehicle import RunSettings
from cvtsim.solvers.executor import get_executor
from tests.support.uncertain import uncertainty


@pytest.mark.slow
def test_a_small_study_on_a_local_cluster_gives_the_local_numbers():
    distributed = pytest.importorskip("distributed")
    u = uncertainty({"samples": 64, "seed": 2, "static_friction": {"normal": [0.9, 0.05]},
                     "mass": {"normal": [226.8, 5.0]}})
    samples = draw(u)
    case = EventCase("acceleration", reference_vehicle(), RunSettings())
    designs = {"gearbox_ratio": np.linspace(7.0, 8.5, 12)}
    local = run_designs((case,), designs, samples, workers=1)
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        with get_executor(scheduler=cluster.scheduler_address) as dask:
            remote = run_designs((case,), designs, samples, executor=dask, chunk_runs=128)
    assert local.columns.keys() == remote.columns.keys()
    for name, values in local.columns.items():  # (to the solvers' 1e-12 s: the chunks differ)
        np.testing.assert_allclose(values, remote.columns[name], rtol=0, atol=1e-12,
                                   err_msg=name)
    assert np.array_equal(local.columns["acceleration_slip_probability"],
                          remote.columns["acceleration_slip_probability"])
