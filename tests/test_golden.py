"""Golden outputs of the committed samples (tests/golden, remade by ``make golden``).

Floats are compared within rtol 1e-9 / atol 1e-12 (the same code on another CPU or
numpy build may differ in the last bits); everything else exactly. The comparison is
haulcli's own ``compare``, the one users run in their CI.
"""

import json
import shutil
from pathlib import Path

import pytest
from helpers import SAMPLES

from haulcli.reports.comparison import compare

GOLDEN = Path(__file__).parent / "golden"
RTOL, ATOL = 1e-9, 1e-12


@pytest.mark.parametrize("ground", ["rigid", "oilsand"])
def test_cycle_matches_golden(run, tmp_path, ground):
    result = run(
        "analyze",
        SAMPLES / "cycle.csv",
        "--out",
        tmp_path,
        "--seconds",
        "csv",
        "--ground",
        ground,
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    names = ("seconds.csv", "events.csv", "cycles.csv", "cycles.parquet", "summary.json")
    for name in (f"cycle.{kind}" for kind in names):
        comparison = compare(GOLDEN / ground / name, tmp_path / name, RTOL, ATOL)
        assert comparison.same, comparison.differences


@pytest.mark.parametrize("sample", ["cycle_parquet.parquet", "cycle_long.csv"])
def test_other_layouts_give_the_golden_cycle(run, tmp_path, sample):
    result = run("analyze", SAMPLES / sample, "--out", tmp_path, "--seconds", "csv", "--quiet")
    assert result.exit_code == 0, result.output
    stem = Path(sample).stem
    for kind in ("seconds.csv", "events.csv", "cycles.csv", "cycles.parquet"):
        comparison = compare(
            GOLDEN / "rigid" / f"cycle.{kind}", tmp_path / f"{stem}.{kind}", RTOL, ATOL
        )
        assert comparison.same, comparison.differences
    name = f"{stem}.summary.json"
    assert compare(GOLDEN / "rigid" / name, tmp_path / name, RTOL, ATOL).same


def test_faulty_check_matches_golden(run):
    result = run("check", SAMPLES / "cycle_faulty.csv", "--json")
    assert result.exit_code == 0  # every fault in it costs its sample or line: warnings
    expected = json.loads((GOLDEN / "check" / "cycle_faulty.json").read_text())
    actual = json.loads(result.stdout)
    for problem in expected["problems"] + actual["problems"]:
        problem.pop("file")
    expected["input"].pop("file"), actual["input"].pop("file")
    assert actual == expected


def test_outputs_are_byte_stable(run, tmp_path):
    for out in ("a", "b"):
        for fmt in ("csv", "parquet"):
            result = run(
                "analyze",
                SAMPLES / "cycle.csv",
                "--out",
                tmp_path / out / fmt,
                "--seconds",
                fmt,
                "--ground",
                "oilsand",
                "-q",
            )
            assert result.exit_code == 0
    for path in sorted((tmp_path / "a").rglob("*.*")):
        twin = tmp_path / "b" / path.relative_to(tmp_path / "a")
        assert path.read_bytes() == twin.read_bytes(), path.name


def test_compare_folders_against_golden(run, tmp_path):
    shutil.copytree(GOLDEN / "rigid", tmp_path / "expected")
    for extra in (tmp_path / "expected").glob("cycle_*.summary.json"):
        extra.unlink()
    run("analyze", SAMPLES / "cycle.csv", "--out", tmp_path / "actual", "--seconds", "csv", "-q")
    result = run("compare", tmp_path / "expected", tmp_path / "actual")
    assert result.exit_code == 0, result.output
    # seconds.csv, events.csv, cycles.csv and .parquet, envelopes.parquet, summary.json
    assert "same: 8 files" in result.stdout
