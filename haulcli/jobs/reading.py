"""A log opened for a job, and what its summary says of the input and its quality."""

from __future__ import annotations

from haulcli import contract
from haulcli.errors import HaulError, UsageError
from haulcli.io.options import ReadOptions
from haulcli.io.readers import LogReader
from haulcli.io.trend import TrendExport
from haulcli.io.validation import (
    Problems,
    Screen,
)
from haulcli.profiles import POSITIONS


def open_log(path: str, read: ReadOptions, problems: Problems) -> LogReader | None:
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


def input_info(reader: LogReader | None, path: str) -> contract.InputInfo:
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


def quality_of(problems: Problems, screen: Screen | None) -> contract.Quality:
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


def problem_dicts(problems: Problems) -> list[dict]:
    return [p.as_dict() for p in problems.listed]
