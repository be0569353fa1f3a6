"""The contract in one place, and the map of the code true to it.

The names other tools rely on (a fleet folder's files, a log's output endings,
``simulate``'s files, the strut positions, the type of the times, the default longest
gap) are written in :mod:`haulcli.contract` and nowhere else in haulcli's code: a copy
made elsewhere fails here. Each room of the code is named in docs/architecture.md.
"""

import ast
from pathlib import Path

import pytest

from haulcli import contract
from haulcli.contract import FleetOutputs, LogOutputs, SimulateOutputs

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "haulcli"
SOURCES = sorted(PACKAGE.rglob("*.py"))
CONTRACT = PACKAGE / "contract"

#: File names and endings the contract owns (a figure's ``.png`` is also a plot format).
NAMES = {
    contract.FLEET_FOLDER,
    *FleetOutputs.TABLES,
    *FleetOutputs.ROAD_FILES,
    *(s for s in LogOutputs.SUFFIXES if s != LogOutputs.FIGURE),
    *(f"*{s}" for s in LogOutputs.SUFFIXES),
    SimulateOutputs().table,
    SimulateOutputs().summary,
    SimulateOutputs().figure,
    SimulateOutputs.SWEEP_PREFIX,
}
#: The fleet report's names, owned by the reports.
REPORT_OWNER = PACKAGE / "reports" / "build.py"


def _docstrings(tree: ast.AST) -> set[int]:
    """The ids of the docstring constants of a module, its classes and functions."""
    found = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            value = body[0].value
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                found.add(id(value))
    return found


def _copies(path: Path, root: Path = ROOT) -> list[str]:
    """What in the file copies the contract instead of importing it."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docs = _docstrings(tree)
    found = []
    for node in ast.walk(tree):
        where = f"{path.relative_to(root)}:{getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            text = node.value
            fleet_name = text == contract.FLEET_FOLDER
            # "fleet" is also the scope of a policy or damage row: a name only as a path
            if text in NAMES and not fleet_name:
                found.append(f"{where}: {text!r}")
            report = text in ("fleet.", "fleet.report.html") or (
                text.startswith("fleet.") and text.endswith(".png")
            )
            if report and path != REPORT_OWNER:
                found.append(f"{where}: {text!r} (a fleet report's name)")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            right = node.right
            if isinstance(right, ast.Constant) and right.value == contract.FLEET_FOLDER:
                found.append(f"{where}: / {right.value!r}")
        if isinstance(node, ast.Tuple | ast.List):
            values = [e.value if isinstance(e, ast.Constant) else None for e in node.elts]
            if tuple(values) == contract.POSITIONS:
                found.append(f"{where}: the positions {tuple(values)}")
        if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "timestamp":
            if any(k.arg == "tz" for k in node.keywords):
                found.append(f"{where}: an Arrow timestamp with a zone (contract.time_type)")
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names = [t.id for t in targets if isinstance(t, ast.Name)]
            names += [t.attr for t in targets if isinstance(t, ast.Attribute)]
            if isinstance(node.value, ast.Constant) and any(
                "max_gap" in n.lower() or n in ("POSITIONS", "FLEET_FOLDER") for n in names
            ):
                found.append(f"{where}: {names[0]} = {node.value.value!r}")
        if isinstance(node, ast.arguments):
            args = [*node.posonlyargs, *node.args]
            defaults = [None] * (len(args) - len(node.defaults)) + list(node.defaults)
            pairs = [
                *zip(args, defaults, strict=True),
                *zip(node.kwonlyargs, node.kw_defaults, strict=True),
            ]
            for arg, default in pairs:
                if arg.arg == "max_gap" and isinstance(default, ast.Constant):
                    found.append(f"{where}: max_gap={default.value!r} (DEFAULT_MAX_GAP)")
    return found


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_the_contract_is_written_once(path):
    if CONTRACT in path.parents:
        return
    assert _copies(path) == []


def test_the_scan_finds_a_copy(tmp_path):
    copy = tmp_path / "copy.py"
    copy.write_text(
        "import pyarrow as pa\n"
        "POSITIONS = ('LF', 'RF', 'LR', 'RR')\n"
        "TIME = pa.timestamp('ms', tz='UTC')\n"
        "def tables(out, max_gap=5.0):\n"
        "    return out / 'fleet' / 'logs.csv', f'{out}.summary.json', 'simulate.png'\n"
    )
    found = _copies(copy, tmp_path)
    assert len(found) == 7, found


def _rooms() -> list[str]:
    """Every package folder of haulcli (``io/``, ``pipeline/cycles/`` ...) and every
    module beside them (``chain.py`` ...), the package's ``__init__`` and ``__main__``
    aside."""
    rooms = []
    for path in sorted(PACKAGE.rglob("*")):
        relative = path.relative_to(PACKAGE).as_posix()
        if path.is_dir() and (path / "__init__.py").is_file():
            rooms.append(relative + "/")
        elif path.parent == PACKAGE and path.suffix == ".py" and not path.stem.startswith("__"):
            rooms.append(relative)
    return rooms


def test_every_room_is_on_the_map():
    """A folder is named by its path below the package or, below another, by its own
    name (``pipeline/cycles/`` or ``cycles/``); a module beside them by its file name."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    missing = [
        room
        for room in _rooms()
        if room not in text and (not room.endswith("/") or f"{Path(room).name}/" not in text)
    ]
    assert "io/" in _rooms() and "jobs/" in _rooms() and "pipeline/cycles/" in _rooms()
    assert missing == [], f"not in docs/architecture.md: {missing}"
