"""Cells to numbers, every bad cell reported with its row and value."""

import datetime as dt

import numpy as np
import pyarrow as pa
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from haulcli.io import convert
from haulcli.io.chunk import TIME_TYPE
from haulcli.io.validation import LISTED_PER_KIND, Problems

ROWS = np.arange(10, 20)


def rows(n):
    return ROWS[:n]


def listed(problems):
    return [(p.kind, p.row, p.column, p.value, p.message) for p in problems.listed]


TEXT = "text in a numeric cell (dropped)"
EXCEL = "an Excel error in a numeric cell (dropped)"
UNIT = (
    "a number with a unit in a numeric cell (dropped): give the unit in the header or with --units"
)


def test_numbers_from_text():
    problems = Problems("f")
    cells = pa.array([" 12 ", "1e3", "-.5", "", "NA", "-", "ERR", "n/a", "+7."])
    values, text = convert.numbers(cells, rows(9), "LR", problems)
    assert_allclose(values, [12, 1000, -0.5, np.nan, np.nan, np.nan, np.nan, np.nan, 7.0])
    assert_array_equal(text, [0, 0, 0, 0, 0, 0, 1, 0, 0])
    assert listed(problems) == [("text-in-number", 16, "LR", "ERR", TEXT)]
    assert problems.warnings == 1 and problems.errors == 0


@pytest.mark.parametrize(
    ("cell", "message"),
    [
        ("#N/A", EXCEL),
        ("#VALUE!", EXCEL),
        ("#DIV/0!", EXCEL),
        ("#REF!", EXCEL),
        ("12 kPa", UNIT),
        ("9000psi", UNIT),
        ("ERR", TEXT),
        ("---", TEXT),
        ("9,000.5.1", TEXT),
    ],
)
def test_each_bad_cell_is_named_by_what_it_is(cell, message):
    problems = Problems("f")
    values, text = convert.numbers(pa.array(["1", cell]), rows(2), "LF", problems)
    assert_allclose(values, [1.0, np.nan]) and list(text) == [False, True]
    assert listed(problems) == [("text-in-number", 11, "LF", cell, message)]


def test_numbers_from_numbers():
    problems = Problems("f")
    values, text = convert.numbers(pa.array([1, None, 3]), rows(3), "LR", problems)
    assert_allclose(values, [1, np.nan, 3])
    assert values.flags.writeable and not text.any() and not problems.counts
    values, _ = convert.numbers(pa.array([True, False]), rows(2), "LR", problems)
    assert np.isnan(values).all() and problems.counts["text-in-number"] == 2


def test_a_null_text_cell_is_blank():
    problems = Problems("f")
    values, text = convert.numbers(pa.array(["1", None]), rows(2), "LR", problems)
    assert not text.any() and not problems.counts
    assert_allclose(values, [1.0, np.nan])


def test_decimal_commas():
    problems = Problems("f")
    cells = pa.array(["9000,5", "12.345,6", "-0,25", "7", "1.5", "9.000"])
    values, text = convert.numbers(cells, rows(6), "LF", problems, decimal=",")
    assert_allclose(values, [9000.5, 12345.6, -0.25, 7.0, 1.5, 9000.0])
    assert not text.any() and not problems.counts
    values, text = convert.numbers(pa.array(["9000,5"]), rows(1), "LF", problems)
    assert np.isnan(values[0]) and text[0]  # a comma in a point log is text


def test_only_the_listed_values_are_taken():
    problems = Problems("f")
    cells = pa.array(["ERR"] * 1000)
    values, text = convert.numbers(cells, np.arange(1000), "LF", problems)
    assert text.all() and problems.counts["text-in-number"] == 1000
    assert len(problems.listed) == LISTED_PER_KIND


def test_join_date():
    joined = convert.join_date(pa.array(["2024-03-04"]), pa.array(["06:00:00"]))
    assert joined.to_pylist() == ["2024-03-04 06:00:00"]
    typed = convert.join_date(pa.array([dt.datetime(2024, 3, 4)]), pa.array([dt.time(6, 0, 1)]))
    assert typed.type == pa.timestamp("ms") and str(typed[0]) == "2024-03-04 06:00:01"
    excel = convert.join_date(pa.array([dt.date(2024, 3, 4)]), pa.array([0.25]))
    assert str(excel[0]) == "2024-03-04 06:00:00"
    mixed = convert.join_date(pa.array([dt.date(2024, 3, 4)]), pa.array(["06:00:00"]))
    assert mixed.to_pylist() == ["2024-03-04 06:00:00"]


def test_epoch_stamps():
    stamps = convert.epoch_stamps(np.array([1709532000.0004, 1709532000.0006]))
    assert stamps.type == TIME_TYPE
    assert [s.value for s in stamps] == [1709532000000, 1709532000001]
