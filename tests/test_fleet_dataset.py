"""The fleet tables from the logs' cycles files read as one Arrow dataset: the same tables
as from the rows one log at a time, in the fleet's order, whatever the logs' time kinds."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES

from haulcli import contract, fleet
from haulcli.fleet import dataset
from haulcli.fleet import tables as fleet_tables
from haulcli.io import cycle_file
from haulcli.io.writers import table_csv
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck

TRUCK = load_truck("cat-797b")
TABLES = ("cycles.parquet", "logs.csv", "policy.csv", "struts.csv", "summary.json")


def _logs(folder):
    """Three trucks' logs: two days of T01 (one timed in seconds), one of T02, T03 with a
    log the data stop (its summary counts no cycle)."""
    folder.mkdir()
    sample = SAMPLES / "cycle.csv"
    for name in ("T01_day1.csv", "T02_day1.csv", "T01_day2.csv"):
        (folder / name).write_bytes(sample.read_bytes())
    frame = pd.read_csv(sample)
    frame[frame.columns[0]] = np.arange(len(frame), dtype=float)
    frame.to_csv(folder / "T01_day3.csv", index=False)
    (folder / "T03_day1.csv").write_text("time,LF,RF,LR,RR\n")
    return folder


@pytest.fixture
def ran(tmp_path):
    """The batch planned, run, and its fleet tables written; their bytes."""
    plan = fleet.Batch.plan(
        [str(_logs(tmp_path / "logs"))],
        tmp_path / "out",
        TRUCK,
        Options(),
        ReadOptions(),
        truck_id_from=r"^(T\d+)_",
    )
    results = plan.run()
    plan.write_fleet(results)
    tables = {n: (plan.fleet_folder / n).read_bytes() for n in TABLES[1:]}
    return plan, results, tables


def test_the_dataset_gives_the_tables_the_rows_give(ran):
    """Without the Parquet files (an earlier haulcli's outputs: a cycles CSV with every
    digit) the rows come from each log's cycles CSV, one log at a time: the same tables,
    byte for byte, but for empty words, which a CSV cannot tell from blanks."""
    plan, results, tables = ran
    before = pq.read_table(plan.fleet_folder / "cycles.parquet", partitioning=None)
    for job in plan.jobs():
        typed = job.outputs.cycles_parquet
        if typed.is_file():  # the CSV as an earlier haulcli wrote it, numbers unrounded
            job.outputs.cycles.write_bytes(table_csv(pq.read_table(typed), exact=True))
        typed.unlink(missing_ok=True)
    plan.write_fleet(results)
    for name in TABLES[1:]:
        assert (plan.fleet_folder / name).read_bytes() == tables[name], name
    after = pq.read_table(plan.fleet_folder / "cycles.parquet", partitioning=None)
    assert after.num_rows == before.num_rows > 0
    for name in before.column_names:
        a, b = before.column(name).to_pylist(), after.column(name).to_pylist()
        assert [None if v == "" else v for v in a] == b, name


def test_the_fleet_s_cycles_are_the_logs_in_the_fleet_s_order(ran):
    plan, _, _ = ran
    parts = dataset.files(plan.fleet_folder / "cycles.parquet")  # truck, then month
    assert [p.parent.name for p in parts] == [
        "month=__HIVE_DEFAULT_PARTITION__",  # T01_day3, timed in seconds: no month
        "month=2024-03",
        "month=2024-03",
    ]
    table = pa.concat_tables(pq.read_table(p) for p in parts)
    assert table.schema == fleet_tables.cycle_schema()
    logs = table.column("log").to_pylist()
    order = list(dict.fromkeys(logs))
    # Truck, then first time ("" for the log timed in seconds, whose first is a number),
    # then log.
    assert order == ["T01_day3.csv", "T01_day1.csv", "T01_day2.csv", "T02_day1.csv"]
    for job in plan.jobs():
        if job.log not in order:
            continue
        summary = cycle_file.cycle_rows(
            fleet.worker.read_summary(job.outputs.summary) or {}, job.outputs
        )
        mine = table.filter(pa.compute.equal(table.column("log"), job.log))
        assert mine.column("cycle").to_pylist() == [r["cycle"] for r in summary]
        starts = mine.column("start").to_pylist()
        assert starts == [str(r["start"]) for r in summary]
        dates = set(mine.column("date").to_pylist())
        assert dates == ({None} if job.log == "T01_day3.csv" else {"2024-03-04"})
    assert set(table.column("truck_id").to_pylist()) == {"T01", "T02"}


def test_the_logs_table_has_each_log_s_loads(ran):
    plan, _, _ = ran
    rows = {r["log"]: r for r in pd.read_csv(plan.fleet_folder / "logs.csv").to_dict("records")}
    assert rows["T03_day1.csv"]["status"] == "failed" and pd.isna(rows["T03_day1.csv"]["loads"])
    cycles = pq.read_table(plan.fleet_folder / "cycles.parquet", partitioning=None).to_pandas()
    for log in ("T01_day1.csv", "T02_day1.csv"):
        mine = cycles[(cycles["log"] == log) & (cycles["loading_s"] > 0)]
        loads = mine["payload_t"].dropna()
        assert rows[log]["loads"] == len(loads) == 2
        # logs.csv holds tonnes to 0.01 t (docs/outputs.md, "Numbers").
        assert rows[log]["total_payload_t"] == pytest.approx(loads.sum(), rel=0, abs=0.005)


def test_the_cycles_files_are_each_read_whole_when_taken_in_any_order(tmp_path):
    files = []
    for k in range(3):
        path = tmp_path / f"{k}.cycles.parquet"
        table = contract.cycles_schema("seconds").empty_table()
        arrays = [
            pa.array([k] * 2, f.type) if f.name == "cycle" else pa.nulls(2, f.type)
            for f in table.schema
        ]
        pq.write_table(pa.Table.from_arrays(arrays, schema=table.schema), path)
        files.append(str(path))
    stream = fleet_tables._Stream(files, "seconds")
    assert stream.take(files[2]).column("cycle").to_pylist() == [2, 2]
    assert stream.take(files[1]).column("cycle").to_pylist() == [1, 1]  # back: read alone
    assert stream.take(files[2]).column("cycle").to_pylist() == [2, 2]  # again: the same
    assert stream.take(files[0]).schema == contract.cycles_schema("seconds")  # its kind's
    with pytest.raises(KeyError):
        stream.take(str(tmp_path / "other.cycles.parquet"))  # only the files it was given
