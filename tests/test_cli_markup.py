"""A file or folder name with brackets is printed as it is, never read as rich markup
(``[7]`` or ``[red]`` in a name), in what analyze, check, batch and report say and in
their errors."""

from __future__ import annotations

import re
import shutil

import pytest

from haulcli.synth import cycles as synth

LOG = "truck[7].csv"
BAD = "bad[red].csv"  # a name that is also a markup tag


@pytest.fixture(scope="module")
def bracketed(tmp_path_factory):
    """A folder ``site[b]`` with a good log ``truck[7].csv`` and an empty one."""
    folder = tmp_path_factory.mktemp("names") / "site[b]"
    folder.mkdir()
    synth.write(folder / LOG, 2, 1, scenario="haul")
    (folder / BAD).write_text("")
    return folder


@pytest.fixture
def logs(bracketed, tmp_path):
    copy = tmp_path / "in[blue]"  # a markup tag, were it read as one
    shutil.copytree(bracketed, copy)
    return copy


def _said(result) -> str:
    """stdout and stderr without their white space (rich wraps and centres lines)."""
    return "".join((result.stdout + result.stderr).split())


def _has(result, text: str) -> bool:
    """Whether the command said ``text`` (white space aside)."""
    return "".join(text.split()) in _said(result)


def test_analyze_prints_bracketed_names_intact(run, logs, tmp_path):
    out = tmp_path / "out[x]"
    result = run("analyze", logs / LOG, "--out", out)
    assert result.exit_code == 0, result.output
    assert _has(result, f"{logs / LOG}")  # the table's title: the summary's file
    assert _has(result, f"wrote {out / 'truck[7].'}")
    assert _has(result, f"{out / 'truck[7].summary.json'}")
    failed = run("analyze", logs / BAD, "--out", out)
    assert failed.exit_code == 1
    assert _has(failed, f"Error: {logs / BAD}: the data stopped the analysis")
    assert _has(failed, f"Problems in {logs / BAD}")


def test_check_prints_bracketed_names_intact(run, logs):
    result = run("check", logs / LOG)
    assert result.exit_code == 0, result.output
    assert _has(result, f"{logs / LOG}: columns")
    quality = re.escape(f"{logs / LOG}:") + r"\d+seconds,"  # its data-quality line
    assert re.search(quality, _said(result))
    failed = run("check", logs / BAD, "--json")
    assert failed.exit_code == 1
    assert _has(failed, f"Error: {logs / BAD}: 1 error would stop the analysis")
    missing = run("check", logs / "gone[3].csv")
    assert missing.exit_code != 0
    assert _has(missing, "gone[3].csv")


def test_batch_prints_bracketed_names_intact(run, logs, tmp_path):
    out = tmp_path / "out[x]"
    result = run("batch", logs, "--out", out, "--jobs", "1")
    assert result.exit_code == 1, result.output
    assert _has(result, f"Error: {logs / BAD}: the data stopped the analysis (1 error)")
    assert _has(result, "Logs not analyzed") and _has(result, f"│ {logs / BAD} │")
    assert "truck[7]" in result.stdout  # its truck id, in the policy table
    assert _has(result, f"wrote {out / 'fleet'}/{{")
    again = run("batch", logs, "--out", out, "--jobs", "1")
    assert "1 up to date" in again.stdout and "truck[7]" in again.stdout


def test_report_prints_bracketed_names_intact(run, logs, tmp_path):
    out = tmp_path / "out[x]"
    assert run("analyze", logs / LOG, "--out", out, "-q").exit_code == 0
    result = run("report", out)
    assert result.exit_code == 0, result.output
    assert _has(result, f"wrote {out / 'truck[7].report.html'}")
    # A folder with only the unreadable summary: the good log's report is not drawn again.
    gone = tmp_path / "gone[y]"
    gone.mkdir()
    (gone / "broken[5].summary.json").write_text("{")
    broken = run("report", gone)
    assert broken.exit_code == 1
    assert _has(broken, f"Skipped: {gone / 'broken[5].summary.json'}: not a readable summary")
