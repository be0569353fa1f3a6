"""Options several commands share, declared once, and the choices options take.

Each alias is a ``typing.Annotated`` type a command's parameter uses with its default,
``quiet: Quiet = False``, so the flag, its help and its choices are written here once.
A choice is an enum: typer lists its values in ``--help`` and refuses any other value
with exit code 2. The library takes plain strings, so commands pass ``.value`` on.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

import typer

from haulcli.io.columns import PRESSURE_UNITS
from haulcli.profiles import POSITIONS
from haulcli.synth import FAULTS


def _choices(name: str, values) -> type[StrEnum]:
    return StrEnum(name, [(v.replace("-", "_"), v) for v in values])


class TableFormat(StrEnum):
    """Format of the per-second table (``none``: no per-second table, the fast path)."""

    parquet = "parquet"
    csv = "csv"
    none = "none"


class Ground(StrEnum):
    """The ground under the tires."""

    rigid = "rigid"
    oilsand = "oilsand"


class GroundMode(StrEnum):
    """Whether the truck stands or moves, where the log has no speed channel."""

    standing = "standing"
    moving = "moving"


class Layout(StrEnum):
    """Layout of a sample log."""

    wide = "wide"
    long = "long"


#: Pressure units the readers convert (kpa, psi, bar, mpa).
PressureUnit = _choices("PressureUnit", PRESSURE_UNITS)
#: Strut positions LF, RF, LR, RR.
Position = _choices("Position", POSITIONS)
#: Faults ``sample`` can inject, and ``all`` of them.
Fault = _choices("Fault", (*FAULTS, "all"))

DEFAULT_TRUCK = "cat-797b"
DEFAULT_MAX_GAP = 5.0

Logs = Annotated[
    list[str],
    typer.Argument(help="Log files (CSV or Parquet), folders of them, or - for CSV on stdin."),
]
TruckName = Annotated[str, typer.Option("--truck", help="Truck profile name or TOML file.")]
Json = Annotated[
    bool, typer.Option("--json", help="Print the result as JSON to stdout instead of tables.")
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]

# How to read a log (analyze and check).
Units = Annotated[
    PressureUnit | None,
    typer.Option(
        "--units", case_sensitive=False, help="Pressure unit where the header gives none."
    ),
]
ColumnMap = Annotated[
    list[str] | None,
    typer.Option("--map", metavar="CHANNEL=COLUMN", help="Name a column: LR=COLUMN (repeatable)."),
]
Machine = Annotated[
    str | None,
    typer.Option("--machine", help="In a long export of several machines, the one to read."),
]
Strict = Annotated[
    bool,
    typer.Option(
        "--strict", help="Treat warnings (gaps, dropped samples, repeated seconds) as errors."
    ),
]
MaxGap = Annotated[
    float,
    typer.Option("--max-gap", help="Models with memory restart after a gap longer than this (s)."),
]
