"""Cells to numbers: vectorised, with every bad cell added to ``problems``.

Numeric columns are taken as they are; text columns are trimmed, blanks (``""``, ``NA``,
``null``, ``-`` ...) and null cells become NaN, and any other text (``ERR``, an Excel
error such as ``#N/A``, a number with a unit such as ``12 kPa``) is reported with its
value and row and becomes NaN too: a bad cell costs only its sample. Decimal commas
(``9000,5``, European exports) are read where the log uses them. Times are read in
:mod:`~haulcli.io.times`.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from haulcli.io.chunk import TIME_TYPE
from haulcli.io.validation import Problems

#: A cell that reads as a number (after a decimal comma is made a point).
NUMBER = r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$"
#: Cells that mean "no value" (after trimming).
BLANKS = ("", "nan", "NaN", "NAN", "NA", "N/A", "n/a", "null", "NULL", "None", "-")
#: An Excel error value: ``#N/A``, ``#VALUE!``, ``#DIV/0!``, ``#REF!`` ...
EXCEL_ERROR = r"^#[A-Za-z0-9/]+[!?]?$"
#: A number followed by a unit: ``12 kPa``, ``9000psi``, ``1,5 bar``.
NUMBER_WITH_UNIT = r"^[-+]?(\d+[.,]?\d*|[.,]\d+)\s*[A-Za-z/%°]+[A-Za-z0-9/]*$"
#: Decimal-comma numbers with dots between thousands: ``12.345,6``.
_THOUSANDS = r"^[-+]?\d{1,3}(\.\d{3})+(,\d*)?$"


def is_text(array: pa.Array) -> bool:
    return pa.types.is_string(array.type) or pa.types.is_large_string(array.type)


def is_number(array: pa.Array) -> bool:
    return pa.types.is_integer(array.type) or pa.types.is_floating(array.type)


def floats(array: pa.Array) -> np.ndarray:
    """A numeric column as a float64 array (NaN for nulls), whatever its integers' size."""
    values = pc.cast(array, pa.float64(), safe=False).to_numpy(zero_copy_only=False)
    return np.array(values, dtype=float)


def as_text(array: pa.Array) -> pa.Array:
    """Any column as text (dictionary-encoded and binary ones included)."""
    if pa.types.is_dictionary(array.type):
        array = array.dictionary_decode()
    if is_text(array):
        return array
    try:
        return pc.cast(array, pa.string())
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):  # bytes that are not text
        return pa.array([None] * len(array), pa.string())


def decimal_point(text: pa.Array) -> pa.Array:
    """Decimal-comma text with a decimal point: ``9000,5`` -> ``9000.5``, ``12.345,6`` ->
    ``12345.6`` (dots between groups of three digits are thousands separators)."""
    thousands = pc.fill_null(pc.match_substring_regex(text, _THOUSANDS), False)
    text = pc.if_else(thousands, pc.replace_substring(text, ".", ""), text)
    return pc.replace_substring(text, ",", ".")


def blank_cells(trimmed: pa.Array) -> np.ndarray:
    """True where a trimmed text cell means "no value" (null cells included)."""
    blank = pc.or_kleene(pc.is_null(trimmed), pc.is_in(trimmed, pa.array(BLANKS)))
    return np.asarray(pc.fill_null(blank, True), bool)


def numbers(
    array: pa.Array, rows: np.ndarray, column: str, problems: Problems, decimal: str = "."
) -> tuple[np.ndarray, np.ndarray]:
    """A column as float64 with NaN for blanks; text cells reported and NaN.

    ``rows`` are the cells' data rows, for the problems; ``decimal`` is the log's decimal
    mark (``.`` or ``,``). Returns (values, text_mask).
    """
    if is_number(array):
        values = floats(array)
        return values, np.zeros(len(values), bool)
    trimmed = pc.utf8_trim_whitespace(as_text(array))
    readable = decimal_point(trimmed) if decimal == "," else trimmed
    blank = blank_cells(trimmed)
    number = np.asarray(pc.fill_null(pc.match_substring_regex(readable, NUMBER), False), bool)
    values = pc.cast(pc.if_else(pa.array(number), readable, None), pa.float64())
    values = np.array(values.to_numpy(zero_copy_only=False), dtype=float)
    text = ~(number | blank)
    if text.any():
        report_text(trimmed, text, rows, column, problems)
    return values, text


#: The messages of the text cells of a numeric column, in the order they are reported
#: (:func:`report_text`): Excel errors, numbers with a unit, other text.
TEXT_MESSAGES = (
    "an Excel error in a numeric cell (dropped)",
    "a number with a unit in a numeric cell (dropped): give the unit in the header or with --units",
    "text in a numeric cell (dropped)",
)


def report_text(trimmed: pa.Array, text: np.ndarray, rows, column, problems: Problems) -> None:
    """Report the text cells of a numeric column, each with its value, by what it is."""
    excel = np.asarray(pc.fill_null(pc.match_substring_regex(trimmed, EXCEL_ERROR), False))
    unit = np.asarray(pc.fill_null(pc.match_substring_regex(trimmed, NUMBER_WITH_UNIT), False))
    groups = zip(
        (text & excel, text & unit & ~excel, text & ~unit & ~excel), TEXT_MESSAGES, strict=True
    )
    for mask, message in groups:
        where = np.flatnonzero(mask)
        if where.size:
            listed = where[: max(problems.room("text-in-number"), 0)]
            values = trimmed.take(pa.array(listed, pa.int64())).to_pylist()
            problems.add_rows("text-in-number", message, rows[where], column, values)


def _temporal(array: pa.Array) -> bool:
    return pa.types.is_timestamp(array.type) or pa.types.is_date(array.type)


def _day_millis(time: pa.Array) -> pa.Array | None:
    """A time-of-day column as milliseconds into the day; None if it is not one."""
    if pa.types.is_time(time.type):
        per_ms = {"s": 0.001, "ms": 1.0, "us": 1e3, "ns": 1e6}[time.type.unit]
        raw = pc.cast(time, pa.int64() if time.type.bit_width == 64 else pa.int32())
        millis = pc.divide(pc.cast(raw, pa.float64(), safe=False), per_ms)
    elif is_number(time):  # an Excel time: a fraction of a day
        millis = pc.multiply(pc.cast(time, pa.float64(), safe=False), 86_400_000.0)
    else:
        return None
    return pc.cast(pc.round(millis), pa.int64())


def join_date(date: pa.Array, time: pa.Array) -> pa.Array:
    """Separate date and time-of-day columns as one: text ``date time``, or a naive
    timestamp where both are typed (a workbook's date and time cells)."""
    if _temporal(date):
        millis = _day_millis(time)
        if millis is not None:
            day = pc.cast(pc.cast(date, pa.timestamp("ms"), safe=False), pa.int64())
            return pc.cast(pc.add_checked(day, millis), pa.timestamp("ms"))
        date = pc.strftime(pc.cast(date, pa.timestamp("ms"), safe=False), "%Y-%m-%d")
    if pa.types.is_time(time.type):
        time = pc.cast(time, pa.string())
    return pc.binary_join_element_wise(as_text(date), as_text(time), " ")


def epoch_stamps(seconds: np.ndarray) -> pa.Array:
    """Epoch seconds as ``timestamp[ms, UTC]``, rounded to the millisecond."""
    millis = np.round(seconds * 1000.0).astype(np.int64)
    return pa.array(millis, pa.int64()).cast(TIME_TYPE)
