"""``haulcli report``: HTML and Markdown reports redrawn from outputs already written."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from haulcli import api
from haulcli.cli._common import plural, say, user_errors
from haulcli.cli._options import DisplayUnit, DisplayUnits, Quiet, Workbook
from haulcli.contract import LogOutputs

OutputsFolder = Annotated[
    Path,
    typer.Argument(
        metavar="OUTPUTS",
        help="The --out folder of analyze or batch (every <stem>.summary.json below it, and "
        "fleet/ if there is one).",
        show_default=False,
    ),
]
ReportFolder = Annotated[
    Path | None,
    typer.Option(
        "--out",
        "-o",
        metavar="DIR",
        help="Folder for the reports (default: beside the outputs), mirroring the folders "
        "below the outputs folder.",
    ),
]


LocalZone = Annotated[
    str | None,
    typer.Option(
        "--timezone",
        metavar="ZONE",
        help="Give times also on this IANA zone's clock, beside UTC (default: the "
        "--timezone each log was analyzed with).",
    ),
]


def report(
    outputs: OutputsFolder,
    out: ReportFolder = None,
    timezone: LocalZone = None,
    xlsx: Workbook = False,
    display_units: DisplayUnits = DisplayUnit.kpa,
    quiet: Quiet = False,
) -> None:
    """Write <stem>.report.html (self-contained: the figures inside), <stem>.report.md and
    the figures as PNG for every log in an output folder, and fleet.report.html for a
    batch's fleet, from the summaries, envelopes and fleet tables: the model is not run
    again.

    Exit code 0: written; 1: some summaries could not be read; 2: not an output folder.
    """
    with user_errors(code=2):  # a name that is not a zone, an --out that cannot be written
        done = api.report(
            outputs, out, timezone=timezone, xlsx=xlsx, display_units=display_units.value
        )
    for message in done.skipped:
        say("[yellow]Skipped:[/] {}", message, err=True)
    if not quiet:
        for _, files in done.logs:
            html = [f for f in files if f.name.endswith(LogOutputs.HTML)]
            say("wrote {} ({})", html[0] if html else files[0], plural(len(files), "file"))
        if done.fleet:
            html = [f for f in done.fleet if f.name.endswith(".html")]
            say("wrote {} ({})", (html or done.fleet)[-1], plural(len(done.fleet), "file"))
    if done.skipped:
        raise typer.Exit(code=1)
