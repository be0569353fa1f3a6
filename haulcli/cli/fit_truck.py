"""``haulcli fit-truck``: a truck profile fitted to the truck's own logs."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

from rich.markup import escape
from rich.table import Table

from haulcli import api
from haulcli.cli._common import console, say
from haulcli.cli._fit import fitted, print_written
from haulcli.cli._options import (
    DEFAULT_MAX_GAP,
    DEFAULT_TRUCK,
    READ,
    Json,
    Logs,
    MaxGap,
    TruckName,
    profile_name,
    profile_out,
    reading,
    weighbridge_tickets,
)

if TYPE_CHECKING:
    from haulcli.api import ReadOptions

Out = Annotated[
    Path,
    profile_out("The fitted truck profile (TOML) to write."),
]
Weighbridge = Annotated[
    Path | None,
    weighbridge_tickets(
        "Refine the areas against weighbridge tickets instead of the on-board payload "
        "channel: a CSV with time (ISO 8601) and tonnes (or net_t, payload_t, weight_t); "
        "each ticket is matched to the cycle whose start and end hold its time."
    ),
]
Name = Annotated[
    str | None,
    profile_name("Name of the fitted profile (default <truck>-fitted)."),
]


@reading(positions=False)
def fit_truck(
    logs: Logs,
    out: Out,
    truck: TruckName = DEFAULT_TRUCK,
    weighbridge: Weighbridge = None,
    name: Name = None,
    read: ReadOptions = READ,
    max_gap: MaxGap = DEFAULT_MAX_GAP,
    as_json: Json = False,
) -> None:
    """Fit a truck's struts to its own logs and write its profile.

    The empty tare of each strut from the standing empty truck; each axle's cylinder
    area from that tare and the model's published empty weight and axle split, less the
    unsprung-mass estimate (no reference weight needed); refined per axle against the
    on-board payload channel, or --weighbridge tickets, where there are any. Start from
    a built-in model (--truck cat-793f ...; haulcli profiles); pass the result with
    --truck FILE.

    Each fitted value is printed with its standard error and what it rests on
    (docs/payload.md). Exit code 0: fitted and written; 1: a log or the tickets could
    not be read, or the profile not written; 2: a profile without published weights, no
    log with the empty truck standing, or another usage error.
    """
    done = fitted(
        api.fit_truck, logs, out, truck, read, weighbridge=weighbridge, name=name, max_gap=max_gap
    )
    result = done.fit
    if as_json:
        print_written(result, out)
        return
    table = Table(
        "value", "fitted", "±", "unit", "rests on", title=escape(f"{result.truck.name}: fitted")
    )
    for v in result.values:
        table.add_row(
            escape(v.name), f"{v.value:.6g}", f"{v.standard_error:.2g}", v.unit, escape(v.basis)
        )
    console.print(table)
    for skipped in result.skipped:
        say("left out {}: {}", Path(skipped["log"]).name, skipped["reason"])
    if result.refinement is None:
        say("not refined: no on-board payload channel or weighbridge tickets in the logs")
    else:
        say("refined: {}", result.refinement["how"])
    say("wrote {} (pass it with --truck {})", out, out)
