"""The command line's start: ``haulcli --version`` and ``haulcli --help`` beside a bare
``python -c "import typer"`` (the floor: the command line is typer's), run interleaved,
best of N each, with the difference (aim: under 0.3 s): the wall time, and the CPU time
(user + system) each process took, which a busy machine disturbs less. Usage:
``python benchmarks/bench_startup.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10, help="best of N runs each")
    args = parser.parse_args()
    exe = str(Path(sys.executable).with_name("haulcli"))
    runs = {
        "python -c 'import typer'": [sys.executable, "-c", "import typer"],
        "haulcli --version": [exe, "--version"],
        "haulcli --help": [exe, "--help"],
    }
    best = dict.fromkeys(runs, float("inf"))
    cpu = dict.fromkeys(runs, float("inf"))
    env = {**os.environ, "COLUMNS": "100"}
    for _ in range(args.repeat):  # interleaved: a busy moment slows all three alike
        for name, cmd in runs.items():
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True, env=env)
            best[name] = min(best[name], time.perf_counter() - start)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            used = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
            cpu[name] = min(cpu[name], used)
    floor = best["python -c 'import typer'"]
    cpu_floor = cpu["python -c 'import typer'"]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"best of {args.repeat}, load average {load:.2f}")
    for name, seconds in best.items():
        print(
            f"{name:26s} wall {seconds:6.3f} s (+{seconds - floor:.3f} s)   "
            f"cpu {cpu[name]:6.3f} s (+{cpu[name] - cpu_floor:.3f} s)"
        )


if __name__ == "__main__":
    main()
