"""A tuning study's figures (drawn by cvtsim.viz.plots from what cvtsim.analysis.tuning.tune
computes) and its section of the report (cvtsim report --study)."""

import numpy as np
import pytest

from cvtsim.analysis.tuning import tune
from cvtsim.cli.main import main
from cvtsim.errors import ParameterError
from cvtsim.io.studyfile import parse_study


@pytest.fixture(scope="module")
def result():
    return tune.tune(parse_study({
        "vehicle": "reference",
        "inputs": {"gearbox_ratio": {"start": 7.0, "stop": 10.0, "step": 0.5,
                                     "resolution": 0.05},
                   "engagement_speed": [1800.0, 2000.0, 2200.0]},
        "constraints": {"no_wheel_slip": ["acceleration"]},
        "events": {"acceleration": {"weight": 75},
                   "hill_climb": {"weight": 75, "grade": "12 deg", "distance": "30 m"}},
        "refine": {"cells": 1},
    }, "<test>"))


def gids(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def test_the_map_holds_each_events_grid_with_slip_and_the_optimum(result):
    data = result.map_data()
    assert data["x"].tolist() == [7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0]
    assert data["y"].tolist() == [1800.0, 2000.0, 2200.0]
    grid = result.origin == "grid"
    for e in result.study.events:
        m = data["metric"][e.kind]
        assert m.shape == (3, 7)
        # each cell is that grid design's metric
        for iy, y in enumerate(data["y"]):
            for ix, x in enumerate(data["x"]):
                row = np.nonzero(grid & (result.inputs["gearbox_ratio"] == x)
                                 & (result.inputs["engagement_speed"] == y))[0][0]
                np.testing.assert_equal(m[iy, ix], result.metrics[e.kind][row])
                assert data["slip"][e.kind][iy, ix] == result.wheel_slip[e.kind][row]
    assert data["slip"]["acceleration"].any() and not data["slip"]["acceleration"].all()
    fig = result.plot("map")
    ax = fig.axes[0]
    assert gids(ax, "best") and gids(ax, "current") and gids(ax, "metric")
    best = gids(ax, "best")[0].get_offsets()[0]
    assert tuple(best) == pytest.approx(data["best"])


def test_the_pareto_figure_and_the_runs_figure(result):
    ax = result.plot("pareto").axes[0]
    front = gids(ax, "front")[0]
    assert len(front.get_xdata()) == len(result.pareto)
    runs = result.event_runs()
    assert set(runs) == {"acceleration", "hill_climb"}
    best_run = dict(runs["acceleration"])["best"]
    assert best_run.traversal_time == pytest.approx(
        result.metrics["acceleration"][result.best], rel=1e-9)  # as test_tune's SAME_RUN
    fig = result.plot("runs")
    assert len(fig.axes) == 2
    assert gids(fig.axes[0], "run_best") and gids(fig.axes[0], "run_current")
    with pytest.raises(ParameterError, match="kind"):
        result.plot("histogram")


def test_a_study_of_one_input_has_no_map():
    one = tune.tune(parse_study({
        "vehicle": "reference", "inputs": {"gearbox_ratio": [7.0, 8.0]},
        "events": {"acceleration": {"weight": 1}, "top_speed": {"weight": 1}},
        "refine": {"cells": 0}}, "<test>"))
    with pytest.raises(ParameterError, match="two different design inputs"):
        one.map_data()


STUDY = """\
vehicle = "reference"
[inputs]
gearbox_ratio = {start = 7.0, stop = 9.0, step = 0.5, resolution = 0.01}
engagement_speed = [1800, 2000]
[constraints]
no_wheel_slip = ["acceleration"]
[events.acceleration]
weight = 75
[events.top_speed]
weight = 25
[refine]
cells = 1
"""


@pytest.mark.slow
def test_report_with_a_study_adds_its_figures_and_section(tmp_path, capsys):
    out = tmp_path / "review"
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    code = main(["report", "--study", str(study), "--out", str(out)])
    text, err = capsys.readouterr()
    assert code == 0, err
    for name in ("tune.csv", "tune.json", "tune_map.png", "tune_pareto.svg", "tune_runs.png",
                 "fig6_acceleration.png", "report.html"):
        assert (out / name).exists(), name
    page = (out / "report.html").read_text()
    assert "Tuning study" in page and page.index("Tuning study") < page.index("Vehicle inputs")
    assert page.count('id="tune_') == 3
    # a second time: refused, nothing replaced, unless --force
    code = main(["report", "--study", str(study), "--out", str(out)])
    assert code == 2


@pytest.mark.slow
def test_a_study_of_one_input_and_one_event_reports_what_it_can(tmp_path):
    from cvtsim.report import build as report

    one = tune.tune(parse_study({
        "vehicle": "reference", "inputs": {"gearbox_ratio": [7.0, 8.0]},
        "events": {"acceleration": {"weight": 1}}, "refine": {"cells": 0}}, "<test>"))
    with pytest.raises(ParameterError, match="two of the study's events"):
        one.plot("pareto")
    page = tmp_path / "report.html"  # a report's page, as write_report leaves it
    page.write_text("<html><body><h2>Vehicle inputs</h2></body></html>")
    written = report.ReportResult(tmp_path, {"report.html": page}, None, ())
    written = report.add_study(written, one)
    assert "tune_runs.png" in written.paths and "tune_map.png" not in written.paths
    assert (tmp_path / "tune.csv").exists()
    assert page.read_text().index("Tuning study") < page.read_text().index("Vehicle inputs")
