"""Issue 23, what a new user met in a first hour, each as the user met it: "Commands"
(simulate, sample, calibrate-ground, compare, check and validate-model) and "Help and
terminal output" (help, the terminal at 80 columns, the CSVs' numbers and times, the
outputs' documentation)."""

import csv
import dataclasses
import json
import re
import shutil
import zipfile

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, wide_log
from rich.console import Console
from typer.main import get_command
from typer.testing import CliRunner

from haulcli.cli import app
from haulcli.contract import (
    CYCLE_COLUMNS,
    LOCAL_CYCLE_COLUMNS,
    csv_digits,
    csv_significant,
    local_time,
)
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.models import dynamics
from haulcli.pipeline import Options
from haulcli.pipeline import simulation as sim
from haulcli.profiles import POSITIONS, load_ground, load_truck
from haulcli.reports.comparison import compare
from haulcli.synth import cycles as synth

TRUCK = load_truck()
CYCLE = SAMPLES / "cycle.csv"
PNG = b"\x89PNG"


# -- simulate ----------------------------------------------------------------------------


def test_simulate_at_takes_seconds_after_the_first_sample_of_a_timestamped_log(run):
    result = run(
        "simulate", "--log", CYCLE, "--at", "226", "--position", "LR", "--bump", "0.05", "--json"
    )
    assert result.exit_code == 0, result.output
    parameters = json.loads(result.stdout)["parameters"]
    frame = pd.read_csv(CYCLE)
    assert frame.ReadTime[226] == "2024-03-04T06:03:46Z" == parameters["at"]
    pressure = frame["Left Rear Suspension Cylinder"][226]
    assert parameters["pressure_kpa"] == pressure
    assert parameters["force_kn"] == pytest.approx(pressure * 0.1029)
    # ISO 8601 still works, and anything else says both forms.
    iso = run(
        "simulate", "--log", CYCLE, "--at", "2024-03-04T06:03:46Z", "--bump", "0.05", "--json"
    )
    assert json.loads(iso.stdout)["parameters"]["force_kn"] == parameters["force_kn"]
    wrong = run("simulate", "--log", CYCLE, "--at", "noon", "--bump", "0.05")
    assert wrong.exit_code == 2
    assert wrong.stderr.startswith(
        "Error: --at 'noon': expected an ISO 8601 time such as 2024-03-04T06:05:00Z, or "
        "seconds after the log's first sample such as 226"
    )


def test_the_available_stroke_never_goes_below_zero_the_strut_meets_its_stop(run, tmp_path):
    # The thesis's linear strut passes its stop on a 0.2 m bump (-0.0023 m of stroke).
    setup = sim.setup(TRUCK, "LR", 2080.0)
    road = sim.bump_road(0.2)
    linear = dynamics.simulate(setup.model, road.elevation, road.duration)
    assert (setup.reference_stroke - linear.strut_travel).min() < -0.002
    outcome = sim.run(setup, road)
    peaks = outcome.peaks
    assert outcome.table.stroke_m.min() == 0.0 == peaks["min_stroke_m"]
    assert peaks["reaches_stop"] is True and 0.6 < peaks["reaches_stop_at_s"] < 0.7
    assert peaks["peak_stop_force_kn"] > 100.0 and peaks["peak_stop_impulse_kn_s"] > 0.0
    # On the stop the two masses move as one: no travel beyond it, and the stop pushes.
    on = outcome.stop_force > 0
    assert on.any() and np.allclose(outcome.table.stroke_m[on], 0.0, atol=1e-9)
    assert outcome.table.strut_travel_m.max() <= setup.reference_stroke + 1e-9
    # Up to the first contact the run is the linear one.
    before = outcome.table.time_s < peaks["reaches_stop_at_s"]
    np.testing.assert_allclose(
        outcome.table.strut_travel_m[before], linear.strut_travel[before], atol=1e-9
    )
    # A bump that does not reach the stop is the linear model's, to the solver's rounding.
    small = sim.run(setup, sim.bump_road(0.1))
    assert small.peaks["reaches_stop"] is False and small.peaks["peak_stop_force_kn"] == 0.0
    result = run("simulate", "--load", "1g", "--bump", "0.2")
    assert result.exit_code == 0, result.output
    assert "min_stroke_m                  │ 0 " in result.stdout
    assert "the strut meets its stop at 0.651 s: no stroke left" in result.stdout


def test_the_title_says_which_force_is_the_struts_and_which_each_tires(run):
    result = run("simulate", "--load", "1g", "--bump", "0.1")
    assert result.exit_code == 0, result.output
    title = " ".join(" ".join(result.stdout.split("┏")[0].split()).split())
    assert title == (
        "LR strut carrying 2080 kN (2 tires at 1040 kN each); bump 0.1 m at 0.5 s over 0.25 s"
    )
    sweep = run("simulate", "--load", "1g", "--sweep", "bump=0.01:0.03:0.01")
    assert "LR strut carrying 2080 kN (2 tires at 1040 kN each): sweep of bump height" in (
        " ".join(sweep.stdout.split())
    )
    assert "per tire" in sweep.stdout


def test_simulate_writes_nothing_without_out(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for args in (["--bump", "0.1"], ["--sweep", "bump=0.01:0.03:0.01"]):
        result = run("simulate", "--load", "1g", *args)
        assert result.exit_code == 0, result.output
        assert "peak" in result.stdout and "wrote" not in result.stdout
        assert "--out FOLDER writes" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_simulate_out_is_one_set_of_outputs_with_the_sweeps_figure(run, tmp_path):
    out = tmp_path / "run"
    result = run("simulate", "--load", "1g", "--bump", "0.1", "--out", out)
    assert result.exit_code == 0, result.output
    names = ["simulate.png", "simulate.summary.json", "simulate.timeseries.csv"]
    assert sorted(p.name for p in out.iterdir()) == names
    assert (out / "simulate.png").read_bytes()[:4] == PNG
    assert f"wrote {out / 'simulate.timeseries.csv'}" in " ".join(result.stdout.split())
    sweep = run("simulate", "--load", "1g", "--sweep", "bump=0.01:0.05:0.02", "--out", out)
    assert sweep.exit_code == 0, sweep.output
    assert (out / "sweep_bump.png").read_bytes()[:4] == PNG
    assert (out / "sweep_bump.csv").is_file() and (out / "sweep_bump.json").is_file()
    # All or none: a folder where the figure goes stops the set, the old files stay.
    before = (out / "simulate.timeseries.csv").read_bytes()
    (out / "simulate.png").unlink()
    (out / "simulate.png").mkdir()
    again = run("simulate", "--load", "1.1g", "--bump", "0.1", "--out", out)
    assert again.exit_code == 1
    assert (
        again.stderr == f"Error: --out {out}: cannot write there (Is a directory: simulate.png)\n"
    )
    assert (out / "simulate.timeseries.csv").read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_an_unwritable_simulate_out_is_one_line_and_exit_2(run, tmp_path):
    (tmp_path / "file").write_text("x", encoding="utf-8")
    result = run("simulate", "--load", "1g", "--bump", "0.1", "--out", tmp_path / "file" / "x")
    assert result.exit_code == 2  # found before any work, as in every command
    assert result.stderr.startswith(f"Error: --out {tmp_path / 'file' / 'x'}: cannot write there")
    assert "internal error" not in result.stderr and len(result.stderr.splitlines()) <= 2


def test_the_stop_is_exact_in_the_model_itself():
    # The free model, then contact, then free again: the stop's force is never negative
    # and the travel never passes the stop, for bumps, a pothole and a step.
    setup = sim.setup(TRUCK, "LR", 2080.0)
    stop = setup.reference_stroke
    for road in (sim.bump_road(0.5), sim.bump_road(-0.3), sim.step_road(0.3)):
        r = dynamics.simulate(setup.model, road.elevation, 3.0, stop_travel=stop)
        assert r.strut_travel.max() <= stop + 1e-9
        assert r.stop_force.min() >= 0.0 and r.at_stop.any() and len(r.impacts) >= 1
        assert all(j > 0 for _, j in r.impacts)


# -- sample ------------------------------------------------------------------------------


def test_sample_writes_a_real_xlsx_workbook_that_reads_as_its_csv(run, tmp_path):
    book, text = tmp_path / "s.xlsx", tmp_path / "s.csv"
    result = run("sample", "--out", book, "--cycles", "1")
    assert result.exit_code == 0, result.output
    assert zipfile.is_zipfile(book)
    with zipfile.ZipFile(book) as z:
        assert "xl/worksheets/sheet1.xml" in z.namelist()
    assert run("sample", "--out", text, "--cycles", "1").exit_code == 0
    checked = run("check", book, "--json")
    assert checked.exit_code == 0, checked.output
    summary = json.loads(checked.stdout)
    assert summary["input"]["format"] == "xlsx" and summary["quality"]["warnings"] == 0
    a = analyze_log(str(book), tmp_path / "a", TRUCK, Options(), ReadOptions(), "csv")
    b = analyze_log(str(text), tmp_path / "b", TRUCK, Options(), ReadOptions(), "csv")
    assert a.summary["positions"] == b.summary["positions"]
    assert compare(tmp_path / "a" / "s.seconds.csv", tmp_path / "b" / "s.seconds.csv").same
    # The same seed writes the same bytes; the long layout is a workbook too.
    again = tmp_path / "again.xlsx"
    run("sample", "--out", again, "--cycles", "1")
    assert again.read_bytes() == book.read_bytes()
    long = tmp_path / "long.xlsx"
    assert run("sample", "--out", long, "--layout", "long").exit_code == 0
    assert run("check", long).exit_code == 0


@pytest.mark.parametrize("name", ["s.xls", "s.ods", "s.json"])
def test_sample_refuses_a_suffix_it_cannot_write(run, tmp_path, name):
    result = run("sample", "--out", tmp_path / name)
    assert result.exit_code == 2
    assert "sample writes .csv, .parquet (.pq) or .xlsx logs" in result.stderr
    assert not (tmp_path / name).exists()


def test_sample_refuses_cycles_with_duration(run, tmp_path):
    result = run("sample", "--out", tmp_path / "s.csv", "--cycles", "2", "--duration", "100")
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: give --cycles or --duration, not both")
    assert not (tmp_path / "s.csv").exists()
    alone = run("sample", "--out", tmp_path / "s.csv", "--duration", "100")
    assert alone.exit_code == 0 and "100 rows" in alone.stdout


# -- calibrate-ground --------------------------------------------------------------------


def _measured(tmp_path, frame, noise: float, log: str = "cycle.csv"):
    """Rut depths at every 97th LR/RF second of an oil-sand per-second table, times a
    lognormal noise."""
    rows = frame[frame.position.isin(["LR", "RF"])].iloc[::97]
    rng = np.random.default_rng(3)
    depth = rows.rut_depth_m.to_numpy() * np.exp(noise * rng.standard_normal(len(rows)))
    path = tmp_path / "measured.csv"
    table = {"log": log, "time": rows.time, "position": rows.position, "rut_depth_m": depth}
    pd.DataFrame(table).to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def oilsand_seconds(tmp_path_factory):
    out = tmp_path_factory.mktemp("oilsand")
    options = Options("oilsand", ground_profile=load_ground())
    assert not analyze_log(str(CYCLE), out, TRUCK, options, ReadOptions(), "csv").failed
    return pd.read_csv(out / "cycle.seconds.csv")


def test_calibrate_ground_warns_of_a_fit_that_does_not_describe_the_measurements(
    run, tmp_path, oilsand_seconds
):
    measured = _measured(tmp_path, oilsand_seconds, noise=1.2)
    out = tmp_path / "g.toml"
    result = run("calibrate-ground", measured, "--log", CYCLE, "--out", out)
    assert result.exit_code == 0, result.output
    assert "Warning: the fit leaves an rms relative residual of 86% (above 25%)" in (
        " ".join(result.stderr.split())
    )
    assert out.is_file()
    report = json.loads(
        run("calibrate-ground", measured, "--log", CYCLE, "--out", out, "--json").stdout
    )
    assert report["warnings"] and report["rms_relative_residual"] > 0.8
    # A good fit says nothing.
    good = run(
        "calibrate-ground", _measured(tmp_path, oilsand_seconds, 0.01), "--log", CYCLE, "--out", out
    )
    assert good.exit_code == 0 and "Warning" not in good.stderr


def test_a_standard_error_comparable_to_the_value_warns():
    from haulcli.calibrate.ground import fit_warnings

    [warning] = fit_warnings({"maxwell_viscosity_mpa_s": (1000.0, 900.0)}, 0.05)
    assert warning.startswith("maxwell_viscosity_mpa_s 1000 has a standard error of 900 (90%")
    assert fit_warnings({"maxwell_viscosity_mpa_s": (1000.0, 20.0)}, 0.05) == []


def test_calibrate_ground_reads_logs_with_the_read_options_analyze_takes(
    run, tmp_path, oilsand_seconds
):
    # The sample cycle with headers no alias knows and its pressures in psi.
    frame = pd.read_csv(CYCLE)
    names = {
        "ReadTime": "Zeit",
        "Left Front Suspension Cylinder": "VL",
        "Right Front Suspension Cylinder": "VR",
        "Left Rear Suspension Cylinder": "HL",
        "Right Rear Suspension Cylinder": "HR",
    }
    pressures = list(names.values())[1:]
    frame = frame.rename(columns=names)
    frame[pressures] = frame[pressures] / 6.894757293168361
    log = tmp_path / "renamed.csv"
    frame.to_csv(log, index=False)
    measured = _measured(tmp_path, oilsand_seconds, 0.01, log="renamed.csv")
    out = tmp_path / "g.toml"
    bare = run("calibrate-ground", measured, "--log", log, "--out", out)
    assert bare.exit_code == 1 and "--map" in bare.stderr and "No such option" not in bare.stderr
    maps = ["--map", "time=Zeit", "--map", "LF=VL", "--map", "RF=VR", "--map", "LR=HL"]
    maps += ["--map", "RR=HR", "--units", "psi"]
    result = run("calibrate-ground", measured, "--log", log, "--out", out, *maps, "--json")
    assert result.exit_code == 0, result.output
    value = json.loads(result.stdout)["parameters"]["maxwell_viscosity_mpa_s"]["value"]
    assert value == pytest.approx(8000.0, rel=0.02)
    assert load_ground(str(out)).maxwell_viscosity_mpa_s == pytest.approx(value)
    helped = run("calibrate-ground", "--help")
    for option in ("--map", "--units", "--timezone", "--time-format", "--sheet", "--delimiter"):
        assert option in helped.stdout


# -- compare -----------------------------------------------------------------------------


@pytest.fixture
def two_outputs(run, tmp_path):
    for name in ("a", "b"):
        result = run("analyze", CYCLE, "--out", tmp_path / name, "--seconds", "csv", "-q")
        assert result.exit_code == 0, result.output
    return tmp_path / "a", tmp_path / "b"


def test_compare_compares_the_envelopes_and_their_metadata(run, two_outputs):
    a, b = two_outputs
    assert "cycle.envelopes.parquet" in compare(a, b).compared
    path = b / "cycle.envelopes.parquet"
    table = pq.read_table(path)
    frame = table.to_pandas()
    frame.loc[10, "stroke_m_min"] += 0.01
    meta = dict(table.schema.metadata)
    envelopes = json.loads(meta[b"haulcli.envelopes"])
    envelopes["bottoming_threshold_m"] = 0.03
    meta[b"haulcli.envelopes"] = json.dumps(envelopes).encode()
    changed = pa.Table.from_pandas(frame, preserve_index=False).replace_schema_metadata(meta)
    pq.write_table(changed, path)
    found = {d.what: d.detail for d in compare(a, b).differences}
    assert found["metadata.envelopes.bottoming_threshold_m"] == "expected 0.025, actual 0.03"
    assert found["column stroke_m_min"].startswith("1 of ")
    assert "largest 0.01 at row 11 (section=envelope" in found["column stroke_m_min"]
    result = run("compare", a, b)
    assert result.exit_code == 1 and "cycle.envelopes.parquet" in result.stdout


def test_compare_names_a_summary_tables_cells_by_column(tmp_path):
    columns = ["cycle", "partial", "payload_t", "policy"]
    rows = [[1, False, 330.2, "ok"], [2, False, 350.0, "ok"]]
    s1, s2 = tmp_path / "x.summary.json", tmp_path / "y.summary.json"
    s1.write_text(json.dumps({"cycles": {"columns": columns, "rows": rows}}), encoding="utf-8")
    rows[1][2], rows[1][3] = 390.5, "over_110"
    s2.write_text(json.dumps({"cycles": {"columns": columns, "rows": rows}}), encoding="utf-8")
    found = {d.what: d.detail for d in compare(s1, s2).differences}
    assert found == {
        "cycles.rows[1].payload_t": "expected 350.0, actual 390.5 (cycle=2)",
        "cycles.rows[1].policy": "expected 'ok', actual 'over_110' (cycle=2)",
    }
    # A list of items names the item a difference is in.
    s1.write_text(json.dumps({"worst": [{"position": "LR", "min": 0.02}]}), encoding="utf-8")
    s2.write_text(json.dumps({"worst": [{"position": "LR", "min": 0.03}]}), encoding="utf-8")
    [d] = compare(s1, s2).differences
    assert (d.what, d.detail) == ("worst[0].min", "expected 0.02, actual 0.03 (position=LR)")


def test_compare_reads_csv_cells_as_typed_values(tmp_path, two_outputs):
    a, b = two_outputs
    # A golden CSV rewritten by pandas: True for true, 3.0 for 3, the same values.
    for name in ("cycle.cycles.csv", "cycle.events.csv", "cycle.seconds.csv"):
        pd.read_csv(b / name).to_csv(b / name, index=False)
    assert "True" in (b / "cycle.cycles.csv").read_text(encoding="utf-8")
    comparison = compare(a, b)
    assert comparison.same, comparison.differences
    x, y = tmp_path / "x.events.csv", tmp_path / "y.events.csv"
    x.write_text(
        "flag,count,time,word\ntrue,1,2024-03-04T06:00:00Z,ok\nfalse,,2024-03-04T06:00:01Z,ok\n",
        encoding="utf-8",
    )
    y.write_text(
        "flag,count,time,word\nTrue,1.0,2024-03-04 06:00:00.000Z,ok\nFALSE,nan,"
        "2024-03-04T06:00:01.000+00:00,ok\n",
        encoding="utf-8",
    )
    assert compare(x, y).same
    y.write_text(
        "flag,count,time,word\nfalse,1,2024-03-04T06:00:00Z,Ok\nfalse,,2024-03-04T06:00:02Z,ok\n",
        encoding="utf-8",
    )
    found = {d.what: d.detail for d in compare(x, y).differences}
    assert found == {
        "column flag": "1 of 2 rows differ; first at row 1 (time=2024-03-04T06:00:00Z): "
        "expected 'true', actual 'false'",
        "column time": "1 of 2 rows differ; first at row 2 (time=2024-03-04T06:00:01Z): "
        "expected '2024-03-04T06:00:01Z', actual '2024-03-04T06:00:02Z'",
        "column word": "1 of 2 rows differ; first at row 1 (time=2024-03-04T06:00:00Z): "
        "expected 'ok', actual 'Ok'",
    }


# -- check -------------------------------------------------------------------------------


def test_check_prints_which_column_became_which_channel(run, tmp_path):
    result = run("check", CYCLE)
    assert result.exit_code == 0, result.output
    rows = {
        cells[0]: cells[1:]
        for line in result.stdout.splitlines()
        if (cells := [c.strip() for c in line.strip("│ \n").split("│")]) and len(cells) == 3
    }
    assert rows["time"] == ["ReadTime", "timestamp"]
    assert rows["LF"] == ["Left Front Suspension Cylinder", "kpa"]
    assert rows["RR"] == ["Right Rear Suspension Cylinder", "kpa"]
    assert rows["speed"] == ["Ground Speed", "km/h"]
    assert rows["payload"] == ["Payload", "t"]
    # A log without the optional channels says so; --quiet prints no mapping.
    log = wide_log(tmp_path / "log.csv", n=10)
    bare = run("check", log)
    assert "(none in this log)" in bare.stdout
    assert "channel" not in run("check", log, "--quiet").stdout


# -- validate-model ----------------------------------------------------------------------


def test_validate_model_draws_the_thesis_tables_beside_the_model(run, tmp_path):
    target = tmp_path / "validation.png"
    result = run("validate-model", "--plot", target)
    assert result.exit_code == 0, result.output
    assert target.read_bytes()[:4] == PNG and f"wrote {target}" in result.stdout
    svg = tmp_path / "validation.svg"
    assert run("validate-model", "--plot", svg, "--json").exit_code == 0
    assert svg.read_text(encoding="utf-8").lstrip().startswith("<?xml")
    wrong = run("validate-model", "--plot", tmp_path / "v.txt")
    assert wrong.exit_code == 2 and "writes .png, .svg, .pdf figures" in wrong.stderr
    (tmp_path / "file").write_text("x", encoding="utf-8")
    unwritable = run("validate-model", "--plot", tmp_path / "file" / "v.png")
    assert unwritable.exit_code == 2  # found before any work, as in every command
    assert unwritable.stderr == (
        f"Error: --plot {tmp_path / 'file' / 'v.png'}: cannot write it (Not a directory: file)\n"
    )


def test_the_validation_figure_reads_every_check(tmp_path):
    from haulcli.reports.figures import model_validation
    from haulcli.thesis import validation_checks

    checks = validation_checks()
    tires = [c for c in checks if c.table in ("3.1", "3.2")]
    assert tires and all(c.load_kn is not None and c.inflation_kpa for c in tires)
    bad = dataclasses.replace(checks[0], model=checks[0].thesis + 1.0)
    figure = model_validation([bad, *checks[1:]])
    strip = figure.axes[-1]
    assert (
        strip.get_title(loc="left")
        == f"every check: {len(checks) - 1} of {len(checks)} within tolerance"
    )


# -- help --------------------------------------------------------------------------------

#: The Python types typer shows where an option has no value hint of its own.
RAW_TYPES = re.compile(r"<(?:bool|str|int|float|path|file|dir|fault|list\[[^>]*\]|\w+ range)>")


def _commands() -> list[list[str]]:
    """Every command as the words that call it, the app itself first."""

    def walk(command, words):
        yield words
        for name, sub in getattr(command, "commands", {}).items():
            yield from walk(sub, [*words, name])

    return list(walk(get_command(app), []))


def _words(text: str) -> str:
    """Help text without its boxes and line breaks."""
    return " ".join(text.replace("│", " ").split())


def _help_at_80(*words: str) -> str:
    result = CliRunner().invoke(app, [*words, "--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    return result.stdout


def test_every_usage_names_its_arguments_alike():
    """Seen: ``haulcli road [OPTIONS] {folder}`` where every other command writes its
    arguments as ``{LOG}...`` or ``{OUTPUTS}``: each argument a capitalised metavar."""
    for words in _commands():
        usage = next(line for line in _help_at_80(*words).splitlines() if "Usage:" in line)
        for name in re.findall(r"\{([^}]*)\}", usage):
            assert name == name.upper(), (words, usage)


def test_help_gives_value_hints_not_python_types(run):
    for words in _commands():
        shown = run(*words, "--help").stdout
        assert not RAW_TYPES.findall(shown), (words, RAW_TYPES.findall(shown))
    analyze = _words(run("analyze", "--help").stdout)
    for hint in (
        "--out -o DIR",
        "--truck NAME",
        "--ground <rigid|oilsand>",
        "--target-payload TONNES",
        "--max-gap SECONDS",
        "--timezone ZONE",
        "--map CHANNEL=COLUMN",
        "LOG Log files",  # an argument: its name, no type beside it
    ):
        assert hint in analyze, hint
    # A flag shows nothing between its name and its help, --help too.
    for flag in ("--plot Also write", "--dayfirst --monthfirst Dates", "--help -h Show this"):
        assert flag in analyze, flag
    assert "--fit PARAMETER A parameter to fit: maxwell_viscosity, maxwell_modulus" in (
        _words(run("calibrate-ground", "--help").stdout)
    )


def test_h_is_help_on_the_app_and_every_command(run):
    for words in _commands():
        short, long = run(*words, "-h"), run(*words, "--help")
        assert short.exit_code == 0, (words, short.output)
        assert short.stdout == long.stdout and "Usage: haulcli" in short.stdout


@pytest.mark.parametrize(
    ("command", "panels"),
    [
        ("analyze", ["Outputs", "Analysis", "Reading", "Times", "Positions"]),
        ("batch", ["Outputs", "Running", "Analysis", "Positions", "Reading", "Times"]),
    ],
)
def test_help_at_80_columns_is_grouped_shorter_and_whole(command, panels):
    shown = _help_at_80(command)
    lines = shown.splitlines()
    assert re.findall(r"╭─ (\w+) ─", shown) == ["Arguments", "Options", *panels]
    assert max(map(len, lines)) <= 80 and "…" not in shown
    params = [p for p in get_command(app).commands[command].params if not p.hidden]
    options = [o for p in params for o in (*p.opts, *p.secondary_opts) if o.startswith("--")]
    for option in options:  # each whole, none cut to "--payload-calib…"
        assert re.search(rf"(?<![\w-]){option}(?![\w-])", shown), option
    # It was 269 lines for analyze's 34 options, each one's help wrapped to 18 columns.
    assert len(lines) <= 5 * len(options)
    # Every command's help fits 80 columns whole.
    for words in _commands():
        text = _help_at_80(*words)
        assert max(map(len, text.splitlines())) <= 80 and "…" not in text, words


# -- the terminal at 80 columns -----------------------------------------------------------


def test_analyze_prints_within_80_columns_and_problems_as_lines(run, tmp_path, monkeypatch):
    from haulcli.cli import analyze

    monkeypatch.setattr(analyze, "console", Console(width=80))
    monkeypatch.setattr(analyze, "err_console", Console(width=80, stderr=True))
    faulty = SAMPLES / "cycle_faulty.csv"
    result = run("analyze", faulty, CYCLE, "--out", tmp_path, "--ground", "oilsand", "--bands")
    assert result.exit_code == 0, result.output
    for text in (result.stdout, result.stderr):
        assert "…" not in text and max(map(len, text.splitlines())) <= 80
    # A quantity a row, the positions its columns: no header cut, bands on rows of their own.
    for label in ("bottoming events", "max ground strain permanent", "  band high"):
        assert f"│ {label} " in result.stdout, label
    # Each problem a sentence of its own, wrapped under itself, no table column.
    assert not set("│┃┏") & set(result.stderr)
    said = " ".join(result.stderr.split())
    problems = json.loads((tmp_path / "cycle_faulty.summary.json").read_text())["problems"]
    starts = [line for line in result.stderr.splitlines() if line.startswith("warning ")]
    assert len(starts) == len(problems) == 10
    for p in problems:
        where = ", ".join(str(w) for w in (f"row {p['row']}", p["column"]) if w)
        line = f"{p['severity']} {p['kind']}, {where}: {p['message']}"
        assert " ".join(line.split()) in said, line
    assert len(result.stderr.splitlines()) <= 3 * len(problems) + 1


# -- the CSVs' numbers and times -----------------------------------------------------------


def test_the_cycles_csv_writes_each_number_to_its_precision(tmp_path):
    analyze_log(str(CYCLE), tmp_path, TRUCK, Options(), ReadOptions(), "none")
    with open(tmp_path / "cycle.cycles.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    exact = pq.read_table(tmp_path / "cycle.cycles.parquet").to_pylist()  # every digit
    assert exact[1]["onboard_payload_t"] == 330.19999999999993 and exact[2]["cycle"] == 2
    assert rows[1]["onboard_payload_t"] == "330.2" and rows[1]["payload_t"] == "334.85"
    assert rows[1]["min_stroke_m_RR"] == "0.02356" and rows[2]["travel_pressure_kpa_LF"] == "9286.4"
    checked = 0
    for row, full in zip(rows, exact, strict=True):
        for name, value in full.items():
            if not isinstance(value, float) or name in ("start", "end"):
                continue
            figures = csv_significant(name)
            if figures is not None:  # a damage: significant digits, not decimals
                mantissa = row[name].partition("e")[0].replace(".", "").lstrip("0")
                assert len(mantissa) <= figures, (name, row[name], value)
                assert float(row[name]) == pytest.approx(value, rel=0.5 * 10.0 ** (1 - figures))
                continue
            digits = csv_digits(name)
            decimals = row[name].partition(".")[2]
            assert "e" not in row[name] and len(decimals) <= digits, (name, row[name], value)
            assert abs(float(row[name]) - value) <= 0.5 * 10.0**-digits + 1e-9, (name, value)
            checked += 1
    assert checked > 100


ISO_UTC = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z")
DOCS = SAMPLES.parent / "docs" / "outputs.md"


def test_every_time_is_written_one_way_with_local_times_beside_utc(run, tmp_path):
    out, zone = tmp_path / "out", "America/Edmonton"
    args = ("analyze", CYCLE, "--out", out, "--seconds", "csv", "--report", "-q")
    result = run(*args, "--timezone", zone)
    assert result.exit_code == 0, result.output
    text = {"dtype": str, "keep_default_na": False}
    seconds = pd.read_csv(out / "cycle.seconds.csv", **text)
    events = pd.read_csv(out / "cycle.events.csv", **text)
    cycles = pd.read_csv(out / "cycle.cycles.csv", **text)
    summary = json.loads((out / "cycle.summary.json").read_text(encoding="utf-8"))
    passes = [t for cell in cycles.pass_times for t in cell.split(";") if t]
    stamps = [*seconds.time, *events.start, *events.end, *cycles.start, *cycles.end, *passes]
    stamps += [summary["input"]["first"], summary["input"]["last"]]
    stamps += [v for p in summary["positions"].values() for k, v in p.items() if k.endswith("_at")]
    assert len(stamps) > 4000 and all(ISO_UTC.fullmatch(t) for t in stamps)
    # The zone's clock beside UTC, the canonical time: in both cycles files and the reports.
    assert list(cycles.columns) == [*CYCLE_COLUMNS, *LOCAL_CYCLE_COLUMNS]
    assert cycles.start_local.tolist() == [local_time(t, zone) for t in cycles.start]
    assert cycles.start_local[1] == "2024-03-03T23:00:55-07:00"
    typed = pq.read_table(out / "cycle.cycles.parquet")
    assert typed.column("end_local").to_pylist() == cycles.end_local.tolist()
    markdown = (out / "cycle.report.md").read_text(encoding="utf-8")
    assert f"(2024-03-03T23:00:00-07:00 to 2024-03-03T23:16:39-07:00, {zone})" in markdown
    html = (out / "cycle.report.html").read_text(encoding="utf-8")
    assert f"<th>start ({zone})</th>" in html and "2024-03-03T23:00:55-07:00" in html
    again = run("report", out, "--out", tmp_path / "perth", "--timezone", "Australia/Perth")
    assert again.exit_code == 0, again.output
    assert "2024-03-04T14:00:00+08:00" in (tmp_path / "perth" / "cycle.report.md").read_text()
    # Without a zone: UTC alone.
    assert run(*args[:3], tmp_path / "utc", "-q").exit_code == 0
    header = (tmp_path / "utc" / "cycle.cycles.csv").read_text().splitlines()[0]
    assert header.split(",") == list(CYCLE_COLUMNS)
    assert "`2024-03-04T06:00:00Z`" in DOCS.read_text(encoding="utf-8").split("## Times")[1]


# -- the outputs' documentation -----------------------------------------------------------


def _section(title: str) -> str:
    text = DOCS.read_text(encoding="utf-8")
    assert f"\n## {title}\n" in text, title
    return text.split(f"\n## {title}\n")[1].split("\n## ")[0]


def _documented_columns(section: str, table: str) -> list[str]:
    """The columns of the table under the paragraph naming ``table`` (`<P>` for each of
    LF, RF, LR, RR; a cell may name several)."""
    lines = section.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith(f"`{table}`"))
    first = next(i for i in range(at, len(lines)) if lines[i].startswith("|"))
    rows = []
    for line in lines[first + 2 :]:
        if not line.startswith("|"):
            break
        rows.append(line)
    names = [n for row in rows for n in re.findall(r"`([^`]+)`", row.split("|")[1])]
    return [n.replace("<P>", p) for n in names for p in (POSITIONS if "<P>" in n else [""])]


def test_the_outputs_doc_gives_today_s_options_and_the_summary_s_keys_in_order(run, tmp_path):
    text = DOCS.read_text(encoding="utf-8")
    assert "--format csv" not in text and "`--seconds csv`" in text
    assert "--seconds <parquet|csv|none>" in _words(run("analyze", "--help").stdout)
    documented = re.findall(r"^- `(\w+)`:", _section("Summary"), flags=re.MULTILINE)
    result = analyze_log(str(CYCLE), tmp_path, TRUCK, Options(), ReadOptions(), "none")
    assert documented == list(result.summary)


def test_the_outputs_doc_gives_every_column_of_the_fleet_tables(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("T01.csv", "T02.csv"):
        shutil.copy(CYCLE, logs / name)
    result = run("batch", logs, "--out", tmp_path / "out", "--jobs", "1", "-q")
    assert result.exit_code == 0, result.output
    section = _section("Fleet tables")
    for table in ("logs.csv", "policy.csv", "struts.csv"):
        written = (tmp_path / "out" / "fleet" / table).read_text().splitlines()[0].split(",")
        assert _documented_columns(section, table) == written, table
    for row in section.splitlines():  # every column with a unit and what it is
        if row.startswith("| `"):
            cells = [c.strip() for c in row.strip("|").split("|")]
            assert len(cells) == 3 and cells[1] and len(cells[2]) > 8, row


def test_no_number_of_a_long_log_s_cycles_csv_shows_float_noise(tmp_path):
    # Seen on a 20,000 s log: 335.9 t rounded by Arrow written as 335.90000000000003.
    log = tmp_path / "long.csv"
    synth.write(log, 0, 4, seconds=20_000)
    analyze_log(str(log), tmp_path, TRUCK, Options(), ReadOptions(), "none")
    text = (tmp_path / "long.cycles.csv").read_text()
    noise = re.findall(r"\d\.\d*(?:0{6,}|9{6,})\d", text)
    assert noise == []


def test_the_markdown_report_has_the_cycles_the_verdict_and_strut_health(run, tmp_path):
    # Seen in a fresh trial: the .md had no cycle table, 10/10/20 verdict or strut health.
    result = run("analyze", CYCLE, "--out", tmp_path, "--report", "-q")
    assert result.exit_code == 0, result.output
    text = (tmp_path / "cycle.report.md").read_text()
    for heading in ("## Haul cycles", "### Strut health", "### Cycles"):
        assert heading in text
    assert "10/10/20 policy over 2 loads, target 345 t: **pass**." in text
    assert "| loads over 120 % | 0 | none | pass |" in text
    assert "| 1 | 2024-03-04T06:00:55Z |" in text


def test_validate_model_fits_80_columns(run, monkeypatch):
    # Seen: at 80 columns its ten columns were cut to "quant… thes… haulc…" and "-0.0…".
    from haulcli.cli import validate

    monkeypatch.setattr(validate, "console", Console(width=80))
    result = CliRunner().invoke(app, ["validate-model"])
    assert result.exit_code == 0, result.output
    assert "…" not in result.output
    assert all(len(line) <= 80 for line in result.output.splitlines())
    assert "Table 3.1: 138 kPa, 2 kN" in result.output
    assert "deflection (m)" in result.output and "0.0175" in result.output


def test_the_fleet_report_s_log_table_fits_a_1280_px_page(run, tmp_path):
    # Seen twice: the log table ran off the right at 1280 px (ten bottoming and time
    # columns); now first/last share a cell and the four bottoming counts one.
    logs = tmp_path / "in"
    logs.mkdir()
    for i in (1, 2):
        synth.write(logs / f"truck-with-a-rather-long-name-{i}.csv", 1, i)
    result = run("batch", logs, "--out", tmp_path / "out", "-q", "-j", "1")
    assert result.exit_code == 0, result.output
    # The fleet's page only (the logs' pages, drawn by batch --report, are not read here:
    # test_batch.py::test_batch_report_writes_the_log_and_fleet_reports).
    from haulcli.reports.build import write_fleet_report

    write_fleet_report(tmp_path / "out" / "fleet", tmp_path / "out", tmp_path / "out")
    html = (tmp_path / "out" / "fleet.report.html").read_text()
    section = html[html.index('<section id="logs">') : html.index('<section id="struts">')]
    header = section[section.index("<tr>") : section.index("</tr>")]
    assert header.count("<th>") == 11
    assert "bottoming s<br>LF · RF · LR · RR" in header
    assert '<td class="time">2024-03-04T06:00:00Z<br>' in section


@pytest.mark.parametrize("ground", ["rigid", "oilsand"])
def test_the_summary_shows_no_float_noise(run, tmp_path, ground):
    # Seen: cycles.levels "loaded_kn": 5600.178150000001, fatigue "km": 4.215250000000001,
    # worst cycles' "onboard_payload_t": 330.19999999999993.
    result = run("analyze", CYCLE, "--out", tmp_path, "--seconds", "none", "--ground", ground)
    assert result.exit_code == 0, result.output
    text = (tmp_path / "cycle.summary.json").read_text()
    assert re.findall(r"\d\.\d*(?:0{6,}|9{6,})\d", text) == []


def test_simulate_at_without_a_log_says_what_it_needs(run):
    # Seen: --at with --load and no --log was ignored without a word.
    result = run("simulate", "--load", "1g", "--at", "226", "--bump", "0.1")
    assert result.exit_code == 2
    assert "--at names a second of a log: give the log with --log LOG" in result.output


def test_counts_of_one_are_singular(run, tmp_path):
    # Seen: "1 differences in 1 files", "(1 files)".
    out = tmp_path / "out"
    assert run("analyze", CYCLE, "--out", out, "--seconds", "none", "-q").exit_code == 0
    events = out / "cycle.events.csv"
    result = run("compare", events, events)
    assert "same: 1 file within" in result.output
    changed = tmp_path / "changed.csv"
    text = events.read_text().splitlines()
    header, row = text[0], text[1].split(",")
    cells = header.split(",")
    row[cells.index("min_stroke_m")] = "0.5"
    changed.write_text("\n".join([header, ",".join(row), *text[2:]]) + "\n")
    result = run("compare", events, changed)
    assert "1 difference in 1 file compared" in result.output
