"""Benchmark: haulcli analyze end to end against the true floors and a peer, in one run.

Generates a log of one truck (default 10 million seconds, about four months) as Parquet,
then times, each in its own process and best of ``--repeat`` runs:

- floor, per-second table: pyarrow reading the input in record batches, building a
  table of the output's shape (rows x columns, same types) and writing it with the
  fastest Parquet settings measured (``FLOOR_PARQUET``: no dictionary on the floats,
  no statistics, snappy; see the table ``--settings`` prints);
- floor, summaries only: pyarrow reading the input plus the rigid-ground formulas for
  four positions written out in numpy, with their reductions (minimum stroke, maximum
  force, bottoming seconds);
- peer, per-second table: the polars script a user would write instead
  (``benchmarks/peer_polars.py``: lazy scan, the rigid-ground formulas as expressions,
  the long table streamed to Parquet; tests/test_bench_peer.py checks that it is
  haulcli's table), start-up and import included as for every other run;
- ``haulcli analyze LOG --out DIR --quiet`` with the per-second table and with
  ``--seconds none``, on rigid ground and on oil sand;
- ``haulcli --version`` beside ``python -c "import typer"``.

Prints log-seconds and per-second table rows per wall-clock second, each process's peak
resident memory, and the ratios of haulcli's times to the peer's and the floors' measured
in the same run (``x peer`` and ``x floor``: above 1 haulcli is slower), and the size of
the summary against that of a log a tenth as long (a summary is not to grow with the
log). The ``--seconds none`` runs also print the CPU time the fatigue tally took on its
thread (the compiled count's loading included) against their CPU time (aim: 10 %). The
logs are made in ``--work`` (default ``bench_output/``; a long log's outputs are large).
Usage:
``python benchmarks/bench_analyze.py [--seconds N] [--repeat N] [--work DIR]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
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
HERE = Path(__file__).resolve().parent

PEAK = (
    "import json, resource\n"
    "print(json.dumps({'maxrss_kb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))"
)

FLOOR_TABLE = r"""
import sys
import numpy as np, pyarrow as pa, pyarrow.parquet as pq
from haulcli import contract
source, target, ground, settings = sys.argv[1:5]
out_schema = contract.schema(ground, "timestamp")
writer = pq.ParquetWriter(target, out_schema, **eval(settings))
positions = pa.array(np.tile(np.array(["LF", "RF", "LR", "RR"]), 1 << 16))
for batch in pq.ParquetFile(source).iter_batches(batch_size=1 << 16):
    n = batch.num_rows
    rows = pa.array(np.repeat(np.arange(n), 4))
    time = batch.column("ReadTime").cast(contract.TIME_TYPE).take(rows)
    pressure = np.stack([batch.column(i).to_numpy() for i in range(2, 6)], axis=1).ravel()
    arrays = [time, positions[: 4 * n]]
    for k, field in enumerate(list(out_schema)[2:]):
        if field.type == pa.bool_():
            arrays.append(pa.array(pressure > 24900.0))
        else:
            arrays.append(pa.array(pressure * (1.0 + k * 1e-3)))
    writer.write_table(pa.Table.from_arrays(arrays, schema=out_schema))
writer.close()
"""

FLOOR_REDUCE = r"""
import sys
import numpy as np, pyarrow.parquet as pq
source = sys.argv[1]
area = 0.1029
front, rear = (2020.0, 0.343, 1), (2020.0, 0.152, 2)
ref = {"LF": front, "RF": front, "LR": rear, "RR": rear}
names = ["LF", "RF", "LR", "RR"]
low = dict.fromkeys(names, np.inf)
high = dict.fromkeys(names, -np.inf)
bottom = dict.fromkeys(names, 0)
for batch in pq.ParquetFile(source).iter_batches(batch_size=1 << 16):
    for i, p in enumerate(names):
        pressure = batch.column(i + 2).to_numpy()
        pu, su, tires = ref[p]
        force = pressure * area
        stroke = su * np.power(pu / pressure, 1 / 1.39)
        tire = force / tires
        deflection = tire / 7508.0
        strain = (su - stroke) / su + deflection / 3.84
        low[p] = min(low[p], float(np.nanmin(stroke)))
        high[p] = max(high[p], float(np.nanmax(force)), float(np.nanmax(strain)))
        bottom[p] += int((stroke < 0.025).sum())
"""

# The console script's own entry (haulcli.__main__), as a user's ``haulcli`` runs it
# (``sys`` imported before it).
ENTRY = r"""
from haulcli.__main__ import main
sys.argv[0] = "haulcli"
try:
    main()
except SystemExit as done:
    if done.code:
        raise
"""

ANALYZE = "import sys\n" + ENTRY

# The same, printing the CPU time the fatigue tally took on its thread (the compiled
# count's loading included): what the rainflow count costs beside the rest.
ANALYZE_FATIGUE = (
    r"""
import json, sys, time
from haulcli.pipeline import fatigue
spent = [0.0]
def timed(function):
    def call(*args, **kwargs):
        start = time.thread_time()
        try:
            return function(*args, **kwargs)
        finally:
            spent[0] += time.thread_time() - start
    return call
tally = fatigue.FatigueTally
tally.add, tally.take = timed(tally.add), timed(tally.take)
tally.prepare = staticmethod(timed(tally.prepare))
"""
    + ENTRY
    + r"""
print(json.dumps({"fatigue_cpu_s": spent[0], "cpu_s": time.process_time()}))
"""
)

PEER = rf"""
import sys
sys.path.insert(0, {str(HERE)!r})
import peer_polars
peer_polars.write(sys.argv[1], sys.argv[2])
"""

#: Parquet settings tried for the floor (best of them is the floor).
SETTINGS = {
    "pyarrow defaults": "{}",
    "dictionary on position, snappy": "{'use_dictionary': ['position'], 'compression': 'snappy'}",
    "no dictionary, no statistics, snappy": (
        "{'use_dictionary': False, 'write_statistics': False, 'compression': 'snappy'}"
    ),
    "no dictionary, no statistics, none": (
        "{'use_dictionary': False, 'write_statistics': False, 'compression': 'none'}"
    ),
}


def timed(code: str, *args: str, repeat: int = 1) -> tuple[float, float]:
    """Best wall time of ``repeat`` runs in a fresh process, and its peak RSS (MB)."""
    wall, rss, _ = timed_with(code, *args, repeat=repeat)
    return wall, rss


def timed_with(code: str, *args: str, repeat: int = 1) -> tuple[float, float, dict]:
    """:func:`timed`, with what the best run printed as JSON besides (merged)."""
    best: tuple[float, float, dict] = (float("inf"), 0.0, {})
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", code + "\n" + PEAK, *args], capture_output=True, text=True
        )
        wall = time.perf_counter() - start
        if done.returncode != 0:
            sys.exit(f"failed:\n{done.stdout}\n{done.stderr}")
        printed: dict = {}
        for line in done.stdout.strip().splitlines():
            if line.startswith("{"):
                printed.update(json.loads(line))
        rss = printed.pop("maxrss_kb") / 1024.0
        if wall < best[0]:
            best = (wall, rss, printed)
    return best


def startup(repeat: int) -> tuple[float, float]:
    """Best wall time of ``haulcli --version`` and of a bare ``import typer``."""
    exe = Path(sys.executable).with_name("haulcli")

    def best(cmd):
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True)
            times.append(time.perf_counter() - start)
        return min(times)

    return best([str(exe), "--version"]), best([sys.executable, "-c", "import typer"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=int, default=10_000_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=1, help="best of N runs each")
    parser.add_argument("--settings", action="store_true", help="time each floor setting")
    parser.add_argument("--work", type=Path, default=WORK, help="where the logs are made")
    args = parser.parse_args()
    work = args.work
    work.mkdir(exist_ok=True)
    log = work / f"truck_{args.seconds}s_seed{args.seed}.parquet"
    if not log.exists():
        start = time.perf_counter()
        from haulcli.synth import cycles as synth

        synth.write(log, 1, args.seed, seconds=args.seconds)
        print(
            f"generated {log.name} ({log.stat().st_size / 1e6:.0f} MB) "
            f"in {time.perf_counter() - start:.1f} s"
        )
    n = args.seconds
    print(
        f"input: {n:,} seconds (x4 positions = {4 * n:,} per-second rows); "
        f"load average {os.getloadavg()[0]:.1f}\n"
    )
    out = work / f"out-{os.getpid()}"  # its own: two runs at once do not clash
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    target = str(out / "floor.parquet")
    floors = {}
    names = SETTINGS if args.settings else {k: SETTINGS[k] for k in list(SETTINGS)[2:]}
    for name, settings in names.items():
        floors[name] = timed(FLOOR_TABLE, str(log), target, "rigid", settings, repeat=args.repeat)
        size = Path(target).stat().st_size / 1e9
        print(f"floor write with {name:40} {floors[name][0]:6.1f} s  {size:.2f} GB")
    floor_name = min(floors, key=lambda k: floors[k][0])
    table_floor = {"rigid": floors[floor_name]}
    table_floor["oilsand"] = timed(
        FLOOR_TABLE, str(log), target, "oilsand", SETTINGS[floor_name], repeat=args.repeat
    )
    reduce_floor = timed(FLOOR_REDUCE, str(log), repeat=args.repeat)
    peer = None
    if importlib.util.find_spec("polars") is None:
        print("\npolars peer: not run, polars is not installed (pip install -e '.[dev]')")
    else:
        peer = timed(PEER, str(log), str(out / "peer.parquet"), repeat=args.repeat)
    print(f"\nper-second floor: {floor_name}; peer: benchmarks/peer_polars.py (rigid)\n")
    print(
        f"{'':34}{'log-s/s':>12}{'rows/s':>13}{'wall s':>8}{'peak MB':>9}"
        f"{'x peer':>8}{'x floor':>9}"
    )

    def row(label, run, table, *, versus_peer=None, versus_floor=None, note=""):
        """One line: throughput (per-second rows where a table is written), wall time,
        peak memory, and the ratios to the peer's and the floor's wall times."""
        wall, rss = run
        rows = f"{4 * n / wall:>13,.0f}" if table else " " * 13
        ratios = "".join(
            f"{wall / other[0]:>{width}.2f}" if other else " " * width
            for other, width in ((versus_peer, 8), (versus_floor, 9))
        )
        print(f"{label:34}{n / wall:>12,.0f}{rows}{wall:>8.1f}{rss:>9.0f}{ratios}{note}")

    row("floor: read + reductions", reduce_floor, False)
    sizes: dict[str, int] = {}
    fatigue_cpu: dict[str, tuple[float, float, float]] = {}
    for ground in ("rigid", "oilsand"):
        floor = table_floor[ground]
        versus = peer if ground == "rigid" else None
        row(f"floor: read + write ({ground})", floor, True)
        if versus:
            row("peer: polars script (rigid)", peer, True, versus_floor=floor)
        common = ["analyze", str(log), "--out", str(out), "--quiet", "--ground", ground]
        full = timed(ANALYZE, *common, repeat=args.repeat)
        row(f"analyze {ground}", full, True, versus_peer=versus, versus_floor=floor)
        fast_run = timed_with(ANALYZE_FATIGUE, *common, "--seconds", "none", repeat=args.repeat)
        fast = fast_run[:2]
        note = f"   {full[0] / fast[0]:.1f}x faster than with the table"
        if versus:
            speed = versus[0] / fast[0]
            than = f"{speed:.1f}x faster" if speed >= 1 else f"{1 / speed:.1f}x slower"
            note += f", {than} than the peer's whole table (aim: 3x faster)"
        fatigue_cpu[ground] = (fast_run[2]["fatigue_cpu_s"], fast_run[2]["cpu_s"], fast[0])
        row(
            f"analyze {ground} --seconds none",
            fast,
            False,
            versus_peer=versus,
            versus_floor=reduce_floor,
            note=note,
        )
        sizes[ground] = (out / f"{log.stem}.summary.json").stat().st_size
    print(
        "\nx peer: against the peer's whole table (for --seconds none too); x floor: "
        "against the table floor, and the reductions floor for --seconds none"
    )
    for ground, (cpu, total, wall) in fatigue_cpu.items():
        # Against the run's own CPU time: a wall time stretched by other work on the
        # machine would make the share look smaller than it is.
        print(
            f"fatigue ({ground}): {cpu:.2f} s of CPU on its thread (the compiled count's "
            f"loading included), {100 * cpu / total:.0f} % of --seconds none's "
            f"{total:.1f} s of CPU ({wall:.1f} s wall; aim: 10 %)"
        )
    # The summary is to stay a summary: about the same size for a log a tenth as long.
    short = work / f"truck_{n // 10}s_seed{args.seed}.parquet"
    if not short.exists():
        from haulcli.synth import cycles as synth

        synth.write(short, 1, args.seed, seconds=n // 10)
    for ground, size in sizes.items():
        command = ["analyze", str(short), "--out", str(out / "short"), "--quiet"]
        timed(ANALYZE, *command, "--ground", ground, "--seconds", "none")
        small = (out / "short" / f"{short.stem}.summary.json").stat().st_size
        print(
            f"summary ({ground}): {size / 1e3:.0f} KB for {n:,} s, {small / 1e3:.0f} KB for "
            f"{n // 10:,} s (x{size / small:.2f}; aim: under 200 KB for any length)"
        )
    print(
        f"\nload average after the runs: {os.getloadavg()[0]:.1f} (2 cores: above 2, the "
        "times stretch, and the ratios measured side by side are the figures to read)"
    )
    version, typer_import = startup(max(args.repeat, 3))
    print(
        f"\nhaulcli --version {version:.2f} s; python -c 'import typer' {typer_import:.2f} s "
        f"(+{version - typer_import:.2f} s)"
    )
    shutil.rmtree(out)


if __name__ == "__main__":
    main()
