"""The fleet tables on a dask cluster: each truck's part (its partitions, its rows) a task
of its own on a LocalCluster of processes, the tables those made in one process, byte for
byte, from scratch and on a re-run with a new day."""

from __future__ import annotations

import importlib.util
import shutil

import pandas as pd
import pytest

from haulcli import fleet
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

# dask.distributed is imported by the test that uses it, not when the suite is collected.
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None, reason="dask.distributed is not installed"
)

TRUCK = load_truck("cat-797b")


def _day(path, seed: int, day: int) -> None:
    synth.write(path, 0, seed, seconds=1200)
    frame = pd.read_csv(path)
    times = pd.to_datetime(frame["ReadTime"]) + pd.Timedelta(days=day)
    frame["ReadTime"] = times.dt.strftime("%Y-%m-%dT%H:%M:%SZ")
    frame.to_csv(path, index=False)


def _files(out) -> dict[str, bytes]:
    folder = out / "fleet"
    names = ["logs.csv", "policy.csv", "struts.csv", "damage.parquet", "summary.json"]
    parts = sorted((folder / "cycles.parquet").rglob("*.parquet"))
    names += [p.relative_to(folder).as_posix() for p in parts]
    return {name: (folder / name).read_bytes() for name in names}


def _batch(logs, out, runner=None):
    plan = fleet.Batch.plan(
        [str(logs)], out, TRUCK, Options(), ReadOptions(), truck_id_from=r"^(T\d+)_"
    )
    results = plan.run(runner)
    return plan, results


@pytest.fixture(scope="module")
def cluster(dask_scheduler):
    # The test run's LocalCluster of two single-threaded processes (conftest.py), one
    # started for the run rather than one more for this module.
    with fleet.start_executor("dask", 2, scheduler=dask_scheduler) as runner:
        yield runner


def test_each_truck_is_a_task_and_the_tables_are_the_local_ones(cluster, tmp_path):
    import distributed

    logs = tmp_path / "logs"
    logs.mkdir()
    for name, seed, day in (("T01_a", 1, 0), ("T01_b", 2, 31), ("T02_a", 3, 0), ("T03_a", 4, 1)):
        _day(logs / f"{name}.csv", seed, day)
    local, remote = tmp_path / "local", tmp_path / "remote"
    plan, results = _batch(logs, local)
    plan.write_fleet(results)
    plan, results = _batch(logs, remote, cluster)
    client = cluster._ready()
    with distributed.get_task_stream(client) as stream:
        plan.write_fleet(results, cluster)
    keys = [str(task["key"]) for task in stream.data]
    assert sum(k.startswith("haulcli-write_fleet-") for k in keys) == 1, keys
    assert sum(k.startswith("haulcli-fleet-truck-") for k in keys) == 3, keys  # a truck each
    assert _files(remote) == _files(local)
    # A new day of T02: made on the cluster as here, its partition alone written.
    _day(logs / "T02_b.csv", 5, 1)
    before = {p: p.stat().st_mtime_ns for p in (remote / "fleet").rglob("part-0.parquet")}
    for out, runner in ((local, None), (remote, cluster)):
        plan, results = _batch(logs, out, runner)
        plan.write_fleet(results, runner)
    assert _files(remote) == _files(local)
    changed = [
        p.relative_to(remote / "fleet" / "cycles.parquet").parent.as_posix()
        for p, stamp in before.items()
        if p.stat().st_mtime_ns != stamp
    ]
    assert changed == ["truck=T02/month=2024-03"]
    assert not [p for p in remote.rglob("*.tmp")]
    shutil.rmtree(tmp_path / "logs")
