"""haulcli batch reads logs as haulcli analyze does (time zones, dialects, dates, rates,
workbooks), and its up-to-date check knows every read option: the same options skip, a
changed one redoes the logs it read, even after a stopped run: each log's summary records
how it was read."""

import dataclasses
import datetime as dt
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES, wide_log
from test_read_workbook import write_xlsx

from haulcli import contract, fleet
from haulcli.errors import HaulError
from haulcli.io import cycle_file
from haulcli.jobs import ReadOptions, find_logs

CLEAN = pd.read_csv(SAMPLES / "cycle.csv")
#: The read options the fleet summary records when none is given.
DEFAULT_READ = {
    "units": None,
    "column_map": {},
    "machine": None,
    "strict": False,
    "max_bad_fraction": 0.5,
    "keep_glitches": False,
    "timezone": None,
    "time_format": None,
    "dayfirst": None,
    "resample": None,
    "delimiter": None,
    "decimal": None,
    "sheet": None,
    "skip_rows": None,
    "positions": None,
    "positions_tolerance": 2.0,
    "positions_sheet": None,
    "positions_truck": None,
    "positions_max_gap": 120.0,
    "positions_offset": "auto",
}


def _local_times(frame: pd.DataFrame, form: str = "%Y-%m-%d %H:%M:%S") -> pd.DataFrame:
    """The frame with its times written as a local clock shows them (no zone)."""
    frame = frame.copy()
    frame["ReadTime"] = pd.to_datetime(frame["ReadTime"]).dt.strftime(form)
    return frame


@pytest.fixture
def semicolons(tmp_path) -> Path:
    """A folder with the sample log as a European export: ';' fields, decimal commas,
    local times without a zone."""
    logs = tmp_path / "logs"
    logs.mkdir()
    _local_times(CLEAN).to_csv(logs / "euro.csv", sep=";", decimal=",", index=False)
    return logs


def _summary(out: Path, stem: str) -> dict:
    return json.loads((out / f"{stem}.summary.json").read_text(encoding="utf-8"))


def _fleet(out: Path) -> dict:
    return json.loads((out / "fleet" / "summary.json").read_text(encoding="utf-8"))


def _batch(run, logs, out, *args):
    return run("batch", logs, "--out", out, "--jobs", "1", *args)


EURO = ("--timezone", "America/Edmonton", "--delimiter", ";", "--decimal", ",")


# -- read as analyze reads -------------------------------------------------------------------


def test_batch_reads_a_log_as_analyze_does_with_the_same_read_options(run, semicolons, tmp_path):
    log = semicolons / "euro.csv"
    alone, fleet = tmp_path / "analyze", tmp_path / "batch"
    result = run("analyze", log, "--out", alone, "--seconds", "csv", "-q", *EURO)
    assert result.exit_code == 0, result.output
    result = _batch(run, semicolons, fleet, "--seconds", "csv", "-q", *EURO)
    assert result.exit_code == 0, result.output
    seconds = pd.read_csv(fleet / "euro.seconds.csv")
    pd.testing.assert_frame_equal(seconds, pd.read_csv(alone / "euro.seconds.csv"))
    assert len(seconds) == 4 * 1000
    # The pressures came through the decimal commas, the times from Edmonton (UTC-7).
    lr = seconds[seconds["position"] == "LR"]["pressure_kpa"].to_numpy()
    assert lr[:2].tolist() == [5765.7, 5713.5]
    summary, expected = _summary(fleet, "euro"), _summary(alone, "euro")
    assert summary["input"]["first"] == expected["input"]["first"] == "2024-03-04T13:00:00Z"
    assert summary["input"]["last"] == "2024-03-04T13:16:39Z"
    assert summary["quality"] == expected["quality"]
    assert summary["positions"] == expected["positions"]
    rows = cycle_file.cycle_rows(summary, contract.LogOutputs(fleet, "euro"))
    assert rows and rows[0]["start"].startswith("2024-03-04T13:")


def test_without_the_time_zone_the_same_log_reads_as_utc(run, semicolons, tmp_path):
    out = tmp_path / "out"
    result = _batch(run, semicolons, out, "-q", "--delimiter", ";", "--decimal", ",")
    assert result.exit_code == 0, result.output
    summary = _summary(out, "euro")
    assert summary["input"]["first"] == "2024-03-04T06:00:00Z"
    zone = [p for p in summary["problems"] if p["kind"] == "timezone"]
    assert [p["severity"] for p in zone] == ["warning"]
    assert "the times carry no time zone and are read as UTC" in zone[0]["message"]
    # The run's report names the log with warnings; a run with --timezone has none.
    result = _batch(run, semicolons, out, "--delimiter", ";", "--decimal", ",", "--force")
    assert "1 analyzed log has warnings" in result.stdout and "euro.csv" in result.stdout
    result = _batch(run, semicolons, out, *EURO)
    assert "have warnings" not in result.stdout


def test_dayfirst_and_monthfirst_read_dates_apart(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    _local_times(CLEAN[:120], "%d/%m/%Y %H:%M:%S").to_csv(logs / "dates.csv", index=False)
    out = tmp_path / "out"
    result = _batch(run, logs, out, "-q", "--timezone", "UTC", "--dayfirst")
    assert result.exit_code == 0, result.output
    assert _summary(out, "dates")["input"]["first"] == "2024-03-04T06:00:00Z"
    result = _batch(run, logs, out, "--timezone", "UTC", "--monthfirst")
    assert result.exit_code == 0, result.output
    assert "the read options (--dayfirst/--monthfirst) differ" in result.stdout
    assert "1 log: 1 analyzed, 0 up to date" in result.stdout
    assert _summary(out, "dates")["input"]["first"] == "2024-04-03T06:00:00Z"


# -- up to date ------------------------------------------------------------------------------


def test_the_fleet_summary_records_every_read_option(run, semicolons, tmp_path):
    out = tmp_path / "out"
    args = ("--max-bad-fraction", "0.25", "--time-format", "%Y-%m-%d %H:%M:%S")
    result = _batch(run, semicolons, out, "-q", *EURO, *args, "--units", "kpa", "--strict")
    assert result.exit_code == 0, result.output
    found = _fleet(out)
    assert found["fleet_schema_version"] == fleet.FLEET_SCHEMA_VERSION == 6
    assert found["options"]["read"] == DEFAULT_READ | {
        "units": ["kpa"],
        "strict": True,
        "max_bad_fraction": 0.25,
        "timezone": "America/Edmonton",
        "time_format": "%Y-%m-%d %H:%M:%S",
        "delimiter": ";",
        "decimal": ",",
    }
    assert list(found["options"]["read"]) == [f.name for f in dataclasses.fields(ReadOptions)]
    assert sorted(fleet.READ_FLAGS) == sorted(DEFAULT_READ)
    recorded = _summary(out, "euro")["input"]["read"]  # the log's summary says it too
    assert recorded == found["options"]["read"]


def test_the_same_read_options_skip_however_they_are_spelt(run, semicolons, tmp_path):
    out = tmp_path / "out"
    first = _batch(run, semicolons, out, *EURO)
    assert first.exit_code == 0, first.output
    assert "1 log: 1 analyzed, 0 up to date" in first.stdout
    stamp = (out / "euro.summary.json").stat().st_mtime_ns
    tables = (out / "fleet" / "summary.json").read_bytes()
    again = _batch(run, semicolons, out, "--timezone", "America/Edmonton",
                   "--delimiter", "semicolon", "--decimal", ",")  # fmt: skip
    assert again.exit_code == 0, again.output
    assert "1 log: 0 analyzed, 1 up to date" in again.stdout
    assert "differ from the last run" not in again.stdout
    assert (out / "euro.summary.json").stat().st_mtime_ns == stamp
    assert (out / "fleet" / "summary.json").read_bytes() == tables
    assert _fleet(out)["options"]["read"]["delimiter"] == ";"


def test_the_units_skip_in_any_order(run, semicolons, tmp_path):
    out = tmp_path / "out"
    units = ("--units", "kpa", "--units", "speed=km/h")
    assert _batch(run, semicolons, out, "-q", *EURO, *units).exit_code == 0
    again = _batch(run, semicolons, out, *EURO, *units[2:], *units[:2])
    assert "1 log: 0 analyzed, 1 up to date" in again.stdout
    assert _summary(out, "euro")["input"]["read"]["units"] == ["kpa", "speed=km/h"]


@pytest.mark.parametrize(
    ("changed", "flag", "first"),
    [
        (("--timezone", "Australia/Perth"), "--timezone", "2024-03-03T22:00:00Z"),
        (("--max-bad-fraction", "0.4"), "--max-bad-fraction", "2024-03-04T13:00:00Z"),
        (("--time-format", "%Y-%m-%d %H:%M:%S"), "--time-format", "2024-03-04T13:00:00Z"),
        (("--units", "kpa"), "--units", "2024-03-04T13:00:00Z"),
        (("--map", "LR=Left Rear Suspension Cylinder"), "--map", "2024-03-04T13:00:00Z"),
    ],
)
def test_a_changed_read_option_redoes_every_log(run, semicolons, tmp_path, changed, flag, first):
    _local_times(CLEAN[:300]).to_csv(semicolons / "other.csv", sep=";", decimal=",", index=False)
    out = tmp_path / "out"
    assert _batch(run, semicolons, out, "-q", *EURO).exit_code == 0
    assert _batch(run, semicolons, out, "-q", *EURO).exit_code == 0
    base = [a for i, a in enumerate(EURO) if not (a == flag or EURO[i - 1] == flag)]
    result = _batch(run, semicolons, out, *base, *changed)
    assert result.exit_code == 0, result.output
    assert f"the read options ({flag}) differ from the last run into this folder: its " in (
        result.stdout
    )
    assert "2 logs: 2 analyzed, 0 up to date" in result.stdout
    assert _summary(out, "euro")["input"]["first"] == first
    again = _batch(run, semicolons, out, *base, *changed)
    assert "2 logs: 0 analyzed, 2 up to date" in again.stdout


def test_strict_redoes_only_the_logs_it_grades_otherwise(run, semicolons, tmp_path):
    out = tmp_path / "out"
    assert _batch(run, semicolons, out, "-q", *EURO).exit_code == 0  # no warning
    result = _batch(run, semicolons, out, *EURO, "--strict")
    assert "differ from the last run" not in result.stdout
    assert "1 log: 0 analyzed, 1 up to date" in result.stdout
    # Without --timezone the log has a warning (times without a zone): --strict regrades it.
    zoneless = [a for a in EURO if a not in ("--timezone", "America/Edmonton")]
    assert _batch(run, semicolons, out, "-q", *zoneless).exit_code == 0
    result = _batch(run, semicolons, out, *zoneless, "--strict")
    assert result.exit_code == 1, result.output
    assert "1 log: 0 analyzed, 0 up to date, 1 not analyzed" in result.stdout
    failed = json.loads((out / "euro.failed.json").read_text(encoding="utf-8"))
    assert failed["quality"]["status"] == "failed"  # beside the last good set, kept
    assert _summary(out, "euro")["quality"]["status"] == "ok"


def test_a_fleet_summary_of_an_older_haulcli_records_fewer_read_options(run, semicolons, tmp_path):
    """Options it does not record were at their defaults (that batch could not set them)."""
    out = tmp_path / "out"
    assert _batch(run, semicolons, out, "-q").exit_code == 0  # the dialect sniffed
    fleet = _fleet(out)
    fleet["options"]["read"] = {
        k: fleet["options"]["read"][k] for k in ("units", "column_map", "machine", "strict")
    }
    older = json.dumps(fleet)
    (out / "fleet" / "summary.json").write_text(older, encoding="utf-8")
    result = _batch(run, semicolons, out)
    assert "1 log: 0 analyzed, 1 up to date" in result.stdout  # defaults, as recorded
    (out / "fleet" / "summary.json").write_text(older, encoding="utf-8")
    result = _batch(run, semicolons, out, "--delimiter", ";", "--decimal", ",")
    assert "the read options (--delimiter, --decimal) differ" in result.stdout
    assert "1 log: 1 analyzed, 0 up to date" in result.stdout


def test_resampling_is_read_as_analyze_does_and_part_of_up_to_date(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    ramp = np.linspace(9000.0, 9590.0, 60)
    wide_log(logs / "fast.csv", [ramp, 9100.0, 15000.0, 14800.0], n=60, time=np.arange(60) / 2)
    out, alone = tmp_path / "out", tmp_path / "alone"
    result = _batch(run, logs, out, "--seconds", "csv")
    assert result.exit_code == 1 and "sample-rate" in result.stderr  # 2 Hz: --resample
    for method, first in (("mean", 9005.0), ("max", 9010.0)):
        result = _batch(run, logs, out, "--seconds", "csv", "--resample", method)
        assert result.exit_code == 0, result.output
        assert "1 log: 1 analyzed, 0 up to date" in result.stdout
        args = ("--seconds", "csv", "--resample", method, "-q")
        assert run("analyze", logs / "fast.csv", "--out", alone, *args).exit_code == 0
        seconds = pd.read_csv(out / "fast.seconds.csv")
        pd.testing.assert_frame_equal(seconds, pd.read_csv(alone / "fast.seconds.csv"))
        lf = seconds[seconds["position"] == "LF"]["pressure_kpa"].to_numpy()
        assert len(lf) == 30 and lf[0] == pytest.approx(first)
    assert _fleet(out)["options"]["read"]["resample"] == "max"
    again = _batch(run, logs, out, "--seconds", "csv", "--resample", "max")
    assert "1 log: 0 analyzed, 1 up to date" in again.stdout


def _stop_after(monkeypatch, logs: int) -> None:
    """Stop the next batch (as Ctrl-C does) once it has analyzed ``logs`` logs."""
    real, calls = fleet.worker.run_one, []

    def run_one(job):
        if len(calls) == logs:
            raise KeyboardInterrupt
        calls.append(job.log)
        return real(job)

    monkeypatch.setattr(fleet.worker, "run_one", run_one)


def test_a_stopped_run_with_changed_read_options_is_not_taken_for_the_old_one(
    run, semicolons, tmp_path, monkeypatch
):
    _local_times(CLEAN[:300]).to_csv(semicolons / "other.csv", sep=";", decimal=",", index=False)
    out = tmp_path / "out"
    assert _batch(run, semicolons, out, "-q", *EURO).exit_code == 0
    perth = [a if a != "America/Edmonton" else "Australia/Perth" for a in EURO]
    with monkeypatch.context() as patch:
        _stop_after(patch, 1)
        stopped = _batch(run, semicolons, out, *perth)
    assert stopped.exit_code == 130, stopped.output
    assert "1 of 2 logs were done before the stop" in stopped.stderr
    assert _summary(out, "euro")["input"]["first"] == "2024-03-03T22:00:00Z"  # redone
    assert _summary(out, "other")["input"]["first"] == "2024-03-04T13:00:00Z"  # not yet
    recorded = _summary(out, "euro")["input"]["read"]
    assert recorded == {**_fleet(out)["options"]["read"], "timezone": "Australia/Perth"}
    # Back to the options the fleet summary records: the redone log is not up to date,
    # the other one is.
    back = _batch(run, semicolons, out, *EURO)
    assert back.exit_code == 0, back.output
    assert "2 logs: 1 analyzed, 1 up to date" in back.stdout
    assert _summary(out, "euro")["input"]["first"] == "2024-03-04T13:00:00Z"

    # Stopped again, and then the same command resumes: the log redone is up to date, the
    # log not redone yet is not skipped.
    with monkeypatch.context() as patch:
        _stop_after(patch, 1)
        assert _batch(run, semicolons, out, *perth).exit_code == 130
    same = _batch(run, semicolons, out, *perth)
    assert same.exit_code == 0, same.output
    assert "2 logs: 1 analyzed, 1 up to date" in same.stdout
    assert _summary(out, "other")["input"]["first"] == "2024-03-03T22:00:00Z"
    assert "2 logs: 0 analyzed, 2 up to date" in _batch(run, semicolons, out, *perth).stdout


def test_a_stopped_first_run_resumes_and_knows_its_read_options(
    run, semicolons, tmp_path, monkeypatch
):
    _local_times(CLEAN[:300]).to_csv(semicolons / "other.csv", sep=";", decimal=",", index=False)
    same, other = tmp_path / "same", tmp_path / "other"
    for out in (same, other):
        with monkeypatch.context() as patch:
            _stop_after(patch, 1)
            assert _batch(run, semicolons, out, *EURO).exit_code == 130
        assert not (out / "fleet").exists()  # no fleet summary records the options yet
        assert _summary(out, "euro")["input"]["first"] == "2024-03-04T13:00:00Z"
    resumed = _batch(run, semicolons, same, *EURO)
    assert "2 logs: 1 analyzed, 1 up to date" in resumed.stdout  # the same options: resumed
    assert "differ from the last run" not in resumed.stdout
    result = _batch(run, semicolons, other, "--delimiter", ";", "--decimal", ",")
    assert "2 logs: 2 analyzed, 0 up to date" in result.stdout
    assert _summary(other, "euro")["input"]["first"] == "2024-03-04T06:00:00Z"


def test_a_log_that_errors_in_a_changed_run_keeps_its_old_set(run, tmp_path):
    """Nothing of it written now: its earlier outputs stand, a whole set that says how it
    was made, and the fleet tables leave it out."""
    logs = tmp_path / "logs"
    logs.mkdir()
    wide_log(logs / "nospeed.csv", n=30)
    (logs / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    out = tmp_path / "out"
    assert _batch(run, logs, out, "-q").exit_code == 0
    before = (out / "nospeed.summary.json").read_bytes()
    # On oil sand a log without a speed channel needs --ground-mode: an error for it.
    result = _batch(run, logs, out, "--ground", "oilsand", "--units", "kpa")
    assert result.exit_code == 1, result.output
    assert "the read options (--units) differ" in result.stdout
    no_speed = f"Error: {logs / 'nospeed.csv'}: the log has no ground-speed channel"
    assert no_speed in result.stderr
    assert (out / "nospeed.summary.json").read_bytes() == before
    assert _summary(out, "nospeed")["parameters"]["ground"] == "rigid"
    assert _summary(out, "cycle")["parameters"]["ground"] == "oilsand"
    rows = {r["log"]: r for r in pd.read_csv(out / "fleet" / "logs.csv").to_dict("records")}
    assert rows["nospeed.csv"]["status"] == "error"


# -- workbooks and discovery -----------------------------------------------------------------


def _sheet(frame: pd.DataFrame) -> list[list]:
    """A frame as sheet rows, header first, its times as Excel dates."""
    rows = [list(frame.columns)]
    for values in frame.itertuples(index=False):
        values = list(values)
        values[0] = dt.datetime.fromisoformat(values[0].rstrip("Z"))
        rows.append(values)
    return rows


def test_a_workbook_in_a_batch_folder_is_analyzed_as_analyze_does(run, tmp_path):
    logs = tmp_path / "logs"
    (logs / "site").mkdir(parents=True)
    book = logs / "site" / "Book.XLSX"
    write_xlsx(book, {"Day 1": _sheet(CLEAN[:600]), "Day 2": _sheet(CLEAN[600:])})
    (logs / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    found, _ = fleet.discover([str(logs)], tmp_path / "out")
    assert [f.log for f in found] == ["cycle.csv", "site/Book.XLSX"]
    out, alone = tmp_path / "out", tmp_path / "alone"
    args = ("--seconds", "csv", "--timezone", "UTC")
    result = _batch(run, logs, out, *args)
    assert result.exit_code == 0, result.output
    assert "2 logs: 2 analyzed, 0 up to date, 0 not analyzed" in result.stdout
    summary = _summary(out / "site", "Book")
    assert (summary["input"]["format"], summary["quality"]["seconds"]) == ("xlsx", 1000)
    assert run("analyze", book, "--out", alone, "-q", *args).exit_code == 0
    seconds = pd.read_csv(out / "site" / "Book.seconds.csv")
    pd.testing.assert_frame_equal(seconds, pd.read_csv(alone / "Book.seconds.csv"))
    pd.testing.assert_frame_equal(seconds, pd.read_csv(out / "cycle.seconds.csv"))
    logs_csv = pd.read_csv(out / "fleet" / "logs.csv")
    assert logs_csv.set_index("log").loc["site/Book.XLSX", "format"] == "xlsx"

    one = _batch(run, logs, out, *args, "--sheet", "Day 2")
    assert "the read options (--sheet) differ" in one.stdout
    assert _summary(out / "site", "Book")["quality"]["seconds"] == 400


def test_discovery_never_takes_outputs_of_haulcli_for_logs(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    old = logs / "old_run"  # an earlier batch's --out, inside the folder now batched
    result = _batch(run, logs, old, "-q", "--seconds", "csv", "--report")
    assert result.exit_code == 0, result.output
    written = {p.name for p in old.rglob("*") if p.is_file()}
    assert {"cycle.seconds.csv", "cycle.envelopes.parquet", "logs.csv", "part-0.parquet"} <= (
        written
    )
    found, _ = fleet.discover([str(logs)], tmp_path / "new")
    assert [f.log for f in found] == ["cycle.csv"]
    found, _ = fleet.discover([str(logs / "**" / "*.*")], tmp_path / "new")
    assert [f.log for f in found] == ["cycle.csv"]
    with pytest.raises(HaulError, match=r"no .csv, .parquet or Excel \(.xlsx, .xls"):
        fleet.discover([str(old / "fleet")], tmp_path / "new")


def test_a_folder_gives_every_kind_the_readers_open_but_lock_files_and_simulations(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("a.csv", "b.parq", "c.xlsm", "d.ods", "~$c.xlsm", "simulate.timeseries.csv",
                 "simulate.summary.json", "sweep_speed.csv", "sweep_speed.json",
                 "sweep_T01.csv", ".hidden.csv", "notes.txt"):  # fmt: skip
        (logs / name).write_bytes(b"x")
    expected = ["a.csv", "b.parq", "c.xlsm", "d.ods", "sweep_T01.csv"]
    found, _ = fleet.discover([str(logs)], tmp_path / "out")
    assert sorted(f.log for f in found) == expected
    assert [Path(p).name for p in find_logs([str(logs)])] == expected
    for name in expected:
        (logs / name).unlink()
    result = run("analyze", logs, "--out", tmp_path / "out")
    assert result.exit_code == 2, result.output  # found before any work
    assert "no .csv, .parquet or Excel (.xlsx, .xls, .ods ...) logs in this folder" in (
        result.stderr
    )


# -- usage errors ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--timezone", "Mars/Base"), "--timezone 'Mars/Base': not a time zone name"),
        (("--time-format", "daily"), "--time-format 'daily': expected a strftime format"),
        (("--delimiter", "x"), "--delimiter 'x': expected one of ',', ';', '|' or tab"),
        (("--max-bad-fraction", "2"), "Invalid value for '--max-bad-fraction'"),
        (("--resample", "median"), "Invalid value for '--resample'"),
        (("--decimal", ";"), "Invalid value for '--decimal'"),
    ],
)
def test_bad_read_options_exit_2_as_in_analyze(run, semicolons, tmp_path, args, message):
    out = tmp_path / "out"
    result = _batch(run, semicolons, out, *args)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert not out.exists()
    alone = run("analyze", semicolons / "euro.csv", "--out", out, *args)
    assert alone.exit_code == 2 and message in alone.stderr


READ_FLAGS = ("--max-bad-fraction", "--timezone", "--time-format", "--dayfirst", "--monthfirst",
              "--resample", "--delimiter", "--decimal", "--sheet")  # fmt: skip


def test_batch_help_lists_the_read_options_of_analyze(run):
    batch_help, analyze_help = run("batch", "--help").stdout, run("analyze", "--help").stdout
    for flag in READ_FLAGS:
        assert flag in batch_help and flag in analyze_help, flag
    assert "IANA zone of times written without one" in batch_help
