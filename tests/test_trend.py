"""VIMS trend exports (one row per parameter per interval) analysed as intervals.

The exports here are written by hand in the layout real trend exports use (``ReadTime,
Parameter, Samples, Min, Max, Mean, Median``, day-first minute times, parameters named
as VIMS names them and others beside them), or made by ``haulcli sample --layout trend``
from a 1 Hz log, whose own analysis the intervals are held against.
"""

import json
import zipfile

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from typer.testing import CliRunner

from haulcli.cli import app
from haulcli.pipeline.intervals import MONOTONE

runner = CliRunner()

STRUTS = {
    "LF": "Left Front Suspension Cylinder",
    "RF": "Right Front Suspension Cylinder",
    "LR": "Left Rear Suspension Cylinder",
    "RR": "Right Rear Suspension Cylinder",
}
HEADER = "ReadTime,Parameter,Samples,Min,Max,Mean,Median"


def _rows(minutes=10, extra=(), struts=STRUTS, base=(6000.0, 6000.0, 8000.0, 8000.0)):
    """Rows of a trend export: an empty truck's struts (kPa, no unit in the name) over
    ``minutes`` one-minute intervals from 22/03/23 06:00, with ``extra`` parameters."""
    rows = []
    for m in range(minutes):
        time = f"22/03/23 06:{m:02d}"
        for (_p, name), p0 in zip(struts.items(), base, strict=False):
            rows.append(f"{time},{name},60,{p0 - 300:g},{p0 + 400:g},{p0:g},{p0 + 10:g}")
        for name, row in extra:
            rows.append(f"{time},{name},{row}")
    return rows


def _write(path, rows, header=HEADER, preamble=()):
    path.write_text("\n".join([*preamble, header, *rows]) + "\n")
    return path


def _analyze(path, out, *args):
    return runner.invoke(app, ["analyze", str(path), "--out", str(out), *args])


def _summary(out, stem):
    return json.loads((out / f"{stem}.summary.json").read_text())


# -- the exact equality: intervals against the 1 Hz analysis of the same truck -----------


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """The same synthetic truck as a 1 Hz Parquet log and a 60 s trend export, each
    analysed."""
    folder = tmp_path_factory.mktemp("pair")
    for layout, name in (("wide", "second.parquet"), ("trend", "trend.csv")):
        made = runner.invoke(
            app,
            ["sample", "--duration", "6000", "--seed", "3", "--layout", layout]
            + ["--out", str(folder / name)],
        )
        assert made.exit_code == 0, made.output
    for name in ("second.parquet", "trend.csv"):
        result = _analyze(folder / name, folder / "out", "--quiet")
        assert result.exit_code == 0, result.output
    return folder / "out"


def test_min_and_max_of_monotone_quantities_equal_the_1hz_analysis_exactly(pair):
    seconds = pq.read_table(pair / "second.seconds.parquet").to_pandas()
    intervals = pq.read_table(pair / "trend.intervals.parquet").to_pandas()
    seconds["total_strain"] = seconds["total_strain"]
    seconds["slot"] = seconds["time"].dt.floor("60s")
    grouped = seconds.groupby(["slot", "position"], sort=True)
    expected = grouped.agg({q: ["min", "max"] for q in MONOTONE})
    intervals = intervals.set_index(["time", "position"]).sort_index()
    assert len(intervals) == len(expected) == 100 * 4
    for q in MONOTONE:
        for stat in ("min", "max"):
            got = intervals[f"{q}_{stat}"].to_numpy()
            want = expected[(q, stat)].to_numpy()
            assert np.array_equal(got, want), (q, stat, np.max(np.abs(got - want)))
    bottomed = grouped["bottoming_out"].any().to_numpy()
    assert np.array_equal(intervals["bottoming_reached"].to_numpy(), bottomed)


def test_the_means_are_at_the_mean_pressure_and_say_so(pair):
    table = pq.read_table(pair / "trend.intervals.parquet")
    meta = table.schema.metadata
    assert b"at the interval's mean" in meta[b"haulcli.means"]
    assert meta[b"haulcli.interval_s"] == b"60.0"
    names = table.column_names
    assert names[:4] == ["time", "interval_s", "position", "samples"]
    assert "damping_ratio_mean" not in names and "spring_stiffness_kn_per_m_min" not in names


def test_cycles_and_payload_from_the_intervals_match_the_1hz_cycles(pair):
    second = pq.read_table(pair / "second.cycles.parquet").to_pandas()
    trend = pq.read_table(pair / "trend.cycles.parquet").to_pandas()
    loads = second.dropna(subset=["payload_t"])
    loads = loads[loads["loading_s"] > 0]
    counted = trend[trend["loading_s"] > 0].dropna(subset=["payload_t"])
    assert len(counted) == len(loads) >= 2
    # The interval payload: mean strut forces over the loaded intervals (1 Hz: seconds).
    assert np.allclose(counted["payload_t"], loads["payload_t"], rtol=0.02)
    summary = _summary(pair, "trend")
    assert summary["cycles"]["seconds"] is None  # states are not told apart in intervals
    assert summary["resolution"]["interval_s"] == 60.0


def test_summary_states_the_resolution_and_what_cannot_be_said(pair):
    summary = _summary(pair, "trend")
    resolution = summary["resolution"]
    assert list(summary)[:5] == ["schema_version", "input", "parameters", "quality", "resolution"]
    assert resolution["kind"] == "intervals" and resolution["intervals"] == 100
    assert any("damping" in c for c in resolution["cannot"])
    assert any("fatigue" in c for c in resolution["cannot"])
    assert summary["input"]["layout"] == "trend"
    assert summary["positions"]["LR"]["intervals"] == 100
    second = _summary(pair, "second")
    for p in ("LF", "LR"):
        assert summary["positions"][p]["min_stroke_m"] == second["positions"][p]["min_stroke_m"]
        assert (
            summary["positions"][p]["max_pressure_kpa"]
            == second["positions"][p]["max_pressure_kpa"]
        )


def test_bottoming_events_are_one_row_per_interval(pair):
    events = (pair / "trend.events.csv").read_text().splitlines()
    intervals = pq.read_table(pair / "trend.intervals.parquet")
    reached = int(pc.sum(intervals["bottoming_reached"].cast("int64")).as_py())
    assert len(events) - 1 == reached > 0
    first = events[1].split(",")
    assert first[3] == "60.0" and first[4] == ""  # its length; seconds unknown


# -- parameter subsets, formats, times ------------------------------------------------------


#: Parameter subsets of a trend export beside the four struts.
SUBSETS = [
    (),
    (("Ground Speed", "60,0,31.2,18.5,19"),),
    (("Payload", "60,0,1.2,0.3,0.2"),),
    (
        ("Ground Speed", "60,0,31.2,18.5,19"),
        ("Payload", "60,0,1.2,0.3,0.2"),
        ("Engine Load", "60,12,88,51.5,50"),
        ("Actual Gear (Transmission)", "60,1,4,2.6,3"),
        ("Gear Select (By Operator)", "60,1,6,3.1,3"),
    ),
]
SUBSET_IDS = ["struts", "speed", "payload", "all"]


@pytest.mark.parametrize("extra", SUBSETS, ids=SUBSET_IDS)
def test_every_parameter_subset_is_analysed(tmp_path, extra):
    log = _write(tmp_path / "trend.csv", _rows(extra=extra))
    result = _analyze(log, tmp_path / "out")
    assert result.exit_code == 0, result.output
    summary = _summary(tmp_path / "out", "trend")
    assert summary["input"]["interval_s"] == 60.0 and summary["input"]["intervals"] == 10
    assert summary["input"]["first"] == "2023-03-22T06:00:00Z"  # day first, minutes
    ignored = summary["input"]["ignored_columns"]
    assert ("Engine Load" in ignored) == (len(extra) == 5)
    assert "10 intervals of 60 s" in result.output
    table = pq.read_table(tmp_path / "out" / "trend.intervals.parquet")
    assert table.num_rows == 40
    # 6000 kPa: the stroke at 6400 kPa is the interval's smallest.
    lf = table.filter(pc.equal(table["position"], "LF"))
    assert lf["pressure_kpa_max"][0].as_py() == 6400.0
    assert lf["stroke_m_min"][0].as_py() < lf["stroke_m_mean"][0].as_py()


@pytest.mark.parametrize("extra", [(), SUBSETS[1], SUBSETS[2], SUBSETS[3]], ids=SUBSET_IDS)
def test_a_trend_workbook_with_a_cover_sheet_first(tmp_path, extra):
    rows = [HEADER.split(","), *(r.split(",") for r in _rows(extra=extra))]
    book = _xlsx(tmp_path / "trend.xlsx", {"Cover": [["Report", "VIMS export"]], "Trend": rows})
    result = _analyze(book, tmp_path / "out")
    assert result.exit_code == 0, result.output
    summary = _summary(tmp_path / "out", "trend")
    assert summary["input"]["format"] == "xlsx"
    assert summary["input"]["first"] == "2023-03-22T06:00:00Z"
    csv = _write(tmp_path / "same.csv", _rows(extra=extra))
    assert _analyze(csv, tmp_path / "out", "-q").exit_code == 0
    a = pq.read_table(tmp_path / "out" / "trend.intervals.parquet")
    b = pq.read_table(tmp_path / "out" / "same.intervals.parquet")
    assert a.equals(b)  # a workbook's numbers are the CSV's


def test_a_preamble_above_the_header_and_parquet(tmp_path):
    log = _write(tmp_path / "trend.csv", _rows(), preamble=["VIMS Data Logger Export", ""])
    assert _analyze(log, tmp_path / "out").exit_code == 0
    import pandas as pd

    frame = pd.read_csv(log, skiprows=2)
    frame.to_parquet(tmp_path / "trendp.parquet")
    result = _analyze(tmp_path / "trendp.parquet", tmp_path / "out")
    assert result.exit_code == 0, result.output
    a = pq.read_table(tmp_path / "out" / "trend.intervals.parquet")
    b = pq.read_table(tmp_path / "out" / "trendp.intervals.parquet")
    assert a.drop_columns([]).equals(b)


def test_month_first_times_with_monthfirst(tmp_path):
    rows = [r.replace("22/03/23", "03/22/23") for r in _rows()]
    log = _write(tmp_path / "trend.csv", rows)
    result = _analyze(log, tmp_path / "out", "--monthfirst")
    assert result.exit_code == 0, result.output
    assert _summary(tmp_path / "out", "trend")["input"]["first"] == "2023-03-22T06:00:00Z"


# -- a trend export's own problems ------------------------------------------------------------


def test_check_reports_rows_that_cannot_summarise_their_interval(tmp_path):
    rows = _rows(minutes=12)
    rows[5] = "22/03/23 06:01,Right Front Suspension Cylinder,0,5700,6400,6000,6010"
    rows[9] = "22/03/23 06:02,Right Front Suspension Cylinder,60,6400,5700,6000,6010"
    rows[13] = "22/03/23 06:03,Right Front Suspension Cylinder,60,5700,6400,7000,6010"
    del rows[16 * 1 + 4 * 4 : 16 * 1 + 4 * 6]  # intervals 06:08 and 06:09 missing
    rows = [r for r in rows if not (r.startswith("22/03/23 06:11") and "Left Rear" in r)]
    log = _write(tmp_path / "trend.csv", rows)
    result = runner.invoke(app, ["check", str(log)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "Samples 0: the row summarises nothing" in text
    assert "Min above Max" in text
    assert "a Mean outside Min..Max" in text
    assert "2 intervals missing (180 s between two intervals of 60 s)" in text
    assert "Left Rear Suspension Cylinder is missing in 1 of 10 intervals" in text
    assert "line 7" in text or "7 " in text  # the file's line of the Samples-0 row
    strict = runner.invoke(app, ["check", str(log), "--strict"])
    assert strict.exit_code == 1


def test_a_repeated_row_costs_only_itself(tmp_path):
    rows = _rows()
    rows.insert(3, rows[2])
    log = _write(tmp_path / "trend.csv", rows)
    result = _analyze(log, tmp_path / "out")
    assert result.exit_code == 0
    summary = _summary(tmp_path / "out", "trend")
    assert summary["quality"]["problems"]["duplicate-time"] == 1


def test_no_strut_parameter_names_the_parameters_found(tmp_path):
    rows = [f"22/03/23 06:0{m},Engine Load,60,1,2,1.5,1.5" for m in range(5)]
    log = _write(tmp_path / "trend.csv", rows)
    result = _analyze(log, tmp_path / "out")
    assert result.exit_code == 1
    text = " ".join(result.output.split())
    assert "no LF, RF, LR, RR parameter in the trend export (parameters: Engine Load)" in text


def test_psi_values_under_no_unit_are_named_psi(tmp_path):
    psi = 1 / 6.894757
    log = _write(
        tmp_path / "trend.csv",
        _rows(base=tuple(round(p * psi, 1) for p in (6000, 6000, 8000, 8000))),
    )
    result = runner.invoke(app, ["check", str(log), "--strict"])
    assert result.exit_code == 1
    assert "psi" in result.output and "--units psi" in " ".join(result.output.split())
    fixed = runner.invoke(
        app, ["check", str(log), "--units", "psi", "--strict", "--timezone", "UTC"]
    )
    assert fixed.exit_code == 0, fixed.output


# -- long intervals, oil sand, sample ----------------------------------------------------------


def test_intervals_too_long_for_cycles_say_so(tmp_path):
    made = runner.invoke(
        app,
        ["sample", "--duration", "20000", "--layout", "trend", "--interval", "600"]
        + ["--out", str(tmp_path / "t.csv")],
    )
    assert made.exit_code == 0, made.output
    result = _analyze(tmp_path / "t.csv", tmp_path / "out")
    assert result.exit_code == 0
    text = " ".join(result.output.split())
    assert "no haul cycles: intervals of 600 s are too long" in text
    assert not (tmp_path / "out" / "t.cycles.csv").exists()
    summary = _summary(tmp_path / "out", "t")
    assert summary["cycles"] == {
        "count": 0,
        "note": "intervals of 600 s are too long to tell a loading from a dump (at most 300 s)",
    }


def test_sample_interval_needs_the_trend_layout(tmp_path):
    result = runner.invoke(app, ["sample", "--interval", "30", "--out", str(tmp_path / "x.csv")])
    assert result.exit_code == 2
    assert "--interval is the trend layout's" in result.output
    faults = runner.invoke(
        app,
        ["sample", "--layout", "trend", "--fault", "gap", "--out", str(tmp_path / "x.csv")],
    )
    assert faults.exit_code == 2 and "wide logs only" in faults.output


def test_sample_trend_seconds_interval_writes_seconds_in_its_times(tmp_path):
    made = runner.invoke(
        app,
        ["sample", "--cycles", "1", "--layout", "trend", "--interval", "30"]
        + ["--out", str(tmp_path / "t.csv")],
    )
    assert made.exit_code == 0
    second = (tmp_path / "t.csv").read_text().splitlines()[1]
    assert second.startswith("04/03/24 06:00:00,Left Front Suspension Cylinder,30,")


@pytest.mark.parametrize(("interval", "bound"), [(60, 0.35), (10, 0.05)])
def test_oil_sand_on_intervals_against_the_1hz_model(tmp_path, interval, bound):
    """The approximation's error, measured: the largest permanent ground strain and rut
    depth of each position from trend intervals against the 1 Hz analysis of the same
    truck. Measured on six cycles (seeds 1 and 2): -17 % to +28 % at 60 s (a stop's
    length is rounded to whole intervals), within 2 % at 10 s; sinkage and ground stress
    within 4 % and 0.3 % (docs/model.md, "Trend exports")."""
    for layout, name in (("wide", "s.csv"), ("trend", "t.csv")):
        made = runner.invoke(
            app,
            ["sample", "--cycles", "6", "--seed", "1", "--layout", layout]
            + (["--interval", str(interval)] if layout == "trend" else [])
            + ["--out", str(tmp_path / name)],
        )
        assert made.exit_code == 0
        result = _analyze(
            tmp_path / name, tmp_path / "out", "--ground", "oilsand", "--seconds", "none", "-q"
        )
        assert result.exit_code == 0, result.output
    second, trend = (_summary(tmp_path / "out", s)["positions"] for s in ("s", "t"))
    for p in ("LF", "RF", "LR", "RR"):
        for key in ("max_ground_strain_permanent", "max_rut_depth_m"):
            error = trend[p][key] / second[p][key] - 1
            assert abs(error) < bound, (p, key, error)
        sinkage = trend[p]["max_sinkage_m"] / second[p]["max_sinkage_m"] - 1
        assert abs(sinkage) < (0.05 if interval == 60 else 0.005), (p, sinkage)


def test_oil_sand_without_speed_needs_a_ground_mode(tmp_path):
    log = _write(tmp_path / "trend.csv", _rows())
    result = _analyze(log, tmp_path / "out", "--ground", "oilsand")
    assert result.exit_code == 1  # found in the log: its problem, not the command line's
    assert "no Ground Speed parameter" in " ".join(result.output.split())
    ok = _analyze(log, tmp_path / "out", "--ground", "oilsand", "--ground-mode", "standing")
    assert ok.exit_code == 0, ok.output
    table = pq.read_table(tmp_path / "out" / "trend.intervals.parquet")
    assert table["standing"].to_pylist()[0] is True
    assert table["ground_strain_permanent_min"].null_count == table.num_rows
    permanent = table.filter(pc.equal(table["position"], "LF"))["ground_strain_permanent_mean"]
    assert np.all(np.diff(permanent.to_numpy()) > 0)  # one stop: the rut deepens


def test_a_trend_run_replaces_a_1hz_run_of_the_same_stem(tmp_path):
    made = runner.invoke(app, ["sample", "--cycles", "1", "--out", str(tmp_path / "log.csv")])
    assert made.exit_code == 0
    assert _analyze(tmp_path / "log.csv", tmp_path / "out", "-q").exit_code == 0
    assert (tmp_path / "out" / "log.seconds.parquet").exists()
    _write(tmp_path / "log.csv", _rows())
    assert _analyze(tmp_path / "log.csv", tmp_path / "out", "-q").exit_code == 0
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["log.events.csv", "log.intervals.parquet", "log.summary.json"]


def test_batch_takes_a_trend_export_beside_1hz_logs_and_skips_it_when_up_to_date(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    _write(logs / "a_trend.csv", _rows())
    runner.invoke(app, ["sample", "--cycles", "1", "--out", str(logs / "b.csv")])
    first = runner.invoke(app, ["batch", str(logs), "--out", str(tmp_path / "out"), "-j", "1"])
    assert first.exit_code == 0, first.output
    again = runner.invoke(app, ["batch", str(logs), "--out", str(tmp_path / "out"), "-j", "1"])
    assert "0 analyzed, 2 up to date" in again.output


def _xlsx(path, sheets: dict):
    """A workbook of text and number cells, one sheet per item, in order."""
    main = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
    rel = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
    pkg = "http://schemas.openxmlformats.org/package/2006/relationships"
    with zipfile.ZipFile(path, "w") as z:
        names = list(sheets)
        z.writestr(
            "[Content_Types].xml",
            '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
            '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.'
            'relationships+xml"/><Default Extension="xml" ContentType="application/xml"/>'
            '<Override PartName="/xl/workbook.xml" ContentType="application/vnd.'
            'openxmlformats-officedocument.spreadsheetml.sheet.main+xml"/>'
            + "".join(
                f'<Override PartName="/xl/worksheets/sheet{i + 1}.xml" ContentType="application/'
                'vnd.openxmlformats-officedocument.spreadsheetml.worksheet+xml"/>'
                for i in range(len(names))
            )
            + "</Types>",
        )
        z.writestr(
            "_rels/.rels",
            f'<Relationships xmlns="{pkg}"><Relationship Id="rId1" Type="{rel}/officeDocument"'
            ' Target="xl/workbook.xml"/></Relationships>',
        )
        z.writestr(
            "xl/workbook.xml",
            f'<workbook xmlns="{main}" xmlns:r="{rel}"><sheets>'
            + "".join(
                f'<sheet name="{n}" sheetId="{i + 1}" r:id="rId{i + 1}"/>'
                for i, n in enumerate(names)
            )
            + "</sheets></workbook>",
        )
        z.writestr(
            "xl/_rels/workbook.xml.rels",
            f'<Relationships xmlns="{pkg}">'
            + "".join(
                f'<Relationship Id="rId{i + 1}" Type="{rel}/worksheet" '
                f'Target="worksheets/sheet{i + 1}.xml"/>'
                for i in range(len(names))
            )
            + "</Relationships>",
        )
        for i, rows in enumerate(sheets.values()):
            cells = []
            for r, row in enumerate(rows):
                out = []
                for value in row:
                    try:
                        float(value)
                        out.append(f"<c><v>{value}</v></c>")
                    except ValueError:
                        out.append(f'<c t="inlineStr"><is><t>{value}</t></is></c>')
                cells.append(f'<row r="{r + 1}">{"".join(out)}</row>')
            z.writestr(
                f"xl/worksheets/sheet{i + 1}.xml",
                f'<worksheet xmlns="{main}"><sheetData>{"".join(cells)}</sheetData></worksheet>',
            )
    return path


def test_reports_of_a_trend_export_say_what_intervals_can_tell(tmp_path):
    log = _write(tmp_path / "trend.csv", _rows(extra=(("Ground Speed", "60,0,31.2,18.5,19"),)))
    result = _analyze(log, tmp_path / "out", "--plot", "--report", "-q")
    assert result.exit_code == 0, result.output
    out = tmp_path / "out"
    assert (out / "trend.intervals.png").stat().st_size > 10_000
    markdown = (out / "trend.report.md").read_text()
    assert "a trend export, 10 intervals of 60 s" in markdown
    assert "## What intervals can and cannot tell" in markdown
    assert "bottoming (intervals)" in markdown
    page = (out / "trend.report.html").read_text()
    assert "a trend export: 10 intervals of 60 s" in page
    assert "Not said at this resolution" in page


def test_the_intervals_figure_draws_each_position_and_the_threshold():
    import pandas as pd

    from haulcli.reports import figures

    times = pd.date_range("2023-03-22T06:00Z", periods=5, freq="60s").repeat(4)
    table = pd.DataFrame(
        {
            "time": times,
            "interval_s": 60.0,
            "position": ["LF", "RF", "LR", "RR"] * 5,
            "pressure_kpa_min": 5000.0,
            "pressure_kpa_mean": 6000.0,
            "pressure_kpa_max": 7000.0,
            "stroke_m_min": 0.02,
            "stroke_m_mean": 0.1,
            "stroke_m_max": 0.15,
            "bottoming_reached": [True] + [False] * 19,
        }
    )
    fig = figures.intervals(table, {"log": "t.csv", "truck": "cat-797b"}, 0.025, 60.0)
    stroke_lf = fig.axes[1]
    assert stroke_lf.get_title(loc="right") == "1 interval bottoming"
    assert any(line.get_linestyle() == "--" for line in stroke_lf.get_lines())
    assert fig.axes[3].get_title(loc="right") == "no bottoming"


# -- found by a trial on exports made without haulcli's code (a 793F-class truck) -----------


def _loaded_rows(minutes=30, load_at=(5, 6, 7, 8, 9, 10, 11, 12), fmt="22/03/23 06:{m:02d}"):
    """An empty truck (6/8 MPa) loaded (15/30 MPa) over the minutes ``load_at``, moving at
    25 km/h on both legs but for a stop before the loading."""
    rows = []
    for m in range(minutes):
        loaded = m in load_at
        time = fmt.format(m=m)
        for name, (empty, full) in zip(
            STRUTS.values(),
            ((6000, 15000), (6000, 15000), (8000, 30000), (8000, 30000)),
            strict=True,
        ):
            p = full if loaded else empty
            rows.append(f"{time},{name},60,{p - 200},{p + 300},{p},{p + 10}")
        speed = "0,0,0,0" if m in (3, 4) else "20,30,25,25"
        rows.append(f"{time},Ground Speed,60,{speed}")
    return rows


def test_month_first_dates_with_a_day_above_12_are_read_without_being_told(tmp_path):
    rows = [r.replace("22/03/23", "03/22/23") for r in _rows()]
    log = _write(tmp_path / "trend.csv", rows)
    result = _analyze(log, tmp_path / "out")
    assert result.exit_code == 0, result.output
    summary = _summary(tmp_path / "out", "trend")
    assert summary["input"]["first"] == "2023-03-22T06:00:00Z"
    assert summary["input"]["date_order"] is None


def test_ambiguous_dates_are_read_day_first_and_a_month_jump_names_monthfirst(tmp_path):
    """03/04/23 23:59 then 03/05/23 00:00, month first: read day first (nothing tells),
    the night's midnight is a jump of a month, and the gap says what to pass."""
    rows = [
        f"{day} {clock},{name},60,5700,6400,6000,6010"
        for day, clock in (("03/04/23", "23:58"), ("03/04/23", "23:59"), ("03/05/23", "00:00"))
        for name in STRUTS.values()
    ]
    log = _write(tmp_path / "trend.csv", rows)
    result = runner.invoke(app, ["check", str(log), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["input"]["date_order"].startswith("day first, assumed")
    [gap] = [p for p in summary["problems"] if p["kind"] == "gap"]
    assert "jump 29 days: are they month first? (pass --monthfirst)" in gap["message"]
    told = runner.invoke(app, ["check", str(log), "--monthfirst", "--json"])
    assert json.loads(told.stdout)["quality"]["problems"]["gap"] == 0


def test_a_gap_inside_a_haul_leaves_one_cycle_partial_and_uncounted(tmp_path):
    rows = _loaded_rows(minutes=40, load_at=(5, 6, 7, 8, 9, 10, 11, 12, 25, 26, 27, 28, 29))
    whole = _write(tmp_path / "whole.csv", rows)
    holed = _write(tmp_path / "holed.csv", [r for r in rows if not r.startswith("22/03/23 06:08")])
    for log in (whole, holed):
        assert _analyze(log, tmp_path / "out", "-q").exit_code == 0
    a = pq.read_table(tmp_path / "out" / "whole.cycles.parquet").to_pandas()
    b = pq.read_table(tmp_path / "out" / "holed.cycles.parquet").to_pandas()
    assert len(a) == len(b) == 2  # the gap does not split the first cycle
    assert not a["partial"][0] and a["loading_s"][0] == 60
    assert b["partial"][0] and np.isnan(b["loading_s"][0]) and b["policy"].isna()[0]
    assert np.isclose(a["payload_t"][0], b["payload_t"][0])
    assert _summary(tmp_path / "out", "holed")["cycles"]["payload"]["loads"] == 1


def test_payload_at_300_s_intervals_is_right_or_not_told(tmp_path):
    """The payload is taken over intervals loaded throughout (moving, else standing), so
    a 300 s interval holding part of the loading or the dump never pulls it down; where a
    cycle's loaded haul is shorter than that (the sample truck's five minutes), its
    payload is not told at all."""
    paths = {}
    for layout, name in (("wide", "s.parquet"), ("trend", "t.csv")):
        args = ["sample", "--duration", "40000", "--seed", "4", "--layout", layout]
        args += ["--interval", "300"] if layout == "trend" else []
        assert runner.invoke(app, [*args, "--out", str(tmp_path / name)]).exit_code == 0
        assert _analyze(tmp_path / name, tmp_path / "out", "--seconds", "none", "-q").exit_code == 0
        paths[layout] = tmp_path / "out" / f"{name.split('.')[0]}.cycles.parquet"
    second = pq.read_table(paths["wide"]).to_pandas()
    trend = pq.read_table(paths["trend"]).to_pandas()
    second = second[second["loading_s"] > 0].dropna(subset=["payload_t"])
    trend = trend[trend["loading_s"] > 0].dropna(subset=["payload_t"])
    assert len(trend) >= 8 and len(second) > 40  # the rest: not told, none wrong
    # Each counted trend load against the 1 Hz load that starts nearest it.
    nearest = np.abs(
        trend["start"].to_numpy()[:, None] - second["start"].to_numpy()[None, :]
    ).argmin(axis=1)
    error = trend["payload_t"].to_numpy() / second["payload_t"].to_numpy()[nearest] - 1
    # Measured: -6 % to +0.1 % (a 1 Hz cycle's payload is its loaded travel's mean; the
    # interval's, the median of the intervals loaded throughout, some of them slow).
    assert np.max(np.abs(error)) < 0.07, error


def test_payload_calibration_onboard_is_fitted_on_a_trend_export(tmp_path):
    made = runner.invoke(
        app, ["sample", "--cycles", "6", "--layout", "trend", "--out", str(tmp_path / "t.csv")]
    )
    assert made.exit_code == 0
    result = _analyze(tmp_path / "t.csv", tmp_path / "out", "--payload-calibration", "onboard")
    assert result.exit_code == 0, result.output
    calibration = _summary(tmp_path / "out", "t")["cycles"]["payload_calibration"]
    assert calibration["requested"] == "onboard" and calibration["source"] == "onboard"
    assert calibration["cycles"] >= 3


@pytest.mark.parametrize("layout", ["wide", "trend"])
def test_a_truck_unlike_the_profile_is_named_by_its_on_board_payload(tmp_path, layout):
    """Strut pressures 1.6 times the profile truck's against the same on-board payload:
    the payload reads far above the meter, and the run says the profile is in doubt."""
    import pandas as pd

    sample = tmp_path / "s.csv"
    made = runner.invoke(app, ["sample", "--cycles", "5", "--seed", "2", "--out", str(sample)])
    assert made.exit_code == 0
    frame = pd.read_csv(sample)
    struts = [c for c in frame.columns if "Suspension" in c]
    frame[struts] = (frame[struts] * 1.6).round(1)
    heavy = tmp_path / "heavy.csv"
    frame.to_csv(heavy, index=False)
    if layout == "trend":
        from haulcli.synth import cycles as synth

        frame["ReadTime"] = pd.to_datetime(frame["ReadTime"])
        trend = pd.concat(list(synth.to_trend(iter([frame]), 60)))
        trend.to_csv(heavy, index=False)
    result = _analyze(heavy, tmp_path / "out", "--seconds", "none")
    assert result.exit_code == 0, result.output
    note = _summary(tmp_path / "out", "heavy")["cycles"]["payload"]["profile_note"]
    # The empty truck too weighs far more than the profile's: that note comes first.
    assert note.startswith("the log's empty truck weighs") or layout == "trend"
    assert "the strut payload reads +" in note
    assert "the truck profile (cat-797b) may not be this truck's" in note
    said = " ".join(result.stderr.split())  # rich wraps a long path's line
    assert "Warning: " in said and "may not be this truck's" in said
    fitted = _analyze(heavy, tmp_path / "fit", "--payload-calibration", "onboard", "-q")
    assert fitted.exit_code == 0
    # Fitted to the on-board channel, the payload is no longer in doubt; the empty truck,
    # 1.6 times the profile's on its struts, still is (its strokes are the profile's).
    fitted_note = _summary(tmp_path / "fit", "heavy")["cycles"]["payload"]["profile_note"]
    assert fitted_note is None or "the strut payload reads" not in fitted_note
    _analyze(sample, tmp_path / "plain", "--seconds", "none", "-q")
    assert _summary(tmp_path / "plain", "s")["cycles"]["payload"]["profile_note"] is None


def test_a_trend_export_of_several_machines_needs_machine(tmp_path):
    rows = [f"{r.split(',', 1)[0]},797B-0{k},{r.split(',', 1)[1]}" for k in (1, 2) for r in _rows()]
    log = _write(
        tmp_path / "two.csv", rows, header="ReadTime,Machine,Parameter,Samples,Min,Max,Mean,Median"
    )
    result = _analyze(log, tmp_path / "out")
    assert result.exit_code == 1
    text = " ".join(result.output.split())
    assert (
        "the trend export holds several machines (797B-01, 797B-02); pick one with --machine"
        in text
    )
    one = _analyze(log, tmp_path / "out", "--machine", "797B-02", "-q")
    assert one.exit_code == 0, one.output


def test_an_export_read_in_batches_of_a_few_rows_gives_the_same_files(tmp_path, monkeypatch):
    """A trend export is read a batch at a time (a year's in bounded memory), what one
    batch leaves carried to the next: batches of a few rows, so that their borders fall
    inside a cycle, at a gap, at a clock step back and between an interval's rows, give
    the files of one batch byte for byte, problems and all (CSV and Parquet)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    from haulcli.io import trend

    rows = _loaded_rows(minutes=40, load_at=(5, 6, 7, 8, 9, 10, 11, 12, 25, 26, 27, 28, 29))
    rows = [r for r in rows if not r.startswith("22/03/23 06:18")]  # a gap
    rows = [r.replace("22/03/23 06:33", "22/03/23 06:31") for r in rows]  # a clock step
    rows[7] = rows[7].replace(",60,", ",six,")  # text in a number
    rows[41] = "," + rows[41].split(",", 1)[1]  # a blank time
    rows.insert(60, rows[59])  # a repeated row
    rows[90:90] = [f"22/03/23 06:{m:02d},Engine Load,60,1,2,1.5,1.5" for m in (17, 18)]
    log = _write(tmp_path / "trend.csv", rows)
    table = pacsv.read_csv(log, convert_options=pacsv.ConvertOptions(strings_can_be_null=True))
    pq.write_table(table.cast(pa.schema([(n, pa.string()) for n in table.column_names])),
                   tmp_path / "trend.parquet")  # fmt: skip
    outputs = {}
    for block, batch in ((None, None), (160, 3)):
        if block is not None:
            monkeypatch.setattr(trend, "CSV_BLOCK_BYTES", block)
            monkeypatch.setattr(trend, "BATCH_ROWS", batch)
        for name in ("trend.csv", "trend.parquet"):
            out = tmp_path / f"out_{block}_{name}"
            result = _analyze(tmp_path / name, out)
            assert result.exit_code == 0, result.output
            outputs[(block, name)] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    assert len(log.read_bytes()) // 160 > 25  # borders in every stretch of the export
    for name in ("trend.csv", "trend.parquet"):
        one, many = outputs[(None, name)], outputs[(160, name)]
        assert sorted(one) == sorted(many)
        for file in one:
            assert one[file] == many[file], file
        summary = json.loads(one["trend.summary.json"])
        counts = summary["quality"]["problems"]
        # 06:18 dropped, 06:33 stepped back onto 06:31 (its rows repeats of 06:31's)
        assert counts["gap"] == 2 and counts["duplicate-time"] >= 5
        assert counts["text-in-number"] == 1 and counts["unreadable-time"] == 1
        assert summary["cycles"]["count"] == 2
