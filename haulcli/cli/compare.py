"""``haulcli compare``: are two analyze outputs the same within tolerance?"""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from haulcli.cli._common import console, user_errors
from haulcli.compare import compare as compare_outputs


def compare(
    expected: Path = typer.Argument(..., help="The golden output: a file or a folder of outputs."),
    actual: Path = typer.Argument(..., help="The new output, of the same kind."),
    rtol: float = typer.Option(1e-9, "--rtol", help="Relative tolerance for numbers."),
    atol: float = typer.Option(1e-12, "--atol", help="Absolute tolerance for numbers."),
) -> None:
    """Compare per-second tables, events and summaries; exit 1 if anything differs
    beyond tolerance, 0 otherwise."""
    with user_errors(code=2):
        result = compare_outputs(expected, actual, rtol, atol)
    if result.same:
        console.print(f"same: {len(result.compared)} files within rtol {rtol:g}, atol {atol:g}")
        return
    table = Table("file", "what", "difference", title="Differences")
    for d in result.differences:
        table.add_row(d.file, d.what, d.detail)
    console.print(table)
    console.print(f"{len(result.differences)} differences in {len(result.compared)} files compared")
    raise typer.Exit(code=1)
