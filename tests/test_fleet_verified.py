"""A log up to date last time is up to date while its input and outputs have the stamps
(inode, size, modification time) they had then: a re-run of a folder checks it with a
few ``stat`` calls, not by hashing its bytes; a file written since is checked in full."""

from __future__ import annotations

import os

import pytest

from haulcli import contract, fleet, jobs
from haulcli.fleet import verified
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

TRUCK = load_truck("cat-797b")


@pytest.fixture
def logs(tmp_path):
    folder = tmp_path / "logs"
    folder.mkdir()
    synth.write(folder / "T01_a.csv", 0, 1, seconds=300)
    synth.write(folder / "T02_a.parquet", 0, 2, seconds=240)
    return folder


def _batch(logs, out, options=None):
    plan = fleet.Batch.plan([str(logs)], out, TRUCK, options or Options(), ReadOptions())
    results = plan.run()
    plan.write_fleet(results)  # verified.json written with the fleet tables
    return {r.log: r for r in results}


@pytest.fixture
def seen(monkeypatch):
    """The logs analyzed and the files hashed (by this process: no pool)."""
    got: dict[str, list] = {"analyzed": [], "hashed": []}
    analyze, hashed = jobs.analyze_log, contract.file_hash
    monkeypatch.setattr(
        jobs, "analyze_log", lambda p, *a, **k: got["analyzed"].append(p) or analyze(p, *a, **k)
    )
    monkeypatch.setattr(
        contract, "file_hash", lambda p, *a, **k: got["hashed"].append(str(p)) or hashed(p, *a, **k)
    )
    return got


def test_logs_up_to_date_by_their_stamps_are_not_hashed(logs, tmp_path, seen, monkeypatch):
    from haulcli.fleet import discovery

    opened = []
    listed = discovery.machines_of
    monkeypatch.setattr(discovery, "machines_of", lambda p: opened.append(p) or listed(p))
    out = tmp_path / "out"
    first = _batch(logs, out)
    assert {r.status for r in first.values()} == {"ok"}
    memo = out / "fleet" / "cache" / verified.VERIFIED_FILE
    assert memo.is_file()
    seen["hashed"].clear()
    opened.clear()
    again = _batch(logs, out)
    assert seen["hashed"] == [] and {r.status for r in again.values()} == {"skipped"}
    assert opened == []  # nor opened to list the machines of a long export
    memo.unlink()  # checked in full: the same results
    full = _batch(logs, out)
    assert seen["hashed"] and full == again
    assert seen["analyzed"] == [str(p) for p in sorted(logs.iterdir())]  # the first run's


def test_a_file_written_since_is_checked_in_full(logs, tmp_path, seen):
    out = tmp_path / "out"
    _batch(logs, out)
    seen["analyzed"].clear()
    log = logs / "T01_a.csv"
    stat = log.stat()
    os.utime(log, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # touched: same bytes
    events = out / "T02_a.events.csv"
    events.write_bytes(b"x" * events.stat().st_size)  # the same size, other bytes
    seen["hashed"].clear()
    again = _batch(logs, out)
    assert str(log) in seen["hashed"]  # its stamp differs: hashed, found the same
    assert again["T01_a.csv"].status == "skipped"
    assert again["T02_a.parquet"].status == "ok"  # its events file is not the one recorded
    assert seen["analyzed"] == [str(logs / "T02_a.parquet")]
    seen["hashed"].clear()
    third = _batch(logs, out)  # both remembered with their new stamps
    assert seen["hashed"] == [] and {r.status for r in third.values()} == {"skipped"}


def test_other_options_are_not_the_remembered_ones(logs, tmp_path, seen):
    out = tmp_path / "out"
    _batch(logs, out)
    seen["analyzed"].clear()
    again = _batch(logs, out, Options(max_gap=9.0))
    assert {r.status for r in again.values()} == {"ok"}
    assert len(seen["analyzed"]) == 2
