"""Faults in reading logs (issue 18, items 10-13 and 15): logs a logger or a
spreadsheet writes that were read silently wrong or refused in words that
did not say what was wrong."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cvtsim.analysis.calibration.synthetic import format_log, synthetic_samples
from cvtsim.errors import CvtsimWarning
from tests.support.logs import error_of, read


def read_warned(text, **kwargs):
    """The log and the reader's warnings (each one line)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = read(text, **kwargs)
    said = [str(w.message) for w in caught if issubclass(w.category, CvtsimWarning)]
    assert all("\n" not in w for w in said)
    assert list(log.warnings) == said
    return log, said


@pytest.fixture(scope="module")
def samples(reference):
    return synthetic_samples(reference.replace(gearbox_ratio=7.5), duration=4.0, seed=7)


@pytest.fixture(scope="module")
def text(samples):
    return format_log(samples)


def european(text: str) -> str:
    """A log as a spreadsheet in a comma-decimal locale saves it."""
    return text.replace(",", ";").replace(".", ",")


# -- item 10: decimal commas; every unreadable cell counted --------------------------

def test_a_european_csv_reads_as_its_plain_twin(text):
    plain, said = read_warned(text)
    assert said == []
    log, said = read_warned(european(text))
    assert said == []
    assert log.channel_names == plain.channel_names
    for channel in plain.channel_names:
        np.testing.assert_array_equal(log.time(channel), plain.time(channel))
        np.testing.assert_array_equal(log.values(channel), plain.values(channel))
    assert (log.start_time, log.end_time) == (plain.start_time, plain.end_time)


def test_cells_that_are_no_number_are_counted_and_said(text):
    lines = text.splitlines()
    for k in (5, 9, 30):
        cells = lines[k].split(",")
        cells[1] = "abc"
        lines[k] = ",".join(cells)
    log, said = read_warned("\n".join(lines) + "\n")
    assert log.unreadable == {"speed": 3}
    assert said == ["run.csv: speed [mph]: 3 of 270 cells are no number (the first 'abc' "
                    "at line 6); read as no sample"]


def test_a_column_that_is_mostly_no_number_is_refused(text):
    lines = text.splitlines()
    for k in range(1, len(lines)):
        cells = lines[k].split(",")
        cells[1] = cells[1] + " mph"
        lines[k] = ",".join(cells)
    message = error_of("\n".join(lines) + "\n")
    assert message.startswith("run.csv: column 'speed [mph]' at line 2 = '0 mph': "
                              "270 of 270 cells are no number")


# -- item 11: every row has the header's cells -----------------------------------------

def test_a_racecapture_header_missing_a_column_is_refused(samples):
    lines = format_log(samples, format="racecapture").splitlines()
    header = lines[0].split(",")
    del header[1]  # the "Speed" cell: the rows keep theirs
    message = error_of("\n".join([",".join(header)] + lines[1:]) + "\n")
    assert message == ("run.csv: line 2 = '4 cells': the header has 3 columns; every row must "
                       "have a cell for each")


@pytest.mark.parametrize("change, cells", [(lambda row: row + ",7", 5),
                                           (lambda row: row.rsplit(",", 1)[0], 3)])
def test_rows_longer_or_shorter_than_the_header_are_refused(text, change, cells):
    lines = text.splitlines()
    lines[40] = change(lines[40])
    message = error_of("\n".join(lines) + "\n")
    assert message == (f"run.csv: line 41 = '{cells} cells': the header has 4 columns; every "
                       "row must have a cell for each")


# -- item 12: time must increase, a repeated time as a backward one --------------------

def test_a_repeated_time_is_refused_as_a_backward_one(text):
    lines = text.splitlines()
    repeated = lines[100].split(",")[0] + ",1,2,3"
    backward = str(int(lines[100].split(",")[0]) - 5) + ",1,2,3"
    for row in (repeated, backward):
        message = error_of("\n".join(lines[:101] + [row] + lines[101:]) + "\n")
        assert message.startswith(f"run.csv: time [ms] = '{row.split(',')[0]} at line 102': "
                                  "the time column must increase from row to row (line 101: "
                                  f"{lines[100].split(',')[0]})")


# -- item 13: a log cut mid-line -------------------------------------------------------

def test_a_log_cut_mid_line_loses_its_last_row_and_says_so(text):
    whole = read(text)
    lines = text.splitlines()
    cut = "\n".join(lines[:-1]) + "\n" + lines[-1].rsplit(",", 2)[0][:-1]
    log, said = read_warned(cut)
    assert said == [f"run.csv: line {len(lines)} has 2 of the header's 4 cells (the log ends "
                    "mid-line: the logger stopped?); left out"]
    for channel in whole.channel_names:
        np.testing.assert_array_equal(log.values(channel), whole.values(channel)[:-1])
    # a short row that is not the last is refused (item 11)
    assert "line 3 = '2 cells'" in error_of("\n".join(lines[:2] + ["0,1"] + lines[2:]) + "\n")


# -- item 15: tabs; units; one row ---------------------------------------------------------

def test_tab_separated_logs_are_read(text):
    plain = read(text)
    log = read(text.replace(",", "\t"))
    for channel in plain.channel_names:
        np.testing.assert_array_equal(log.values(channel), plain.values(channel))


@pytest.mark.parametrize("unit", ["parsec/h", "furlongs/fortnight", "furlong/fortnight"])
def test_a_speed_in_a_unit_no_logger_writes_is_refused(samples, unit):
    rc = format_log(samples, format="racecapture").replace('"mph"', f'"{unit}"')
    message = error_of(rc)
    assert message.startswith(f"run.csv: column 'Speed [{unit}]' unit = '{unit}': speed is in "
                              "a unit no logger writes")
    assert "m/s, km/h, mph" in message and "--unit speed=UNIT" in message
    message = error_of(format_log(samples).replace("speed [mph]", f"speed [{unit}]"))
    assert f"column 'speed [{unit}]' unit = '{unit}'" in message
    # the caller's unit is held to the same
    message = error_of(format_log(samples), units={"speed": unit})
    assert f"unit = '{unit}': speed is in a unit no logger writes" in message


def test_units_loggers_write_are_read():
    for unit, factor in (("km/h", 1 / 3.6), ("kph", 1 / 3.6), ("mph", 0.44704),
                         ("m/s", 1.0), ("ft/s", 0.3048), ("knots", 1852 / 3600)):
        log = read(f"time [s],speed [{unit}]\n0,0\n1,10\n2,20\n")
        assert log.values("speed")[-1] == pytest.approx(20 * factor), unit
    log = read("time [min],distance [mi],engine rpm [rad/s]\n0,0,160\n1,0.5,200\n",
               window=(0.0, 60.0))
    assert log.time("distance")[-1] == 60.0
    assert log.values("distance")[-1] == pytest.approx(804.672)


def test_a_log_of_one_row_is_refused_in_words(text):
    message = error_of("\n".join(text.splitlines()[:2]) + "\n")
    assert message == "run.csv: has one row of samples (line 2); a run needs two or more"
