"""The command line starts fast: heavy libraries load only in the code that needs them."""

import os
import subprocess
import sys

import pytest

HEAVY = ("scipy", "matplotlib", "pandas", "numba")
#: scipy's costly parts: numba imports the bare ``scipy`` package (tens of ms) to check
#: its version, nothing in it.
SCIPY_PARTS = ("scipy.signal", "scipy.stats", "scipy.optimize", "scipy.interpolate", "scipy.sparse")


def _loaded(code: str) -> list[str]:
    names = HEAVY + SCIPY_PARTS
    probe = f"{code}\nimport sys\nprint('LOADED', *(m for m in {names!r} if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().splitlines()[-1].split()[1:]


def test_importing_the_cli_loads_no_heavy_library():
    assert _loaded("import haulcli.cli") == []


@pytest.mark.parametrize("args", [["--version"], ["--help"], ["profiles"]])
def test_light_commands_load_no_heavy_library(args):
    code = (
        "from haulcli.cli import app\n"
        f"try:\n    app({args!r}, standalone_mode=False)\nexcept SystemExit:\n    pass"
    )
    assert _loaded(code) == []


def test_analyze_loads_neither_scipys_parts_nor_matplotlib(tmp_path):
    code = (
        "from haulcli.cli import app\n"
        f"app(['analyze', 'sample_logs/cycle.csv', '--out', {str(tmp_path)!r}, '--quiet',"
        " '--seconds', 'none'], standalone_mode=False)"
    )
    assert not {*SCIPY_PARTS, "matplotlib"} & set(_loaded(code))


#: What ``--version`` and ``--help`` are not to load at all: the array and table
#: libraries (the command line's choices and defaults are plain data).
ARRAYS = ("numpy", "pandas", "pyarrow")


@pytest.mark.parametrize(
    "args", [["--version"], ["--help"], ["analyze", "--help"], ["sample", "--help"]]
)
def test_version_and_help_load_neither_numpy_nor_pandas(args):
    # As the console script starts (haulcli/__main__.py), every module it imports listed
    # by the interpreter itself (-X importtime writes one line a module to stderr).
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "haulcli", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "100"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "haulcli" in done.stdout
    imported = {
        line.rpartition("|")[2].strip().split(".")[0]
        for line in done.stderr.splitlines()
        if line.startswith("import time:")
    }
    assert "typer" in imported and "haulcli" in imported  # the listing is the run's
    assert not imported & set(ARRAYS)
