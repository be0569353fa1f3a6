"""Options that take one of a fixed set of values: typer lists them and refuses the rest."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES, wide_log

from haulcli.contract import round_number

DOCS = Path(__file__).resolve().parents[1] / "docs" / "cli.md"
FAULTS = (
    "'missing-sample', 'non-positive', 'implausible', 'text-in-number', 'duplicate-time', "
    "'time-backwards', 'gap', 'truncated-line', 'all'"
)


def _analyze(*args):
    return ["analyze", SAMPLES / "cycle.csv", "--out", "{out}", *args]


@pytest.mark.parametrize(
    ("args", "option", "value", "choices"),
    [
        (_analyze("--format", "bogus"), "--format", "bogus", "'parquet', 'csv'"),
        (_analyze("--format", "xlsx"), "--format", "xlsx", "'parquet', 'csv'"),
        (_analyze("--ground", "clay"), "--ground", "clay", "'rigid', 'oilsand'"),
        (_analyze("--ground-mode", "parked"), "--ground-mode", "parked", "'standing', 'moving'"),
        (_analyze("--units", "atm"), "--units", "atm", "'kpa', 'psi', 'bar', 'mpa'"),
        (["check", SAMPLES / "cycle.csv", "--units", "atm"], "--units", "atm", "'kpa', 'psi'"),
        (["sample", "--out", "{out}/s.csv", "--layout", "tall"], "--layout", "tall", "'wide'"),
        (["sample", "--out", "{out}/s.csv", "--fault", "meteor"], "--fault", "meteor", FAULTS),
        (
            ["simulate", "--load", "1g", "--position", "XX", "--out", "{out}"],
            "--position",
            "XX",  # positions are read in either case: the choices are listed folded
            "'lf', 'rf', 'lr', 'rr'",
        ),
    ],
)
def test_a_value_not_among_the_choices_exits_2_listing_them(
    run, tmp_path, args, option, value, choices
):
    out = tmp_path / "out"
    result = run(*(str(a).format(out=out) for a in args))
    assert result.exit_code == 2, result.output
    assert f"Invalid value for '{option}'" in result.stderr
    assert f"'{value}' is not one of {choices}" in result.stderr
    assert result.stdout == ""
    assert not out.exists()  # refused before anything was written


def _words(text: str) -> str:
    """Help text without its box and line breaks, so wrapped phrases read whole."""
    return " ".join(text.replace("│", " ").split())


@pytest.mark.parametrize(
    ("command", "shown"),
    [
        (
            ["analyze"],
            ["--seconds", "<parquet|csv|none>", "<rigid|oilsand>", "<standing|moving>", "<kpa|psi"],
        ),
        (["check"], ["<kpa|psi|bar|mpa>", "CHANNEL=COLUMN"]),
        # the layouts and scenarios named in their help, their hints short enough for 80
        # columns (tests/test_narrow.py)
        (
            ["sample"],
            ["--layout LAYOUT wide: VIMS columns; long:", "trend: a VIMS trend export"]
            + ["--scenario SCENARIO field:", "missing-sample, non-positive", "truncated-line, all"],
        ),
        (["simulate"], ["<LF|RF|LR|RR>", "[default: LR]"]),
    ],
)
def test_help_and_the_reference_list_the_choices(run, command, shown):
    result = run(*command, "--help")
    assert result.exit_code == 0
    help_text = _words(result.stdout)
    section = DOCS.read_text(encoding="utf-8").split(f"## `haulcli {' '.join(command)}`")[1]
    section = _words(section.split("\n## ")[0])
    for text in shown:
        assert text in help_text, text
        assert text in section, text


def test_choices_reach_the_library_as_plain_strings(run, tmp_path):
    log = wide_log(tmp_path / "nospeed.csv")
    result = run(
        "analyze", log, "--out", tmp_path, "--ground", "oilsand", "--ground-mode", "standing",
        "--format", "csv", "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    parameters = json.loads(result.stdout)["parameters"]
    assert (parameters["ground"], parameters["ground_mode"]) == ("oilsand", "standing")
    seconds = pd.read_csv(tmp_path / "nospeed.seconds.csv")
    assert len(seconds) == 4 * 20 and seconds.sinkage_m.notna().all()


def test_units_are_read_in_either_case(run, tmp_path):
    psi = np.full(30, 2300.0)
    log = wide_log(tmp_path / "psi.csv", [psi / 1.6, psi / 1.6, psi, psi], n=30)
    result = run("check", log, "--units", "PSI", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["input"]["units"] == {"LF": "psi", "RF": "psi", "LR": "psi", "RR": "psi"}
    result = run("analyze", log, "--out", tmp_path / "o", "--units", "psi", "--json")
    lr = json.loads(result.stdout)["positions"]["LR"]
    assert lr["max_pressure_kpa"] == round_number(2300.0 * 6.894757293168361, "max_pressure_kpa")


def test_sample_faults_are_the_chosen_ones(run, tmp_path):
    log = tmp_path / "two.csv"
    result = run("sample", "--out", log, "--fault", "gap", "--fault", "duplicate-time")
    assert result.exit_code == 0, result.output
    clean = tmp_path / "clean.csv"
    assert run("sample", "--out", clean).exit_code == 0
    rows = len(clean.read_text().splitlines()) - 1
    assert result.stdout.strip() == f"wrote {log}: {rows} rows"  # the rows before the faults
    data = json.loads(run("check", log, "--json").stdout)
    assert sorted(p["kind"] for p in data["problems"]) == ["duplicate-time", "gap"]


def test_sample_layout_long(run, tmp_path):
    log = tmp_path / "long.csv"
    assert run("sample", "--out", log, "--layout", "long").exit_code == 0
    frame = pd.read_csv(log)
    assert list(frame.columns) == ["Timestamp", "Name", "Field", "Value"]


@pytest.mark.parametrize("args", [["--cycles", "0"], ["--seconds", "-5"]])
def test_sample_counts_must_be_at_least_1(run, tmp_path, args):
    result = run("sample", "--out", tmp_path / "s.csv", *args)
    assert result.exit_code == 2
    assert f"Invalid value for '{args[0]}'" in result.stderr
    assert "greater than or equal to 1" in result.stderr
    assert not (tmp_path / "s.csv").exists()
