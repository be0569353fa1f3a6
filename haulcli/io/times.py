"""Times: how a log writes them, decided once, then every cell read or reported.

A log's times may be typed (Parquet or workbook timestamps and dates), numbers (epoch
seconds, milliseconds, microseconds or nanoseconds, told apart by their size; seconds
from the start; Excel serial days) or text (ISO 8601 with or without an offset, day-first
``04.03.2024 06:00:00``, month-first ``03/04/2024 06:00:00 AM``, or any ``--time-format``).
:class:`~haulcli.io.time_forms.TimeForm` decides which from the first cells that are
usable, batch after batch while the cells leave it open (dates whose day is never above
12), and :class:`TimeReader` reads every batch the same way. A cell that
cannot be read that way, or a time before 1990 or after 2100, costs its line: it is
reported with its value (``unreadable-time``). Times without a zone are taken in
``--timezone``, or as UTC with one warning (``timezone``).
"""

from __future__ import annotations

import re
from typing import NamedTuple
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from haulcli.errors import UsageError
from haulcli.io.chunk import TIME_TYPE
from haulcli.io.convert import NUMBER, as_text, blank_cells, decimal_point, epoch_stamps, floats
from haulcli.io.convert import is_number as _is_number
from haulcli.io.time_forms import (
    EPOCH_THRESHOLD,
    EXCEL_UNIX_DAY,
    TIME_RANGE,
    ZONED,
    TimeForm,
    TimeOptions,
    match,
    strptime,
    temporal,
)
from haulcli.io.validation import Problems


class Times(NamedTuple):
    """A time column converted."""

    time: pa.Array
    """As read: ``timestamp[ms, UTC]`` or float seconds."""
    seconds: np.ndarray
    """In seconds (epoch seconds for timestamps); 0 where not usable. [s]"""
    good: np.ndarray
    """True where the time is usable."""
    kind: str | None
    """``timestamp``, ``seconds``, or None while no usable time has been seen."""


def zone(name: str | None) -> ZoneInfo | None:
    """An IANA time zone by name (None for None); UsageError for a name that is not one."""
    if name is None:
        return None
    try:
        return ZoneInfo(name)
    except (ZoneInfoNotFoundError, ValueError, OSError):
        raise UsageError(
            f"timezone {name!r}: not a time zone name (an IANA name such as "
            "America/Edmonton, Australia/Perth or UTC)",
            field="timezone",
        ) from None


def check_time_format(fmt: str | None) -> None:
    """UsageError for a ``--time-format`` without a date or time directive."""
    if fmt is not None and not re.search(r"%[dmyYHIMSbBjfpzZ]", fmt):
        raise UsageError(
            f"time_format {fmt!r}: expected a strftime format such as '%d.%m.%Y %H:%M:%S'",
            field="time_format",
        )


class TimeReader:
    """One log's time column read batch by batch, the way its :class:`TimeForm` says.

    Parameters
    ----------
    column : str
        The time column's name, for the problems.
    options : TimeOptions
        Zone, format, date order, decimal mark, header unit.
    problems : Problems
        Where unreadable times and the missing zone are reported.
    """

    def __init__(self, column: str, options: TimeOptions, problems: Problems):
        self.column = column
        self.options = options
        self.problems = problems
        self.zone = zone(options.timezone)
        self.form = TimeForm(column, options)
        self._warned = options.unit == "utc"

    @property
    def kind(self) -> str | None:
        """``timestamp`` or ``seconds`` once decided."""
        return self.form.kind

    @property
    def fmt(self) -> str | None:
        """The strftime format of text times, once decided."""
        return self.form.fmt

    @property
    def description(self) -> str:
        """How the times are read, for messages."""
        return self.form.description

    def learn(self, array: pa.Array) -> bool:
        """Decide how times are written from this batch's cells (:meth:`TimeForm.learn`)."""
        return self.form.learn(array)

    def settle(self) -> None:
        """After the last batch looked at: refuse a date order nothing told."""
        self.form.settle()

    # -- reading -------------------------------------------------------------------

    def __call__(self, array: pa.Array, rows: np.ndarray) -> Times:
        """A batch's times converted the way the log writes them; bad cells reported."""
        n = len(array)
        if not self.form.decided:
            self.learn(array)
        if not self.form.decided:  # nothing usable yet: every cell is blank
            self._report(np.ones(n, bool), rows, array, "a blank time")
            return Times(pa.array(np.zeros(n)), np.zeros(n), np.zeros(n, bool), None)
        text = None
        if temporal(array):
            seconds, naive = self._native(array)
            blank = np.asarray(pc.is_null(array), bool)
        elif _is_number(array):
            seconds, naive = self._parsed(array, None)
            blank = ~np.isfinite(floats(array))
        else:
            text = pc.utf8_trim_whitespace(as_text(array))
            seconds, naive = self._parsed(array, text)
            blank = blank_cells(text)
        good = np.isfinite(seconds)
        self._report(~good & blank, rows, array, "a blank time")
        self._report(
            ~good & ~blank, rows, array, f"a time that cannot be read as {self.description}"
        )
        if self.kind == "timestamp":  # far out of range before any zone is applied
            low, high = TIME_RANGE[0] - 86_400, TIME_RANGE[1] + 86_400
            far = good & ~((seconds >= low) & (seconds < high))
            self._report(far, rows, array, "a time before 1990 or after 2100")
            good &= ~far
            seconds = np.where(good, seconds, np.nan)
        if naive is not None:
            seconds, good = self._localise(seconds, good & naive, rows, array)
        return self._finish(seconds, good, rows, array)

    def _finish(self, seconds, good, rows, array) -> Times:
        if self.kind == "timestamp":
            outside = good & ~((seconds >= TIME_RANGE[0]) & (seconds < TIME_RANGE[1]))
            self._report(outside, rows, array, "a time before 1990 or after 2100")
            good = good & ~outside
            seconds = np.where(good, seconds, 0.0)
            return Times(epoch_stamps(seconds), seconds, good, self.kind)
        outside = good & (np.abs(seconds) >= EPOCH_THRESHOLD)
        self._report(outside, rows, array, "an epoch time in a log timed in seconds from the start")
        good = good & ~outside
        seconds = np.where(good, seconds, 0.0)
        return Times(pa.array(seconds, pa.float64()), seconds, good, self.kind)

    def _native(self, array: pa.Array) -> tuple[np.ndarray, np.ndarray | None]:
        """Typed times as epoch seconds (naive ones as wall-clock seconds) and naive mask."""
        if self.kind == "seconds":  # a typed time in a log timed in seconds
            return np.full(len(array), np.nan), None
        if pa.types.is_date(array.type):
            array = pc.cast(array, pa.timestamp("s"))
        per_second = {"s": 1.0, "ms": 1e3, "us": 1e6, "ns": 1e9}[array.type.unit]
        seconds = floats(pc.cast(array, pa.int64())) / per_second
        naive = None if array.type.tz else np.ones(len(array), bool)
        return seconds, naive

    def _parsed(self, array, text) -> tuple[np.ndarray, np.ndarray | None]:
        """Numbers or text times as epoch (or wall-clock, or log) seconds, NaN if unreadable."""
        if self.form.how == "number":
            if text is None:
                values = floats(array)
            else:
                readable = decimal_point(text) if self.options.decimal == "," else text
                number = pa.array(match(readable, NUMBER))
                values = pc.cast(pc.if_else(number, readable, None), pa.float64())
                values = values.to_numpy(zero_copy_only=False)
            values = np.asarray(values, float)
            with np.errstate(over="ignore"):  # a huge number is an infinite time: unreadable
                if self.form.excel:
                    return (values - EXCEL_UNIX_DAY) * 86_400.0, np.ones(len(values), bool)
                return values / self.form.scale, None
        if text is None:  # numbers in a log of text times
            return np.full(len(array), np.nan), None
        if self.form.how in ("iso", "native"):  # text among typed times: as a workbook writes them
            return self._iso(text)
        fmt = self.fmt
        assert fmt is not None  # the times are text of a strftime format
        parsed = strptime(text, fmt)
        if parsed.dt.tz is not None:
            return _epoch(parsed), None
        return _epoch(parsed), np.ones(len(text), bool)

    def _iso(self, text: pa.Array) -> tuple[np.ndarray, np.ndarray]:
        zoned = match(text, ZONED)
        if zoned.all() or not zoned.any():
            try:  # fast: every cell strict ISO, all with a zone or all without
                stamps = pc.cast(text, TIME_TYPE if zoned.all() else pa.timestamp("ms"))
                raw = pc.cast(stamps, pa.int64()).to_numpy(zero_copy_only=False)
                seconds = np.asarray(raw, float) / 1e3
                seconds[np.asarray(pc.is_null(stamps), bool)] = np.nan
                return seconds, ~zoned
            except pa.ArrowInvalid:
                pass
        cells = pd.Series(text.to_numpy(zero_copy_only=False), dtype=object)
        seconds = np.full(len(text), np.nan)
        for mask, utc in ((zoned, True), (~zoned, False)):
            if mask.any():
                parsed = pd.to_datetime(cells[mask], format="ISO8601", errors="coerce", utc=utc)
                seconds[mask] = _epoch(parsed)
        return seconds, ~zoned

    def _localise(self, seconds, naive_good, rows, array):
        """Wall-clock seconds of naive times to UTC: in ``--timezone``, else as UTC."""
        good = np.isfinite(seconds)
        if not naive_good.any():
            return seconds, good
        if self.zone is None:
            if not self._warned:
                self._warned = True
                first = _cell_text(array, np.flatnonzero(naive_good)[:1])[0]
                self.problems.add(
                    "timezone",
                    "the times carry no time zone and are read as UTC: pass --timezone "
                    "(an IANA name such as America/Edmonton) if they are local times",
                    column=self.column,
                    value=first,
                )
            return seconds, good
        wall = pd.DatetimeIndex(pd.to_datetime(np.round(seconds[naive_good] * 1e3), unit="ms"))
        try:
            local = wall.tz_localize(self.zone, ambiguous="infer", nonexistent="NaT")
        except ValueError:  # a repeated hour that its order cannot settle
            local = wall.tz_localize(self.zone, ambiguous="NaT", nonexistent="NaT")
        utc = _epoch(pd.Series(local))
        out = seconds.copy()
        out[naive_good] = utc
        lost = naive_good & ~np.isfinite(out)
        self._report(
            lost, rows, array, f"a local time that a clock change skips or repeats in {self.zone}"
        )
        return out, np.isfinite(out) & good

    def _report(self, mask: np.ndarray, rows: np.ndarray, array: pa.Array, message: str) -> None:
        where = np.flatnonzero(mask)
        if where.size:
            values = _cell_text(array, where[: max(self.problems.room("unreadable-time"), 0)])
            self.problems.add_rows("unreadable-time", message, rows[where], self.column, values)


def _epoch(parsed: pd.Series) -> np.ndarray:
    """Parsed datetimes (naive or UTC) as epoch seconds, NaN for NaT."""
    values = pd.DatetimeIndex(parsed)
    if values.tz is not None:
        values = values.tz_convert("UTC").tz_localize(None)
    millis = values.as_unit("ms").asi8.astype(float)
    millis[np.asarray(values.isna())] = np.nan
    return millis / 1e3


def _cell_text(array: pa.Array, where: np.ndarray) -> list[str]:
    """The cells at ``where`` as text, for problems' values (any range, any type)."""
    cells = array.take(pa.array(where, pa.int64()))
    if pa.types.is_timestamp(cells.type) or pa.types.is_date(cells.type):
        return ["" if v is None else v for v in pc.cast(cells, pa.string()).to_pylist()]
    return ["" if v is None else str(v) for v in as_text(cells).to_pylist()]


__all__ = ["TIME_TYPE", "TimeOptions", "TimeReader", "Times", "check_time_format", "zone"]


def parse_time(text: str, time_kind: str, what: str = "time", field: str | None = None) -> float:
    """The inverse of :func:`haulcli.contract.format_time`: a time as a user writes it,
    in log seconds.

    ISO 8601 for timestamped logs (UTC where it has no offset), seconds for logs timed
    in seconds; ``what`` names the option or column in the message, ``field`` the
    option's keyword the error carries.

    Raises
    ------
    UsageError
        The text is not a time of the log's kind.
    """
    if time_kind == "seconds":
        try:
            return float(text)
        except ValueError:
            raise UsageError(
                f"{what} {text!r}: this log is timed in seconds; give seconds", field=field
            ) from None
    try:
        stamp = pd.Timestamp(text)
    except ValueError:
        raise UsageError(
            f"{what} {text!r}: expected an ISO 8601 time such as 2024-03-04T06:05:00Z",
            field=field,
        ) from None
    stamp = stamp.tz_localize("UTC") if stamp.tzinfo is None else stamp
    return stamp.timestamp()
