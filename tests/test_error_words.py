"""The library's errors speak of options by their keyword (``ground_mode='standing'``),
never by a command-line flag; the command line says the flag (``--ground-mode
standing``). Problems a log's data has (``ReadError``, the problems of a summary) are
outputs, written as the command line words them."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from haulcli.cli._common import error_text
from haulcli.errors import HaulError, UsageError

ROOT = Path(__file__).resolve().parents[1] / "haulcli"
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]+")
#: Errors raised to the caller (ReadError is a log's problem, kept with its data).
RAISED = {"HaulError", "UsageError"}


def flags_in_raised_errors(source: str) -> list[str]:
    """``raise HaulError(...)`` / ``raise UsageError(...)`` whose text names a flag."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not (isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call)):
            continue
        name = getattr(node.exc.func, "id", getattr(node.exc.func, "attr", None))
        if name not in RAISED:
            continue
        for part in ast.walk(node.exc):
            if isinstance(part, ast.Constant) and isinstance(part.value, str):
                if FLAG.search(part.value):
                    found.append(f"line {node.lineno}: {part.value.strip()[:70]}")
    return found


def test_no_error_the_library_raises_names_a_flag():
    found = {}
    for path in sorted(ROOT.rglob("*.py")):
        if "cli" in path.relative_to(ROOT).parts:
            continue
        bad = flags_in_raised_errors(path.read_text(encoding="utf-8"))
        if bad:
            found[str(path.relative_to(ROOT))] = bad
    assert not found, found


def test_the_scan_finds_a_flag_in_a_raised_error():
    planted = 'raise UsageError("pass --ground-mode standing")\nraise HaulError(f"x {y}: --out")'
    assert len(flags_in_raised_errors(planted)) == 2
    assert not flags_in_raised_errors("raise UsageError(\"pass ground_mode='standing'\")")


@pytest.mark.parametrize(
    ("error", "said"),
    [
        (
            UsageError("pass ground_mode='standing' or ground_mode='moving'", field="ground_mode"),
            "pass --ground-mode standing or --ground-mode moving",
        ),
        (
            UsageError("reference='log': no standing seconds", field="reference"),
            "--reference log: no standing seconds",
        ),
        (UsageError("out x.txt: not a log", field="out"), "--out x.txt: not a log"),
        (HaulError("or pass strict=True"), "or pass --strict"),
        (HaulError("give column_map='payload=COLUMN'"), "give --map payload=COLUMN"),
        (HaulError("log 'a.csv' is not one of the logs given"), "log 'a.csv' is not one"),
        # user data that looks like a keyword is left as it is
        (HaulError("runs/a.csv: cannot be read: 12:00,note='late',x"), "note='late'"),
        (HaulError("logs/speed='fast'.csv: no data row"), "logs/speed='fast'.csv"),
        (HaulError("cell 'enabled=True' in column flags"), "cell 'enabled=True'"),
    ],
)
def test_the_command_line_says_the_flags_of_the_keywords(error, said):
    assert said in error_text(error)
