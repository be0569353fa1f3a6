"""Benchmark: a year-long VIMS trend export, analyzed in bounded memory.

Makes a year of one-minute intervals (``--days`` days, 365 by default): one simulated day
of 1 Hz seconds (:mod:`haulcli.synth.cycles`, haul cycles, payload and ground speed)
summarised as a trend export (:func:`haulcli.synth.cycles.to_trend`), repeated day after
day with its times moved, plus two parameters haulcli does not read (``Engine Load`` and
``Actual Gear``), as a VIMS export has them: 8 rows a minute, 4.2 million rows and about
300 MB of CSV for a year, kept in ``bench_output/trend_year_<D>d.csv``. Then ``haulcli
check`` of it (the export read, and screened) and ``haulcli analyze --seconds none``,
each in a process of its own, timed, with its peak resident memory (``ru_maxrss``).

The reader takes the export a block of the file at a time (its text let go once each
block's rows are numbers), so what it holds is the rows' numbers, not their text:
before, the whole file's text was held as Arrow strings (about 1.7 GB for a year).

Usage: ``python benchmarks/bench_trend_year.py [--days D] [--interval S]``.

Measured (2-CPU machine, shared, load 5-14; 365 days of 60 s intervals: 525,600
intervals, 4,204,800 rows, 297 MB of CSV): ``haulcli check`` peaked at 695 MB (1,285 MB
before), ``haulcli analyze --seconds none`` at 1,370 MB (1,886-1,916 MB before; the
interval pipeline holds a year's quantities whole). The outputs are the whole-file
read's, byte for byte. See docs/scaling.md, "A year's trend export in bounded memory".
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"
COMMAND = "import sys; from haulcli.cli import app; app(sys.argv[1:], prog_name='haulcli')"


def make_year(path: Path, days: int, interval: int) -> Path:
    """A trend export of ``days`` days (one simulated day repeated), made once."""
    import numpy as np
    import pandas as pd
    import pyarrow as pa
    import pyarrow.csv as pacsv

    from haulcli.synth import cycles as synth

    if path.exists():
        return path
    day = pd.concat(list(synth.to_trend(synth.frames(40, 7, 86_400, "mixed"), interval)))
    extra = []
    for name, column in (("Engine Load", "Mean"), ("Actual Gear (Transmission)", "Median")):
        other = day[day["Parameter"] == "Payload"].copy()
        other["Parameter"] = name
        other[column] = other[column] % 7
        extra.append(other)
    day = pd.concat([day, *extra]).sort_values("ReadTime", kind="stable")
    times = pd.to_datetime(day["ReadTime"], format=synth.trend_time_format(interval))
    tmp = path.with_suffix(".tmp")
    with pacsv.CSVWriter(tmp, pa.Schema.from_pandas(day, preserve_index=False)) as out:
        for d in range(days):
            moved = day.assign(
                ReadTime=(times + pd.Timedelta(days=d)).dt.strftime(
                    synth.trend_time_format(interval)
                )
            )
            out.write_table(pa.Table.from_pandas(moved, preserve_index=False))
    tmp.rename(path)
    del np
    return path


def run(*args: str) -> tuple[float, float]:
    """``haulcli ARGS`` in a process of its own: (seconds, its peak resident MB)."""
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-c", COMMAND, *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) not in (0, 1):
        sys.exit(f"haulcli {' '.join(args)} failed")
    return time.perf_counter() - start, usage.ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=int, default=365)
    parser.add_argument("--interval", type=int, default=60)
    args = parser.parse_args()
    WORK.mkdir(exist_ok=True)
    export = make_year(WORK / f"trend_year_{args.days}d.csv", args.days, args.interval)
    size = os.path.getsize(export) / 1e6
    out = WORK / f"trend_year_{args.days}d_out"
    print(f"trend export: {args.days} days of {args.interval} s intervals, {size:,.0f} MB")
    print(f"{'':44}{'wall s':>8}{'peak MB':>9}")
    for what, command in (
        ("haulcli check (the export read)", ["check", str(export)]),
        ("haulcli analyze --seconds none", ["analyze", str(export), "--out", str(out),
                                            "--seconds", "none", "-q"]),
    ):  # fmt: skip
        took, peak = run(*command)
        print(f"{what:44}{took:>8.1f}{peak:>9,.0f}")
    print(f"load: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
