"""``haulcli calibrate-payload``: a truck profile whose strut payload matches a reference."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from haulcli import api
from haulcli.cli._common import console, escape, plural, say
from haulcli.cli._fit import fitted, print_written
from haulcli.cli._options import (
    CALIBRATION,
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
    profile_out("The calibrated truck profile (TOML) to write."),
]
Weighbridge = Annotated[
    Path | None,
    weighbridge_tickets(
        "Calibrate against weighbridge tickets instead of the on-board payload channel: "
        "a CSV with time (ISO 8601) and tonnes (or net_t, payload_t, weight_t), and truck "
        "where the logs are of several trucks; each ticket is matched to the cycle whose "
        "start and end hold its time."
    ),
]
Name = Annotated[
    str | None,
    profile_name("Name of the calibrated profile (default <truck>-calibrated)."),
]
TruckIdFrom = Annotated[
    str | None,
    typer.Option(
        "--truck-id-from",
        metavar="REGEX",
        rich_help_panel=CALIBRATION,
        help="Take a log's truck id (matched to the tickets' truck column) from its file "
        "name: the first group of this pattern (a long export's machine comes first; else "
        "the file's stem), as batch does.",
    ),
]


@reading(positions=False)
def calibrate_payload(
    logs: Logs,
    out: Out,
    weighbridge: Weighbridge = None,
    truck: TruckName = DEFAULT_TRUCK,
    name: Name = None,
    truck_id_from: TruckIdFrom = None,
    read: ReadOptions = READ,
    max_gap: MaxGap = DEFAULT_MAX_GAP,
    as_json: Json = False,
) -> None:
    """Fit the truck profile's payload_calibration to the logs' whole cycles, so that the
    factor times the strut payload matches the on-board payload channel (or, with
    --weighbridge, the weighbridge tickets), and write the profile with it: pass it to
    analyze or batch with --truck FILE.

    The logs are analyzed as analyze does, at calibration 1; the factor is the least
    squares one through the origin after the loads further than 3.5 robust standard
    deviations from the median ratio are left out (named). A per-axle model says whether
    the front and rear struts would want factors of their own (docs/payload.md). Exit
    code 0: fitted and written; 1: a log or the tickets could not be read, or the profile
    not written; 2: fewer than 3 cycles to fit, a log without the on-board channel it is
    calibrated against, or another usage error.
    """
    done = fitted(
        api.calibrate_payload,
        logs,
        out,
        truck,
        read,
        weighbridge=weighbridge,
        name=name,
        truck_id_from=truck_id_from,
        max_gap=max_gap,
    )
    result = done.calibration
    if as_json:
        print_written(result, out)
        return
    _print(result, out)


def _number(value, digits: int) -> str:
    return "-" if value is None or value != value else f"{value:.{digits}f}"


def _print(result, out: Path) -> None:
    """The fit as tables: the factor, the outliers, the tickets not used."""
    fit = result.fit
    table = Table("", "value", title=escape(f"payload calibration of {result.truck.name}"))
    table.add_row("factor", f"{fit.factor:.5f}")
    table.add_row("standard error", f"{fit.standard_error:.5f}")
    table.add_row("median ratio (first estimate)", f"{fit.median_ratio:.5f}")
    table.add_row("residual spread, robust", f"{fit.robust_spread_pct:.2f} %")
    table.add_row("residual spread, rms", f"{fit.rms_spread_pct:.2f} %")
    table.add_row("cycles used", str(fit.used))
    table.add_row("outliers left out", str(len(fit.rejected)))
    if fit.per_axle is not None:
        axle = fit.per_axle
        table.add_row(
            "front factor c_f", f"{axle.front_factor:.4f} ± {axle.front_standard_error:.4f}"
        )
        table.add_row("rear factor c_r", f"{axle.rear_factor:.4f} ± {axle.rear_standard_error:.4f}")
    table.caption = escape(f"against {result.against}")
    console.print(table)
    if result.outliers:
        outliers = Table(
            "log", "cycle", "start", "strut t", "reference t", "residual %", title="Outliers"
        )
        for row in result.outliers:
            outliers.add_row(
                escape(Path(row["log"]).name),
                str(row["cycle"]),
                escape(str(row["start"])),
                _number(row["strut_t"], 1),
                _number(row["reference_t"], 1),
                _number(row["residual_pct"], 1),
            )
        console.print(outliers)
    if result.tickets_not_used:
        tickets = Table("line", "truck", "time", "tonnes", "why", title="Tickets not used")
        for row in result.tickets_not_used:
            tickets.add_row(
                str(row["line"]),
                escape(row["truck"] or "-"),
                escape(row["time"]),
                _number(row["tonnes"], 1),
                escape(row["reason"]),
            )
        console.print(tickets)
    if result.other_trucks:
        console.print(
            f"{plural(result.other_trucks, 'ticket')} of other trucks ignored", highlight=False
        )
    if fit.per_axle is not None:
        say("Per axle: {}", fit.per_axle.verdict)
    else:
        say("Per axle: not tested ({})", fit.per_axle_note)
    say("wrote {} (pass it with --truck {})", out, out)
