"""Results' files: written whole or not at all, never over an existing file
unless asked."""

import os

import pytest

from cvtsim.analysis import sweep as sweeps
from cvtsim.io.files import write_new_file
from cvtsim.simulate import simulate


@pytest.fixture(scope="module")
def run(reference):
    return simulate(reference, 8.0)


def test_to_csv_refuses_an_existing_file(run, tmp_path):
    target = tmp_path / "run.csv"
    target.write_text("precious")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        run.to_csv(target)
    assert target.read_text() == "precious"
    run.to_csv(target, overwrite=True)
    assert target.read_text() == run.to_csv()
    assert os.listdir(tmp_path) == ["run.csv"]  # no temporary file left beside it


def test_every_result_to_csv_refuses_an_existing_file(reference, tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("precious")
    sweep = sweeps.sweep(reference, [7.0, 8.0])
    with pytest.raises(FileExistsError):
        sweep.to_csv(target)
    assert target.read_text() == "precious"
    sweep.to_csv(target, overwrite=True)
    assert target.read_text() == sweep.to_csv()


def test_a_failed_write_leaves_the_old_file_and_nothing_else(tmp_path, monkeypatch):
    target = tmp_path / "run.csv"
    target.write_text("precious")

    def disk_full(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", disk_full)
    with pytest.raises(OSError):
        write_new_file(target, "new text", overwrite=True)
    assert target.read_text() == "precious"
    assert os.listdir(tmp_path) == ["run.csv"]


def test_a_folder_is_not_a_file(tmp_path):
    with pytest.raises(IsADirectoryError):
        write_new_file(tmp_path, "text", overwrite=True)


def test_run_to_pandas(run):
    pandas = pytest.importorskip("pandas")
    frame = run.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == [name for name, _ in __import__(
        "cvtsim.results.run", fromlist=["SERIES_COLUMNS"]).SERIES_COLUMNS]
    assert len(frame) == len(run.series["time"])
    assert (frame["time"].to_numpy() == run.series["time"]).all()
    assert frame["phase"].iloc[0] == "clutching" and frame["phase"].iloc[-1] in (
        "shifting", "overdrive", "governed")
    assert frame.attrs["units"]["speed"] == "m/s"


def test_sweep_to_pandas(reference):
    pytest.importorskip("pandas")
    sweep = sweeps.sweep(reference, [7.0, 8.0, 9.0])
    frame = sweep.to_pandas()
    assert list(frame["gearbox_ratio"]) == [7.0, 8.0, 9.0]
    assert (frame["traversal_time"].to_numpy() == sweep.traversal_time).all()
    assert frame.attrs["units"]["traversal_time"] == "s"


def test_to_pandas_without_pandas_says_so(run, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas":
            raise ImportError("No module named 'pandas'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match=r"RunResult\.to_pandas\(\) needs pandas.*pip install"):
        run.to_pandas()
