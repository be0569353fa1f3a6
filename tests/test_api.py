"""The Python API (haulcli.analyze, check, batch, report, compare, read_log, simulate,
profiles): docs/api.md runs as a doctest, and the API gives what the command line
writes."""

from __future__ import annotations

import dataclasses
import doctest
import json
import shutil
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES

import haulcli
from haulcli import api
from haulcli.contract import FleetOutputs
from haulcli.errors import HaulError, UsageError
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_page_runs_as_written(monkeypatch):
    monkeypatch.chdir(ROOT)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    failed, tried = doctest.testfile(
        str(ROOT / "docs" / "api.md"), module_relative=False, optionflags=flags
    )
    assert tried > 20 and failed == 0


def test_analyze_gives_the_table_the_command_line_writes(analyzed_sample, sample_result):
    cli, _ = analyzed_sample
    written = pq.read_table(cli / "cycle.seconds.parquet")
    assert sample_result.seconds.equals(written)


def test_result_write_writes_the_files_analyze_writes(analyzed_sample, tmp_path):
    cli, _ = analyzed_sample
    written = haulcli.analyze(SAMPLES / "cycle.csv").write(tmp_path / "api")
    assert sorted(p.name for p in written) == sorted(p.name for p in cli.iterdir())
    for p in written:
        if p.suffix == ".csv":
            assert p.read_bytes() == (cli / p.name).read_bytes()


@pytest.mark.parametrize("kind", ["pandas", "arrow", "polars"])
def test_a_table_source_is_analyzed_as_its_file(kind, sample_result):
    frame = pd.read_csv(SAMPLES / "cycle.csv")
    if kind == "arrow":
        import pyarrow as pa

        frame = pa.Table.from_pandas(frame)
    elif kind == "polars":
        polars = pytest.importorskip("polars")
        frame = polars.from_pandas(frame)
    found = haulcli.analyze(frame, name="cycle")
    expected = sample_result
    assert found.seconds.equals(expected.seconds)
    assert found.cycles.equals(expected.cycles)
    assert found.summary["cycles"] == expected.summary["cycles"]


def test_seconds_false_keeps_no_table_and_the_same_summary(sample_result):
    light = haulcli.analyze(SAMPLES / "cycle.csv", seconds=False)
    full = sample_result
    assert light.seconds is None
    assert light.summary["cycles"] == full.summary["cycles"]
    assert light.events.equals(full.events)


def test_every_option_is_reachable_by_its_keyword():
    # Every analysis and read option of the command line is a keyword of the API.
    analysis = {f.name for f in dataclasses.fields(Options)}
    read = {f.name for f in dataclasses.fields(ReadOptions)}
    with pytest.raises(TypeError) as listed:  # every read option named among the keywords
        haulcli.check(SAMPLES / "cycle.csv", no_such_option=1)
    named = set(str(listed.value).split("expected one of ")[1].split(", "))
    assert read <= named and named - read == {"max_gap", "name", "read"}
    result = haulcli.analyze(SAMPLES / "cycle.csv", seconds=False, balance=True, max_gap=7)
    assert result.summary["parameters"]["max_gap_s"] == 7
    assert "ground" in analysis and "ground_profile" in analysis
    with pytest.raises(TypeError, match="unexpected keyword option 'max_gaps'"):
        haulcli.analyze(SAMPLES / "cycle.csv", max_gaps=7)


def test_errors_are_exceptions_with_the_problems():
    with pytest.raises(haulcli.AnalysisError) as info:
        haulcli.analyze(SAMPLES / "cycle_faulty.csv", strict=True)
    kinds = {p["kind"] for p in info.value.problems}
    assert {"time-backwards", "gap", "text-in-number"} <= kinds
    with pytest.raises(UsageError):
        haulcli.analyze(SAMPLES / "cycle.csv", ground_mode="flying")
    with pytest.raises(HaulError, match="unknown truck profile 'cat-999'"):
        haulcli.analyze(SAMPLES / "cycle.csv", truck="cat-999")
    with pytest.raises(HaulError, match="expected a path, a pandas or polars DataFrame"):
        haulcli.analyze(42)


def test_read_log_marks_the_samples_the_screen_refused():
    table = haulcli.read_log(SAMPLES / "cycle.csv", strict=False)
    assert table.num_rows == 1000 and table["LR"].null_count == 0
    with pytest.raises(haulcli.AnalysisError, match="the log has errors"):
        haulcli.read_log(SAMPLES / "cycle_faulty.csv", strict=True)


def test_simulate_returns_the_response_and_refuses_two_loads():
    response = haulcli.simulate(position="RR", strut_force_kn=2080.0, bump_m=-0.02)
    assert response.table["time_s"].iloc[-1] == pytest.approx(3.0, abs=0.01)
    assert response.table.attrs["parameters"] and response.summary["parameters"]
    pothole = api.road_input(pothole_m=0.02)  # the same road, given as a road input
    same = haulcli.simulate(position="RR", strut_force_kn=2080.0, road=pothole)
    assert same.table.equals(response.table) and same.peaks == response.peaks
    with pytest.raises(UsageError, match="give one road input"):
        haulcli.simulate(road=pothole, bump_m=0.02)
    with pytest.raises(UsageError, match="give one static load"):
        haulcli.simulate(strut_force_kn=1000.0, load_g=1.0)


def test_import_haulcli_loads_no_api_until_asked():
    import subprocess
    import sys

    code = "import sys, haulcli; print('pyarrow' in sys.modules, 'haulcli.api' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


# -- check, batch, report, compare: what their commands give -------------------------------


@pytest.mark.parametrize("strict", [False, True])
def test_check_gives_what_check_json_gives(run, strict):
    log = SAMPLES / "cycle_faulty.csv"
    args = ["check", log, "--json", *(["--strict"] if strict else [])]
    result = run(*args)
    assert result.exit_code == (1 if strict else 0), result.output
    printed = json.loads(result.stdout)
    found = haulcli.check(str(log), strict=strict)
    assert found.problems == printed["problems"] and len(found.problems) == 10
    assert found.summary == printed
    assert found.failed is strict and found.ok is not strict


def test_check_takes_any_source_and_the_read_options_of_analyze():
    frame = pd.read_csv(SAMPLES / "cycle.csv")
    found = haulcli.check(frame, name="cycle")
    assert found.ok and found.problems == []
    assert found.summary["input"]["file"] == "cycle.parquet"
    assert found.summary["quality"] == haulcli.check(SAMPLES / "cycle.csv").summary["quality"]
    trend = haulcli.check(SAMPLES / "cycle_trend.csv")
    assert trend.ok and trend.summary["quality"]["intervals"] == 100
    with pytest.raises(TypeError, match="unexpected keyword option 'time_zone'") as info:
        haulcli.check(SAMPLES / "cycle.csv", time_zone="UTC")
    assert "max_gap" in str(info.value) and "timezone" in str(info.value)
    with pytest.raises(UsageError) as bad:
        haulcli.check(SAMPLES / "cycle.csv", units="furlongs")
    assert bad.value.field == "units"
    with pytest.raises(UsageError) as gap:
        haulcli.check(SAMPLES / "cycle.csv", max_gap=0)
    assert gap.value.field == "max_gap"
    missing = haulcli.check("no-such-log.csv")  # as analyze: a problem of the log
    assert missing.failed and missing.problems[0]["kind"] == "unreadable"


def _fleet_logs(folder: Path) -> Path:
    folder.mkdir()
    for name in ("cycle.csv", "cycle_long.csv"):
        shutil.copy(SAMPLES / name, folder)
    (folder / "broken.csv").write_text("not,a\nlog,at all\n", encoding="utf-8")
    return folder


def test_batch_writes_the_fleet_files_batch_writes(run, tmp_path):
    logs = _fleet_logs(tmp_path / "logs")
    result = run("batch", logs, "--out", tmp_path / "cli", "--jobs", "1", "-q")
    assert result.exit_code == 1, result.output  # the broken log
    fleet = haulcli.batch(logs, tmp_path / "api", jobs=2)
    cli, api_fleet = FleetOutputs.below(tmp_path / "cli"), fleet.fleet
    assert api_fleet.folder == tmp_path / "api" / "fleet"
    assert [p.name for p in fleet.files] == list(FleetOutputs.TABLES)
    parts = sorted((cli.folder / FleetOutputs.CYCLES).rglob("*.parquet"))  # a dataset
    names = [n for n in FleetOutputs.TABLES if n != FleetOutputs.CYCLES]
    for name in [*names, *(p.relative_to(cli.folder) for p in parts)]:
        assert (api_fleet.folder / name).read_bytes() == (cli.folder / name).read_bytes(), name
    assert fleet.summary == json.loads(cli.summary.read_text(encoding="utf-8"))
    outputs = sorted(p.name for p in (tmp_path / "cli").iterdir() if p.is_file())
    assert sorted(p.name for p in (tmp_path / "api").iterdir() if p.is_file()) == outputs
    statuses = {r.log: r.status for r in fleet.logs}
    assert statuses == {"broken.csv": "failed", "cycle.csv": "ok", "cycle_long.csv": "ok"}
    assert not fleet.ok and [r.log for r in fleet.failed] == ["broken.csv"]
    assert fleet.policy[-1]["scope"] == "fleet" and fleet.struts
    again = haulcli.batch(logs, tmp_path / "api", jobs=1)
    assert {r.log: r.status for r in again.logs}["cycle.csv"] == "skipped"
    assert (api_fleet.folder / "logs.csv").read_bytes() == cli.logs.read_bytes()


def test_batch_road_tallies_each_log_and_ranks_the_fleet_as_batch_road(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    shutil.copy(SAMPLES / "cycle.csv", logs)
    result = run("batch", logs, "--out", tmp_path / "cli", "--road", "--jobs", "1", "-q")
    assert result.exit_code == 0, result.output
    fleet = haulcli.batch(logs, tmp_path / "api", jobs=1, road=True)
    cli = FleetOutputs.below(tmp_path / "cli")
    assert fleet.road is not None and len(fleet.road["places"])
    assert {p.name for p in fleet.files} >= {"road.parquet", "road.csv", "summary.json"}
    for name in ("road.parquet", "road.csv", "summary.json", "logs.csv"):
        assert (fleet.fleet.folder / name).read_bytes() == (cli.folder / name).read_bytes(), name
    assert fleet.summary["options"]["parameters"]["road"] is True


def test_batch_refuses_a_wrong_option_before_any_work(tmp_path):
    logs, out = SAMPLES / "cycle.csv", tmp_path / "out"
    wrong = {
        "seconds": {"seconds": "xlsx"},
        "jobs": {"jobs": 0},
        "executor": {"executor": "spark"},
        "scheduler": {"scheduler": "tcp://nowhere:8786"},
        "positions": {"positions": str(SAMPLES / "cycle.csv")},
        "ground": {"ground": "gravel"},
        "max_gap": {"max_gap": -1},
    }
    for field_name, options in wrong.items():
        with pytest.raises(UsageError) as info:
            haulcli.batch(logs, out, **options)
        assert info.value.field == field_name, options
    with pytest.raises(TypeError, match="unexpected keyword option 'max_gaps'") as unknown:
        haulcli.batch(logs, out, max_gaps=3)
    assert "truck_id_from" in str(unknown.value) and "max_gap" in str(unknown.value)
    with pytest.raises(HaulError, match="no such file, folder or matching pattern"):
        haulcli.batch(tmp_path / "nothing-here", out)
    assert not out.exists()


def test_report_writes_the_files_report_writes(run, tmp_path):
    outputs = tmp_path / "outputs"
    haulcli.analyze(SAMPLES / "cycle.csv", seconds=False).write(outputs)
    result = run("report", outputs, "--out", tmp_path / "cli", "-q")
    assert result.exit_code == 0, result.output
    files = haulcli.report(outputs, tmp_path / "api")
    assert all(p.parent == tmp_path / "api" for p in files)
    assert sorted(p.name for p in files) == sorted(p.name for p in (tmp_path / "cli").iterdir())
    for p in files:
        if p.suffix == ".md":
            assert p.read_bytes() == (tmp_path / "cli" / p.name).read_bytes()
    with pytest.raises(UsageError) as zone:
        haulcli.report(outputs, timezone="Mars/Olympus")
    assert zone.value.field == "timezone"
    (tmp_path / "a-file").write_text("", encoding="utf-8")
    with pytest.raises(UsageError) as out:
        haulcli.report(outputs, tmp_path / "a-file")
    assert out.value.field == "out"
    with pytest.raises(HaulError, match="no <stem>.summary.json below it"):
        haulcli.report(tmp_path / "cli")  # reports, not outputs


def test_compare_gives_the_differences_compare_gives(run, tmp_path):
    haulcli.analyze(SAMPLES / "cycle.csv", seconds=False).write(tmp_path / "golden")
    heavy = haulcli.analyze(SAMPLES / "cycle.csv", seconds=False, target_payload=300)
    heavy.write(tmp_path / "actual")
    result = run("compare", tmp_path / "golden", tmp_path / "actual")
    assert result.exit_code == 1
    found = haulcli.compare(tmp_path / "golden", tmp_path / "actual")
    assert not found.same
    assert f"{len(found.differences)} differences in {len(found.compared)} files" in result.stdout
    for d in found.differences:
        assert d.what in result.stdout
    assert haulcli.compare(tmp_path / "golden", tmp_path / "golden", rtol=0, atol=0).same
    assert run("compare", tmp_path / "golden", tmp_path / "golden").exit_code == 0
    with pytest.raises(UsageError) as tolerance:
        haulcli.compare(tmp_path / "golden", tmp_path / "actual", atol=-1e-9)
    assert tolerance.value.field == "atol"
    refused = run("compare", tmp_path / "golden", tmp_path / "actual", "--rtol", "-1")
    assert refused.exit_code == 2 and "--rtol -1" in refused.output
    with pytest.raises(HaulError) as missing:
        haulcli.compare(tmp_path / "golden", tmp_path / "nowhere")
    assert missing.value.field == "actual"


def test_batch_and_compare_are_the_calls_whatever_was_imported_first():
    # The package of a fleet's rooms is haulcli.fleet, the comparison module
    # haulcli.reports.comparison: haulcli.batch and haulcli.compare are the library's calls, plain
    # functions, even after those modules are imported.
    import subprocess
    import sys

    code = (
        "import haulcli.reports.comparison, haulcli.fleet, haulcli, inspect, types\n"
        "import haulcli.api as api\n"
        "assert haulcli.batch is api.batch and haulcli.compare is api.compare\n"
        "assert isinstance(haulcli.batch, types.FunctionType)\n"
        "found = haulcli.compare('sample_logs/cycle.csv', 'sample_logs/cycle.csv')\n"
        "assert found.same and found.compared == ['cycle.csv']\n"
        "assert 'truck_id_from' in inspect.signature(haulcli.batch).parameters\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
