"""A log the data stopped is remembered by its bytes and the haulcli version: a re-run does
not try it again (and says so) until either changes, or ``--retry-failed`` asks."""

from __future__ import annotations

import shutil

import pytest

from haulcli import fleet, jobs
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

TRUCK = load_truck("cat-797b")
NOT_AGAIN = "not tried again (--retry-failed tries it)"


@pytest.fixture
def logs(tmp_path):
    folder = tmp_path / "logs"
    folder.mkdir()
    synth.write(folder / "T01_a.csv", 0, 1, seconds=600)
    (folder / "T02_a.csv").write_text("time,LF,RF,LR,RR\n")  # a header alone: the data stop
    return folder


def _batch(logs, out, retry_failed=False, **kw):
    plan = fleet.Batch.plan([str(logs)], out, TRUCK, Options(), ReadOptions(), **kw)
    plan.retry_failed = retry_failed
    results = plan.run()
    plan.write_fleet(results)  # the failed logs remembered with the fleet tables
    return {r.log: r for r in results}


@pytest.fixture
def analyzed(monkeypatch):
    """The logs analyzed (by this process: no pool)."""
    seen = []
    real = jobs.analyze_log
    monkeypatch.setattr(
        jobs, "analyze_log", lambda path, *a, **k: seen.append(path) or real(path, *a, **k)
    )
    return seen


def test_a_failed_log_is_not_tried_again_until_its_bytes_change(logs, tmp_path, analyzed):
    out = tmp_path / "out"
    first = _batch(logs, out)
    assert first["T02_a.csv"].status == "failed"
    assert NOT_AGAIN not in (first["T02_a.csv"].message or "")
    reason = first["T02_a.csv"].reason
    analyzed.clear()
    again = _batch(logs, out)
    assert analyzed == []  # neither the good log (up to date) nor the failed one
    result = again["T02_a.csv"]
    assert result.status == "failed" and NOT_AGAIN in result.message
    assert result.reason == reason and result.truck_id == "T02_a"
    assert again["T01_a.csv"].status == "skipped"
    # Other bytes: tried again.
    (logs / "T02_a.csv").write_text("time,LF,RF,LR,RR\n\n")
    changed = _batch(logs, out)
    assert [p.rsplit("/", 1)[-1] for p in analyzed] == ["T02_a.csv"]
    assert changed["T02_a.csv"].status == "failed"
    assert NOT_AGAIN not in changed["T02_a.csv"].message


def test_retry_failed_tries_it_and_another_version_does(logs, tmp_path, analyzed, monkeypatch):
    out = tmp_path / "out"
    _batch(logs, out)
    analyzed.clear()
    retried = _batch(logs, out, retry_failed=True)
    assert [p.rsplit("/", 1)[-1] for p in analyzed] == ["T02_a.csv"]  # the good one skipped
    assert NOT_AGAIN not in retried["T02_a.csv"].message
    analyzed.clear()
    _batch(logs, out)
    assert analyzed == []
    # Another haulcli version than the one that remembered it: tried again.
    monkeypatch.setattr(fleet.failed, "__version__", "99.0")
    _batch(logs, out)
    assert [p.rsplit("/", 1)[-1] for p in analyzed] == ["T02_a.csv"]


def test_beside_a_good_set_the_failed_record_is_what_is_remembered(logs, tmp_path, analyzed):
    """A log that was good once and fails now keeps its good set; its ``failed.json`` is
    the record a re-run goes by."""
    out = tmp_path / "out"
    shutil.copy(logs / "T01_a.csv", logs / "T03_a.csv")
    _batch(logs, out)
    shutil.copy(logs / "T02_a.csv", logs / "T03_a.csv")  # bad bytes now
    assert _batch(logs, out)["T03_a.csv"].status == "failed"
    assert (out / "T03_a.failed.json").is_file() and (out / "T03_a.summary.json").is_file()
    analyzed.clear()
    again = _batch(logs, out)
    assert analyzed == [] and NOT_AGAIN in again["T03_a.csv"].message


def test_the_command_line_says_so_and_retries(logs, tmp_path, run):
    out = tmp_path / "out"
    first = run("batch", logs, "--out", out, "--jobs", "1")
    assert first.exit_code == 1
    again = run("batch", logs, "--out", out, "--jobs", "1")
    assert again.exit_code == 1  # still a failed log: listed as one
    said = " ".join((again.stdout + again.stderr).split())
    assert "T02_a.csv" in said and NOT_AGAIN in said
    retried = run("batch", logs, "--out", out, "--jobs", "1", "--retry-failed")
    assert retried.exit_code == 1
    assert NOT_AGAIN not in " ".join((retried.stdout + retried.stderr).split())
