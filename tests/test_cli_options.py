"""The command line over the library: options built by explicit keyword builders, one
name for one meaning (older spellings hidden, with a deprecation note), errors naming
the field they concern, docs/cli.md as --help gives it, and exit codes."""

from __future__ import annotations

import dataclasses
import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import SAMPLES, wide_log

import haulcli
from haulcli import jobs
from haulcli.cli import _options
from haulcli.cli._common import error_text
from haulcli.errors import HaulError, UsageError
from haulcli.io.options import ReadOptions
from haulcli.pipeline import Options

ROOT = Path(__file__).resolve().parents[1]
CYCLE = SAMPLES / "cycle.csv"

# -- the builders --------------------------------------------------------------------------


def test_the_analysis_group_gives_every_field_of_the_options_once():
    analysis = {name: default for name, _, default in _options.ANALYSIS_OPTIONS}
    keywords = _options.analysis_keywords(analysis, passes=2, max_gap=9.0, crs="EPSG:32612")
    assert set(keywords) == {f.name for f in dataclasses.fields(Options)}
    assert (keywords["passes"], keywords["max_gap"], keywords["crs"]) == (2, 9.0, "EPSG:32612")
    assert keywords["ground"] == "rigid" and type(keywords["ground"]) is str  # plain
    assert keywords["segment_m"] == 25.0
    with pytest.raises(KeyError):  # a value the group does not give fails loudly
        _options.analysis_keywords({}, passes=1, max_gap=1.0, crs=None)


def test_the_reading_group_declares_every_read_option_once_with_its_default():
    group = {name: default for name, option, default in _options.READ_OPTIONS if option}
    fields = {f.name: f for f in dataclasses.fields(ReadOptions)}
    assert list(group) == list(fields)  # every field, in the dataclass's order
    for name, default in group.items():
        field = fields[name]
        expected = field.default if field.default is not dataclasses.MISSING else None
        assert default == (expected or None if name == "column_map" else expected), name


def test_the_reading_group_takes_the_place_of_read_and_packs_one_read_options():
    seen = {}

    @_options.reading(positions=False)
    def command(logs: str, read: ReadOptions = _options.READ, max_gap: float = 1.0):
        seen.update(read=read, max_gap=max_gap)

    names = list(inspect.signature(command).parameters)
    assert names[:4] == ["logs", "units", "column_map", "machine"]
    assert names[4] == "max_gap" and "read" not in names
    assert not any(n.startswith("positions") for n in names)
    command("x", strict=True, timezone="America/Edmonton", units=["psi"], max_gap=9.0)
    assert seen["read"] == ReadOptions(strict=True, timezone="America/Edmonton", units=("psi",))
    assert seen["max_gap"] == 9.0
    with pytest.raises(TypeError):  # a command without the read parameter
        _options.reading()(lambda logs: None)


#: A value for each read option, its flag and what ReadOptions holds for it.
READ_VALUES = {
    "units": (["--units", "kpa"], ("kpa",)),
    "column_map": (["--map", "LR=Left Rear Suspension Cylinder"], None),
    "machine": (["--machine", "797B-0412"], "797B-0412"),
    "strict": (["--strict"], True),
    "max_bad_fraction": (["--max-bad-fraction", "0.25"], 0.25),
    "keep_glitches": (["--keep-glitches"], True),
    "timezone": (["--timezone", "America/Edmonton"], "America/Edmonton"),
    "time_format": (["--time-format", "%Y-%m-%d %H:%M:%S"], "%Y-%m-%d %H:%M:%S"),
    "dayfirst": (["--dayfirst"], True),
    "resample": (["--resample", "max"], "max"),
    "delimiter": (["--delimiter", ","], ","),
    "decimal": (["--decimal", "."], "."),
    "sheet": (["--sheet", "Log"], "Log"),
    "skip_rows": (["--skip-rows", "0"], 0),
    "positions": (["--positions", "{positions}"], "{positions}"),
    "positions_tolerance": (["--positions-tolerance", "3"], 3.0),
    "positions_sheet": (["--positions-sheet", "Data"], "Data"),
    "positions_truck": (["--positions-truck", "CAM-07"], "CAM-07"),
    "positions_max_gap": (["--positions-max-gap", "60"], 60.0),
    "positions_offset": (["--positions-offset", "-180"], "-180"),
}
#: The position file's options, which a command reading the log alone does not offer.
POSITIONS_OPTIONS = {f for f in READ_VALUES if f.startswith("positions")}
#: Fields a command does not offer, and why.
NOT_OFFERED = {
    "check": POSITIONS_OPTIONS,  # check reads the log alone
}


def test_every_read_option_field_is_in_the_table_here():
    assert set(READ_VALUES) == {f.name for f in dataclasses.fields(ReadOptions)}


def _positions_file(tmp_path) -> str:
    path = tmp_path / "fixes.csv"
    path.write_text("time,lat,lon\n2024-03-04T06:00:00Z,56.9,-111.4\n", encoding="utf-8")
    return str(path)


class _Caught(BaseException):  # through the guard, which turns an Exception into exit 1
    pass


@pytest.mark.parametrize("command", ["analyze", "check", "batch"])
def test_every_read_option_reaches_the_library_from(command, run, tmp_path, monkeypatch):
    seen = {}

    def capture(*args, **kwargs):
        read = next(a for a in (*args, *kwargs.values()) if isinstance(a, ReadOptions))
        seen["read"] = read
        raise _Caught

    if command == "batch":
        from haulcli.fleet.plan import Batch

        monkeypatch.setattr(Batch, "plan", classmethod(lambda cls, *a, **k: capture(*a, **k)))
    else:
        monkeypatch.setattr(jobs, "analyze_log" if command == "analyze" else "check_log", capture)
    monkeypatch.setattr(jobs, "check_positions_input", lambda read: None)
    positions = _positions_file(tmp_path)
    args = [command, CYCLE] if command != "batch" else [command, SAMPLES]
    if command != "check":
        args += ["--out", tmp_path / "out", "--jobs", "1"] if command == "batch" else [
            "--out", tmp_path / "out"
        ]  # fmt: skip
    offered = {f: v for f, v in READ_VALUES.items() if f not in NOT_OFFERED.get(command, ())}
    for flags, _ in offered.values():
        args += [a.replace("{positions}", positions) for a in flags]
    with pytest.raises(_Caught):
        run(*args)
    read = seen["read"]
    for field, (_, expected) in offered.items():
        value = getattr(read, field)
        if field == "column_map":
            assert value == {"LR": "Left Rear Suspension Cylinder"}
        else:
            assert value == (positions if expected == "{positions}" else expected), field


def test_every_read_option_reaches_the_library_from_the_api(tmp_path, monkeypatch):
    seen = {}

    def capture(path, out, profile, options, read, *rest):
        seen["read"] = read
        raise _Caught

    monkeypatch.setattr(jobs, "analyze_log", capture)
    positions = _positions_file(tmp_path)
    given = {
        f: (positions if v == "{positions}" else v)
        for f, (_, v) in READ_VALUES.items()
        if f != "column_map"
    }
    given["column_map"] = {"LR": "Left Rear Suspension Cylinder"}
    with pytest.raises(_Caught):
        haulcli.analyze(CYCLE, **given)
    for field, value in given.items():
        assert getattr(seen["read"], field) == value, field


# -- one name, one meaning: the older spellings ---------------------------------------------

DEPRECATED = [
    (["sample", "--out", "{tmp}/s.csv", "--seconds", "60"], "--seconds", "--duration"),
    (["sample", "--out", "{tmp}/s.csv", "--no-speed"], "--speed", "--with-speed/--without-speed"),
    (["simulate", "--force", "2080kN", "--bump", "0.05", "--json"], "--force", "--strut-force"),
    (["analyze", CYCLE, "--out", "{tmp}/o", "-q", "--format", "csv"], "--format", "--seconds"),
    (["analyze", CYCLE, "--out", "{tmp}/o", "-q", "--pass", "2"], "--pass", "--ground-pass"),
]  # fmt: skip


@pytest.mark.parametrize(("args", "old", "new"), DEPRECATED, ids=[d[1] for d in DEPRECATED])
def test_an_older_spelling_still_works_and_says_the_new_one(run, tmp_path, args, old, new):
    result = run(*(str(a).replace("{tmp}", str(tmp_path)) for a in args))
    assert result.exit_code == 0, result.output
    assert f"Deprecated: {old}" in result.stderr and new in result.stderr


def test_the_older_spellings_do_what_the_new_ones_do(run, tmp_path):
    import pandas as pd

    run("sample", "--out", tmp_path / "a.csv", "--seconds", "60", "--no-speed")
    run("sample", "--out", tmp_path / "b.csv", "--duration", "60", "--without-speed")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert "Ground Speed" not in pd.read_csv(tmp_path / "a.csv", nrows=1).columns
    run("analyze", CYCLE, "--out", tmp_path / "o", "-q", "--format", "csv")
    assert (tmp_path / "o" / "cycle.seconds.csv").is_file()
    a = run("simulate", "--force", "2080kN", "--bump", "0.05", "--json").stdout
    b = run("simulate", "--strut-force", "2080kN", "--bump", "0.05", "--json").stdout
    assert a == b


def test_an_older_and_a_newer_spelling_that_disagree_are_refused(run, tmp_path):
    result = run("analyze", CYCLE, "--out", tmp_path, "--seconds", "csv", "--format", "none")
    assert result.exit_code == 2
    assert "give one (--format is the older name of --seconds)" in result.stderr
    result = run("simulate", "--force", "2000kN", "--strut-force", "2080kN", "--bump", "0.1")
    assert result.exit_code == 2 and "--force is the older name of --strut-force" in result.stderr


def test_calibrate_ground_takes_the_ground_profile_and_from_still(run, tmp_path):
    help_text = run("calibrate-ground", "--help").stdout
    assert "--ground-profile" in help_text and "--from" not in help_text
    assert "--ground-pass" in help_text and "--pass " not in help_text
    missing = tmp_path / "none.csv"
    result = run("calibrate-ground", missing, "--log", CYCLE, "--out", tmp_path / "g.toml",
                 "--from", "oilsand-11pct-bitumen")  # fmt: skip
    assert "Deprecated: --from is now --ground-profile" in result.stderr


def test_the_hidden_spellings_are_not_in_the_help(run):
    for command, old in [("sample", "--seconds"), ("sample", "--no-speed "),
                         ("simulate", "--force"), ("analyze", "--format"), ("analyze", "--pass "),
                         ("batch", "--pass ")]:  # fmt: skip
        assert old not in run(command, "--help").stdout, (command, old)


# -- errors carry their field; the command line names the flag -------------------------------


def test_a_library_error_names_the_keyword_and_the_cli_the_flag(run):
    with pytest.raises(UsageError) as refused:
        haulcli.analyze(CYCLE, ground="gravel")
    assert refused.value.field == "ground" and str(refused.value).startswith("ground 'gravel'")
    assert error_text(refused.value).startswith("--ground 'gravel'")
    with pytest.raises(UsageError) as refused:
        Options(passes=0)
    assert refused.value.field == "passes" and "--" not in str(refused.value)
    assert error_text(refused.value).startswith("--ground-pass 0:")
    with pytest.raises(UsageError) as refused:
        Options(bands=True)
    assert error_text(refused.value) == "--bands is for oil sand: add --ground oilsand"
    assert error_text(HaulError("the time is 'x'")) == "the time is 'x'"


def test_no_library_option_message_speaks_of_a_flag():
    for call in (
        lambda: Options(max_gap=0),
        lambda: Options(segment_m=0),
        lambda: ReadOptions(timezone="Mars/Base"),
        lambda: ReadOptions(delimiter=":"),
        lambda: ReadOptions(max_bad_fraction=2),
        lambda: haulcli.simulate(bump_m=0.1, position="XX"),
    ):
        with pytest.raises(UsageError) as refused:
            call()
        assert not str(refused.value).startswith("--") and refused.value.field


# -- exit codes -----------------------------------------------------------------------------


def test_a_log_an_option_does_not_fit_is_its_problem_and_the_others_go_on(run, tmp_path):
    nospeed = wide_log(tmp_path / "a_nospeed.csv")  # oil sand needs --ground-mode for it
    out = tmp_path / "out"
    result = run("analyze", CYCLE, nospeed, "--out", out, "--ground", "oilsand", "-q")
    assert result.exit_code == 1, result.output
    assert "a_nospeed.csv" in result.stderr and "--ground-mode" in result.stderr
    assert (out / "cycle.summary.json").is_file()
    result = run("analyze", nospeed, CYCLE, "--out", tmp_path / "o2", "--ground", "oilsand", "-q")
    assert result.exit_code == 1 and (tmp_path / "o2" / "cycle.summary.json").is_file()


def test_a_bad_positions_file_is_refused_before_any_log(run, tmp_path):
    out = tmp_path / "out"
    result = run("analyze", CYCLE, "--out", out, "--positions", tmp_path / "nowhere.csv")
    assert result.exit_code == 2 and "--positions" in result.stderr
    assert not (out / "cycle.summary.json").exists()


@pytest.mark.parametrize(
    "command",
    [
        ["analyze", CYCLE, "--out", "{bad}"],
        ["report", SAMPLES, "--out", "{bad}"],
        ["batch", SAMPLES, "--out", "{bad}", "--jobs", "1"],
        ["simulate", "--load", "1g", "--bump", "0.1", "--out", "{bad}"],
        ["profiles", "export", "cat-797b", "--out", "{bad}"],
        ["validate-model", "--plot", "{bad}.png"],
    ],
    ids=lambda c: c[0] if c[0] != "profiles" else "profiles-export",
)
def test_an_unwritable_out_exits_2_in_every_command(run, tmp_path, command):
    (tmp_path / "file").write_text("x", encoding="utf-8")
    bad = str(tmp_path / "file" / "x")
    result = run(*(str(a).replace("{bad}", bad) for a in command))
    assert result.exit_code == 2, result.output
    assert "Error:" in result.stderr and "Traceback" not in result.output


# -- docs/cli.md is what --help says --------------------------------------------------------


def test_the_command_reference_is_what_help_says(tmp_path):
    script = ROOT / "docs" / "make_cli_reference.py"
    copy = tmp_path / "make_cli_reference.py"
    copy.write_text(script.read_text(encoding="utf-8"), encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, str(copy)], cwd=ROOT, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    fresh = (tmp_path / "cli.md").read_text(encoding="utf-8")
    assert fresh == (ROOT / "docs" / "cli.md").read_text(encoding="utf-8"), (
        "docs/cli.md drifted from --help: run make docs"
    )


# -- the --xlsx workbooks, written in one place --------------------------------------------


@pytest.mark.parametrize("command", ["analyze", "batch"])
def test_workbooks_that_cannot_be_written_say_so_and_exit_1(command, run, tmp_path, monkeypatch):
    import errno
    import shutil

    from haulcli import api

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "o" / "x.xlsx"))

    monkeypatch.setattr(api, "write_workbooks", full)
    logs = tmp_path / "logs"
    logs.mkdir()
    shutil.copy(CYCLE, logs / "cycle.csv")
    given = [logs / "cycle.csv"] if command == "analyze" else [logs, "--jobs", "1"]
    result = run(command, *given, "--out", tmp_path / "o", "--seconds", "none", "-q", "--xlsx")
    assert result.exit_code == 1, result.output
    said = " ".join(result.stderr.split())
    assert f"Error: cannot write the workbooks in {tmp_path / 'o'}" in said
    assert "(No space left on device: x.xlsx)" in said
    assert list((tmp_path / "o").rglob("cycle.summary.json"))  # the outputs stand
