"""An 80-column terminal: long names fold or sit on a line of their own, never cut where
they differ; help text wraps at the terminal's width, never at a docstring's line break.

The suite's terminal is 250 columns wide (conftest.py); these tests set 80 explicitly."""

from __future__ import annotations

import json
import re

import pytest
from typer.testing import CliRunner

from haulcli import api
from haulcli.cli import _common, app


@pytest.fixture
def narrow(monkeypatch):
    """Run the CLI as on an 80-column terminal: the consoles read ``COLUMNS`` (80)."""
    monkeypatch.setenv("COLUMNS", "80")
    for console in (_common.console, _common.err_console):
        monkeypatch.setattr(console, "_width", None)

    def invoke(*args):
        runner = CliRunner()
        return runner.invoke(app, [str(a) for a in args], env={"COLUMNS": "80"})

    return invoke


def _column(output: str, index: int) -> str:
    """The text of a table's column ``index``, every line's piece of it joined (a folded
    name is whole again)."""
    pieces = []
    for line in output.splitlines():
        if line.startswith("│"):
            cells = line.split("│")[1:-1]
            if index < len(cells):
                pieces.append(cells[index].strip())
    return "".join(pieces)


def _lines_fit(output: str) -> None:
    assert all(len(line) <= 80 for line in output.splitlines()), output
    assert "…" not in output, output


def test_the_batch_failures_and_policy_tables_fold_long_names(narrow, tmp_path):
    site = tmp_path / "fleet" / "siteA"
    site.mkdir(parents=True)
    names = ["T07_empty_broken_export_from_monday.csv", "T07_empty_broken_export_from_tuesday.csv"]
    for name in names:
        (site / name).write_text("garbage\n", encoding="utf-8")
    api.sample(site / "T07_empty_long_truck_name_for_a_good_log.csv", cycles=1, seed=2)
    result = narrow("batch", tmp_path / "fleet", "--out", tmp_path / "out", "--jobs", "1")
    assert result.exit_code == 1, result.output
    _lines_fit(result.output)
    logs = _column(result.output.split("Logs not analyzed")[1].split("payload policy")[0], 0)
    for name in names:  # the two differ only at their ends: both whole
        assert f"fleet/siteA/{name}" in logs, logs
    trucks = _column(result.output.split("payload policy")[1], 0)
    assert "T07_empty_long_truck_name_for_a_good_log" in trucks


def test_analyze_puts_the_log_name_on_a_line_of_its_own(narrow, tmp_path):
    path = tmp_path / "T07_empty_with_a_long_descriptive_name.csv"
    api.sample(path, cycles=1, seed=1)
    result = narrow("analyze", path, "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert str(path) in result.stdout.splitlines() or str(path) in result.stdout.replace("\n", "")
    first = result.stdout.splitlines()[0]
    assert str(path).startswith(first.strip())  # whole (folded only past 80 columns)
    assert "T07_empty_with_a_long_descriptive_name.cs\n" not in result.stdout


def test_compare_shows_each_differing_key_whole(narrow, tmp_path):
    keys = ("max_total_strain", "max_total_strain_low", "max_total_strain_time")
    a, b = tmp_path / "a.summary.json", tmp_path / "b.summary.json"
    a.write_text(json.dumps({"positions": {"RR": {k: 1.0 for k in keys}}}), encoding="utf-8")
    b.write_text(json.dumps({"positions": {"RR": {k: 2.0 for k in keys}}}), encoding="utf-8")
    result = narrow("compare", a, b)
    assert result.exit_code == 1, result.output
    _lines_fit(result.stdout)
    what = _column(result.stdout, 0)  # the file's name heads its rows: no file column
    for key in keys:
        assert f"positions.RR.{key}" in what
    assert what.count("positions.RR.") == 3


@pytest.mark.parametrize("words", [["sample"], ["profiles"], ["profiles", "export"]])
def test_help_wraps_at_the_terminal_never_inside_a_value_hint(narrow, words):
    result = narrow(*words, "--help")
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert all(len(line) <= 80 for line in text.splitlines())
    for line in text.splitlines():
        cells = line.strip("│ ").split()
        assert not any(c.startswith("<") and not c.endswith(">") for c in cells), line
        assert not re.match(r"^>", line.strip("│ ")), line
    # a docstring's own line breaks are not kept: the sentence runs on
    flat = " ".join(line.strip("│ ").strip() for line in text.splitlines())
    flat = re.sub(r"\s+", " ", flat)
    if words[0] == "profiles":
        assert "to start your own from: edit it and pass it back with --truck FILE" in flat
        assert not any(line.rstrip(" │").endswith("edit it and") for line in text.splitlines())


def test_the_truck_list_names_every_truck_whole_at_80_columns(narrow):
    """``haulcli profiles`` at 80 columns: every built-in truck's name whole on its line
    (it was ``belaz-751…``), nothing cut to an ellipsis."""
    from haulcli.profiles import available_trucks

    result = narrow("profiles")
    assert result.exit_code == 0, result.output
    assert "…" not in result.output
    assert max(map(len, result.output.splitlines())) <= 80
    names = {line.split("│")[1].strip() for line in result.output.splitlines() if "│" in line}
    assert set(available_trucks()) <= names
