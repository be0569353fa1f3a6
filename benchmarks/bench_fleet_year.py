"""Benchmark: a simulated fleet-year that grows by one day.

Generates ``--trucks`` trucks × ``--days`` short day logs (``--seconds`` each; 100 × 365
by default, the issue's year; scale it down with the flags on a small machine), one
Parquet log per truck and day, each day's log the truck's template log (:mod:`haulcli.
synth.cycles`, one seed a truck) moved to its day, so every log has bytes of its own.
Kept in ``bench_output/fleet_year_<T>x<D>x<S>s/``. Then, each ``haulcli batch`` in a
process of its own, timed as a user sees it:

1. the first batch of the year (every log analyzed; set-up, reported);
2. one more day: a log per truck (``--trucks`` new logs), and the re-run;
3. the cost of those new logs alone: the same new logs batched into an empty folder (their
   analysis, their own fleet tables), in the same way.

Prints the time of the re-run against the new logs' alone (the difference is what the
year already there costs the re-run: the up-to-date check of every log and the fleet
tables made incrementally), the fleet files the re-run wrote (partitions of
``fleet/cycles.parquet/`` among them, against those there are), and the peak resident
memory of each run's largest process. Usage: ``python benchmarks/bench_fleet_year.py
[--trucks T] [--days D] [--seconds S] [--jobs J] [--again]``.

Measured (2-CPU machine, shared, load 6-14): ``--trucks 100 --days 60 --seconds 300
--jobs 2``, 6,000 logs: first batch 1,051 s, peak 1,620 MB (the fleet tables from
scratch, which read the cycles files as one Arrow dataset; read a file at a time since,
282 MB measured alone); then with ``--again`` the re-run with one more day (100 new
logs) 16.9 s and 19.1 s (two runs), peak 325 and 291 MB, against 11.6 s and 14.7 s
for the 100 new logs alone: the new logs + 5.3 s and + 4.4 s, 100 of 300 partitions
written (docs/scaling.md, "Measured: a fleet-year that
grows by a day").
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"
BATCH = "import sys; from haulcli.cli import app; app(sys.argv[1:], prog_name='haulcli')"
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


def make_year(folder: Path, trucks: int, days: int, seconds: int, first: int = 0) -> list[Path]:
    """Day logs ``first`` .. ``days - 1`` of every truck (``T001/T001_d000.parquet`` ...),
    made once: the truck's template moved by whole days."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    from haulcli.synth import cycles as synth

    logs, start = [], time.perf_counter()
    templates = folder.parent / f"{folder.name}_templates"  # not below the logs' folder
    templates.mkdir(parents=True, exist_ok=True)
    for truck in range(1, trucks + 1):
        template = templates / f"T{truck:03}.parquet"
        if not template.exists():
            synth.write(template, 1, 1000 + truck, seconds=seconds, scenario="mixed")
        table = None
        for day in range(first, days):
            log = folder / f"T{truck:03}" / f"T{truck:03}_d{day:03}.parquet"
            logs.append(log)
            if log.exists():
                continue
            if table is None:
                table = pq.read_table(template)
            times = table.column("ReadTime")
            shifted = pc.add(times, pa.scalar(day * 86_400_000_000, pa.duration("us")))
            log.parent.mkdir(parents=True, exist_ok=True)
            at = table.schema.get_field_index("ReadTime")
            pq.write_table(table.set_column(at, "ReadTime", shifted.cast(times.type)), log)
    print(f"logs ready: {len(logs)} ({time.perf_counter() - start:.0f} s to make the missing)")
    return logs


def run(args: list[str]) -> tuple[float, float, str]:
    """Wall time of ``haulcli batch ARGS`` in a process of its own, the peak resident
    memory (MB) of its largest process (it, or a worker it waited for), and its output."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-c", BATCH, "batch", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    out = proc.stdout.read() if proc.stdout else ""
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 1):
        sys.exit(f"failed ({proc.returncode}):\n{out}")
    return wall, usage.ru_maxrss / 1024, out


def written_since(folder: Path, since_ns: int) -> list[Path]:
    return [p for p in folder.rglob("*") if p.is_file() and p.stat().st_mtime_ns >= since_ns]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trucks", type=int, default=100, help="trucks in the fleet")
    parser.add_argument("--days", type=int, default=365, help="days in the year")
    parser.add_argument("--seconds", type=int, default=1800, help="seconds per day log")
    parser.add_argument("--jobs", type=int, default=None, help="--jobs of every run")
    parser.add_argument(
        "--again",
        action="store_true",
        help="keep the last run's outputs: the first batch brings them up to date (the "
        "new day's logs and outputs of an earlier run taken away), then the re-run",
    )
    args = parser.parse_args()
    name = f"fleet_year_{args.trucks}x{args.days}x{args.seconds}s"
    folder, out = WORK / name, WORK / f"{name}_out"
    new_day = args.days  # one more day, a log per truck
    for truck in range(1, args.trucks + 1):  # an earlier run's new day taken away
        log = f"T{truck:03}/T{truck:03}_d{new_day:03}"
        (folder / f"{log}.parquet").unlink(missing_ok=True)
        for made in out.glob(f"{log}.*"):
            made.unlink()
    logs = make_year(folder, args.trucks, args.days, args.seconds)
    if not args.again:
        shutil.rmtree(out, ignore_errors=True)
    common = ["--truck-id-from", r"^(T\d+)_", "--quiet"]
    if args.jobs:
        common += ["--jobs", str(args.jobs)]
    print(f"{len(logs)} logs of {args.seconds:,} s, {args.trucks} trucks, {os.cpu_count()} CPUs")
    first = run([str(folder), "--out", str(out), *common])
    fleet = out / "fleet"
    parts = sorted((fleet / "cycles.parquet").rglob("part-0.parquet"))
    what = "the year brought up to date" if args.again else "first batch"
    print(f"{what}: {first[0]:.1f} s, peak {first[1]:.0f} MB, {len(parts)} partitions")
    new = make_year(folder, args.trucks, new_day + 1, args.seconds, first=new_day)
    alone = WORK / f"{name}_new_alone"
    shutil.rmtree(alone, ignore_errors=True)
    since = time.time_ns()
    time.sleep(0.01)
    rerun = run([str(folder), "--out", str(out), *common])
    wrote = written_since(fleet, since)
    parts_now = sorted((fleet / "cycles.parquet").rglob("part-0.parquet"))
    wrote_parts = [p for p in wrote if p.name == "part-0.parquet"]
    only = WORK / f"{name}_new_logs"
    shutil.rmtree(only, ignore_errors=True)
    only.mkdir(parents=True)
    for log in new:
        (only / log.name).symlink_to(log)
    cost = run([str(only), "--out", str(alone), *common])
    print(f"\n{'':44}{'wall s':>8}{'peak MB':>9}")
    print(f"{f're-run with one more day ({len(new)} new logs)':44}{rerun[0]:>8.2f}{rerun[1]:>9.0f}")
    print(f"{'the new logs alone (an empty folder)':44}{cost[0]:>8.2f}{cost[1]:>9.0f}")
    print(
        f"\nthe re-run costs the new logs + {rerun[0] - cost[0]:.2f} s "
        f"({rerun[0] / cost[0]:.2f}x their cost alone)"
    )
    trucks = [p for p in wrote if p.parent.name == "trucks"]  # the cache's file a truck
    health = [p for p in wrote if p.parent.name == "health"]  # its strut-health columns
    others = {p.name for p in wrote} - {"part-0.parquet"} - {p.name for p in trucks + health}
    rest = ", ".join(sorted(others)) + (
        f" and {len(trucks)} trucks' cache files and {len(health)} health files"
    )
    print(
        f"fleet files written by the re-run: {len(wrote)} (partitions: {len(wrote_parts)} "
        f"of {len(parts_now)}; the rest: {rest})"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.1f} at the end (other work on the machine slows every run)")
    shutil.rmtree(only, ignore_errors=True)
    shutil.rmtree(alone, ignore_errors=True)


if __name__ == "__main__":
    main()
