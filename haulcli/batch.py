"""A fleet's logs in one run: discovery, the per-file work, resumability, executors and
the fleet tables.

The unit of work is one log file, analyzed by :func:`haulcli.jobs.analyze_log` into its
outputs under ``--out`` (mirroring the folders the logs were found in). :func:`run_one`
does that for one :class:`Job` and returns a small dict, so the same function runs in
this process, in a process pool or on a dask.distributed cluster. It first checks
whether the log's outputs are up to date (same input bytes, haulcli version and
parameters, same read options: units, column map, times, delimiters ...) and skips it
if they are.

The fleet tables are made afterwards from the logs' summaries on disk, in an order that
depends only on the logs (truck, first time, log), so they are the same byte for byte
whichever executor ran, with however many workers, and whether a log was analyzed now or
skipped as up to date.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import glob
import json
import multiprocessing
import os
import re
import signal
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING

import numpy as np

from haulcli import __version__, contract
from haulcli.contract import LogOutputs
from haulcli.errors import HaulError, UsageError
from haulcli.io.writers import OutputSet, dumps_json, remove_stale, rows_csv
from haulcli.profiles import POSITIONS, Truck

if TYPE_CHECKING:  # the pipeline loads in the workers and when the logs are found
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options

#: The folder below ``--out`` that holds the fleet tables.
FLEET_FOLDER = "fleet"
#: The fleet tables, in the order they are listed.
FLEET_FILES = ("cycles.parquet", "logs.csv", "policy.csv", "struts.csv", "summary.json")
#: Bumped whenever a column of a fleet table or a key of the fleet summary changes.
FLEET_SCHEMA_VERSION = 2
#: Executors :func:`run` knows.
EXECUTORS = ("process", "dask")
#: Jobs kept queued per worker: enough to keep every worker busy, few enough that a
#: stop has little to cancel and a cluster's scheduler never holds a year of tasks.
QUEUED_PER_WORKER = 2
#: Seconds the workers are given to stop at their next chunk before they are killed.
STOP_TIMEOUT_S = 30.0
#: Seconds between two looks at the stop flag of a dask run from inside a task.
STOP_POLL_S = 1.0

_GLOB_CHARS = re.compile(r"[*?\[]")


# -- discovery ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Found:
    """One log found: where it is, its name in the fleet tables, where its outputs go."""

    path: str
    """The file as found (the argument's folder joined with the path below it)."""
    log: str
    """The path below the folder it was found in (``/``-separated): the fleet key."""
    folder: str
    """Its output folder: ``--out`` joined with the log's folder below the argument's."""


def _is_log(path: Path) -> bool:
    from haulcli.jobs import is_log_file

    return is_log_file(path) and not _is_fleet_table(path)


def _is_fleet_table(path: Path) -> bool:
    """Whether a file is a fleet table of a batch (another run's ``--out`` below a folder)."""
    return (
        path.parent.name == FLEET_FOLDER
        and path.name in FLEET_FILES
        and (path.parent / "summary.json").is_file()
    )


def _walk(folder: Path, prune: set[Path], notes: list[str]) -> list[Path]:
    """Every log below ``folder`` (hidden folders and ``prune`` left out), sorted."""

    def unreadable(exc: OSError) -> None:
        notes.append(f"{exc.filename}: cannot list this folder ({exc.strerror}); skipped")

    files = []
    for top, folders, names in os.walk(folder, onerror=unreadable):
        here = Path(top)
        folders[:] = sorted(
            d for d in folders if not d.startswith(".") and (here / d).resolve() not in prune
        )
        files += [here / n for n in sorted(names) if _is_log(here / n)]
    return files


def _glob_root(pattern: str) -> Path:
    """The folder of a pattern before its first wildcard (the root its matches mirror)."""
    parts = []
    for part in Path(pattern).parts:
        if _GLOB_CHARS.search(part):
            break
        parts.append(part)
    return Path(*parts) if parts else Path(".")


def discover(
    inputs: Iterable[str], out, machine: str | None = None
) -> tuple[list[Found], list[str]]:
    """The logs of folders (recursively), glob patterns and files, in argument order.

    A folder gives the CSV, Parquet and Excel (``.xlsx``) files below it, as
    :func:`haulcli.jobs.find_logs` takes them from a folder (never haulcli's own outputs
    or fleet tables, hidden files or anything in ``--out``); each log's outputs go to the
    same folder below ``out`` as the log is below the argument (a file's go to ``out``
    itself). A file reached twice is taken once.

    Returns
    -------
    (list of Found, list of str)
        The logs, and notes on folders that could not be listed.

    Raises
    ------
    UsageError
        An argument is neither a file, a folder nor a pattern matching any; or stdin.
    HaulError
        A folder or pattern holds no log; two logs would write the same outputs.
    """
    from haulcli.jobs import LOG_KINDS

    out = Path(out)
    prune = {out.resolve(), (out / FLEET_FOLDER).resolve()}
    found: list[Found] = []
    seen: set[Path] = set()
    notes: list[str] = []
    for arg in inputs:
        path = Path(arg)
        if arg == "-":
            raise UsageError("batch reads log files: - (stdin) is for haulcli analyze")
        if path.is_dir():
            root, files = path, _walk(path, prune, notes)
            if not files:
                raise HaulError(f"{arg}: no {LOG_KINDS} logs in this folder or below it")
        elif path.exists():
            root, files = path.parent, [path]
        elif _GLOB_CHARS.search(arg):
            root, files = _glob_root(arg), []
            for match in sorted(glob.glob(arg, recursive=True)):
                m = Path(match)
                if m.is_dir():
                    files += _walk(m, prune, notes)
                elif _is_log(m) and not any(p in prune for p in m.resolve().parents):
                    files.append(m)
            if not files:
                raise HaulError(f"{arg}: no {LOG_KINDS} logs match this pattern")
        else:
            raise UsageError(f"{arg}: no such file, folder or matching pattern")
        for file in files:
            key = file.resolve()
            if key in seen:
                continue
            seen.add(key)
            below = PurePosixPath(file.relative_to(root).as_posix())
            folder = out.joinpath(*below.parent.parts)
            found.append(Found(str(file), str(below), str(folder)))
    _refuse_clashes(found, out, machine)
    return found, notes


def _refuse_clashes(found: list[Found], out: Path, machine: str | None) -> None:
    fleet = out / FLEET_FOLDER
    stems: dict[tuple[str, str], str] = {}
    for f in found:
        if Path(f.folder) == fleet:
            raise HaulError(
                f"{f.path}: its outputs would go to {fleet}, the folder of the fleet tables; "
                "rename its folder or give the folder above it"
            )
        outputs = LogOutputs.of(f.path, f.folder, machine=machine)
        key = (f.folder, outputs.stem)
        if key in stems:
            raise HaulError(
                f"{stems[key]} and {f.path} would write the same outputs "
                f"({Path(f.folder) / outputs.stem}.*): rename one, or batch them into "
                "different --out folders"
            )
        stems[key] = f.path


# -- one log: the work of a worker --------------------------------------------------------


@dataclass(frozen=True)
class Job:
    """Everything a worker needs for one log (picklable: plain data and dataclasses)."""

    path: str
    log: str
    folder: str
    truck: Truck
    options: Options
    read: ReadOptions
    fmt: str = "none"
    parameters: dict | None = None
    """The summary's ``parameters`` an up-to-date analysis has (:func:`parameters`)."""
    force: bool = False
    truck_id_from: str | None = None
    stop_event: str | None = None
    """Name of the dask.distributed Event a dask run sets to stop its tasks."""

    @property
    def outputs(self) -> LogOutputs:
        return LogOutputs.of(self.path, self.folder, self.fmt, self.read.machine)


class _Stopping(BaseException):
    """The run is being stopped: abandon this log (its temporaries are removed)."""


#: Set in a pool worker by SIGTERM: the log being analyzed stops at its next chunk.
_STOP = {"now": False}


def _worker_start(threads: int = 0) -> None:
    """A pool worker's first act: stop on SIGTERM at the next chunk, leave Ctrl-C to the
    main process (which stops the workers itself); with ``threads``, the threads pyarrow
    may use (the CPUs shared out among the workers)."""
    if threads:
        import pyarrow as pa

        pa.set_cpu_count(threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _worker_stop)


def _worker_stop(_signum, _frame) -> None:
    _STOP["now"] = True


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


def _raising(asked: Callable[[], bool]) -> Callable[[int], None]:
    def progress(_rows: int) -> None:
        if asked():
            raise _Stopping

    return progress


def run_one(job: Job) -> dict:
    """Analyze one log into its outputs, or skip it when they are up to date.

    Never raises for the log's data, an option that does not fit it or a failed write:
    the returned dict says what happened. Keys: ``log``, ``file``, ``status``
    (``ok``, ``failed``: the data stopped the analysis, ``error``: nothing written,
    ``skipped``: up to date, ``stopped``: the run is being stopped), ``message`` and
    ``reason`` (for failed and error), ``seconds`` (of the log), ``truck_id`` and
    ``first`` (the log's first time, as its summary gives it).
    """
    result = {
        "log": job.log,
        "file": job.path,
        "status": "stopped",
        "message": None,
        "reason": None,
        "seconds": 0,
        "truck_id": None,
        "first": None,
    }
    asked = _stop_check(job)
    if asked():
        return result
    if not job.force:
        summary = up_to_date(job)
        if summary is not None:
            seconds = summary["quality"].get("seconds", 0)
            return result | {
                "status": "skipped",
                "seconds": seconds,
                "truck_id": truck_id(job, summary),
                "first": summary["input"].get("first"),
            }
    from haulcli.jobs import analyze_log

    try:
        done = analyze_log(
            job.path, Path(job.folder), job.truck, job.options, job.read, job.fmt, _raising(asked)
        )
    except _Stopping:
        return result
    except UsageError as exc:  # an option that does not fit this log (no speed channel)
        return result | _error(job, str(exc))
    except OSError as exc:  # a full disk, a mount gone read-only: this log's set is gone
        reason = exc.strerror or str(exc)
        message = f"cannot write its outputs in {job.folder} ({reason}); nothing of it was written"
        return result | _error(job, message)
    except Exception as exc:  # a bug: reported for this log, the others go on
        return result | _error(job, f"internal error: {type(exc).__name__}: {exc}")
    summary = done.summary
    quality = summary["quality"]
    result |= {
        "seconds": quality.get("seconds", 0),
        "truck_id": truck_id(job, summary),
        "first": summary["input"].get("first"),
    }
    if done.failed:
        return result | {
            "status": "failed",
            "message": f"the data stopped the analysis ({done.problems.errors} errors)",
            "reason": _first_error(summary),
        }
    return result | {"status": "ok"}


def _error(job: Job, message: str) -> dict:
    """Nothing of the log was written: its outputs of an earlier run go too, so the folder
    never mixes two runs."""
    remove_stale(job.outputs.data_files())
    return {"status": "error", "message": message, "truck_id": _truck_id_of_name(job)}


def _first_error(summary: dict) -> str | None:
    """The first error-level problem of a summary, as ``kind: message``."""
    for problem in summary.get("problems") or []:
        if problem.get("severity") == "error":
            where = f" (row {problem['row']})" if problem.get("row") is not None else ""
            return f"{problem['kind']}: {problem['message']}{where}"
    return None


# -- resumability ------------------------------------------------------------------------


def parameters(truck: Truck, options: Options) -> dict:
    """The ``parameters`` section a log's summary has when analyzed with these options
    by this haulcli (as read back from the JSON)."""
    from haulcli.pipeline import Analysis

    made = Analysis(truck, options, "timestamp", has_speed=True).parameters()
    return json.loads(dumps_json(made))


#: The flag of each read option, for messages.
READ_FLAGS = {
    "units": "--units",
    "column_map": "--map",
    "machine": "--machine",
    "strict": "--strict",
    "max_bad_fraction": "--max-bad-fraction",
    "timezone": "--timezone",
    "time_format": "--time-format",
    "dayfirst": "--dayfirst/--monthfirst",
    "resample": "--resample",
    "delimiter": "--delimiter",
    "decimal": "--decimal",
    "sheet": "--sheet",
}


def changed_read_options(recorded: dict, read: ReadOptions) -> list[str]:
    """The flags of the read options that differ from ``recorded`` (a fleet summary's
    ``options.read``; an option it lacks, from a haulcli that had not got it, was left
    at its default), but ``--strict``: it changes a log only where it has warnings."""
    from haulcli.jobs import ReadOptions

    now = _graded_alike(read.record())
    then = _graded_alike(ReadOptions().record() | recorded)
    return [READ_FLAGS.get(k, k) for k in dict.fromkeys([*now, *then]) if now.get(k) != then.get(k)]


def _read_summary(path: Path) -> dict | None:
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


def _graded_alike(record: dict) -> dict:
    """Read options but ``strict`` (:func:`_strict_as_recorded` judges it)."""
    return {k: v for k, v in record.items() if k != "strict"}


def up_to_date(job: Job) -> dict | None:
    """The log's summary if its outputs are up to date, else None.

    Up to date: the summary says the analysis finished, with this haulcli's schema, the
    job's parameters (haulcli version included) and grading (``--strict``); every table
    the job writes is there; and the input's bytes hash as the summary records. A log
    the data stopped is never up to date: it is tried again. The summary records the
    read options the log was read with (``input.read``): they must be the job's (but
    ``--strict``, which only grades).
    """
    paths = job.outputs
    summary = _read_summary(paths.summary)
    if summary is None or summary.get("schema_version") != contract.SCHEMA_VERSION:
        return None
    quality = summary.get("quality") or {}
    if quality.get("status") != "ok" or summary.get("parameters") != job.parameters:
        return None
    if not _strict_as_recorded(summary, job.read.strict):
        return None
    recorded = (summary.get("input") or {}).get("read")
    if not isinstance(recorded, dict) or _graded_alike(recorded) != _graded_alike(
        job.read.record()
    ):
        return None
    needed = [paths.events]
    if job.fmt != "none":
        needed.append(paths.seconds)
    if quality.get("cycles"):
        needed.append(paths.cycles)
    if not all(p.exists() for p in needed):
        return None
    recorded = (summary.get("input") or {}).get("content_hash")
    if recorded is None or recorded != contract.file_hash(job.path):  # the costly check, last
        return None
    return summary


# -- truck id ----------------------------------------------------------------------------


def truck_id(job: Job, summary: dict) -> str:
    """The truck of a log: the machine a long export names, else the first group of
    ``--truck-id-from`` on the file name, else the file's stem."""
    info = summary.get("input") or {}
    column = (info.get("columns") or {}).get("name")
    if info.get("layout") == "long" and column:
        name = job.read.machine or _first_machine(job.path, column)
        if name:
            return name
    return _truck_id_of_name(job)


def _truck_id_of_name(job: Job) -> str:
    name = Path(job.path).name
    if job.truck_id_from:
        match = re.search(job.truck_id_from, name)
        if match and match.group(1):
            return match.group(1)
    return Path(job.path).stem


def _first_machine(path: str, column: str) -> str | None:
    """The first machine name in a long export's name column."""
    import pyarrow as pa

    from haulcli.io.source import Source

    try:
        source = Source(path)
    except HaulError:
        return None
    try:
        for batch in source.batches([column], 4096, 1 << 16):
            for value in batch.column(0).to_pylist():
                if value is not None and str(value).strip():
                    return str(value).strip()
    except (HaulError, pa.ArrowException, OSError):
        return None
    finally:
        source.close()
    return None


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
        raise UsageError(f"--truck-id-from {pattern!r}: not a regular expression ({exc})") from None
    if compiled.groups < 1:
        raise UsageError(
            f"--truck-id-from {pattern!r}: put the truck id in a group, e.g. '^(T\\d+)_'"
        )
    return pattern


# -- executors ---------------------------------------------------------------------------


def cpu_count() -> int:
    """CPUs this process may run on (the default number of workers)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def check_executor(executor: str, scheduler: str | None) -> None:
    """Refuse an executor that cannot run here, before any work is done.

    Raises
    ------
    UsageError
        An unknown executor; ``--scheduler`` without dask; dask not installed.
    """
    if executor not in EXECUTORS:
        raise UsageError(f"--executor {executor!r}: expected {' or '.join(EXECUTORS)}")
    if scheduler and executor != "dask":
        raise UsageError("--scheduler is the address of a dask cluster: add --executor dask")
    if executor == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError(
                "--executor dask needs dask.distributed: pip install 'haulcli[dask]'"
            ) from None


def run(
    jobs: list[Job],
    workers: int = 1,
    executor: str = "process",
    scheduler: str | None = None,
    on_result: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Run :func:`run_one` over the jobs on a new :func:`start_executor`; return the
    results in the jobs' order (see :meth:`Runner.run`)."""
    with start_executor(executor, workers, scheduler) as runner:
        return runner.run(jobs, on_result)


@contextlib.contextmanager
def start_executor(kind: str = "process", workers: int = 1, scheduler: str | None = None):
    """An executor, started now so that its start-up overlaps finding the logs; closed
    (its workers and any cluster it started stopped) when the block is left.

    ``process``: with one worker this process itself, else a pool of ``workers``
    processes (forkserver where the platform has it, else spawn). ``dask``: the
    dask.distributed cluster at ``scheduler``, or a ``LocalCluster`` of ``workers``
    single-threaded processes without one.

    Raises
    ------
    UsageError
        See :func:`check_executor`; a scheduler that cannot be reached (when first used).
    """
    check_executor(kind, scheduler)
    if kind == "dask":
        runner: Runner = _Dask(workers, scheduler)
    elif workers <= 1:
        runner = Runner()
    else:
        runner = _Pool(workers)
    try:
        yield runner
    finally:
        with _signals_held():
            runner.close()
        runner.release()


class Runner:
    """Runs :func:`run_one` over jobs; this one in this process, one job after another."""

    def run(self, jobs: list[Job], on_result: Callable[[dict], None] | None = None) -> list[dict]:
        """The results of the jobs, in the jobs' order; ``on_result`` is called with each
        as it comes in (in the order they finish).

        When the run is interrupted (Ctrl-C, SIGTERM) the workers are told to stop, each
        abandons its log at the next chunk (removing its temporaries), finished logs keep
        their outputs, and the interruption is raised again once they have stopped.
        """
        results: list[dict | None] = [None] * len(jobs)

        def done(index: int, result: dict) -> None:
            results[index] = result
            if on_result is not None:
                on_result(result)

        try:
            self._run(jobs, done)
        finally:
            unfinished = [job for job, result in zip(jobs, results, strict=True) if result is None]
            with _signals_held():
                sweep(unfinished)
        return results  # type: ignore[return-value]

    def _run(self, jobs: list[Job], done) -> None:
        for index, job in enumerate(jobs):
            done(index, run_one(job))

    def close(self) -> None:
        """Stop the workers (and a cluster this runner started)."""

    def release(self) -> None:
        """Give back what the runner held while it started (Ctrl-C, for a LocalCluster)."""


@contextlib.contextmanager
def _signals_held():
    """Ctrl-C and SIGTERM wait while the workers are being stopped (main thread only)."""
    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    try:
        saved = {n: signal.signal(getattr(signal, n), signal.SIG_IGN) for n in names}
    except ValueError:  # not the main thread: nothing to hold
        yield
        return
    try:
        yield
    finally:
        for name, handler in saved.items():
            signal.signal(getattr(signal, name), handler)


#: Modules a worker loads before its first log (the forkserver's, a dask worker's).
_PRELOAD = ["haulcli.batch", "haulcli.jobs", "haulcli.pipeline"]


def _context():
    """Forkserver where the platform has it (workers forked from a server that has
    haulcli loaded: fast to start, nothing inherited), else spawn. The server is
    started at once: it loads haulcli while this process finds the logs."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    from multiprocessing import forkserver

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(_PRELOAD)
    forkserver.ensure_running()
    return context


def _died(job: Job, exc: BaseException) -> dict:
    return {
        "log": job.log,
        "file": job.path,
        "status": "error",
        "message": f"the worker analyzing it died ({type(exc).__name__}: {exc})",
        "reason": None,
        "seconds": 0,
        "truck_id": _truck_id_of_name(job),
        "first": None,
    }


class _Pool(Runner):
    """A process pool kept a few jobs ahead of its workers.

    A broken pool (a worker killed, say out of memory) is replaced; the jobs it held are
    tried once more, and a job that breaks a pool a second time is reported.
    """

    def __init__(self, workers: int):
        self.workers = workers
        self.context = _context()
        self.pool: ProcessPoolExecutor | None = None
        self.retry: list[tuple[int, Job]] = []
        self.retried: set[int] = set()

    def _new(self, workers: int) -> ProcessPoolExecutor:
        threads = max(cpu_count() // workers, 1)
        return ProcessPoolExecutor(
            workers, self.context, initializer=_worker_start, initargs=(threads,)
        )

    def _run(self, jobs: list[Job], done) -> None:
        if len(jobs) <= 1:
            return super()._run(jobs, done)
        workers = self.pool_size = min(self.workers, len(jobs))
        self.pool = self._new(workers)
        queue: Iterator[tuple[int, Job]] = iter(enumerate(jobs))
        pending: dict = {}
        try:
            self._fill(queue, pending)
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken = []
                for future in finished:
                    item = pending.pop(future)
                    try:
                        done(item[0], future.result())
                    except BrokenProcessPool as exc:
                        broken.append((item, exc))
                if broken:
                    self._renew(pending, broken, done)
                self._fill(queue, pending)
        except BaseException:
            self._stop(pending)
            raise

    def _fill(self, queue, pending) -> None:
        while len(pending) < QUEUED_PER_WORKER * self.pool_size:
            item = self.retry.pop(0) if self.retry else next(queue, None)
            if item is None:
                return
            pending[self.pool.submit(run_one, item[1])] = item

    def _renew(self, pending, broken, done) -> None:
        """After a worker died: a fresh pool, and the jobs the broken one held again."""
        broken += [(item, BrokenProcessPool("the pool broke")) for item in pending.values()]
        pending.clear()
        self.pool.shutdown(wait=False, cancel_futures=True)
        self.pool = self._new(self.pool_size)
        for (index, job), exc in sorted(broken, key=lambda b: b[0][0]):
            if index in self.retried:
                done(index, _died(job, exc))
            else:
                self.retried.add(index)
                self.retry.append((index, job))

    def _stop(self, pending) -> None:
        """SIGTERM to every worker (each stops at its next chunk), then wait for them;
        kill any that has not stopped in :data:`STOP_TIMEOUT_S`."""
        with _signals_held():
            for future in pending:
                future.cancel()
            processes = list((getattr(self.pool, "_processes", None) or {}).values())
            for process in processes:
                with contextlib.suppress(Exception):
                    process.terminate()
            deadline = time.monotonic() + STOP_TIMEOUT_S
            with contextlib.suppress(Exception):
                wait(pending, timeout=STOP_TIMEOUT_S)
            with contextlib.suppress(Exception):
                self.pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                with contextlib.suppress(Exception):
                    process.join(max(deadline - time.monotonic(), 0.1))
                    if process.is_alive():
                        process.kill()
                        process.join(5)
            self.pool = None

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None


class _Dask(Runner):
    """A dask.distributed client, connected (or its LocalCluster started) in a thread
    while this process finds the logs; tasks kept a few ahead of the cluster's threads."""

    def __init__(self, workers: int, scheduler: str | None):
        self.workers, self.scheduler = max(workers, 1), scheduler
        self.client = self.cluster = self.error = None
        # A LocalCluster's worker processes inherit Ctrl-C ignored, as a pool's workers
        # ignore it: Ctrl-C at a terminal reaches every process of the group, and this
        # process stops the workers itself. Ctrl-C waits until the cluster is up.
        self.held = None
        if not scheduler and threading.current_thread() is threading.main_thread():
            self.held = signal.signal(signal.SIGINT, signal.SIG_IGN)
        self.thread = threading.Thread(target=self._connect, name="haulcli-dask", daemon=True)
        self.thread.start()

    def release(self) -> None:
        if self.held is not None:
            signal.signal(signal.SIGINT, self.held)
            self.held = None

    def _connect(self) -> None:
        import logging

        try:
            import dask
            import distributed

            logging.getLogger("distributed").setLevel(logging.ERROR)
            if self.scheduler:
                self.client = distributed.Client(self.scheduler, timeout="20s")
                return
            # The nanny's default MALLOC_TRIM_THRESHOLD_ makes every large array a fresh
            # mapping: measured a third more CPU per log. The statistical profiler feeds
            # the dashboard, which is off; it would only take the GIL from the work.
            config = {
                "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                "distributed.worker.profile.enabled": False,
            }
            with dask.config.set(config):
                self.cluster = distributed.LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                    preload=_PRELOAD,
                )
            self.client = distributed.Client(self.cluster)
        except Exception as exc:  # reported when the client is first needed
            self.error = exc

    def _ready(self):
        self.thread.join()
        self.release()
        if self.client is None:
            where = f"--scheduler {self.scheduler}" if self.scheduler else "a local dask cluster"
            raise UsageError(f"{where}: cannot connect ({self.error})")
        return self.client

    def _run(self, jobs: list[Job], done) -> None:
        import distributed

        client = self._ready()
        name = f"haulcli-stop-{uuid.uuid4().hex}"
        stop = distributed.Event(name, client=client)
        queue = iter(enumerate(jobs))
        pending: dict[str, tuple[int, Job]] = {}
        running = distributed.as_completed()

        def submit() -> None:
            item = next(queue, None)
            if item is None:
                return
            index, job = item
            task = dataclasses.replace(job, stop_event=name)
            future = client.submit(run_one, task, key=f"{name}-{index}", pure=False)
            pending[future.key] = item
            running.add(future)

        try:
            threads = max(sum(client.nthreads().values()), 1)
            for _ in range(QUEUED_PER_WORKER * threads):
                submit()
            for future in running:
                index, job = pending.pop(future.key)
                try:
                    result = future.result()
                except Exception as exc:  # the worker died (KilledWorker), say
                    result = _died(job, exc)
                done(index, result)
                submit()
        except BaseException:
            with _signals_held():
                stop.set()  # running tasks stop at their next chunk, queued ones at once
                with contextlib.suppress(Exception):
                    distributed.wait(list(running.futures), timeout=STOP_TIMEOUT_S)
            raise

    def close(self) -> None:
        self.thread.join()
        for part in (self.client, self.cluster):
            if part is not None:
                with contextlib.suppress(Exception):
                    part.close()
        self.client = self.cluster = None


def sweep(jobs: Iterable[Job]) -> int:
    """Remove temporaries of these logs' outputs a killed worker may have left; return
    how many were removed."""
    wanted: dict[Path, set[str]] = {}
    for job in jobs:
        names = {p.name for p in job.outputs.data_files()}
        wanted.setdefault(Path(job.folder), set()).update(names)
    removed = 0
    for folder, names in wanted.items():
        try:
            entries = os.listdir(folder)
        except OSError:
            continue
        for entry in entries:
            if not (entry.startswith(".") and entry.endswith(".tmp")):
                continue
            target = entry[1 : -len(".tmp")].rpartition(".")[0]
            if target in names:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(folder / entry)
                    removed += 1
    return removed


# -- the batch: jobs in, fleet tables out --------------------------------------------------


@dataclass
class Batch:
    """One batch: the logs found, how to analyze them, and where.

    Build it with :meth:`plan`; :meth:`run` analyzes (or skips) every log and
    :meth:`write_fleet` writes the fleet tables from the logs' summaries.
    """

    out: Path
    found: list[Found]
    truck: Truck
    options: Options
    read: ReadOptions
    fmt: str = "none"
    force: bool = False
    truck_id_from: str | None = None
    notes: list[str] = dataclasses.field(default_factory=list)
    redo_reason: str | None = None
    """Why every log is analyzed again although ``force`` was not given, if it is."""

    @classmethod
    def plan(
        cls,
        inputs: Iterable[str],
        out,
        truck: Truck,
        options: Options,
        read: ReadOptions,
        fmt: str = "none",
        force: bool = False,
        truck_id_from: str | None = None,
    ) -> Batch:
        """Find the logs and settle how each is analyzed (nothing is written)."""
        if fmt not in ("parquet", "csv", "none"):
            raise UsageError(f"--seconds {fmt!r}: expected parquet, csv or none")
        pattern = truck_id_pattern(truck_id_from)
        found, notes = discover(inputs, out, read.machine)
        batch = cls(Path(out), found, truck, options, read, fmt, force, pattern, notes)
        fleet = _read_summary(batch.fleet_folder / "summary.json") or {}
        recorded = (fleet.get("options") or {}).get("read")
        changed = changed_read_options(recorded, read) if isinstance(recorded, dict) else []
        if changed and not force:  # each log's summary says so too (up_to_date)
            batch.redo_reason = (
                f"the read options ({', '.join(changed)}) differ from the last run into "
                "this folder: its logs are analyzed again"
            )
        return batch

    @property
    def fleet_folder(self) -> Path:
        return self.out / FLEET_FOLDER

    @functools.cached_property
    def parameters(self) -> dict:
        """The parameters every log's summary has when up to date."""
        return parameters(self.truck, self.options)

    def jobs(self) -> list[Job]:
        """One job per log, in the order found."""
        return [
            Job(
                f.path,
                f.log,
                f.folder,
                self.truck,
                self.options,
                self.read,
                self.fmt,
                self.parameters,
                self.force,
                self.truck_id_from,
            )
            for f in self.found
        ]

    def record(self) -> dict:
        """The options of this batch, as the fleet summary records them."""
        return json.loads(
            dumps_json(
                {
                    "parameters": self.parameters,
                    "read": self.read.record(),
                    "seconds": self.fmt,
                    "truck_id_from": self.truck_id_from,
                }
            )
        )

    def run(
        self, runner: Runner | None = None, on_result: Callable[[dict], None] | None = None
    ) -> list[dict]:
        """Analyze every log not up to date on ``runner`` (:func:`start_executor`; this
        process without one); the results in found order (see :meth:`Runner.run`)."""
        return (runner or Runner()).run(self.jobs(), on_result)

    def write_fleet(self, results: list[dict]) -> dict:
        """Write the fleet tables into ``<out>/fleet/`` (all five appear together) from
        the results of :meth:`run` and the logs' outputs; return the fleet summary, and
        the rows of ``policy.csv`` and ``struts.csv`` (see :func:`write_fleet`)."""
        return write_fleet(
            self.fleet_folder,
            results,
            self.jobs(),
            self.truck.strut_band,
            self.parameters.get("target_payload_t"),
            self.record(),
        )


# -- fleet tables --------------------------------------------------------------------------

#: Columns of ``fleet/logs.csv``, one row per log.
LOG_COLUMNS = (
    "log",
    "truck_id",
    "status",
    "message",
    "format",
    "layout",
    "first",
    "last",
    "seconds",
    "gaps",
    "missing_seconds",
    "dropped_samples",
    "errors",
    "warnings",
    "cycles",
    "loads",
    "payload_t",
    "mean_payload_t",
    "onboard_payload_t",
    "policy",
    *(f"bottoming_events_{p}" for p in POSITIONS),
    *(f"bottoming_seconds_{p}" for p in POSITIONS),
    "content_hash",
)
#: Columns of ``fleet/policy.csv``: the 10/10/20 policy per truck, then the fleet's.
POLICY_COLUMNS = (
    "scope",
    "truck_id",
    "logs",
    "cycles",
    "loads",
    "target_t",
    "mean_t",
    "mean_percent",
    "over_110",
    "over_120",
    "over_110_share",
    "verdict",
    "failed",
)
#: Columns of ``fleet/struts.csv``: strut health and the empty-stroke trend per truck
#: and position, over the truck's cycles in time order.
STRUT_COLUMNS = (
    "truck_id",
    "position",
    "state",
    "cycles",
    "cycles_out_of_band",
    "charge_ratio",
    "partner_ratio",
    "payload_ratio",
    "first_charge_ratio",
    "last_charge_ratio",
    "empty_stroke_cycles",
    "first_empty_stroke_m",
    "last_empty_stroke_m",
    "empty_stroke_change_m",
    "empty_stroke_trend_m_per_cycle",
    "empty_stroke_trend_m_per_day",
)
#: Columns ``fleet/cycles.parquet`` puts before each log's cycle columns.
CYCLE_KEYS = ("log", "truck_id", "date")
#: Cycle columns written as text (times are text as in ``<stem>.cycles.csv``).
_TEXT_CYCLE_COLUMNS = {
    "start",
    "end",
    "pass_times",
    "policy",
    "empty_reference",
    "placement",
    "tkph_over_rated",
}


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(value)


def _total(values) -> float | None:
    values = [v for v in values if _finite(v)]
    return float(sum(values)) if values else None


def write_fleet(
    folder: Path,
    results: list[dict],
    jobs: list[Job],
    band: float,
    target_t: float | None,
    record: dict,
) -> dict:
    """The fleet tables from the results of a run and the logs' summaries on disk,
    written into ``folder`` together.

    Logs are ordered by truck, first time and log; cycles within a log as the log has
    them. The tables are made truck by truck, each log's summary read once, so the
    memory needed is one truck's cycles, whatever the size of the fleet. Loads are
    counted as :func:`pipeline.policy.counted_loads` counts them, so a load split across
    two logs of a truck counts once.

    Returns
    -------
    dict
        ``summary`` (``summary.json``), ``policy`` and ``struts`` (the rows of the
        tables of the same names).
    """
    import itertools

    from haulcli.pipeline import policy

    entries = [
        (result["truck_id"] or _truck_id_of_name(job), _first(result), job.log, result, job)
        for result, job in zip(results, jobs, strict=True)
    ]
    entries.sort(key=lambda e: e[:3])
    logs, policies, struts, loads, cycles = [], [], [], [], 0
    folder = Path(folder)
    with OutputSet() as outputs:
        writer = _CycleWriter(outputs.path(folder / "cycles.parquet"))
        with writer:
            for tid, group in itertools.groupby(entries, key=lambda e: e[0]):
                rows_of_truck, count = [], 0
                for _, _, log, result, job in group:
                    entry = _entry(tid, log, result, job)
                    logs.append(_log_row(entry))
                    rows = _cycle_rows(entry)
                    writer.write(rows)
                    rows_of_truck += rows
                    count += 1
                truck_loads = policy.counted_loads(rows_of_truck)
                policies.append(
                    _policy_row("truck", tid, count, len(rows_of_truck), truck_loads, target_t)
                )
                struts += _strut_rows(tid, rows_of_truck, band)
                loads += truck_loads
                cycles += len(rows_of_truck)
        fleet_policy = _policy_row("fleet", None, len(entries), cycles, loads, target_t)
        summary = _fleet_summary(logs, cycles, policies, fleet_policy, struts, record)
        outputs.text(folder / "logs.csv", rows_csv(logs, LOG_COLUMNS))
        outputs.text(folder / "policy.csv", rows_csv([*policies, fleet_policy], POLICY_COLUMNS))
        outputs.text(folder / "struts.csv", rows_csv(struts, STRUT_COLUMNS))
        outputs.json(folder / "summary.json", summary)
        outputs.commit()
    return {"summary": summary, "policy": [*policies, fleet_policy], "struts": struts}


def _first(result: dict) -> str:
    first = result.get("first")
    return first if isinstance(first, str) else ""


def _entry(tid: str, log: str, result: dict, job: Job) -> dict:
    """One log for the fleet tables: its result, its summary and cycle rows."""
    summary = None
    if result["status"] in ("ok", "failed", "skipped"):
        summary = _read_summary(job.outputs.summary)
    ok = summary is not None and (summary.get("quality") or {}).get("status") == "ok"
    return {
        "log": log,
        "truck_id": tid,
        "result": result,
        "summary": summary,
        "rows": cycle_rows(summary, job.outputs.cycles) if ok else [],
    }


def _text_value(text: str):
    """A cell of ``<stem>.cycles.csv`` as the summary holds it."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def cycle_rows(summary: dict, cycles_file: Path | None = None) -> list[dict]:
    """A log's cycle rows as dicts keyed by the cycle columns: from the summary's cycle
    section (rows as dicts, or as lists in the order of its ``columns``), else from
    ``<stem>.cycles.csv``."""
    section = summary.get("cycles") or {}
    rows = section.get("rows")
    if rows is None and cycles_file is not None and section.get("count"):
        import csv

        try:
            with open(cycles_file, newline="", encoding="utf-8") as fh:
                return [{k: _text_value(v) for k, v in r.items()} for r in csv.DictReader(fh)]
        except OSError:
            return []
    if not rows:
        return []
    if isinstance(rows[0], dict):
        return rows
    columns = section.get("columns") or contract.CYCLE_COLUMNS
    return [dict(zip(columns, row, strict=True)) for row in rows]


def _log_row(entry: dict) -> dict:
    result, summary = entry["result"], entry["summary"] or {}
    info, quality = summary.get("input") or {}, summary.get("quality") or {}
    positions = summary.get("positions") or {}
    cycle_section = summary.get("cycles") or {}
    rows = entry["rows"]
    from haulcli.pipeline import policy

    loads = policy.counted_loads(rows)
    counted = [r for r in rows if (r.get("loading_s") or 0) > 0 and _finite(r.get("payload_t"))]
    status = quality.get("status") or result["status"]
    message = result["message"] if status == "error" else None
    if status == "failed":
        message = _first_error(summary) or result.get("reason")
    dropped = quality.get("dropped_samples")
    return {
        "log": entry["log"],
        "truck_id": entry["truck_id"],
        "status": status,
        "message": message,
        "format": info.get("format"),
        "layout": info.get("layout"),
        "first": info.get("first"),
        "last": info.get("last"),
        "seconds": quality.get("seconds"),
        "gaps": quality.get("gaps"),
        "missing_seconds": quality.get("missing_seconds"),
        "dropped_samples": sum(dropped.values()) if dropped else None,
        "errors": quality.get("errors"),
        "warnings": quality.get("warnings"),
        "cycles": cycle_section.get("count"),
        "loads": len(loads) if summary.get("cycles") is not None else None,
        "payload_t": _total(loads),
        "mean_payload_t": float(np.mean(loads)) if loads else None,
        "onboard_payload_t": _total(r.get("onboard_payload_t") for r in counted),
        "policy": (cycle_section.get("policy") or {}).get("verdict"),
        **{
            f"bottoming_events_{p}": positions.get(p, {}).get("bottoming_events") for p in POSITIONS
        },
        **{
            f"bottoming_seconds_{p}": positions.get(p, {}).get("bottoming_seconds")
            for p in POSITIONS
        },
        "content_hash": info.get("content_hash"),
    }


def _cycle_rows(entry: dict) -> list[dict]:
    summary = entry["summary"] or {}
    if (summary.get("quality") or {}).get("status") != "ok":
        return []
    out = []
    for row in entry["rows"]:
        start = row.get("start")
        date = start[:10] if isinstance(start, str) else None
        out.append({"log": entry["log"], "truck_id": entry["truck_id"], "date": date, **row})
    return out


def _policy_row(scope: str, tid, logs: int, cycles: int, loads: list, target) -> dict:
    from haulcli.pipeline import policy

    verdict = policy.payload_policy(loads, target)
    return {
        "scope": scope,
        "truck_id": tid,
        "logs": logs,
        "cycles": cycles,
        **{k: verdict[k] for k in POLICY_COLUMNS[4:-1]},
        "failed": ";".join(verdict["failed"]),
    }


def _slope(x: np.ndarray, y: np.ndarray) -> float | None:
    """Least-squares slope of y over x (None with fewer than two distinct x)."""
    if len(x) < 2 or np.ptp(x) == 0:
        return None
    dx = x - x.mean()
    return float((dx * (y - y.mean())).sum() / (dx * dx).sum())


def _days(starts: list) -> np.ndarray | None:
    """Cycle start times as days since the first (None unless all are timestamps)."""
    if not starts or not all(isinstance(s, str) for s in starts):
        return None
    stamps = np.array([s.rstrip("Z") for s in starts], dtype="datetime64[ms]")
    return (stamps - stamps[0]).astype(float) / 86_400_000.0


def _strut_rows(tid: str, rows: list[dict], band: float) -> list[dict]:
    from haulcli.pipeline import policy

    health = policy.strut_health(rows, band)
    out = []
    for p in POSITIONS:
        h = health[p]
        have = [r for r in rows if _finite(r.get(f"empty_stroke_m_{p}"))]
        strokes = np.array([r[f"empty_stroke_m_{p}"] for r in have], dtype=float)
        days = _days([r.get("start") for r in have])
        out.append(
            {
                "truck_id": tid,
                "position": p,
                **{k: h[k] for k in STRUT_COLUMNS[2:10]},
                "empty_stroke_cycles": len(have),
                "first_empty_stroke_m": float(strokes[0]) if len(have) else None,
                "last_empty_stroke_m": float(strokes[-1]) if len(have) else None,
                "empty_stroke_change_m": float(strokes[-1] - strokes[0]) if len(have) else None,
                "empty_stroke_trend_m_per_cycle": _slope(
                    np.arange(len(have), dtype=float), strokes
                ),
                "empty_stroke_trend_m_per_day": (
                    _slope(days, strokes) if days is not None else None
                ),
            }
        )
    return out


def _fleet_summary(logs, cycles, policies, fleet_policy, struts, record) -> dict:
    status = [row["status"] for row in logs]
    failures = [
        {
            "log": row["log"],
            "truck_id": row["truck_id"],
            "status": row["status"],
            "message": row["message"],
        }
        for row in logs
        if row["status"] != "ok"
    ]
    return {
        "fleet_schema_version": FLEET_SCHEMA_VERSION,
        "haulcli_version": __version__,
        "options": record,
        "logs": {
            "total": len(logs),
            "ok": status.count("ok"),
            "failed": status.count("failed"),
            "error": status.count("error"),
        },
        "trucks": len(policies),
        "seconds": sum(row["seconds"] or 0 for row in logs if row["status"] == "ok"),
        "missing_seconds": sum(
            row["missing_seconds"] or 0 for row in logs if row["status"] == "ok"
        ),
        "cycles": cycles,
        "loads": fleet_policy["loads"],
        "payload_t": _total(row["payload_t"] for row in logs),
        "policy": {k: fleet_policy[k] for k in POLICY_COLUMNS[4:-1]}
        | {"failed": [c for c in fleet_policy["failed"].split(";") if c]},
        "trucks_failing_policy": [row["truck_id"] for row in policies if row["verdict"] == "fail"],
        "struts_flagged": [
            {"truck_id": row["truck_id"], "position": row["position"], "state": row["state"]}
            for row in struts
            if row["state"] not in (None, "ok")
        ],
        "failures": failures,
        "tables": list(FLEET_FILES),
    }


#: Cycle columns of whole numbers (the rest are floats unless text or ``partial``).
_INT_CYCLE_COLUMNS = {
    "cycle",
    "passes",
    "log_cycle",
    *(f"{state}_s" for state in contract.CYCLE_STATES),
    *(f"bottoming_s_{p}" for p in POSITIONS),
}


def cycle_schema():
    """The Arrow schema of ``fleet/cycles.parquet``: the keys, then the contract's cycle
    columns (text, the ``partial`` flag, whole numbers and floats)."""
    import pyarrow as pa

    def kind(name: str):
        if name in CYCLE_KEYS or name in _TEXT_CYCLE_COLUMNS:
            return pa.string()
        if name == "partial":
            return pa.bool_()
        return pa.int64() if name in _INT_CYCLE_COLUMNS else pa.float64()

    names = dict.fromkeys([*CYCLE_KEYS, *contract.CYCLE_COLUMNS])
    return pa.schema([(name, kind(name)) for name in names])


class _CycleWriter:
    """``fleet/cycles.parquet``, written a truck's logs at a time."""

    def __init__(self, path: Path):
        import pyarrow as pa

        self.path, self.schema = path, cycle_schema()
        self.text = {f.name for f in self.schema if f.type == pa.string()}
        self.pending: list[dict] = []

    def __enter__(self):
        import pyarrow.parquet as pq

        self.writer = pq.ParquetWriter(self.path, self.schema, compression="snappy")
        return self

    def write(self, rows: list[dict]) -> None:
        self.pending += rows
        if len(self.pending) >= 1 << 16:
            self._flush()

    def _flush(self) -> None:
        import pyarrow as pa

        columns = []
        for field in self.schema:
            values = [row.get(field.name) for row in self.pending]
            if field.name in self.text:
                values = [v if v is None or isinstance(v, str) else json.dumps(v) for v in values]
            columns.append(pa.array(values, type=field.type))
        self.writer.write_table(pa.Table.from_arrays(columns, schema=self.schema))
        self.pending = []

    def __exit__(self, *exc):
        try:
            if exc[0] is None and self.pending:
                self._flush()
        finally:
            self.writer.close()
        return False


def log_seconds(results: Iterable[dict], statuses=("ok",)) -> int:
    """Log-seconds of the results with these statuses (``ok``: analyzed now)."""
    return sum(r["seconds"] or 0 for r in results if r["status"] in statuses)
