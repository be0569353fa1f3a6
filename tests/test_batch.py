"""haulcli batch: a fleet's logs in one run, going on past bad files, resumable, the same
fleet tables whichever executor runs it."""

import csv
import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, default_signals, wide_log

from haulcli import fleet
from haulcli.errors import HaulError
from haulcli.synth import cycles as synth

ROOT = Path(__file__).resolve().parents[1]
FLEET = ("logs.csv", "policy.csv", "struts.csv", "summary.json")

try:
    import distributed  # noqa: F401

    HAVE_DASK = True
except ImportError:
    HAVE_DASK = False


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """Small payload-true logs, made once: two trucks over two days, one in a subfolder,
    one as Parquet, one overloading and one with a strut losing gas."""
    folder = tmp_path_factory.mktemp("fleet_logs")
    (folder / "north").mkdir()
    synth.write(folder / "T01_2024-03-04.csv", 6, 1, scenario="overload")
    synth.write(folder / "T01_2024-03-05.csv", 6, 2, scenario="overload")
    synth.write(folder / "T02_2024-03-04.parquet", 6, 3, scenario="haul")
    synth.write(folder / "north" / "T03_2024-03-04.csv", 10, 4, scenario="leak")
    return folder


@pytest.fixture
def logs(made, tmp_path):
    """A fresh copy of the made logs, for a test to change."""
    copy = tmp_path / "logs"
    shutil.copytree(made, copy)
    return copy


def _rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _fleet_bytes(out: Path) -> dict[str, bytes]:
    parts = sorted((out / "fleet" / "cycles.parquet").rglob("*.parquet"))  # the cycles' partitions
    names = [*FLEET, *(p.relative_to(out / "fleet").as_posix() for p in parts)]
    return {name: (out / "fleet" / name).read_bytes() for name in names}


def _leftovers(out: Path) -> list[str]:
    """Temporary or hidden files anywhere below ``out``."""
    return [str(p) for p in out.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]


# -- discovery -----------------------------------------------------------------------------


def test_discovery_recurses_mirrors_folders_and_skips_outputs(logs, tmp_path):
    out = logs / "out"  # inside the input folder: its outputs are never taken for logs
    (logs / "notes.txt").write_text("not a log")
    (logs / ".hidden.csv").write_text("time,LF\n")
    found, notes = fleet.discover([str(logs)], out)
    assert notes == []
    assert [f.log for f in found] == [
        "T01_2024-03-04.csv",
        "T01_2024-03-05.csv",
        "T02_2024-03-04.parquet",
        "north/T03_2024-03-04.csv",
    ]
    assert Path(found[-1].folder) == out / "north"
    (out / "fleet").mkdir(parents=True)
    (out / "fleet" / "logs.csv").write_text("log\n")
    (out / "north").mkdir()
    (out / "north" / "T03_2024-03-04.cycles.csv").write_text("cycle\n")
    again, _ = fleet.discover([str(logs)], out)
    assert again == found


def test_discovery_takes_patterns_and_refuses_clashing_outputs(logs, tmp_path):
    found, _ = fleet.discover([str(logs / "**" / "T0[13]*.csv")], tmp_path / "out")
    assert [f.log for f in found] == [
        "T01_2024-03-04.csv",
        "T01_2024-03-05.csv",
        "north/T03_2024-03-04.csv",
    ]
    shutil.copy(logs / "T02_2024-03-04.parquet", logs / "T02_2024-03-04.csv")
    with pytest.raises(HaulError, match="would write the same outputs"):
        fleet.discover([str(logs)], tmp_path / "out")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scheduler", "tcp://127.0.0.1:1"], "add --executor dask"),
        (["--truck-id-from", "T\\d+"], "put the truck id in a group"),
        (["--truck-id-from", "(T"], "not a regular expression"),
    ],
)
def test_usage_errors_exit_2_before_any_work(run, logs, tmp_path, args, message):
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, *args)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert not out.exists()


# -- bad files -------------------------------------------------------------------------------


def test_bad_logs_are_named_and_the_others_are_analyzed(run, logs, tmp_path):
    shutil.copy(SAMPLES / "cycle_long.csv", logs / "north" / "long_export.csv")
    good = sorted(p for p in logs.rglob("*") if p.is_file())
    parquet = (logs / "T02_2024-03-04.parquet").read_bytes()
    (logs / "north" / "corrupt.parquet").write_bytes(parquet[: len(parquet) // 3])
    (logs / "empty.csv").write_bytes(b"")
    (logs / "north" / "header_only.csv").write_text("time,LF,RF,LR,RR\n")
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, "--jobs", "2")
    assert result.exit_code == 1, result.output
    for name in ("north/corrupt.parquet", "empty.csv", "north/header_only.csv"):
        assert f"Error: {logs / name}: the data stopped the analysis (1 error)" in result.stderr
    assert "Logs not analyzed" in result.stderr
    assert "the file is empty" in result.stderr
    assert "the file holds a header but no data rows" in result.stderr
    assert "not a readable Parquet file" in result.stderr
    for log in good:
        below = log.relative_to(logs)
        summary = json.loads((out / below.parent / f"{log.stem}.summary.json").read_text())
        assert summary["quality"]["status"] == "ok", log
    rows = {r["log"]: r for r in _rows(out / "fleet" / "logs.csv")}
    assert rows["empty.csv"]["status"] == rows["north/corrupt.parquet"]["status"] == "failed"
    assert rows["empty.csv"]["message"] == "empty: the file is empty"
    header_only = rows["north/header_only.csv"]
    assert header_only["message"] == "empty: the file holds a header but no data rows"
    assert rows["north/long_export.csv"]["truck_id"] == "797B-0412"  # the machine column
    summary = json.loads((out / "fleet" / "summary.json").read_text())
    assert summary["logs"] == {"total": 8, "ok": 5, "failed": 3, "error": 0}
    failures = [f["log"] for f in summary["failures"]]
    assert failures == ["north/corrupt.parquet", "empty.csv", "north/header_only.csv"]
    assert _leftovers(out) == []


# -- resumable -------------------------------------------------------------------------------


def test_a_rerun_skips_what_is_up_to_date_and_redoes_a_changed_log(run, logs, tmp_path):
    out = tmp_path / "out"
    first = run("batch", logs, "--out", out, "--jobs", "1")
    assert first.exit_code == 0, first.output
    assert "4 logs: 4 analyzed, 0 up to date" in first.stdout
    tables = _fleet_bytes(out)
    summary = out / "T02_2024-03-04.summary.json"
    stamp = summary.stat().st_mtime_ns

    again = run("batch", logs, "--out", out, "--jobs", "1")
    assert again.exit_code == 0, again.output
    assert "4 logs: 0 analyzed, 4 up to date" in again.stdout
    assert "skipped 4 logs already up to date" in again.stdout
    assert summary.stat().st_mtime_ns == stamp
    assert _fleet_bytes(out) == tables  # the same fleet tables from the kept outputs

    synth.write(logs / "T02_2024-03-04.parquet", 7, 99, scenario="haul")  # a new export
    changed = run("batch", logs, "--out", out, "--jobs", "1")
    assert changed.exit_code == 0, changed.output
    assert "4 logs: 1 analyzed, 3 up to date" in changed.stdout
    assert summary.stat().st_mtime_ns != stamp
    cycles = pq.read_table(out / "fleet" / "cycles.parquet", partitioning=None).to_pylist()
    assert (
        sum(r["log"] == "T02_2024-03-04.parquet" for r in cycles)
        == json.loads(summary.read_text())["cycles"]["count"]
    )

    other = run("batch", logs, "--out", out, "--jobs", "1", "--target-payload", "360")
    assert "4 logs: 4 analyzed, 0 up to date" in other.stdout  # other options: all redone
    forced = run("batch", logs, "--out", out, "--jobs", "1", "--target-payload", "360", "--force")
    assert "4 logs: 4 analyzed, 0 up to date" in forced.stdout


#: The interrupted batch's logs: short ones, the batch held at work by
#: ``HAULCLI_TEST_HOLD_AFTER`` (each process holds its second log after its first chunk
#: until it is stopped), so some logs are done and some not when the signal comes.
SLOW_LOGS = 8


@pytest.fixture(scope="module")
def slow_logs(tmp_path_factory):
    """Logs of a batch that is still running when it is interrupted."""
    folder = tmp_path_factory.mktemp("slow_logs")
    first = folder / "day" / "truck_00.parquet"
    first.parent.mkdir()
    synth.write(first, 1, 5)
    for k in range(1, SLOW_LOGS):
        shutil.copy(first, folder / "day" / f"truck_{k:02}.parquet")
    return folder


@pytest.mark.parametrize(("name", "jobs"), [("SIGINT", "2"), ("SIGTERM", "1")])
def test_an_interrupted_batch_leaves_no_partial_file_and_resumes(
    run, slow_logs, tmp_path, name, jobs
):
    from haulcli.fleet.worker import HOLD_ENV

    out = tmp_path / "out"
    command = [sys.executable, "-m", "haulcli", "batch", slow_logs, "--out", out, "--jobs", jobs]
    env = {**os.environ, "PYTHONPATH": str(ROOT), HOLD_ENV: "1"}
    process = subprocess.Popen(
        [str(c) for c in command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        preexec_fn=default_signals,
    )
    deadline = time.monotonic() + 120
    while not list(out.rglob("*.summary.json")) and time.monotonic() < deadline:
        assert process.poll() is None, process.communicate()
        time.sleep(0.02)
    process.send_signal(getattr(signal, name))
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 128 + getattr(signal, name), stderr
    assert b"finished logs' outputs are kept, no partial file is left" in stderr
    assert b"Traceback" not in stderr
    assert _leftovers(out) == []
    done = sorted(out.rglob("*.summary.json"))
    assert 0 < len(done) < SLOW_LOGS
    # The count said is what was kept (a finished log whose result was still on its way
    # back from a worker included).
    assert f"{len(done)} of {SLOW_LOGS} logs were done before the stop".encode() in stderr
    for summary in done:
        assert json.loads(summary.read_text())["quality"]["status"] == "ok"
        assert summary.with_name(summary.name.replace("summary.json", "events.csv")).exists()
    assert not (out / "fleet").exists()

    result = run("batch", slow_logs, "--out", out, "--jobs", "2")
    assert result.exit_code == 0, result.output
    analyzed = f"{SLOW_LOGS - len(done)} analyzed, {len(done)} up to date"
    assert f"{SLOW_LOGS} logs: {analyzed}" in result.stdout
    assert len(list(out.rglob("*.summary.json"))) == SLOW_LOGS


# -- fleet tables ----------------------------------------------------------------------------


def test_fleet_tables_are_the_same_for_any_number_of_jobs(run, logs, tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    assert run("batch", logs, "--out", one, "--jobs", "1", "-q").exit_code == 0
    assert run("batch", logs, "--out", two, "--jobs", "2", "-q").exit_code == 0
    assert _fleet_bytes(one) == _fleet_bytes(two)
    for log in ("T01_2024-03-04", "north/T03_2024-03-04"):
        for kind in ("events.csv", "cycles.csv", "summary.json"):
            a, b = (o / f"{log}.{kind}" for o in (one, two))
            assert a.read_bytes() == b.read_bytes(), (log, kind)


@pytest.mark.skipif(
    not HAVE_DASK, reason="dask.distributed is not installed (pip install -e '.[dask]')"
)
def test_fleet_tables_are_the_same_on_a_dask_local_cluster(run, logs, tmp_path):
    pool, cluster = tmp_path / "pool", tmp_path / "dask"
    # In this process: the tables are the same for any number of jobs (tested above); the
    # cluster is the subject here, not the pool.
    assert run("batch", logs, "--out", pool, "--jobs", "1", "-q").exit_code == 0
    result = run("batch", logs, "--out", cluster, "--executor", "dask", "--jobs", "2")
    assert result.exit_code == 0, result.output
    assert "2 dask workers" in result.stdout
    assert _fleet_bytes(pool) == _fleet_bytes(cluster)


def _worker_state(dask_worker):
    from haulcli.fleet import executors

    callback = dask_worker.periodic_callbacks.get("profile")
    return {
        "tuned": executors._TUNED["done"],
        "pipeline": "haulcli.pipeline" in sys.modules,
        "profiling": callback is not None and callback.is_running(),
    }


@pytest.mark.skipif(
    not HAVE_DASK, reason="dask.distributed is not installed (pip install -e '.[dask]')"
)
def test_a_running_cluster_is_tuned_for_the_logs(run, logs, tmp_path):
    """A cluster started as docs/scaling.md says (nannies with dask's defaults: the
    64 KiB MALLOC_TRIM_THRESHOLD_, the profiler on): the client loads the pipeline on
    its workers once, fixes their allocator and stops their profiler, and the fleet
    tables, made by one of its workers, are the pool's."""
    import distributed

    pool = tmp_path / "pool"
    # In this process: the cluster is the subject, not the pool.
    assert run("batch", logs, "--out", pool, "--jobs", "1", "-q").exit_code == 0
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        (before,) = client.run(_worker_state).values()
        assert not before["tuned"] and before["profiling"]
        out = tmp_path / "dask"
        with distributed.get_task_stream(client) as stream:
            result = run(
                "batch", logs, "--out", out, "--executor", "dask", "--scheduler",
                cluster.scheduler_address, "-q",
            )  # fmt: skip
        assert result.exit_code == 0, result.output
        # The fleet tables were made on the cluster, by a worker beside the outputs.
        keys = [str(task["key"]) for task in stream.data]
        assert sum(key.startswith("haulcli-write_fleet-") for key in keys) == 1, keys
        (after,) = client.run(_worker_state).values()
        assert after == {"tuned": True, "pipeline": True, "profiling": False}
    assert _fleet_bytes(pool) == _fleet_bytes(out)


def test_tune_fixes_glibc_malloc_once(monkeypatch):
    from haulcli.fleet import executors

    calls = []

    class Libc:
        def mallopt(self, param, value):
            calls.append((param, value))
            return 1

    import ctypes

    monkeypatch.setattr(ctypes, "CDLL", lambda _name: Libc())
    monkeypatch.setitem(executors._TUNED, "done", False)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    executors._tune()
    executors._tune()
    mib = 1 << 20
    assert calls == [(-3, 32 * mib), (-1, 64 * mib)]


def test_the_fleet_policy_fails_on_a_set_built_to_fail(run, logs, tmp_path):
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, "--truck-id-from", r"^(T\d+)_", "--jobs", "1")
    assert result.exit_code == 0, result.output
    assert "fleet 10/10/20 verdict: fail" in result.stdout
    policy = {r["truck_id"] or "fleet": r for r in _rows(out / "fleet" / "policy.csv")}
    assert list(policy) == ["T01", "T02", "T03", "fleet"]
    assert policy["T01"]["logs"] == "2"  # two days of one truck, judged together
    assert policy["T01"]["verdict"] == "fail"
    assert "load_over_120" in policy["T01"]["failed"].split(";")
    assert policy["T02"]["verdict"] == policy["T03"]["verdict"] == "pass"
    loads = policy["fleet"]["loads"]
    said = " ".join(result.stdout.split())
    assert f"over {loads} loads of 3 trucks" in said and "in the fleet" not in said

    assert policy["fleet"]["verdict"] == "fail"
    loads = sum(int(policy[t]["loads"]) for t in ("T01", "T02", "T03"))
    assert int(policy["fleet"]["loads"]) == loads
    summary = json.loads((out / "fleet" / "summary.json").read_text())
    assert summary["trucks_failing_policy"] == ["T01"]
    assert summary["policy"]["verdict"] == "fail"
    struts = {(r["truck_id"], r["position"]): r for r in _rows(out / "fleet" / "struts.csv")}
    assert struts[("T03", "LR")]["state"] in ("under-charged", "collapsed")
    assert struts[("T02", "LR")]["state"] == "ok"
    trend = [float(struts[(t, "LR")]["empty_stroke_trend_m_per_cycle"]) for t in ("T02", "T03")]
    assert abs(trend[1]) > abs(trend[0])  # the leaking strut's empty stroke drifts
    cycles = pq.read_table(out / "fleet" / "cycles.parquet", partitioning=None)
    assert cycles.column_names[:4] == ["log", "truck_id", "date", "cycle"]
    assert set(cycles.column("date").to_pylist()) <= {"2024-03-04", "2024-03-05"}
    assert cycles.num_rows == summary["cycles"]


def test_failed_logs_are_failures_never_trucks(run, logs, tmp_path):
    """Unreadable logs are listed as failed in logs.csv and nowhere else: not trucks, not
    in policy.csv or struts.csv, not in the report's count of logs and trucks."""
    (logs / "T07_empty.csv").write_bytes(b"")
    (logs / "T08_binary.csv").write_bytes(b"\x00\x01garbage\xff\n")
    (logs / "T09_broken.csv").write_text("ReadTime,LF\n")  # a truck whose only log fails
    out = tmp_path / "out"
    args = ["batch", logs, "--out", out, "--truck-id-from", r"^(T\d+)_", "-j", "1"]
    result = run(*args)
    assert result.exit_code == 1, result.output
    said = " ".join(result.stdout.split())
    assert "loads of 3 trucks; 3 logs failed (not counted: logs.csv lists them)" in said
    assert "in the fleet" not in said
    logs_csv = _rows(out / "fleet" / "logs.csv")
    assert "total_payload_t" in logs_csv[0] and "payload_t" not in logs_csv[0]  # a sum
    status = {r["log"]: r["status"] for r in logs_csv}
    assert [status[f"T0{i}_{w}.csv"] for i, w in ((7, "empty"), (8, "binary"), (9, "broken"))] == [
        "failed"
    ] * 3
    policy = _rows(out / "fleet" / "policy.csv")
    assert [r["truck_id"] or "fleet" for r in policy] == ["T01", "T02", "T03", "fleet"]
    assert policy[-1]["logs"] == "4"  # the analyzed logs: T01's two days, T02, T03
    assert {r["truck_id"] for r in _rows(out / "fleet" / "struts.csv")} == {"T01", "T02", "T03"}
    summary = json.loads((out / "fleet" / "summary.json").read_text())
    assert summary["trucks"] == 3 and summary["logs"]["failed"] == 3
    # The fleet's page only (the logs' pages, drawn by batch --report, are not read here:
    # test_batch_report_writes_the_log_and_fleet_reports).
    from haulcli.reports.build import write_fleet_report

    write_fleet_report(out / "fleet", out, out)
    page = (out / "fleet.report.html").read_text()
    assert "4 logs of 3 trucks, 3 failed" in " ".join(page.split())


def test_per_second_tables_on_request_are_part_of_up_to_date(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    wide_log(logs / "flat.csv", n=30)
    out = tmp_path / "out"
    result = run("batch", logs, "--out", out, "--seconds", "csv", "--json", "-j", "1")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["logs"]["ok"] == 1
    assert (out / "flat.seconds.csv").exists()
    assert (
        pq.read_table(out / "fleet" / "cycles.parquet", partitioning=None).num_rows
        == summary["cycles"]
    )
    again = run("batch", logs, "--out", out, "--seconds", "csv", "-j", "1")
    assert "1 up to date" in again.stdout
    (out / "flat.seconds.csv").unlink()  # a table the options ask for is missing: redone
    again = run("batch", logs, "--out", out, "--seconds", "csv", "-j", "1")
    assert "1 analyzed, 0 up to date" in again.stdout


def test_batch_report_writes_the_log_and_fleet_reports(tmp_path):
    from typer.testing import CliRunner

    from haulcli.cli import app

    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app, ["batch", str(logs), "--out", str(out), "--report", "-q", "--jobs", "1"]
    )
    assert result.exit_code == 0, result.output
    page = (out / "fleet.report.html").read_text(encoding="utf-8")
    assert "cycle.report.html" in page and "<img" in page
    assert "<html" in (out / "cycle.report.html").read_text(encoding="utf-8")
    # A re-run that skips the log leaves its report as it was; --force redoes both.
    made = (out / "cycle.report.html").stat().st_mtime_ns
    args = ["batch", str(logs), "--out", str(out), "--report", "-q", "--jobs", "1"]
    assert CliRunner().invoke(app, args).exit_code == 0
    assert (out / "cycle.report.html").stat().st_mtime_ns == made
    assert CliRunner().invoke(app, [*args, "--force"]).exit_code == 0
    assert (out / "cycle.report.html").stat().st_mtime_ns > made
    # A log analyzed again without --force (its bytes changed) gets a new report too, and
    # a missing Markdown report is made again.
    made = (out / "cycle.report.html").stat().st_mtime_ns
    (logs / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes()[:-200])
    assert CliRunner().invoke(app, args).exit_code == 0
    assert (out / "cycle.report.html").stat().st_mtime_ns > made
    (out / "cycle.report.md").unlink()
    assert CliRunner().invoke(app, args).exit_code == 0
    assert (out / "cycle.report.md").is_file()


def test_a_sweep_puts_back_what_a_killed_commit_moved_aside(tmp_path):
    """A worker killed between moving a log's old files aside and renaming the new ones
    in: the next run's sweep puts an old file back where its target is missing, and
    removes the leftovers where it is not."""
    from haulcli.fleet.executors import sweep
    from haulcli.io.writers import aside_name
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import load_truck

    plan = fleet.Batch.plan(
        [str(SAMPLES / "cycle.csv")], tmp_path, load_truck("cat-797b"), Options(), ReadOptions()
    )
    jobs = plan.jobs()
    paths = jobs[0].outputs
    aside_name(paths.summary).write_text("old summary\n")  # its target is missing
    paths.events.write_text("new events\n")
    aside_name(paths.events).write_text("old events\n")  # its target is there
    (tmp_path / f".{paths.cycles.name}.1a2b3c4d.tmp").write_text("half\n")
    assert sweep(jobs) == 3
    assert paths.summary.read_text() == "old summary\n"
    assert paths.events.read_text() == "new events\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [paths.summary.name, paths.events.name]
    )


# -- a log's result ------------------------------------------------------------------------


def _plan(logs, out):
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options
    from haulcli.profiles import load_truck

    return fleet.Batch.plan([str(logs)], out, load_truck("cat-797b"), Options(), ReadOptions())


def test_a_log_result_is_typed_frozen_and_pickles(logs, tmp_path):
    import pickle

    (logs / "empty.csv").write_text("")
    plan = _plan(logs, tmp_path / "out")
    results = plan.run()
    assert all(isinstance(r, fleet.LogResult) for r in results)
    by_log = {r.log: r for r in results}
    assert by_log["T01_2024-03-04.csv"].status == "ok" and by_log["T01_2024-03-04.csv"].done
    assert by_log["empty.csv"].status == "failed" and by_log["empty.csv"].bad
    assert by_log["empty.csv"].reason == "empty: the file is empty"
    for result in results:
        assert pickle.loads(pickle.dumps(result)) == result
    # As a dict: the keys the result always had, in their order (then what its report
    # cost: batch --report).
    assert list(dataclasses.asdict(results[0])) == [
        "log", "file", "status", "message", "reason", "seconds", "truck_id", "first", "warnings",
        "report_s", "report_error", "note",
    ]  # fmt: skip
    with pytest.raises(dataclasses.FrozenInstanceError):
        results[0].status = "skipped"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        results[0].state  # type: ignore[attr-defined]  # noqa: B018


def test_up_to_date_logs_are_checked_here_and_never_sent_to_a_worker(logs, tmp_path, monkeypatch):
    """A re-run checks every log in this process: the up-to-date ones get the result a
    worker would give, only the others are run (marked checked, so not hashed again)."""
    plan = _plan(logs, tmp_path / "out")
    first = plan.run()
    real, sent = fleet.worker.run_one, []

    def run_one(job):
        sent.append(job)
        return real(job)

    monkeypatch.setattr(fleet.worker, "run_one", run_one)
    again = plan.run()
    assert sent == [] and all(r.status == "skipped" for r in again)
    # What a worker says of an up-to-date log, field for field.
    assert again == [real(job) for job in plan.jobs()]
    for before, now in zip(first, again, strict=True):
        assert (now.log, now.seconds, now.truck_id, now.first) == (
            before.log, before.seconds, before.truck_id, before.first
        )  # fmt: skip
    synth.write(logs / "T01_2024-03-05.csv", 6, 9, scenario="overload")  # other bytes
    third = plan.run()
    assert [job.log for job in sent] == ["T01_2024-03-05.csv"] and sent[0].checked
    assert [r.status for r in third].count("ok") == 1
    sent.clear()
    forced = dataclasses.replace(plan, force=True)
    assert len(forced.run()) == 4 and len(sent) == 4 and not any(j.checked for j in sent)


# -- the fleet figures say what the known scenarios hold ---------------------------------------


@pytest.fixture(scope="module")
def fleet_figures(made, tmp_path_factory):
    """The fleet figures of the made logs: T01 overloads, T02 hauls well, T03's LR loses
    7 % of its gas a cycle."""
    from typer.testing import CliRunner

    from haulcli.cli import app
    from haulcli.reports import build

    out = tmp_path_factory.mktemp("figured")
    args = ["batch", str(made), "--out", str(out), "--truck-id-from", r"^(T\d+)_", "-q", "-j", "1"]
    assert CliRunner().invoke(app, args).exit_code == 0
    made_figures, _ = build.fleet_figures(build.read_fleet(out / "fleet"))
    return made_figures


def _fig_text(fig) -> str:
    return " ".join(t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text")))


def test_the_strut_figure_singles_out_the_leaking_strut(fleet_figures):
    """Seen: the empty-stroke figure said "a falling line is a strut to recharge" while
    the leaking LR's empty stroke rose and its healthy partner's fell. The figure shows
    the gas column against the axle partner's: the leaking strut's line, and no other,
    falls below the collapsed line, and it alone is marked and named."""
    fig = fleet_figures["strut-charge"]
    axes = dict(zip(("LF", "RF", "LR", "RR"), fig.axes[:4], strict=True))
    marked = {
        p: [line for line in ax.get_lines() if line.get_label() == "_flagged"]
        for p, ax in axes.items()
    }
    assert [p for p, lines in marked.items() if lines] == ["LR"]
    assert "T03 LR: collapsed" in _fig_text(fig)
    assert "a strut losing gas falls below the dashed lines" in _fig_text(fig)
    falling = []
    for p, ax in axes.items():
        for line in ax.get_lines():
            y = np.asarray(line.get_ydata(), float)
            if len(y) > 2 and y[-1] < 0.5 < y[0]:  # a truck's line, charged to collapsed
                falling.append(p)
    assert falling == ["LR"]  # the leak's line alone


def test_the_payload_figure_fails_the_overloading_fleet(fleet_figures):
    assert "FAIL" in _fig_text(fleet_figures["payload"])  # T01 loads 121-125 % every 5th
