"""Readers: CSV, Parquet or a workbook, wide or long layout, into one canonical form.

Whatever the export looks like, a reader yields :class:`Chunk` objects: the time as read,
the time in seconds, the source row, the four strut pressures in kPa and the optional
channels (ground speed km/h, payload t, cycle). Parquet is read in record batches and CSV
with pyarrow's streaming reader, so memory stays bounded for a wide log of any length.
Every problem met on the way is added to a :class:`~haulcli.io.validation.Problems`;
a bad cell costs only its sample (or, in the time column, its line), and nothing raises
for bad data except a log that cannot be read at all.

The parts, each with one job: :mod:`~haulcli.io.source` opens the file in its format
(:mod:`~haulcli.io.formats`: CSV, Parquet, a workbook), :mod:`~haulcli.io.plan` names each column's
channel and unit, :mod:`~haulcli.io.convert` turns cells into numbers,
:mod:`~haulcli.io.times` reads the times, :mod:`~haulcli.io.canonical` converts each
batch, :mod:`~haulcli.io.pivot` pivots the long layout and :mod:`~haulcli.io.rate`
reduces a fast log to 1 Hz. :class:`LogReader` runs them in order.
"""

from __future__ import annotations

import itertools
from collections.abc import Generator, Iterator
from typing import NoReturn

import numpy as np
import pandas as pd
import pyarrow as pa

from haulcli.errors import HaulError, UsageError
from haulcli.io import plan, rate
from haulcli.io.canonical import BatchConverter
from haulcli.io.chunk import TIME_TYPE, Chunk
from haulcli.io.columns import OPTIONAL_CHANNELS
from haulcli.io.formats.base import BATCH_ROWS, CSV_BLOCK_BYTES
from haulcli.io.pivot import LongFields, complete_seconds, pivot
from haulcli.io.plan import parse_column_map
from haulcli.io.source import Source
from haulcli.io.times import TimeOptions, check_time_format, zone
from haulcli.io.trend import TrendExport
from haulcli.io.validation import Problems, ReadError

__all__ = ["BATCH_ROWS", "CSV_BLOCK_BYTES", "TIME_TYPE", "Chunk", "LogReader", "parse_column_map"]

#: The share of a log's first steps that step back for it to be read as a newest-first
#: export (sorted, with a warning) rather than a forward log whose clock stepped back.
NEWEST_FIRST = 0.9


def check_resample(method: str | None) -> None:
    if method is not None and method not in rate.RESAMPLE_METHODS:
        raise UsageError(
            f"resample {method!r}: expected {', '.join(rate.RESAMPLE_METHODS)}", field="resample"
        )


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
    skip_rows : int, optional
        Lines (sheet rows) above the header (``--skip-rows``); else the header is found
        below any preamble.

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
        skip_rows: int | None = None,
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
            self._source, self.plan = _open(
                path, column_map, options, delimiter, decimal, sheet, skip_rows
            )
        except ReadError as exc:
            self._fail(exc)
        self.format = self._source.format
        self.headers = self._source.headers
        self.layout = self.plan.layout
        self.columns: dict[str, str] = dict(self.plan.columns)
        self.units: dict[str, str] = plan.UnitMap(self.plan.units, self.plan.unit_sources)
        """Position to pressure unit (a long log's as its fields are met), with where each
        came from (``.sources``: header, option or default)."""
        self.channel_units: dict[str, str] = dict(self.plan.channel_units)
        """Speed and payload to their unit, where the log has them."""
        self.ignored: list[str] = list(self.plan.ignored)
        self.missing: list[str] = list(self.plan.missing)
        """Positions the log has no column for: read as blank, analysed without."""
        self.rate_hz: float | None = None
        """The log's sample rate as read (before any ``--resample``); None: too short."""
        self.resample = resample
        self.rows_read = 0
        time_options = TimeOptions(
            timezone, time_format, dayfirst, self._source.decimal, self.plan.time_unit
        )
        self._long: LongFields | None = None
        if self.layout == "long":
            self._long = LongFields(self.columns, machine, options, self.units, self.channel_units)
        self._batches = BatchConverter(
            self.plan, self.units, self.channel_units, time_options, problems,
            self.format, self._source.decimal, self.missing, self._long,
        )  # fmt: skip
        _report_missing(self.problems, self.missing)
        self._converted = self._convert()
        self._error: HaulError | None = None
        self._ahead = self._peek()
        if self._error is None and _newest_first(self._ahead, self._long is not None):
            _read_oldest_first(self)
        self.rate_hz = _rate_of(self._ahead, self._long is not None)

    def _fail(self, error: ReadError) -> NoReturn:
        self.problems.add(error.kind, error.message, column=error.column, value=error.value)
        self._finish_source()
        raise HaulError(f"{self.name}: {error.message}")

    def _finish_source(self) -> None:
        """Rows renumbered as report rows (once), skipped lines reported."""
        if self._source is not None and not self._finished:
            self._finished = True
            self._source.finish(self.problems)

    @property
    def channels(self) -> list[str]:
        """The optional channels (speed, payload, cycle) this log has."""
        if self._long is None:
            return list(self.plan.channels)
        return [c for c in OPTIONAL_CHANNELS if c in self._long.optional]

    @property
    def time_kind(self) -> str | None:
        """``timestamp`` or ``seconds`` from opening on; None when no time is usable."""
        return self._batches.time_kind

    @property
    def has_speed(self) -> bool:
        """The log has a ground-speed channel."""
        return "speed" in self.channels

    # -- reading -------------------------------------------------------------------

    def chunks(self) -> Iterator[Chunk]:
        """The log as canonical chunks, in file order (the file is read once)."""
        stream = self._pieces()
        if self._long is not None:
            stream = _pivoted(self, stream)
        step = None if self.rate_hz is None else 1.0 / self.rate_hz
        if self.resample and step is not None and step < rate.FAST_STEP_S:
            stream = rate.resample(stream, self.resample)
        usable, held = 0, None
        for chunk in stream:  # each held until the next is read: its ``following``
            if len(chunk):
                usable += len(chunk)
                if held is not None:
                    held.following = chunk
                    yield held
                held = chunk
        if held is not None:
            yield held
        error = _ending_error(self, usable)
        if error is not None:
            self._fail(error)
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

    def _pieces(self) -> Iterator:
        while self._ahead:
            yield self._ahead.pop(0)
        if self._error is not None:
            raise self._error
        yield from self._converted

    def _raw(self) -> Iterator[tuple]:
        """(batch, rows, channels) as read: rows numbered, a long log's rows selected."""
        assert self._source is not None  # open from a successful start on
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
            _report_missing(self.problems, self.missing)
            met = set(OPTIONAL_CHANNELS) & set(self._long.fields.values())
            self._long.optional.update(met)
            yield from items

    def _convert(self) -> Generator:
        """Each batch converted: a chunk (wide layout) or a sample frame (long)."""
        try:
            yield from self._batches.convert(self._raw())
        except ReadError as exc:
            self._fail(exc)

    # -- afterwards ------------------------------------------------------------------

    def line(self, row: int) -> int:
        """The report row for a 0-based data row: a CSV line number, a sheet row or a
        1-based Parquet row."""
        assert self._source is not None  # open from a successful start on
        return self._source.line(row)

    def close(self) -> None:
        self._converted.close()
        assert self._source is not None  # open from a successful start on
        self._source.close()


def _read_oldest_first(reader: LogReader) -> None:
    """A log written newest first, its batches put oldest first (one warning)."""
    time_column = reader.columns["time"]
    if reader._long is None:
        read = _oldest_first(reader._ahead, reader._converted, reader.problems, time_column)
        reader._ahead, reader._error = read
    else:
        frames = _oldest_first_frames(
            reader._ahead, reader._converted, reader.problems, time_column
        )
        reader._ahead, reader._converted = list(itertools.islice(frames, 1)), frames


def _pivoted(reader: LogReader, frames) -> Iterator[Chunk]:
    """A long log's sample frames as chunks, second by second."""
    time_column = reader.columns["time"]
    assert reader._long is not None  # only a long log's frames are pivoted
    for frame in complete_seconds(frames):
        yield pivot(
            frame, reader.time_kind, reader._long.optional, reader.problems, time_column,
            reader.missing,
        )  # fmt: skip


def _open(
    path, column_map, options, delimiter, decimal, sheet, skip_rows
) -> tuple[Source, plan.ColumnPlan]:
    """The log's source and its column plan; a trend export handed on, opened
    (:class:`TrendExport`: intervals, not seconds)."""
    mapped = tuple((column_map or {}).values())
    source = Source(path, delimiter, decimal, sheet, skip_rows, mapped)
    if source.trend:
        raise TrendExport(source)
    try:
        return source, _resolve(source, column_map, options)
    except ReadError:
        source.close()
        raise


def _resolve(source: Source, column_map, options) -> plan.ColumnPlan:
    """The source's column plan; a workbook's refusal names its sheets and ``--sheet``."""
    try:
        return plan.resolve(source.headers, column_map, options, source.header_units)
    except ReadError as exc:
        if source.format != "xlsx" or exc.kind != "missing-column":
            raise
        book = source.workbook
        where = "no sheet holds a" if len(book.names) > 1 else f"sheet {book.names[0]!r} holds no"
        raise ReadError(
            exc.kind,
            f"{where} log (a time column and strut pressures); the workbook's sheets: "
            f"{book.describe()}: pick the log's with --sheet NAME, or name its columns "
            "with --map CHANNEL=COLUMN",
            exc.value,
            exc.column,
        ) from None


def _report_missing(problems: Problems, missing: list[str]) -> None:
    for position in missing:
        problems.add(
            "missing-strut",
            f"no {position} column: the log is analysed without {position} (name a column "
            f"for it with --map {position}=COLUMN)",
            column=position,
        )


def _seconds_of(pieces: list, long: bool) -> np.ndarray:
    """The seconds of the first pieces read (chunks, or a long log's sample frames)."""
    if not pieces:
        return np.empty(0)
    if long:
        return np.concatenate([f["seconds"].to_numpy(dtype=float) for f in pieces])
    return np.concatenate([c.seconds for c in pieces])


def _newest_first(pieces: list, long: bool = False) -> bool:
    """Whether a log's first chunks (a long log's sample frames) run newest first: at
    least :data:`NEWEST_FIRST` of the steps between their distinct times step back (a
    clock correction in a log read forward is a few steps; it stays the screen's
    ``time-backwards``)."""
    seconds = _seconds_of(pieces, long)
    steps = np.diff(seconds[np.isfinite(seconds)])
    steps = steps[steps != 0]
    return steps.size >= 2 and np.count_nonzero(steps < 0) >= NEWEST_FIRST * steps.size


def _oldest_first(ahead: list, rest, problems: Problems, column: str):
    """A newest-first export read whole (the chunks ``ahead``, then the ``rest``) and
    sorted by time (stably: repeats keep their order), with a warning saying so; its
    rows keep their lines' numbers. Returns ([the sorted chunk], the error that stopped
    the reading or None: raised when the chunks reach it)."""
    pieces, error = [c for c in ahead if len(c)], None
    try:
        pieces += [c for c in rest if len(c)]
    except HaulError as exc:
        error = exc
    whole = pieces[0]
    for piece in pieces[1:]:
        whole = rate.concat(whole, piece)
    order = np.argsort(whole.seconds, kind="stable")
    problems.add(
        "newest-first",
        f"the log runs newest first ({len(order)} rows, each before the one above it): "
        "read sorted by time, oldest first",
        column=column,
    )
    return [_in_order(whole, order)], error


def _oldest_first_frames(ahead: list, rest, problems: Problems, column: str) -> Generator:
    """A newest-first long export's sample frames (the frames ``ahead``, then the
    ``rest``), oldest first: sorted by time, and at one time in their lines' order (as a
    stable sort of the whole file would give), with a warning saying so; then the error
    that stopped the reading, if any.

    A long log is held whole as it is read (every field must be known before its first
    second is pivoted), so its frames are all converted first. Where the export is
    newest first batch after batch (no batch reaches a time later than the one before
    it: each export's own order), each batch is sorted alone and the batches are handed
    on last first, so no second copy of the whole log is made; otherwise they are joined
    and sorted at once."""
    frames, error = [f for f in ahead if len(f)], None
    try:
        frames += [f for f in rest if len(f)]
    except HaulError as exc:
        error = exc
    rows = sum(len(f) for f in frames)
    if frames:
        problems.add(
            "newest-first",
            f"the long log runs newest first ({rows} samples, each before the one above "
            "it): read sorted by time, oldest first",
            column=column,
        )
    lows = [float(f["seconds"].min()) for f in frames]
    highs = [float(f["seconds"].max()) for f in frames]
    if any(highs[k + 1] > lows[k] for k in range(len(frames) - 1)):
        frames = [pd.concat(frames, ignore_index=True)] if frames else []
    carry = None
    while frames:
        frame = frames.pop()
        if carry is not None:  # the second a batch boundary split: its earlier lines first
            frame = pd.concat([frame, carry], ignore_index=True)
        frame = frame.sort_values(["seconds", "row"], kind="stable", ignore_index=True)
        last = (frame["seconds"] == frame["seconds"].iloc[-1]).to_numpy()
        carry, frame = (frame[last], frame[~last]) if frames else (None, frame)
        if len(frame):
            yield frame
    if error is not None:
        raise error


def _in_order(chunk: Chunk, order: np.ndarray) -> Chunk:
    """The rows of ``chunk`` in ``order`` (indices)."""
    return Chunk(
        chunk.time.take(pa.array(order)),
        chunk.seconds[order],
        chunk.row[order],
        {p: v[order] for p, v in chunk.pressure.items()},
        {p: v[order] for p, v in chunk.text.items()},
        {c: v[order] for c, v in chunk.optional.items()},
        chunk.absent,
    )


def _rate_of(pieces: list, long: bool) -> float | None:
    """The sample rate of the first pieces read (chunks, or a long log's frames). [Hz]"""
    if not pieces:
        return None
    if long:
        seconds = np.concatenate([f["seconds"].to_numpy() for f in pieces])
    else:
        seconds = np.concatenate([c.seconds for c in pieces])
    step = rate.typical_step(seconds)
    return float(f"{1.0 / step:.4g}") if step is not None and step > 0 else None


def _ending_error(reader: LogReader, usable: int) -> ReadError | None:
    """What stops a log once read whole (``usable`` rows with a usable time), if
    anything: no data rows, every line of another width, no usable time."""
    assert reader._source is not None  # open from a successful start on
    skipped = reader._source.skipped.count
    if reader.rows_read == 0 and skipped:
        return ReadError(
            "empty",
            f"every data line ({skipped}) has another number of fields than the "
            f"header's {len(reader.headers)}: another delimiter? (see --delimiter)",
        )
    if reader.rows_read == 0:
        return ReadError("empty", "the file holds a header but no data rows")
    if reader.time_kind is None or not usable:
        time = reader.columns["time"]
        return ReadError("bad-time", f"no line has a usable time in column {time!r}", column=time)
    return None
