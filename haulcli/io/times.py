"""Times: how a log writes them, decided once, then every cell read or reported.

A log's times may be typed (Parquet or workbook timestamps and dates), numbers (epoch
seconds, milliseconds, microseconds or nanoseconds, told apart by their size; seconds
from the start; Excel serial days) or text (ISO 8601 with or without an offset, day-first
``04.03.2024 06:00:00``, month-first ``03/04/2024 06:00:00 AM``, or any ``--time-format``).
:class:`TimeReader` decides which from the first cells that are usable
(:meth:`~TimeReader.learn`, batch after batch while the cells leave it open, such as
dates whose day is never above 12) and reads every batch the same way. A cell that
cannot be read that way, or a time before 1990 or after 2100, costs its line: it is
reported with its value (``unreadable-time``). Times without a zone are taken in
``--timezone``, or as UTC with one warning (``timezone``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import NamedTuple
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from haulcli.errors import UsageError
from haulcli.io.chunk import TIME_TYPE
from haulcli.io.convert import (
    NUMBER,
    as_text,
    blank_cells,
    decimal_point,
    epoch_stamps,
    floats,
)
from haulcli.io.convert import is_number as _is_number
from haulcli.io.convert import is_text as _is_text
from haulcli.io.validation import Problems, ReadError

#: Numbers below this are seconds from the start; above it, epoch times. [s]
EPOCH_THRESHOLD = 1e8
#: Plausible times: from 1990-01-01 to 2100-01-01 UTC. [epoch s]
TIME_RANGE = (631_152_000.0, 4_102_444_800.0)
#: Epoch units told apart by size, as units per second.
EPOCH_UNITS = {"seconds": 1.0, "milliseconds": 1e3, "microseconds": 1e6, "nanoseconds": 1e9}
#: Excel serial days of 1990-01-01 and 2100-01-01, and of 1970-01-01.
EXCEL_RANGE = (32_874.0, 73_051.0)
EXCEL_UNIX_DAY = 25_569.0
#: Excel serial days step less than this between samples (a log of seconds does not). [d]
EXCEL_STEP_DAYS = 0.01

_YEAR = r"(\d{4}|\d{2})"
_CLOCK = r"(?:[T ]+(\d{1,2}):(\d{2})(?::(\d{2})([.,]\d+)?)?\s*([AaPp]\.?[Mm]\.?)?)?"
#: ISO 8601: 2024-03-04T06:00:00, 2024-03-04 06:00:00.5+02:00, 2024-03-04T06:00:00Z.
ISO = r"^\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}([.,]\d+)?)?)?\s*(Z|[+-]\d{2}(:?\d{2})?)?$"
_ZONED = r"\d{2}:\d{2}(:\d{2}([.,]\d+)?)?\s*(Z|[+-]\d{2}(:?\d{2})?)$"
#: Day and month in either order: 04.03.2024 06:00:00, 03/04/2024 6:00:00 AM.
DMY = r"^(\d{1,2})([./-])(\d{1,2})[./-]" + _YEAR + _CLOCK + r"$"
#: Year first, but not ISO: 2024/03/04 06:00:00, 2024-03-04 06:00:00 PM.
YMD = r"^(\d{4})([./-])(\d{1,2})[./-](\d{1,2})" + _CLOCK + r"$"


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


@dataclass(frozen=True)
class TimeOptions:
    """How to read a log's times, from the command line and the time column's header."""

    timezone: str | None = None
    """IANA name of the zone of times written without one; None: UTC, with a warning."""
    time_format: str | None = None
    """A strftime format for text times; None: detected."""
    dayfirst: bool | None = None
    """Dates such as 04/03/2024 are day first (True) or month first (False); None:
    detected where a day above 12 tells, refused where nothing does."""
    decimal: str = "."
    """The log's decimal mark, for times written as numbers."""
    unit: str | None = None
    """What the time column's header says: ``s``, ``ms`` (from the start) or ``utc``."""


def zone(name: str | None) -> ZoneInfo | None:
    """An IANA time zone by name (None for None); UsageError for a name that is not one."""
    if name is None:
        return None
    try:
        return ZoneInfo(name)
    except (ZoneInfoNotFoundError, ValueError, OSError):
        raise UsageError(
            f"--timezone {name!r}: not a time zone name (an IANA name such as "
            "America/Edmonton, Australia/Perth or UTC)"
        ) from None


def check_time_format(fmt: str | None) -> None:
    """UsageError for a ``--time-format`` without a date or time directive."""
    if fmt is not None and not re.search(r"%[dmyYHIMSbBjfpzZ]", fmt):
        raise UsageError(
            f"--time-format {fmt!r}: expected a strftime format such as '%d.%m.%Y %H:%M:%S'"
        )


def _temporal(array: pa.Array) -> bool:
    return pa.types.is_timestamp(array.type) or pa.types.is_date(array.type)


def _match(text: pa.Array, pattern: str) -> np.ndarray:
    return np.asarray(pc.fill_null(pc.match_substring_regex(text, pattern), False), bool)


def _clock_format(cell: str) -> str:
    """The strftime of the clock part of a date-and-time cell such as ``04.03.2024 6:00 PM``."""
    match = re.search(r"([T ]+)(\d{1,2}):(\d{2})(:\d{2})?([.,]\d+)?\s*([AaPp]\.?[Mm]\.?)?$", cell)
    if match is None:
        return ""
    joiner, _, _, seconds, fraction, ampm = match.groups()
    clock = ("T" if "T" in joiner else " ") + ("%I" if ampm else "%H") + ":%M"
    clock += (":%S" if seconds else "") + (".%f" if fraction else "")
    return clock + (" %p" if ampm else "")


def _normalise(text: pa.Array) -> pa.Array:
    """Text times made regular for strptime: one space, ``a.m.`` as ``AM``, ``,5`` as ``.5``."""
    text = pc.replace_substring_regex(text, r"\s+", " ")
    text = pc.replace_substring_regex(text, r"\s*([AaPp])\.?[Mm]\.?$", " \\1M")
    return pc.replace_substring_regex(text, r"(:\d{2}),(\d+)", "\\1.\\2")


class TimeReader:
    """One log's time column: how it is written (decided once), then batch by batch.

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
        self.kind: str | None = None
        """``timestamp`` or ``seconds`` once decided."""
        self.how: str | None = None
        """``native``, ``number``, ``iso`` or ``strftime`` once decided."""
        self.fmt: str | None = None
        self.scale = 1.0
        self.excel = False
        self.description = ""
        """How the times are read, for messages: ``epoch milliseconds``, ``'%d.%m.%Y'``."""
        self._pending: str | None = None  # a day-month cell whose order nothing has told
        self._warned = options.unit == "utc"

    @property
    def decided(self) -> bool:
        return self.how is not None

    # -- deciding ------------------------------------------------------------------

    def learn(self, array: pa.Array) -> bool:
        """Decide how times are written from this batch's cells; True once decided.

        Raises ReadError (``bad-time``) for a column of a type no time is read from, numbers
        no epoch unit puts between 1990 and 2100, text in no known format, or
        ``--time-format`` matching none of the cells.
        """
        if self.decided:
            return True
        if _temporal(array):
            self._decide("native", "timestamp", "timestamps")
        elif _is_number(array):
            self._learn_numbers(floats(array))
        elif _is_text(array) or pa.types.is_dictionary(array.type):
            self._learn_text(pc.utf8_trim_whitespace(as_text(array)))
        else:
            raise ReadError(
                "bad-time",
                f"time column {self.column!r} has type {array.type}, not a time",
                str(array.type),
                self.column,
            )
        return self.decided

    def settle(self) -> None:
        """After the last batch looked at: refuse a date order nothing told."""
        if not self.decided and self._pending is not None:
            cell = self._pending
            raise ReadError(
                "bad-time",
                f"dates such as {cell!r} may be day first or month first and no day above 12 "
                "tells which: pass --dayfirst or --monthfirst, or give the format with "
                "--time-format (e.g. '%d/%m/%Y %H:%M:%S')",
                cell,
                self.column,
            )

    def _decide(self, how: str, kind: str, description: str, fmt: str | None = None) -> None:
        self.how, self.kind, self.description, self.fmt = how, kind, description, fmt

    def _learn_numbers(self, values: np.ndarray) -> None:
        finite = values[np.isfinite(values)]
        if not finite.size:
            return
        median = float(np.percentile(finite, 50, method="lower"))  # a value of the log
        if self.options.unit == "ms" and abs(median) < EPOCH_THRESHOLD * 1e3:
            self.scale = 1e3
            self._decide("number", "seconds", "milliseconds from the start")
            return
        with np.errstate(over="ignore", invalid="ignore"):
            steps = np.diff(finite)
        steps = steps[np.isfinite(steps) & (steps > 0)]
        if (
            EXCEL_RANGE[0] <= median < EXCEL_RANGE[1]
            and steps.size
            and np.percentile(steps, 50, method="lower") < EXCEL_STEP_DAYS
        ):
            self.excel = True
            self._decide("number", "timestamp", "Excel serial days")
            return
        if median < EPOCH_THRESHOLD:
            self._decide("number", "seconds", "seconds from the start")
            return
        for name, per_second in EPOCH_UNITS.items():
            if TIME_RANGE[0] <= median / per_second < TIME_RANGE[1]:
                self.scale = per_second
                self._decide("number", "timestamp", f"epoch {name}")
                return
        raise ReadError(
            "bad-time",
            f"times such as {finite[0]:.15g} are before 1990 or after 2100 read as epoch "
            "seconds, milliseconds, microseconds or nanoseconds",
            f"{finite[0]:.15g}",
            self.column,
        )

    def _learn_text(self, trimmed: pa.Array) -> None:
        usable = ~blank_cells(trimmed)
        if not usable.any():
            return
        cells = trimmed.filter(pa.array(usable))
        first = cells[0].as_py()
        if self.options.time_format is not None:
            self._learn_format(cells, self.options.time_format)
            return
        readable = decimal_point(cells) if self.options.decimal == "," else cells
        masks = {
            "number": _match(readable, NUMBER),
            "iso": _match(cells, ISO),
            "dmy": _match(cells, DMY),
            "ymd": _match(cells, YMD),
        }
        # the format most cells are in; on a tie, the first cell's
        best = max(masks, key=lambda k: (masks[k].sum(), bool(masks[k][0])))
        if not masks[best].any():
            raise ReadError(
                "bad-time",
                f"times such as {first!r} are in no format haulcli knows: give it with "
                "--time-format (e.g. --time-format '%d-%b-%Y %H:%M:%S')",
                first,
                self.column,
            )
        if best == "number":
            values = pc.cast(pc.if_else(pa.array(_match(readable, NUMBER)), readable, None),
                             pa.float64())  # fmt: skip
            self._learn_numbers(np.asarray(values.to_numpy(zero_copy_only=False), float))
        elif best == "iso":
            self._decide("iso", "timestamp", "ISO 8601")
        elif best == "ymd":
            sample = cells.filter(pa.array(_match(cells, YMD)))[0].as_py()
            sep = re.match(r"\d{4}([./-])", sample).group(1)
            self._decide_format(f"%Y{sep}%m{sep}%d" + _clock_format(sample))
        else:
            self._learn_order(cells.filter(pa.array(_match(cells, DMY))))

    def _learn_order(self, cells: pa.Array) -> None:
        """Day first or month first: the option, a part above 12, or dots (day first)."""
        parts = pc.extract_regex(cells, r"^(?P<a>\d{1,2})(?P<sep>[./-])(?P<b>\d{1,2})")
        a = np.asarray(pc.cast(pc.struct_field(parts, "a"), pa.int64()), int)
        b = np.asarray(pc.cast(pc.struct_field(parts, "b"), pa.int64()), int)
        sample = cells[0].as_py()
        sep = pc.struct_field(parts, "sep")[0].as_py()
        dayfirst = self.options.dayfirst
        if dayfirst is None:
            days_first = int(((a > 12) & (a <= 31) & (b <= 12)).sum())
            months_first = int(((b > 12) & (b <= 31) & (a <= 12)).sum())
            if days_first or months_first:  # the cells that tell; the others cost their lines
                dayfirst = days_first >= months_first
            elif sep == ".":
                dayfirst = True  # dotted dates are written day first
            else:
                self._pending = self._pending or sample
                return
        year = "%Y" if re.match(r"^\d{1,2}[./-]\d{1,2}[./-]\d{4}", sample) else "%y"
        order = f"%d{sep}%m{sep}" if dayfirst else f"%m{sep}%d{sep}"
        self._decide_format(order + year + _clock_format(sample))

    def _decide_format(self, fmt: str) -> None:
        self._decide("strftime", "timestamp", repr(fmt), fmt)

    def _learn_format(self, cells: pa.Array, fmt: str) -> None:
        parsed = self._strptime(cells, fmt)
        if parsed.isna().all():
            raise ReadError(
                "bad-time",
                f"no time matches --time-format {fmt!r} (the first is {cells[0].as_py()!r})",
                cells[0].as_py(),
                self.column,
            )
        self._decide_format(fmt)

    # -- reading -------------------------------------------------------------------

    def __call__(self, array: pa.Array, rows: np.ndarray) -> Times:
        """A batch's times converted the way the log writes them; bad cells reported."""
        n = len(array)
        if not self.decided:
            self.learn(array)
        if not self.decided:  # nothing usable yet: every cell is blank
            self._report(np.ones(n, bool), rows, array, "a blank time")
            return Times(pa.array(np.zeros(n)), np.zeros(n), np.zeros(n, bool), None)
        text = None
        if _temporal(array):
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
        if self.how == "number":
            if text is None:
                values = floats(array)
            else:
                readable = decimal_point(text) if self.options.decimal == "," else text
                number = pa.array(_match(readable, NUMBER))
                values = pc.cast(pc.if_else(number, readable, None), pa.float64())
                values = values.to_numpy(zero_copy_only=False)
            values = np.asarray(values, float)
            with np.errstate(over="ignore"):  # a huge number is an infinite time: unreadable
                if self.excel:
                    return (values - EXCEL_UNIX_DAY) * 86_400.0, np.ones(len(values), bool)
                return values / self.scale, None
        if text is None:  # numbers in a log of text times
            return np.full(len(array), np.nan), None
        if self.how in ("iso", "native"):  # text among typed times: as a workbook writes them
            return self._iso(text)
        parsed = self._strptime(text, self.fmt)
        if parsed.dt.tz is not None:
            return _epoch(parsed), None
        return _epoch(parsed), np.ones(len(text), bool)

    def _iso(self, text: pa.Array) -> tuple[np.ndarray, np.ndarray]:
        zoned = _match(text, _ZONED)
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

    def _strptime(self, text: pa.Array, fmt: str) -> pd.Series:
        cells = pd.Series(_normalise(text).to_numpy(zero_copy_only=False), dtype=object)
        zoned = "%z" in fmt or "%Z" in fmt
        return pd.to_datetime(cells, format=fmt, errors="coerce", utc=zoned)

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
