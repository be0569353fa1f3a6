"""``haulcli compare``: are two analyze outputs the same within tolerance?"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Column, Table

from haulcli import api
from haulcli.cli._common import console, escape, plural, user_errors

Expected = Annotated[
    Path,
    typer.Argument(metavar="EXPECTED", help="The golden output: a file or a folder of outputs."),
]
Actual = Annotated[Path, typer.Argument(metavar="ACTUAL", help="The new output, of the same kind.")]
Rtol = Annotated[
    float, typer.Option("--rtol", metavar="FRACTION", help="Relative tolerance for numbers.")
]
Atol = Annotated[
    float, typer.Option("--atol", metavar="NUMBER", help="Absolute tolerance for numbers.")
]


def compare(expected: Expected, actual: Actual, rtol: Rtol = 1e-9, atol: Atol = 1e-12) -> None:
    """Compare per-second tables, events, cycles, envelopes and summaries; exit 1 if
    anything differs beyond tolerance, 0 otherwise.

    Cells are compared as typed values, however a writer spelled them: numbers within
    tolerance (1 equals 1.0; blank, NaN and null are all missing), true and false in any
    case, times as instants. A summary's differences are named by key path, a cell of a
    table by its column.
    """
    with user_errors(code=2):
        result = api.compare(expected, actual, rtol=rtol, atol=atol)
    if result.same:
        console.print(
            f"same: {plural(len(result.compared), 'file')} within rtol {rtol:g}, atol {atol:g}"
        )
        return
    # No file column repeating one name on every row: each file's name heads its rows,
    # so its key paths and values get the width at 80 columns.
    table = Table(
        Column("what", no_wrap=True, overflow="fold"),  # a key path whole: never cut
        Column("difference", overflow="fold", min_width=24),
        title="Differences",
    )
    shown = None
    for d in result.differences:
        if d.file != shown:
            if shown is not None:
                table.add_section()
            table.add_row(f"[bold]{escape(d.file)}[/]", "")
            shown = d.file
        table.add_row(f"  {escape(d.what)}", escape(d.detail))
    console.print(table)
    differences = plural(len(result.differences), "difference")
    console.print(f"{differences} in {plural(len(result.compared), 'file')} compared")
    raise typer.Exit(code=1)
