"""A fleet's batch: every log below the folders given, in parallel and resumable, and
the fleet tables."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from haulcli.api._options import call_options
from haulcli.api._road import check_roads
from haulcli.contract import FleetOutputs

if TYPE_CHECKING:  # pyarrow loads when a log is analyzed, not with ``import haulcli``
    from haulcli.fleet import Batch, LogResult
    from haulcli.fleet.executors import Runner
    from haulcli.profiles import Ground, Truck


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
    report_s: float = 0.0
    """With ``report=True``: the CPU seconds of the reports drawn after the workers (the
    fleet's, and a log's found older than its outputs)."""
    reports_after: int = 0
    """The logs' reports drawn after the workers (their reports older than their outputs)."""
    reports_kept: int = 0
    """The logs' reports left as they were: up to date, drawn by no one this run."""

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
    display_units: str = "kpa",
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
    jobs, executor, scheduler
        Logs analyzed at once (default: the CPU count) by ``executor`` ``process`` (a
        pool of worker processes; 1: this process) or ``dask`` (``pip install
        'haulcli[dask]'``: a LocalCluster's workers, or with ``scheduler``
        ``tcp://host:8786`` a running cluster's).
    force, retry_failed : bool
        Analyze every log again (even those up to date); or only the logs the data
        stopped last time (else not tried again while their bytes, haulcli and options are).
    truck_id_from, seconds
        A pattern whose first group is the truck id in a log's file name; the per-second
        tables: ``none`` (the default), ``parquet`` or ``csv``.
    road, roads
        Also rank the fleet's road segments (``fleet/road.*``); with ``roads`` (GeoJSON
        or GeoPackage named lines) the places named by road and chainage (:func:`road`).
    report, display_units
        Also write every log's report and the fleet's (as :func:`report` does, its tables'
        pressures in ``display_units``); a log skipped as up to date keeps its report.
    run : callable or None
        Runs the planned batch in place of the library (as ``haulcli batch`` does, for
        its progress): given the :class:`BatchPlan`, it returns ``plan.run``'s results.
    fleet_file : str, os.PathLike or None
        A fleet file (CSV: ``truck_id``, ``profile``, optional ``model``, ``site``): each
        truck's logs analyzed with its profile (:mod:`haulcli.fleet.trucks`), the fleet's
        policy also per model; a truck without a row uses ``truck``.
    **options
        The analysis and read options of :func:`analyze`, but ``positions`` (each log's).

    Returns a :class:`BatchResult`: each log's result and the fleet's tables; a log that
    cannot be analyzed is among ``failed`` with the reason, the others analyzed all the
    same. Raises TypeError for a keyword no option has (naming those there are),
    :class:`~haulcli.errors.UsageError` for a wrong option before any work is done (its
    ``field`` the keyword), :class:`~haulcli.errors.HaulError` where there are no logs or
    two logs would write the same outputs.
    """
    from haulcli.fleet import check_executor
    from haulcli.fleet.run import run_batch
    from haulcli.jobs import check_positions_input
    from haulcli.reports.build import BatchReports

    check_executor(executor, scheduler)  # first: where the logs go, before how
    if roads is not None:  # the places named: the fleet's road files are made
        road = True
        check_roads(roads)
    call = dict(options, road=road)  # each log's segments tallied, the fleet's ranked
    profile, analysis, read = call_options(truck, ground, ground_profile, call, batch)
    if read.positions is not None:  # read once here, and once in each worker process
        check_positions_input(read)
    made = None if run is None else lambda work, runner: run(BatchPlan(work, runner))
    done = run_batch(
        _log_paths(logs), Path(out), profile, analysis, read, seconds_format=seconds, force=force,
        truck_id_from=truck_id_from, jobs=jobs, executor=executor, scheduler=scheduler,
        road=road, report=BatchReports(display_units) if report else None, run=made,
        roads=None if roads is None else os.fspath(roads),
        trucks=None if fleet_file is None else str(fleet_file), retry_failed=retry_failed,
    )  # fmt: skip
    return _result(done)


def _result(done: Any) -> BatchResult:
    """What a batch run did, as :class:`BatchResult`: the fleet tables, the road files
    and the reports written, by the workers and after them."""
    fleet = FleetOutputs(done.work.fleet_folder)
    files = [fleet.folder / name for name in fleet.TABLES if (fleet.folder / name).exists()]
    if done.road is not None:
        files += [Path(p) for p in done.road.get("written", [])]
    counted: dict[str, Any] = {}
    if done.reports is not None:
        drawn = {r.log for r in done.results if r.report_s > 0}  # by the workers
        current = {Path(p).resolve() for p in done.reports["current"]}
        kept = 0
        for job in done.work.jobs():
            if job.log in drawn:
                files += [p for p in (job.outputs.html, job.outputs.markdown) if p.is_file()]
            elif job.outputs.summary.resolve() in current:
                kept += 1
        files += [f for _, written in done.reports["logs"] for f in written]
        files += list(done.reports["fleet"])
        counted = {
            "report_s": float(done.reports.get("seconds", 0.0)),
            "reports_after": len(done.reports["logs"]),
            "reports_kept": kept,
        }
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
        **counted,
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
