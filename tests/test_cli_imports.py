"""The command line over the library: a module of ``haulcli/cli/`` imports only the
library's calls (``haulcli.api``), its errors, the output contract, the profile loaders,
``haulcli`` itself (its version) and the command line's own helpers, at the top, inside
a function or for a type checker alike."""

from __future__ import annotations

import ast
from pathlib import Path

CLI = Path(__file__).resolve().parents[1] / "haulcli" / "cli"

#: What a module of the command line may import of haulcli's: these, and below them the
#: profiles' and the command line's own modules.
ALLOWED = {"haulcli", "haulcli.api", "haulcli.errors", "haulcli.contract"}
ALLOWED_BELOW = ("haulcli.profiles", "haulcli.cli")


def _allowed(module: str) -> bool:
    return module in ALLOWED or any(
        module == room or module.startswith(room + ".") for room in ALLOWED_BELOW
    )


def imported(source: str) -> list[tuple[int, str]]:
    """Every haulcli module an import statement of ``source`` names, anywhere in it (a
    ``from haulcli import synth`` names ``haulcli.synth``), with its line."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            if node.module == "haulcli":  # from haulcli import api, synth (not __version__)
                names = [a.name for a in node.names if not a.name.startswith("__")]
                found += [(node.lineno, f"haulcli.{name}") for name in names]
    return [(line, m) for line, m in found if m == "haulcli" or m.startswith("haulcli.")]


def bad_imports(source: str) -> list[str]:
    """The imports of ``source`` outside what the command line may import."""
    return [f"line {line}: {m}" for line, m in imported(source) if not _allowed(m)]


def test_every_cli_module_imports_only_the_api_and_its_helpers():
    found = {}
    for path in sorted(CLI.glob("*.py")):
        bad = bad_imports(path.read_text(encoding="utf-8"))
        if bad:
            found[path.name] = bad
    assert not found, found


def test_the_scan_catches_an_import_of_the_library_anywhere():
    planted = """
from typing import TYPE_CHECKING

from haulcli import api, synth
from haulcli.cli._common import say

if TYPE_CHECKING:
    from haulcli.jobs import LogRun

def command():
    import haulcli.fleet.run
    from haulcli.io.writers import dumps_json
    from haulcli.profiles.truck import truck_toml
"""
    assert bad_imports(planted) == [
        "line 4: haulcli.synth",
        "line 8: haulcli.jobs",
        "line 11: haulcli.fleet.run",
        "line 12: haulcli.io.writers",
    ]
    assert bad_imports("import haulcli\nfrom haulcli import __version__, api\n") == []
