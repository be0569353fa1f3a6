"""The size bar of the package: no class longer than 220 lines, no function (or method,
or function inside one) longer than 90. A definition is counted from its ``def`` or
``class`` line to its last line, its decorators left out; a class's lines include its
methods'. A long one is split by what it does (a class doing two things becomes two),
never cut at a line count."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "haulcli"

#: The most lines of a class, and of a function.
MAX_CLASS = 220
MAX_FUNCTION = 90


def oversized(source: str, name: str = "<source>") -> list[str]:
    """Each class over :data:`MAX_CLASS` lines and each function over
    :data:`MAX_FUNCTION` in ``source``, as ``name:line kind qualified-name (lines)``."""
    found = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
                qualified = f"{prefix}{child.name}"
                # lineno is the def/class line (decorators are above it).
                lines = (child.end_lineno or child.lineno) - child.lineno + 1
                is_class = isinstance(child, ast.ClassDef)
                limit = MAX_CLASS if is_class else MAX_FUNCTION
                if lines > limit:
                    kind = "class" if is_class else "function"
                    found.append(f"{name}:{child.lineno} {kind} {qualified} ({lines} > {limit})")
                visit(child, qualified + ".")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return found


def _body(lines: int) -> str:
    return "".join(f"    x{i} = {i}\n" for i in range(lines))


def test_a_function_is_counted_from_its_def_line_to_its_last():
    assert oversized("def f():\n" + _body(89)) == []  # 90 lines: at the bar
    assert oversized("def f():\n" + _body(90), "m.py") == ["m.py:1 function f (91 > 90)"]


def test_decorators_are_not_counted():
    source = "@one\n@two\n@three\ndef f():\n" + _body(89)
    assert oversized(source) == []


def test_methods_and_nested_functions_are_measured_and_named():
    method = "    def g(self):\n" + "".join(f"        y{i} = {i}\n" for i in range(90))
    source = "class C:\n" + method
    assert oversized(source) == ["<source>:2 function C.g (91 > 90)"]
    nested = "def outer():\n    def inner():\n" + "".join(
        f"        y{i} = {i}\n" for i in range(90)
    )
    assert "function outer.inner (91 > 90)" in " ".join(oversized(nested))


def test_a_class_is_counted_with_its_methods():
    assert oversized("class C:\n" + _body(219)) == []
    assert oversized("class C:\n" + _body(220)) == ["<source>:1 class C (221 > 220)"]


def test_no_class_or_function_of_the_package_is_over_the_bar():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        found += oversized(path.read_text(encoding="utf-8"), str(path.relative_to(PACKAGE)))
    assert not found, "over the size bar:\n" + "\n".join(found)
