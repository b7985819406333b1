"""The figures of the uncertain inputs: what each draws (found by gid), and
the robust study's text, JSON and figures."""

from __future__ import annotations

import json

import pytest

from cvtsim.analysis.tuning.tune import tune
from cvtsim.analysis.uncertainty.risk import risk
from cvtsim.cli.tune import format_tune
from cvtsim.io.vehiclefile import reference_vehicle
from tests.support.uncertain import robust_study, uncertainty


def gids(fig) -> set:
    return {a.get_gid() for ax in fig.axes for a in ax.get_children() if a.get_gid()}


def test_one_designs_figures():
    u = uncertainty({"samples": 64, "sensitivity": 16,
                     "static_friction": {"normal": [0.9, 0.05]},
                     "mass": {"normal": [226.8, 5.0]}})
    result = risk(reference_vehicle(), u, 7.8)
    assert {"histogram", "quantile"} <= gids(result.plot())
    assert {"total", "first_order"} <= gids(result.plot("sensitivity"))


@pytest.mark.slow
def test_the_robust_studys_text_json_and_figures():
    result = tune(robust_study(0.03, sensitivity=16))
    text = format_tune(result)
    assert "nominal best" in text and "robust best" in text
    assert "slips on" in text and "measure first: static_friction" in text
    robust = json.loads(result.to_json())["robust"]
    assert robust["robust_best"]["acceleration_slip_probability"] <= 0.05
    assert robust["nominal_best"]["inputs"]["gearbox_ratio"] == pytest.approx(8.03)
    assert robust["measure_first"] == ["static_friction"]
    assert {"slip_probability", "limit", "nominal", "robust"} <= gids(result.plot("slip_map"))
    assert "histogram" in gids(result.plot("robust_times"))
    assert "total" in gids(result.plot("sensitivity"))
