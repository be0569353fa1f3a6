"""haulcli as a library: analyze a log, check one, run a fleet's batch, write reports,
compare outputs, read a log, run the two-mass model, from Python.

The functions here are what the command line does, for notebooks and scripts::

    >>> import haulcli
    >>> result = haulcli.analyze("sample_logs/cycle.csv")
    >>> result.seconds.num_rows            # one row per second per strut
    4000
    >>> result.summary["cycles"]["policy"]["verdict"]
    'pass'

A source is a path of any format the readers take (CSV, Parquet, Excel; wide or long
layout), or a pandas or polars DataFrame or a pyarrow Table in any layout the readers
take (written to a temporary Parquet file and read as one, so every alias, unit and
time form a file may hold works the same). The keyword options are the command line's
in snake case (``max_gap``, ``ground_mode``, ``target_payload``, ``units``,
``column_map``, …). The log is read in chunks as the command line reads it: with
``seconds=False`` memory stays flat whatever its length; with ``seconds=True`` the
per-second table is memory-mapped from the Parquet file the analysis wrote.

Bad input raises :class:`haulcli.errors.HaulError` (a log the data stopped:
:class:`AnalysisError`, whose ``problems`` lists every problem as ``haulcli check``
does; a wrong option or option combination: :class:`haulcli.errors.UsageError`, whose
``field`` names the keyword). A keyword no call takes is a ``TypeError`` naming those
it takes.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
import weakref
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from haulcli.contract import DEFAULT_MAX_GAP, FleetOutputs, LogOutputs, Summary
from haulcli.errors import HaulError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    import pandas as pd
    import polars as pl
    import pyarrow as pa

    from haulcli.comparison import Comparison
    from haulcli.fleet import LogResult
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import Ground, Truck

    #: What :func:`analyze` and :func:`read_log` read: a log's path, or its table.
    LogSource: TypeAlias = str | Path | pd.DataFrame | pl.DataFrame | pa.Table

__all__ = [
    "AnalysisError",
    "BatchResult",
    "CheckResult",
    "Result",
    "analyze",
    "batch",
    "check",
    "compare",
    "read_log",
    "report",
    "simulate",
]

#: Read options by their keyword names (:class:`haulcli.jobs.ReadOptions`).
_READ = (
    "units",
    "column_map",
    "machine",
    "strict",
    "max_bad_fraction",
    "timezone",
    "time_format",
    "dayfirst",
    "resample",
    "delimiter",
    "decimal",
    "sheet",
    "skip_rows",
    "positions",
    "positions_tolerance",
)


class AnalysisError(HaulError):
    """The data stopped the analysis of a log; ``problems`` says why (every problem, as
    dicts with ``file``, ``row``, ``column``, ``severity``, ``kind``, ``message``,
    ``value``), ``summary`` holds what the failed run's summary file holds."""

    def __init__(self, message: str, problems: list[dict], summary: Summary):
        super().__init__(message)
        self.problems, self.summary = problems, summary


@dataclass
class Result:
    """What :func:`analyze` found: the tables and the summary of one log.

    Attributes
    ----------
    seconds : pyarrow.Table or None
        The per-second long table in the contract's schema (docs/outputs.md), one row per
        second per position; None with ``seconds=False``.
    events : pyarrow.Table
        Bottoming-out events (``<stem>.events.csv``).
    cycles : pyarrow.Table
        Haul cycles (``<stem>.cycles.parquet``, typed as
        :func:`haulcli.contract.cycles_schema`; no rows for a log without any).
    summary : dict
        What ``<stem>.summary.json`` holds.
    problems : list of dict
        Every problem found (warnings: the log was analyzed).
    road : pyarrow.Table or None
        What each road segment did to the truck (``<stem>.road.parquet``): a log with
        positions, or ``road=True``; None otherwise.
    intervals : pyarrow.Table or None
        A VIMS trend export's interval table (``<stem>.intervals.parquet``: per interval
        and position, each quantity's exact min and max and its value at the mean
        pressure; docs/outputs.md, "Trend exports"), whose ``seconds`` is None; None
        for a log of seconds.
    files : list of pathlib.Path
        The files the analysis wrote, in a temporary folder kept while the result lives;
        :meth:`write` copies them.
    """

    seconds: pa.Table | None
    events: pa.Table
    cycles: pa.Table
    summary: Summary
    problems: list[dict]
    road: pa.Table | None = None
    intervals: pa.Table | None = None
    files: list[Path] = field(default_factory=list, repr=False)
    _folder: Any = field(default=None, repr=False)

    def write(self, folder: str | os.PathLike[str]) -> list[Path]:
        """Write the same set of files ``haulcli analyze`` writes into ``folder``
        (created if missing), each one atomically; return their paths."""
        from haulcli.io.writers import atomic_path

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        written = []
        for source in self.files:
            target = folder / source.name
            with atomic_path(target) as tmp:
                shutil.copyfile(source, tmp)
            written.append(target)
        return written


def _source_path(source: LogSource, folder: Path, name: str) -> tuple[str, str]:
    """A path the readers take for ``source``, and the name the summary gives it."""
    if isinstance(source, str | Path):
        return str(source), str(source)
    table = _as_arrow(source)
    import pyarrow.parquet as pq

    path = folder / f"{name}.parquet"
    pq.write_table(table, path)
    return str(path), path.name


def _as_arrow(source: object) -> pa.Table:
    """A pandas or polars DataFrame, or a pyarrow Table, as a pyarrow Table."""
    import pyarrow as pa

    if isinstance(source, pa.Table):
        return source
    if hasattr(source, "to_arrow"):  # polars
        return source.to_arrow()
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        pass
    else:
        if isinstance(source, pd.DataFrame):
            return pa.Table.from_pandas(source, preserve_index=False)
    raise HaulError(
        f"source: expected a path, a pandas or polars DataFrame or a pyarrow Table, "
        f"not {type(source).__name__}",
        field="source",
    )


def _options(
    truck: str | Truck,
    ground: str,
    ground_profile: str | Ground | None,
    options: dict[str, Any],
    call: Callable[..., Any],
) -> tuple[Truck, Options, ReadOptions]:
    """The truck profile, analysis options and read options of a call (``call``, the
    function whose keywords they are)."""
    from haulcli.errors import UsageError
    from haulcli.pipeline import Options
    from haulcli.profiles import Ground, Truck, load_ground, load_truck

    known = {f.name for f in dataclasses.fields(Options)} - {"ground", "ground_profile"}
    _refuse_unknown(options, known | set(_READ), call)
    read = _read_options(options)
    if isinstance(ground_profile, str):
        ground_profile = load_ground(ground_profile)
    elif ground_profile is not None and not isinstance(ground_profile, Ground):
        raise UsageError(
            "ground_profile: expected a ground profile name, path or Ground",
            field="ground_profile",
        )
    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    analysis = Options(ground=ground, ground_profile=ground_profile, **options)
    return profile, analysis, read


def _refuse_unknown(options: dict[str, Any], known: set[str], call: Callable[..., Any]) -> None:
    """A TypeError for a keyword option not in ``known``, naming every keyword ``call``
    takes (``known`` and its own keyword-only parameters)."""
    unknown = sorted(set(options) - known)
    if unknown:
        every = known | set(call.__kwdefaults__ or {})
        raise TypeError(
            f"unexpected keyword option {unknown[0]!r}: expected one of {', '.join(sorted(every))}"
        )


def _read_options(options: dict[str, Any]) -> ReadOptions:
    """The read options among ``options`` (taken out of it), validated
    (:class:`haulcli.jobs.ReadOptions`: a wrong value is a UsageError)."""
    from haulcli.jobs import ReadOptions

    read = {k: options.pop(k) for k in _READ if k in options}
    if "column_map" in read and read["column_map"] is None:
        read["column_map"] = {}
    return ReadOptions(**read)


def _relabel(summary: dict[str, Any], path: str, label: str) -> None:
    """A table source's summary names it (``label``), not its temporary file (``path``):
    the input's file and every problem's."""
    if label == path:
        return
    summary["input"]["file"] = label
    for problem in summary.get("problems") or ():
        if problem.get("file") == path:
            problem["file"] = label


def analyze(
    source: LogSource,
    *,
    truck: str | Truck = "cat-797b",
    ground: str = "rigid",
    ground_profile: str | Ground | None = None,
    seconds: bool = True,
    name: str = "log",
    **options: Any,
) -> Result:
    """Analyze one log as ``haulcli analyze`` does and return its tables and summary.

    Parameters
    ----------
    source : str, pathlib.Path, pandas.DataFrame, polars.DataFrame or pyarrow.Table
        The log: a file of any format the readers take, or a table in any layout they
        take (wide or long; times, units and column names as a file would hold them).
    truck : str or Truck
        A truck profile name, a TOML path, or a :class:`~haulcli.profiles.Truck`.
    ground : str
        ``rigid`` or ``oilsand``.
    ground_profile : str, Ground or None
        The oil-sand ground profile (name, TOML path or :class:`~haulcli.profiles.Ground`).
    seconds : bool
        Keep the per-second table (``False``: events, cycles and summary only; memory
        flat on any length).
    name : str
        The stem of a table source's outputs (a path's is its file name's).
    **options
        The analysis options of :class:`haulcli.pipeline.Options` (``ground_mode``,
        ``passes``, ``max_gap``, ``target_payload``, ``balance``, ``bands``,
        ``payload_calibration``, ``cycle_columns``, ``reference``, ``road``,
        ``segment_m``, ``crs``) and the read options of :class:`haulcli.jobs.ReadOptions`
        (``units``, ``column_map``, ``machine``, ``strict``, ``max_bad_fraction``,
        ``timezone``, ``time_format``, ``dayfirst``, ``resample``, ``delimiter``,
        ``decimal``, ``sheet``, ``skip_rows``, ``positions``, ``positions_tolerance``).

    Returns
    -------
    Result

    Raises
    ------
    AnalysisError
        The data stopped the analysis (its ``problems`` say why).
    haulcli.errors.HaulError
        A file or profile that cannot be read, a wrong option (UsageError).
    """
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from haulcli.jobs import analyze_log

    profile, analysis, read = _options(truck, ground, ground_profile, dict(options), analyze)
    holder = tempfile.TemporaryDirectory(prefix="haulcli-")
    folder = Path(holder.name)
    path, label = _source_path(source, folder, name)
    out = folder / "out"
    out.mkdir()
    job = analyze_log(path, out, profile, analysis, read, "parquet" if seconds else "none")
    from haulcli.io.writers import dumps_json

    summary = json.loads(dumps_json(job.summary))
    if label != path:  # a table source: its summary names it, not the temporary file
        _relabel(summary, path, label)
        target = next(p for p in out.iterdir() if p.name.endswith(LogOutputs.SUMMARY))
        target.write_text(dumps_json(summary), encoding="utf-8")
    if job.failed:
        holder.cleanup()
        first = job.problems.listed[0].message if job.problems.listed else "see the problems"
        raise AnalysisError(
            f"{label}: the data stopped the analysis ({first})", summary["problems"], summary
        )
    files = sorted(p for p in out.iterdir() if p.is_file())

    def table(suffix: str) -> pa.Table | None:
        found = [p for p in files if p.name.endswith(suffix)]
        if not found:
            return None
        if suffix.endswith(".parquet"):
            return pq.read_table(found[0], memory_map=True)
        return pacsv.read_csv(found[0])

    result = Result(
        seconds=table(LogOutputs.SECONDS_PARQUET) if seconds else None,
        events=table(LogOutputs.EVENTS),
        cycles=_cycles(table(LogOutputs.CYCLES_PARQUET), summary),
        summary=summary,
        problems=summary["problems"],
        road=table(LogOutputs.ROAD),
        intervals=table(LogOutputs.INTERVALS),
        files=files,
        _folder=holder,
    )
    weakref.finalize(result, holder.cleanup)
    return result


def _cycles(found: pa.Table | None, summary: Summary) -> pa.Table:
    """The cycles table, an empty one of the contract's schema where there is none."""
    if found is not None:
        return found
    from haulcli.contract import cycles_schema

    return cycles_schema((summary.get("input") or {}).get("time") or "timestamp").empty_table()


@dataclass
class CheckResult:
    """What :func:`check` found in a log: every problem, nothing computed.

    Attributes
    ----------
    problems : list of dict
        Every problem found (``file``, ``row``, ``column``, ``severity``, ``kind``,
        ``message``, ``value``), as ``haulcli check --json`` lists them.
    summary : dict
        What ``haulcli check --json`` gives for the log: ``input`` (its format, layout,
        which column became which channel, units, time kind), ``quality`` (seconds,
        gaps, missing seconds, dropped samples, problem counts) and ``problems``.
    """

    problems: list[dict]
    summary: Summary

    @property
    def failed(self) -> bool:
        """Whether a problem would stop the analysis (``haulcli check`` exits 1)."""
        return bool((self.summary.get("quality") or {}).get("errors"))

    @property
    def ok(self) -> bool:
        """Whether the log can be analyzed (warnings allowed): not :attr:`failed`."""
        return not self.failed


def check(
    source: LogSource,
    *,
    max_gap: float = DEFAULT_MAX_GAP,
    name: str = "log",
    **read_options: Any,
) -> CheckResult:
    """Check one log as ``haulcli check`` does: every problem in its data, all at once,
    nothing computed and nothing written.

    Parameters
    ----------
    source : str, pathlib.Path, pandas.DataFrame, polars.DataFrame or pyarrow.Table
        As :func:`analyze` takes it; a path that cannot be read is a problem of the
        result (``unreadable``), as in ``analyze``.
    max_gap : float
        Gaps longer than this are reported. [s]
    name : str
        The name of a table source in the problems and the summary (``<name>.parquet``).
    **read_options
        The read options of :class:`haulcli.jobs.ReadOptions`, as :func:`analyze`
        takes them (``units``, ``column_map``, ``machine``, ``strict``,
        ``max_bad_fraction``, ``timezone``, ``time_format``, ``dayfirst``,
        ``resample``, ``delimiter``, ``decimal``, ``sheet``, ``skip_rows``,
        ``positions``, ``positions_tolerance``). A ``positions`` file is checked as
        ``analyze`` checks it before any log: one that serves no log is refused.

    Returns
    -------
    CheckResult
        Its ``problems``, ``summary``, ``ok`` and ``failed``.

    Raises
    ------
    TypeError
        A keyword that is not a read option (the message names those that are).
    haulcli.errors.UsageError
        A wrong option value (its ``field`` names the keyword).
    """
    from haulcli.io.writers import dumps_json
    from haulcli.jobs import check_log, check_positions_input
    from haulcli.pipeline import Options

    options = dict(read_options)
    _refuse_unknown(options, set(_READ), check)
    read = _read_options(options)
    Options(max_gap=max_gap)  # the analysis's own test of a longest gap
    check_positions_input(read)
    with tempfile.TemporaryDirectory(prefix="haulcli-") as tmp:
        path, label = _source_path(source, Path(tmp), name)
        found = check_log(path, read, max_gap)
    summary = json.loads(dumps_json(found.summary))
    _relabel(summary, path, label)
    return CheckResult(summary["problems"], summary)


@dataclass
class BatchResult:
    """What :func:`batch` did: each log's result, and the fleet tables written.

    Attributes
    ----------
    logs : list of haulcli.fleet.LogResult
        One per log, in the order found: ``log``, ``file``, ``status`` (``ok``
        analyzed, ``skipped`` up to date, ``failed`` the data stopped it, ``error`` it
        could not be analyzed, ``stopped``), ``message`` and ``reason`` (why not),
        ``seconds``, ``truck_id``, ``first``, ``warnings``.
    summary : dict
        The fleet summary (``fleet/summary.json``: the logs, cycles, loads, the
        10/10/20 verdict, the struts flagged, the options).
    policy, struts : list of dict
        The rows of ``fleet/policy.csv`` and ``fleet/struts.csv``.
    fleet : haulcli.contract.FleetOutputs
        The fleet folder's paths (``fleet.cycles``, ``fleet.logs``, ``fleet.policy``,
        ``fleet.struts``, ``fleet.damage``, ``fleet.summary``, ``fleet.road`` ...).
    files : list of pathlib.Path
        The fleet tables, the road files (``road=True``) and the reports written
        (``report=True``).
    road : dict or None
        With ``road=True``: the ranked segments (``places``, a pandas DataFrame), the
        ``grid`` and the files ``written``.
    """

    logs: list[LogResult]
    summary: dict[str, Any]
    policy: list[dict]
    struts: list[dict]
    fleet: FleetOutputs
    files: list[Path] = field(default_factory=list)
    road: dict[str, Any] | None = None

    @property
    def failed(self) -> list[LogResult]:
        """The logs that could not be analyzed (``haulcli batch`` exits 1)."""
        return [r for r in self.logs if r.bad]

    @property
    def ok(self) -> bool:
        """Whether every log has its outputs (analyzed now, or up to date)."""
        return not self.failed


def _log_paths(logs: str | os.PathLike[str] | Iterable[str | os.PathLike[str]]) -> list[str]:
    if isinstance(logs, str | os.PathLike):
        return [os.fspath(logs)]
    return [os.fspath(log) for log in logs]


def batch(
    logs: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    truck: str | Truck = "cat-797b",
    ground: str = "rigid",
    ground_profile: str | Ground | None = None,
    jobs: int | None = None,
    executor: str = "process",
    scheduler: str | None = None,
    force: bool = False,
    truck_id_from: str | None = None,
    seconds: str = "none",
    road: bool = False,
    report: bool = False,
    **options: Any,
) -> BatchResult:
    """Analyze a fleet's logs as ``haulcli batch`` does (the same batch: in parallel,
    resumable, into ``out`` mirroring the input folders) and write the fleet tables
    into ``<out>/fleet/``.

    Parameters
    ----------
    logs : str, os.PathLike or an iterable of them
        Folders (searched recursively), glob patterns or log files.
    out : str or os.PathLike
        The output folder (created if missing).
    truck, ground, ground_profile
        As :func:`analyze` takes them.
    jobs : int or None
        Logs analyzed at once: worker processes (1: this process), or a LocalCluster's
        workers with ``executor="dask"`` (default: the CPU count).
    executor : str
        ``process`` (a pool on this machine) or ``dask`` (``pip install
        'haulcli[dask]'``).
    scheduler : str or None
        With ``executor="dask"``, the scheduler of a running cluster
        (``tcp://host:8786``); a LocalCluster without it.
    force : bool
        Analyze every log again, even those up to date (same input bytes, haulcli
        version and options).
    truck_id_from : str or None
        A pattern whose first group is the truck id in a log's file name.
    seconds : str
        The per-second tables: ``none`` (the default, the fast path), ``parquet`` or
        ``csv``.
    road : bool
        Also rank the fleet's road segments (``fleet/road.*``).
    report : bool
        Also write every log's report and the fleet's (as :func:`report` does); a log
        skipped as up to date keeps its report where that is newer than its outputs.
    **options
        The analysis and read options :func:`analyze` takes, but ``positions`` (a
        fleet's logs each carry their own).

    Returns
    -------
    BatchResult
        Each log's result and the fleet's tables. A log that cannot be analyzed is
        among ``failed`` with the reason, the others are analyzed all the same.

    Raises
    ------
    TypeError
        A keyword no option has (the message names those there are).
    haulcli.errors.UsageError
        A wrong option (its ``field`` names the keyword), before any work is done.
    haulcli.errors.HaulError
        No logs where ``logs`` say; two logs that would write the same outputs.
    """
    from haulcli.errors import UsageError
    from haulcli.fleet.run import run_batch

    # road: each log's segments tallied (as analyze), and the fleet's ranked from them
    call = dict(options, road=road)
    profile, analysis, read = _options(truck, ground, ground_profile, call, batch)
    if read.positions is not None:
        raise UsageError(
            "positions: one positions file is one log's; batch joins each log's own "
            "positions columns (analyze a log with its positions file instead)",
            field="positions",
        )
    done = run_batch(
        _log_paths(logs),
        Path(out),
        profile,
        analysis,
        read,
        fmt=seconds,
        force=force,
        truck_id_from=truck_id_from,
        jobs=jobs,
        executor=executor,
        scheduler=scheduler,
        road=road,
        report=report,
    )
    fleet = FleetOutputs(done.work.fleet_folder)
    files = [fleet.folder / name for name in fleet.TABLES if (fleet.folder / name).is_file()]
    if done.road is not None:
        files += [Path(p) for p in done.road.get("written", [])]
    if done.reports is not None:
        files += [f for _, written in done.reports["logs"] for f in written]
        files += list(done.reports["fleet"])
    tables = done.tables
    return BatchResult(
        done.results, tables["summary"], tables["policy"], tables["struts"], fleet, files, done.road
    )


def report(
    outdir: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    timezone: str | None = None,
) -> list[Path]:
    """Write the reports of an output folder as ``haulcli report`` does: every log's
    ``<stem>.report.html`` (self-contained), ``<stem>.report.md`` and figures, and
    ``fleet.report.html`` for a batch's fleet, drawn from the summaries, envelopes and
    fleet tables (the model is not run again).

    Parameters
    ----------
    outdir : str or os.PathLike
        The output folder of :func:`analyze` (``Result.write``) or :func:`batch`.
    out : str, os.PathLike or None
        Where the reports go, mirroring the folders below ``outdir`` (default: beside
        the outputs).
    timezone : str or None
        Give times also on this IANA zone's clock (default: the ``timezone`` each log
        was analyzed with).

    Returns
    -------
    list of pathlib.Path
        The files written: each log's, then the fleet's.

    Raises
    ------
    haulcli.errors.UsageError
        ``timezone`` is not a time zone, ``out`` cannot be written (``field`` names it).
    haulcli.errors.HaulError
        ``outdir`` is not an output folder; a summary below it cannot be read (the
        reports of the others are written, and the error's ``details`` name each).
    """
    from haulcli.reports.build import write_reports

    done = write_reports(outdir, out, timezone)
    files = [f for _, written in done["logs"] for f in written] + list(done["fleet"])
    if done["skipped"]:
        raise HaulError(
            f"{outdir}: {len(done['skipped'])} of the summaries could not be reported "
            f"({len(files)} files written for the others)",
            list(done["skipped"]),
        )
    return files


def compare(
    expected: str | os.PathLike[str],
    actual: str | os.PathLike[str],
    *,
    rtol: float = 1e-9,
    atol: float = 1e-12,
) -> Comparison:
    """Compare two outputs (files, or folders of them file by file) as ``haulcli
    compare`` does: cells as typed values, numbers within ``atol + rtol·|expected|``,
    a summary's differences by key path.

    Parameters
    ----------
    expected, actual : str or os.PathLike
        The golden output and the new one, of the same kind.
    rtol, atol : float
        The relative and absolute tolerance for numbers.

    Returns
    -------
    haulcli.comparison.Comparison
        Its ``differences`` (each with ``file``, ``what`` and ``detail``), the files
        ``compared``, and ``same``.

    Raises
    ------
    haulcli.errors.UsageError
        A tolerance below 0 (``field`` ``rtol`` or ``atol``).
    haulcli.errors.HaulError
        A path that is missing (``field`` ``expected`` or ``actual``), a file compared
        with a folder, a folder without outputs, a file that cannot be read.
    """
    from haulcli.comparison import compare as compare_outputs

    return compare_outputs(Path(expected), Path(actual), rtol, atol)


def read_log(
    source: LogSource, *, max_gap: float = DEFAULT_MAX_GAP, **read_options: Any
) -> pa.Table:
    """A log in the canonical per-second form the analysis reads: ``time``, the strut
    pressures ``LF``, ``RF``, ``LR``, ``RR`` [kPa] and, where the log has them,
    ``speed`` [km/h], ``payload`` [t] and ``cycle``; one row per second the screen
    kept, a pressure null where it was not valid (blank, text, implausible ...).

    Parameters
    ----------
    source
        As :func:`analyze` takes it.
    max_gap : float
        Gaps longer than this are reported (as ``haulcli check --max-gap``). [s]
    **read_options
        The read options of :class:`haulcli.jobs.ReadOptions`.

    Raises
    ------
    AnalysisError
        The log has errors (its ``problems`` list them all).
    """
    import numpy as np
    import pyarrow as pa

    from haulcli.io.readers import LogReader
    from haulcli.io.validation import Problems, Screen
    from haulcli.profiles import POSITIONS

    options = dict(read_options)
    _refuse_unknown(options, set(_READ), read_log)
    read = _read_options(options)
    with tempfile.TemporaryDirectory(prefix="haulcli-") as tmp:
        path, label = _source_path(source, Path(tmp), "log")
        problems = Problems(path, strict=read.strict)
        reader = LogReader(
            path, problems, read.units, read.column_map, read.machine, **read.reader_options()
        )
        parts = []
        try:
            screen = Screen(problems, max_gap, reader.columns, read.max_bad_fraction)
            for chunk in reader.chunks():
                screened = screen(chunk)
                keep = screened.keep
                columns = {"time": chunk.time.filter(pa.array(keep))}
                for p in POSITIONS:
                    values = chunk.pressure[p][keep]
                    columns[p] = pa.array(values, mask=~screened.valid[p][keep])
                for key, values in chunk.optional.items():
                    columns[key] = pa.array(np.asarray(values)[keep], from_pandas=True)
                parts.append(pa.table(columns))
            screen.finish(reader.units)
        finally:
            reader.close()
        if problems.errors:
            listed = [p.as_dict() for p in problems.listed]
            first = listed[0]["message"] if listed else "see the problems"
            raise AnalysisError(f"{label}: the log has errors ({first})", listed, {})
        if not parts:
            raise AnalysisError(f"{label}: no data row", [], {})
        return pa.concat_tables(parts, promote_options="default")


def simulate(
    *,
    truck: str | Truck = "cat-797b",
    position: str = "LR",
    strut_force_kn: float | None = None,
    load_g: float | None = None,
    bump_m: float | None = None,
    step_m: float | None = None,
    start_s: float = 0.5,
    length_s: float = 0.25,
    duration_s: float = 3.0,
    thesis_config: bool = False,
) -> pd.DataFrame:
    """Run the thesis's two-mass model ([7.2]–[7.3]) of one strut over a bump, a pothole
    (``bump_m`` < 0) or a step, and return its response as a pandas DataFrame
    (``time_s``, ``road_m``, ``strut_travel_m``, ``stroke_m``, ``tire_deflection_m``,
    ``tire_force_kn``, ``sprung_acceleration_m_s2``) with the peaks in ``.attrs["peaks"]``.

    Parameters
    ----------
    truck : str or Truck
        A truck profile name, a TOML path or a :class:`~haulcli.profiles.Truck`.
    position : str
        LF, RF, LR or RR.
    strut_force_kn, load_g : float
        The static strut load: a force [kN], or a share of the profile's 1 g force (one
        of the two; default 1 g).
    bump_m, step_m : float
        The road input: the bump's height [7.4]–[7.5] (negative: a pothole), or a step.
        [m]
    start_s, length_s, duration_s : float
        When the input starts, how long a bump lasts, how long the run is. [s]
    thesis_config : bool
        m2 = m1 and one tire's k2, as the thesis ran it.

    Raises
    ------
    haulcli.errors.HaulError
        A load the model cannot take, two loads or two inputs given.
    """
    from haulcli import simulation
    from haulcli.errors import UsageError
    from haulcli.profiles import Truck, load_truck

    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    if strut_force_kn is not None and load_g is not None:
        raise UsageError(
            "strut_force_kn and load_g: give one static load, not both", field="strut_force_kn"
        )
    if position not in profile.struts:
        raise UsageError(
            f"position {position!r}: expected one of {', '.join(profile.struts)}",
            field="position",
        )
    force = (
        strut_force_kn
        if strut_force_kn is not None
        else (1.0 if load_g is None else load_g) * profile.strut(position).force_1g_kn
    )
    if bump_m is not None and step_m is not None:
        raise UsageError("bump_m and step_m: give one road input, not both", field="bump_m")
    if step_m is not None:
        road = simulation.step_road(step_m, start_s, duration_s)
    else:
        height = 0.0 if bump_m is None else bump_m
        road = simulation.bump_road(height, start_s, length_s, duration_s)
    setup = simulation.setup(profile, position, float(force), thesis_config)
    outcome = simulation.run(setup, road)
    frame = outcome.table
    frame.attrs["peaks"] = outcome.peaks
    frame.attrs["parameters"] = simulation.parameters(setup, road)
    return frame
