"""Whole jobs on one log file: check it, or analyze it into its outputs.

This is where readers, the screen, the pipeline and the writers meet. A job never raises
for bad data: it returns a :class:`Result` whose problems say what was wrong. The outputs
of a log are one set: they appear together when the analysis finished, and when the data
stopped it only the summary is written (every earlier output of that log removed), so a
folder never mixes two runs.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from haulcli import __version__, contract
from haulcli.contract import (
    DEFAULT_MAX_GAP,
    DEFAULT_POSITIONS_MAX_GAP,
    LogOutputs,
    SimulateOutputs,
)
from haulcli.errors import HaulError, UsageError
from haulcli.io.readers import LogReader
from haulcli.io.source import EXCEL_SUFFIXES, PARQUET_SUFFIXES
from haulcli.io.trend import TrendExport
from haulcli.io.validation import (
    MAX_BAD_FRACTION,
    Problems,
    Screen,
    expected_pressures,
)
from haulcli.io.writers import (
    OutputSet,
    TableWriter,
    dumps_json,
    failed_set,
    rounded,
    table_csv,
    write_cycles,
)
from haulcli.pipeline import Analysis, Options
from haulcli.pipeline.background import threads
from haulcli.profiles import POSITIONS, Truck


@dataclass(frozen=True)
class ReadOptions:
    """How to read a log: units, column map, machine, and how times, rates, delimiters,
    decimals and sheets are read (every field a command-line option; see docs/cli.md).

    Raises UsageError for a value that is wrong whatever the log.
    """

    units: str | tuple[str, ...] | None = None
    column_map: dict = field(default_factory=dict)
    machine: str | None = None
    strict: bool = False
    max_bad_fraction: float = MAX_BAD_FRACTION
    keep_glitches: bool = False
    timezone: str | None = None
    time_format: str | None = None
    dayfirst: bool | None = None
    resample: str | None = None
    delimiter: str | None = None
    decimal: str | None = None
    sheet: str | None = None
    skip_rows: int | None = None
    positions: str | None = None
    positions_tolerance: float = 2.0
    positions_sheet: str | None = None
    positions_truck: str | None = None
    positions_max_gap: float = DEFAULT_POSITIONS_MAX_GAP
    positions_offset: str = "auto"

    def __post_init__(self):
        from haulcli.io import plan, positions, readers, source, times

        plan.unit_options(self.units)
        times.zone(self.timezone)
        times.check_time_format(self.time_format)
        readers.check_resample(self.resample)
        source.delimiter_option(self.delimiter)
        source.decimal_option(self.decimal)
        source.skip_rows_option(self.skip_rows)
        if not self.positions_tolerance > 0:
            raise UsageError(
                f"positions_tolerance {self.positions_tolerance:g}: seconds, > 0",
                field="positions_tolerance",
            )
        if not self.positions_max_gap > 0:
            raise UsageError(
                f"positions_max_gap {self.positions_max_gap:g}: seconds, > 0",
                field="positions_max_gap",
            )
        positions.offset_option(self.positions_offset)
        if not 0.0 <= self.max_bad_fraction <= 1.0:
            raise UsageError(
                f"max_bad_fraction {self.max_bad_fraction:g}: a share between 0 and 1",
                field="max_bad_fraction",
            )

    def record(self) -> dict:
        """Every read option as a log's summary records it (``input.read``) and a batch
        compares it: JSON values, the units and the column map sorted, the delimiter as
        its character."""
        from haulcli.io.source import delimiter_option

        record = {f.name: getattr(self, f.name) for f in fields(self)}
        record["column_map"] = dict(sorted(self.column_map.items()))
        if isinstance(self.units, list | tuple):  # --units psi --units speed=mph, any order
            record["units"] = sorted(self.units)
        record["delimiter"] = delimiter_option(self.delimiter)
        return json.loads(dumps_json(record))

    def reader_options(self) -> dict:
        """The keyword options of :class:`~haulcli.io.readers.LogReader`."""
        return {
            "timezone": self.timezone,
            "time_format": self.time_format,
            "dayfirst": self.dayfirst,
            "resample": self.resample,
            "delimiter": self.delimiter,
            "decimal": self.decimal,
            "sheet": self.sheet,
            "skip_rows": self.skip_rows,
        }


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


def _open(path: str, read: ReadOptions, problems: Problems) -> LogReader | None:
    try:
        return LogReader(
            path, problems, read.units, read.column_map, read.machine, **read.reader_options()
        )
    except (UsageError, TrendExport):
        raise
    except HaulError as exc:
        if not problems.counts:
            problems.add("unreadable", str(exc).removeprefix(f"{path}: "))
        return None


def _input(reader: LogReader | None, path: str) -> contract.InputInfo:
    info: contract.InputInfo = {"file": path}
    if reader is None:
        return info
    info.update(
        {
            "format": reader.format,
            "layout": reader.layout,
            "columns": reader.columns,
            "units": {**{p: reader.units.get(p) for p in POSITIONS}, **reader.channel_units},
            "ignored_columns": reader.ignored,
            "time": reader.time_kind,
            "channels": reader.channels,
            "rows_read": reader.rows_read,
            "rate_hz": reader.rate_hz,
        }
    )
    return info


def _quality(problems: Problems, screen: Screen | None) -> contract.Quality:
    quality: contract.Quality = {
        "status": "failed" if problems.errors else "ok",
        "errors": problems.errors,
        "warnings": problems.warnings,
        "problems": problems.count_dict(),
    }
    if screen is not None:
        quality.update(
            {
                "seconds": screen.rows,
                "gaps": screen.gaps,
                "missing_seconds": int(round(screen.missing_seconds)),
                "dropped_samples": dict(screen.dropped),
            }
        )
    return quality


def _problems(problems: Problems) -> list[dict]:
    return [p.as_dict() for p in problems.listed]


def check_log(path: str, read: ReadOptions, max_gap: float = DEFAULT_MAX_GAP) -> Result:
    """Validate a log alone: every problem, nothing written."""
    problems = Problems(path, strict=read.strict)
    try:
        reader = _open(path, read, problems)
    except TrendExport as found:  # intervals, not seconds
        from haulcli.trend_jobs import check_trend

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
        _input(reader, path), _quality(problems, screen), _problems(problems)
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
        reader = _open(path, read, problems)
    except TrendExport as found:  # intervals, not seconds
        from haulcli.trend_jobs import analyze_trend

        found_problems, summary, written, kept = analyze_trend(
            path, found.source, out, truck, options, read, fmt
        )
        return Result(path, found_problems, summary, written, kept)
    info = _input(reader, path)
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
            info.update(_input(reader, path))  # a long log's channels grow as it is read
        quality = _quality(problems, screen)
        if analysis is None:  # the last good set kept, else the failed summary alone
            summary = contract.summary(info, quality, _problems(problems))
            result.kept = failed_set(outputs, paths, summary)
        else:
            summary = _analyzed(analysis, info, quality, problems, paths, outputs)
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
    reader = _open(path, read, problems)
    info = _input(reader, path)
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
        info.update(_input(reader, path))
    result.summary = contract.summary(info, _quality(problems, screen), _problems(problems))
    return result, analysis


def _analyzed(analysis, info, quality, problems, paths, outputs) -> contract.Summary:
    """The summary of an analyzed log; events and cycles into the set of outputs."""
    info["first"] = contract.format_time(analysis.first_seconds, analysis.time_kind)
    info["last"] = contract.format_time(analysis.last_seconds, analysis.time_kind)
    quality["restarts"] = analysis.restarts
    if analysis.oilsand:
        quality["standing_seconds"] = analysis.standing_seconds
    table = analysis.event_table()
    outputs.path(paths.events).write_bytes(table_csv(rounded(table)))
    events = table.to_pylist()
    _envelopes(analysis, info, outputs.path(paths.envelopes))
    cycles = analysis.cycles.summary(analysis.time_kind)
    if cycles["count"]:  # the rows go to the cycles files only, never into the summary
        quality["cycles"] = cycles["count"]
        meta = {
            "haulcli.schema_version": str(contract.SCHEMA_VERSION),
            "haulcli.damage_label": analysis.truck.fatigue.label,
        }
        table = analysis.cycles.table.arrow(analysis.time_kind)
        zone = info["read"].get("timezone")
        if zone and analysis.time_kind == "timestamp":  # local times beside the UTC ones
            table = contract.with_local_times(table, zone)
        write_cycles(
            table,
            outputs.path(paths.cycles),
            outputs.path(paths.cycles_parquet),
            meta,
        )
    else:
        outputs.remove(paths.cycles)
        outputs.remove(paths.cycles_parquet)
    if analysis.road is not None:
        _road(analysis, problems, quality, outputs.path(paths.road))
    else:
        outputs.remove(paths.road)
    fatigue = _fatigue(analysis, outputs.path(paths.damage), outputs.path(paths.rainflow))
    return contract.summary(
        info,
        quality,
        _problems(problems),
        analysis.parameters(),
        analysis.position_summary(),
        events,
        cycles,
        fatigue,
    )


def _fatigue(analysis: Analysis, damage: Path, rainflow: Path) -> contract.FatigueSummary:
    """The log's fatigue files (``<stem>.damage.parquet``, ``<stem>.rainflow.parquet``)
    and the summary's ``fatigue`` block."""
    import pyarrow.parquet as pq

    from haulcli.pipeline import fatigue as tally_of

    tally, table = analysis.fatigue, analysis.cycles.table
    block = tally.summary(table.hauled_t())
    meta = {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.version": __version__,
        "haulcli.fatigue": contract.dumps_compact(
            {
                "label": block["label"],
                "curve": block["curve"],
                "equivalent_cycles": block["equivalent_cycles"],
                "range_bin_kn": tally_of.RANGE_BIN_KN,
                "mean_bin_kn": tally_of.MEAN_BIN_KN,
            }
        ),
    }
    rows = tally.damage_table(table.column("cycle"), table.column("start"), analysis.time_kind)
    pq.write_table(rows.replace_schema_metadata(meta), damage, compression="snappy")
    matrix = tally.matrix_table().replace_schema_metadata(meta)
    pq.write_table(matrix, rainflow, compression="snappy")
    return block


def _road(analysis: Analysis, problems: Problems, quality, target: Path) -> None:
    """The log's road table (``<stem>.road.parquet``) and its unplaced seconds."""
    from haulcli.io.writers import write_road

    road = analysis.road
    assert road is not None  # written for a log with a road tally
    if analysis.locator is not None:  # the warning is the screen's (_run)
        quality["unplaced_seconds"] = analysis.locator.unplaced
    meta = {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.version": __version__,
        "haulcli.location": analysis.location or "distance",
        "haulcli.crs": (analysis.locator.crs if analysis.locator else None) or "",
        "haulcli.segment_m": repr(analysis.options.segment_m),
    }
    write_road(road.table(), target, meta)


def _envelopes(analysis: Analysis, info: contract.InputInfo, target: Path) -> None:
    """The envelopes the figures are drawn from, so reports never re-run the model."""
    from haulcli.pipeline import envelope_file

    log = "stdin" if info["file"] == "-" else Path(info["file"]).name
    data = analysis.envelopes.result().with_meta(log=log, haulcli_version=__version__)
    envelope_file.write(data, target)


def _metadata(analysis: Analysis, info: contract.InputInfo) -> dict[str, str]:
    """The per-second table's provenance, for its Parquet key-value metadata."""
    params = analysis.parameters()
    return {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.parameters": contract.dumps_compact(params),
        "haulcli.input": contract.dumps_compact(
            {"file": info["file"], "content_hash": info.get("content_hash")}
        ),
    }


def check_reference_input(path: str, options: Options) -> None:
    """Refuse ``--reference log`` on stdin: the log is read twice (its reference first).

    Raises
    ------
    UsageError
        ``path`` is ``-`` and ``options.reference`` is ``log``.
    """
    if path == "-" and options.reference == "log":
        raise UsageError(
            "reference='log' reads the log twice (its standing-empty pressures first) and "
            "stdin can be read once: save the log to a file and analyze that",
            field="reference",
        )


def check_positions_input(read: ReadOptions) -> None:
    """Read the ``positions`` file of the read options, if any, before any log is
    analyzed: a file that is missing, unreadable or holds no usable fix is refused up
    front (whether its times fit a log's is known only with the log).

    Raises
    ------
    UsageError
        The file cannot serve any log (the message names it and what it holds).
    """
    if read.positions is None:
        return
    from haulcli.io.positions import read_feed
    from haulcli.io.time_forms import TimeOptions

    times = TimeOptions(read.timezone, read.time_format, read.dayfirst)
    read_feed(read.positions, times, read.positions_sheet)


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
    reader = _open(path, read, problems)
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


def _location(channels) -> str | None:
    """The kind of positions a log's channels hold: ``geo``, ``grid`` or None."""
    from haulcli.io.columns import POSITION_CHANNELS

    for kind, pair in POSITION_CHANNELS.items():
        if all(c in channels for c in pair):
            return kind
    return None


def _positions(path: str, read: ReadOptions, reader: LogReader, truck_id: str | None):
    """The ``--positions`` file of a log, read (None without one): its truck's fixes
    (``--positions-truck``, else ``truck_id``, else the log's file name), with the log's
    ground speed taken for the shares and the clocks' offset (the log read once more,
    its times and speed only).

    Raises UsageError for a file that cannot be joined to this log's times."""
    if read.positions is None:
        return None
    from haulcli.io.positions import Positions
    from haulcli.io.time_forms import TimeOptions

    times = TimeOptions(read.timezone, read.time_format, read.dayfirst)
    wanted = read.positions_truck or truck_id
    guessed = wanted is None and path != "-"
    if guessed:
        wanted = Path(path).stem
    positions = Positions(
        read.positions,
        read.positions_tolerance,
        times,
        sheet=read.positions_sheet,
        truck=wanted,
        max_gap_s=read.positions_max_gap,
        offset=read.positions_offset,
        guessed=guessed,
    )
    if positions.time_kind != reader.time_kind:
        raise UsageError(
            f"positions {read.positions}: its times are {positions.time_kind}, the log's "
            f"are {reader.time_kind}: both must be clock times (or both seconds)",
            field="positions",
        )
    if path == "-":
        positions.prepare(None, None, "the log came on stdin (read once)")
    elif not reader.has_speed:
        positions.prepare(None, None, "the log has no ground speed")
    else:
        seconds, speed = _log_speed(path, read)
        positions.prepare(seconds, speed)
    return positions


def _log_speed(path: str, read: ReadOptions) -> tuple[np.ndarray, np.ndarray]:
    """The log's seconds and ground speed (km/h), read as the analysis reads them."""

    problems = Problems(path, strict=read.strict)  # the analysis reports them, not this
    reader = _open(path, read, problems)
    seconds, speed = [], []
    if reader is not None:
        try:
            for chunk in reader.chunks():
                seconds.append(chunk.seconds)
                found = chunk.optional.get("speed")
                speed.append(found if found is not None else np.full(len(chunk), np.nan))
        except HaulError:  # the reader stopped: the analysis reports why
            pass
        finally:
            reader.close()
    if not seconds:
        return np.empty(0), np.empty(0)
    return np.concatenate(seconds), np.concatenate(speed)


def _positions_problems(positions, problems: Problems) -> None:
    """What a position file did not give this log: its truck's fixes, a clear match of
    the clocks; the times it gave twice at two places."""
    feed = positions.feed
    name = positions.path
    if positions.missing_truck is not None:
        problems.add(
            "positions-truck",
            f"{name} has no fix of truck {positions.missing_truck!r} (its trucks: "
            f"{', '.join(feed.trucks[:12])}{' ...' if len(feed.trucks) > 12 else ''}): "
            "the log is not placed (see --positions-truck)",
        )
    elif not len(positions.seconds):
        problems.add("positions-truck", f"{name} has no fix of the log's truck")
    if feed.repeated:
        problems.add(
            "positions-repeated",
            f"{name}: {feed.repeated} times given twice at two places (the first kept)",
            count=feed.repeated,
        )
    refused = positions.refused
    if refused is not None and len(positions.seconds):
        problems.add(
            "positions-clock",
            f"{name}: the clocks cannot be matched ({refused}); give the log's clock minus "
            "the file's with --positions-offset SECONDS (0: the same clock)",
        )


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
    positions = _positions(path, read, reader, truck_id)
    if positions is not None:
        _positions_problems(positions, screen.problems)
        info["positions"] = positions.record()
        if screen.problems.errors:
            raise _Stop
    location = positions.kind if positions is not None else _location(reader.channels)
    analysis = Analysis(
        truck, options, reader.time_kind, reader.has_speed, reference, location=location
    )
    fmt = paths.seconds_format
    with contextlib.ExitStack() as stack:
        writer = None
        if fmt != "none":
            meta = _metadata(analysis, info) if fmt == "parquet" else None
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


#: File endings read as logs when a folder is expanded: every kind the readers open.
LOG_SUFFIXES = (".csv", *PARQUET_SUFFIXES, *EXCEL_SUFFIXES)
#: The kinds of log a folder is searched for, as messages name them.
LOG_KINDS = ".csv, .parquet or Excel (.xlsx, .xls, .ods ...)"


def is_log_file(path: Path) -> bool:
    """Whether a file met in a folder is taken for a log: a kind the readers open, and
    not hidden, an Excel lock file (``~$name.xlsx``) or an output of haulcli's own (of
    analyze, or of simulate: :func:`_simulation_output`)."""
    name = path.name
    return (
        path.suffix.lower() in LOG_SUFFIXES
        and not name.startswith((".", "~$"))
        and not contract.is_output(name)
        and not _simulation_output(path)
    )


def _simulation_output(path: Path) -> bool:
    """A table ``haulcli simulate`` wrote: ``simulate.timeseries.csv`` beside its
    ``simulate.summary.json``, ``sweep_<x>.csv`` beside its ``sweep_<x>.json`` (so a log
    a user named ``sweep_T01.csv`` is still a log)."""
    made = SimulateOutputs.of(path)
    return path.name == made.table and path.with_name(made.summary).is_file()


def find_logs(logs: list[str], machine: str | None = None) -> list[str]:
    """Files as given; folders become the logs inside them, sorted (never an output of
    haulcli's own). Refuses two logs that would write the same outputs.
    """
    files: list[str] = []
    for log in logs:
        path = Path(log)
        if log != "-" and not path.exists():
            raise UsageError(f"{log}: no such file or folder{_flag_hint(log)}")
        if log != "-" and not os.access(path, os.R_OK):
            raise UsageError(f"{log}: not readable (permission denied)")
        if log != "-" and path.is_dir():
            found = sorted(str(p) for p in path.iterdir() if p.is_file() and is_log_file(p))
            if not found:
                raise HaulError(f"{log}: no {LOG_KINDS} logs in this folder")
            files += found
        else:
            files.append(log)
    stems: dict[str, str] = {}
    for f in files:
        name = LogOutputs.of(f, ".", machine=machine).stem
        if name in stems:
            raise HaulError(
                f"{stems[name]} and {f} would write the same outputs "
                f"({name}.*): analyze them into different output folders"
            )
        stems[name] = f
    return files


#: Words that look like a flag's value when a user writes ``--plot true``.
_FLAG_VALUES = {"true", "false", "yes", "no", "on", "off", "1", "0"}


def _flag_hint(word: str) -> str:
    if word.lower() in _FLAG_VALUES:
        return (
            f"; {word!r} was taken as a log: flags such as --plot and --strict take no "
            "value (write --plot, not --plot true)"
        )
    return ""


def check_out_path(path, field: str = "out", folder: bool = True) -> Path:
    """Make sure ``path`` (a folder, or with ``folder=False`` a file) could be written,
    before any work is done and without creating anything.

    Raises
    ------
    UsageError
        A file where a folder goes (or a folder where a file goes), a file on the way to
        it, or a nearest existing folder that cannot be written; ``field`` names the
        option in the message.
    """
    path = Path(path)
    if path.exists() and path.is_dir() != folder:
        what = "a file, not a folder" if folder else "a folder, not a file"
        raise UsageError(f"{field} {path}: is {what}", field=field)
    above = path if folder else path.parent
    while not above.exists() and above != above.parent:
        above = above.parent
    reason = None
    if not above.is_dir():
        reason = f"Not a directory: {above.name}"
    elif not os.access(above, os.W_OK | os.X_OK):
        reason = f"Permission denied: {above}"
    if reason is not None:
        there = "there" if folder else "it"
        raise UsageError(f"{field} {path}: cannot write {there} ({reason})", field=field)
    return path


def check_out_folder(out) -> Path:
    """Make sure ``--out`` is a folder haulcli can write, before any work is done.

    Raises
    ------
    UsageError
        It is a file, below a file, cannot be created, or cannot be written (read-only
        mount, permissions); the message gives the operating system's reason.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"out {out}: is a file, not a folder", field="out")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".haulcli-write-test.", dir=out)
        try:
            os.close(fd)
        finally:
            os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise UsageError(f"out {out}: cannot write there ({reason})", field="out") from None
    return out


def add_extras(
    result: Result, paths: LogOutputs, plot: bool, report: bool, units: str = "kpa"
) -> None:
    """The figures (``--plot``) and the HTML and Markdown reports with their figures
    (``--report``, pressures in ``units``) of an analyzed log, beside its outputs, drawn
    from its envelopes."""
    if not (plot or report):
        return
    from haulcli.reports.build import write_log_report

    # The summary as written, so the report is the one ``haulcli report`` makes later.
    result.outputs += write_log_report(paths, html=report, markdown=report, png=True, units=units)
