"""Whole jobs on one log file: check it, or analyze it into its outputs.

This is where readers, the screen, the pipeline and the writers meet. A job never raises
for bad data: it returns a :class:`Result` whose problems say what was wrong. The outputs
of a log are one set: they appear together when the analysis finished, and when the data
stopped it only the summary is written (every earlier output of that log removed), so a
folder never mixes two runs.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from haulcli import contract
from haulcli.contract import (
    DEFAULT_MAX_GAP,
    LogOutputs,
)
from haulcli.errors import HaulError, UsageError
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
from haulcli.jobs.options import ReadOptions
from haulcli.jobs.outputs import analyzed_summary, seconds_metadata
from haulcli.jobs.placing import location_kind, log_positions, positions_problems
from haulcli.jobs.reading import input_info, open_log, problem_dicts, quality_of
from haulcli.jobs.trend import analyze_trend, check_trend
from haulcli.pipeline import Analysis, Options
from haulcli.pipeline.background import threads
from haulcli.profiles import POSITIONS, Truck


@dataclass
class Result:
    """What a job found and wrote."""

    file: str
    problems: Problems
    summary: contract.Summary = field(default_factory=contract.Summary)
    outputs: list[Path] = field(default_factory=list)
    kept: Path | None = None
    """Where the data stopped a re-run: the summary of the last good run, whose whole set
    was left as it was (this run's problems are in ``<stem>.failed.json``)."""

    @property
    def failed(self) -> bool:
        return self.problems.errors > 0


class _Stop(Exception):
    """The data stopped the analysis: abandon the outputs being written."""


def check_log(path: str, read: ReadOptions, max_gap: float = DEFAULT_MAX_GAP) -> Result:
    """Validate a log alone: every problem, nothing written."""
    problems = Problems(path, strict=read.strict)
    try:
        reader = open_log(path, read, problems)
    except TrendExport as found:  # intervals, not seconds
        problems, summary = check_trend(path, found.source, read)
        return Result(path, problems, summary)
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
    return Result(path, problems, summary)


def analyze_log(
    path: str,
    out: Path,
    truck: Truck,
    options: Options,
    read: ReadOptions,
    fmt: str = "parquet",
    progress: Callable[[int], None] | None = None,
    truck_id: str | None = None,
) -> Result:
    """Analyze one log into the outputs :class:`~haulcli.contract.LogOutputs` names.

    ``truck_id`` is the truck the log is of (a batch's): the one whose fixes it takes
    from a position file of several trucks, where ``read.positions_truck`` names none.

    ``fmt`` is the per-second table's format: ``parquet``, ``csv`` or ``none`` (no
    per-second table; events, cycles and summary as usual). ``progress``, if given, is
    called with the number of rows of each chunk done.

    When the data stops the analysis (an error-level problem), the last good run's set
    (a summary with ``status`` ``ok``) stays exactly as it was and this run's summary,
    every problem in it, is written beside it as ``<stem>.failed.json`` (``Result.kept``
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
    paths = LogOutputs.of(path, out, fmt, read.machine)
    result = Result(path, problems)
    try:
        reader = open_log(path, read, problems)
    except TrendExport as found:  # intervals, not seconds
        found_problems, summary, written, kept = analyze_trend(
            path, found.source, out, truck, options, read, fmt
        )
        return Result(path, found_problems, summary, written, kept)
    info = input_info(reader, path)
    info["read"] = read.record()
    screen = analysis = None
    with OutputSet() as outputs:
        if reader is not None:
            info["content_hash"] = None if path == "-" else contract.file_hash(path)
            screen = Screen(
                problems, options.max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches
            )
            try:
                analysis = _run(
                    path,
                    reader,
                    screen,
                    truck,
                    options,
                    read,
                    paths,
                    info,
                    outputs,
                    progress,
                    truck_id,
                )
            except UsageError:
                raise
            except (_Stop, HaulError):  # the data stopped it; the problems say why
                analysis = None
            finally:
                reader.close()
            info.update(input_info(reader, path))  # a long log's channels grow as it is read
        quality = quality_of(problems, screen)
        if analysis is None:  # the last good set kept, else the failed summary alone
            summary = contract.summary(info, quality, problem_dicts(problems))
            result.kept = failed_set(outputs, paths, summary)
        else:
            summary = analyzed_summary(analysis, info, quality, problems, paths, outputs)
            summary["outputs"] = outputs.records()  # what the set's files are: up_to_date
            outputs.json(paths.summary, summary)
            outputs.remove(paths.failed)  # an earlier failed run's record
        result.outputs = outputs.targets
        outputs.commit()
    result.summary = summary
    return result


def analyze_in_memory(
    path: str,
    truck: Truck,
    options: Options,
    read: ReadOptions,
    progress: Callable[[int], None] | None = None,
) -> tuple[Result, Analysis | None]:
    """Analyze one log as :func:`analyze_log` does, but write nothing: for commands that
    need a log's cycles (``calibrate-payload``), not its outputs.

    Returns
    -------
    tuple
        The :class:`Result` (its summary has the ``input``, ``quality`` and ``problems``
        sections), and the finished :class:`~haulcli.pipeline.Analysis` (its cycles,
        events and extremes), None where the data stopped the analysis.
    """
    check_reference_input(path, options)
    problems = Problems(path, strict=read.strict)
    result = Result(path, problems)
    reader = open_log(path, read, problems)
    info = input_info(reader, path)
    screen = analysis = None
    if reader is not None:
        screen = Screen(
            problems, options.max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches
        )
        paths = LogOutputs.of(path, ".", "none", read.machine)  # nothing is written
        try:
            analysis = _run(path, reader, screen, truck, options, read, paths, info, None, progress)
        except UsageError:
            raise
        except (_Stop, HaulError):  # the data stopped it; the problems say why
            analysis = None
        finally:
            reader.close()
        info.update(input_info(reader, path))
    result.summary = contract.summary(info, quality_of(problems, screen), problem_dicts(problems))
    return result, analysis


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


def _run(path, reader, screen, truck, options, read, paths, info, outputs, progress,
         truck_id=None) -> Analysis:  # fmt: skip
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
    fmt = paths.seconds_format
    with contextlib.ExitStack() as stack:
        writer = None
        if fmt != "none":
            meta = seconds_metadata(analysis, info) if fmt == "parquet" else None
            table = TableWriter(
                outputs.path(paths.seconds), analysis.schema, fmt, meta, background=threads() > 1
            )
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
        if screen.problems.errors:
            raise _Stop
        if stand_in is not None:  # the same chunks, screened alike: cannot happen
            raise RuntimeError("the reference pass stopped where the analysis did not")
        rest = analysis.finish()  # the rows held back for their cycles (--cycle-columns)
        if writer is not None and rest is not None:
            writer.write(rest)
    return analysis


def add_extras(result: Result, paths: LogOutputs, plot: bool, report: bool) -> None:
    """The figures (``--plot``) and the HTML and Markdown reports with their figures
    (``--report``) of an analyzed log, beside its outputs, drawn from its envelopes."""
    if not (plot or report):
        return
    from haulcli.reports.build import write_log_report

    # The summary as written, so the report is the one ``haulcli report`` makes later.
    result.outputs += write_log_report(paths, html=report, markdown=report, png=True)
