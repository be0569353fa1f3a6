"""``haulcli sample``: realistic synthetic CAT 797B haul cycles as a log file."""

from __future__ import annotations

from pathlib import Path

import typer

from haulcli import synth
from haulcli.cli._common import console, user_errors
from haulcli.errors import HaulError


def sample(
    out: Path = typer.Option(..., "--out", "-o", help="Log file to write (.csv or .parquet)."),
    cycles: int = typer.Option(1, "--cycles", help="Number of haul cycles."),
    seed: int = typer.Option(0, "--seed", help="Random seed; the same seed gives the same log."),
    layout: str = typer.Option(
        "wide", "--layout", help="wide (VIMS columns) or long (Timestamp, Name, Field, Value)."
    ),
    seconds: int = typer.Option(
        None, "--seconds", help="Instead of --cycles: fill this many seconds."
    ),
    fault: list[str] = typer.Option(
        None,
        "--fault",
        help=f"Inject a fault (repeatable, CSV only): {', '.join(synth.FAULTS)}, or all.",
    ),
) -> None:
    """Write a synthetic log of CAT 797B haul cycles (speed and payload channels included)."""
    with user_errors(code=2):
        faults = list(synth.FAULTS) if fault and "all" in fault else list(fault or [])
        unknown = sorted(set(faults) - set(synth.FAULTS))
        if unknown:
            raise HaulError(
                f"--fault {', '.join(unknown)}: expected one of {', '.join(synth.FAULTS)} or all"
            )
        if layout not in ("wide", "long"):
            raise HaulError(f"--layout {layout!r}: expected wide or long")
        if cycles < 1 or (seconds is not None and seconds < 1):
            raise HaulError("--cycles and --seconds must be at least 1")
        if faults and out.suffix.lower() not in (".csv", ""):
            raise HaulError("faults are injected into CSV logs only: use an --out ending in .csv")
        rows = synth.write(out, cycles, seed, layout, faults, seconds)
    console.print(f"wrote {out}: {rows} rows", highlight=False)
