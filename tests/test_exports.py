"""Exports as they come (issue 20, items 3-5): units physics contradicts, the strut's
limits, clock steps, cover sheets, preambles and units rows, abbreviated headers and
exports of several machines, each through the command line with its message and exit
code."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, wide_log
from test_read_workbook import _rows, write_xlsx

from haulcli.errors import HaulError
from haulcli.pipeline import chain
from haulcli.profiles import POSITIONS, load_truck

TRUCK = load_truck()
SAMPLE = pd.read_csv(SAMPLES / "cycle.csv")
PRESSURES = [c for c in SAMPLE.columns if "Suspension" in c]
PSI = 6.894757293168361


def _problems(result) -> list[dict]:
    return json.loads(result.stdout)["problems"]


def _kinds(result) -> dict:
    return {k: v for k, v in json.loads(result.stdout)["quality"]["problems"].items() if v}


def _log(tmp_path, name, frame: pd.DataFrame, unit=None, factor=1.0, header="") -> str:
    """``frame`` with its pressures times ``factor`` (1/6.89 for psi ...), the pressure
    headers stating ``header`` (e.g. ``" (kPa)"``), as a CSV."""
    frame = frame.copy()
    frame[PRESSURES] = (frame[PRESSURES] * factor).round(4)
    frame = frame.rename(columns={c: c + header for c in PRESSURES})
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


# -- item 3: a declared unit held against physics -------------------------------------------

#: The sample truck's loaded seconds alone, one after the other: a truck loaded throughout.
LOADED = SAMPLE[SAMPLE.Payload > 200].reset_index(drop=True)
LOADED["ReadTime"] = SAMPLE.ReadTime[: len(LOADED)].to_numpy()


def test_psi_under_a_kpa_header_is_named_and_strict_refuses_it(run, tmp_path):
    log = _log(tmp_path, "lying.csv", LOADED, factor=1 / PSI, header=" (kPa)")
    result = run("check", log, "--json")
    assert result.exit_code == 0, result.output  # a warning: the log as read is analysable
    found = [p for p in _problems(result) if p["kind"] == "implausible-unit"]
    assert len(found) == 4 and {p["severity"] for p in found} == {"warning"}
    lf = next(p for p in found if p["column"].startswith("Left Front"))
    assert lf["message"].startswith("LF: 1215-1466 kPa read in kPa (the header's unit)")
    assert "its loaded struts stay below 3032 kPa" in lf["message"]
    assert lf["message"].endswith("it looks like psi, pass --units psi (it overrides the header)")
    result = run("check", log, "--strict", "--json")
    assert result.exit_code == 1
    assert {p["severity"] for p in _problems(result) if p["kind"] == "implausible-unit"} == {
        "error"
    }
    result = run("analyze", log, "--out", tmp_path / "o", "--strict", "-q")
    assert result.exit_code == 1 and "implausible-unit" in result.stderr
    # The hint, followed: --units overrides the header and the log is clean.
    result = run("analyze", log, "--out", tmp_path / "o", "--units", "psi", "--strict", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["quality"]["warnings"] == 0
    assert summary["input"]["units"]["LF"] == "psi"


@pytest.mark.parametrize(
    ("unit", "factor", "kind"),
    [("psi", 1 / PSI, "unit"), ("bar", 0.01, "unit"), ("mpa", 0.001, "unit")],
)
def test_a_hauling_log_in_another_unit_under_a_kpa_header(run, tmp_path, unit, factor, kind):
    """psi, bar and MPa values of the whole sample (empty and loaded seconds) under a
    lying kPa header: too many pressures below any loaded strut's, an error naming the
    unit; the same values under an honest header are clean, even with --strict."""
    log = _log(tmp_path, "lying.csv", SAMPLE, factor=factor, header=" (kPa)")
    result = run("check", log, "--json")
    assert result.exit_code == 1
    errors = [p for p in _problems(result) if p["kind"] == kind]
    assert len(errors) == 4 and errors[0]["severity"] == "error"
    name = {"psi": "psi", "bar": "bar", "mpa": "MPa"}[unit]
    assert errors[0]["message"].endswith(
        f"it looks like {name}: pass --units {unit} (it overrides the header)"
    )
    honest = _log(tmp_path, "honest.csv", SAMPLE, factor=factor, header=f" ({unit})")
    result = run("check", honest, "--strict", "--json")
    assert result.exit_code == 0 and _kinds(result) == {}
    result = run("analyze", honest, "--out", tmp_path / "o", "--strict", "-q")
    assert result.exit_code == 0, result.output


def test_units_that_physics_contradicts_is_the_warning_of_the_unit_check(run, tmp_path):
    """--units psi on a kPa log (a light truck: no sample is above 80 MPa as psi)."""
    front = np.r_[np.full(30, 5500.0), np.full(70, 9000.0)]
    rear = np.r_[np.full(30, 5600.0), np.full(70, 11000.0)]
    log = wide_log(tmp_path / "kpa.csv", [front, front, rear, rear], n=100)
    result = run("analyze", log, "--out", tmp_path / "o", "--units", "psi", "--json")
    assert result.exit_code == 0, result.output
    [lf] = [p for p in _problems(result) if p["kind"] == "implausible-unit" and p["column"] == "LF"]
    assert lf["message"].startswith("LF: 37921-62053 kPa read in psi (--units psi)")
    assert "even its lightest seconds are above 15160 kPa" in lf["message"]
    assert lf["message"].endswith("it looks like kPa, pass --units kpa")
    for command in (("analyze", log, "--out", tmp_path / "o"), ("check", log)):
        result = run(*command, "--units", "psi", "--strict", "--json")
        assert result.exit_code == 1
        found = [p for p in _problems(result) if p["kind"] == "implausible-unit"]
        assert len(found) == 4 and found[0]["severity"] == "error"
    result = run("analyze", log, "--out", tmp_path / "o", "--strict", "-q")
    assert result.exit_code == 0, result.output
    # The same kPa values under a lying psi header: the same warning, the header named.
    headers = ("time", "LF (psi)", "RF (psi)", "LR (psi)", "RR (psi)")
    lying = wide_log(tmp_path / "lying.csv", [front, front, rear, rear], n=100, headers=headers)
    result = run("check", lying, "--json")
    assert result.exit_code == 0, result.output
    [lf] = [p for p in _problems(result) if p["column"] == "LF (psi)"]
    assert lf["message"].startswith("LF: 37921-62053 kPa read in psi (the header's unit)")
    assert lf["message"].endswith("it looks like kPa, pass --units kpa (it overrides the header)")
    result = run("check", lying, "--units", "kpa", "--strict", "-q")
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize(("unit", "name"), [("bar", "bar"), ("mpa", "MPa")])
def test_units_bar_or_mpa_on_a_kpa_log_names_the_unit_in_its_mostly_bad_errors(
    run, tmp_path, unit, name
):
    """kPa values read as bar or MPa land far above any strut's range: every sample is
    dropped, and the error that stops the log says why and what to pass."""
    log = _log(tmp_path, "kpa.csv", SAMPLE, header="")
    result = run("check", log, "--units", unit, "--json")
    assert result.exit_code == 1
    stopping = [p for p in _problems(result) if p["kind"] == "mostly-bad"]
    assert len(stopping) == 4
    for problem in stopping:
        assert problem["message"].endswith(
            "the unit looks wrong (it looks like kPa: pass --units kpa)"
        ), problem["message"]
    hints = [p for p in _problems(result) if p["kind"] == "implausible-unit"]
    assert len(hints) == 4 and f"read in {name} (--units {unit})" in hints[0]["message"]
    assert run("check", log, "--units", "kpa", "--strict", "-q").exit_code == 0


@pytest.mark.parametrize("scale", [0.38, 0.5, 0.7, 1.5])
def test_a_truck_lighter_or_charged_otherwise_is_never_called_the_wrong_unit(run, tmp_path, scale):
    """Empty struts at 2.1-8.5 MPa (the profile has 5.6): another truck, another charge."""
    log = _log(tmp_path, "other.csv", SAMPLE, factor=scale, header=" (kPa)")
    for command in (("check", log), ("analyze", log, "--out", tmp_path / "o")):
        result = run(*command, "--strict", "--json")
        assert result.exit_code == 0, result.output
        assert "implausible-unit" not in _kinds(result) and "unit" not in _kinds(result)


# -- item 4: the strut's limits ----------------------------------------------------------------


def test_the_797b_profile_has_its_full_extension():
    for position, stroke, pressure in (("LF", 0.712, 732.0), ("LR", 0.321, 715.0)):
        strut = TRUCK.strut(position)
        assert strut.full_extension_stroke_m == stroke
        assert strut.extension_pressure_kpa == pytest.approx(pressure, abs=0.5)
    # No pressure the screen lets through gives a stroke longer than the strut.
    pressure = np.geomspace(300.0, 80000.0, 2001)
    for position in POSITIONS:
        strut = TRUCK.strut(position)
        values = chain.rigid_ground(pressure, strut, TRUCK)
        assert np.nanmax(values["stroke_m"]) == strut.full_extension_stroke_m
        assert np.all(values["strut_travel_m"] >= strut.reference_stroke_m - 0.712)


def test_a_profile_whose_limits_disagree_is_refused(tmp_path):
    text = (SAMPLES.parent / "haulcli/profiles/data/trucks/cat-797b.toml").read_text()
    rear = "full_extension_stroke_m = 0.321\n"
    for stroke, line in (
        ("0.02", "positions.RR.full_extension_stroke_m: 0.02 must be above the bottoming "
         "threshold (0.025 m)"),
        ("0.07", "positions.RR.empty_pressure_kpa: 5706.0 would leave the empty truck on its "
         "extension stop (below 5935 kPa, the gas law at full_extension_stroke_m 0.07 m)"),
    ):  # fmt: skip
        profile = tmp_path / f"rr-{stroke}.toml"
        profile.write_text(text.replace(rear, f"full_extension_stroke_m = {stroke}\n"))
        with pytest.raises(HaulError) as info:
            load_truck(str(profile))
        assert info.value.details == [line]


def test_pressures_below_full_extension_are_capped_and_counted(run, tmp_path):
    frame = SAMPLE.copy()
    frame.loc[100:109, PRESSURES[0]] = 500.0  # LF: 10 s below 732 kPa
    frame.loc[200:202, PRESSURES[2]] = 600.0  # LR: 3 s below 715 kPa
    log = tmp_path / "rebound.csv"
    frame.to_csv(log, index=False)
    out = tmp_path / "o"
    result = run("analyze", log, "--out", out, "--seconds", "csv", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["quality"]["problems"]["below-extension"] == 13
    assert summary["positions"]["LF"]["topping_out_seconds"] == 10
    assert summary["positions"]["LR"]["topping_out_seconds"] == 3
    warned = [p for p in summary["problems"] if p["kind"] == "below-extension"]
    assert [(p["column"], p["value"], p["severity"]) for p in warned] == [
        ("Left Front Suspension Cylinder", "10", "warning"),
        ("Left Rear Suspension Cylinder", "3", "warning"),
    ]
    assert warned[0]["message"] == (
        "10 seconds of LF below 732 kPa, where the strut rests on its extension stop: their "
        "stroke is its full extension, 0.712 m (the gas law alone would make it longer than "
        "the strut)"
    )
    # Never a stroke longer than the strut: per second, in the envelopes, in the cycles.
    seconds = pd.read_csv(out / "rebound.seconds.csv")
    limits = {p: TRUCK.strut(p).full_extension_stroke_m for p in POSITIONS}
    longest = seconds.groupby("position").stroke_m.max()
    assert longest["LF"] == limits["LF"] and longest["LR"] == limits["LR"]
    assert all(longest[p] <= limits[p] for p in POSITIONS)
    envelopes = pq.read_table(out / "rebound.envelopes.parquet").to_pandas()
    for p in POSITIONS:
        rows = envelopes[envelopes.position == p]
        assert rows.stroke_m_max.max() <= limits[p]
    cycles = pd.read_csv(out / "rebound.cycles.csv")
    for p in POSITIONS:
        assert cycles[f"empty_stroke_m_{p}"].max() <= limits[p]
    result = run("analyze", log, "--out", tmp_path / "strict", "--strict")
    assert result.exit_code == 1 and "below-extension" in result.stderr


# -- item 5: exports as they come -------------------------------------------------------------


def test_a_clock_step_back_costs_the_lines_it_overlaps(run, tmp_path):
    start = pd.Timestamp("2024-03-04T06:00:00Z")
    seconds = np.r_[np.arange(60), np.arange(50, 100)]  # back 9 s after 06:00:59
    times = [(start + pd.Timedelta(seconds=int(s))).isoformat() for s in seconds]
    log = wide_log(tmp_path / "step.csv", time=times, n=len(times))
    result = run("check", log, "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["quality"]["seconds"] == 100  # every second once
    assert _kinds(result) == {"time-backwards": 9, "duplicate-time": 1}
    back = [p for p in data["problems"] if p["kind"] == "time-backwards"]
    assert [p["row"] for p in back] == list(range(62, 71))  # the lines of 06:00:50-58
    assert back[0]["value"] == "-9 s" and back[0]["severity"] == "warning"
    assert "the line overlaps seconds already read and is dropped" in back[0]["message"]
    result = run("analyze", log, "--out", tmp_path / "o", "-q")
    assert result.exit_code == 0, result.output
    result = run("analyze", log, "--out", tmp_path / "o", "--strict", "-q")
    assert result.exit_code == 1 and "time-backwards" in result.stderr


def test_the_faulty_samples_clock_correction_costs_its_line(run):
    result = run("check", SAMPLES / "cycle_faulty.csv", "--json")
    assert result.exit_code == 0
    [back] = [p for p in _problems(result) if p["kind"] == "time-backwards"]
    assert (back["row"], back["value"], back["severity"]) == (674, "-10 s", "warning")


COVER = [["Report", "VIMS export"], ["Machine", "797B-0412"]]


@pytest.mark.parametrize("order", ["cover first", "cover last"])
def test_a_cover_sheet_is_passed_over_wherever_it_is(run, tmp_path, order):
    data = _rows(SAMPLE[:300])
    sheets = (
        {"Cover": COVER, "Data": data} if order == "cover first" else {"Data": data, "Cover": COVER}
    )
    write_xlsx(tmp_path / "book.xlsx", sheets)
    result = run("check", tmp_path / "book.xlsx", "--timezone", "UTC", "--strict", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["quality"]["seconds"] == 300 and summary["problems"] == []


def test_a_workbook_without_a_log_names_its_sheets_and_sheet(run, tmp_path):
    write_xlsx(tmp_path / "book.xlsx", {"Cover": COVER, "Notes": [["Shift", "notes"]]})
    result = run("check", tmp_path / "book.xlsx", "--json")
    assert result.exit_code == 1
    [error] = _problems(result)
    assert error["kind"] == "missing-column"
    assert error["message"] == (
        "no sheet holds a log (a time column and strut pressures); the workbook's sheets: "
        "'Cover' (Report, VIMS export), 'Notes' (Shift, notes): pick the log's with "
        "--sheet NAME, or name its columns with --map CHANNEL=COLUMN"
    )
    write_xlsx(tmp_path / "two.xlsx", {"Cover": COVER, "Data": _rows(SAMPLE[:10])})
    result = run("check", tmp_path / "two.xlsx", "--sheet", "Cover")
    assert result.exit_code == 1
    assert "sheet 'Cover' holds no log" in result.stderr and "'Data' (ReadTime" in result.stderr


def test_a_sheets_title_and_units_row(run, tmp_path):
    rows = _rows(SAMPLE[:300])
    units = ["", "", "psi", "psi", "psi", "psi", "t", "km/h"]
    psi = [r[:2] + [v / PSI for v in r[2:6]] + r[6:] for r in rows[1:]]
    write_xlsx(
        tmp_path / "t.xlsx", {"Log": [["VIMS Data Logger Export"], [], rows[0], units, *psi]}
    )
    result = run("check", tmp_path / "t.xlsx", "--timezone", "UTC", "--strict", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["quality"]["seconds"] == 300 and summary["input"]["units"]["LR"] == "psi"


def _preamble(tmp_path, lines_above: list[str], frame=SAMPLE, units_row=None) -> str:
    text = frame.to_csv(index=False).splitlines()
    body = [text[0], *([units_row] if units_row else []), *text[1:]]
    path = tmp_path / "export.csv"
    path.write_text("\n".join([*lines_above, *body]) + "\n")
    return path


def test_a_preamble_above_the_header_is_passed_over(run, tmp_path):
    frame = SAMPLE.copy().astype({PRESSURES[2]: object})
    frame.loc[99, PRESSURES[2]] = "ERR"  # line 101 of the log, 104 of the export
    log = _preamble(tmp_path, ["VIMS Data Logger Export", "Machine: 797B-0412,,", ""], frame)
    result = run("check", log, "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["quality"]["seconds"] == 1000
    assert [(p["kind"], p["row"]) for p in data["problems"]] == [("text-in-number", 104)]
    result = run("check", log, "--skip-rows", "3", "-q")  # the header forced: the same
    assert result.exit_code == 0
    result = run("check", log, "--skip-rows", "1", "--json")  # a wrong one: refused, named
    assert result.exit_code == 1
    assert _problems(result)[0]["message"].startswith(
        "no time, LF, RF, LR, RR column (columns: Machine: 797B-0412, , )"
    )
    result = run("check", log, "--skip-rows", "-1")
    assert result.exit_code == 2


def test_a_units_row_under_the_header_gives_the_units(run, tmp_path):
    frame = SAMPLE.copy()
    frame[PRESSURES] = (frame[PRESSURES] / PSI).round(2)
    log = _preamble(tmp_path, [], frame, units_row="s,,psi,psi,psi,psi,t,km/h")
    result = run("analyze", log, "--out", tmp_path / "o", "--strict", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["input"]["units"] == {**dict.fromkeys(POSITIONS, "psi"), "speed": "km/h",
                                         "payload": "t"}  # fmt: skip
    assert summary["quality"]["seconds"] == 1000 and summary["quality"]["warnings"] == 0


def test_abbreviated_headers_are_recognised(run, tmp_path):
    frame = SAMPLE.copy()
    frame[PRESSURES] = (frame[PRESSURES] / PSI).round(2)
    frame.columns = ["Time", "Cycle", "L/F Susp Cyl Press (psi)", "R/F Susp Cyl Press (psi)",
                     "L/R Susp Cyl Press (psi)", "R/R Susp Cyl Press (psi)", "Payload",
                     "Ground Speed"]  # fmt: skip
    frame.to_csv(tmp_path / "abbrev.csv", index=False)
    result = run("analyze", tmp_path / "abbrev.csv", "--out", tmp_path / "o", "--strict", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["input"]["columns"]["RR"] == "R/R Susp Cyl Press (psi)"
    assert summary["input"]["units"]["LF"] == "psi"


def _machines(tmp_path) -> str:
    """The long sample with a second machine's rows interleaved (T02)."""
    long = pd.read_csv(SAMPLES / "cycle_long.csv")
    other = long.assign(Name="T02")
    both = pd.concat([long, other]).sort_values("Timestamp", kind="stable")
    folder = tmp_path / "exports"
    folder.mkdir()
    both.to_csv(folder / "fleet.csv", index=False)
    return folder


def test_batch_splits_an_export_of_several_machines(run, tmp_path):
    folder = _machines(tmp_path)
    out = tmp_path / "out"
    result = run("batch", folder, "--out", out, "--jobs", "1", "-q")
    assert result.exit_code == 0, result.output
    logs = pd.read_csv(out / "fleet" / "logs.csv")
    assert logs[["log", "truck_id", "status"]].values.tolist() == [
        ["fleet.csv#797B-0412", "797B-0412", "ok"],
        ["fleet.csv#T02", "T02", "ok"],
    ]
    assert (out / "fleet.T02.summary.json").exists()
    again = run("batch", folder, "--out", out, "--jobs", "1")
    assert again.exit_code == 0 and "2 up to date" in again.stdout
    result = run(
        "batch", folder, "--out", tmp_path / "one", "--jobs", "1", "--machine", "T02", "-q"
    )
    assert result.exit_code == 0
    assert pd.read_csv(tmp_path / "one" / "fleet" / "logs.csv").truck_id.tolist() == ["T02"]


def test_a_missing_or_unknown_machine_names_those_found(run, tmp_path):
    log = _machines(tmp_path) / "fleet.csv"
    result = run("check", log, "--json")
    assert result.exit_code == 1
    assert _problems(result)[0]["message"] == (
        "the long log holds several machines (797B-0412, T02); pick one with --machine "
        "(haulcli batch analyzes each machine of it as a log of its own)"
    )
    result = run("analyze", log, "--out", tmp_path / "o", "--machine", "nope", "--json")
    assert result.exit_code == 1
    assert _problems(result)[0]["message"] == (
        "--machine nope: no such machine in the long log (machines: 797B-0412, T02); pick "
        "one of them with --machine"
    )
    result = run("analyze", log, "--out", tmp_path / "o", "--machine", "T02", "-q")
    assert result.exit_code == 0, result.output
