"""Benchmark: haulcli batch on a running dask cluster against --jobs 1 and --jobs 2.

Starts a scheduler and two single-threaded workers the way docs/scaling.md tells users
(``dask scheduler`` and ``dask worker ADDRESS --nworkers 2 --nthreads 1``), or uses the
cluster at ``--scheduler ADDRESS``, and times in the same run, each in its own process,
``haulcli batch LOGS --out DIR --seconds FMT --force --quiet`` with ``--jobs 1``,
``--jobs 2`` and ``--executor dask --scheduler ADDRESS``, the three interleaved, median
of ``--repeat`` rounds. The logs (``--logs`` of ``--seconds`` s each, Parquet) are made
once with :mod:`haulcli.synth.cycles` under ``bench_output/dask_logs_<seconds>s/``.

Prints each wall time, the cluster's against the pool's and one job's, and the tasks'
time on the workers (from the scheduler's task stream: what the cluster itself spent on
the logs, the rest being the client's start-up, finding the logs and the fleet tables).
Usage: ``python benchmarks/bench_dask.py [--logs 8] [--seconds 500000]
[--table none|parquet] [--repeat 3] [--scheduler tcp://HOST:8786]``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_batch import run_batch

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"
# Timed as an installation runs: with Python's bytecode caches. An environment that turns
# them off (PYTHONDONTWRITEBYTECODE) would charge every run the compiling of haulcli's
# modules (about 0.2 s) that a user's runs pay once.
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


def make_logs(folder: Path, count: int, seconds: int) -> list[Path]:
    """``count`` logs of ``seconds`` s (``T01_log.parquet`` ...), made once."""
    logs = [folder / f"T{k + 1:02}_log.parquet" for k in range(count)]
    missing = [log for log in logs if not log.exists()]
    if missing:
        from haulcli.synth import cycles as synth

        folder.mkdir(parents=True, exist_ok=True)
        start = time.perf_counter()
        for log in missing:
            synth.write(log, 1, 2000 + logs.index(log), seconds=seconds, scenario="mixed")
        print(f"generated {len(missing)} logs in {time.perf_counter() - start:.0f} s")
    return logs


def _dask_command() -> list[str]:
    """The ``dask`` command of this environment."""
    return [sys.executable, "-m", "dask"]


@contextlib.contextmanager
def cluster(workers: int):
    """A scheduler and ``workers`` single-threaded worker processes, started as
    docs/scaling.md says (``dask scheduler``; ``dask worker ADDRESS --nworkers N
    --nthreads 1``); yields the scheduler's address."""
    import distributed

    folder = Path(tempfile.mkdtemp(prefix="haulcli-bench-dask-"))
    file = folder / "scheduler.json"
    logs = [open(folder / name, "w") for name in ("scheduler.log", "workers.log")]
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [*_dask_command(), "scheduler", "--host", "127.0.0.1", "--port", "0"]
                + ["--scheduler-file", str(file), "--no-dashboard"],
                stdout=logs[0],
                stderr=subprocess.STDOUT,
            )
        )
        deadline = time.monotonic() + 60
        while not file.exists():
            if time.monotonic() > deadline or procs[0].poll() is not None:
                sys.exit(f"the scheduler did not start: see {folder / 'scheduler.log'}")
            time.sleep(0.1)
        with distributed.Client(scheduler_file=str(file), timeout="30s") as client:
            address = client.scheduler.address
            procs.append(
                subprocess.Popen(
                    [*_dask_command(), "worker", address, "--nworkers", str(workers)]
                    + ["--nthreads", "1", "--no-dashboard"],
                    stdout=logs[1],
                    stderr=subprocess.STDOUT,
                )
            )
            client.wait_for_workers(workers, timeout=120)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
        for log in logs:
            log.close()
        shutil.rmtree(folder, ignore_errors=True)


def task_seconds(client, since: float) -> tuple[float, int]:
    """Seconds the workers spent computing tasks since ``since`` (the scheduler's task
    stream), and how many tasks."""
    stream = client.get_task_stream(start=since)
    busy = sum(
        s["stop"] - s["start"] for r in stream for s in r["startstops"] if s["action"] == "compute"
    )
    return busy, len(stream)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=8, help="logs in the batch")
    parser.add_argument("--seconds", type=int, default=500_000, help="seconds per log")
    parser.add_argument("--table", choices=("none", "parquet", "csv"), default="none")
    parser.add_argument("--repeat", type=int, default=3, help="median of N rounds")
    parser.add_argument("--scheduler", help="a running cluster's address (else one is started)")
    args = parser.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # stop the cluster it started
    try:
        import distributed
    except ImportError:
        sys.exit("dask.distributed is not installed: pip install -e '.[dask]'")
    logs = make_logs(WORK / f"dask_logs_{args.seconds}s", args.logs, args.seconds)
    total = len(logs) * args.seconds
    print(
        f"input: {len(logs)} logs x {args.seconds:,} s = {total:,} log-seconds, "
        f"--seconds {args.table}, {os.cpu_count()} CPUs"
    )
    started = contextlib.nullcontext(args.scheduler) if args.scheduler else cluster(2)
    with started as address, distributed.Client(address, timeout="30s") as client:
        threads = sum(client.nthreads().values())
        # The scheduler keeps a task stream once it is first asked for one: ask now, so
        # the first round's tasks are in it too.
        client.get_task_stream()
        print(f"cluster: {address}, {len(client.nthreads())} workers, {threads} threads\n")
        runs = {
            "--jobs 1": ["--jobs", "1"],
            "--jobs 2": ["--jobs", "2"],
            "dask cluster": ["--executor", "dask", "--scheduler", address],
        }
        inputs = [str(log) for log in logs]
        walls: dict[str, list[float]] = {name: [] for name in runs}
        busy: list[float] = []
        for _ in range(args.repeat):
            for name, extra in runs.items():
                out = WORK / "dask_out" / name.split()[-1].strip("-")
                shutil.rmtree(out, ignore_errors=True)
                common = [*inputs, "--out", str(out), "--seconds", args.table, "--force"]
                since = time.time()
                walls[name].append(run_batch([*common, "--quiet", *extra])[0])
                if name == "dask cluster":
                    busy.append(task_seconds(client, since)[0])
    median = {name: statistics.median(times) for name, times in walls.items()}
    one, pool = median["--jobs 1"], median["--jobs 2"]
    print(f"{'':16}{'median s':>10}  {'runs s':<24}{'log-s/s':>10}{'vs --jobs 1':>13}")
    for name, wall in median.items():
        runs_s = " ".join(f"{t:.1f}" for t in walls[name])
        print(f"{name:16}{wall:>10.1f}  {runs_s:<24}{total / wall:>10,.0f}{one / wall:>12.2f}x")
    dask = median["dask cluster"]
    print(f"\ndask cluster against --jobs 2: {100 * (dask / pool - 1):+.0f} % wall time")
    print(
        f"tasks on the workers: {statistics.median(busy):.1f} s of compute in all "
        f"(median), {statistics.median(busy) / threads:.1f} s per worker thread"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.1f} at the end (other work on the machine slows every run)")
    shutil.rmtree(WORK / "dask_out", ignore_errors=True)


if __name__ == "__main__":
    main()
