"""Benchmark: one long log on one thread against two, and the bytes the same.

Generates a log of one truck (default 10 million seconds, about four months, Parquet)
and runs ``haulcli analyze LOG --out DIR --quiet`` (with the per-second Parquet table;
``--seconds none`` besides with ``--none``) with ``HAULCLI_THREADS=1`` and with
``HAULCLI_THREADS=2``, each in a fresh process, the runs interleaved, best of
``--repeat``. The one-thread run also holds Arrow to one thread (``pyarrow.
set_cpu_count(1)``, ``set_io_thread_count(1)``), so it is one core's time. Prints each
one's wall and CPU time, the speed-up (aim: 2 threads at least 1.6x faster than one),
whether every output file of the two is the same, byte for byte, and the largest peak
resident memory of the runs. On a machine whose cores are busy with other work a
speed-up cannot show, so the 2-thread run's CPU time is also given by thread (the main
one, the tallies', the writer's; the rest is Arrow's own threads'), with the least time
two free cores could take for it: its busiest thread's, or half its CPU time. Usage:
``python benchmarks/bench_threads.py [--seconds N] [--repeat N] [--work DIR] [--none]``.
"""

from __future__ import annotations

import argparse
import filecmp
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

from bench_analyze import ENTRY  # the console script's own entry, as a user runs it

ROOT = Path(__file__).resolve().parents[1]
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)  # timed with the bytecode caches

ANALYZE = (
    r"""
import json, os, sys, threading, time
if os.environ.get("HAULCLI_THREADS") == "1":
    import pyarrow as pa
    pa.set_cpu_count(1)
    pa.set_io_thread_count(1)
# The CPU time of each Python thread, by the part of the work it does (its name without
# the file it writes), printed at the end.
spent = {}
run = threading.Thread.run
def timed(self):
    try:
        run(self)
    finally:
        name = self.name.split("-.")[0]
        spent[name] = spent.get(name, 0.0) + time.thread_time()
threading.Thread.run = timed
"""
    + ENTRY
    + r"""
spent["main"] = time.thread_time()
print(json.dumps(spent))
"""
)


def run(log: Path, out: Path, threads: int, extra: list[str]) -> tuple[float, float, dict]:
    """Wall and CPU time (user + system) of one analysis with ``threads`` threads, and the
    CPU time of each of its Python threads (the rest is Arrow's own threads')."""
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
    threads_cpu = json.loads(done.stdout.strip().splitlines()[-1])
    return wall, cpu, threads_cpu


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
        inf = float("inf")
        best: dict[int, tuple[float, float, dict]] = {1: (inf, inf, {}), 2: (inf, inf, {})}
        outs = {t: args.work / f"threads-{os.getpid()}-{t}" for t in best}
        for _ in range(args.repeat):
            for threads, out in outs.items():
                shutil.rmtree(out, ignore_errors=True)
                made = run(log, out, threads, extra)
                wall, cpu = min(best[threads][0], made[0]), min(best[threads][1], made[1])
                best[threads] = (wall, cpu, made[2] if made[0] <= wall else best[threads][2])
        same, names = same_files(outs[1], outs[2])
        (w1, c1, _), (w2, c2, parts) = best[1], best[2]
        print(f"{kind}: best of {args.repeat}")
        print(f"  1 thread : {w1:7.1f} s wall {c1:7.1f} s CPU")
        print(f"  2 threads: {w2:7.1f} s wall {c2:7.1f} s CPU")
        print(f"  speed-up {w1 / w2:.2f}x (aim: 1.6x); {len(names)} files, same bytes: {same}")
        # Where the 2-thread run's CPU went: on a machine whose two cores are free, it
        # takes at least its busiest thread's time and half its CPU time (the speed-up a
        # loaded machine cannot show).
        arrow = max(c2 - sum(parts.values()), 0.0)
        shares = ", ".join(f"{name} {t:.1f} s" for name, t in sorted(parts.items()))
        print(f"  2 threads' CPU by thread: {shares}, Arrow's own threads {arrow:.1f} s")
        floor = max(max(parts.values(), default=0.0), c2 / 2)
        print(
            f"  on two free cores at least {floor:.1f} s (busiest thread, or half the CPU): "
            f"a speed-up of at most {c1 / floor:.2f}x over the 1-thread run's CPU"
        )
        for out in outs.values():
            shutil.rmtree(out, ignore_errors=True)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"peak resident memory of any run: {peak:.0f} MB (aim: under 1 GB)")
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
