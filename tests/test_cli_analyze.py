"""analyze, check and sample through the CLI: exit codes, messages, outputs."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES, wide_log

import haulcli.profiles

FAULTS = [
    (102, "missing-sample"),
    (103, "missing-sample"),
    (216, "non-positive"),
    (218, "non-positive"),
    (330, "implausible"),
    (444, "text-in-number"),
    (560, "duplicate-time"),
    (674, "time-backwards"),
    (787, "gap"),
    (973, "truncated-line"),
]


def test_analyze_sample_writes_its_outputs(analyzed_sample):
    tmp_path, result = analyzed_sample
    names = sorted(p.name for p in tmp_path.iterdir())
    # The per-second table, events, haul cycles, fatigue (damage and rainflow), the
    # envelopes figures are drawn from and the summary.
    assert names == [
        "cycle.cycles.csv",
        "cycle.cycles.parquet",
        "cycle.damage.parquet",
        "cycle.envelopes.parquet",
        "cycle.events.csv",
        "cycle.rainflow.parquet",
        "cycle.seconds.parquet",
        "cycle.summary.json",
    ]
    for text in ("min stroke", "bottoming", "RR", "1000 seconds, 0 gaps"):
        assert text in result.stdout
    summary = json.loads((tmp_path / "cycle.summary.json").read_text())
    assert summary["positions"]["RR"]["bottoming_events"] == 1
    assert summary["parameters"]["truck"] == "cat-797b"
    events = pd.read_csv(tmp_path / "cycle.events.csv")
    assert events.position.tolist() == ["RR"] and events.min_stroke_m[0] < 0.025


def test_analyze_every_sample_in_both_grounds(run, tmp_path):
    for ground in ("rigid", "oilsand"):
        for sample in ("cycle.csv", "cycle_parquet.parquet", "cycle_long.csv"):
            result = run(
                "analyze",
                SAMPLES / sample,
                "--out",
                tmp_path / ground,
                "--ground",
                ground,
                "--quiet",
            )
            assert result.exit_code == 0, result.output
            assert result.output == ""


def test_json_prints_the_summary(run, tmp_path):
    result = run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path, "--json")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    assert list(data) == [
        "schema_version",
        "input",
        "parameters",
        "quality",
        "positions",
        "events",
        "cycles",
        "fatigue",
        "problems",
        "outputs",
    ]


def test_report_embeds_the_figure(run, tmp_path):
    log = tmp_path / "truck.0412.csv"
    log.write_text((SAMPLES / "cycle.csv").read_text())
    result = run("analyze", log, "--out", tmp_path / "o", "--plot", "--report", "-q")
    assert result.exit_code == 0, result.output
    text = (tmp_path / "o" / "truck.0412.report.md").read_text()
    assert "![stroke and pressure over time](truck.0412.png)" in text
    assert "| RR | 0.0236 |" in text and "## Bottoming-out events" in text
    assert (tmp_path / "o" / "truck.0412.png").exists()


def test_csv_format_and_plot(run, tmp_path):
    result = run(
        "analyze", SAMPLES / "cycle.csv", "--out", tmp_path, "--format", "csv", "--plot", "-q"
    )
    assert result.exit_code == 0, result.output
    assert (tmp_path / "cycle.seconds.csv").exists()
    assert (tmp_path / "cycle.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_check_lists_every_injected_fault_and_nothing_else(run):
    result = run("check", SAMPLES / "cycle_faulty.csv", "--json")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    found = [(p["row"], p["kind"]) for p in data["problems"]]
    assert sorted(found) == FAULTS
    # A text cell (ERR) costs only its sample, a clock step back only its line: warnings.
    assert data["quality"]["errors"] == 0 and data["quality"]["warnings"] == 10
    kinds = {p["kind"]: p["severity"] for p in data["problems"]}
    assert kinds["text-in-number"] == "warning" and kinds["time-backwards"] == "warning"
    result = run("check", SAMPLES / "cycle_faulty.csv", "--json", "--strict")
    assert result.exit_code == 1 and json.loads(result.stdout)["quality"]["errors"] == 10


def test_check_table_and_clean_logs(run):
    result = run("check", SAMPLES / "cycle_faulty.csv")
    assert result.exit_code == 0
    assert "text-in-number" in result.stderr and "ERR" in result.stderr
    assert run("check", SAMPLES / "cycle_faulty.csv", "--strict").exit_code == 1
    result = run("check", SAMPLES / "cycle.csv", SAMPLES / "cycle_long.csv")
    assert result.exit_code == 0 and "0 errors, 0 warnings" in result.stdout


def test_analyze_faulty_stops_with_the_report(run, tmp_path):
    result = run("analyze", SAMPLES / "cycle_faulty.csv", "--out", tmp_path / "warned", "-q")
    assert result.exit_code == 0  # every fault costs its sample or line: warnings
    strict = tmp_path / "strict"
    result = run("analyze", SAMPLES / "cycle_faulty.csv", "--out", strict, "--strict")
    assert result.exit_code == 1
    assert "the data stopped the analysis (10 errors)" in result.stderr
    assert "Traceback" not in result.output
    assert [p.name for p in strict.iterdir()] == ["cycle_faulty.summary.json"]


def test_one_bad_file_does_not_stop_the_batch(run, tmp_path):
    (tmp_path / "broken.csv").write_text("")
    result = run(
        "analyze", tmp_path / "broken.csv", SAMPLES / "cycle.csv", "--out", tmp_path / "o", "-q"
    )
    assert result.exit_code == 1
    assert "the file is empty" in result.stderr
    assert (tmp_path / "o" / "cycle.seconds.parquet").exists()
    assert not [p for p in (tmp_path / "o").iterdir() if p.name.startswith(".")]
    result = run("analyze", tmp_path / "broken.csv", SAMPLES / "cycle.csv", "--out", tmp_path / "o")
    assert "2 logs" in result.stdout and "failed" in result.stdout


def test_folder_of_logs_and_stem_collisions(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    for i in range(2):
        wide_log(logs / f"truck{i}.csv")
    result = run("analyze", logs, "--out", tmp_path / "o", "-q")
    assert result.exit_code == 0, result.output
    assert len(list((tmp_path / "o").glob("*.summary.json"))) == 2
    result = run(
        "analyze",
        SAMPLES / "cycle.csv",
        tmp_path / "logs" / "truck0.csv",
        SAMPLES / "cycle.csv",
        "--out",
        tmp_path / "p",
    )
    assert result.exit_code == 2 and "would write the same outputs (cycle.*)" in result.stderr


def test_strict_turns_warnings_into_errors(run, tmp_path):
    log = wide_log(tmp_path / "gap.csv", n=8, time=[0, 1, 2, 3, 10, 11, 12, 13])
    assert run("analyze", log, "--out", tmp_path / "a", "-q").exit_code == 0
    result = run("analyze", log, "--out", tmp_path / "b", "--strict")
    assert result.exit_code == 1 and "gap" in result.stderr


def test_stdin(run, tmp_path):
    text = (SAMPLES / "cycle.csv").read_text()
    result = run("analyze", "-", "--out", tmp_path, "-q", input=text)
    assert result.exit_code == 0, result.output
    assert (tmp_path / "stdin.seconds.parquet").exists()


def test_bad_inputs_each_get_one_clear_message(run, tmp_path):
    psi = np.r_[np.full(60, 420.0), np.full(40, 2500.0)]
    wide_log(tmp_path / "psi.csv", [psi] * 4, n=100)
    pd.DataFrame({"time": [0, 1], "LF": [1, 2], "RF": [1, 2], "LR": [1, 2]}).to_csv(
        tmp_path / "missing.csv", index=False
    )
    wide_log(tmp_path / "text.csv", [9000.0, 9000.0, ["15000", "ERR", "15000"], 15000.0], n=3)
    data = (SAMPLES / "cycle_parquet.parquet").read_bytes()
    (tmp_path / "cut.parquet").write_bytes(data[:-200])
    # A byte of a column's name in the footer that is not UTF-8 (pyarrow raises
    # UnicodeDecodeError reading the column paths; found by make fuzz).
    at = data.index(b"Payload")
    (tmp_path / "name.parquet").write_bytes(data[:at] + b"\xff" + data[at + 1 :])
    (tmp_path / "empty.csv").write_text("")
    expected = {
        "psi.csv": "it looks like psi: pass --units psi",
        "missing.csv": "no RR column: the log is analysed without RR",
        "cut.parquet": "not a readable Parquet file: its end (the footer every Parquet file "
        "closes with) is missing: the file was cut short",
        "name.parquet": "not a readable Parquet file: a column name or value is not valid text",
        "empty.csv": "the file is empty",
    }
    for name, message in expected.items():
        result = run("analyze", tmp_path / name, "--out", tmp_path / "out")
        assert result.exit_code == 1, (name, result.output)
        assert message in " ".join(result.stderr.split()), (name, result.stderr)
        assert "Traceback" not in result.output
        assert "magic" not in result.stderr and "utf-8" not in result.stderr  # pyarrow's words
    # One text cell of three costs only its sample: a warning, and the log is analyzed.
    result = run("analyze", tmp_path / "text.csv", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "text in a numeric cell (dropped)" in result.stderr and "ERR" in result.stderr


def test_usage_errors_exit_2(run, tmp_path):
    cases = [
        (["--format", "xlsx"], "'xlsx' is not one of 'parquet', 'csv', 'none'"),
        (["--truck", "cat-999"], "unknown truck profile 'cat-999'"),
        (["--ground", "clay"], "'clay' is not one of 'rigid', 'oilsand'"),
        (["--map", "LR"], "expected CHANNEL=COLUMN"),
        (["--seconds", "csv", "--format", "parquet"], "give one (--format is the older name"),
    ]
    for args, message in cases:
        result = run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path, *args)
        assert result.exit_code == 2, (args, result.output)
        assert message in result.stderr, (args, result.stderr)
    log = wide_log(tmp_path / "nospeed.csv")
    result = run("analyze", log, "--out", tmp_path, "--ground", "oilsand")
    assert result.exit_code == 1 and "--ground-mode" in result.stderr  # this log: exit 1


def test_sample_is_reproducible_and_checks_clean(run, tmp_path):
    for name in ("a.csv", "b.csv"):
        assert (
            run("sample", "--cycles", "2", "--seed", "3", "--out", tmp_path / name).exit_code == 0
        )
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    frame = pd.read_csv(tmp_path / "a.csv")
    assert frame.Cycle.max() == 2 and (frame["Ground Speed"] >= 0).all()
    loaded = frame["Left Rear Suspension Cylinder"][frame.Payload > 300]
    # Loaded at about 335 t, a little to the left: the left rear strut near 19-20 MPa
    # (18.6 MPa at the nominal payload centred; docs/model.md, the empty truck).
    assert 18000 < loaded.median() < 21000
    assert run("check", tmp_path / "a.csv").exit_code == 0


def test_sample_options(run, tmp_path):
    result = run("sample", "--out", tmp_path / "x.parquet", "--fault", "gap")
    assert result.exit_code == 2 and "CSV logs only" in result.stderr
    result = run("sample", "--out", tmp_path / "x.csv", "--fault", "meteor")
    assert result.exit_code == 2 and "'meteor' is not one of" in result.stderr
    result = run("sample", "--out", tmp_path / "s.parquet", "--duration", "5000")
    assert result.exit_code == 0 and "5000 rows" in result.stdout


def _analyze_with_profile(run, tmp_path, *replacements) -> dict:
    """Analyze the sample cycle with the default profile edited by text replacements."""
    text = (
        Path(haulcli.profiles.__file__).parent / "data" / "trucks" / "cat-797b.toml"
    ).read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    profile = tmp_path / "mine.toml"
    profile.write_text(text)
    result = run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path, "--truck", profile, "--json")
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_own_truck_profile(run, tmp_path):
    data = _analyze_with_profile(
        run,
        tmp_path,
        ('name = "cat-797b"', 'name = "pit-7"'),
        ("bottoming_threshold_m = 0.025", "bottoming_threshold_m = 0.032"),
    )
    assert data["parameters"]["truck"] == "pit-7"
    assert data["parameters"]["bottoming_threshold_m"] == 0.032
    assert data["positions"]["LR"]["bottoming_seconds"] > 0  # LR dips under 0.032 m
    assert data["positions"]["LR"]["topping_out_seconds"] == 0  # never at full extension


def test_topping_out_with_a_full_extension_stroke(run, tmp_path):
    data = _analyze_with_profile(
        run,
        tmp_path,
        ("full_extension_stroke_m = 0.321 # estimate, as above", "full_extension_stroke_m = 0.07"),
        ("empty_pressure_kpa = 5706.0     #", "empty_pressure_kpa = 6000.0     #"),
        ("empty_pressure_kpa = 5706.0\n", "empty_pressure_kpa = 6000.0\n"),
        ("full_extension_stroke_m = 0.321\n", "full_extension_stroke_m = 0.07\n"),
        ("full_extension_stroke_m = 0.712 # estimate, as above", ""),
        ("full_extension_stroke_m = 0.712\n", ""),
    )
    positions = data["positions"]
    # Empty, the rear struts stand near 5650-5770 kPa: about 0.072 m of stroke, and the
    # strut is fully extended at 0.07 m (below 5933 kPa): capped and counted.
    assert positions["LR"]["topping_out_seconds"] > 0
    assert "topping_out_seconds" not in positions["LF"]  # no full extension given
    assert data["quality"]["problems"]["below-extension"] == sum(
        positions[p]["topping_out_seconds"] for p in ("LR", "RR")
    )
    warned = [p for p in data["problems"] if p["kind"] == "below-extension"]
    assert [p["column"] for p in warned] == [
        "Left Rear Suspension Cylinder",
        "Right Rear Suspension Cylinder",
    ]
    assert "where the strut rests on its extension stop" in warned[0]["message"]


@pytest.mark.parametrize("command", ["analyze", "check"])
def test_quiet_prints_only_the_errors(run, tmp_path, command):
    """--quiet: "nothing but errors". A log with an error and warnings lists the error
    alone; a log with warnings only says nothing."""
    psi = np.r_[np.full(60, 420.0), np.full(40, 2500.0)]
    blanks = psi.copy()
    blanks[[3, 7]] = np.nan  # two warnings (a blank pressure)
    wide_log(tmp_path / "psi.csv", [blanks, psi, psi, psi], n=100)
    out = ["--out", tmp_path / "out"] if command == "analyze" else []
    result = run(command, tmp_path / "psi.csv", *out, "-q")
    assert result.exit_code == 1, result.output
    assert "unit" in result.stderr and "it looks like psi" in result.stderr
    assert "missing-sample" not in result.stderr and "warning" not in result.stderr
    assert result.stdout == ""
    loud = run(command, tmp_path / "psi.csv", *out)
    assert "missing-sample" in loud.stderr
    blank = blanks.copy()
    blank[blank == 420.0] = 9000.0
    wide_log(tmp_path / "ok.csv", [blank, 9000.0, 15000.0, 15000.0], n=100)
    result = run(command, tmp_path / "ok.csv", *out, "-q")
    assert result.exit_code == 0, result.output
    assert result.stdout == "" and result.stderr == ""


def _edited_cycle(path: Path, edit) -> Path:
    lines = (SAMPLES / "cycle.csv").read_text().splitlines()
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


def _negative(lines):
    for i in range(100, 200):  # 100 negative LF samples
        cells = lines[i].split(",")
        cells[2] = "-5"
        lines[i] = ",".join(cells)
    return lines


def test_alike_warnings_are_one_line_with_their_count_rows_and_an_example(run, tmp_path):
    """100 negative samples were 50 two-line warnings and a note; a 120 s clock step,
    119 lines of time-backwards (and its one repeat): one line each now, saying how many,
    where they start and end and one value."""
    result = run("check", _edited_cycle(tmp_path / "neg.csv", _negative))
    said = " ".join(result.output.split())
    assert said.count("warning non-positive") == 1
    assert (
        "non-positive, Left Front Suspension Cylinder: a zero or negative pressure: 100 "
        "times, the first 50 in rows 101 to 150; e.g. value -5.0 at row 101" in said
    )
    assert "problems listed" not in said  # the line counts them all
    step = run("check", _edited_cycle(tmp_path / "step.csv", lambda x: x[:300] + x[180:]))
    said = " ".join(step.output.split())
    assert said.count("warning time-backwards") == 1 and "119 times" in said
    assert "e.g. value -119 s at row 301" in said
    # a repeated time is written as every output writes times
    assert "value 2024-03-04T06:04:58Z" in said and "+00:00" not in said


def test_counts_are_written_with_their_plurals():
    from haulcli.cli._report import quality_line

    summary = {"quality": {"seconds": 1, "gaps": 1, "dropped_samples": {"LF": 1}}}
    summary["quality"] |= {"errors": 1, "warnings": 1, "problems": {"gap": 1}}
    assert quality_line(summary).startswith("1 second, 1 gap, 1 sample dropped; 1 error,")


def test_payload_t_has_one_meaning_in_every_file(run, tmp_path):
    """Seen: ``payload_t`` was the on-board channel in events.csv (330.2), the struts'
    payload in cycles.csv (334.85) and a sum of loads in fleet/logs.csv (1316.1). Now the
    event's is ``onboard_payload_t``, the log's Payload column at the event's start."""
    assert (
        run(
            "analyze", SAMPLES / "cycle.csv", "--out", tmp_path, "-q", "--seconds", "none"
        ).exit_code
        == 0
    )
    events = pd.read_csv(tmp_path / "cycle.events.csv")
    assert "payload_t" not in events.columns and "onboard_payload_t" in events.columns
    log = pd.read_csv(SAMPLES / "cycle.csv")
    at = log["ReadTime"] == events["start"][0]
    assert events["onboard_payload_t"][0] == float(log.loc[at, "Payload"].iloc[0])
    cycles = pd.read_csv(tmp_path / "cycle.cycles.csv")
    assert {"payload_t", "onboard_payload_t"} <= set(cycles.columns)  # a load's two figures
    summary = json.loads((tmp_path / "cycle.summary.json").read_text())
    assert "onboard_payload_t" in summary["events"]["worst"][0]


@pytest.mark.parametrize(
    ("sample", "counted"),
    [("cycle.csv", "the log runs newest first (1000 rows"),
     ("cycle_long.csv", "the long log runs newest first (7000 samples")],
)  # fmt: skip
def test_a_newest_first_export_is_analyzed_as_the_same_log(run, tmp_path, sample, counted):
    """The sample log (wide, and long: a row a field a second) written newest first
    gives the loads the sample gives, and says it was sorted (one warning, how many
    rows), exit 0."""
    lines = (SAMPLES / sample).read_text(encoding="utf-8").splitlines()
    newest = tmp_path / "newest.csv"
    newest.write_text("\n".join([lines[0], *lines[:0:-1]]) + "\n", encoding="utf-8")
    forward = run("analyze", SAMPLES / sample, "--out", tmp_path / "f", "--json")
    result = run("analyze", newest, "--out", tmp_path / "n", "--json")
    assert result.exit_code == 0, result.output
    got, want = json.loads(result.stdout), json.loads(forward.stdout)
    (said,) = [p for p in got["problems"] if p["kind"] == "newest-first"]
    assert said["severity"] == "warning" and counted in said["message"]
    assert got["quality"]["status"] == "ok"
    assert got["cycles"] == want["cycles"] and got["positions"] == want["positions"]
