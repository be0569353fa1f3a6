"""Whole jobs on one log file: check it, or analyze it into its outputs.

This is where readers, the screen, the pipeline and the writers meet. A job never raises
for bad data: it returns a :class:`LogRun` whose problems say what was wrong. The outputs
of a log are one set: they appear together when the analysis finished, and when the data
stopped it only the summary is written (every earlier output of that log removed), so a
folder never mixes two runs.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

from haulcli import contract
from haulcli.contract import (
    DEFAULT_MAX_GAP,
    LogOutputs,
)
from haulcli.errors import HaulError, UsageError
from haulcli.io.options import ReadOptions
from haulcli.io.trend import TrendExport
from haulcli.io.validation import (
    Problems,
    Screen,
    expected_pressures,
)
from haulcli.io.writers import (
    OutputSet,
    TableWriter,
    failed_set,
)
from haulcli.jobs.checks import check_reference_input
from haulcli.jobs.outputs import analyzed_summary, memory_tables, seconds_metadata, write_tables
from haulcli.jobs.placing import location_kind, log_positions, positions_problems
from haulcli.jobs.reading import input_info, open_log, problem_dicts, quality_of
from haulcli.jobs.trend import check_trend, trend_run
from haulcli.pipeline import Analysis, Options
from haulcli.pipeline.background import threads
from haulcli.profiles import POSITIONS, Truck

#: What writes a run's tables into a set of outputs at the log's paths (none: the data
#: stopped it, only its summary is written).
Tables = Callable[[OutputSet, LogOutputs], None]


@dataclass
class LogRun:
    """What a job found, and wrote or holds: one run of one log, into a folder or in
    memory (:func:`analyze_log`)."""

    file: str
    problems: Problems
    summary: contract.Summary = field(default_factory=contract.Summary)
    outputs: list[Path] = field(default_factory=list)
    """The files written (none for a run in memory until :meth:`write`)."""
    kept: Path | None = None
    """Where the data stopped a re-run: the summary of the last good run, whose whole set
    was left as it was (this run's problems are in ``<stem>.failed.json``)."""
    paths: LogOutputs | None = None
    """Where its outputs are (None: a run in memory not written)."""
    analysis: Analysis | None = None
    """The finished analysis of a log of seconds (its cycles, events and extremes); None
    where the data stopped it, or for a trend export."""
    tables: dict[str, Any] = field(default_factory=dict, repr=False)
    """A run in memory's tables, by the output's suffix (:class:`LogOutputs`):
    ``SECONDS_PARQUET`` (where kept), ``EVENTS``, ``CYCLES_PARQUET``, ``ROAD``,
    ``INTERVALS`` (those the log has)."""
    seconds_format: str = "parquet"
    machine: str | None = None
    _tables: Tables | None = field(default=None, repr=False)

    @property
    def failed(self) -> bool:
        return self.problems.errors > 0

    def write(self, out: Path) -> list[Path]:
        """Write a run in memory into ``out`` as the run into a folder writes it (the
        same set of files, the same bytes), all or none; return the files."""
        paths = LogOutputs.of(self.file, out, self.seconds_format, self.machine)
        with OutputSet() as outputs:
            self._into(outputs, paths)
            outputs.commit()
        return self.outputs

    def _into(self, outputs: OutputSet, paths: LogOutputs) -> None:
        """This run's set into ``outputs`` (its tables, then its summary recording them;
        the data stopped it: the failed summary, beside a last good set or alone)."""
        if self._tables is None:
            self.kept = failed_set(outputs, paths, self.summary)
        else:
            self._tables(outputs, paths)
            self.summary["outputs"] = cast(Any, outputs.records())  # what the set's files are
            outputs.json(paths.summary, self.summary)
            outputs.remove(paths.failed)  # an earlier failed run's record
        self.paths, self.outputs = paths, outputs.targets


class _Stop(Exception):
    """The data stopped the analysis: abandon the outputs being written."""


class _Kept:
    """The per-second pieces of a run in memory, kept as a writer would write them, with
    the per-second table's metadata as it stood when the first was made."""

    def __init__(self, schema, metadata):
        self.schema, self.metadata, self.pieces = schema, metadata, []

    def write(self, table) -> None:
        self.pieces.append(table)

    def table(self):
        import pyarrow as pa

        schema = self.schema.with_metadata(self.metadata) if self.metadata else self.schema
        if not self.pieces:
            return schema.empty_table()
        return pa.concat_tables(self.pieces).replace_schema_metadata(schema.metadata)

    def into(self, outputs: OutputSet, paths: LogOutputs) -> None:
        target = outputs.path(paths.seconds)
        seconds_format, background = paths.seconds_format, threads() > 1  # as the run streams it
        with TableWriter(target, self.schema, seconds_format, self.metadata, background) as writer:
            for piece in self.pieces:
                writer.write(piece)


def check_log(path: str, read: ReadOptions, max_gap: float = DEFAULT_MAX_GAP) -> LogRun:
    """Validate a log alone: every problem, nothing written."""
    problems = Problems(path, strict=read.strict)
    try:
        reader = open_log(path, read, problems)
    except TrendExport as found:  # intervals, not seconds
        problems, summary = check_trend(path, found.source, read)
        return LogRun(path, problems, summary)
    screen = None
    if reader is not None:
        screen = Screen(
            problems, max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches
        )
        try:
            for chunk in reader.chunks():
                screen(chunk)
            screen.finish(reader.units)
        except HaulError:
            pass  # the reader recorded the problem before it stopped
        finally:
            reader.close()
    summary = contract.summary(
        input_info(reader, path), quality_of(problems, screen), problem_dicts(problems)
    )
    return LogRun(path, problems, summary)


def analyze_log(
    path: str,
    out: Path | None,
    truck: Truck,
    options: Options,
    read: ReadOptions,
    seconds_format: str = "parquet",
    progress: Callable[[int], None] | None = None,
    truck_id: str | None = None,
    intervals: bool = True,
) -> LogRun:
    """Analyze one log into the outputs :class:`~haulcli.contract.LogOutputs` names in
    ``out``, or with ``out`` None in memory: the same run, which writes nothing until
    :meth:`LogRun.write` (its tables in ``LogRun.tables``).

    ``truck_id`` is the truck the log is of (a batch's): the one whose fixes it takes
    from a position file of several trucks, where ``read.positions_truck`` names none.

    ``seconds_format`` is the per-second table's format: ``parquet``, ``csv`` or ``none`` (no
    per-second table; events, cycles and summary as usual). Into a folder the table is
    streamed chunk by chunk (memory flat on any length); in memory it is kept.
    ``progress``, if given, is called with the number of rows of each chunk done. A
    trend export is analyzed as intervals (``intervals=False``: refused, raising its
    :class:`~haulcli.io.trend.TrendExport`, for the commands that need seconds).

    When the data stops the analysis (an error-level problem), the last good run's set
    (a summary with ``status`` ``ok``) stays exactly as it was and this run's summary,
    every problem in it, is written beside it as ``<stem>.failed.json`` (``LogRun.kept``
    names the good summary); with no good set, only the summary is written and earlier
    outputs of this log are removed.

    With ``options.reference`` ``log`` the log's first seconds are read once more before
    the analysis, for its own reference pressures (:func:`log_reference`).

    Raises
    ------
    UsageError
        An option that does not fit this log (no speed channel for oil sand without a
        ground mode; ``--reference log`` on stdin or on a log without an empty truck
        standing); nothing of it is written, its earlier outputs stay.
    """
    check_reference_input(path, options)
    problems = Problems(path, strict=read.strict)
    result = LogRun(path, problems, seconds_format=seconds_format, machine=read.machine)
    paths = None if out is None else LogOutputs.of(path, out, seconds_format, read.machine)
    trend = None
    try:
        reader = open_log(path, read, problems)
    except TrendExport as found:  # intervals, not seconds
        if not intervals:
            raise
        reader, trend = None, found
    with OutputSet() as outputs:
        if trend is None:
            streamed = None if paths is None else (outputs, paths)
            _seconds(result, reader, truck, options, read, streamed, progress, truck_id)
        else:
            run = trend_run(path, trend.source, truck, options, read)
            result.problems, result.summary, result._tables, result.tables = run
        if paths is not None:
            result._into(outputs, paths)
            outputs.commit()
    return result


def _seconds(result, reader, truck, options, read, streamed, progress, truck_id) -> None:
    """The run of a log of seconds: its summary and tables into ``result`` (in memory, or
    its per-second table ``streamed`` into that set of outputs)."""
    path, problems = result.file, result.problems
    info = input_info(reader, path)
    info["read"] = read.record()
    screen = analysis = kept = None
    if reader is not None:
        info["content_hash"] = None if path == "-" else contract.file_hash(path)
        screen = Screen(
            problems, options.max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches
        )
        try:
            analysis, kept = _run(
                path, reader, screen, truck, options, read, info, streamed,
                result.seconds_format, progress, truck_id,
            )  # fmt: skip
        except UsageError:
            raise
        except (_Stop, HaulError):  # the data stopped it; the problems say why
            analysis = None
        finally:
            reader.close()
        info.update(input_info(reader, path))  # a long log's channels grow as it is read
    quality = quality_of(problems, screen)
    if analysis is None:  # the last good set kept, else the failed summary alone
        result.summary = contract.summary(info, quality, problem_dicts(problems))
        return
    result.summary = analyzed_summary(analysis, info, quality, problems)
    result.analysis = analysis

    def tables(outputs: OutputSet, paths: LogOutputs) -> None:
        if kept is not None:  # in memory: the per-second table first, as it streams
            kept.into(outputs, paths)
        write_tables(analysis, info, paths, outputs)

    result._tables = tables
    if streamed is None:
        result.tables = memory_tables(analysis, info)
        if kept is not None:
            result.tables[LogOutputs.SECONDS_PARQUET] = kept.table()


def log_reference(
    path: str,
    read: ReadOptions,
    truck: Truck,
    max_gap: float = DEFAULT_MAX_GAP,
    progress: Callable[[int], None] | None = None,
) -> dict[str, float | None] | None:
    """The log's own reference pressure ``P_u`` per position (``--reference log``): its
    first chunks read and screened as the analysis reads them, until the truck's levels
    are learned (usually its first 4 h; the whole of a shorter log), and the strut
    pressures of its empty truck standing taken (:mod:`haulcli.pipeline.reference`).

    Returns None where the data stop the analysis in what was read (the analysis then
    reports why, reading the log itself). ``progress`` is called with 0 at every chunk
    (a stop asked for is honoured; no row is counted twice).

    Raises
    ------
    NoReference
        The log shows no empty truck standing (:meth:`LogReference.pressures`).
    """
    from haulcli.pipeline.reference import LogReference

    problems = Problems(path, strict=read.strict)  # the analysis reports them, not this
    reader = open_log(path, read, problems)
    if reader is None or reader.time_kind is None:
        if reader is not None:
            reader.close()
        return None
    screen = Screen(problems, max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches)
    learner = LogReference(truck, reader.has_speed)
    try:
        for chunk in reader.chunks():
            screened = screen(chunk)
            if progress is not None:
                progress(0)
            if problems.errors:
                return None
            if learner.update(chunk, screened):
                break
        else:
            screen.finish(reader.units, expected_pressures(truck))
            if problems.errors:
                return None
            learner.finish()
    except HaulError:  # the reader stopped, its problem recorded
        return None
    finally:
        reader.close()
    return learner.pressures()


def _run(path, reader, screen, truck, options, read, info, streamed, seconds_format, progress,
         truck_id=None):  # fmt: skip
    """The log's chunks read, screened and analyzed: the finished analysis, and the
    per-second pieces kept (in memory; None where streamed into ``streamed``'s set)."""
    analysis, positions, stand_in = _prepare(path, reader, screen, truck, options, read, info,
                                             progress, truck_id)  # fmt: skip
    with contextlib.ExitStack() as stack:
        writer = kept = None
        if seconds_format != "none":
            meta = seconds_metadata(analysis, info) if seconds_format == "parquet" else None
            if streamed is None:
                writer = kept = _Kept(analysis.schema, meta)
            else:
                outputs, paths = streamed
                table = TableWriter(
                    outputs.path(paths.seconds), analysis.schema, seconds_format, meta,
                    background=threads() > 1,
                )  # fmt: skip
                writer = stack.enter_context(table)
        for chunk in reader.chunks():
            if positions is not None:
                a, b, how = positions.join(chunk.seconds)
                chunk.optional.update(zip(positions.channels, (a, b), strict=True))
                chunk.optional["placed"] = how.astype(float)
            screened = screen(chunk)
            if screen.problems.errors:
                continue  # keep finding problems; nothing more is computed
            rows = analysis.process(chunk, screened, table=writer is not None)
            if writer is not None and rows is not None:
                writer.write(rows)
            if progress is not None:
                progress(len(chunk))
        screen.finish(reader.units, expected_pressures(truck))
        if not screen.problems.errors:  # seconds below the struts' full extension: warned
            _warn_after(analysis, screen, reader, positions, info)
        if screen.problems.errors:
            raise _Stop
        if stand_in is not None:  # the same chunks, screened alike: cannot happen
            raise RuntimeError("the reference pass stopped where the analysis did not")
        rest = analysis.finish()  # the rows held back for their cycles (--cycle-columns)
        if writer is not None and rest is not None:
            writer.write(rest)
    return analysis, kept


def _prepare(path, reader, screen, truck, options, read, info, progress, truck_id):
    """The analysis of a log about to be read: its own reference pressures
    (``reference`` ``log``) and its positions first; (analysis, positions, the stand-in
    reference where the reference pass found the data stopping it)."""
    if reader.time_kind is None:  # no usable time in the whole log: no chunk will come
        for _ in reader.chunks():  # but the reader records why (no rows, skipped lines)
            pass
        if not screen.problems.errors:
            screen.problems.add("empty", "no data row with a usable time")
        raise _Stop
    reference = stand_in = None
    if options.reference == "log":
        from haulcli.pipeline.reference import NoReference

        try:
            reference = log_reference(path, read, truck, options.max_gap, progress)
        except UsageError:
            raise
        except NoReference as exc:  # the log shows no P_u of its own: its data stop it
            screen.problems.add("no-reference", exc.problem)
            raise _Stop from None
        if reference is None:  # the data stop the analysis below, which reports why
            reference = stand_in = {p: truck.strut(p).reference_pressure_kpa for p in POSITIONS}
    positions = log_positions(path, read, reader, truck_id)
    if positions is not None:
        positions_problems(positions, screen.problems)
        info["positions"] = positions.record()
        if screen.problems.errors:
            raise _Stop
    location = positions.kind if positions is not None else location_kind(reader.channels)
    analysis = Analysis(
        truck, options, reader.time_kind, reader.has_speed, reference, location=location
    )
    return analysis, positions, stand_in


def _warn_after(analysis, screen, reader, positions, info) -> None:
    """The warnings known once the whole log is read: seconds below the struts' full
    extension, seconds without a position."""
    from haulcli.io.validation import report_extension

    extremes = analysis.position_summary()
    report_extension(screen.problems, analysis.truck, extremes, reader.columns)
    unplaced = analysis.locator.unplaced if analysis.locator is not None else 0
    if unplaced:  # counted with the other warnings (and an error with --strict)
        how = (
            "no fix within --positions-tolerance of it, and none on both sides "
            "within --positions-max-gap"
            if positions is not None
            else "a blank or implausible fix"
        )
        screen.problems.add(
            "unplaced",
            f"{unplaced} seconds without a position ({how}): left out of the road segments",
            count=unplaced,
        )
    if positions is not None:
        info["positions"] = positions.record()
