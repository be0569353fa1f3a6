"""The layers of haulcli, read from the folder names: each room (a package folder such as
``io/``, or a module beside them such as ``errors.py``) imports only its own layer and
the layers below it, and no modules import one another in a circle. Every import counts:
at the top of a module, inside a function, or for a type checker alike (an import
inside a function still ties the two modules together; hiding it there is not a fix).

The command line's own, stricter rule (it imports only the API and a few rooms below it)
is :mod:`tests.test_cli_imports`'s.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "haulcli"

#: The layers, the lowest first; a room imports only rooms of its own line or of the
#: lines above it here. ``haulcli`` is the package itself (its lazy library calls).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "_version"),  # the errors a user can fix; the version
    ("contract",),  # the output contract: columns, text, file names, the summary's shape
    ("models",),  # physics only: pure, vectorised functions
    ("profiles",),  # truck, tire and ground parameter sets
    ("thesis",),  # the thesis's tables beside this model
    ("io",),  # readers, the data screen, writers
    ("pipeline",),  # the per-second pipeline, the model chain, the what-if runs
    ("synth",),  # sample logs
    ("jobs",),  # one log (or trend export) from file to outputs, or in memory
    ("calibrate",),  # profiles fitted to a user's logs and measurements
    ("fleet",),  # many logs: a batch, its fleet tables and road
    ("reports",),  # figures and reports drawn from outputs
    ("api",),  # the library's calls
    ("cli", "__main__", "haulcli"),  # the command line on top
)
LAYER = {room: level for level, rooms in enumerate(LAYERS) for room in rooms}


def modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Every module of the package by its dotted name (a package by its ``__init__``)."""
    found = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def imports(name: str, source: str, known: set[str], is_package: bool = False) -> set[str]:
    """The modules of ``known`` that the module ``name`` (source ``source``) imports,
    anywhere in it. ``from a.b import c`` names ``a.b`` and, where it is a module,
    ``a.b.c``; a name of the package itself (``from haulcli import __version__``) names
    ``haulcli``. A module's own packages above it are not counted (importing them is
    how Python reaches it), but for the package itself."""
    root = name.split(".")[0]

    def owner(dotted: str) -> str | None:
        while dotted and dotted not in known:
            dotted = dotted.rpartition(".")[0]
        return dotted or None

    here = name.split(".") if is_package else name.split(".")[:-1]
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == root:
                    found.add(root)
                elif alias.name.startswith(root + "."):
                    found.add(owner(alias.name) or root)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(here[: len(here) - node.level + 1] + ([base] if base else []))
            if base != root and not base.startswith(root + "."):
                continue
            for alias in node.names:
                full = f"{base}.{alias.name}"
                if full in known:
                    found.add(full)
                elif base == root:
                    found.add(root)  # a name the package itself holds
            if base != root:
                found.add(owner(base) or root)
    return {m for m in found if m != name and (m == root or not name.startswith(m + "."))}


def graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """Each module of the package and the modules it imports."""
    found = modules(package)
    known = set(found)
    return {
        name: imports(name, path.read_text(encoding="utf-8"), known, path.name == "__init__.py")
        for name, path in found.items()
    }


def room(module: str) -> str:
    """The room a module is in: ``haulcli.io.readers`` is in ``io``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def upward(edges: dict[str, set[str]], of: str) -> list[str]:
    """The imports of the room ``of``'s modules that reach a layer above it."""
    return sorted(
        f"{m} imports {t}"
        for m, targets in edges.items()
        if room(m) == of
        for t in targets
        if LAYER.get(room(t), len(LAYERS)) > LAYER[of]
    )


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The circles of modules: every group of two or more modules each reachable from
    every other one (Tarjan's strongly connected components, without recursion)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on.add(start)
        while work:
            node, targets = work[-1]
            step = next(targets, None)
            if step is not None:
                if step not in edges:
                    continue
                if step not in index:
                    index[step] = low[step] = len(index)
                    stack.append(step)
                    on.add(step)
                    work.append((step, iter(sorted(edges[step]))))
                elif step in on:
                    low[node] = min(low[node], index[step])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                group = []
                while True:
                    member = stack.pop()
                    on.discard(member)
                    group.append(member)
                    if member == node:
                        break
                if len(group) > 1:
                    out.append(sorted(group))
    return sorted(out)


EDGES = graph()
ROOMS = sorted({room(m) for m in EDGES})


def test_every_room_is_on_the_table():
    assert [r for r in ROOMS if r not in LAYER] == []


@pytest.mark.parametrize("name", ROOMS)
def test_a_room_imports_only_its_layer_and_below(name):
    assert upward(EDGES, name) == []


@pytest.mark.parametrize("name", ROOMS)
def test_no_circle_of_modules_runs_through_a_room(name):
    found = [c for c in circles(EDGES) if any(room(m) == name for m in c)]
    assert found == []


def test_the_scan_finds_an_import_anywhere():
    source = """
from typing import TYPE_CHECKING

from haulcli import __version__, contract
from haulcli.io.readers import LogReader

if TYPE_CHECKING:
    from haulcli.jobs import LogRun

def draw():
    import haulcli.reports.build
    from haulcli.pipeline import chain
"""
    known = {
        "haulcli",
        "haulcli.contract",
        "haulcli.io",
        "haulcli.io.readers",
        "haulcli.jobs",
        "haulcli.pipeline",
        "haulcli.pipeline.chain",
        "haulcli.reports",
        "haulcli.reports.build",
        "haulcli.models.fatigue",
    }
    assert imports("haulcli.models.fatigue", source, known) == {
        "haulcli",
        "haulcli.contract",
        "haulcli.io.readers",
        "haulcli.jobs",
        "haulcli.reports.build",
        "haulcli.pipeline",
        "haulcli.pipeline.chain",
    }
    edges = {"haulcli.models.fatigue": imports("haulcli.models.fatigue", source, known)}
    assert upward(edges, "models") == [
        "haulcli.models.fatigue imports haulcli",
        "haulcli.models.fatigue imports haulcli.io.readers",
        "haulcli.models.fatigue imports haulcli.jobs",
        "haulcli.models.fatigue imports haulcli.pipeline",
        "haulcli.models.fatigue imports haulcli.pipeline.chain",
        "haulcli.models.fatigue imports haulcli.reports.build",
    ]


def test_the_scan_reads_relative_imports_and_skips_its_own_packages():
    known = {"haulcli", "haulcli.io", "haulcli.io.plan", "haulcli.io.trend"}
    source = "from . import trend\nfrom .plan import Plan\nimport haulcli.io\n"
    assert imports("haulcli.io.readers", source, known) == {"haulcli.io.trend", "haulcli.io.plan"}


def test_a_circle_is_found_through_an_import_inside_a_function():
    edges = {
        "haulcli.models.fatigue": {"haulcli.pipeline.cycles"},
        "haulcli.pipeline.cycles": {"haulcli.pipeline.chain"},
        "haulcli.pipeline.chain": {"haulcli.models.fatigue"},
        "haulcli.io.readers": {"haulcli.contract"},
        "haulcli.contract": set(),
    }
    assert circles(edges) == [
        ["haulcli.models.fatigue", "haulcli.pipeline.chain", "haulcli.pipeline.cycles"]
    ]
    assert circles({**edges, "haulcli.pipeline.chain": set()}) == []


def public_definitions(package: Path = PACKAGE, kinds=(ast.ClassDef,)) -> dict[str, list[str]]:
    """Each public class (or function, by ``kinds``) at the top of a module of the
    package, by name: the modules that define one of that name."""
    found: dict[str, list[str]] = {}
    for name, path in modules(package).items():
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, kinds) and not node.name.startswith("_"):
                found.setdefault(node.name, []).append(name)
    return found


#: Classes two rooms define under one name (none: each public class name means one thing).
SHARED_CLASS_NAMES: dict[str, tuple[str, ...]] = {}


def test_a_class_name_means_one_thing():
    shared = {
        name: tuple(sorted(where))
        for name, where in public_definitions().items()
        if len(where) > 1 and SHARED_CLASS_NAMES.get(name) != tuple(sorted(where))
    }
    assert shared == {}


def test_each_fit_of_calibrate_has_its_own_name():
    calibrate = PACKAGE / "calibrate"
    functions = public_definitions(calibrate, (ast.FunctionDef,))
    assert {name: where for name, where in functions.items() if len(where) > 1} == {}
    assert {"fit_ground", "fit_payload", "fit_truck"} <= set(functions)
