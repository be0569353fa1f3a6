"""The fleet tables made incrementally on a re-run: only the logs whose outputs changed are
read again, and the tables are those a build from scratch writes, byte for byte."""

from __future__ import annotations

import dataclasses
import json
import shutil

import pandas as pd
import pytest

from haulcli import fleet
from haulcli.fleet import tables as fleet_tables
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

TRUCK = load_truck("cat-797b")


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """Three trucks' logs: T01 two exports that overlap and a day after, T02 two days,
    T03 a log the data stop (a header alone)."""
    folder = tmp_path_factory.mktemp("fleet_cache")
    synth.write(folder / "whole.csv", 0, 3, seconds=3000)
    frame = pd.read_csv(folder / "whole.csv")
    logs = folder / "logs"
    logs.mkdir()
    frame.iloc[:1800].to_csv(logs / "T01_a.csv", index=False)
    frame.iloc[1200:].to_csv(logs / "T01_b.csv", index=False)
    for name, seed in (("T01_c.csv", 4), ("T02_a.csv", 5), ("T02_b.csv", 6)):
        synth.write(logs / name, 0, seed, seconds=1500)
    (logs / "T03_a.csv").write_text("time,LF,RF,LR,RR\n")
    (folder / "whole.csv").unlink()
    return logs


@pytest.fixture
def logs(source, tmp_path):
    copy = tmp_path / "logs"
    shutil.copytree(source, copy)
    return copy


def _build(logs, out, truck=TRUCK, options=None):
    """A batch into ``out``: its logs analyzed or skipped, its fleet tables written."""
    plan = fleet.Batch.plan(
        [str(logs)], out, truck, options or Options(), ReadOptions(), truck_id_from=r"^(T\d+)_"
    )
    return plan, plan.write_fleet(plan.run())


def _files(out) -> list[str]:
    """The fleet tables' files: the tables, and each partition of the cycles' dataset."""
    folder = out / "fleet"
    parts = sorted(p.relative_to(folder).as_posix() for p in (folder / "cycles.parquet").rglob("*"))
    tables = [name for name in fleet_tables.FLEET_FILES if name != "cycles.parquet"]
    return [*tables, *(p for p in parts if (folder / p).is_file())]


def _tables(out) -> dict[str, bytes]:
    folder = out / "fleet"
    return {name: (folder / name).read_bytes() for name in _files(out)}


def _stamps(out) -> dict:
    return {name: fleet_tables._stamp(out / "fleet" / name) for name in _files(out)}


def _change(log, rows=900):
    """Other bytes for a log: its first ``rows`` rows."""
    pd.read_csv(log).iloc[:rows].to_csv(log, index=False)


def _scratch(logs, out, tmp_path, **kw):
    """The tables of a build from scratch of the same outputs: the fleet folder (and its
    cache) removed first, the logs all up to date."""
    copy = tmp_path / "scratch"
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "fleet")
    # The outputs' folder moved: the logs' outputs keep their bytes, the cache is gone.
    _build(logs, copy, **kw)
    return _tables(copy)


def test_a_re_run_with_one_log_changed_writes_the_tables_of_a_build_from_scratch(
    logs, tmp_path, monkeypatch
):
    out = tmp_path / "out"
    _build(logs, out)
    assert (out / "fleet" / fleet_tables.CACHE_FOLDER / "fleet.json").is_file()
    _change(logs / "T02_b.csv")
    read, files = [], []
    entry, stream = fleet_tables._entry, fleet_tables._Stream
    monkeypatch.setattr(
        fleet_tables, "_entry", lambda tid, log, *a: read.append(log) or entry(tid, log, *a)
    )
    monkeypatch.setattr(
        fleet_tables, "_Stream", lambda paths, kind: files.extend(paths) or stream(paths, kind)
    )
    _, tables = _build(logs, out)
    assert [p.rsplit("/", 1)[-1] for p in files] == ["T02_b.cycles.parquet"]
    # The log changed alone: the one the data stop is remembered (not tried again, its
    # record unchanged), the others' rows and cycles from the cache.
    assert read == ["T02_b.csv"]
    monkeypatch.undo()
    incremental = _tables(out)
    assert incremental == _scratch(logs, out, tmp_path)
    assert tables["summary"] == json.loads(incremental["summary.json"])


def test_a_change_in_a_truck_with_overlapping_exports_is_the_build_from_scratch(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    _change(logs / "T01_b.csv", 1500)
    _build(logs, out)
    assert _tables(out) == _scratch(logs, out, tmp_path)


def test_a_re_run_with_nothing_changed_writes_nothing(logs, tmp_path):
    (logs / "T03_a.csv").unlink()  # analyzed again every run: the data stop it
    out = tmp_path / "out"
    _, first = _build(logs, out)
    stamps = _stamps(out)
    _, again = _build(logs, out)
    assert _stamps(out) == stamps  # the same files: not written again
    assert json.loads(json.dumps(first)) == again
    (out / "fleet" / "logs.csv").write_text("log\n")  # a table not as written: all again
    _build(logs, out)
    assert _tables(out) == _scratch(logs, out, tmp_path)


def test_logs_added_and_removed_give_the_tables_from_scratch(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    (logs / "T02_a.csv").unlink()
    synth.write(logs / "T04_a.csv", 0, 8, seconds=1200)
    _build(logs, out)
    tables = _tables(out)
    assert b"T04_a.csv" in tables["logs.csv"] and b"T02_a.csv" not in tables["logs.csv"]
    assert tables == _scratch(logs, out, tmp_path)


def test_the_cache_is_not_used_with_other_fleet_options(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    options = Options(target_payload=300.0)
    _build(logs, out, options=options)  # every log analyzed again: other parameters
    assert _tables(out) == _scratch(logs, out, tmp_path, options=options)
    wider = dataclasses.replace(TRUCK, strut_band=TRUCK.strut_band * 2)
    _build(logs, out, truck=wider, options=options)
    assert _tables(out) == _scratch(logs, out, tmp_path, truck=wider, options=options)


def test_a_cache_that_cannot_be_read_is_none(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    cache = out / "fleet" / fleet_tables.CACHE_FOLDER
    for path in cache.rglob("*.json"):
        path.write_text("{not json")
    _change(logs / "T01_c.csv")
    _build(logs, out)
    assert _tables(out) == _scratch(logs, out, tmp_path)
    # The partitions of the last run replaced by older ones: their rows are not taken.
    _change(logs / "T02_a.csv")
    shutil.copytree(out / "fleet" / "cycles.parquet", tmp_path / "cycles.parquet")
    _build(logs, out)
    shutil.rmtree(out / "fleet" / "cycles.parquet")
    shutil.copytree(tmp_path / "cycles.parquet", out / "fleet" / "cycles.parquet")
    _change(logs / "T02_b.csv", 800)
    _build(logs, out)
    assert _tables(out) == _scratch(logs, out, tmp_path)


def test_the_cache_keeps_one_file_a_truck(logs, tmp_path):
    out = tmp_path / "out"
    _build(logs, out)
    trucks = out / "fleet" / fleet_tables.CACHE_FOLDER / "trucks"
    assert len(list(trucks.glob("*.json"))) == 3
    (logs / "T03_a.csv").unlink()
    _build(logs, out)
    assert len(list(trucks.glob("*.json"))) == 2  # the truck gone, its file too
    assert not [p for p in out.rglob("*") if p.suffix == ".tmp" or p.name.startswith(".")]


def test_the_out_folder_named_otherwise_keeps_the_cache(logs, tmp_path, monkeypatch):
    """From another folder, or by a relative path, the outputs are the same files."""
    (logs / "T03_a.csv").unlink()
    _build(logs, tmp_path / "out")
    stamps = _stamps(tmp_path / "out")
    monkeypatch.chdir(tmp_path)
    read = []
    entry = fleet_tables._entry
    monkeypatch.setattr(
        fleet_tables, "_entry", lambda tid, log, *a: read.append(log) or entry(tid, log, *a)
    )
    _build(logs, "out")
    assert read == [] and _stamps(tmp_path / "out") == stamps
