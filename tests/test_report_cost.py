"""What a batch's reports cost is counted: each log's report is drawn by the worker that
analyzed it (or found its report older than its outputs), and the closing line says how
long reports took, a re-run that only draws reports too. Speed itself is measured in
benchmarks/, never timed here."""

from __future__ import annotations

import re

import pytest

from haulcli import api
from haulcli.contract import LogOutputs


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    for seed in (1, 2):
        api.sample(folder / f"T{seed}.csv", cycles=1, seed=seed, scenario="haul")
    return folder


def test_each_log_s_report_is_drawn_by_its_worker_and_counted(logs, tmp_path):
    done = api.batch(logs, out=tmp_path / "out", report=True, jobs=2)
    assert [r.status for r in done.logs] == ["ok", "ok"]
    assert all(r.report_s > 0 and r.report_error is None for r in done.logs)
    for r in done.logs:
        assert LogOutputs.of(r.file, tmp_path / "out").html.is_file()
    names = sorted(p.name for p in done.files if p.name.endswith(".report.html"))
    assert names == ["T1.report.html", "T2.report.html", "fleet.report.html"]
    # The re-run's subject is the reports found current, not the pool: one process.
    again = api.batch(logs, out=tmp_path / "out", report=True, jobs=1)
    assert [r.status for r in again.logs] == ["skipped", "skipped"]
    assert all(r.report_s == 0 for r in again.logs)  # current: not drawn again


def test_a_rerun_that_only_draws_reports_says_so(run, logs, tmp_path):
    out = tmp_path / "out"
    assert run("batch", logs, "--out", out, "--jobs", "1").exit_code == 0
    # stopped before its reports (Ctrl-C), or run without --report: then with it
    result = run("batch", logs, "--out", out, "--jobs", "1", "--report")
    assert result.exit_code == 0, result.output
    line = next(x for x in result.stdout.splitlines() if x.startswith("2 logs:"))
    assert "0 analyzed, 2 up to date" in line
    assert re.search(r"2 reports drawn \(\d+\.\d s of the workers' time, \d+\.\d\d s a log\)", line)
    assert re.search(r"; the fleet report drawn \(\d+\.\d s\)$", line), line
    for seed in (1, 2):
        assert (out / f"T{seed}.report.html").is_file()
    # Seen: a re-run whose logs' reports were current said nothing of the fleet report
    # it drew again (a second of a small fleet's, more of a large one's), nor of them.
    result = run("batch", logs, "--out", out, "--jobs", "1", "--report")
    line = " ".join(result.stdout.split())  # the closing line, folded at 80 columns
    said = re.search(r"2 logs: 0 analyzed, 2 up to date, 0 not analyzed; 0 log-seconds in "
                     r"\d+\.\d s; 2 reports up to date; the fleet report drawn \((\d+\.\d) s\)",
                     line)  # fmt: skip
    assert said is not None, result.stdout
