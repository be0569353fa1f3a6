"""A whole batch, from its options to its fleet tables: what ``haulcli batch`` runs and
:func:`haulcli.api.batch` calls (:func:`run_batch`), so both run the same batch.

The pieces are :mod:`haulcli.fleet`'s: the executor started first (its workers start
while the logs are found), :meth:`~haulcli.fleet.Batch.plan`, the run, the fleet tables,
the fleet's road files and the reports.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from haulcli.errors import UsageError, WriteError, os_reason
from haulcli.fleet.lock import holding

if TYPE_CHECKING:  # the pipeline loads in the workers and when the logs are found
    from haulcli.fleet import Batch, LogResult
    from haulcli.fleet.executors import Runner
    from haulcli.fleet.worker import Reporter
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import Truck


@dataclass
class BatchRun:
    """What a batch did: the batch as planned, what became of each log, and what was
    written from them."""

    work: Batch
    results: list[LogResult]
    """One per log, in the order found."""
    tables: dict
    """The fleet summary and the rows of ``policy.csv`` and ``struts.csv``
    (:meth:`~haulcli.fleet.Batch.write_fleet`)."""
    workers: int = 1
    road: dict | None = None
    """The fleet's road files (:meth:`~haulcli.fleet.Batch.write_road`), with ``road``."""
    reports: dict | None = field(default=None)
    """The reports written (:func:`haulcli.reports.build.report_folder`), with ``report``."""


def run_batch(
    inputs: Iterable[str],
    out: str | Path,
    truck: Truck,
    options: Options,
    read: ReadOptions,
    *,
    seconds_format: str = "none",
    force: bool = False,
    truck_id_from: str | None = None,
    jobs: int | None = None,
    executor: str = "process",
    scheduler: str | None = None,
    road: bool = False,
    report: Reporter | None = None,
    run: Callable[[Batch, Runner], list[LogResult]] | None = None,
    roads: str | None = None,
    trucks: str | None = None,
    retry_failed: bool = False,
) -> BatchRun:
    """Analyze every log of ``inputs`` (folders, glob patterns, files) into ``out``, as
    ``haulcli batch`` does, then write the fleet tables into ``<out>/fleet/`` (with
    ``road`` its road files, the places named by the ``roads`` file's lines, with
    ``report`` (:class:`~haulcli.fleet.worker.Reporter`, the reports' drawing) every
    report whose log's outputs are newer).

    ``jobs`` logs are analyzed at once (default: the CPU count) on ``executor``
    (``process``, or ``dask`` on the cluster at ``scheduler``, a LocalCluster without
    one). ``run``, if given, runs the planned batch on the started runner in place of
    :meth:`~haulcli.fleet.Batch.run` (the command line's progress and messages) and
    returns its results.

    Raises
    ------
    UsageError
        A wrong option (before any work), a cluster that cannot be reached.
    HaulError
        No logs where ``inputs`` say, two logs that would write the same outputs;
        another batch writing into ``out`` (:class:`~haulcli.fleet.lock.FolderBusy`).
    WriteError
        The fleet tables (or road files) could not be written; the logs' outputs are.
    """
    from haulcli import fleet
    from haulcli.io.writers import check_out_folder

    if jobs is not None and jobs < 1:
        raise UsageError(f"jobs {jobs}: the logs analyzed at once, at least 1", field="jobs")
    workers = jobs or fleet.cpu_count()
    fleet.check_executor(executor, scheduler)
    with contextlib.ExitStack() as locked:
        held = Path(out).is_dir()
        if held:  # one batch at a time into the folder: said at once
            locked.enter_context(holding(out))
        with fleet.start_executor(executor, workers, scheduler) as runner:
            work = fleet.Batch.plan(
                inputs, out, truck, options, read, seconds_format, force, truck_id_from, trucks
            )
            work.report = report  # each log's report drawn by its worker
            work.retry_failed = retry_failed  # the logs the data stopped: tried again
            check_out_folder(out)  # made only now: no logs found, no folder made
            if not held:
                locked.enter_context(holding(out))
            results = run(work, runner) if run is not None else work.run(runner)
            # Made where the logs were analyzed: on a cluster, by a worker beside them.
            tables = _fleet(work, lambda: work.write_fleet(results, runner), "the fleet tables")
            done = BatchRun(work, results, tables, workers)
            if road:
                done.road = _fleet(
                    work, lambda: work.write_road(results, runner, roads), "the fleet's road files"
                )
        if report is not None:
            try:
                done.reports = report.folder(Path(out), only_stale=True)  # skipped logs' stand
            except OSError as exc:
                raise WriteError(
                    f"cannot write the reports in {out} ({os_reason(exc)}); the logs' "
                    "outputs and the fleet tables are written"
                ) from None
    return done


def _fleet(work: Batch, write: Callable[[], dict], what: str) -> dict:
    """``write()`` of the fleet folder (:meth:`~haulcli.fleet.Batch.write_fleet`,
    :meth:`~haulcli.fleet.Batch.write_road`); a write that fails (a full disk, a
    read-only folder) is one line naming the folder, the logs' outputs kept, and a fleet
    folder this run made and left empty removed."""
    folder = work.fleet_folder
    existed = folder.exists()
    try:
        return write()
    except OSError as exc:
        if not existed:
            with contextlib.suppress(OSError):
                for below in sorted(folder.rglob("*"), reverse=True):
                    below.rmdir()  # only folders left empty: a file stops it
                folder.rmdir()
        raise WriteError(
            f"cannot write {what} in {folder} ({os_reason(exc)}); the logs' outputs are "
            "written, and the same command writes the rest once it can"
        ) from None
