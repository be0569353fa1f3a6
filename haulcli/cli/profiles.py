"""``haulcli profiles``: the truck, tire and ground profiles, every parameter of one, and
one as TOML to start your own from."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Column, Table

from haulcli import api
from haulcli.cli._common import console, escape, graded_errors, say, user_errors
from haulcli.cli._options import Command, Group
from haulcli.errors import UsageError

if TYPE_CHECKING:
    from haulcli.profiles import Ground, Tire

app = typer.Typer(
    help="List truck, tire and ground profiles, or show or export one.",
    invoke_without_command=True,
    cls=Group,
)

ProfileName = Annotated[
    str,
    typer.Argument(metavar="NAME", help="A profile name (see `haulcli profiles`) or a TOML file."),
]

_UNITS = {
    "_tkph": "t·km/h",
    "_mpa_s": "MPa·s",
    "_mpa": "MPa",
    "_kpa_per_m": "kPa/m",
    "_kpa": "kPa",
    "_m2": "m²",
    "_m": "m",
    "_kn": "kN",
    "_kg": "kg",
    "_hz": "Hz",
    "_t": "t",
}


def _unit(field: str) -> str:
    for suffix, unit in _UNITS.items():
        if field.endswith(suffix):
            return unit
    return "-"


@app.callback()
def list_profiles(ctx: typer.Context) -> None:
    """List the truck, tire and ground profiles shipped with haulcli."""
    from haulcli.profiles import (  # not for --help
        available_grounds,
        available_tires,
        available_trucks,
        load_ground,
        load_tire,
        load_truck,
    )

    if ctx.invoked_subcommand is not None:
        return
    trucks = Table(
        Column("name", no_wrap=True),
        "make and model",
        Column("rated", no_wrap=True),
        "published figures",
        Column("estimated", justify="right"),
        title="Trucks, by make and model",
        caption="estimated: how many figures are derived, not published (haulcli profiles "
        "show NAME names each); no stroke: struts of a compressible fluid, no gas law",
    )
    loaded = [load_truck(name) for name in available_trucks()]
    for truck in sorted(loaded, key=lambda t: (t.make_model.lower(), t.name)):
        spec = truck.spec
        if spec is None:
            trucks.add_row(
                truck.name, escape(truck.make_model), f"{truck.target_payload_t:g} t", "-", "-"
            )
            continue
        estimated = [*spec.estimated, "struts", "tire dimensions", "ideal front share"]
        count = str(len(estimated))
        if not spec.gas_law:
            count += "; no stroke"
        trucks.add_row(
            truck.name,
            escape(f"{spec.make} {spec.model}"),
            f"{spec.rated_payload_t:g} t",
            escape(", ".join(_short(n) for n in spec.published) or "none"),
            count,
        )
    console.print(trucks)
    table = Table("kind", "name", "description", title="Profiles")
    for name in available_trucks():
        table.add_row("truck", name, load_truck(name).description)
    for name in available_tires():
        table.add_row("tire", name, load_tire(name).description)
    for name in available_grounds():
        table.add_row("ground", name, load_ground(name).description)
    console.print(table)
    console.print(
        "Show one with [bold]haulcli profiles show NAME[/]; pass your own with "
        "--truck FILE.toml or --ground-profile FILE.toml."
    )


def _short(field: str) -> str:
    """A [spec] field's name as the listing shows it."""
    return field.removesuffix("_t").removesuffix("_share").replace("_", " ")


def _ground_table(ground: Ground) -> Table:
    """Every value of a ground profile with its unit and, where given, its range."""
    table = Table(
        "parameter",
        "value",
        "unit",
        "range",
        title=escape(f"ground {ground.name}: {ground.description}"),
    )
    from haulcli.profiles.ground import RANGED

    ranges = {
        f"{p}_{u}": (getattr(ground, f"{p}_low_{u}"), getattr(ground, f"{p}_high_{u}"))
        for p, u in RANGED
    }
    for f in dataclasses.fields(ground):
        value = getattr(ground, f.name)
        if isinstance(value, str) or value is None or "_low_" in f.name or "_high_" in f.name:
            continue
        low, high = ranges.get(f.name, (None, None))
        span = "-" if low is None else f"{low:g}–{high:g}"
        table.add_row(f.name, f"{value:g}", _unit(f.name), span)
    table.caption = f"values from: {ground.reference}"
    return table


def _is_ground_file(name: str) -> bool:
    """Whether a TOML file holds a ground profile (rather than a truck or tire)."""
    path = Path(name)
    try:
        return path.suffix == ".toml" and "maxwell_viscosity_mpa_s" in path.read_text("utf-8")
    except OSError:
        return False


def _tire_rows(table: Table, tire: Tire, prefix: str = "") -> None:
    for f in dataclasses.fields(tire):
        if f.name in ("name", "description"):
            continue
        value = getattr(tire, f.name)
        table.add_row(f"{prefix}{f.name}", "-" if value is None else f"{value:g}", _unit(f.name))
    table.add_row(f"{prefix}radial stiffness k_r [3.4]", f"{tire.radial_stiffness:.1f}", "kN/m")
    table.add_row(f"{prefix}modulus E_t [4.2]", f"{tire.modulus:.0f}", "kPa")


#: Truck fields ``show`` gives elsewhere (title, tire rows, strut rows, source line).
_TRUCK_ROWS_ELSEWHERE = ("name", "description", "tire", "struts", "fatigue", "spec", "source")


def _refuse_unknown(name: str) -> None:
    """Exit 2 for a name that is neither a profile nor a file, naming those there are."""
    from haulcli.profiles import available_grounds, available_tires, available_trucks

    known = [*available_trucks(), *available_tires(), *available_grounds()]
    if name not in known and not Path(name).is_file():
        with user_errors(code=2):
            raise UsageError(
                f"unknown profile {name!r}; known trucks: {', '.join(available_trucks())}; "
                f"tires: {', '.join(available_tires())}; grounds: "
                f"{', '.join(available_grounds())}"
            )


@app.command("show", cls=Command)
def show(name: ProfileName) -> None:
    """Print every parameter of a truck, tire or ground profile with its unit.

    Exit code 0; 1 for a profile file that is not valid; 2 for a name that is neither a
    profile nor a file.
    """
    from haulcli.profiles import (
        available_grounds,
        available_tires,
        load_ground,
        load_tire,
        load_truck,
    )

    _refuse_unknown(name)
    with user_errors():
        if name in available_grounds() or _is_ground_file(name):
            ground = load_ground(name)
            console.print(_ground_table(ground))
            say("source: {}", ground.source)
            return
        if name in available_tires():
            tire = load_tire(name)
            table = Table(
                "parameter", "value", "unit", title=escape(f"tire {tire.name}: {tire.description}")
            )
            _tire_rows(table, tire)
            console.print(table)
            return
        truck = load_truck(name)
    table = Table(
        "parameter", "value", "unit", title=escape(f"truck {truck.name}: {truck.description}")
    )
    for f in dataclasses.fields(truck):
        if f.name in _TRUCK_ROWS_ELSEWHERE:
            continue
        value = getattr(truck, f.name)
        text = "-" if value is None else value if isinstance(value, str) else f"{value:g}"
        table.add_row(f.name, text, _unit(f.name))
    if truck.spec is None:
        table.add_row("spec", "- (no published figures recorded)", "")
    else:
        spec = truck.spec
        table.add_row("spec", escape(f"{spec.make} {spec.model}"), "")
        for f in dataclasses.fields(spec):
            value = getattr(spec, f.name)
            if f.name in ("make", "model", "sources", "notes", "estimated"):
                continue
            kind = "estimate" if f.name in spec.estimated else "published"
            kind = (
                "not given"
                if value is None
                else "the maker's design"
                if f.name == "strut_fluid"
                else kind
            )
            text = "-" if value is None else value if isinstance(value, str) else f"{value:g}"
            table.add_row(f"  {f.name}", escape(f"{text} ({kind})"), _unit(f.name))
    table.add_row("tire", truck.tire.name, "")
    _tire_rows(table, truck.tire, "  ")
    table.add_row("fatigue", truck.fatigue.label, "")  # the S-N curve
    for f in dataclasses.fields(truck.fatigue):
        value = getattr(truck.fatigue, f.name)
        if f.name == "description":
            continue
        if isinstance(value, bool):
            text = "true" if value else "false"
        else:
            text = "-" if value is None else f"{value:g}"
        table.add_row(f"  {f.name}", text, _unit(f.name))
    for position, strut in truck.struts.items():
        table.add_section()
        for f in dataclasses.fields(strut):
            if f.name == "position":
                continue
            value = getattr(strut, f.name)
            text = "-" if value is None else f"{value:g}"
            table.add_row(f"{position}.{f.name}", text, _unit(f.name))
    console.print(table)
    if truck.spec is not None:
        say("sources: {}", truck.spec.sources)
        say("estimates: {}", truck.spec.notes)
    say("source: {}", truck.source)


ExportOut = Annotated[
    Path | None,
    typer.Option(
        "--out",
        "-o",
        metavar="FILE",
        help="The TOML file to write (atomically); default: the text to stdout.",
    ),
]


@app.command("export", cls=Command)
def export(name: ProfileName, out: ExportOut = None) -> None:
    """Write a truck, tire or ground profile as TOML to start your own from: edit it and
    pass it back with --truck FILE (or --ground-profile FILE). A packaged profile is
    written as its packaged file, comments and all; a profile file with every field.

    Exit code 0; 1 for a profile file that is not valid, or a write into --out that
    fails (nothing is left there); 2 for a name that is neither a profile nor a file,
    or an --out that cannot be written.
    """
    import sys

    # An --out that cannot be written (checked first) or an unknown name: 2; a file that
    # is not a valid profile, or a write that failed: 1.
    with graded_errors():
        text = api.export_profile(name, out=out)
    if out is None:
        sys.stdout.write(text)
        return
    say("wrote {}", out, err=True)
