"""One tier of the library's calls: ``analyze`` in memory (nothing written until asked)
or streamed into a folder, the same run; the result carries its paths; one call per
task (no second tier of the command line's own)."""

from __future__ import annotations

import json
import tempfile

import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, wide_log

import haulcli
from haulcli import api
from haulcli.contract import LogOutputs


def test_analyze_in_memory_writes_nothing_until_asked(monkeypatch, tmp_path, run):
    # Before, analyze ran into a temporary folder and read the Parquet back.
    def refused(*args, **kwargs):
        raise AssertionError("a log given by its path is analyzed without a temporary folder")

    monkeypatch.setattr(tempfile, "TemporaryDirectory", refused)
    monkeypatch.setattr(tempfile, "mkdtemp", refused)
    monkeypatch.chdir(tmp_path)  # nothing lands in the working folder either
    result = haulcli.analyze(SAMPLES / "cycle.csv")
    assert list(tmp_path.iterdir()) == []
    assert result.paths is None and result.files == [] and "outputs" not in result.summary
    assert result.seconds.num_rows == 4000 and result.cycles.num_rows == 3
    monkeypatch.undo()
    written = result.write(tmp_path / "api")
    assert result.paths == LogOutputs.of(str(SAMPLES / "cycle.csv"), tmp_path / "api")
    assert set(result.summary["outputs"]) == {p.name for p in written} - {"cycle.summary.json"}
    cli = run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path / "cli", "-q")
    assert cli.exit_code == 0, cli.output
    for p in written:  # every file the same bytes as the command line's, the summary too
        assert p.read_bytes() == (tmp_path / "cli" / p.name).read_bytes(), p.name


def test_analyze_into_a_folder_streams_the_run_the_command_line_makes(tmp_path, run):
    streamed = haulcli.analyze(SAMPLES / "cycle.csv", tmp_path / "api", seconds="csv")
    cli = run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path / "cli", "--seconds", "csv", "-q")
    assert cli.exit_code == 0, cli.output
    names = sorted(p.name for p in streamed.files)
    assert names == sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert "cycle.seconds.csv" in names
    for p in streamed.files:
        assert p.read_bytes() == (tmp_path / "cli" / p.name).read_bytes(), p.name
    assert streamed.paths.folder == tmp_path / "api" and streamed.paths.seconds_format == "csv"
    memory = haulcli.analyze(SAMPLES / "cycle.csv")
    assert streamed.cycles.equals(memory.cycles)  # read back from the file: every digit
    assert streamed.seconds.num_rows == memory.seconds.num_rows
    copied = streamed.write(tmp_path / "copy")  # its files, as they were written
    assert [p.read_bytes() for p in copied] == [p.read_bytes() for p in streamed.files]
    drawn = streamed.draw(plot=True)
    assert drawn and all(p.suffix == ".png" and p.is_file() for p in drawn)
    assert set(drawn) <= set(streamed.files)
    with pytest.raises(haulcli.errors.UsageError, match="write it first"):
        memory.draw(plot=True)


def test_a_log_the_data_stopped_is_written_as_its_failed_summary(tmp_path):
    log = wide_log(tmp_path / "bad.csv", pressures=[-5.0, -5.0, -5.0, -5.0], n=30)
    with pytest.raises(haulcli.AnalysisError) as stopped:
        haulcli.analyze(log, tmp_path / "out", strict=True)
    result = stopped.value.result
    assert result is not None and result.failed and result.found.errors > 0
    assert [p.name for p in result.files] == ["bad.summary.json"]
    written = json.loads((tmp_path / "out" / "bad.summary.json").read_text(encoding="utf-8"))
    assert written["quality"]["status"] == "failed"
    assert written["problems"] == stopped.value.problems == result.problems
    with pytest.raises(haulcli.AnalysisError):  # in memory: nothing written anywhere
        haulcli.analyze(log, strict=True)


def test_a_table_source_into_a_folder_is_named_as_its_file(tmp_path):
    import pandas as pd

    frame = pd.read_csv(SAMPLES / "cycle.csv")
    result = haulcli.analyze(frame, tmp_path, name="cycle", seconds=False)
    summary = json.loads(result.paths.summary.read_text(encoding="utf-8"))
    assert summary["input"]["file"] == "cycle.parquet" == result.file
    assert pq.read_table(result.paths.cycles_parquet).num_rows == 3


def test_the_options_made_or_by_keyword_not_both(tmp_path):
    options = api.analysis_options(max_gap=7)
    read = api.read_options(units="kpa")
    made = haulcli.analyze(SAMPLES / "cycle.csv", seconds=False, options=options, read=read)
    keywords = haulcli.analyze(SAMPLES / "cycle.csv", seconds=False, max_gap=7, units="kpa")
    assert made.summary == keywords.summary
    with pytest.raises(TypeError, match="'max_gap' beside options= and read="):
        haulcli.analyze(SAMPLES / "cycle.csv", options=options, max_gap=7)
    with pytest.raises(haulcli.errors.UsageError) as wrong:
        haulcli.analyze(SAMPLES / "cycle.csv", seconds="xlsx")
    assert wrong.value.field == "seconds"


def test_report_gives_its_files_and_the_summaries_it_skipped(tmp_path):
    haulcli.analyze(SAMPLES / "cycle.csv", seconds=False).write(tmp_path / "out")
    (tmp_path / "out" / "other.summary.json").write_text("{not json", encoding="utf-8")
    done = haulcli.report(tmp_path / "out", tmp_path / "reports")
    assert list(done) == done.files and len(done) == len(done.files) > 0
    assert [s.name for s, _ in done.logs] == ["cycle.summary.json"]
    assert len(done.skipped) == 1 and "other.summary.json" in done.skipped[0]


def test_one_call_per_task():
    # The command line's second tier is gone: each of these did what another call does.
    gone = {"analyze_log", "check_log", "draw_log", "write_reports", "simulate_strut"}
    assert not gone & set(api.__all__)
    assert all(not hasattr(api, name) for name in gone)
    assert set(haulcli.__all__) - {"__version__"} <= set(api.__all__)
    for name in api.__all__:  # every name given is there
        assert getattr(api, name) is not None, name
