"""Where the jobs run: this process, a process pool on every core, or a dask.distributed
cluster; each stops cleanly on Ctrl-C and SIGTERM, keeping the logs that finished."""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing
import os
import signal
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from haulcli.errors import HaulError, UsageError
from haulcli.fleet import worker
from haulcli.fleet.worker import Job, LogResult, name_truck_id, worker_start
from haulcli.io.writers import sweep as sweep_folder

if TYPE_CHECKING:  # the pipeline loads in the workers and when the logs are found
    import distributed

T = TypeVar("T")

#: Executors :func:`run` knows.
EXECUTORS = ("process", "dask")
#: Jobs kept queued per worker: enough to keep every worker busy, few enough that a
#: stop has little to cancel and a cluster's scheduler never holds a year of tasks.
QUEUED_PER_WORKER = 2
#: Seconds the workers are given to stop at their next chunk before they are killed.
STOP_TIMEOUT_S = 30.0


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
        raise UsageError(
            f"executor {executor!r}: expected {' or '.join(EXECUTORS)}", field="executor"
        )
    if scheduler and executor != "dask":
        raise UsageError(
            "scheduler is the address of a dask cluster: add executor='dask'", field="scheduler"
        )
    if executor == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError(
                "executor='dask' needs dask.distributed: pip install 'haulcli[dask]'",
                field="executor",
            ) from None


def run(
    jobs: list[Job],
    workers: int = 1,
    executor: str = "process",
    scheduler: str | None = None,
    on_result: Callable[[LogResult], None] | None = None,
) -> list[LogResult]:
    """Run :func:`~haulcli.fleet.worker.run_one` over the jobs on a new
    :func:`start_executor`; return the results in the jobs' order (see
    :meth:`Runner.run`)."""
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
    """Runs :func:`~haulcli.fleet.worker.run_one` over jobs; this one in this process,
    one job after another."""

    def run(
        self, jobs: list[Job], on_result: Callable[[LogResult], None] | None = None
    ) -> list[LogResult]:
        """The results of the jobs, in the jobs' order; ``on_result`` is called with each
        as it comes in (in the order they finish).

        Whether each log is up to date is checked here, on threads of this process
        (:func:`checked`); only the logs that are not are handed to the workers.

        When the run is interrupted (Ctrl-C, SIGTERM) the workers are told to stop, each
        abandons its log at the next chunk (removing its temporaries), finished logs keep
        their outputs, and the interruption is raised again once they have stopped.
        """
        results: list[LogResult | None] = [None] * len(jobs)

        def done(index: int, result: LogResult) -> None:
            results[index] = result
            if on_result is not None:
                on_result(result)

        sweep(jobs)  # what a process killed outright (OOM, SIGKILL) may have left
        try:
            self._run(checked(jobs, done), done)
        finally:
            unfinished = [job for job, result in zip(jobs, results, strict=True) if result is None]
            with _signals_held():
                sweep(unfinished)
        return results  # type: ignore[return-value]

    def _run(self, jobs: list[tuple[int, Job]], done) -> None:
        """Run the jobs (each with its index among the run's), ``done(index, result)``
        as each finishes."""
        for index, job in jobs:
            done(index, worker.run_one(job))

    def call(self, function: Callable[..., T], *args: Any) -> T:
        """``function(*args)`` where the batch's work is done, and its result: here in
        this process (a pool's workers share this machine, its disk and its memory); on
        a worker of the cluster for :class:`_Dask`, beside the outputs on the cluster's
        storage. The fleet tables are made so (:meth:`~haulcli.fleet.Batch.write_fleet`)."""
        return function(*args)

    def close(self) -> None:
        """Stop the workers (and a cluster this runner started)."""

    def release(self) -> None:
        """Give back what the runner held while it started (Ctrl-C, for a LocalCluster)."""


#: Threads that check at once whether logs are up to date (hashing their bytes): at
#: least this many, one a CPU where there are more (a network mount answers slowly).
CHECK_THREADS = 8


def checked(jobs: list[Job], done: Callable[[int, LogResult], None]) -> list[tuple[int, Job]]:
    """The jobs whose outputs are not up to date (with their index, marked ``checked``),
    found on threads of this process (hashing a file leaves the interpreter lock to the
    others); ``done(index, result)`` is called with the result of each log up to date,
    as :func:`~haulcli.fleet.worker.run_one` gives it. A ``force`` job is not checked."""
    from haulcli.fleet import verified

    asked = [i for i, job in enumerate(jobs) if not (job.force or job.checked)]
    found: dict[int, LogResult | Job | str | None] = {}
    for i in asked:  # up to date by the stamps of its files: no summary read, no hash
        if jobs[i].verified is not None and (known := verified.result(jobs[i])) is not None:
            found[i] = known
    asked = [i for i in asked if i not in found]
    if asked:
        count = min(max(CHECK_THREADS, cpu_count()), len(asked))
        threads = ThreadPoolExecutor(count, "haulcli-check")
        try:
            found |= dict(zip(asked, threads.map(lambda i: _skipped(jobs[i]), asked), strict=True))
        finally:
            threads.shutdown(wait=False, cancel_futures=True)
    todo: list[tuple[int, Job]] = []
    for index, job in enumerate(jobs):
        result = found.get(index)
        if isinstance(result, LogResult):
            done(index, result)
        elif isinstance(result, Job):
            todo.append((index, result))
        elif index in found:
            todo.append((index, dataclasses.replace(job, checked=True, note=result)))
        else:
            todo.append((index, job))
    return todo


def _skipped(job: Job) -> LogResult | Job | str | None:
    """The result of a log up to date, else why it is analyzed again (None: the
    options, the input or the haulcli differ, as expected); for a log up to date whose
    report is to be drawn again, the job that draws only its report
    (:attr:`Job.report_only`: a worker draws it)."""
    why: list[str] = []
    summary = worker.up_to_date(job, why)
    if summary is None:
        failed = worker.failed_before(job)
        if failed is not None:  # the data stopped it last time and nothing changed
            return worker.remembered(job, failed)
        return why[0] if why else None
    if job.report and worker.report_is_stale(job):
        return dataclasses.replace(job, report_only=True)
    return worker.skipped(job, summary)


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
_PRELOAD = ["haulcli.fleet.worker", "haulcli.jobs", "haulcli.pipeline"]

#: glibc's ``mallopt`` parameters, and the values a dask worker gets (see :func:`_tune`).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD = 32 << 20  # glibc's own ceiling for its sliding threshold (64-bit)
_TUNED = {"done": False}


def _tune(dask_worker=None, arrow_threads: int = 0) -> None:
    """Make a dask worker process analyze a log at a pool worker's speed; once per
    process (a worker started by ``dask worker`` or ``dask-worker``, as docs/scaling.md
    says, or a LocalCluster's).

    - glibc's allocator as a pool worker has it: the nanny's ``MALLOC_TRIM_THRESHOLD_``
      (64 KiB) fixes the mmap threshold at 128 KiB, so every large array is a fresh
      mapping, zeroed page by page and unmapped when freed (measured: a log took 1.8×
      the CPU time of the same log in a pool worker). A threshold of 32 MiB (the ceiling
      glibc's sliding one reaches) and a trim threshold twice that, as glibc sets itself.
    - the worker's statistical profiler stopped: every 10 ms the event loop takes the
      interpreter lock from the task to sample it, for a dashboard panel.
    - with ``arrow_threads``, the threads pyarrow may use (the CPUs shared out among the
      worker threads of the host, as a pool's workers are given).
    """
    if _TUNED["done"]:
        return
    _TUNED["done"] = True
    if arrow_threads:
        with contextlib.suppress(Exception):
            import pyarrow as pa

            pa.set_cpu_count(arrow_threads)
    if os.environ.get("MALLOC_TRIM_THRESHOLD_") or os.environ.get("MALLOC_MMAP_THRESHOLD_"):
        with contextlib.suppress(Exception):  # not glibc: nothing to undo
            import ctypes

            libc = ctypes.CDLL(None)
            libc.mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD)
            libc.mallopt(_M_TRIM_THRESHOLD, 2 * _MMAP_THRESHOLD)
    if dask_worker is None:
        with contextlib.suppress(Exception):
            from distributed import get_worker

            dask_worker = get_worker()
    callbacks = getattr(dask_worker, "periodic_callbacks", None) or {}
    for name in ("profile", "profile-cycle"):
        callback = callbacks.get(name)
        if callback is not None:
            with contextlib.suppress(Exception):
                dask_worker.loop.add_callback(callback.stop)


def _warm(dask_worker=None, host_threads: dict | None = None) -> None:
    """Run on every worker when a client connects (``Client.run``, while the logs are
    being found): load the pipeline once, and :func:`_tune` the worker."""
    import importlib

    for module in _PRELOAD:
        importlib.import_module(module)
    threads = (host_threads or {}).get(getattr(dask_worker, "ip", None), 0)
    _tune(dask_worker, max(cpu_count() // threads, 1) if threads else 0)


def _run_on_dask(job: Job) -> LogResult:
    """The task of one log on a dask worker: :func:`~haulcli.fleet.worker.run_one`, on a
    worker :func:`_tune`'d (a worker that joined after the client connected has not
    been warmed)."""
    _tune()
    return worker.run_one(job)


def _context():
    """Forkserver where the platform has it (workers forked from a server that has
    haulcli loaded: fast to start, nothing inherited), else spawn. The server is
    started at once: it loads haulcli while this process finds the logs."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    from multiprocessing import forkserver

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(_PRELOAD)
    with _safe_path():
        forkserver.ensure_running()
    return context


@contextlib.contextmanager
def _safe_path():
    """The forkserver (``python -c``, started now) without the current folder first on
    its import path, so a folder named ``haulcli`` there (an empty one, the parent of a
    clone) is not imported in place of haulcli in every worker (``PYTHONSAFEPATH``);
    haulcli's own folder is on its path where this process imported haulcli from the
    current folder (a source tree)."""
    saved = {k: os.environ.get(k) for k in ("PYTHONSAFEPATH", "PYTHONPATH")}
    root = str(Path(__file__).resolve().parents[2])  # the folder haulcli/ is in
    os.environ["PYTHONSAFEPATH"] = "1"
    with contextlib.suppress(OSError):
        if os.path.samefile(root, os.getcwd()):
            paths = [root, *filter(None, (saved["PYTHONPATH"] or "").split(os.pathsep))]
            os.environ["PYTHONPATH"] = os.pathsep.join(paths)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _alive(process) -> bool:
    try:
        return process.is_alive()
    except Exception:  # its pool's handle already closed: ended
        return False


def _died(job: Job, exc: BaseException) -> LogResult:
    message = f"the worker analyzing it died ({type(exc).__name__}: {exc})"
    return LogResult(job.log, job.path, "error", message, truck_id=name_truck_id(job))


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
            workers, self.context, initializer=worker_start, initargs=(threads, os.getpid())
        )

    def _run(self, jobs: list[tuple[int, Job]], done) -> None:
        if len(jobs) <= 1:
            return super()._run(jobs, done)
        workers = self.pool_size = min(self.workers, len(jobs))
        self.pool = self._new(workers)
        queue: Iterator[tuple[int, Job]] = iter(jobs)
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
            assert self.pool is not None  # made by _run
            pending[self.pool.submit(worker.run_one, item[1])] = item

    def _renew(self, pending, broken, done) -> None:
        """After a worker died: a fresh pool, and the jobs the broken one held again."""
        broken += [(item, BrokenProcessPool("the pool broke")) for item in pending.values()]
        pending.clear()
        assert self.pool is not None  # made by _run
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
            processes = list((getattr(self.pool, "_processes", None) or {}).values())
            # The jobs not started are withdrawn by the pool's own thread: a future
            # cancelled here would be failed again there once a worker has exited
            # (InvalidStateError: CANCELLED, printed by that thread).
            if self.pool is not None:
                with contextlib.suppress(Exception):
                    self.pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                with contextlib.suppress(Exception):
                    process.terminate()
            deadline = time.monotonic() + STOP_TIMEOUT_S
            # Until every job has come back, or every worker has ended (a worker that
            # has stopped exits; the pool's thread may be gone with it).
            while time.monotonic() < deadline:
                with contextlib.suppress(Exception):
                    if not wait(pending, timeout=0.1).not_done:
                        break
                if not any(_alive(p) for p in processes):
                    break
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
        self.client: distributed.Client | None = None
        self.cluster: distributed.LocalCluster | None = None
        self.error: Exception | None = None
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
                self._warm_workers()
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
            self._warm_workers()
        except Exception as exc:  # reported when the client is first needed
            self.error = exc

    def _warm_workers(self) -> None:
        """:func:`_warm` every worker of the cluster (a worker that cannot be reached is
        left to its first task)."""
        client = self.client
        if client is None:
            return
        hosts: dict[str, int] = {}
        with contextlib.suppress(Exception):
            for info in client.scheduler_info(n_workers=-1)["workers"].values():
                hosts[info["host"]] = hosts.get(info["host"], 0) + info["nthreads"]
        with contextlib.suppress(Exception):
            client.run(_warm, host_threads=hosts, wait=True)

    def _ready(self):
        self.thread.join()
        self.release()
        if self.client is None:
            if self.scheduler:
                raise UsageError(
                    f"scheduler {self.scheduler}: cannot connect ({self.error})",
                    field="scheduler",
                )
            raise UsageError(f"a local dask cluster: cannot start ({self.error})")
        return self.client

    def _run(self, jobs: list[tuple[int, Job]], done) -> None:
        import distributed

        client = self._ready()
        if not jobs:
            return
        name = f"haulcli-stop-{uuid.uuid4().hex}"
        stop = distributed.Event(name, client=client)
        queue = iter(jobs)
        pending: dict[str, tuple[int, Job]] = {}
        running = distributed.as_completed()

        def submit() -> None:
            item = next(queue, None)
            if item is None:
                return
            index, job = item
            task = dataclasses.replace(job, stop_event=name)
            future = client.submit(_run_on_dask, task, key=f"{name}-{index}", pure=False)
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

    def call(self, function: Callable[..., T], *args: Any) -> T:
        # One task, on whichever worker the scheduler picks: reading every log's outputs
        # there, not across the network to the client.
        client = self._ready()
        key = f"haulcli-{getattr(function, '__name__', 'call')}-{uuid.uuid4().hex}"
        future = client.submit(function, *args, key=key, pure=False)
        try:
            return future.result()
        except HaulError:
            raise
        except Exception as exc:  # the worker died (KilledWorker), the cluster went away
            name = getattr(function, "__name__", "a task")
            raise HaulError(f"the cluster could not run {name} ({exc!r})") from exc
        except BaseException:  # a stop: the task is withdrawn (its outputs are atomic)
            with _signals_held(), contextlib.suppress(Exception):
                future.cancel()
            raise

    def close(self) -> None:
        self.thread.join()
        for part in (self.client, self.cluster):
            if part is not None:
                with contextlib.suppress(Exception):
                    part.close()
        self.client = self.cluster = None


def sweep(jobs: Iterable[Job]) -> int:
    """Remove temporaries of these logs' outputs a killed worker may have left (an old
    file it had moved aside goes back where its target is missing); return how many
    were removed or put back (:func:`haulcli.io.writers.sweep`)."""
    by_folder: dict[str, list[Job]] = {}
    for job in jobs:
        by_folder.setdefault(job.folder, []).append(job)
    removed = 0
    for folder, held in by_folder.items():
        try:
            entries = os.listdir(folder)
        except OSError:
            continue
        if not any(e.startswith(".") and e.endswith(".tmp") for e in entries):
            continue  # nothing left behind: the logs' names not worked out
        names = {p.name for job in held for p in job.outputs.data_files()}
        removed += sweep_folder(Path(folder), names)
    return removed
