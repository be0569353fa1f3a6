"""Whole jobs on one log file: check it, or analyze it into its three outputs.

This is where readers, the screen, the pipeline and the writers meet. A job never raises
for bad data: it returns a :class:`Result` whose problems say what was wrong, and writes
nothing but the summary when the data stopped the analysis.
"""

from __future__ import annotations

import csv
import io
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from haulcli.errors import HaulError, UsageError
from haulcli.io.readers import LogReader
from haulcli.io.validation import Problems, Screen
from haulcli.io.writers import TableWriter, write_json, write_text
from haulcli.pipeline import Analysis, Options
from haulcli.profiles import POSITIONS, Truck

EVENT_COLUMNS = (
    "position",
    "start",
    "end",
    "duration_s",
    "seconds",
    "min_stroke_m",
    "peak_pressure_kpa",
    "cycle",
    "payload_t",
    "speed_kmh",
)


@dataclass(frozen=True)
class ReadOptions:
    """How to read a log: units for unlabelled columns, explicit column map, machine."""

    units: str | None = None
    column_map: dict = field(default_factory=dict)
    machine: str | None = None
    strict: bool = False


@dataclass
class Result:
    """What a job found and wrote."""

    file: str
    problems: Problems
    summary: dict = field(default_factory=dict)
    outputs: list[Path] = field(default_factory=list)

    @property
    def failed(self) -> bool:
        return self.problems.errors > 0


class _Stop(Exception):
    """The data stopped the analysis: abandon the outputs being written."""


def stem(path: str) -> str:
    """Output name stem of a log: its file name without the extension (``stdin`` for -)."""
    return "stdin" if path == "-" else Path(path).stem


def _open(path: str, read: ReadOptions, problems: Problems) -> LogReader | None:
    try:
        return LogReader(path, problems, read.units, read.column_map, read.machine)
    except UsageError:
        raise
    except HaulError as exc:
        if not problems.counts:
            problems.add("unreadable", str(exc).removeprefix(f"{path}: "))
        return None


def _input(reader: LogReader | None, path: str) -> dict:
    if reader is None:
        return {"file": path}
    return {
        "file": path,
        "format": reader.format,
        "layout": reader.layout,
        "columns": reader.columns,
        "units": {p: reader.units.get(p) for p in POSITIONS},
        "ignored_columns": reader.ignored,
        "time": reader.time_kind,
        "channels": reader.channels,
        "rows_read": reader.rows_read,
    }


def _quality(problems: Problems, screen: Screen | None) -> dict:
    quality = {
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
                "missing_seconds": screen.missing_seconds,
                "dropped_samples": dict(screen.dropped),
            }
        )
    return quality


def check_log(path: str, read: ReadOptions, max_gap: float = 5.0) -> Result:
    """Validate a log alone: every problem, nothing written."""
    problems = Problems(path, strict=read.strict)
    reader = _open(path, read, problems)
    screen = None
    if reader is not None:
        screen = Screen(problems, max_gap, reader.columns)
        try:
            for chunk in reader.chunks():
                screen(chunk)
            screen.finish(reader.units)
        except HaulError:
            pass  # the reader recorded the problem before it stopped
        finally:
            reader.close()
    summary = {
        "input": _input(reader, path),
        "quality": _quality(problems, screen),
        "problems": [p.as_dict() for p in problems.listed],
    }
    return Result(path, problems, summary)


def analyze_log(
    path: str,
    out: Path,
    truck: Truck,
    options: Options,
    read: ReadOptions,
    fmt: str = "parquet",
    progress: Callable[[int], None] | None = None,
) -> Result:
    """Analyze one log into ``<stem>.seconds.<fmt>``, ``<stem>.events.csv`` and
    ``<stem>.summary.json`` in ``out``, each written atomically.

    ``progress``, if given, is called with the number of rows of each chunk done.

    When the data stops the analysis (an error-level problem), only the summary is
    written, with every problem in it.
    """
    problems = Problems(path, strict=read.strict)
    name = stem(path)
    out = Path(out)
    seconds_path = out / f"{name}.seconds.{fmt}"
    events_path = out / f"{name}.events.csv"
    summary_path = out / f"{name}.summary.json"
    reader = _open(path, read, problems)
    screen = analysis = None
    if reader is not None:
        screen = Screen(problems, options.max_gap, reader.columns)
        try:
            analysis = _run(reader, screen, truck, options, seconds_path, fmt, problems, progress)
        except UsageError:
            raise
        except (_Stop, HaulError):  # the data stopped it; the problems say why
            analysis = None
        finally:
            reader.close()
    result = Result(path, problems)
    summary = {
        "input": _input(reader, path),
        "parameters": None,
        "quality": _quality(problems, screen),
    }
    if analysis is not None:
        summary["parameters"] = analysis.parameters()
        summary["input"]["first"] = analysis.format_time(analysis.first_seconds)
        summary["input"]["last"] = analysis.format_time(analysis.last_seconds)
        summary["quality"]["restarts"] = analysis.restarts
        if analysis.oilsand:
            summary["quality"]["standing_seconds"] = analysis.standing_seconds
        summary["positions"] = analysis.position_summary()
        summary["events"] = analysis.event_rows()
        write_text(events_path, _rows_csv(summary["events"], EVENT_COLUMNS))
        result.outputs += [seconds_path, events_path]
        cycles = analysis.cycles.rows(analysis.format_time)
        if cycles:
            summary["quality"]["cycles"] = len(cycles)
            cycles_path = out / f"{name}.cycles.csv"
            write_text(cycles_path, _rows_csv(cycles, analysis.cycles.columns))
            result.outputs.append(cycles_path)
    summary["problems"] = [p.as_dict() for p in problems.listed]
    write_json(summary_path, summary)
    result.outputs.append(summary_path)
    result.summary = summary
    return result


def _run(reader, screen, truck, options, seconds_path, fmt, problems, progress) -> Analysis:
    chunks = reader.chunks()
    first = next(chunks, None)
    if first is None:
        raise _Stop
    analysis = Analysis(truck, options, reader.time_kind, "speed" in first.optional)
    with TableWriter(seconds_path, analysis.schema, fmt) as writer:
        for chunk in itertools.chain([first], chunks):
            screened = screen(chunk)
            if problems.errors:
                continue  # keep finding problems; nothing more is computed
            writer.write(analysis.process(chunk, screened))
            if progress is not None:
                progress(len(chunk))
        screen.finish(reader.units)
        if problems.errors:
            raise _Stop
    analysis.finish()
    return analysis


def _rows_csv(rows: list[dict], columns) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return buffer.getvalue()
