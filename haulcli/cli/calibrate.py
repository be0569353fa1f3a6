"""``haulcli calibrate-ground``: a ground profile fitted to the user's own measurements."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from haulcli import api
from haulcli.cli._common import (
    console,
    err_console,
    escape,
    graded_errors,
    say,
    user_errors,
)
from haulcli.cli._fit import print_written
from haulcli.cli._options import (
    DEFAULT_MAX_GAP,
    DEFAULT_TRUCK,
    READ,
    GroundPass,
    Json,
    MaxGap,
    Mode,
    OldPass,
    TruckName,
    profile_name,
    profile_out,
    reading,
    renamed,
)

if TYPE_CHECKING:
    from haulcli.api import ReadOptions


class Parameter(StrEnum):
    """A Burgers parameter the fit may adjust."""

    maxwell_viscosity = "maxwell_viscosity"
    maxwell_modulus = "maxwell_modulus"
    kelvin_viscosity = "kelvin_viscosity"


#: The panel of the fit's own options in the help.
FIT = "Fit"
#: The ground profile a fit starts from unless told.
DEFAULT_GROUND = "oilsand-11pct-bitumen"

Measured = Annotated[
    Path,
    typer.Argument(
        metavar="MEASURED",
        help="CSV of measurements: log, time, position and rut_depth_m or ground_strain_total.",
    ),
]
Logs = Annotated[
    list[str],
    typer.Option(
        "--log",
        metavar="LOG",
        rich_help_panel=FIT,
        help="A log the measurements were made on (repeatable).",
    ),
]
Out = Annotated[
    Path,
    profile_out("The ground profile TOML to write."),
]
Base = Annotated[
    str,
    typer.Option(
        "--ground-profile",
        metavar="NAME",
        rich_help_panel=FIT,
        help="Ground profile (name or TOML file) whose other values the fit keeps.",
    ),
]
#: The older name of ``--ground-profile`` (hidden; a deprecation note where given).
OldBase = Annotated[str | None, typer.Option("--from", hidden=True)]
Fit = Annotated[
    list[Parameter] | None,
    typer.Option(
        "--fit",
        metavar="PARAMETER",
        rich_help_panel=FIT,
        help="A parameter to fit: " + ", ".join(Parameter) + " (repeatable; default "
        "maxwell_viscosity).",
    ),
]
Name = Annotated[
    str,
    profile_name("Name of the fitted ground profile."),
]


@reading(positions=False)
def calibrate_ground(
    measured: Measured,
    logs: Logs,
    out: Out,
    ground_profile: Base = DEFAULT_GROUND,
    fit: Fit = None,
    name: Name = "calibrated-ground",
    truck: TruckName = DEFAULT_TRUCK,
    ground_mode: Mode = None,
    ground_pass: GroundPass = 1,
    max_gap: MaxGap = DEFAULT_MAX_GAP,
    read: ReadOptions = READ,
    as_json: Json = False,
    base: OldBase = None,
    old_pass: OldPass = None,
) -> None:
    """Fit η2 (and with --fit also E2 and η1) to surveyed rut depths or ground strains on
    your logs, and write a ground profile that --ground-profile takes. The logs are read
    as analyze reads them (--units, --map, --timezone ...).

    A fit that leaves a large residual (rms above 25 %) or a standard error above half
    its value is written with a warning: the measurements do not determine it well.

    Exit code 0: fitted and written (warnings allowed); 1: a log or the measurements
    could not be read; 2: the measurements cannot determine the parameters asked for, or
    a usage error.
    """
    parameters = tuple(p.value for p in fit) if fit else ("maxwell_viscosity",)
    base = renamed(ground_profile, base, "--ground-profile", "--from", DEFAULT_GROUND)
    passes = renamed(ground_pass, old_pass, "--ground-pass", "--pass", 1)
    from haulcli.profiles import load_ground, load_truck  # here: --help loads no numpy

    with user_errors(code=2):
        profile = load_truck(truck)
        ground = load_ground(base)
        mode = ground_mode.value if ground_mode is not None else None
        options = api.analysis_options(
            ground="oilsand",
            ground_mode=mode,
            passes=passes,
            max_gap=max_gap,
            ground_profile=ground,
        )
    # measurements or a log that cannot be read, a profile not written: 1; measurements
    # that cannot determine the parameters: 2
    with graded_errors():
        fitted = api.calibrate_ground(
            measured,
            logs,
            out,
            truck=profile,
            ground=ground,
            options=options,
            read=read,
            fit=parameters,
            name=name,
        )
    result = fitted.fit
    for warning in result.warnings:
        err_console.print(f"[yellow]Warning:[/] {escape(warning)}", highlight=False)
    if as_json:
        print_written(result, out)
        return
    table = Table("parameter", "value", "standard error", title=f"fitted {escape(str(name))}")
    for key, (value, error) in result.parameters.items():
        table.add_row(key, f"{value:.6g}", f"{error:.3g}")
    console.print(table)
    say(
        "{} measurements, rms relative residual {}; wrote {}",
        len(result.residuals),
        f"{result.rms_relative:.2%}",
        out,
    )
