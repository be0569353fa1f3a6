"""Benchmark: haulcli batch over a fleet's day logs, one worker, two, and a dask cluster.

Generates 48 one-day logs (86,400 s each: 8 trucks x 6 days, Parquet) once with
:mod:`haulcli.synth.cycles` and keeps them in ``bench_output/batch_logs/``, then times, each in
its own process and best of ``--repeat`` runs, ``haulcli batch LOGS --out DIR --seconds
none --force --quiet`` with:

- ``--jobs 1`` (in this process: the single-core baseline);
- ``--jobs 2`` (a pool of two worker processes);
- ``--executor dask --jobs 2`` (a two-worker ``LocalCluster``, started by the run).

Prints log-seconds per wall-clock second, the speed-up over one job, the dask run
against the pool, the CPU time of the one-job run (log-seconds per CPU-second: the figure
to size a machine by, little changed by other work on it), and whether the three runs
wrote the same fleet tables byte for byte. The wall times include start-up (the pool's or the
cluster's), as a user sees them.
Usage: ``python benchmarks/bench_batch.py [--logs N] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"
# Timed as an installation runs: with Python's bytecode caches. An environment that turns
# them off (PYTHONDONTWRITEBYTECODE) would charge every run the compiling of haulcli's
# modules (about 0.2 s) that a user's runs pay once.
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
DAY = 86_400
TRUCKS = 8
FLEET = ("cycles.parquet", "logs.csv", "policy.csv", "struts.csv", "summary.json")

BATCH = r"""
import sys
from haulcli.cli import app
app(sys.argv[1:], standalone_mode=False)
"""


def make_logs(
    folder: Path, count: int, seconds: int, trucks: int = TRUCKS, day: str = "day{:02}"
) -> list[Path]:
    """``count`` day logs of ``seconds`` s, day by day for ``trucks`` trucks
    (``T01/T01_day01.parquet`` ..., the day named by ``day``), made once."""
    logs = []
    for k in range(count):
        truck, number = k % trucks + 1, k // trucks + 1
        logs.append(folder / f"T{truck:02}" / f"T{truck:02}_{day.format(number)}.parquet")
    missing = [log for log in logs if not log.exists()]
    if missing:
        from haulcli.synth import cycles as synth

        start = time.perf_counter()
        for log in missing:
            log.parent.mkdir(parents=True, exist_ok=True)
            synth.write(log, 1, 1000 + logs.index(log), seconds=seconds, scenario="mixed")
        print(f"generated {len(missing)} logs in {time.perf_counter() - start:.0f} s")
    return logs


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_batch(args: list[str]) -> tuple[float, float, str]:
    """Wall time of ``haulcli batch ARGS`` in a fresh process, its CPU time (user +
    system, of its own process and the children it waited for: not a pool's workers,
    which are the forkserver's) and what it printed."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    cpu, start = _children_cpu(), time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", BATCH, "batch", *args], capture_output=True, text=True, env=env
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
    return wall, _children_cpu() - cpu, done.stdout


def timed(args: list[str], repeat: int) -> tuple[float, float]:
    """Best wall time of ``repeat`` runs of ``haulcli batch ARGS`` (:func:`run_batch`),
    and the CPU time of that run."""
    return min(run_batch(args)[:2] for _ in range(repeat))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=48, help="day logs in the fleet")
    parser.add_argument("--seconds", type=int, default=DAY, help="seconds per log")
    parser.add_argument("--repeat", type=int, default=1, help="best of N runs each")
    parser.add_argument("--no-dask", action="store_true", help="leave the dask run out")
    args = parser.parse_args()
    folder = WORK / f"batch_logs_{args.seconds}s"
    logs = make_logs(folder, args.logs, args.seconds)
    total = len(logs) * args.seconds
    size = sum(log.stat().st_size for log in logs) / 1e6
    print(
        f"input: {len(logs)} logs x {args.seconds:,} s = {total:,} log-seconds "
        f"({size:.0f} MB of Parquet), {os.cpu_count()} CPUs\n"
    )
    runs = {"--jobs 1": ["--jobs", "1"], "--jobs 2": ["--jobs", "2"]}
    if not args.no_dask:
        try:
            import distributed  # noqa: F401

            runs["dask LocalCluster, 2 workers"] = ["--executor", "dask", "--jobs", "2"]
        except ImportError:
            print("dask.distributed is not installed: the dask run is left out\n")
    inputs = [str(log) for log in logs]
    walls, outs = {}, {}
    for name, extra in runs.items():
        out = WORK / "batch_out" / name.split(",")[0].replace(" ", "_").strip("-")
        shutil.rmtree(out, ignore_errors=True)
        common = [*inputs, "--out", str(out), "--seconds", "none", "--force", "--quiet"]
        walls[name], outs[name] = timed(common + extra, args.repeat), out
    one, cpu = walls["--jobs 1"]
    print(f"{'':32}{'wall s':>8}{'log-s/s':>12}{'per worker':>12}{'speed-up':>10}")
    for name, (wall, _) in walls.items():
        workers = 1 if name == "--jobs 1" else 2
        rate = total / wall
        print(f"{name:32}{wall:>8.1f}{rate:>12,.0f}{rate / workers:>12,.0f}{one / wall:>9.2f}x")
    print(
        f"\n--jobs 1 used {cpu:.1f} CPU-s: {total / cpu:,.0f} log-seconds per CPU-second "
        "(start-up included; the figure to size a machine by)"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.1f} at the end (other work on the machine slows every run)")
    if len(walls) == 3:
        pool, dask = walls["--jobs 2"][0], list(walls.values())[2][0]
        print(f"dask against the pool: {100 * (dask / pool - 1):+.0f} % wall time")
    first = next(iter(outs.values()))
    same = all(
        (out / "fleet" / f).read_bytes() == (first / "fleet" / f).read_bytes()
        for out in outs.values()
        for f in FLEET
    )
    print(f"fleet tables identical across the runs: {'yes' if same else 'NO'}")
    shutil.rmtree(WORK / "batch_out", ignore_errors=True)


if __name__ == "__main__":
    main()
