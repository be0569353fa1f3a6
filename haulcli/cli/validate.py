"""``haulcli validate-model``: the thesis's tables beside this model's output."""

from __future__ import annotations

import typer
from rich.table import Table

from haulcli.cli._common import console, print_json
from haulcli.cli._options import Json
from haulcli.reference import validation_checks


def validate_model(as_json: Json = False) -> None:
    """Reproduce the thesis's tables 3.1–3.3 and figures; exit 1 if any is out of tolerance."""
    checks = validation_checks()
    failed = [c for c in checks if not c.ok]
    if as_json:
        print_json({"checks": [c.as_dict() for c in checks], "failed": len(failed)})
    else:
        table = Table(
            "table",
            "case",
            "quantity",
            "unit",
            "thesis",
            "haulcli",
            "deviation",
            "tolerance",
            "measured",
            "",
            title="haulcli against the thesis (model columns; measured for context)",
        )
        for c in checks:
            dev = f"{c.deviation:+.1%}" if c.relative else f"{c.deviation:+.4f}"
            tol = f"{c.tolerance:.1%}" if c.relative else f"{c.tolerance:g}"
            measured = "" if c.measured is None else f"{c.measured:g}"
            mark = "[green]ok[/]" if c.ok else "[bold red]OUT[/]"
            table.add_row(
                c.table,
                c.case,
                c.quantity,
                c.unit,
                f"{c.thesis:g}",
                f"{c.model:.4f}",
                dev,
                tol,
                measured,
                mark,
            )
        console.print(table)
        verdict = "all within tolerance" if not failed else f"{len(failed)} out of tolerance"
        console.print(f"{len(checks)} figures, {verdict}.")
    if failed:
        raise typer.Exit(code=1)
