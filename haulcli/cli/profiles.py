"""``haulcli profiles``: the truck and tire profiles, and every parameter of one."""

from __future__ import annotations

import dataclasses
from typing import Annotated

import typer
from rich.table import Table

from haulcli.cli._common import console, user_errors
from haulcli.profiles import (
    Tire,
    available_tires,
    available_trucks,
    load_tire,
    load_truck,
)

app = typer.Typer(help="List truck and tire profiles, or show one.", invoke_without_command=True)

ProfileName = Annotated[
    str, typer.Argument(help="A profile name (see `haulcli profiles`) or a TOML file.")
]

_UNITS = {"_kpa": "kPa", "_m2": "m²", "_m": "m", "_kn": "kN", "_kg": "kg", "_hz": "Hz"}


def _unit(field: str) -> str:
    for suffix, unit in _UNITS.items():
        if field.endswith(suffix):
            return unit
    return "-"


@app.callback()
def list_profiles(ctx: typer.Context) -> None:
    """List the truck and tire profiles shipped with haulcli."""
    if ctx.invoked_subcommand is not None:
        return
    table = Table("kind", "name", "description", title="Profiles")
    for name in available_trucks():
        table.add_row("truck", name, load_truck(name).description)
    for name in available_tires():
        table.add_row("tire", name, load_tire(name).description)
    console.print(table)
    console.print(
        "Show one with [bold]haulcli profiles show NAME[/]; pass your own with --truck FILE.toml."
    )


def _tire_rows(table: Table, tire: Tire, prefix: str = "") -> None:
    for f in dataclasses.fields(tire):
        if f.name in ("name", "description"):
            continue
        value = getattr(tire, f.name)
        table.add_row(f"{prefix}{f.name}", "-" if value is None else f"{value:g}", _unit(f.name))
    table.add_row(f"{prefix}radial stiffness k_r [3.4]", f"{tire.radial_stiffness:.1f}", "kN/m")
    table.add_row(f"{prefix}modulus E_t [4.2]", f"{tire.modulus:.0f}", "kPa")


@app.command("show")
def show(name: ProfileName) -> None:
    """Print every parameter of a truck or tire profile with its unit."""
    with user_errors():
        if name in available_tires():
            tire = load_tire(name)
            table = Table(
                "parameter", "value", "unit", title=f"tire {tire.name}: {tire.description}"
            )
            _tire_rows(table, tire)
            console.print(table)
            return
        truck = load_truck(name)
    table = Table("parameter", "value", "unit", title=f"truck {truck.name}: {truck.description}")
    table.add_row("bottoming_threshold_m", f"{truck.bottoming_threshold_m:g}", "m")
    table.add_row("damping_frequency_hz", f"{truck.damping_frequency_hz:g}", "Hz")
    table.add_row("tire", truck.tire.name, "")
    _tire_rows(table, truck.tire, "  ")
    for position, strut in truck.struts.items():
        table.add_section()
        for f in dataclasses.fields(strut):
            if f.name == "position":
                continue
            value = getattr(strut, f.name)
            text = "-" if value is None else f"{value:g}"
            table.add_row(f"{position}.{f.name}", text, _unit(f.name))
    console.print(table)
    console.print(f"source: {truck.source}", highlight=False)
