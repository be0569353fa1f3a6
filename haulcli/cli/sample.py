"""``haulcli sample``: realistic synthetic CAT 797B haul cycles as a log file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from haulcli import synth
from haulcli.cli._common import console, user_errors
from haulcli.cli._options import Fault, Layout
from haulcli.errors import HaulError

OutFile = Annotated[Path, typer.Option("--out", "-o", help="Log file to write (.csv or .parquet).")]
Cycles = Annotated[int, typer.Option("--cycles", min=1, help="Number of haul cycles.")]
Seed = Annotated[int, typer.Option("--seed", help="Random seed; the same seed gives the same log.")]
LogLayout = Annotated[
    Layout,
    typer.Option("--layout", help="wide: VIMS columns; long: Timestamp, Name, Field, Value."),
]
Seconds = Annotated[
    int | None,
    typer.Option("--seconds", min=1, help="Instead of --cycles: fill this many seconds."),
]
Faults = Annotated[
    list[Fault] | None,
    typer.Option(
        "--fault",
        metavar="<fault>",
        help="Inject a fault (repeatable, CSV only): " + ", ".join(Fault) + " (every one).",
    ),
]


def sample(
    out: OutFile,
    cycles: Cycles = 1,
    seed: Seed = 0,
    layout: LogLayout = Layout.wide,
    seconds: Seconds = None,
    fault: Faults = None,
) -> None:
    """Write a synthetic log of CAT 797B haul cycles (speed and payload channels included)."""
    chosen = [f.value for f in fault or []]
    faults = list(synth.FAULTS) if "all" in chosen else chosen
    with user_errors(code=2):
        if faults and out.suffix.lower() not in (".csv", ""):
            raise HaulError("faults are injected into CSV logs only: use an --out ending in .csv")
        rows = synth.write(out, cycles, seed, layout.value, faults, seconds)
    console.print(f"wrote {out}: {rows} rows", highlight=False)
