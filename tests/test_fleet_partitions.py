"""The fleet's cycles as a Hive-partitioned dataset (a file per truck and month): a re-run
writes only the partitions whose logs changed, and the folder reads as one dataset with
pyarrow and polars."""

from __future__ import annotations

import json
import shutil

import pandas as pd
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest

from haulcli import fleet
from haulcli.fleet import dataset
from haulcli.fleet import tables as fleet_tables
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

TRUCK = load_truck("cat-797b")


def _day(path, seed: int, day: int, seconds: int = 1500) -> None:
    """A log of ``seconds`` of synth's, moved ``day`` days after synth's start."""
    synth.write(path, 0, seed, seconds=seconds)
    frame = pd.read_csv(path)
    times = pd.to_datetime(frame["ReadTime"]) + pd.Timedelta(days=day)
    frame["ReadTime"] = times.dt.strftime("%Y-%m-%dT%H:%M:%SZ")
    frame.to_csv(path, index=False)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """T01 two days in March 2024 and one in April; T 2 (a space, encoded in the path)
    one day in March."""
    logs = tmp_path_factory.mktemp("partitions") / "logs"
    logs.mkdir()
    for name, seed, day in (("T01_a", 1, 0), ("T01_b", 2, 1), ("T01_c", 3, 30), ("T 2_a", 4, 0)):
        _day(logs / f"{name}.csv", seed, day)
    return logs


@pytest.fixture
def logs(source, tmp_path):
    copy = tmp_path / "logs"
    shutil.copytree(source, copy)
    return copy


def _build(logs, out):
    plan = fleet.Batch.plan(
        [str(logs)], out, TRUCK, Options(), ReadOptions(), truck_id_from=r"^(T[^_]+)_"
    )
    return plan.write_fleet(plan.run())


def _parts(out) -> dict:
    """Each partition file below ``fleet/cycles``: its stamp and bytes."""
    root = out / "fleet" / "cycles.parquet"
    return {
        p.relative_to(root).as_posix(): (fleet_tables._stamp(p), p.read_bytes())
        for p in sorted(root.rglob("*.parquet"))
    }


def test_the_cycles_are_a_file_per_truck_and_month(logs, tmp_path):
    out = tmp_path / "out"
    tables = _build(logs, out)
    assert list(_parts(out)) == [
        "truck=T%202/month=2024-03/part-0.parquet",
        "truck=T01/month=2024-03/part-0.parquet",
        "truck=T01/month=2024-04/part-0.parquet",
    ]
    april = pq.read_table(
        out / "fleet" / "cycles.parquet" / "truck=T01" / "month=2024-04" / "part-0.parquet"
    )
    assert set(april.column("log").to_pylist()) == {"T01_c.csv"}
    assert set(april.column("date").to_pylist()) == {"2024-04-03"}
    assert april.schema.equals(fleet_tables.cycle_schema())
    assert tables["summary"]["cycles"] > april.num_rows > 0


def test_the_dataset_reads_as_one_with_pyarrow_and_polars(logs, tmp_path):
    polars = pytest.importorskip("polars")
    out = tmp_path / "out"
    summary = _build(logs, out)["summary"]
    root = out / "fleet" / "cycles.parquet"
    table = ds.dataset(root, format="parquet", partitioning="hive").to_table()
    assert table.num_rows == summary["cycles"]
    assert table.column("truck").to_pylist() == table.column("truck_id").to_pylist()
    assert set(table.column("truck").to_pylist()) == {"T01", "T 2"}  # decoded
    months = [d[:7] for d in table.column("date").to_pylist()]
    assert table.column("month").to_pylist() == months
    frame = polars.scan_parquet(root / "**" / "*.parquet", hive_partitioning=True).collect()
    assert frame.height == summary["cycles"]
    by_truck = frame.group_by("truck").len().sort("truck").rows()
    assert by_truck == [("T 2", table.column("truck").to_pylist().count("T 2")),
                        ("T01", table.column("truck").to_pylist().count("T01"))]  # fmt: skip
    assert sorted(frame["log"].to_list()) == sorted(table.column("log").to_pylist())


def test_a_new_day_writes_its_partition_alone(logs, tmp_path, monkeypatch):
    out = tmp_path / "out"
    _build(logs, out)
    before = _parts(out)
    _day(logs / "T01_d.csv", 5, 31)  # April: T01's April partition, nothing else
    read, lines, months = [], [], []
    stream, rows_csv, old_rows = fleet_tables._Stream, fleet_tables.rows_csv, dataset._Old.rows
    monkeypatch.setattr(
        dataset._Old,
        "rows",
        lambda self, month, *a, **k: months.append(month) or old_rows(self, month, *a, **k),
    )
    monkeypatch.setattr(
        fleet_tables, "_Stream", lambda paths, kind: read.extend(paths) or stream(paths, kind)
    )
    monkeypatch.setattr(
        fleet_tables, "rows_csv", lambda rows, cols: lines.extend(rows) or rows_csv(rows, cols)
    )
    tables = _build(logs, out)
    monkeypatch.undo()
    assert [p.rsplit("/", 1)[-1] for p in read] == ["T01_d.cycles.parquet"]
    # Of T01's partitions only April's, written again, is read: its other logs' cycles
    # for its rows of the tables come from its health file, not from March's partition.
    assert set(months) == {"2024-04"}
    # logs.csv: the lines of the rows as they were kept, the new log's written.
    logs_written = [row["log"] for row in lines if "log" in row]
    assert "T01_d.csv" in logs_written and "T 2_a.csv" not in logs_written
    after = _parts(out)
    april = "truck=T01/month=2024-04/part-0.parquet"
    assert set(after) == set(before)
    assert after[april][0] != before[april][0]  # written again: another file
    assert {k: v for k, v in after.items() if k != april} == {
        k: v for k, v in before.items() if k != april
    }  # the others not written: the same inode, size, time and bytes
    logs_in = pq.read_table(out / "fleet" / "cycles.parquet" / april).column("log").to_pylist()
    assert sorted(set(logs_in)) == ["T01_c.csv", "T01_d.csv"]
    assert logs_in == sorted(logs_in)  # the fleet's order: first time, then log
    # The tables and every partition those a build from scratch writes.
    copy = tmp_path / "scratch"
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "fleet")
    scratch = _build(logs, copy)
    assert {k: v[1] for k, v in _parts(copy).items()} == {k: v[1] for k, v in after.items()}
    for name in ("logs.csv", "policy.csv", "struts.csv", "damage.parquet", "summary.json"):
        assert (copy / "fleet" / name).read_bytes() == (out / "fleet" / name).read_bytes(), name
    assert json.loads(json.dumps(tables)) == json.loads(json.dumps(scratch))


def test_a_truck_gone_takes_its_partitions(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    (logs / "T 2_a.csv").unlink()
    (logs / "T01_c.csv").unlink()
    _build(logs, out)
    assert list(_parts(out)) == ["truck=T01/month=2024-03/part-0.parquet"]
    assert sorted(p.name for p in (out / "fleet" / "cycles.parquet").iterdir()) == ["truck=T01"]
    assert dataset.existing(out / "fleet" / "cycles.parquet") == {"T01": {"2024-03"}}


def test_an_earlier_single_cycles_file_gives_way_to_the_dataset(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    root = out / "fleet" / "cycles.parquet"
    whole = ds.dataset(root, format="parquet", partitioning="hive").to_table()
    shutil.rmtree(root)
    pq.write_table(whole, root)  # the one file an earlier haulcli wrote
    _build(logs, out)
    assert root.is_dir() and len(_parts(out)) == 3
    again = ds.dataset(root, format="parquet", partitioning="hive").to_table()
    assert again.num_rows == whole.num_rows
