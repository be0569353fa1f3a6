"""``--display-units psi|bar|kpa`` reaches every table a person reads: the terminal's
per-position table, the HTML and Markdown reports (and the workbooks, tested with them);
the files keep kPa. Each pressure shown is the summary's kPa over the unit's kPa
(psi: 6.894757 kPa, NIST SP 811; bar: 100 kPa)."""

from __future__ import annotations

import json
import re

import pytest
from helpers import SAMPLES

from haulcli import api
from haulcli.contract import LogOutputs

KPA = {"psi": 6.894757293168361, "bar": 100.0}


@pytest.fixture(scope="module")
def analyzed(tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    from typer.testing import CliRunner

    from haulcli.cli import app

    result = CliRunner().invoke(
        app, ["analyze", str(SAMPLES / "cycle.csv"), "--out", str(out), "-q"]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(LogOutputs(out, "cycle").summary.read_text(encoding="utf-8"))
    return out, summary


def _shown(kpa: float, unit: str) -> str:
    value = kpa / KPA[unit]
    return f"{value:,.0f}" if unit == "psi" else f"{value:,.1f}"


@pytest.mark.parametrize("unit", ["psi", "bar"])
def test_the_terminal_table_shows_pressures_in_the_unit(run, tmp_path, unit):
    result = run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path, "--display-units", unit)
    assert result.exit_code == 0, result.output
    summary = json.loads(LogOutputs(tmp_path, "cycle").summary.read_text(encoding="utf-8"))
    line = next(x for x in result.stdout.splitlines() if "max press." in x)
    assert f"max press. {unit}" in line and "kPa" not in line
    for entry in summary["positions"].values():
        assert _shown(entry["max_pressure_kpa"], unit) in line
    # the files keep kPa
    assert "max_pressure_kpa" in summary["positions"]["RR"]


@pytest.mark.parametrize("unit", ["psi", "bar", "kpa"])
def test_the_reports_show_pressures_in_the_unit(analyzed, tmp_path, unit):
    out, summary = analyzed
    api.report(out, tmp_path / unit, display_units=unit)
    markdown = (tmp_path / unit / "cycle.report.md").read_text(encoding="utf-8")
    html = (tmp_path / unit / "cycle.report.html").read_text(encoding="utf-8")
    label = {"psi": "psi", "bar": "bar", "kpa": "kPa"}[unit]
    deepest = summary["events"]["worst"][0]["peak_pressure_kpa"]
    rr = summary["positions"]["RR"]["max_pressure_kpa"]
    shown = f"{deepest:,.0f}" if unit == "kpa" else _shown(deepest, unit)
    for text in (markdown, html):
        assert f"{shown} {label}" in text  # the finding: the deepest event's pressure
    assert f"peak pressure ({label})" in markdown and f"max press. ({label})" in markdown
    assert f"peak pressure {label}" in html and f"max press. ({label})" in html
    rr_shown = f"{rr:,.0f}" if unit == "kpa" else _shown(rr, unit)
    row = next(x for x in markdown.splitlines() if x.startswith("| RR |"))
    assert f"| {rr_shown} |" in row
    if unit != "kpa":
        assert not re.search(r"pressure \(kPa\)|press\. \(kPa\)|pressure kPa", markdown + html)


def test_a_unit_the_reports_do_not_know_is_a_usage_error(analyzed, run, tmp_path):
    out, _ = analyzed
    result = run("report", out, "--out", tmp_path, "--display-units", "mpa")
    assert result.exit_code == 2
    assert "mpa" in result.output


def test_a_batch_report_shows_pressures_in_the_unit(run, tmp_path):
    """``batch --report --display-units psi``: each log's report, drawn by the worker
    that analyzed it, and the fleet's page give the pressures in psi."""
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "cycle.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    out = tmp_path / "out"
    result = run(
        "batch", logs, "--out", out, "--report", "--display-units", "psi", "--jobs", "1", "-q"
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(LogOutputs(out, "cycle").summary.read_text(encoding="utf-8"))
    markdown = (out / "cycle.report.md").read_text(encoding="utf-8")
    deepest = summary["events"]["worst"][0]["peak_pressure_kpa"]
    assert f"{_shown(deepest, 'psi')} psi" in markdown
    assert not re.search(r"pressure \(kPa\)|press\. \(kPa\)", markdown)
