"""Cells to numbers and times: vectorised, with every bad cell added to ``problems``.

Numbers: numeric columns as they are, text columns trimmed, blanks (``""``, ``NA``,
``null``, ``-`` ...) to NaN and any other text reported and NaN. Times: timestamps
(naive ones taken as UTC), ISO 8601 text, or numbers, which are epoch seconds when
large (:data:`EPOCH_THRESHOLD`) and seconds from the start otherwise.

A log's time kind (``timestamp`` or ``seconds``) is decided by the first batch that
holds a usable time; :func:`times` takes the kind decided so far and returns it, decided
or not, with the converted batch.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from haulcli.io.chunk import TIME_TYPE
from haulcli.io.validation import Problems, ReadError

#: Numbers above this are epoch seconds (after 1973), below it seconds from the start.
EPOCH_THRESHOLD = 1e8
#: A cell that reads as a number.
NUMBER = r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$"
#: Cells that mean "no value" (after trimming).
BLANKS = ("", "nan", "NaN", "NAN", "NA", "N/A", "n/a", "null", "NULL", "None", "-")


class Times(NamedTuple):
    """A time column converted."""

    time: pa.Array
    """As read: ``timestamp[ms, UTC]`` or float seconds."""
    seconds: np.ndarray
    """In seconds (epoch seconds for timestamps); 0 or NaN where not usable. [s]"""
    good: np.ndarray
    """True where the time is usable."""
    kind: str | None
    """``timestamp``, ``seconds``, or None while no usable time has been seen."""


def _is_text(array: pa.Array) -> bool:
    return pa.types.is_string(array.type) or pa.types.is_large_string(array.type)


def _is_number(array: pa.Array) -> bool:
    return pa.types.is_integer(array.type) or pa.types.is_floating(array.type)


def numbers(
    array: pa.Array, rows: np.ndarray, column: str, problems: Problems
) -> tuple[np.ndarray, np.ndarray]:
    """A column as float64 with NaN for blanks; text cells reported and NaN.

    ``rows`` are the cells' data rows, for the problems. Returns (values, text_mask).
    """
    if _is_number(array):
        values = pc.cast(array, pa.float64()).to_numpy(zero_copy_only=False)
        return np.array(values), np.zeros(len(values), bool)
    if not _is_text(array):
        array = pc.cast(array, pa.string())
    trimmed = pc.utf8_trim_whitespace(array)
    blank = pc.fill_null(pc.is_in(trimmed, pa.array(BLANKS)), True)
    number = pc.fill_null(pc.match_substring_regex(trimmed, NUMBER), False)
    values = pc.cast(pc.if_else(number, trimmed, None), pa.float64())
    values = values.to_numpy(zero_copy_only=False)
    text = ~(np.asarray(number) | np.asarray(blank))
    if text.any():
        where = np.flatnonzero(text)
        problems.add_rows(
            "text-in-number",
            "text in a numeric column",
            rows[where],
            column,
            trimmed.take(pa.array(where)).to_pylist(),
        )
    return values, text


def join_date(date: pa.Array, time: pa.Array) -> pa.Array:
    """Separate date and time-of-day columns as one ``date time`` text column."""
    return pc.binary_join_element_wise(pc.cast(date, pa.string()), pc.cast(time, pa.string()), " ")


def times(
    array: pa.Array, rows: np.ndarray, column: str, kind: str | None, problems: Problems
) -> Times:
    """A time column converted, given the log's time kind so far (None: not yet known).

    Raises
    ------
    ReadError
        The column's type is not one a time can be read from (``bad-time``).
    """
    if pa.types.is_timestamp(array.type):
        stamps = array if array.type.tz else pc.assume_timezone(array, "UTC")
        return _from_stamps(pc.cast(stamps, TIME_TYPE, safe=False), rows, column, kind, problems)
    if _is_text(array):
        trimmed = pc.utf8_trim_whitespace(array)
        numeric = pc.fill_null(pc.match_substring_regex(trimmed, NUMBER), False)
        if pc.all(numeric).as_py() and kind != "timestamp":
            return _from_numbers(pc.cast(trimmed, pa.float64()), rows, column, kind, problems)
        return _from_stamps(parse_iso(trimmed), rows, column, kind, problems)
    if _is_number(array):
        return _from_numbers(pc.cast(array, pa.float64()), rows, column, kind, problems)
    if pa.types.is_date(array.type):
        stamps = pc.cast(pc.cast(array, pa.timestamp("ms")), TIME_TYPE)
        return _from_stamps(stamps, rows, column, kind, problems)
    raise ReadError("bad-time", f"time column {column!r} has type {array.type}, not a time")


def parse_iso(text: pa.Array) -> pa.Array:
    """ISO 8601 text as ``timestamp[ms, UTC]`` (no offset: UTC); null where unreadable."""
    for target in (pa.timestamp("ms"), TIME_TYPE):
        try:
            parsed = pc.cast(text, target)
        except pa.ArrowInvalid:
            continue
        return parsed if parsed.type.tz else pc.assume_timezone(parsed, "UTC")
    parsed = pd.to_datetime(
        pd.Series(text.to_numpy(zero_copy_only=False), dtype=object),
        utc=True,
        format="ISO8601",
        errors="coerce",
    )
    return pa.array(parsed, type=TIME_TYPE, from_pandas=True)


def epoch_stamps(seconds: np.ndarray) -> pa.Array:
    """Epoch seconds as ``timestamp[ms, UTC]``, rounded to the millisecond."""
    millis = np.round(seconds * 1000.0).astype(np.int64)
    return pa.array(millis, pa.int64()).cast(TIME_TYPE)


def _from_stamps(stamps, rows, column, kind, problems) -> Times:
    if kind == "seconds":
        problems.add_rows("bad-time", "a timestamp in a log timed in seconds", rows, column)
        return Times(stamps, np.zeros(len(stamps)), np.zeros(len(stamps), bool), kind)
    good = np.asarray(pc.is_valid(stamps))
    if not good.all():
        where = np.flatnonzero(~good)
        problems.add_rows(
            "bad-time", "a time that is not ISO 8601 or a number", rows[where], column
        )
    millis = pc.fill_null(pc.cast(stamps, pa.int64()), 0).to_numpy(zero_copy_only=False)
    return Times(stamps, millis / 1000.0, good, "timestamp")


def _from_numbers(numbers, rows, column, kind, problems) -> Times:
    values = numbers.to_numpy(zero_copy_only=False)
    good = np.isfinite(values)
    if kind is None and good.any():
        kind = "timestamp" if np.nanmedian(values[good]) > EPOCH_THRESHOLD else "seconds"
    if not good.all():
        where = np.flatnonzero(~good)
        problems.add_rows("bad-time", "a blank time", rows[where], column)
    if kind == "timestamp":
        return Times(epoch_stamps(np.where(good, values, 0.0)), values, good, kind)
    return Times(pa.array(values, pa.float64()), values, good, kind)
