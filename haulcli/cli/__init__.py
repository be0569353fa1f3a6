"""The ``haulcli`` command line: thin typer commands over the library."""

from __future__ import annotations

from typing import Annotated

import typer

from haulcli import __version__
from haulcli.cli import analyze, compare, profiles, sample, simulate, validate

app = typer.Typer(
    name="haulcli",
    help="What a haul truck's struts, tires and the ground under them went through.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="rich",
    pretty_exceptions_show_locals=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"haulcli {__version__}")
        raise typer.Exit()


Version = Annotated[
    bool,
    typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit."),
]


@app.callback()
def _root(version: Version = False) -> None:
    """What a haul truck's struts, tires and the ground under them went through."""


app.add_typer(profiles.app, name="profiles")
app.command("analyze")(analyze.analyze)
app.command("check")(analyze.check)
app.command("compare")(compare.compare)
app.command("sample")(sample.sample)
app.command("simulate")(simulate.simulate)
app.command("validate-model")(validate.validate_model)


def main() -> None:
    """Console-script entry point."""
    app()
