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

Each command of the command line is one call here too (:func:`analyze_log` streaming one
log into a folder, :func:`check_log`, :func:`sample`, :func:`validate_model`,
:func:`calibrate_ground`, :func:`calibrate_payload`, :func:`simulate_strut`,
:func:`sweep`, :func:`road`, :func:`write_reports`, :func:`export_profile` ...): the
command parses its options, makes the call and prints what it returns.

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
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from haulcli.contract import DEFAULT_MAX_GAP, FleetOutputs, LogOutputs, Summary
from haulcli.errors import HaulError

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    import pandas as pd
    import polars as pl
    import pyarrow as pa

    from haulcli.fleet import Batch, LogResult
    from haulcli.fleet.executors import Runner
    from haulcli.io.columns import PRESSURE_UNITS, RESAMPLE_METHODS
    from haulcli.io.cycle_file import cycle_rows
    from haulcli.io.validation import Problems
    from haulcli.jobs import ReadOptions
    from haulcli.jobs import Result as LogRun
    from haulcli.pipeline import Options
    from haulcli.pipeline.simulation import SWEEPS, Road
    from haulcli.profiles import Ground, Truck
    from haulcli.reports.comparison import Comparison
    from haulcli.reports.fields import field_groups as summary_fields
    from haulcli.synth.cycles import FAULTS, SCENARIOS
    from haulcli.thesis import Check

    #: What :func:`analyze` and :func:`read_log` read: a log's path, or its table.
    LogSource: TypeAlias = str | Path | pd.DataFrame | pl.DataFrame | pa.Table

__all__ = [
    "FAULTS",
    "PRESSURE_UNITS",
    "RESAMPLE_METHODS",
    "SCENARIOS",
    "SWEEPS",
    "AnalysisError",
    "BatchPlan",
    "BatchResult",
    "CheckResult",
    "GroundCalibration",
    "LogRun",
    "ModelValidation",
    "Options",
    "PayloadCalibration",
    "Problems",
    "ReadOptions",
    "Reports",
    "Result",
    "RouteSample",
    "Simulation",
    "SweepResult",
    "TruckFitted",
    "Road",
    "analysis_options",
    "analyze",
    "analyze_log",
    "batch",
    "calibrate_ground",
    "calibrate_payload",
    "check",
    "check_executor",
    "check_log",
    "check_out",
    "compare",
    "cycle_rows",
    "draw_log",
    "export_profile",
    "find_logs",
    "fit_truck",
    "load_from_log",
    "logs_to_analyze",
    "parse_unit",
    "read_log",
    "read_options",
    "report",
    "road",
    "road_input",
    "road_summary",
    "sample",
    "sample_format",
    "sample_route",
    "simulate",
    "simulate_strut",
    "summary_fields",
    "sweep",
    "to_json",
    "validate_model",
    "write_reports",
]

#: Names this module gives from the rooms that hold them, loaded on first use (so
#: ``import haulcli.api`` stays light): the option types, and the values options take.
_LAZY = {
    "ReadOptions": ("haulcli.jobs", "ReadOptions"),
    "Options": ("haulcli.pipeline", "Options"),
    "LogRun": ("haulcli.jobs", "Result"),
    "Problems": ("haulcli.io.validation", "Problems"),
    "PRESSURE_UNITS": ("haulcli.io.columns", "PRESSURE_UNITS"),
    "RESAMPLE_METHODS": ("haulcli.io.columns", "RESAMPLE_METHODS"),
    "FAULTS": ("haulcli.synth.cycles", "FAULTS"),
    "SCENARIOS": ("haulcli.synth.cycles", "SCENARIOS"),
    "SWEEPS": ("haulcli.pipeline.simulation", "SWEEPS"),
    "Road": ("haulcli.pipeline.simulation", "Road"),
    "summary_fields": ("haulcli.reports.fields", "field_groups"),
    "cycle_rows": ("haulcli.io.cycle_file", "cycle_rows"),
}


def __getattr__(name: str) -> Any:
    """The names of :data:`_LAZY`, imported where they live on first use:

    - ``ReadOptions`` (:class:`haulcli.jobs.ReadOptions`): how a log is read, checked;
      made from keywords by :func:`read_options`.
    - ``Options`` (:class:`haulcli.pipeline.Options`): how a log is analyzed, checked;
      made from keywords by :func:`analysis_options`.
    - ``LogRun``: what :func:`analyze_log` and :func:`check_log` give for one log
      (``file``, ``problems``, ``summary``, ``outputs``, ``failed``).
    - ``Problems``: every problem found in one log (``listed``, ``errors``,
      ``warnings``, ``counts``, ``file``).
    - ``PRESSURE_UNITS``, ``RESAMPLE_METHODS``: the pressure units the readers convert
      and the ways a faster log is reduced to 1 Hz (the ``units`` and ``resample``
      options).
    - ``FAULTS``, ``SCENARIOS``: the faults and scenarios :func:`sample` takes.
    - ``SWEEPS``: what :func:`sweep` varies, with its unit and tolerance.
    - ``Road``: a road input (:func:`road_input`): its ``description`` and ``duration``.
    - ``summary_fields(summary)``: the per-position quantities of an analyzed log's
      summary in their groups, each with its label, unit and format, as the reports
      show them.
    - ``cycle_rows(summary, outputs, limit)``: an analyzed log's cycle rows as dicts,
      read back from its cycles file.
    """
    if name in _LAZY:
        import importlib

        module, attribute = _LAZY[name]
        return getattr(importlib.import_module(module), attribute)
    raise AttributeError(f"module 'haulcli.api' has no attribute {name!r}")


#: Read options by their keyword names (:class:`haulcli.jobs.ReadOptions`).
_READ = (
    "units",
    "column_map",
    "machine",
    "strict",
    "max_bad_fraction",
    "keep_glitches",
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
    "positions_sheet",
    "positions_truck",
    "positions_max_gap",
    "positions_offset",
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

    def plot(self, *which: str) -> dict[str, Any]:
        """The log's figures as matplotlib figures (``matplotlib.figure.Figure``), by key:
        ``struts`` (pressure and available stroke), ``tires``, ``oilsand``, ``worst``
        (the worst seconds), ``stroke-deflection``, ``intervals`` (a trend export),
        ``cycles``, ``rainflow`` (those the log has), drawn from the outputs as
        ``analyze --plot`` draws them; ``which`` picks some (all by default). Show one in
        a notebook by leaving it last in a cell, or save it with ``savefig``.

        Raises
        ------
        ValueError
            A key of ``which`` that is no figure's.
        """
        from haulcli.reports.build import LOG_FIGURES, figures_of

        keys = [key for key, _, _ in LOG_FIGURES]
        for key in which:
            if key not in keys:
                raise ValueError(f"figure {key!r}: expected one of {', '.join(keys)}")
        summary_path = next((p for p in self.files if p.name.endswith(LogOutputs.SUMMARY)), None)
        if summary_path is None:
            return {}
        made = figures_of(LogOutputs.beside(summary_path), json.loads(json.dumps(self.summary)))
        return {k: f for k, f in made.items() if not which or k in which}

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
    read_keywords = {k: options.pop(k) for k in _READ if k in options}
    # checked in the command line's order: the truck, the analysis, then the reading
    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    if isinstance(ground_profile, str):
        ground_profile = load_ground(ground_profile)
    elif ground_profile is not None and not isinstance(ground_profile, Ground):
        raise UsageError(
            "ground_profile: expected a ground profile name, path or Ground",
            field="ground_profile",
        )
    analysis = Options(ground=ground, ground_profile=ground_profile, **options)
    read = _read_options(read_keywords)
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
    if "column_map" in read:
        read["column_map"] = _column_map(read["column_map"])
    return ReadOptions(**read)


def _column_map(given: Any) -> dict[str, str]:
    """A ``column_map`` as a mapping of channel to column: a mapping as given, or
    ``CHANNEL=COLUMN`` strings (as the command line's ``--map`` takes them)."""
    if given is None:
        return {}
    if isinstance(given, str):
        given = [given]
    if isinstance(given, Mapping):
        return dict(given)
    from haulcli.io.plan import parse_column_map

    return parse_column_map(list(given))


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
        ``seconds``, ``truck_id``, ``first``, ``warnings``, ``report_s`` (the seconds
        its worker spent drawing its report, ``report=True``) and ``report_error``.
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
    workers: int = 1
    """The logs analyzed at once (worker processes, or a cluster's workers)."""

    @property
    def seconds(self) -> int:
        """The log-seconds analyzed in this run (the logs skipped as up to date not
        counted)."""
        from haulcli.fleet import log_seconds

        return log_seconds(self.logs)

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


def check_executor(executor: str = "process", scheduler: str | None = None) -> None:
    """Refuse an executor :func:`batch` cannot run here, before any work is done: an
    unknown one, a ``scheduler`` without ``executor="dask"``, dask not installed.

    Raises
    ------
    haulcli.errors.UsageError
        Its ``field`` ``executor`` or ``scheduler``.
    """
    from haulcli.fleet import check_executor as check

    check(executor, scheduler)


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
    retry_failed: bool = False,
    truck_id_from: str | None = None,
    seconds: str = "none",
    road: bool = False,
    report: bool = False,
    run: Callable[[BatchPlan], list[LogResult]] | None = None,
    roads: str | os.PathLike[str] | None = None,
    fleet_file: str | os.PathLike[str] | None = None,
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
    retry_failed : bool
        Analyze again the logs the data stopped last time, although their bytes, the
        haulcli version and the options are as they were (else they are not tried again).
    truck_id_from : str or None
        A pattern whose first group is the truck id in a log's file name.
    seconds : str
        The per-second tables: ``none`` (the default, the fast path), ``parquet`` or
        ``csv``.
    road : bool
        Also rank the fleet's road segments (``fleet/road.*``).
    roads : str or os.PathLike or None
        A road network (GeoJSON or GeoPackage lines with a name) the ranked places are
        named by (road and chainage; as :func:`road`); implies ``road``.
    report : bool
        Also write every log's report and the fleet's (as :func:`report` does); a log
        skipped as up to date keeps its report where that is newer than its outputs.
    run : callable or None
        Runs the planned batch in place of the library (``haulcli batch`` runs it so,
        for its progress and messages): given the :class:`BatchPlan`, it calls
        ``plan.run`` and returns its results.
    fleet_file : str, os.PathLike or None
        A fleet file (CSV: ``truck_id``, ``profile``, optional ``model`` and ``site``):
        each truck's logs analyzed with its profile (:mod:`haulcli.fleet.trucks`), the
        fleet's policy also per model; a truck without a row uses ``truck``.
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
    from haulcli.fleet import check_executor
    from haulcli.fleet.run import run_batch

    check_executor(executor, scheduler)  # first: where the logs go, before how
    # road: each log's segments tallied (as analyze), and the fleet's ranked from them
    if roads is not None:  # the places named: the fleet's road files are made
        road = True
        _check_roads(roads)
    call = dict(options, road=road)
    profile, analysis, read = _options(truck, ground, ground_profile, call, batch)
    if read.positions is not None:
        from haulcli.jobs import check_positions_input

        check_positions_input(read)  # read once here, and once in each worker process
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
        run=None if run is None else lambda work, runner: run(BatchPlan(work, runner)),
        roads=None if roads is None else os.fspath(roads),
        trucks=None if fleet_file is None else str(fleet_file),
        retry_failed=retry_failed,
    )
    fleet = FleetOutputs(done.work.fleet_folder)
    files = [fleet.folder / name for name in fleet.TABLES if (fleet.folder / name).exists()]
    if done.road is not None:
        files += [Path(p) for p in done.road.get("written", [])]
    if done.reports is not None:
        drawn = {r.log for r in done.results if r.report_s > 0}  # by the workers
        for job in done.work.jobs():
            if job.log in drawn:
                files += [p for p in (job.outputs.html, job.outputs.markdown) if p.is_file()]
        files += [f for _, written in done.reports["logs"] for f in written]
        files += list(done.reports["fleet"])
    tables = done.tables
    return BatchResult(
        done.results,
        tables["summary"],
        tables["policy"],
        tables["struts"],
        fleet,
        files,
        done.road,
        done.workers,
    )


class BatchPlan:
    """A batch :func:`batch` has planned, given to its ``run``: the logs found, what to
    say of them, and the run itself.

    Attributes
    ----------
    files : list of str
        The logs, in the order found.
    notes : list of str
        What the planning noticed (a pattern that matched nothing ...): warnings.
    redo_reason : str or None
        Why every log is analyzed again (the options or the haulcli version changed
        since the outputs there were written); None otherwise.
    """

    def __init__(self, work: Batch, runner: Runner):
        self._work, self._runner = work, runner
        self.files = [f.path for f in work.found]
        self.notes = list(work.notes)
        self.redo_reason = work.redo_reason
        self._stamps = work.summary_stamps()

    def run(
        self,
        on_result: Callable[[LogResult], None] | None = None,
        *,
        check: Callable[[], None] | None = None,
    ) -> list[LogResult]:
        """Run the batch: each log's result, in the order found, given to ``on_result``
        as it comes; ``check`` is called at every chunk of a log analyzed in this
        process (where a stop asked for may be raised)."""
        from haulcli.fleet.worker import CHUNK_CHECK

        before, CHUNK_CHECK["check"] = CHUNK_CHECK["check"], check
        try:
            return self._work.run(self._runner, on_result)
        finally:  # a later batch of this process checks nothing of this one's
            CHUNK_CHECK["check"] = before

    def done(self, finished: Iterable[LogResult]) -> int:
        """The logs done (analyzed, up to date, or stopped by their data) of a run
        stopped midway: those ``finished`` said, and those a worker finished whose
        result had not come back yet."""
        files = {r.file for r in finished if r.status in ("ok", "skipped", "failed")}
        return len(files | self._work.written_since(self._stamps))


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
    haulcli.reports.comparison.Comparison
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
    from haulcli.reports.comparison import compare as compare_outputs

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
            screen = Screen(
                problems, max_gap, reader.columns, read.max_bad_fraction, read.keep_glitches
            )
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
    from haulcli.errors import UsageError
    from haulcli.pipeline import simulation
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


# -- the calls the command line's commands make, one a command --------------------------


def to_json(data: Any) -> str:
    """``data`` as JSON the way haulcli writes its outputs: keys in the order given, NaN
    as null, two-space indent, a final newline (byte-stable), as ``--json`` prints it."""
    from haulcli.io.writers import dumps_json

    return dumps_json(data)


def parse_unit(value: str) -> tuple[str, str]:
    """One ``units`` value as (kind, unit): ``psi`` is ``("pressure", "psi")``,
    ``speed=mph`` ``("speed", "mph")``.

    Raises
    ------
    haulcli.errors.UsageError
        A value that is no unit the readers take (``field`` ``units``).
    """
    from haulcli.io.plan import unit_option

    return unit_option(value)


def read_options(**read: Any) -> ReadOptions:
    """How to read a log, from the read keywords :func:`analyze` takes (``units``,
    ``column_map``: a mapping or ``CHANNEL=COLUMN`` strings, ``machine``, ``strict``,
    ``max_bad_fraction``, ``timezone``, ``time_format``, ``dayfirst``, ``resample``,
    ``delimiter``, ``decimal``, ``sheet``, ``skip_rows``, ``positions``,
    ``positions_tolerance``), checked: what :func:`analyze_log` and :func:`check_log`
    take.

    Raises
    ------
    TypeError
        A keyword that is not a read option.
    haulcli.errors.UsageError
        A value that is wrong whatever the log (its ``field`` names the keyword).
    """
    _refuse_unknown(read, set(_READ), read_options)
    return _read_options(dict(read))


def analysis_options(
    *, ground: str = "rigid", ground_profile: str | Ground | None = None, **options: Any
) -> Options:
    """How to analyze a log, from the analysis keywords :func:`analyze` takes
    (``ground``, ``ground_profile`` a name, TOML path or ``Ground``, ``ground_mode``,
    ``passes``, ``max_gap``, ``target_payload``, ``balance``, ``bands``,
    ``payload_calibration``, ``cycle_columns``, ``reference``, ``road``, ``segment_m``,
    ``crs``), checked: what :func:`analyze_log` takes.

    Raises
    ------
    TypeError
        A keyword that is not an analysis option.
    haulcli.errors.UsageError
        A wrong value or combination (its ``field`` names the keyword).
    """
    from haulcli.pipeline import Options
    from haulcli.profiles import load_ground

    known = {f.name for f in dataclasses.fields(Options)} - {"ground", "ground_profile"}
    _refuse_unknown(options, known, analysis_options)
    if isinstance(ground_profile, str):
        ground_profile = load_ground(ground_profile)
    return Options(ground=ground, ground_profile=ground_profile, **options)


def find_logs(logs: Iterable[str], *, machine: str | None = None) -> list[str]:
    """The log files of ``logs`` (files as given, ``-`` for stdin; a folder the logs in
    it, sorted, never an output of haulcli's own), as ``analyze`` finds them.

    Raises
    ------
    haulcli.errors.UsageError
        A file or folder that is missing or cannot be read.
    haulcli.errors.HaulError
        A folder without logs; two logs that would write the same outputs (of
        ``machine``'s rows, in a long export).
    """
    from haulcli.jobs import find_logs as found

    return found(list(logs), machine)


def logs_to_analyze(
    logs: Iterable[str], out: str | os.PathLike[str], *, options: Options, read: ReadOptions
) -> list[str]:
    """The logs ``analyze`` analyzes into ``out`` (:func:`find_logs`), once every check
    made before any work is done has passed: each log takes the options (``reference``
    ``log`` reads a log twice, so never stdin), the ``positions`` file serves a log,
    and ``out`` is a folder that can be written (created if missing).

    Raises
    ------
    haulcli.errors.UsageError
        A check that failed (its ``field`` names the keyword).
    haulcli.errors.HaulError
        As :func:`find_logs`.
    """
    from haulcli.jobs import check_out_folder, check_positions_input, check_reference_input

    files = find_logs(logs, machine=read.machine)
    for path in files:
        check_reference_input(path, options)
    check_positions_input(read)
    check_out_folder(out)
    return files


def analyze_log(
    path: str,
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    options: Options,
    read: ReadOptions,
    seconds: str = "parquet",
    progress: Callable[[int], None] | None = None,
) -> LogRun:
    """Analyze one log file into ``out`` as ``haulcli analyze`` does, streaming: the
    per-second table is written chunk by chunk as the log is read (memory flat on any
    length), and the set of outputs appears together when it is complete (the data
    stopped it: the summary alone, every problem in it).

    Parameters
    ----------
    path : str
        The log (``-``: CSV on stdin).
    out : str or os.PathLike
        The output folder (:func:`logs_to_analyze` checks it).
    truck : Truck
        The truck profile (:func:`haulcli.profiles.load_truck`).
    options, read
        How to analyze and read it (:func:`analysis_options`, :func:`read_options`).
    seconds : str
        The per-second table's format: ``parquet``, ``csv`` or ``none``.
    progress : callable or None
        Called with the rows of each chunk done (a stop asked for may be raised there).

    Returns
    -------
    LogRun
        Its ``file``, ``problems``, ``summary``, ``outputs`` (the files written) and
        ``failed`` (the data stopped it).

    Raises
    ------
    haulcli.errors.UsageError
        An option this log does not fit (no speed channel for oil sand without a
        ground mode ...); nothing of it is written.
    OSError
        The outputs could not be written; nothing of this run's is left, the earlier
        set stays.
    """
    from haulcli.jobs import analyze_log as run

    return run(path, Path(out), truck, options, read, seconds, progress)


def draw_log(
    run: LogRun,
    out: str | os.PathLike[str],
    *,
    seconds: str = "parquet",
    machine: str | None = None,
    plot: bool = False,
    report: bool = False,
) -> None:
    """The figures (``plot``) and the HTML and Markdown reports with their figures
    (``report``) of a log :func:`analyze_log` analyzed into ``out`` (with ``seconds``
    and ``machine`` as it was), beside its outputs, drawn from its envelopes; the files
    are added to ``run.outputs``. A log the data stopped gets none."""
    if run.failed:
        return
    from haulcli.jobs import add_extras

    add_extras(run, LogOutputs.of(run.file, Path(out), seconds, machine), plot, report)


def check_log(path: str, *, read: ReadOptions, max_gap: float = DEFAULT_MAX_GAP) -> LogRun:
    """Check one log file as ``haulcli check`` does: every problem, all at once, nothing
    computed and nothing written (:func:`check` for any source, with the problems as
    dicts).

    Returns
    -------
    LogRun
        Its ``problems``, ``summary`` (the input, quality and problems sections) and
        ``failed``.
    """
    from haulcli.jobs import check_log as checked

    return checked(path, read, max_gap)


@dataclass
class Reports:
    """What :func:`write_reports` wrote.

    Attributes
    ----------
    logs : list of (pathlib.Path, list of pathlib.Path)
        Each log's summary and the files of its report (the HTML page first).
    fleet : list of pathlib.Path
        The fleet report's files (its HTML page last); none without a fleet folder.
    skipped : list of str
        A line for each summary that could not be reported, and why.
    """

    logs: list[tuple[Path, list[Path]]]
    fleet: list[Path]
    skipped: list[str]

    @property
    def files(self) -> list[Path]:
        """Every file written: each log's, then the fleet's."""
        return [f for _, written in self.logs for f in written] + list(self.fleet)


def write_reports(
    outdir: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    timezone: str | None = None,
    xlsx: bool = False,
    display_units: str = "kpa",
) -> Reports:
    """Write the reports of an output folder as ``haulcli report`` does (as
    :func:`report`), and say what became of each summary: a summary that cannot be
    reported is among ``skipped``, the others are reported all the same. With ``xlsx``
    also each log's Excel workbook (``<stem>.xlsx``: cycles, events, policy, struts, road
    places, a sheet each, units in the header row) and the fleet's (``fleet.xlsx``),
    pressures in ``display_units`` (``kpa``, ``psi`` or ``bar``).

    Raises
    ------
    haulcli.errors.UsageError
        ``timezone`` is not a time zone, ``display_units`` not a unit, ``out`` cannot be
        written.
    haulcli.errors.HaulError
        ``outdir`` is not an output folder.
    """
    from haulcli.reports.build import write_reports as written

    done = written(outdir, out, timezone, xlsx=xlsx, units=display_units)
    return Reports(list(done["logs"]), list(done["fleet"]), list(done["skipped"]))


def write_workbooks(
    folder: str | os.PathLike[str],
    *,
    display_units: str = "kpa",
    logs: Iterable[str | os.PathLike[str]] | None = None,
) -> list[Path]:
    """Write the Excel workbooks of an output folder beside its outputs, as
    ``analyze --xlsx`` and ``batch --xlsx`` do: ``<stem>.xlsx`` of each analyzed log
    (cycles, events, policy, struts, road places, a sheet each, units in the header row;
    with ``logs``, of those summary files only) and ``fleet.xlsx`` of a batch's fleet,
    pressures in ``display_units`` (``kpa``, ``psi``, ``bar``). Returns the files.

    Raises
    ------
    haulcli.errors.UsageError
        ``display_units`` is not a unit.
    """
    from haulcli.reports.build import write_workbooks as written

    return written(folder, display_units, logs)


def _check_roads(roads: str | os.PathLike[str]) -> None:
    """A ``roads`` file that is there and a GeoJSON or GeoPackage, before any work."""
    from haulcli.errors import UsageError

    path = Path(roads)
    if not path.is_file():
        raise UsageError(f"roads {path}: no such file", field="roads")
    if path.suffix.lower() not in (".geojson", ".json", ".gpkg"):
        raise UsageError(
            f"roads {path}: expected GeoJSON (.geojson, .json) or a GeoPackage (.gpkg) of "
            "named road lines",
            field="roads",
        )


def road(
    folder: str | os.PathLike[str],
    *,
    truck_id_from: str | None = None,
    roads: str | os.PathLike[str] | None = None,
) -> dict[str, Any] | None:
    """Rank the road segments of an output folder's logs (their ``<stem>.road.parquet``
    below it, not in ``fleet/``) as ``haulcli road`` does, and write the fleet's road
    files into its ``fleet/`` folder.

    Parameters
    ----------
    folder : str or os.PathLike
        An output folder of :func:`analyze` or :func:`batch`.
    truck_id_from : str or None
        A pattern whose first group is the truck id in a log's name (default: the
        batch's ``fleet/logs.csv`` where there is one, else the log's name).
    roads : str or os.PathLike or None
        A road network (GeoJSON or GeoPackage lines with a name): each place within
        30 m of a road is named by the road and chainage (``road``).

    Returns
    -------
    dict or None
        The ranked segments (``places``, a pandas DataFrame), the ``grid``, the tables
        ``skipped`` and the files ``written``; None where the folder holds no road table.

    Raises
    ------
    haulcli.errors.UsageError
        ``folder`` is not a folder.
    haulcli.errors.HaulError
        The road files cannot be written.
    """
    from haulcli.errors import UsageError
    from haulcli.fleet.road import road_tables, write_road

    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"{folder}: not a folder (give an output folder of analyze or batch)")
    if roads is not None:
        _check_roads(roads)
    tables = road_tables(folder, truck_id_from)
    if not tables:
        return None
    fleet = FleetOutputs.below(folder).folder
    try:
        return write_road(fleet, tables, None if roads is None else os.fspath(roads))
    except OSError as exc:
        raise HaulError(f"cannot write {fleet} ({exc.strerror or exc})") from None


def road_summary(result: Mapping[str, Any]) -> dict[str, Any]:
    """What the fleet summary records of a :func:`road` result (or of ``BatchResult.road``):
    the grid, the places, how many are ranked and the top ten."""
    from haulcli.fleet.road import summary

    return summary(dict(result))


@dataclass
class ModelValidation:
    """What :func:`validate_model` found.

    Attributes
    ----------
    checks : list of haulcli.thesis.Check
        Each figure of the thesis's tables 3.1–3.3 and its strut values beside this
        model's (``table``, ``case``, ``quantity``, ``unit``, ``thesis``, ``model``,
        ``measured``, ``tolerance``, ``relative``, ``deviation``, ``ok``, ``as_dict()``).
    written : pathlib.Path or None
        The figure drawn (``plot``).
    """

    checks: list[Check]
    written: Path | None = None

    @property
    def failed(self) -> list[Check]:
        """The checks out of tolerance (``haulcli validate-model`` exits 1)."""
        return [c for c in self.checks if not c.ok]

    @property
    def ok(self) -> bool:
        """Whether every check is within its tolerance."""
        return not self.failed


#: Figure formats :func:`validate_model` draws, by the file's suffix.
PLOT_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def validate_model(*, plot: str | os.PathLike[str] | None = None) -> ModelValidation:
    """Reproduce the thesis's tables 3.1–3.3 and its strut values with this model, as
    ``haulcli validate-model`` does; with ``plot`` also draw them into that file (.png,
    .svg or .pdf, written atomically).

    Raises
    ------
    haulcli.errors.UsageError
        A ``plot`` file of another suffix, or where it cannot be written (``field``
        ``plot``), before any work is done.
    haulcli.errors.HaulError
        The figure could not be written (``field`` ``plot``).
    """
    from haulcli.errors import UsageError
    from haulcli.thesis import validation_checks

    target = None if plot is None else Path(plot)
    fmt = None
    if target is not None:
        fmt = PLOT_FORMATS.get(target.suffix.lower())
        if fmt is None:
            raise UsageError(
                f"plot {target}: writes {', '.join(PLOT_FORMATS)} figures; name the file so",
                field="plot",
            )
        from haulcli.jobs import check_out_path

        check_out_path(target, "plot", folder=False)
    checks = validation_checks()
    if target is not None:
        assert fmt is not None  # a plot's format, checked above
        from haulcli.errors import os_reason
        from haulcli.reports.figures import model_validation, save

        try:
            save(model_validation(checks), target, fmt)
        except OSError as exc:
            raise HaulError(
                f"plot {target}: cannot write it ({os_reason(exc)})", field="plot"
            ) from None
    return ModelValidation(checks, target)


def export_profile(name: str, *, out: str | os.PathLike[str] | None = None) -> str:
    """A truck, tire or ground profile as TOML, as ``haulcli profiles export`` writes it
    (a packaged profile as its packaged file, comments and all; a profile file with
    every field); with ``out`` also written into that file, atomically.

    Raises
    ------
    haulcli.errors.UsageError
        A name that is neither a profile nor a file; an ``out`` that cannot be written
        (checked first).
    haulcli.errors.HaulError
        A profile file that is not valid; the write into ``out`` failed (nothing is
        left there).
    """
    from haulcli.profiles.export import profile_toml

    target = None
    if out is not None:
        from haulcli.jobs import check_out_path

        target = check_out_path(out, folder=False)
    _kind, text = profile_toml(name)
    if target is not None:
        from haulcli.errors import os_reason
        from haulcli.io.writers import write_text

        try:
            write_text(target, text)
        except OSError as exc:
            raise HaulError(
                f"cannot write {target} ({os_reason(exc)}); nothing was written"
            ) from None
    return text


def sample_format(path: str | os.PathLike[str]) -> str:
    """``csv``, ``parquet`` or ``xlsx``: the format :func:`sample` writes of ``path``, by
    its suffix.

    Raises
    ------
    haulcli.errors.UsageError
        A suffix it does not write.
    """
    from haulcli.synth.cycles import log_format

    return log_format(path)


def sample(
    out: str | os.PathLike[str],
    *,
    cycles: int | None = None,
    seed: int = 0,
    layout: str = "wide",
    interval: int = 60,
    duration: int | None = None,
    fault: Iterable[str] = (),
    scenario: str = "field",
    speed_channel: bool = True,
    truth: str | os.PathLike[str] | None = None,
) -> int:
    """Write a synthetic log of CAT 797B haul cycles as ``haulcli sample`` does: CSV,
    Parquet or an Excel workbook by the suffix of ``out``; return its number of rows.

    Parameters
    ----------
    out : str or os.PathLike
        The log file to write (.csv, .parquet or .pq, .xlsx).
    cycles, duration : int or None
        Whole haul cycles (default 1), or instead as many as fill ``duration`` seconds.
    seed : int
        The random seed: the same seed gives the same log.
    layout : str
        ``wide`` (VIMS columns), ``long`` (Timestamp, Name, Field, Value) or ``trend``
        (one row per parameter per ``interval`` seconds).
    fault : iterable of str
        Faults to inject (of :data:`FAULTS`, or ``all``), into a wide CSV log only.
    scenario : str
        One of :data:`SCENARIOS` (``field``, ``haul``, ``off-centre``, ``overload``,
        ``leak``, ``mixed``).
    speed_channel : bool
        Write the ground-speed channel.
    truth : str, os.PathLike or None
        Also write what each cycle held into this CSV file.

    Raises
    ------
    haulcli.errors.UsageError
        Options that do not go together (its ``field`` names one of them).
    haulcli.errors.HaulError
        The log could not be written.
    """
    from haulcli.errors import UsageError, os_reason
    from haulcli.synth import cycles as synth

    path = Path(out)
    chosen = list(fault)
    faults = list(synth.FAULTS) if "all" in chosen else chosen
    if cycles is not None and duration is not None:
        raise UsageError(
            "cycles and duration: give one (cycles N whole cycles, or as many as fill "
            "duration seconds)",
            field="cycles",
        )
    if synth.log_format(path) != "csv" and faults:
        raise UsageError(
            f"fault: faults are injected into CSV logs only, not {path}", field="fault"
        )
    if layout != "wide" and faults:
        raise UsageError(
            f"fault: faults are injected into wide logs only, not {layout}", field="fault"
        )
    if interval != 60 and layout != "trend":
        raise UsageError(
            "interval: the trend layout's; give it with layout='trend'", field="interval"
        )
    try:
        return synth.write(
            path,
            cycles or 1,
            seed,
            layout,
            faults,
            duration,
            scenario,
            speed_channel,
            None if truth is None else Path(truth),
            interval,
        )
    except OSError as exc:
        raise HaulError(f"cannot write the sample ({os_reason(exc)})") from None


@dataclass
class RouteSample:
    """What :func:`sample_route` wrote.

    Attributes
    ----------
    files : list of pathlib.Path
        The logs, a truck a day.
    grading_day : int
        The day (0-based) from which the rough stretch is graded.
    features : dict
        The planted features' centres (``pothole``, ``rough``, ``soft``) as (lat, lon).
    dispatch_crs : str or None
        The grid of the dispatch export's x/y (None: no export written).
    """

    files: list[Path]
    grading_day: int
    features: dict[str, tuple[float, float]]
    dispatch_crs: str | None = None


def sample_route(
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    trucks: int = 3,
    days: int = 4,
    hours: float = 2.0,
    grading_day: int | None = None,
    dispatch: str | os.PathLike[str] | None = None,
    fix_interval: float = 25.0,
    dispatch_clock: float = 180.0,
) -> RouteSample:
    """Write a haul route as ``haulcli sample --route`` does: ``trucks`` × ``days`` logs
    with GPS into the folder ``out``, over a loop with a ramp, a pothole, a rough
    stretch graded from ``grading_day`` (default half-way, ``days // 2``) and a soft
    patch at known places.

    With ``dispatch`` (a ``.xlsx``, ``.csv`` or ``.parquet`` path) the logs have no GPS
    columns: their positions are written there as a mine's dispatch system exports them
    (every truck and day in one file, a fix about every ``fix_interval`` seconds, rows
    shuffled, x/y on ``synth_route.DISPATCH_CRS``, speed in cm/s, a workbook's second
    sheet of duplicate rows, a clock ``dispatch_clock`` seconds ahead of the logs').

    Raises
    ------
    haulcli.errors.UsageError
        ``out`` is a file; ``grading_day`` is not one of the days.
    haulcli.errors.HaulError
        The logs could not be written.
    """
    from haulcli.errors import UsageError, os_reason
    from haulcli.synth import route as synth_route

    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise UsageError(
            f"out {folder}: a folder for the route's logs (a file is there)", field="out"
        )
    if grading_day is not None and grading_day >= days:
        raise UsageError(
            f"grading_day {grading_day}: the days are 0 to {days - 1}", field="grading_day"
        )
    export = None
    if dispatch is not None:
        if Path(dispatch).suffix.lower() not in (".xlsx", ".csv", ".parquet", ".pq"):
            raise UsageError(
                f"dispatch {dispatch}: a .xlsx, .csv or .parquet file", field="dispatch"
            )
        if not 1 <= fix_interval <= 600:
            raise UsageError(
                f"fix_interval {fix_interval:g}: seconds from 1 to 600", field="fix_interval"
            )
        export = synth_route.Dispatch(Path(dispatch), fix_interval, dispatch_clock)
    try:
        written = synth_route.write_route(
            folder, trucks, days, hours, seed, grading_day, dispatch=export
        )
    except OSError as exc:
        raise HaulError(f"cannot write the route ({os_reason(exc)})") from None
    features = {name: synth_route.feature_centre(name) for name in ("pothole", "rough", "soft")}
    grading = days // 2 if grading_day is None else grading_day
    crs = synth_route.DISPATCH_CRS if export is not None else None
    return RouteSample([Path(p) for p in written], grading, features, crs)


def calibrate_ground(
    measured: str | os.PathLike[str],
    logs: Iterable[str],
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    ground: Ground,
    options: Options,
    read: ReadOptions,
    fit: Iterable[str] = ("maxwell_viscosity",),
    name: str = "calibrated-ground",
) -> GroundCalibration:
    """Fit the Burgers parameters ``fit`` of ``ground`` to the rut depths or ground
    strains surveyed on ``logs`` (``measured``, a CSV: log, time, position and
    ``rut_depth_m`` or ``ground_strain_total``) as ``haulcli calibrate-ground`` does,
    and write the fitted ground profile (TOML, atomically) into ``out``.

    Parameters
    ----------
    measured : str or os.PathLike
        The measurements.
    logs : iterable of str
        The logs they were made on, read with ``read`` as :func:`analyze` reads them.
    out : str or os.PathLike
        The ground profile file to write.
    truck, ground : Truck, Ground
        The truck, and the ground profile whose other values the fit keeps.
    options : Options
        How the logs are analyzed (oil sand: :func:`analysis_options`).
    fit : iterable of str
        ``maxwell_viscosity``, ``maxwell_modulus``, ``kelvin_viscosity``.
    name : str
        The fitted profile's name.

    Returns
    -------
    GroundCalibration
        The fit (``ground``, ``parameters``, ``residuals``, ``rms_relative``,
        ``warnings``, ``as_dict()``; a fit the measurements determine poorly is written
        with a warning) and the file ``written``.

    Raises
    ------
    haulcli.errors.UsageError
        The measurements cannot determine the parameters asked for.
    haulcli.errors.HaulError
        A log or the measurements cannot be read; ``out`` cannot be written (``field``
        ``out``).
    """
    from haulcli.calibrate.ground import calibrate, read_measurements
    from haulcli.errors import os_reason
    from haulcli.io.writers import write_text
    from haulcli.profiles.ground import ground_toml

    measurements = read_measurements(measured, list(logs))
    result = calibrate(measurements, truck, ground, options, tuple(fit), name, read)
    comment = f"{result.ground.description}; written by haulcli calibrate-ground"
    target = Path(out)
    try:
        write_text(target, ground_toml(result.ground, comment))
    except OSError as exc:
        raise HaulError(f"out {target}: cannot write it ({os_reason(exc)})", field="out") from None
    return GroundCalibration(result, target)


@dataclass
class GroundCalibration:
    """What :func:`calibrate_ground` fitted and wrote.

    Attributes
    ----------
    fit : haulcli.calibrate.ground.Fit
        The fitted ``ground``, its ``parameters`` (name to value and standard error),
        ``residuals``, ``rms_relative`` and ``warnings``.
    written : pathlib.Path
        The ground profile written.
    """

    fit: Any
    written: Path


@dataclass
class PayloadCalibration:
    """What :func:`calibrate_payload` fitted and wrote.

    Attributes
    ----------
    calibration : haulcli.calibrate.payload.Calibration
        The calibrated ``truck``, the ``fit`` (factor, standard error, spreads, loads
        used and rejected, the per-axle model), what it was fitted ``against``, the
        ``outliers`` and the ``tickets_not_used``.
    written : pathlib.Path
        The truck profile written.
    """

    calibration: Any
    written: Path


def calibrate_payload(
    logs: Iterable[str],
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    read: ReadOptions,
    weighbridge: str | os.PathLike[str] | None = None,
    name: str | None = None,
    truck_id_from: str | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    on_log: Callable[[str], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> PayloadCalibration:
    """Fit the truck profile's ``payload_calibration`` to the logs' whole cycles as
    ``haulcli calibrate-payload`` does (against the on-board payload channel, or with
    ``weighbridge`` the tickets of that CSV), and write the calibrated profile (TOML,
    atomically) into ``out``.

    Parameters
    ----------
    logs : iterable of str
        The log files (:func:`find_logs`), analyzed at calibration 1, nothing written.
    out : str or os.PathLike
        The truck profile file to write.
    truck : Truck
        The profile the calibrated one copies.
    read : ReadOptions
        How the logs are read (:func:`read_options`).
    weighbridge : str, os.PathLike or None
        Weighbridge tickets: time, tonnes, and truck for the logs of several trucks.
    name : str or None
        The calibrated profile's name (default ``<truck>-calibrated``).
    truck_id_from : str or None
        A pattern whose first group is a log's truck id in its file name.
    max_gap : float
        Gaps longer than this restart the models with memory. [s]
    on_log : callable or None
        Called with each log's path before it is analyzed.
    progress : callable or None
        Called with the rows of each chunk done.

    Raises
    ------
    haulcli.errors.UsageError
        A wrong option (``out`` a folder ...); fewer than 3 cycles to fit; a log without
        the on-board channel it is calibrated against.
    haulcli.errors.HaulError
        A log or the tickets cannot be read; the profile cannot be written.
    """
    from haulcli.calibrate.payload import calibrate, log_cycles, read_tickets
    from haulcli.errors import UsageError, os_reason
    from haulcli.fleet.worker import truck_id_pattern
    from haulcli.io.writers import write_text
    from haulcli.pipeline import Options
    from haulcli.profiles.truck import truck_toml

    pattern = truck_id_pattern(truck_id_from)
    options = Options(max_gap=max_gap)
    target = Path(out)
    if target.is_dir():
        raise UsageError(f"out {target}: is a folder; give the profile file to write", field="out")
    tickets = read_tickets(weighbridge, read.timezone) if weighbridge is not None else None
    cycles = []
    for path in logs:
        if on_log is not None:
            on_log(path)
        cycles.append(log_cycles(path, truck, options, read, pattern, progress))
    against = str(weighbridge) if weighbridge else None
    result = calibrate(cycles, truck, tickets, against, name)
    try:
        write_text(target, truck_toml(result.truck, result.comment()))
    except OSError as exc:
        raise HaulError(f"cannot write {target} ({os_reason(exc)}); nothing was written") from None
    return PayloadCalibration(result, target)


@dataclass
class TruckFitted:
    """What :func:`fit_truck` fitted and wrote.

    Attributes
    ----------
    fit : haulcli.calibrate.truck.TruckFit
        The fitted ``truck``, each fitted ``values`` (value, standard error, basis), the
        ``logs`` used and ``skipped``, the ``refinement`` against a reference.
    written : pathlib.Path
        The truck profile written.
    """

    fit: Any
    written: Path


def fit_truck(
    logs: Iterable[str],
    out: str | os.PathLike[str],
    *,
    truck: Truck,
    read: ReadOptions,
    weighbridge: str | os.PathLike[str] | None = None,
    name: str | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    on_log: Callable[[str], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> TruckFitted:
    """Fit a truck's struts to its own logs as ``haulcli fit-truck`` does (the tare per
    strut, the area per axle from the model's published weights, refined against the
    on-board payload channel or ``weighbridge`` tickets where there are any:
    :mod:`haulcli.calibrate.truck`), and write the fitted profile (TOML, atomically) into
    ``out``.

    Raises
    ------
    haulcli.errors.UsageError
        ``out`` a folder; a profile without published weights; no log with a standing
        empty truck.
    haulcli.errors.HaulError
        A log or the tickets cannot be read; the profile cannot be written.
    """
    from haulcli.calibrate.payload import read_tickets
    from haulcli.calibrate.truck import fit_truck as fit
    from haulcli.errors import UsageError, os_reason
    from haulcli.io.writers import write_text
    from haulcli.pipeline import Options
    from haulcli.profiles.truck import truck_toml

    target = Path(out)
    if target.is_dir():
        raise UsageError(f"out {target}: is a folder; give the profile file to write", field="out")
    tickets = read_tickets(weighbridge, read.timezone) if weighbridge is not None else None
    against = str(weighbridge) if weighbridge else None
    result = fit(
        list(logs), truck, Options(max_gap=max_gap), read, tickets, against, name, on_log, progress
    )
    try:
        write_text(target, truck_toml(result.truck, result.comment()))
    except OSError as exc:
        raise HaulError(f"cannot write {target} ({os_reason(exc)}); nothing was written") from None
    return TruckFitted(result, target)


def check_out(path: str | os.PathLike[str], *, field: str = "out", folder: bool = True) -> Path:
    """Make sure ``path`` (a folder, or with ``folder=False`` a file) could be written,
    before any work is done and without creating anything; return it as a Path.

    Raises
    ------
    haulcli.errors.UsageError
        A file where a folder goes (or a folder where a file goes), a file on the way to
        it, or a nearest existing folder that cannot be written (``field`` names the
        keyword).
    """
    from haulcli.jobs import check_out_path

    return check_out_path(path, field, folder)


def road_input(
    *,
    bump_m: float | None = None,
    pothole_m: float | None = None,
    step_m: float | None = None,
    road: str | os.PathLike[str] | None = None,
    speed: float = 20.0,
    start_s: float = 0.5,
    length_s: float = 0.25,
    duration_s: float | None = None,
) -> Road:
    """The road :func:`simulate_strut` and :func:`sweep` run a strut over, given one way:
    the thesis's bump [7.4]–[7.5] (``bump_m`` high, from ``start_s`` for ``length_s``),
    a pothole (``pothole_m`` deep), a step (``step_m`` high at ``start_s``), or a road
    profile CSV (``road``: distance m, elevation m) driven at ``speed`` km/h; none of
    them, a flat road. ``duration_s`` is the simulated time (default 3 s, or the
    profile's length).

    Raises
    ------
    haulcli.errors.UsageError
        Two road inputs given (``field`` ``bump_m``).
    haulcli.errors.HaulError
        A road profile that cannot be read.
    """
    from haulcli.errors import UsageError
    from haulcli.pipeline import simulation

    given = [x is not None for x in (bump_m, pothole_m, step_m, road)]
    if sum(given) > 1:
        raise UsageError(
            "bump_m: give one road input of bump_m, pothole_m, step_m and road", field="bump_m"
        )
    if road is not None:
        return simulation.profile_road(Path(road), speed, duration_s)
    if step_m is not None:
        return simulation.step_road(step_m, start_s, duration_s or 3.0)
    height = bump_m if bump_m is not None else -abs(pothole_m) if pothole_m is not None else 0.0
    return simulation.bump_road(height, start_s, length_s, duration_s or 3.0)


def load_from_log(
    log: str | os.PathLike[str], at: str, *, truck: Truck, position: str = "LR"
) -> tuple[float, dict[str, Any]]:
    """The static load of ``position``'s strut taken from a log: its pressure at ``at``
    (ISO 8601, UTC without an offset; or seconds: a log timed in seconds its own, a
    timestamped log's seconds after its first sample) times the strut's area.

    Returns
    -------
    tuple
        The load [kN], and where it came from (``log``, ``at`` the second taken,
        ``pressure_kpa``) for :func:`simulate_strut`'s ``source``.

    Raises
    ------
    haulcli.errors.HaulError
        The log cannot be read, or has no valid pressure at that time.
    """
    from haulcli.pipeline import simulation

    pressure, when = simulation.sample_at(Path(log), at, position)
    source = {"log": str(log), "at": when, "pressure_kpa": pressure}
    return pressure * truck.strut(position).cylinder_area_m2, source


@dataclass
class Simulation:
    """One run of :func:`simulate_strut`.

    Attributes
    ----------
    title : str
        What was run: the strut, its force (and each tire's), the road.
    peaks : dict
        The run's peaks: smallest stroke, peak travel and tire force, whether and when
        it bottoms out, meets its stop (with the force and impulse on it), a tire lifts.
    summary : dict
        What ``simulate.summary.json`` holds: the peaks and the ``parameters`` (with
        the ``source`` of the load).
    table : pandas.DataFrame
        The time series (``simulate.timeseries.csv``).
    position : str
        The strut run.
    source : dict
        Where the load came from (:func:`load_from_log`); empty for a load given.
    written : list of pathlib.Path
        The files written into ``out`` (none without it).
    """

    title: str
    peaks: dict[str, Any]
    summary: dict[str, Any]
    table: pd.DataFrame
    position: str
    source: dict[str, Any]
    written: list[Path]


def _write_set(out: Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write ``files`` (name to text or bytes) into ``out`` as one set, all or none, as a
    log's outputs are written.

    Raises HaulError (``field`` ``out``) where a write fails."""
    from haulcli.errors import os_reason
    from haulcli.io.writers import OutputSet

    try:
        with OutputSet() as outputs:
            for name, data in files.items():
                if isinstance(data, bytes):
                    outputs.path(out / name).write_bytes(data)
                else:
                    outputs.text(out / name, data)
            written = outputs.targets
            outputs.commit()
    except OSError as exc:
        raise HaulError(f"out {out}: cannot write there ({os_reason(exc)})", field="out") from None
    return written


def simulate_strut(
    *,
    truck: str | Truck = "cat-797b",
    position: str = "LR",
    strut_force_kn: float,
    road: Road,
    thesis_config: bool = False,
    source: Mapping[str, Any] | None = None,
    out: str | os.PathLike[str] | None = None,
) -> Simulation:
    """Run the two-mass model [7.2]–[7.3] of one strut carrying ``strut_force_kn`` over
    ``road`` (:func:`road_input`) as ``haulcli simulate`` does; with ``out`` write its
    time series, summary and figure there (``simulate.timeseries.csv``,
    ``simulate.summary.json``, ``simulate.png``), all or none.

    Parameters
    ----------
    truck : str or Truck
        A truck profile name, a TOML path or a :class:`~haulcli.profiles.Truck`.
    position : str
        LF, RF, LR or RR.
    strut_force_kn : float
        The static strut load. [kN]
    road : Road
        The road input.
    thesis_config : bool
        m2 = m1 and one tire's k2, as the thesis ran it.
    source : dict or None
        Where the load came from (:func:`load_from_log`), for the summary.
    out : str, os.PathLike or None
        The folder to write into (created if missing).

    Raises
    ------
    haulcli.errors.HaulError
        A load the model cannot take; ``out`` cannot be written (``field`` ``out``).
    """
    from haulcli.contract import SimulateOutputs
    from haulcli.pipeline import simulation
    from haulcli.profiles import Truck, load_truck

    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    where = dict(source or {})
    setup = simulation.setup(profile, position, strut_force_kn, thesis_config)
    outcome = simulation.run(setup, road)
    summary = {**outcome.peaks, "parameters": simulation.parameters(setup, road) | where}
    force, tires = setup.model.force, setup.tires
    each = "1 tire" if tires == 1 else f"{tires} tires at {force / tires:.0f} kN each"
    config = ", thesis configuration" if setup.thesis_config else ""
    title = f"{setup.position} strut carrying {force:.0f} kN ({each}){config}; {road.description}"
    written: list[Path] = []
    if out is not None:
        from haulcli.reports.figures import save, two_mass_run

        loaded = f"load from {where['log']} at {where['at']}; " if where else ""
        note = (
            f"{loaded}tire forces per tire; the strut's stop is rigid, at "
            f"{setup.reference_stroke:g} m of travel (no stroke left)"
        )
        figure = two_mass_run(outcome.table, setup.threshold, title, note, outcome.stop_force)
        made = SimulateOutputs()
        written = _write_set(
            Path(out),
            {
                made.table: outcome.table.to_csv(index=False),
                made.summary: to_json(summary),
                made.figure: save(figure),
            },
        )
    return Simulation(title, outcome.peaks, summary, outcome.table, setup.position, where, written)


@dataclass
class SweepResult:
    """What :func:`sweep` found.

    Attributes
    ----------
    name, unit : str
        What was swept (``bump`` in m, ``load`` in g).
    rows : list of dict
        The peaks per value (as :attr:`Simulation.peaks`, with the value).
    threshold : dict or None
        The smallest value that bottoms the strut (``value``, ``exact``,
        ``tolerance``; ``exact`` False where the first value already does); None where
        none does.
    title : str
        What was swept and what was held.
    written : list of pathlib.Path
        The files written into ``out`` (none without it).
    """

    name: str
    unit: str
    rows: list[dict[str, Any]]
    threshold: dict[str, Any] | None
    title: str
    written: list[Path]

    def as_dict(self) -> dict[str, Any]:
        """What ``sweep_<name>.json`` holds: the sweep, unit, rows and threshold."""
        return {
            "sweep": self.name,
            "unit": self.unit,
            "rows": self.rows,
            "threshold": self.threshold,
        }


def sweep(
    name: str,
    values: Iterable[float],
    *,
    truck: str | Truck = "cat-797b",
    position: str = "LR",
    road: Road,
    strut_force_kn: float | None = None,
    thesis_config: bool = False,
    start_s: float = 0.5,
    length_s: float = 0.25,
    out: str | os.PathLike[str] | None = None,
) -> SweepResult:
    """Run one strut over each value of a sweep as ``haulcli simulate --sweep`` does, and
    find the smallest value that bottoms it out; with ``out`` write the table as CSV and
    JSON and its figure there (``sweep_<name>.csv``, ``.json``, ``.png``), all or none.

    Parameters
    ----------
    name : str
        ``bump``: bump heights [m] over the thesis bump (from ``start_s`` for
        ``length_s``, for the road's duration), carrying ``strut_force_kn``; ``load``:
        static loads [g] of the strut's 1 g force, over ``road`` (:data:`SWEEPS`).
    values : iterable of float
        The values swept.
    truck, position, thesis_config
        As :func:`simulate_strut` takes them.
    road : Road
        The road input (:func:`road_input`): its duration for a bump sweep.

    Raises
    ------
    haulcli.errors.UsageError
        An unknown sweep; a bump sweep without its force.
    haulcli.errors.HaulError
        A load the model cannot take; ``out`` cannot be written (``field`` ``out``).
    """
    from haulcli.contract import SimulateOutputs
    from haulcli.pipeline import simulation
    from haulcli.profiles import Truck, load_truck

    profile = truck if isinstance(truck, Truck) else load_truck(str(truck))
    found = simulation.sweep(
        profile,
        position,
        name,
        list(values),
        road,
        strut_force_kn,
        thesis_config,
        start_s,
        length_s,
    )
    strut = profile.strut(position)
    tires = strut.tires
    if found.name == "bump":
        assert strut_force_kn is not None  # a bump sweep refuses to run without it
        each = f"{tires} tires at {strut_force_kn / tires:.0f} kN each" if tires > 1 else "1 tire"
        title = f"{position} strut carrying {strut_force_kn:.0f} kN ({each}): sweep of bump height"
    else:
        one_g = strut.force_1g_kn
        title = (
            f"{position} strut: sweep of load in g of its {one_g:.0f} kN at 1 g "
            f"({tires} tires at {one_g / tires:.0f} kN each at 1 g); {road.description}"
        )
    result = SweepResult(found.name, found.unit, found.rows, found.threshold, title, [])
    if out is not None:
        import pandas as pd

        from haulcli.reports.figures import save, two_mass_sweep

        figure = two_mass_sweep(
            found.rows,
            found.name,
            found.unit,
            profile.bottoming_threshold_m,
            found.threshold,
            title,
            "tire forces per tire; the strut's stop is rigid (no stroke left at 0)",
        )
        made = SimulateOutputs(found.name)
        result.written = _write_set(
            Path(out),
            {
                made.table: pd.DataFrame(found.rows).to_csv(index=False),
                made.summary: to_json(found.as_dict()),
                made.figure: save(figure),
            },
        )
    return result
