"""One log, the unit of work: :func:`run_one` analyzes a :class:`Job` with
:func:`haulcli.jobs.analyze_log` into its outputs and returns a :class:`LogResult`, so the same
function runs in this process, in a process pool or on a dask.distributed cluster. It
first checks whether the log's outputs are up to date (same input bytes, haulcli version,
parameters and read options) and skips it if they are; a log's truck id comes from its
machine, its name or its stem."""

from __future__ import annotations

import functools
import json
import os
import re
import signal
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol

from haulcli import contract
from haulcli.contract import LogOutputs
from haulcli.errors import UsageError, os_reason
from haulcli.io.truck_id import file_truck_id, log_truck_id
from haulcli.io.writers import dumps_json
from haulcli.profiles import Truck

if TYPE_CHECKING:  # the pipeline loads in the workers and when the logs are found
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options

#: Seconds between two looks at the stop flag of a dask run from inside a task.
STOP_POLL_S = 1.0


# -- one log: the work of a worker --------------------------------------------------------


class Reporter(Protocol):
    """How a batch draws its reports (``batch --report``), given by the layer above that
    draws them (:class:`haulcli.reports.build.BatchReports`), so the fleet never imports
    the reports: a log's beside its outputs, by the worker that analyzed it (sent with
    each job: picklable), and every stale one once the logs are done."""

    def log(self, outputs: LogOutputs) -> list[Path]:
        """Draw one log's report beside its outputs; the files written."""
        ...

    def is_current(self, outputs: LogOutputs, folder: Path) -> bool:
        """Whether the log's report in ``folder`` is newer than the outputs it shows."""
        ...

    def folder(self, out: Path, only_stale: bool) -> dict:
        """Every report of the output folder ``out`` (the logs' and the fleet's)."""
        ...


@dataclass(frozen=True)
class Job:
    """Everything a worker needs for one log (picklable: plain data and dataclasses)."""

    path: str
    log: str
    folder: str
    truck: Truck
    options: Options
    read: ReadOptions
    seconds_format: str = "none"
    parameters: dict | None = None
    """The summary's ``parameters`` an up-to-date analysis has (:func:`parameters`)."""
    force: bool = False
    truck_id_from: str | None = None
    stop_event: str | None = None
    """Name of the dask.distributed Event a dask run sets to stop its tasks."""
    checked: bool = False
    """Found not up to date already (by the runner, in the main process): analyzed
    without checking again."""
    report: Reporter | None = None
    """Draw the log's report beside its outputs once it is analyzed (``batch --report``),
    here in the worker, and that of a log up to date whose report is older."""
    report_only: bool = False
    """Up to date (found by the runner), but its report is older than its outputs: only
    the report is drawn."""
    note: str | None = None
    """Why a log whose summary says it is up to date is analyzed again (an output not
    as its summary records it), for its result."""
    model: str | None = None
    """The truck's model as a fleet file names it (``batch --fleet``), else None: the
    profile's make and model."""
    retry_failed: bool = False
    """Analyze a log the data stopped last time although its bytes, this haulcli and the
    options are as they were then (``batch --retry-failed``); else it is not tried again
    (:func:`failed_before`)."""
    failed: dict | None = None
    """What the last batch into the folder remembers of this log, if the data stopped it
    (:mod:`haulcli.fleet.failed`: its input's hash, the parameters' and read options'
    digest, under this haulcli version); None: not remembered."""
    verified: dict | None = None
    """What the last batch into the folder remembers of this log, if it was up to date
    or analyzed then: the stamps of its input and outputs (:mod:`haulcli.fleet.
    verified`); a log whose files all have them still is up to date without a hash."""

    @functools.cached_property
    def outputs(self) -> LogOutputs:
        """The log's output paths (made once a job: a year's re-run asks for them of
        every log several times)."""
        return LogOutputs.of(self.path, self.folder, self.seconds_format, self.read.machine)


class _Stopping(BaseException):
    """The run is being stopped: abandon this log (its temporaries are removed)."""


#: Set in a pool worker by SIGTERM: the log being analyzed stops at its next chunk.
_STOP = {"now": False}
#: Logs this process is analyzing now (:func:`run_one`): a pool worker told to stop exits
#: once it has none.
_BUSY = {"jobs": 0}
#: Seconds a stopped pool worker stays once idle, for its last result to reach the pool.
IDLE_EXIT_S = 0.3
#: Seconds a pool worker whose batch is gone gives its log to stop before it exits.
ORPHAN_GRACE_S = 30.0


def worker_start(threads: int = 0, owner: int | None = None) -> None:
    """A pool worker's first act: stop on SIGTERM (at the next chunk, and exit once the
    log has stopped; at once when idle), leave Ctrl-C to the main process (which stops
    the workers itself); with ``threads``, the threads pyarrow may use (the CPUs shared
    out among the workers); with ``owner``, the batch's process, whose end (killed
    outright, say) stops this worker too (:func:`_watch`), so no worker outlives its
    batch."""
    if threads:
        import pyarrow as pa

        pa.set_cpu_count(threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _worker_stop)
    if owner is not None:
        import threading

        threading.Thread(target=_watch, args=(owner,), name="haulcli-owner", daemon=True).start()


def _worker_stop(signum, _frame) -> None:
    _STOP["now"] = True
    if not _BUSY["jobs"]:  # waiting for a log: nothing to stop
        os._exit(128 + signum)


def _owner_gone(owner: int, timeout: float) -> bool:
    """Whether the process ``owner`` has ended, waiting up to ``timeout`` seconds."""
    try:
        os.kill(owner, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass
    time.sleep(timeout)
    return False


def _watch(owner: int) -> None:
    """A pool worker's thread: once the batch's process ``owner`` has ended, or SIGTERM
    has stopped this worker, the log being analyzed stops at its next chunk (its
    temporaries removed) and the worker exits as soon as it has none. (The pool's
    forkserver and resource tracker end with the last of their workers.)"""
    import select

    try:
        pidfd: int | None = os.pidfd_open(owner)  # readable once the owner has ended
    except (AttributeError, OSError):
        pidfd = None
    while True:
        if pidfd is not None:
            gone = bool(select.select([pidfd], [], [], 0.2)[0])
        else:
            gone = _owner_gone(owner, 0.2)
        if gone or _STOP["now"]:
            break
    _STOP["now"] = True
    deadline = time.monotonic() + (ORPHAN_GRACE_S if gone else STOP_GRACE_S)
    idle_since = None
    while time.monotonic() < deadline:
        if _BUSY["jobs"]:
            idle_since = None
        elif idle_since is None:
            idle_since = time.monotonic()
        elif time.monotonic() - idle_since >= IDLE_EXIT_S:
            break
        time.sleep(0.05)
    os._exit(1 if gone else 143)


#: Seconds a pool worker stopped by SIGTERM gives its log before it exits (the pool
#: kills it a little later, :data:`haulcli.fleet.executors.STOP_TIMEOUT_S`).
STOP_GRACE_S = 60.0


def _stop_check(job: Job) -> Callable[[], bool]:
    """A function telling whether this run is being stopped (cheap to call per chunk)."""
    if job.stop_event is None:
        return lambda: _STOP["now"]
    from distributed import Event

    event, last = Event(job.stop_event), [-STOP_POLL_S]

    def asked() -> bool:
        now = time.monotonic()
        if now - last[0] < STOP_POLL_S:
            return False
        last[0] = now
        return event.is_set()

    return asked


#: Called at every chunk of a log analyzed in this process (the command line sets it to
#: raise a signal again that a library swallowed); None in a pool worker.
CHUNK_CHECK: dict[str, Callable[[], None] | None] = {"check": None}

#: For the test suite's interrupt tests only: with this variable set to ``n`` in the
#: environment, a process that has finished ``n`` logs holds the next one after its first
#: chunk until the run is stopped (at most :data:`HOLD_MAX_S`), so that a batch is surely
#: at work, a temporary of it written, when a test signals it, on a machine of any speed.
HOLD_ENV = "HAULCLI_TEST_HOLD_AFTER"
HOLD_MAX_S = 120.0
#: Logs this process has finished (:func:`run_one`), for :data:`HOLD_ENV`.
_FINISHED = {"logs": 0}


def _raising(asked: Callable[[], bool]) -> Callable[[int], None]:
    check = CHUNK_CHECK["check"]
    after = os.environ.get(HOLD_ENV)
    hold = [after is not None and _FINISHED["logs"] >= int(after)]

    def progress(rows: int) -> None:
        if check is not None:
            check()
        if asked():
            raise _Stopping
        if hold[0] and rows:  # the first chunk of the analysis is written
            hold[0] = False
            deadline = time.monotonic() + HOLD_MAX_S
            while time.monotonic() < deadline:
                progress(0)
                time.sleep(0.02)

    return progress


#: What became of a log: ``ok`` analyzed, ``failed`` the data stopped the analysis,
#: ``error`` nothing of it written, ``skipped`` up to date, ``stopped`` the run is being
#: stopped.
Status = Literal["ok", "failed", "error", "skipped", "stopped"]


@dataclass(frozen=True)
class LogResult:
    """What became of one log in a batch (picklable: it comes back from a pool worker or
    a dask task); :func:`dataclasses.asdict` gives it as a dict of the same keys."""

    log: str
    file: str
    status: Status = "stopped"
    message: str | None = None
    """What went wrong, for ``failed`` and ``error``."""
    reason: str | None = None
    """The first error-level problem, for ``failed``."""
    seconds: int = 0
    """Seconds of the log."""
    truck_id: str | None = None
    first: str | None = None
    """The log's first time, as its summary gives it."""
    warnings: int = 0
    """The warning-level problems its summary counts."""
    report_s: float = 0.0
    """Seconds the worker spent drawing the log's report (0: none drawn)."""
    report_error: str | None = None
    """Why the log's report could not be written (its outputs are)."""
    note: str | None = None
    """Why it was analyzed again although its summary said it was up to date (an
    output missing, or not the file its summary records)."""

    @property
    def done(self) -> bool:
        """Whether the log has its outputs of this run (analyzed or up to date)."""
        return self.status in ("ok", "skipped")

    @property
    def bad(self) -> bool:
        """Whether the log could not be analyzed (the data stopped it, or an error)."""
        return self.status in ("failed", "error")


def skipped(job: Job, summary: Mapping[str, Any]) -> LogResult:
    """The result of a log whose outputs are up to date, from its ``summary``."""
    quality = summary.get("quality") or {}
    return LogResult(
        job.log,
        job.path,
        "skipped",
        seconds=quality.get("seconds", 0),
        truck_id=truck_id(job, summary),
        first=(summary.get("input") or {}).get("first"),
        warnings=quality.get("warnings", 0),
    )


def run_one(job: Job) -> LogResult:
    """Analyze one log into its outputs, or skip it when they are up to date (unless the
    job is ``checked`` already: found not up to date, :func:`up_to_date`).

    Never raises for the log's data, an option that does not fit it or a failed write:
    the returned :class:`LogResult` says what happened.
    """
    _BUSY["jobs"] += 1
    try:
        return _run_one(job)
    finally:
        _BUSY["jobs"] -= 1
        _FINISHED["logs"] += 1


def _run_one(job: Job) -> LogResult:
    result = _analyzed_one(job)
    if (
        job.report
        and result.status in ("ok", "failed")
        or (job.report_only and result.status == "skipped")
    ):
        return _with_report(job, result)
    return result


def report_is_stale(job: Job) -> bool:
    """Whether a log's report (HTML and Markdown beside its outputs) is missing or older
    than the outputs it is drawn from."""
    return job.report is not None and not job.report.is_current(job.outputs, Path(job.folder))


def _with_report(job: Job, result: LogResult) -> LogResult:
    """``result`` once the log's report is drawn beside its outputs, with the seconds it
    took; a report that cannot be written is said, the log's outputs stand."""
    import time

    assert job.report is not None
    start = time.perf_counter()
    try:
        job.report.log(job.outputs)
    except OSError as exc:
        return replace(result, report_error=f"its report could not be written ({os_reason(exc)})")
    except Exception as exc:  # a bug: said for this log, its outputs stand
        return replace(result, report_error=f"internal error: {type(exc).__name__}: {exc}")
    return replace(result, report_s=time.perf_counter() - start)


def _analyzed_one(job: Job) -> LogResult:
    result = LogResult(job.log, job.path, note=job.note)
    asked = _stop_check(job)
    if asked():
        return result
    if job.report_only:
        previous = up_to_date(job)
        if previous is not None:
            return skipped(job, previous)
    if not (job.force or job.checked):
        why: list[str] = []
        previous = up_to_date(job, why)
        if previous is not None:
            return skipped(job, previous)
        failed = failed_before(job)
        if failed is not None:
            return remembered(job, failed)
        result = replace(result, note=why[0] if why else None)
    from haulcli.jobs import analyze_log

    try:
        done = analyze_log(
            job.path,
            Path(job.folder),
            job.truck,
            job.options,
            job.read,
            job.seconds_format,
            _raising(asked),
            truck_id=job.read.machine or name_truck_id(job),
        )
    except _Stopping:
        return result
    except UsageError as exc:  # an option that does not fit this log (no speed channel)
        return _error(job, str(exc))
    except OSError as exc:  # a full disk, a mount gone read-only: this log's set is gone
        reason = os_reason(exc)
        message = f"cannot write its outputs in {job.folder} ({reason}); nothing of it was written"
        return _error(job, message)
    except Exception as exc:  # a bug: reported for this log, the others go on
        return _error(job, f"internal error: {type(exc).__name__}: {exc}")
    summary = done.summary
    quality = summary["quality"]
    result = replace(
        result,
        seconds=quality.get("seconds", 0),
        truck_id=truck_id(job, summary),
        first=summary["input"].get("first"),
        warnings=quality.get("warnings", 0),
    )
    if done.failed:
        errors = done.problems.errors
        return replace(
            result,
            status="failed",
            message=f"the data stopped the analysis ({errors} error{'s' * (errors != 1)})",
            reason=first_error(summary),
        )
    return replace(result, status="ok")


def _error(job: Job, message: str) -> LogResult:
    """Nothing of the log was written: its outputs of an earlier run stand as they were,
    a whole set (an earlier good result is not lost to a full disk)."""
    tid = name_truck_id(job)
    return LogResult(job.log, job.path, "error", message, truck_id=tid, note=job.note)


def first_error(summary: Mapping[str, Any]) -> str | None:
    """The first error-level problem of a summary, as ``kind: message``."""
    for problem in summary.get("problems") or []:
        if problem.get("severity") == "error":
            where = f" (row {problem['row']})" if problem.get("row") is not None else ""
            return f"{problem['kind']}: {problem['message']}{where}"
    return None


# -- resumability ------------------------------------------------------------------------


def parameters(truck: Truck, options: Options) -> dict:
    """The ``parameters`` section a log's summary has when analyzed with these options
    by this haulcli (as read back from the JSON), but those learned from each log's own
    data (``PER_LOG_PARAMETERS``: the reference pressures of ``--reference log``, which
    the input's content hash stands for)."""
    from haulcli.pipeline.analysis import planned_parameters

    return json.loads(dumps_json(planned_parameters(truck, options)))


def _planned(recorded) -> dict | None:
    """A summary's ``parameters`` as :func:`parameters` gives them (those learned from
    the log's data left out)."""
    from haulcli.pipeline.analysis import PER_LOG_PARAMETERS

    if not isinstance(recorded, dict):
        return None
    return {k: v for k, v in recorded.items() if k not in PER_LOG_PARAMETERS}


#: The flag of each read option, for messages.
READ_FLAGS = {
    "units": "--units",
    "column_map": "--map",
    "machine": "--machine",
    "strict": "--strict",
    "max_bad_fraction": "--max-bad-fraction",
    "keep_glitches": "--keep-glitches",
    "timezone": "--timezone",
    "time_format": "--time-format",
    "dayfirst": "--dayfirst/--monthfirst",
    "resample": "--resample",
    "delimiter": "--delimiter",
    "decimal": "--decimal",
    "sheet": "--sheet",
    "skip_rows": "--skip-rows",
    "positions": "--positions",
    "positions_tolerance": "--positions-tolerance",
    "positions_sheet": "--positions-sheet",
    "positions_truck": "--positions-truck",
    "positions_max_gap": "--positions-max-gap",
    "positions_offset": "--positions-offset",
}


def changed_read_options(recorded: dict, read: ReadOptions) -> list[str]:
    """The flags of the read options that differ from ``recorded`` (a fleet summary's
    ``options.read``; an option it lacks, from a haulcli that had not got it, was left
    at its default), but ``--strict``: it changes a log only where it has warnings."""
    from haulcli.jobs import ReadOptions

    now = _graded_alike(read.record())
    then = _graded_alike(ReadOptions().record() | recorded)
    return [READ_FLAGS.get(k, k) for k in dict.fromkeys([*now, *then]) if now.get(k) != then.get(k)]


def read_summary(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _strict_as_recorded(summary: dict, strict: bool) -> bool:
    """Whether the summary's problems were graded as ``strict`` grades them (a log
    without warning-level problems is graded alike either way)."""
    from haulcli.io.validation import KINDS

    for problem in summary.get("problems") or []:
        if KINDS.get(problem.get("kind"), ("error",))[0] == "warning":
            if (problem.get("severity") == "error") != strict:
                return False
    return True


def _calibration_as_recorded(summary: dict, options: Options) -> bool:
    """Whether the summary's cycles were calibrated as ``options`` ask
    (``--payload-calibration``: the summary's ``cycles.payload_calibration.requested``;
    a summary without cycles has no payload to calibrate)."""
    cycles = summary.get("cycles")
    if cycles is None or "payload_calibration" not in cycles:  # a trend export's none
        return True
    recorded = (cycles.get("payload_calibration") or {}).get("requested")
    return recorded == getattr(options, "payload_calibration", "profile")


def _graded_alike(record: dict) -> dict:
    """Read options but ``strict`` (:func:`_strict_as_recorded` judges it)."""
    return {k: v for k, v in record.items() if k != "strict"}


def up_to_date(job: Job, why: list[str] | None = None) -> dict | None:
    """The log's summary if its outputs are up to date, else None.

    Up to date: the summary says the analysis finished, with this haulcli's schema, the
    job's parameters (haulcli version included) and grading (``--strict``); every table
    the job writes is there; the input's bytes hash as the summary records; and every
    output is the file the summary records (its ``outputs``: size, then hash), so a file
    truncated, emptied, deleted or copied over since is analyzed again (``why``, if
    given, is told so: the one case where a summary that says up to date is not). A log
    the data stopped is never up to date: it is tried again. The summary records the
    read options the log was read with (``input.read``): they must be the job's (but
    ``--strict``, which only grades).
    """
    paths = job.outputs
    summary = read_summary(paths.summary)
    if summary is None or summary.get("schema_version") != contract.SCHEMA_VERSION:
        return None
    quality = summary.get("quality") or {}
    if quality.get("status") != "ok" or _planned(summary.get("parameters")) != job.parameters:
        return None
    if not _strict_as_recorded(summary, job.read.strict):
        return None
    if not _calibration_as_recorded(summary, job.options):
        return None
    recorded = (summary.get("input") or {}).get("read")
    if not isinstance(recorded, dict) or _graded_alike(recorded) != _graded_alike(
        job.read.record()
    ):
        return None
    needed = [paths.events, paths.damage, paths.rainflow]
    if job.seconds_format != "none":
        needed.append(paths.seconds)
    if "resolution" in summary:  # a trend export: its intervals, no seconds or fatigue
        needed = [paths.events, paths.intervals]
    if quality.get("cycles"):
        needed += [paths.cycles, paths.cycles_parquet]
    records = summary.get("outputs")
    if not isinstance(records, dict):
        return None
    names = {p.name for p in needed}
    if not names <= set(records):  # that run did not write them: other options
        return None
    if job.read.positions is not None:  # the position file as it was, too
        from haulcli.io.positions import feed_hash

        placed = (summary.get("input") or {}).get("positions") or {}
        if placed.get("content_hash") != feed_hash(job.read.positions):
            return None
    recorded = (summary.get("input") or {}).get("content_hash")
    if recorded is None or recorded != contract.file_hash(job.path):  # the costly checks, last
        return None
    folder = paths.summary.parent
    ordered = sorted(records.items(), key=lambda item: item[0] not in names)  # needed first
    for name, record in ordered:
        path = folder / name
        try:
            size = path.stat().st_size
        except OSError:
            return _stale(why, f"{name} is missing")
        if not isinstance(record, dict) or size != record.get("bytes"):
            return _stale(why, f"{name} is not the file its summary records (its size)")
    for name, record in ordered:
        if contract.file_hash(folder / name) != record.get("sha256"):
            return _stale(why, f"{name} is not the file its summary records (its hash)")
    return summary


def failed_before(job: Job) -> dict | None:
    """The record of the log's last run if the data stopped it and nothing it depends on
    changed since: the last batch remembers it so (:attr:`Job.failed`, under this
    haulcli version, with these parameters and read options), its record still says
    ``failed`` with the input's content hash remembered, and the input still has those
    bytes; else None.

    The record is ``<stem>.failed.json`` beside a last good set, else the log's summary
    with ``status`` ``failed``. Such a log is not tried again (the same bytes give the
    same problems) until one of those changes, or ``--retry-failed`` asks."""
    if job.retry_failed or job.failed is None:
        return None
    if job.failed.get("options") != failed_memo(job)["options"]:
        return None
    paths = job.outputs
    summary = read_summary(paths.failed) if paths.failed.is_file() else None
    summary = summary or read_summary(paths.summary)
    if summary is None or summary.get("schema_version") != contract.SCHEMA_VERSION:
        return None
    if (summary.get("quality") or {}).get("status") != "failed":
        return None
    hashed = (summary.get("input") or {}).get("content_hash")
    if hashed != job.failed.get("content_hash") or hashed != contract.file_hash(job.path):
        return None
    return summary


def failed_memo(job: Job) -> dict:
    """What a failed log is remembered by (:mod:`haulcli.fleet.failed`), but its input's
    hash: a digest of the job's parameters (the haulcli version among them) and read
    options (``strict`` but grades: left out)."""
    import hashlib
    import json

    read = _graded_alike(job.read.record())
    text = json.dumps([job.parameters, read], sort_keys=True, default=str)
    return {"options": hashlib.sha256(text.encode()).hexdigest()[:32]}


def remembered(job: Job, summary: Mapping[str, Any]) -> LogResult:
    """The result of a log the data stopped last time, not tried again
    (:func:`failed_before`): ``failed``, with the first error as then, saying so."""
    quality = summary.get("quality") or {}
    errors = quality.get("errors") or 0
    return LogResult(
        job.log,
        job.path,
        "failed",
        f"the data stopped the analysis ({errors} error{'s' * (errors != 1)}) when it was "
        "last tried, with these bytes and this haulcli version: not tried again "
        "(--retry-failed tries it)",
        reason=first_error(summary),
        seconds=quality.get("seconds", 0),
        truck_id=truck_id(job, summary),
        first=(summary.get("input") or {}).get("first"),
        warnings=quality.get("warnings", 0),
    )


def _stale(why: list[str] | None, reason: str) -> dict | None:
    """An output not as the summary says: the log is analyzed again, ``why`` told."""
    if why is not None:
        why.append(f"analyzed again: {reason}")
    return None


# -- truck id ----------------------------------------------------------------------------


def truck_id(job: Job, summary: Mapping[str, Any]) -> str:
    """The truck of a log: the machine a long export names, else the first group of
    ``--truck-id-from`` on the file name, else the file's stem."""
    return log_truck_id(job.path, summary.get("input") or {}, job.read.machine, job.truck_id_from)


def name_truck_id(job: Job) -> str:
    """The truck of a log from its file name alone (see :func:`file_truck_id`)."""
    return file_truck_id(job.path, job.truck_id_from)


def truck_id_pattern(pattern: str | None) -> str | None:
    """Check a ``--truck-id-from`` pattern: a regular expression with a group.

    Raises
    ------
    UsageError
        It is not a regular expression, or has no group to take the id from.
    """
    if pattern is None:
        return None
    try:
        compiled = re.compile(pattern)
    except re.error as exc:
        raise UsageError(
            f"truck_id_from {pattern!r}: not a regular expression ({exc})", field="truck_id_from"
        ) from None
    if compiled.groups < 1:
        raise UsageError(
            f"truck_id_from {pattern!r}: put the truck id in a group, e.g. '^(T\\d+)_'",
            field="truck_id_from",
        )
    return pattern
