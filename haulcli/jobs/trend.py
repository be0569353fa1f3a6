"""Whole jobs on one trend export: check it, or analyze its intervals into their outputs.

:func:`haulcli.jobs.check_log` and :func:`haulcli.jobs.analyze_log` hand a trend export
here when its reader finds one (:class:`~haulcli.io.trend.TrendExport`). The outputs are
one set, as for a log of seconds: ``<stem>.intervals.parquet``, the events (one row per
interval and position that reached bottoming), the cycles files where the intervals show
haul cycles, and the summary; when the data stop the analysis only the summary is
written and the log's earlier outputs are removed.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from haulcli import contract
from haulcli._version import __version__
from haulcli.contract import EVENT_COLUMNS, LogOutputs
from haulcli.io.validation import Problems, ReadError
from haulcli.io.writers import OutputSet, rows_csv, write_cycles
from haulcli.profiles import POSITIONS


def _read(source, problems: Problems, read):
    """The :class:`~haulcli.io.trend.TrendLog` of ``source``, or None where it cannot be
    read (the problem recorded); the unit and share-of-bad checks made."""
    from haulcli.io.plan import UnitMap, unit_options
    from haulcli.io.time_forms import TimeOptions
    from haulcli.io.trend import read_trend

    times = TimeOptions(read.timezone, read.time_format, read.dayfirst, source.decimal)
    try:
        log = read_trend(source, problems, read.units, read.machine, times)
    except ReadError as exc:
        problems.add(exc.kind, exc.message, column=exc.column, value=exc.value)
        return None
    finally:
        source.close()
    stated = unit_options(read.units).get("pressure")
    units = UnitMap(
        {p: log.channels[p].unit for p in log.positions},
        {p: _unit_source(log.channels[p].parameter, stated) for p in log.positions},
    )
    return log, units


def _unit_source(parameter: str, option: str | None) -> str:
    from haulcli.io.columns import stated_unit

    if option is not None:
        return "option"
    return "header" if stated_unit(parameter) else "default"


def _screen(log, units, problems: Problems, read, expected) -> None:
    """The file-level checks of a log of seconds, on the intervals: a pressure unit
    physics contradicts (on the intervals' mean pressures), a position mostly bad."""
    from haulcli.io.unit_check import PressureTally

    tally = PressureTally()
    for p in log.positions:
        mean = log.channels[p].mean
        valid = np.isfinite(mean)
        tally.add(p, np.where(valid, mean, 0.0), np.ones(len(mean), bool), valid)
    columns = {p: log.channels[p].parameter for p in log.positions}
    absent = [p for p in POSITIONS if p not in log.channels]
    tally.check_units(problems, units, expected, columns, absent)
    for p in log.positions:
        share = float(np.isnan(log.channels[p].mean).mean())
        if share > read.max_bad_fraction:
            problems.add(
                "mostly-bad",
                f"{share:.0%} of the intervals have no usable {p} row, more than "
                f"--max-bad-fraction {read.max_bad_fraction:g} allows",
                column=columns[p],
                value=f"{share:.3g}",
            )


def _input(log, source, path: str) -> contract.InputInfo:
    info: contract.InputInfo = {"file": path, "format": source.format, "layout": "trend"}
    if log is None:
        return info
    info.update(
        {
            "columns": dict(log.columns),
            "units": dict(log.units),
            "ignored_columns": sorted(n for n, c in log.parameters.items() if c is None),
            "time": log.time_kind,
            "channels": sorted(log.channels, key=_channel_order),
            "rows_read": log.rows_read,
            "rate_hz": None,
            "interval_s": float(log.interval_s),
            "intervals": len(log),
            "parameters": {n: c for n, c in log.parameters.items()},
            "date_order": (
                "day first, assumed: no day above 12 tells (a trend export's form; "
                "--monthfirst for month-first dates)"
                if log.dayfirst_assumed
                else None
            ),
        }
    )
    return info


def _channel_order(channel: str) -> int:
    order = (*POSITIONS, "speed", "payload")
    return order.index(channel) if channel in order else len(order)


def _quality(problems: Problems, log) -> contract.Quality:
    quality: contract.Quality = {
        "status": "failed" if problems.errors else "ok",
        "errors": problems.errors,
        "warnings": problems.warnings,
        "problems": problems.count_dict(),
    }
    if log is not None:
        quality["intervals"] = len(log)
    return quality


def check_trend(path: str, source, read) -> tuple[Problems, contract.Summary]:
    """Every problem of a trend export; nothing written."""
    from haulcli.io.unit_check import default_pressures

    problems = Problems(path, strict=read.strict)
    got = _read(source, problems, read)
    log = None
    if got is not None:
        log, units = got
        _screen(log, units, problems, read, default_pressures())
    info = _input(log, source, path)
    summary = contract.summary(info, _quality(problems, log), _problems(problems))
    if log is not None:
        summary["resolution"] = {
            "kind": "intervals",
            "interval_s": float(log.interval_s),
            "intervals": len(log),
        }
    return problems, summary


def _problems(problems: Problems) -> list[dict]:
    return [p.as_dict() for p in problems.listed]


def trend_run(path: str, source, truck, options, read):
    """Analyze a trend export's intervals: (problems, summary, what writes its tables
    into a set of outputs, its tables in memory by their outputs' suffixes); the writer
    None where the data stopped it (only the summary is written). A trend export has no
    seconds, so no per-second table is written whatever was asked, and a per-second file
    of an earlier run of the same log is removed with the commit."""
    from haulcli.io.validation import expected_pressures
    from haulcli.pipeline import intervals

    problems = Problems(path, strict=read.strict)
    got = _read(source, problems, read)
    log = units = None
    if got is not None:
        log, units = got
        _screen(log, units, problems, read, expected_pressures(truck))
        _refuse(log, problems, options)
    info = _input(log, source, path)
    info["read"] = read.record()
    info["content_hash"] = contract.file_hash(path) if path != "-" else None
    if log is None or problems.errors:  # the last good set kept, else the summary alone
        return (
            problems,
            contract.summary(info, _quality(problems, log), _problems(problems)),
            None,
            {},
        )
    result = intervals.analyze(log, truck, options)
    summary = _summary(result, log, truck, options, info, problems)

    def tables(outputs: OutputSet, paths: LogOutputs) -> None:
        _write(result, log, info, paths, outputs)

    return problems, summary, tables, _memory(result, log, info)


def _memory(result, log, info) -> dict:
    """The tables of an analyzed trend export in memory, by their outputs' suffixes."""
    memory = {LogOutputs.INTERVALS: result.table, LogOutputs.EVENTS: _events(result)}
    if result.cycles is not None and result.cycles.count:
        memory[LogOutputs.CYCLES_PARQUET] = _cycles(result, log, info)
    return memory


def _events(result):
    """The events of a trend export as its events file holds them (a table of the rows
    the interval analysis gives as dicts)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    text = rows_csv(result.events, EVENT_COLUMNS).encode("utf-8")
    return pacsv.read_csv(pa.BufferReader(text))


def _refuse(log, problems: Problems, options) -> None:
    """What a trend export cannot give: its own reference pressures (a problem), the
    standing and moving intervals on oil sand without a ground speed (UsageError)."""
    if options.reference == "log" and not problems.errors:
        problems.add(
            "no-reference",
            "--reference log needs the empty truck's standing seconds, which a trend "
            "export does not have: use the profile's (--reference profile) or a 1 Hz log",
        )
    if (
        options.ground == "oilsand"
        and "speed" not in log.channels
        and options.ground_mode is None
        and not problems.errors
    ):
        from haulcli.errors import UsageError

        raise UsageError(
            "the trend export has no Ground Speed parameter, so standing and moving "
            "intervals cannot be told apart: pass ground_mode='standing' or "
            "ground_mode='moving'",
            field="ground_mode",
        )


def _parameters(truck, options, log) -> contract.Parameters:
    from haulcli.pipeline import Analysis

    analysis = Analysis(truck, options, log.time_kind, "speed" in log.channels)
    return analysis.parameters()


def _summary(result, log, truck, options, info, problems) -> contract.Summary:
    """The summary of an analyzed trend export (``info`` completed)."""
    info["first"] = contract.format_time(float(log.start[0]), log.time_kind)
    last = float(log.start[-1] + log.length_s[-1] - 1.0)
    info["last"] = contract.format_time(last, log.time_kind)
    quality = _quality(problems, log)
    if options.ground == "oilsand":
        quality["standing_intervals"] = result.standing_intervals
    cycles = None
    if result.cycles is not None and result.cycles.count:
        cycles = result.cycles.summary(log.time_kind, None)
        cycles["levels"] = result.levels
        cycles["seconds"] = None  # an interval holds several states: not told apart
        quality["cycles"] = cycles["count"]
    parameters = _parameters(truck, options, log)
    summary = contract.summary(
        info,
        quality,
        _problems(problems),
        parameters,
        result.positions,
        result.events,
        cycles,
    )
    if cycles is None and result.cycles_note:
        summary["cycles"] = {"count": 0, "note": result.cycles_note}
    summary["resolution"] = result.resolution
    order = ["schema_version", "input", "parameters", "quality", "resolution"]
    fields = dict(summary)
    ordered = {k: fields[k] for k in [*order, *(k for k in fields if k not in order)]}
    return cast(contract.Summary, ordered)  # the same keys, in the summary file's order


def _cycles(result, log, info):
    """The cycles table of a trend export, with local times where a zone was given."""
    arrow = result.cycles.arrow(log.time_kind)
    zone = info["read"].get("timezone")
    if zone and log.time_kind == "timestamp":
        arrow = contract.with_local_times(arrow, zone)
    return arrow


def _write(result, log, info, paths: LogOutputs, outputs: OutputSet) -> None:
    """The interval table, events and cycles into the set of outputs."""
    import pyarrow.parquet as pq

    meta = {
        "haulcli.schema_version": str(contract.SCHEMA_VERSION),
        "haulcli.version": __version__,
        "haulcli.interval_s": repr(float(log.interval_s)),
        "haulcli.means": "each _mean column is the quantity at the interval's mean "
        "pressure (or stress), not the interval's mean of it",
    }
    table = result.table.replace_schema_metadata(meta)
    pq.write_table(table, outputs.path(paths.intervals), compression="snappy")
    outputs.text(paths.events, rows_csv(result.events, EVENT_COLUMNS))
    written = {paths.intervals, paths.events, paths.summary}
    if result.cycles is not None and result.cycles.count:
        cycle_meta = {"haulcli.schema_version": str(contract.SCHEMA_VERSION)}
        cycles_csv, cycles_parquet = outputs.path(paths.cycles), outputs.path(paths.cycles_parquet)
        write_cycles(_cycles(result, log, info), cycles_csv, cycles_parquet, cycle_meta)
        written |= {paths.cycles, paths.cycles_parquet}
    for stale in paths.data_files():  # a 1 Hz run's files of the same stem, if any
        if stale not in written:
            outputs.remove(stale)
