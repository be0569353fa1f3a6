"""Benchmark: one long log on one thread against two, and the bytes the same.

Generates a log of one truck (default 10 million seconds, about four months, Parquet)
and runs ``haulcli analyze LOG --out DIR --quiet`` (with the per-second Parquet table;
``--seconds none`` besides with ``--none``) with ``HAULCLI_THREADS=1`` and with
``HAULCLI_THREADS=2``, each in a fresh process, the runs interleaved, best of
``--repeat``. The one-thread run also holds Arrow to one thread (``pyarrow.
set_cpu_count(1)``, ``set_io_thread_count(1)``), so it is one core's time. Prints each
one's wall and CPU time, the speed-up (aim: 2 threads at least 1.6x faster than one),
whether every output file of the two is the same, byte for byte, and the largest peak
resident memory of the runs. Usage:
``python benchmarks/bench_threads.py [--seconds N] [--repeat N] [--work DIR] [--none]``.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)  # timed with the bytecode caches

ANALYZE = r"""
import os, sys
if os.environ.get("HAULCLI_THREADS") == "1":
    import pyarrow as pa
    pa.set_cpu_count(1)
    pa.set_io_thread_count(1)
from haulcli.cli import app
app(sys.argv[1:], standalone_mode=False)
"""


def run(log: Path, out: Path, threads: int, extra: list[str]) -> tuple[float, float]:
    """Wall and CPU time (user + system) of one analysis with ``threads`` threads."""
    env = {**os.environ, "HAULCLI_THREADS": str(threads)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    command = [sys.executable, "-c", ANALYZE, "analyze", str(log), "--out", str(out), "--quiet"]
    done = subprocess.run([*command, *extra], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"failed:\n{done.stdout}\n{done.stderr}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu


def same_files(a: Path, b: Path) -> tuple[bool, list[str]]:
    """Whether folders ``a`` and ``b`` hold the same files, byte for byte; the names."""
    names = sorted(p.name for p in a.iterdir())
    if names != sorted(p.name for p in b.iterdir()):
        return False, names
    return all(filecmp.cmp(a / n, b / n, shallow=False) for n in names), names


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=int, default=10_000_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=2, help="best of N runs each")
    parser.add_argument("--work", type=Path, default=ROOT / "bench_output")
    parser.add_argument("--none", action="store_true", help="also time --seconds none")
    args = parser.parse_args()
    args.work.mkdir(exist_ok=True)
    log = args.work / f"truck_{args.seconds}s_seed{args.seed}.parquet"
    if not log.exists():
        from haulcli.synth import cycles as synth

        start = time.perf_counter()
        synth.write(log, 1, args.seed, seconds=args.seconds)
        print(f"generated {log.name} in {time.perf_counter() - start:.1f} s")
    print(f"input: {args.seconds:,} seconds; load average {os.getloadavg()[0]:.1f}\n")
    kinds: dict[str, list[str]] = {"per-second table": []}
    if args.none:
        kinds["--seconds none"] = ["--seconds", "none"]
    for kind, extra in kinds.items():
        best = {1: (float("inf"), float("inf")), 2: (float("inf"), float("inf"))}
        outs = {t: args.work / f"threads-{os.getpid()}-{t}" for t in best}
        for _ in range(args.repeat):
            for threads, out in outs.items():
                shutil.rmtree(out, ignore_errors=True)
                wall, cpu = run(log, out, threads, extra)
                best[threads] = (min(best[threads][0], wall), min(best[threads][1], cpu))
        same, names = same_files(outs[1], outs[2])
        (w1, c1), (w2, c2) = best[1], best[2]
        print(f"{kind}: best of {args.repeat}")
        print(f"  1 thread : {w1:7.1f} s wall {c1:7.1f} s CPU")
        print(f"  2 threads: {w2:7.1f} s wall {c2:7.1f} s CPU")
        print(f"  speed-up {w1 / w2:.2f}x (aim: 1.6x); {len(names)} files, same bytes: {same}")
        for out in outs.values():
            shutil.rmtree(out, ignore_errors=True)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"peak resident memory of any run: {peak:.0f} MB (aim: under 1 GB)")
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
