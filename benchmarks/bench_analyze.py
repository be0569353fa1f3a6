"""Benchmark: haulcli analyze end to end against the I/O floor, in the same run.

Generates a log of one truck (default 10 million seconds, about four months) as Parquet,
then times, each in its own process:

- the floor: pyarrow reading that input in record batches and writing a Parquet table
  of the same shape as analyze's per-second output (rows x columns, same types);
- analyze: ``haulcli analyze LOG --out DIR --quiet`` (rigid ground), and with
  ``--ground oilsand``.

Prints input seconds per wall-clock second for each, the ratio to the floor, and each
process's peak resident memory. Usage: ``python benchmarks/bench_analyze.py [--seconds N]``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "bench_output"

FLOOR = r"""
import json, resource, sys
import numpy as np, pyarrow as pa, pyarrow.parquet as pq
from haulcli.pipeline import schema
from haulcli.io.readers import TIME_TYPE
source, target, ground = sys.argv[1:4]
out_schema = schema(ground, TIME_TYPE)
writer = pq.ParquetWriter(target, out_schema, compression="snappy")
positions = pa.array(np.tile(np.array(["LF", "RF", "LR", "RR"]), 1 << 16))
for batch in pq.ParquetFile(source).iter_batches(batch_size=1 << 16):
    n = batch.num_rows
    rows = pa.array(np.repeat(np.arange(n), 4))
    time = batch.column("ReadTime").cast(TIME_TYPE).take(rows)
    pressure = np.stack([batch.column(i).to_numpy() for i in range(2, 6)], axis=1).ravel()
    arrays = [time, positions[: 4 * n]]
    for k, field in enumerate(list(out_schema)[2:]):
        if field.type == pa.bool_():
            arrays.append(pa.array(pressure > 24900.0))
        else:
            arrays.append(pa.array(pressure * (1.0 + k * 1e-3)))
    writer.write_table(pa.Table.from_arrays(arrays, schema=out_schema))
writer.close()
print(json.dumps({"maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""

ANALYZE = r"""
import json, resource, sys
from haulcli.cli import app
try:
    app(sys.argv[1:], standalone_mode=False)
finally:
    print(json.dumps({"maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def timed(code: str, *args: str) -> tuple[float, float]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"failed:\n{done.stdout}\n{done.stderr}")
    rss = json.loads(done.stdout.strip().splitlines()[-1])["maxrss_kb"]
    return wall, rss / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=int, default=10_000_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    WORK.mkdir(exist_ok=True)
    log = WORK / f"truck_{args.seconds}s_seed{args.seed}.parquet"
    if not log.exists():
        start = time.perf_counter()
        from haulcli import synth

        synth.write(log, 1, args.seed, seconds=args.seconds)
        print(
            f"generated {log.name} ({log.stat().st_size / 1e6:.0f} MB) "
            f"in {time.perf_counter() - start:.1f} s"
        )
    rows = args.seconds
    print(f"input: {rows:,} seconds (x4 positions = {4 * rows:,} output rows)")
    results = {}
    for ground in ("rigid", "oilsand"):
        out = WORK / f"out_{ground}"
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir()
        floor = timed(FLOOR, str(log), str(out / "floor.parquet"), ground)
        (out / "floor.parquet").unlink()
        analyze = timed(
            ANALYZE, "analyze", str(log), "--out", str(out), "--quiet", "--ground", ground
        )
        size = (out / f"{log.stem}.seconds.parquet").stat().st_size / 1e9
        shutil.rmtree(out)
        results[ground] = (floor, analyze, size)
    print(f"{'':24}{'seconds/s':>14}{'wall s':>9}{'peak MB':>9}{'ratio':>8}")
    for ground, (floor, analyze, size) in results.items():
        label = f"floor ({ground})"
        print(f"{label:24}{rows / floor[0]:>14,.0f}{floor[0]:>9.1f}{floor[1]:>9.0f}")
        print(
            f"{'analyze --ground ' + ground:24}{rows / analyze[0]:>14,.0f}{analyze[0]:>9.1f}"
            f"{analyze[1]:>9.0f}{analyze[0] / floor[0]:>8.2f}"
        )
        print(f"{'':24}output {size:.2f} GB")


if __name__ == "__main__":
    main()
