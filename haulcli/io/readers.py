"""Readers: CSV or Parquet, wide or long layout, into one canonical chunked form.

Whatever the export looks like, a reader yields :class:`Chunk` objects: the time as read,
the time in seconds, the source row, the four strut pressures in kPa and the optional
channels (ground speed km/h, payload t, cycle). Parquet is read in record batches and CSV
with pyarrow's streaming reader, so memory stays bounded for a wide log of any length.
Every problem met on the way is added to a :class:`~haulcli.io.validation.Problems`;
nothing raises for bad data except a file that cannot be read at all.

The parts, each with one job: :mod:`~haulcli.io.source` reads the file,
:mod:`~haulcli.io.plan` names each column's channel and unit, :mod:`~haulcli.io.convert`
turns cells into numbers and times, :mod:`~haulcli.io.pivot` pivots the long layout.
:class:`LogReader` runs them in order.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import NoReturn

import numpy as np
import pandas as pd
import pyarrow as pa

from haulcli.errors import HaulError
from haulcli.io import convert, plan
from haulcli.io.chunk import TIME_TYPE, Chunk, select
from haulcli.io.columns import OPTIONAL_CHANNELS, PRESSURE_UNITS
from haulcli.io.pivot import LongFields, complete_seconds, pivot
from haulcli.io.plan import parse_column_map
from haulcli.io.source import Source
from haulcli.io.validation import Problems, ReadError
from haulcli.profiles import POSITIONS

__all__ = ["TIME_TYPE", "Chunk", "LogReader", "parse_column_map"]

#: Rows per chunk for Parquet; CSV blocks of this many bytes hold about as many rows.
BATCH_ROWS = 1 << 16
CSV_BLOCK_BYTES = 1 << 22


class LogReader:
    """One log file, opened: its layout, columns and units, time kind and channels.

    Opening reads the header and converts the first batch (more only while no time in
    them is usable; a long log is read whole first), so :attr:`time_kind` and
    :attr:`channels` are known before :meth:`chunks` is called. Problems met in those
    batches are recorded at once; one that stops the reading is raised by :meth:`chunks`,
    where the reading would have met it.

    Parameters
    ----------
    path : str
        A CSV or Parquet file, or ``-`` for CSV on standard input.
    problems : Problems
        Where problems are recorded.
    units : str, optional
        Pressure unit for columns whose header states none: kpa, psi, bar or mpa.
    column_map : dict, optional
        Channel to exact column name, for headers the aliases do not know.
    machine : str, optional
        In a long export holding several machines, the one to read.

    Raises
    ------
    HaulError
        The file is missing, not readable as CSV or Parquet, or has no usable columns.
        The same problems are also in ``problems``.
    """

    def __init__(self, path, problems: Problems, units=None, column_map=None, machine=None):
        self.name = str(path)
        self.problems = problems
        option = plan.units_option(units)
        self._source: Source | None = None
        try:
            self._source = Source(path)
            self.plan = plan.resolve(self._source.headers, column_map, option)
        except ReadError as exc:
            if self._source is not None:
                self._source.close()
            self._fail(exc)
        self.format = self._source.format
        self.headers = self._source.headers
        self.layout = self.plan.layout
        self.columns: dict[str, str] = dict(self.plan.columns)
        self.units: dict[str, str] = dict(self.plan.units)
        self.ignored: list[str] = list(self.plan.ignored)
        self.time_kind: str | None = None
        """``timestamp`` or ``seconds`` from opening on; None when no time is usable."""
        self.rows_read = 0
        self._long = None
        if self.layout == "long":
            self._long = LongFields(self.columns, machine, option, self.units)
        self._converted = self._convert()
        self._error: HaulError | None = None
        self._ahead = self._peek()

    def _fail(self, error: ReadError) -> NoReturn:
        self.problems.add(error.kind, error.message)
        raise HaulError(f"{self.name}: {error.message}")

    @property
    def channels(self) -> list[str]:
        """The optional channels (speed, payload, cycle) this log has.

        A long log's are the fields met so far: from opening, those of its first batch;
        every chunk carries every channel known when it is made (NaN where it has none).
        """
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
        pieces = self._pieces()
        for chunk in pieces if self._long is None else self._pivoted(pieces):
            if len(chunk):
                yield chunk
        if self.rows_read == 0:
            self._fail(ReadError("empty", "the file holds a header but no data rows"))
        self._source.finish(self.problems)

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

    def _pieces(self) -> Iterator:
        while self._ahead:
            yield self._ahead.pop(0)
        if self._error is not None:
            raise self._error
        yield from self._converted

    def _convert(self) -> Iterator:
        """Each batch converted: a chunk (wide layout) or a sample frame (long)."""
        try:
            batches = self._source.batches(self.plan.read, BATCH_ROWS, CSV_BLOCK_BYTES)
            if self._long is not None:
                batches = list(batches)  # the long layout is read whole before it is converted
            for batch in batches:
                rows = np.arange(self.rows_read, self.rows_read + batch.num_rows)
                self.rows_read += batch.num_rows
                yield self._wide(batch, rows) if self._long is None else self._frame(batch, rows)
        except ReadError as exc:
            self._fail(exc)

    def _times(self, array: pa.Array, rows: np.ndarray) -> convert.Times:
        times = convert.times(array, rows, self.columns["time"], self.time_kind, self.problems)
        self.time_kind = times.kind
        return times

    def _numbers(self, batch: pa.RecordBatch, rows: np.ndarray, channel: str):
        column = self.columns[channel]
        return convert.numbers(batch.column(column), rows, column, self.problems)

    def _wide(self, batch: pa.RecordBatch, rows: np.ndarray) -> Chunk:
        time = batch.column(self.columns["time"])
        if "date" in self.columns:
            time = convert.join_date(batch.column(self.columns["date"]), time)
        times = self._times(time, rows)
        pressure, text = {}, {}
        for position in POSITIONS:
            values, text[position] = self._numbers(batch, rows, position)
            pressure[position] = values * PRESSURE_UNITS[self.units[position]]
        optional = {c: self._numbers(batch, rows, c)[0] for c in self.plan.channels}
        chunk = Chunk(times.time, times.seconds, rows, pressure, text, optional)
        return select(chunk, times.good)

    def _frame(self, batch: pa.RecordBatch, rows: np.ndarray) -> pd.DataFrame:
        batch, rows, channels = self._long.select(batch, rows)
        times = self._times(batch.column(self.columns["time"]), rows)
        values, text = self._numbers(batch, rows, "value")
        return self._long.frame(channels, times.seconds, values, text, rows, times.good)

    def _pivoted(self, frames) -> Iterator[Chunk]:
        time_column = self.columns["time"]
        for frame in complete_seconds(frames):
            yield pivot(frame, self.time_kind, self._long.optional, self.problems, time_column)
        if self.rows_read:
            try:
                self._long.check()
            except ReadError as exc:
                self._fail(exc)

    # -- afterwards ------------------------------------------------------------------

    def line(self, row: int) -> int:
        """The report row for a 0-based data row: a CSV line number or a 1-based Parquet row."""
        return self._source.line(row)

    def close(self) -> None:
        self._converted.close()
        self._source.close()
