"""How a log writes its times, decided once from its first usable cells.

Typed timestamps and dates; numbers (epoch seconds, milliseconds, microseconds or
nanoseconds told apart by their size, seconds from the start, Excel serial days); text
(ISO 8601, year first, day first or month first, a 12-hour clock, or ``--time-format``).
:class:`TimeForm` learns which, batch after batch while the cells leave it open (dates
whose day is never above 12), and refuses what no form fits with the value shown.
:mod:`haulcli.io.times` then reads every batch that way.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from haulcli.io.convert import NUMBER, as_text, blank_cells, decimal_point, floats
from haulcli.io.convert import is_number as _is_number
from haulcli.io.convert import is_text as _is_text
from haulcli.io.validation import ReadError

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
#: A clock time with its zone at the end: 06:00:00Z, 06:00+02:00.
ZONED = r"\d{2}:\d{2}(:\d{2}([.,]\d+)?)?\s*(Z|[+-]\d{2}(:?\d{2})?)$"
#: Day and month in either order: 04.03.2024 06:00:00, 03/04/2024 6:00:00 AM.
DMY = r"^(\d{1,2})([./-])(\d{1,2})[./-]" + _YEAR + _CLOCK + r"$"
#: Year first, but not ISO: 2024/03/04 06:00:00, 2024-03-04 06:00:00 PM.
YMD = r"^(\d{4})([./-])(\d{1,2})[./-](\d{1,2})" + _CLOCK + r"$"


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


def temporal(array: pa.Array) -> bool:
    return pa.types.is_timestamp(array.type) or pa.types.is_date(array.type)


def match(text: pa.Array, pattern: str) -> np.ndarray:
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


def strptime(text: pa.Array, fmt: str) -> pd.Series:
    """Text times parsed with a strftime format (NaT where a cell does not match)."""
    cells = pd.Series(_normalise(text).to_numpy(zero_copy_only=False), dtype=object)
    zoned = "%z" in fmt or "%Z" in fmt
    return pd.to_datetime(cells, format=fmt, errors="coerce", utc=zoned)


class TimeForm:
    """How one log's time column is written, once decided.

    Parameters
    ----------
    column : str
        The time column's name, for the errors.
    options : TimeOptions
        Format, date order, decimal mark, header unit.
    """

    def __init__(self, column: str, options: TimeOptions):
        self.column, self.options = column, options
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

    @property
    def decided(self) -> bool:
        return self.how is not None

    @property
    def order_untold(self) -> bool:
        """Day-month dates seen, and nothing has told their order (no day above 12)."""
        return not self.decided and self._pending is not None

    # -- deciding ------------------------------------------------------------------

    def learn(self, array: pa.Array) -> bool:
        """Decide how times are written from this batch's cells; True once decided.

        Raises ReadError (``bad-time``) for a column of a type no time is read from, numbers
        no epoch unit puts between 1990 and 2100, text in no known format, or
        ``--time-format`` matching none of the cells.
        """
        if self.decided:
            return True
        if temporal(array):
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
            "number": match(readable, NUMBER),
            "iso": match(cells, ISO),
            "dmy": match(cells, DMY),
            "ymd": match(cells, YMD),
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
            values = pc.cast(pc.if_else(pa.array(match(readable, NUMBER)), readable, None),
                             pa.float64())  # fmt: skip
            self._learn_numbers(np.asarray(values.to_numpy(zero_copy_only=False), float))
        elif best == "iso":
            self._decide("iso", "timestamp", "ISO 8601")
        elif best == "ymd":
            sample = cells.filter(pa.array(match(cells, YMD)))[0].as_py()
            found = re.match(r"\d{4}([./-])", sample)
            assert found is not None  # the cell matches YMD
            sep = found.group(1)
            self._decide_format(f"%Y{sep}%m{sep}%d" + _clock_format(sample))
        else:
            self._learn_order(cells.filter(pa.array(match(cells, DMY))))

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
        parsed = strptime(cells, fmt)
        if parsed.isna().all():
            raise ReadError(
                "bad-time",
                f"no time matches --time-format {fmt!r} (the first is {cells[0].as_py()!r})",
                cells[0].as_py(),
                self.column,
            )
        self._decide_format(fmt)
