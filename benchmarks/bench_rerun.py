"""Benchmark: a re-run of ``haulcli batch`` over many day logs of which one changed.

Generates ``--logs`` short logs (``--seconds`` each, 2,000 by default: the fleet tables'
and the up-to-date check's costs depend on the number of logs, hardly on their length)
with :mod:`haulcli.synth.cycles` (what ``haulcli sample`` writes), ``--trucks`` trucks a day
each, kept in ``bench_output/rerun_logs_<N>x<S>s/``; then, each ``haulcli batch LOGS --out
DIR --quiet`` in a process of its own, the command timed as a user sees it (start-up,
finding the logs, the up-to-date check of every log and the fleet tables):

1. the first batch (every log analyzed; set-up, reported but not the point; with
   ``--keep``, the outputs of an earlier run kept are started from);
2. a re-run with nothing changed;
3. a re-run after one log was rewritten (other bytes: it is analyzed again);
4. a from-scratch fleet-table build: the fleet folder removed, the same re-run (every log
   up to date, the fleet tables made again from every log's outputs).

Prints the wall and CPU time of each, the changed-log re-run against the from-scratch
build, and whether the incremental fleet tables are those of the from-scratch build byte
for byte. Usage: ``python benchmarks/bench_rerun.py [--logs N] [--seconds S] [--jobs J]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path

from bench_batch import make_logs
from bench_batch import run_batch as timed

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"
# Timed as an installation runs: with Python's bytecode caches. An environment that turns
# them off (PYTHONDONTWRITEBYTECODE) would charge every run the compiling of haulcli's
# modules (about 0.2 s) that a user's runs pay once.
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


def fleet_bytes(out: Path) -> dict[str, bytes]:
    """The fleet tables (every file of the fleet folder but hidden ones), by name."""
    folder = out / "fleet"
    return {
        p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file() and p.name[0] != "."
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=1000, help="logs in the fleet")
    parser.add_argument("--seconds", type=int, default=2000, help="seconds per log")
    parser.add_argument("--trucks", type=int, default=10, help="trucks in the fleet")
    parser.add_argument("--jobs", type=int, default=None, help="--jobs of every run")
    parser.add_argument(
        "--keep",
        action="store_true",
        help="keep the outputs, and start from those of an earlier run kept (its first "
        "batch then a re-run)",
    )
    args = parser.parse_args()
    folder = WORK / f"rerun_logs_{args.logs}x{args.seconds}s"
    logs = make_logs(folder, args.logs, args.seconds, args.trucks, day="d{:03}")
    size = sum(log.stat().st_size for log in logs) / 1e6
    print(
        f"input: {len(logs)} logs of {args.seconds:,} s, {args.trucks} trucks "
        f"({size:.0f} MB of Parquet), {os.cpu_count()} CPUs\n"
    )
    out = WORK / f"rerun_out_{args.logs}x{args.seconds}s"
    if not args.keep:
        shutil.rmtree(out, ignore_errors=True)
    common = [str(folder), "--out", str(out), "--truck-id-from", r"^(T\d+)_", "--quiet"]
    if args.jobs:
        common += ["--jobs", str(args.jobs)]
    runs = {}
    runs["first batch (every log analyzed)"] = timed(common)
    runs["re-run, nothing changed"] = timed(common)
    changed = logs[len(logs) // 2]
    from haulcli.synth import cycles as synth

    synth.write(changed, 1, 7, seconds=args.seconds, scenario="mixed")  # other bytes
    runs["re-run, one log changed"] = timed(common)
    incremental = fleet_bytes(out)
    shutil.rmtree(out / "fleet")
    runs["from-scratch fleet tables"] = timed(common)
    scratch = fleet_bytes(out)
    print(f"{'':36}{'wall s':>8}{'CPU s':>8}")
    for name, (wall, cpu, _) in runs.items():
        print(f"{name:36}{wall:>8.2f}{cpu:>8.2f}")
    one, full = runs["re-run, one log changed"][0], runs["from-scratch fleet tables"][0]
    print(
        f"\nre-run with one log changed: {one:.2f} s, {one / full:.2f}x the from-scratch "
        f"build ({full:.2f} s)"
    )
    same = incremental == scratch
    print(
        f"fleet tables of the incremental re-run identical to the from-scratch build "
        f"({len(scratch)} files): {'yes' if same else 'NO'}"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.1f} at the end (other work on the machine slows every run)")
    synth.write(changed, 1, 1000 + logs.index(changed), seconds=args.seconds, scenario="mixed")
    if not args.keep:
        shutil.rmtree(out, ignore_errors=True)
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
