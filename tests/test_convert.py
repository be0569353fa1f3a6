"""Cells to numbers and times, every bad cell reported with its row."""

import numpy as np
import pyarrow as pa
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from haulcli.io import convert
from haulcli.io.chunk import TIME_TYPE
from haulcli.io.validation import Problems, ReadError

ROWS = np.arange(10, 20)


def rows(n):
    return ROWS[:n]


def listed(problems):
    return [(p.kind, p.row, p.column, p.value, p.message) for p in problems.listed]


def test_numbers_from_text():
    problems = Problems("f")
    cells = pa.array([" 12 ", "1e3", "-.5", "", "NA", "-", "ERR", "n/a", "+7."])
    values, text = convert.numbers(cells, rows(9), "LR", problems)
    assert_allclose(values, [12, 1000, -0.5, np.nan, np.nan, np.nan, np.nan, np.nan, 7.0])
    assert_array_equal(text, [0, 0, 0, 0, 0, 0, 1, 0, 0])
    assert listed(problems) == [("text-in-number", 16, "LR", "ERR", "text in a numeric column")]


def test_numbers_from_numbers():
    problems = Problems("f")
    values, text = convert.numbers(pa.array([1, None, 3]), rows(3), "LR", problems)
    assert_allclose(values, [1, np.nan, 3])
    assert values.flags.writeable and not text.any() and not problems.counts
    values, _ = convert.numbers(pa.array([True, False]), rows(2), "LR", problems)
    assert np.isnan(values).all() and problems.counts["text-in-number"] == 2


def test_seconds_from_the_start():
    problems = Problems("f")
    times = convert.times(pa.array(["0", "1", "2.5"]), rows(3), "t", None, problems)
    assert times.kind == "seconds" and times.time.type == pa.float64()
    assert_allclose(times.seconds, [0, 1, 2.5])
    assert times.good.all() and not problems.counts


def test_epoch_numbers_are_timestamps():
    problems = Problems("f")
    times = convert.times(pa.array([1709532000.0, np.nan]), rows(2), "t", None, problems)
    assert times.kind == "timestamp" and times.time.type == TIME_TYPE
    assert str(times.time[0]) == "2024-03-04 06:00:00+00:00"
    assert_array_equal(times.good, [True, False])
    assert listed(problems) == [("bad-time", 11, "t", None, "a blank time")]


def test_the_kind_so_far_decides():
    problems = Problems("f")
    times = convert.times(pa.array([5.0, 6.0]), rows(2), "t", "timestamp", problems)
    assert times.kind == "timestamp" and str(times.time[0]) == "1970-01-01 00:00:05+00:00"
    stamps = pa.array(["2024-03-04T06:00:00Z"])
    times = convert.times(stamps, rows(1), "t", "seconds", problems)
    assert times.kind == "seconds" and not times.good.any()
    assert listed(problems) == [
        ("bad-time", 10, "t", None, "a timestamp in a log timed in seconds")
    ]


def test_nothing_usable_leaves_the_kind_open():
    problems = Problems("f")
    times = convert.times(pa.array([None, None], pa.float64()), rows(2), "t", None, problems)
    assert times.kind is None and problems.counts["bad-time"] == 2


def test_iso_text_with_offsets_and_without():
    problems = Problems("f")
    text = pa.array(["2024-03-04T08:00:00+02:00", "2024-03-04 06:00:01", "yesterday"])
    times = convert.times(text, rows(3), "t", None, problems)
    assert times.kind == "timestamp"
    assert_allclose(times.seconds, [1709532000.0, 1709532001.0, 0.0])
    assert_array_equal(times.good, [True, True, False])
    assert listed(problems) == [
        ("bad-time", 12, "t", None, "a time that is not ISO 8601 or a number")
    ]


def test_timestamp_and_date_columns():
    problems = Problems("f")
    naive = pa.array([0, 1000], pa.timestamp("ms"))
    times = convert.times(naive, rows(2), "t", None, problems)
    assert times.time.type == TIME_TYPE and times.kind == "timestamp"
    assert_allclose(times.seconds, [0.0, 1.0])
    dates = pa.array([0, 1], pa.date32())
    times = convert.times(dates, rows(2), "t", None, problems)
    assert_allclose(times.seconds, [0.0, 86400.0])
    assert not problems.counts


def test_a_column_that_holds_no_time():
    with pytest.raises(ReadError, match="time column 't' has type bool, not a time") as info:
        convert.times(pa.array([True]), rows(1), "t", None, Problems("f"))
    assert info.value.kind == "bad-time"


def test_join_date_and_epoch_stamps():
    joined = convert.join_date(pa.array(["2024-03-04"]), pa.array(["06:00:00"]))
    assert joined.to_pylist() == ["2024-03-04 06:00:00"]
    stamps = convert.epoch_stamps(np.array([1709532000.0004, 1709532000.0006]))
    assert stamps.type == TIME_TYPE
    assert [s.value for s in stamps] == [1709532000000, 1709532000001]


@pytest.mark.xfail(strict=True, reason="a null text cell (Parquet) is reported as text")
def test_a_null_text_cell_is_blank():
    problems = Problems("f")
    values, text = convert.numbers(pa.array(["1", None]), rows(2), "LR", problems)
    assert not text.any() and not problems.counts
