"""What an engineer expects: the results as an Excel workbook (a sheet a table, units in
the header row), pressures in the user's units, and the figures from the API."""

from __future__ import annotations

import csv

import pytest
from python_calamine import CalamineWorkbook

from haulcli import api
from haulcli.contract import PRESSURE_UNITS, display_pressure, unit_of

SHEETS = ["cycles", "events", "policy", "struts", "road places"]


def _sheets(path) -> dict[str, list[list]]:
    book = CalamineWorkbook.from_path(str(path))
    return {name: book.get_sheet_by_name(name).to_python() for name in book.sheet_names}


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    logs = tmp_path_factory.mktemp("logs")
    for seed, scenario in ((5, "overload"), (6, "leak")):
        api.sample(logs / f"T{seed}.csv", cycles=2, seed=seed, scenario=scenario)
    out = tmp_path_factory.mktemp("out")
    api.batch(logs, out=out, jobs=1)
    return out


def test_units_come_from_the_column_names():
    assert unit_of("travel_pressure_kpa_LF") == "kPa" and unit_of("payload_t") == "t"
    assert unit_of("empty_stroke_trend_m_per_day") == "m/day" and unit_of("front_share") == ""
    # 1 psi = 6.894757 kPa (NIST SP 811); 1 bar = 100 kPa
    name, value = display_pressure("peak_pressure_kpa", 26965.5, "psi")
    assert name == "peak_pressure_psi" and value == pytest.approx(3911.02, abs=0.01)
    assert display_pressure("peak_pressure_kpa", 26965.5, "bar")[1] == pytest.approx(269.655)
    assert display_pressure("payload_t", 330.2, "psi") == ("payload_t", 330.2)
    assert PRESSURE_UNITS["kpa"] == 1.0


def test_report_xlsx_writes_a_sheet_a_table_with_units_in_the_header(batch, tmp_path):
    done = api.report(batch, tmp_path, xlsx=True, display_units="psi")
    assert not done.skipped
    for name in ("T5.xlsx", "T6.xlsx", "fleet.xlsx"):
        assert list(_sheets(tmp_path / name)) == SHEETS, name
    log = _sheets(tmp_path / "T5.xlsx")
    assert "peak_pressure_psi [psi]" in log["events"][0]
    cycles = log["cycles"]
    assert "payload_t [t]" in cycles[0] and "travel_pressure_psi_LF [psi]" in cycles[0]
    assert len(cycles) > 2
    assert cycles[1][cycles[0].index("partial")] in (True, False)  # a boolean, not text
    fleet = _sheets(tmp_path / "fleet.xlsx")
    assert fleet["policy"][0][:2] == ["scope", "truck_id"] and len(fleet["policy"]) == 4
    assert len(fleet["struts"]) == 1 + 8
    assert fleet["events"][0][0] == "log"


@pytest.mark.parametrize(("unit", "label"), [("kpa", "kPa"), ("psi", "psi"), ("bar", "bar")])
def test_a_workbook_s_pressures_are_in_the_user_s_unit(batch, tmp_path, unit, label):
    from haulcli.contract import LogOutputs
    from haulcli.reports.workbook import log_workbook

    paths = LogOutputs.beside(batch / "T5.summary.json")
    log = _sheets(log_workbook(paths, tmp_path / "T5.xlsx", unit))
    header = log["events"][0]
    assert "min_stroke_m [m]" in header and "duration_s [s]" in header
    column = header.index(f"peak_pressure_{unit} [{label}]")
    with (batch / "T5.events.csv").open(encoding="utf-8") as fh:
        events = list(csv.DictReader(fh))
    assert events  # the overload bottoms out
    expected = [float(e["peak_pressure_kpa"]) / PRESSURE_UNITS[unit] for e in events]
    assert [row[column] for row in log["events"][1:]] == pytest.approx(expected, abs=0.01)


def test_a_text_cell_is_never_a_formula(tmp_path):
    from haulcli.io.writers import write_workbook

    write_workbook(tmp_path / "t.xlsx", [("logs", ["log"], [{"log": "=HYPERLINK(1)"}])])
    assert _sheets(tmp_path / "t.xlsx")["logs"][1] == ["=HYPERLINK(1)"]


def test_the_cli_refuses_an_unknown_display_unit(run, batch):
    result = run("report", batch, "--xlsx", "--display-units", "atm")
    assert result.exit_code == 2
    assert "'atm' is not one of 'kpa', 'psi', 'bar'" in result.stderr


def test_result_plot_gives_matplotlib_figures():
    from matplotlib.figure import Figure

    result = api.analyze("sample_logs/cycle.csv")
    figures = result.plot()
    assert {"struts", "tires", "worst", "cycles"} <= set(figures)
    assert all(isinstance(f, Figure) for f in figures.values())
    assert list(result.plot("cycles")) == ["cycles"]
    axes = figures["struts"].axes
    # the stroke is read on a panel's own axis or, on one scale, its right-hand ticks' label
    labels = [a.get_ylabel() for a in axes] + [t.get_text() for a in axes for t in a.texts]
    assert any("stroke [m]" in label for label in labels)
    with pytest.raises(ValueError, match="figure 'nope': expected one of struts"):
        result.plot("nope")


def test_analyze_and_batch_write_workbooks_with_xlsx(run, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    api.sample(logs / "T7.csv", cycles=1, seed=7)
    (logs / "broken.csv").write_text("garbage\n", encoding="utf-8")
    out = tmp_path / "a"
    result = run("analyze", logs / "T7.csv", "--out", out, "--xlsx", "--display-units", "bar")
    assert result.exit_code == 0, result.output
    assert "peak_pressure_bar [bar]" in _sheets(out / "T7.xlsx")["events"][0]
    out = tmp_path / "b"
    result = run("batch", logs, "--out", out, "--jobs", "1", "--xlsx")
    assert result.exit_code == 1  # the broken log: a failure, and no workbook
    assert sorted(p.name for p in out.glob("*.xlsx")) == ["T7.xlsx", "fleet.xlsx"]
    assert list(_sheets(out / "fleet.xlsx")) == SHEETS
