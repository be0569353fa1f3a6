"""Readers: CSV, Parquet or a workbook, wide or long layout, into one canonical form.

Whatever the export looks like, a reader yields :class:`Chunk` objects: the time as read,
the time in seconds, the source row, the four strut pressures in kPa and the optional
channels (ground speed km/h, payload t, cycle). Parquet is read in record batches and CSV
with pyarrow's streaming reader, so memory stays bounded for a wide log of any length.
Every problem met on the way is added to a :class:`~haulcli.io.validation.Problems`;
a bad cell costs only its sample (or, in the time column, its line), and nothing raises
for bad data except a log that cannot be read at all.

The parts, each with one job: :mod:`~haulcli.io.source` reads the file (and
:mod:`~haulcli.io.workbook` a workbook), :mod:`~haulcli.io.plan` names each column's
channel and unit, :mod:`~haulcli.io.convert` turns cells into numbers,
:mod:`~haulcli.io.times` reads the times, :mod:`~haulcli.io.pivot` pivots the long
layout and :mod:`~haulcli.io.rate` reduces a fast log to 1 Hz. :class:`LogReader` runs
them in order.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import NoReturn

import numpy as np
import pandas as pd
import pyarrow as pa

from haulcli.errors import HaulError, UsageError
from haulcli.io import convert, plan, rate
from haulcli.io.chunk import TIME_TYPE, Chunk, select
from haulcli.io.columns import CHANNEL_KIND, OPTIONAL_CHANNELS, UNITS
from haulcli.io.pivot import LongFields, complete_seconds, pivot
from haulcli.io.plan import parse_column_map
from haulcli.io.source import Source
from haulcli.io.times import TimeOptions, TimeReader, check_time_format, zone
from haulcli.io.validation import Problems, ReadError
from haulcli.profiles import POSITIONS

__all__ = ["TIME_TYPE", "Chunk", "LogReader", "parse_column_map"]

#: Rows per chunk for Parquet; CSV blocks of this many bytes hold about as many rows.
BATCH_ROWS = 1 << 16
CSV_BLOCK_BYTES = 1 << 22
#: Batches looked at to decide how times are written (while no cell tells, such as a
#: day-month order no day above 12 settles) before the reading is refused.
LOOKAHEAD_BATCHES = 16


def _scaled(values: np.ndarray, factor: float) -> np.ndarray:
    """Values in another unit; a huge one becomes an infinite one, silently."""
    with np.errstate(over="ignore"):
        return values * factor


def check_resample(method: str | None) -> None:
    if method is not None and method not in rate.RESAMPLE_METHODS:
        raise UsageError(f"--resample {method!r}: expected {', '.join(rate.RESAMPLE_METHODS)}")


class LogReader:
    """One log file, opened: its layout, columns and units, time kind and channels.

    Opening reads the header and converts the first batch (more only while no time in
    them is usable; a long log is read whole first), so :attr:`time_kind`,
    :attr:`channels` and :attr:`rate_hz` are known before :meth:`chunks` is called.
    Problems met in those batches are recorded at once; one that stops the reading is
    raised by :meth:`chunks`, where the reading would have met it.

    Parameters
    ----------
    path : str
        A CSV, Parquet or workbook file, or ``-`` for CSV on standard input.
    problems : Problems
        Where problems are recorded.
    units : str or list, optional
        ``--units``: a pressure unit for columns whose header states none (kpa, psi, bar,
        mpa), or values such as ``speed=mph``, ``payload=tons``.
    column_map : dict, optional
        Channel to exact column name, for headers the aliases do not know.
    machine : str, optional
        In a long export holding several machines, the one to read.
    timezone, time_format, dayfirst : optional
        How to read times (see :class:`~haulcli.io.times.TimeOptions`).
    resample : str, optional
        ``mean``, ``max`` or ``last``: how a log faster than 1 Hz becomes 1 Hz.
    delimiter, decimal : str, optional
        Force the CSV delimiter and decimal mark (else sniffed).
    sheet : str, optional
        In a workbook, the one sheet to read.

    Raises
    ------
    UsageError
        An option that is wrong whatever the log (an unknown unit, time zone ...).
    HaulError
        The file is missing, not readable as a log, or has no usable columns. The same
        problems are also in ``problems``.
    """

    def __init__(
        self,
        path,
        problems: Problems,
        units=None,
        column_map=None,
        machine=None,
        *,
        timezone: str | None = None,
        time_format: str | None = None,
        dayfirst: bool | None = None,
        resample: str | None = None,
        delimiter: str | None = None,
        decimal: str | None = None,
        sheet: str | None = None,
    ):
        self.name = str(path)
        self.problems = problems
        options = plan.unit_options(units)
        zone(timezone)
        check_time_format(time_format)
        check_resample(resample)
        self._source: Source | None = None
        self._finished = False
        try:
            self._source = Source(path, delimiter, decimal, sheet)
            self.plan = plan.resolve(self._source.headers, column_map, options)
        except ReadError as exc:
            if self._source is not None:
                self._source.close()
            self._source = None
            self._fail(exc)
        self.format = self._source.format
        self.headers = self._source.headers
        self.layout = self.plan.layout
        self.columns: dict[str, str] = dict(self.plan.columns)
        self.units: dict[str, str] = dict(self.plan.units)
        """Position to pressure unit (a long log's as its fields are met)."""
        self.channel_units: dict[str, str] = dict(self.plan.channel_units)
        """Speed and payload to their unit, where the log has them."""
        self.ignored: list[str] = list(self.plan.ignored)
        self.missing: list[str] = list(self.plan.missing)
        """Positions the log has no column for: read as blank, analysed without."""
        self.time_kind: str | None = None
        """``timestamp`` or ``seconds`` from opening on; None when no time is usable."""
        self.rate_hz: float | None = None
        """The log's sample rate as read (before any ``--resample``); None: too short."""
        self.resample = resample
        self.rows_read = 0
        time_options = TimeOptions(
            timezone, time_format, dayfirst, self._source.decimal, self.plan.time_unit
        )
        self._timer = TimeReader(self.columns["time"], time_options, problems)
        self._long = None
        if self.layout == "long":
            self._long = LongFields(self.columns, machine, options, self.units, self.channel_units)
        self._warned_text: set[str] = set()
        self._report_missing()
        self._converted = self._convert()
        self._error: HaulError | None = None
        self._ahead = self._peek()
        self._rate()

    def _fail(self, error: ReadError) -> NoReturn:
        self.problems.add(error.kind, error.message, column=error.column, value=error.value)
        self._finish_source()
        raise HaulError(f"{self.name}: {error.message}")

    def _finish_source(self) -> None:
        """Rows renumbered as report rows (once), skipped lines reported."""
        if self._source is not None and not self._finished:
            self._finished = True
            self._source.finish(self.problems)

    def _report_missing(self) -> None:
        for position in self.missing:
            self.problems.add(
                "missing-strut",
                f"no {position} column: the log is analysed without {position} (name a column "
                f"for it with --map {position}=COLUMN)",
                column=position,
            )

    @property
    def channels(self) -> list[str]:
        """The optional channels (speed, payload, cycle) this log has."""
        if self._long is None:
            return list(self.plan.channels)
        return [c for c in OPTIONAL_CHANNELS if c in self._long.optional]

    @property
    def has_speed(self) -> bool:
        """The log has a ground-speed channel."""
        return "speed" in self.channels

    # -- reading -------------------------------------------------------------------

    def chunks(self) -> Iterator[Chunk]:
        """The log as canonical chunks, in file order (the file is read once)."""
        stream = self._pieces()
        if self._long is not None:
            stream = self._pivoted(stream)
        step = None if self.rate_hz is None else 1.0 / self.rate_hz
        if self.resample and step is not None and step < rate.FAST_STEP_S:
            stream = rate.resample(stream, self.resample)
        usable = 0
        for chunk in stream:
            if len(chunk):
                usable += len(chunk)
                yield chunk
        skipped = self._source.skipped.count
        if self.rows_read == 0 and skipped:
            self._fail(
                ReadError(
                    "empty",
                    f"every data line ({skipped}) has another number of fields than the "
                    f"header's {len(self.headers)}: another delimiter? (see --delimiter)",
                )
            )
        if self.rows_read == 0:
            self._fail(ReadError("empty", "the file holds a header but no data rows"))
        if self.time_kind is None or not usable:
            self._fail(
                ReadError(
                    "bad-time",
                    f"no line has a usable time in column {self.columns['time']!r}",
                    column=self.columns["time"],
                )
            )
        self._finish_source()

    def _peek(self) -> list:
        """Convert batches until the time kind is known: normally the first alone."""
        ahead = []
        try:
            for piece in self._converted:
                ahead.append(piece)
                if self.time_kind is not None:
                    break
        except HaulError as exc:
            self._error = exc  # recorded; raised when chunks() reaches it
        return ahead

    def _rate(self) -> None:
        """The sample rate from the first pieces read."""
        if not self._ahead:
            return
        if self._long is None:
            seconds = np.concatenate([c.seconds for c in self._ahead])
        else:
            seconds = np.concatenate([f["seconds"].to_numpy() for f in self._ahead])
        step = rate.typical_step(seconds)
        if step is not None and step > 0:
            self.rate_hz = float(f"{1.0 / step:.4g}")

    def _pieces(self) -> Iterator:
        while self._ahead:
            yield self._ahead.pop(0)
        if self._error is not None:
            raise self._error
        yield from self._converted

    def _raw(self) -> Iterator[tuple]:
        """(batch, rows, channels) as read: rows numbered, a long log's rows selected."""
        batches = self._source.batches(self.plan.read, BATCH_ROWS, CSV_BLOCK_BYTES)
        items = []
        for batch in batches:
            rows = np.arange(self.rows_read, self.rows_read + batch.num_rows)
            self.rows_read += batch.num_rows
            if self._long is None:
                yield batch, rows, None
            else:
                items.append(self._long.select(batch, rows))
        if self._long is not None:  # read whole: every field is known before converting
            self.missing = self._long.check() if self.rows_read else []
            self._report_missing()
            met = set(self._long.fields.values()) & set(OPTIONAL_CHANNELS)
            self._long.optional.update(met)
            yield from items

    def _convert(self) -> Iterator:
        """Each batch converted: a chunk (wide layout) or a sample frame (long)."""
        try:
            raw = self._raw()
            ahead = []
            for item in raw:
                ahead.append(item)
                if self._timer.learn(self._time_array(item[0])):
                    break
                if len(ahead) >= LOOKAHEAD_BATCHES:
                    break
            self._timer.settle()
            for item in itertools.chain(ahead, raw):
                yield self._wide(*item[:2]) if self._long is None else self._frame(*item)
        except ReadError as exc:
            self._fail(exc)

    def _time_array(self, batch: pa.RecordBatch) -> pa.Array:
        time = batch.column(self.columns["time"])
        if "date" in self.columns and self._long is None:
            time = convert.join_date(batch.column(self.columns["date"]), time)
        return time

    def _times(self, batch: pa.RecordBatch, rows: np.ndarray):
        times = self._timer(self._time_array(batch), rows)
        if times.kind is not None:
            self.time_kind = times.kind
        return times

    def _numbers(self, batch: pa.RecordBatch, rows: np.ndarray, channel: str):
        column = self.columns[channel]
        array = batch.column(column)
        if self.format == "parquet" and column not in self._warned_text:
            self._warned_text.add(column)
            if convert.is_text(array) or pa.types.is_dictionary(array.type):
                self.problems.add(
                    "text-column",
                    f"{column} holds numbers stored as text; read as numbers",
                    column=column,
                    value=str(array.type),
                )
        return convert.numbers(array, rows, column, self.problems, self._source.decimal)

    def _wide(self, batch: pa.RecordBatch, rows: np.ndarray) -> Chunk:
        times = self._times(batch, rows)
        pressure, text = {}, {}
        for position in POSITIONS:
            if position in self.missing:
                pressure[position] = np.full(batch.num_rows, np.nan)
                text[position] = np.zeros(batch.num_rows, bool)
                continue
            values, text[position] = self._numbers(batch, rows, position)
            pressure[position] = _scaled(values, UNITS["pressure"][self.units[position]])
        optional = {}
        for channel in self.plan.channels:
            values = self._numbers(batch, rows, channel)[0]
            unit = self.channel_units.get(channel)
            optional[channel] = _scaled(values, UNITS[CHANNEL_KIND[channel]][unit] if unit else 1)
        absent = frozenset(self.missing)
        chunk = Chunk(times.time, times.seconds, rows, pressure, text, optional, absent)
        return select(chunk, times.good)

    def _frame(self, batch: pa.RecordBatch, rows: np.ndarray, channels) -> pd.DataFrame:
        times = self._times(batch, rows)
        values, text = self._numbers(batch, rows, "value")
        return self._long.frame(channels, times.seconds, values, text, rows, times.good)

    def _pivoted(self, frames) -> Iterator[Chunk]:
        time_column = self.columns["time"]
        for frame in complete_seconds(frames):
            yield pivot(
                frame, self.time_kind, self._long.optional, self.problems, time_column,
                self.missing,
            )  # fmt: skip

    # -- afterwards ------------------------------------------------------------------

    def line(self, row: int) -> int:
        """The report row for a 0-based data row: a CSV line number, a sheet row or a
        1-based Parquet row."""
        return self._source.line(row)

    def close(self) -> None:
        self._converted.close()
        self._source.close()
