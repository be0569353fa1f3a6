"""Options several commands share, declared once, and the choices options take.

Each alias is a ``typing.Annotated`` type a command's parameter uses with its default,
``quiet: Quiet = False``, so the flag, its help and its choices are written here once.
A choice is an enum: typer lists its values in ``--help`` and refuses any other value
with exit code 2. The library takes plain strings, so commands pass ``.value`` on.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from enum import Enum, StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeAlias, cast

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup

from haulcli import api
from haulcli.cli._common import user_errors
from haulcli.contract import DEFAULT_MAX_GAP as DEFAULT_MAX_GAP  # the commands' default
from haulcli.contract import DEFAULT_POSITIONS_MAX_GAP as DEFAULT_POSITIONS_MAX_GAP
from haulcli.contract import POSITIONS

if TYPE_CHECKING:  # the pipeline loads when a command runs, not for --help
    from haulcli.api import ReadOptions

#: ``-h`` is ``--help`` on the app and every command.
CONTEXT = {"help_option_names": ["-h", "--help"]}
#: The panels ``--help`` groups a command's options in (``--quiet``, ``--json`` and
#: ``-h`` stay in the first, Options): where the outputs go and what they hold, how the
#: truck and ground are modelled, how the log is read and how its times; batch runs in
#: Running.
OUTPUTS, ANALYSIS, READING, RUNNING = "Outputs", "Analysis", "Reading", "Running"
TIMES = "Times"
POSITIONING = "Positions"
#: The panel of a calibration's own options (calibrate-payload, fit-truck).
CALIBRATION = "Calibration"


def _no_type(ctx) -> None:
    return None


def _value_hints(params: list) -> list:
    """The parameters of a command as ``--help`` shows them: a value hint (its metavar,
    ``FILE``, ``KPA``, ``rigid|oilsand``) and never a Python type: nothing beside a flag
    (``--help`` too), an argument its name alone."""
    for param in params:
        if isinstance(param, TyperArgument):
            param.display_type_rich = _no_type  # type: ignore[method-assign]
        elif getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    return params


class Command(TyperCommand):
    """A command whose help gives value hints, not types (:func:`_value_hints`), and
    whose help text has each paragraph on one line, so that ``--help`` and a group's list
    of commands wrap it at the terminal's width, never at its docstring's line breaks
    (:func:`haulcli.cli._guard.reflowed`)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        from haulcli.cli._guard import reflowed

        self.help = reflowed(self.help)

    def get_params(self, ctx):
        return _value_hints(super().get_params(ctx))


class Group(TyperGroup):
    """A group (the app, ``profiles``) whose help gives value hints, not types."""

    def get_params(self, ctx):
        return _value_hints(super().get_params(ctx))


def renamed(new, old, new_flag: str, old_flag: str, default=None):
    """The value of an option given by its name, or by its older spelling (hidden from
    ``--help``, kept one more release): where the old one is given, a deprecation note
    on stderr and its value; both given with different values is a usage error."""
    if old is None:
        return new
    from haulcli.cli._common import err_console

    err_console.print(
        f"Deprecated: {old_flag} is now {new_flag}; {old_flag} goes in the next release",
        style="yellow",
        highlight=False,
        markup=False,
    )
    if new is not None and new != default and new != old:
        err_console.print(
            f"[bold red]Error:[/] {new_flag} and {old_flag} disagree: give one "
            f"({old_flag} is the older name of {new_flag})",
            highlight=False,
        )
        raise typer.Exit(code=2)
    return old


def _choices(name: str, values) -> type[StrEnum]:
    return cast("type[StrEnum]", StrEnum(name, [(v.replace("-", "_"), v) for v in values]))


class TableFormat(StrEnum):
    """Format of the per-second table (``none``: no per-second table, the fast path)."""

    parquet = "parquet"
    csv = "csv"
    none = "none"


class GroundChoice(StrEnum):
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
    trend = "trend"


if TYPE_CHECKING:  # made from the values they offer: to a type checker, a StrEnum
    PressureUnit = StrEnum
    ResampleMethod = StrEnum
else:
    #: Pressure units the readers convert (kpa, psi, bar, mpa).
    PressureUnit = _choices("PressureUnit", api.PRESSURE_UNITS)
    #: How ``--resample`` makes a second of a faster log one sample.
    ResampleMethod = _choices("ResampleMethod", api.RESAMPLE_METHODS)


class PayloadFactorFrom(StrEnum):
    """Where the factor on the strut payload comes from."""

    profile = "profile"
    onboard = "onboard"


class Reference(StrEnum):
    """Where each strut's reference pressure P_u of the gas law comes from."""

    profile = "profile"
    log = "log"


class Decimal(StrEnum):
    """Decimal mark of CSV numbers."""

    point = "."
    comma = ","


if TYPE_CHECKING:  # made from the values they offer: to a type checker, a StrEnum
    Position = StrEnum
    Fault = StrEnum
else:
    #: Strut positions LF, RF, LR, RR.
    Position = _choices("Position", POSITIONS)
    #: Faults ``sample`` can inject, and ``all`` of them.
    Fault = _choices("Fault", (*api.FAULTS, "all"))

DEFAULT_TRUCK = "cat-797b"
#: The same as ``haulcli.io.validation.MAX_BAD_FRACTION`` (not imported: start-up speed).
DEFAULT_MAX_BAD_FRACTION = 0.5
#: The same as the default of ``haulcli.io.options.ReadOptions.positions_tolerance`` (s).
DEFAULT_POSITIONS_TOLERANCE = 2.0

Logs = Annotated[
    list[str],
    typer.Argument(
        metavar="LOG",
        help="Log files (CSV, Parquet or Excel workbooks), folders of such logs, "
        "or - for CSV on stdin.",
    ),
]
TruckName = Annotated[
    str,
    typer.Option(
        "--truck", metavar="NAME", rich_help_panel=ANALYSIS, help="Truck profile name or TOML file."
    ),
]
Json = Annotated[
    bool, typer.Option("--json", help="Print the result as JSON to stdout instead of tables.")
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]


# How to read a log (analyze and check).
def _unit(value: str) -> str:
    """One ``--units`` value checked (``psi``, ``speed=mph`` ...), in lower case."""
    from haulcli.errors import UsageError

    try:
        api.parse_unit(value)
    except UsageError:
        raise typer.BadParameter(
            f"{value!r} is not one of {', '.join(repr(u) for u in api.PRESSURE_UNITS)}, nor "
            "CHANNEL=UNIT with speed=km/h|mph|m/s or payload=t|tons|long-tons|kg"
        ) from None
    return value.strip().lower()


Units = Annotated[
    list[str] | None,
    typer.Option(
        "--units",
        parser=_unit,
        metavar="<kpa|psi|bar|mpa>",
        rich_help_panel=READING,
        help="Pressure unit where the header gives none; speed=km/h, mph or m/s and "
        "payload=t, tons, long-tons or kg for those channels (repeatable).",
    ),
]
MaxBadFraction = Annotated[
    float,
    typer.Option(
        "--max-bad-fraction",
        min=0.0,
        max=1.0,
        metavar="SHARE",
        rich_help_panel=READING,
        help="A log stops where more than this share of a position's samples (or of the "
        "lines' times) is unusable; below it bad cells are dropped and counted.",
    ),
]
KeepGlitches = Annotated[
    bool,
    typer.Option(
        "--keep-glitches",
        rich_help_panel=READING,
        help="Analyze sensor glitches (a lone 1 s spike) as data.",
    ),
]
Timezone = Annotated[
    str | None,
    typer.Option(
        "--timezone",
        metavar="ZONE",
        rich_help_panel=TIMES,
        help="IANA zone of times written without one, e.g. America/Edmonton "
        "(default: UTC, with a warning); with it the cycles file and reports also give "
        "local times.",
    ),
]
TimeFormat = Annotated[
    str | None,
    typer.Option(
        "--time-format",
        metavar="FORMAT",
        rich_help_panel=TIMES,
        help="strftime format of the time column, e.g. '%d-%b-%Y %H:%M:%S' (default: detected).",
    ),
]
DayFirst = Annotated[
    bool | None,
    typer.Option(
        "--dayfirst/--monthfirst",
        rich_help_panel=TIMES,
        help="Dates such as 04/03/2024 are day first or month first "
        "(default: detected from a day above 12; refused where nothing tells).",
    ),
]
Resample = Annotated[
    ResampleMethod | None,
    typer.Option(
        "--resample",
        rich_help_panel=TIMES,
        help="Reduce a log faster than 1 Hz to 1 Hz: each second's mean, max or last sample.",
    ),
]
Delimiter = Annotated[
    str | None,
    typer.Option(
        "--delimiter",
        metavar="CHAR",
        rich_help_panel=READING,
        help="CSV field delimiter: ',', ';', '|' or tab (default: sniffed from the header).",
    ),
]
DecimalMark = Annotated[
    Decimal | None,
    typer.Option(
        "--decimal",
        rich_help_panel=READING,
        help="Decimal mark of CSV numbers (default: sniffed).",
    ),
]
Sheet = Annotated[
    str | None,
    typer.Option(
        "--sheet",
        metavar="SHEET",
        rich_help_panel=READING,
        help="In an Excel workbook, the one sheet to read (default: every sheet).",
    ),
]
SkipRows = Annotated[
    int | None,
    typer.Option(
        "--skip-rows",
        min=0,
        metavar="ROWS",
        rich_help_panel=READING,
        help="Lines (sheet rows) above the header, e.g. an export's title (default: the "
        "header is found below any such preamble).",
    ),
]
ColumnMap = Annotated[
    list[str] | None,
    typer.Option(
        "--map",
        metavar="CHANNEL=COLUMN",
        rich_help_panel=READING,
        help="Name a column: LR=COLUMN (repeatable).",
    ),
]
Machine = Annotated[
    str | None,
    typer.Option(
        "--machine",
        metavar="MACHINE",
        rich_help_panel=READING,
        help="In a long export of several machines, the one to read.",
    ),
]
Strict = Annotated[
    bool,
    typer.Option(
        "--strict",
        rich_help_panel=READING,
        help="Treat warnings (gaps, dropped samples, repeated seconds) as errors.",
    ),
]
MaxGap = Annotated[
    float,
    typer.Option(
        "--max-gap",
        metavar="SECONDS",
        rich_help_panel=ANALYSIS,
        help="Models with memory restart after a gap longer than this (s).",
    ),
]
PayloadCalibrationFrom = Annotated[
    PayloadFactorFrom,
    typer.Option(
        "--payload-calibration",
        rich_help_panel=ANALYSIS,
        help="Factor on the strut payload: profile (the truck profile's; the on-board "
        "channel stays an independent check) or onboard (fitted to each log's own whole "
        "cycles against its on-board channel).",
    ),
]
ReferenceFrom = Annotated[
    Reference,
    typer.Option(
        "--reference",
        rich_help_panel=ANALYSIS,
        help="The gas law's reference state P_u, S_u: profile (the truck profile's) or log "
        "(each strut's P_u the log's own pressure of the empty truck standing, S_u the "
        "profile's: right when S_u is the stroke of this truck standing empty; refused for "
        "a log without one).",
    ),
]
CycleColumns = Annotated[
    bool,
    typer.Option(
        "--cycle-columns",
        rich_help_panel=OUTPUTS,
        help="Add per-second cycle and state columns, so the per-second table joins the "
        "cycles file on cycle.",
    ),
]
PositionsFile = Annotated[
    str | None,
    typer.Option(
        "--positions",
        metavar="FILE",
        rich_help_panel=POSITIONING,
        help="GPS fixes beside the log (CSV, Parquet, workbook, GeoJSON, GPX; a dispatch "
        "export of fixes every 5-60 s, many trucks and days): the seconds between fixes "
        "are placed by the log's ground speed.",
    ),
]
PositionsTolerance = Annotated[
    float,
    typer.Option(
        "--positions-tolerance",
        metavar="SECONDS",
        rich_help_panel=POSITIONING,
        help="Outside the fixes or across a longer gap than --positions-max-gap, a second "
        "takes a fix within this time (s).",
    ),
]
PositionsSheet = Annotated[
    str | None,
    typer.Option(
        "--positions-sheet",
        metavar="NAME",
        rich_help_panel=POSITIONING,
        help="The workbook sheet of the fixes (default: every sheet holding fixes, "
        "duplicate rows dropped).",
    ),
]
PositionsTruck = Annotated[
    str | None,
    typer.Option(
        "--positions-truck",
        metavar="ID",
        rich_help_panel=POSITIONING,
        help="The truck whose fixes the log takes from an export of several (default: the "
        "log's truck id).",
    ),
]
PositionsMaxGap = Annotated[
    float,
    typer.Option(
        "--positions-max-gap",
        metavar="SECONDS",
        rich_help_panel=POSITIONING,
        help="Seconds between two fixes at most this far apart are placed between them; "
        "across a longer gap they stay unplaced (s).",
    ),
]
PositionsOffset = Annotated[
    str,
    typer.Option(
        "--positions-offset",
        metavar="auto|SECONDS",
        rich_help_panel=POSITIONING,
        help="The log's clock minus the fixes': auto matches the log's ground speed with "
        "the fixes' (refused where no match is clear), or seconds (0: one clock).",
    ),
]
RoadsFile = Annotated[
    str | None,
    typer.Option(
        "--roads",
        metavar="FILE",
        help="A road network (GeoJSON or GeoPackage lines with a name, as a survey office "
        "keeps them, or an OpenStreetMap export): each ranked place within 30 m of a road "
        "is named by the road and its chainage (Main ramp 450-475 m).",
    ),
]
Crs = Annotated[
    str | None,
    typer.Option(
        "--crs",
        metavar="EPSG:CODE",
        rich_help_panel=POSITIONING,
        help="The metric grid of x/y positions and of the road table (default: the "
        "first fix's UTM zone; x/y on a local grid).",
    ),
]
SegmentSize = Annotated[
    float,
    typer.Option(
        "--segment",
        metavar="METRES",
        rich_help_panel=ANALYSIS,
        help="Edge of a road segment's grid cell, or the distance bin without positions (m).",
    ),
]
Road = Annotated[
    bool,
    typer.Option(
        "--road",
        rich_help_panel=OUTPUTS,
        help="Write <stem>.road.parquet even without positions (the road as distance along "
        "the cycle, from the speed channel); batch: the fleet's road files and ranking too.",
    ),
]


# What analyze and batch (and calibrate-ground in part) share: the outputs and the
# analysis. The older spellings (``--format``, ``--pass``) are hidden options a command
# merges with :func:`renamed`, which notes the new name on stderr.
OutFolder = Annotated[
    Path,
    typer.Option(
        "--out", "-o", metavar="DIR", rich_help_panel=OUTPUTS, help="Folder for the outputs."
    ),
]
Seconds = Annotated[
    TableFormat,
    typer.Option(
        "--seconds",
        rich_help_panel=OUTPUTS,
        help="Per-second table format; none writes events, cycles and summary only (fast).",
    ),
]
#: The older name of ``--seconds`` (hidden; a deprecation note where given).
OldFormat = Annotated[TableFormat | None, typer.Option("--format", hidden=True)]
GroundKind = Annotated[
    GroundChoice,
    typer.Option("--ground", rich_help_panel=ANALYSIS, help="The ground under the tires."),
]
Mode = Annotated[
    GroundMode | None,
    typer.Option(
        "--ground-mode",
        rich_help_panel=ANALYSIS,
        help="Standing or moving, for logs without a speed channel.",
    ),
]
GroundPass = Annotated[
    int,
    typer.Option(
        "--ground-pass",
        metavar="N",
        rich_help_panel=ANALYSIS,
        help="Which pass of the truck over this ground (1 = fresh ground; on oil sand).",
    ),
]
#: The older name of ``--ground-pass`` (hidden; a deprecation note where given).
OldPass = Annotated[int | None, typer.Option("--pass", hidden=True)]
TargetPayload = Annotated[
    float | None,
    typer.Option(
        "--target-payload",
        metavar="TONNES",
        rich_help_panel=ANALYSIS,
        help="Target payload of the 10/10/20 policy, t (default: the truck profile's).",
    ),
]
GroundProfile = Annotated[
    str | None,
    typer.Option(
        "--ground-profile",
        metavar="NAME",
        rich_help_panel=ANALYSIS,
        help="Oil-sand ground profile name or TOML file (default oilsand-11pct-bitumen).",
    ),
]
Bands = Annotated[
    bool,
    typer.Option(
        "--bands",
        rich_help_panel=OUTPUTS,
        help="On oil sand, add <column>_low/_high columns for the strains and rut depth "
        "at the ends of the ground's published parameter ranges.",
    ),
]
Balance = Annotated[
    bool,
    typer.Option(
        "--balance",
        rich_help_panel=OUTPUTS,
        help="Add per-second load-balance columns (front_share, left_share, rack_kn, "
        "pitch_kn, bias_kn).",
    ),
]


def _plain(value):
    """A choice as the library takes it: its string (typer gives an enum member)."""
    return value.value if isinstance(value, Enum) else value


#: The reading options, one shared group (as sqlite-utils shares its click options): each
#: field of :class:`~haulcli.api.ReadOptions` with its option and default, in the order
#: ``--help`` lists them. ``max_gap`` is no read option but every command that reads a
#: log takes it (the screen's gaps, the models' restarts): the group puts a command's own
#: ``--max-gap`` after ``--machine``, where each command's help gives it.
READ_OPTIONS: tuple[tuple[str, object, object], ...] = (
    ("units", Units, None),
    ("column_map", ColumnMap, None),
    ("machine", Machine, None),
    ("max_gap", None, None),
    ("strict", Strict, False),
    ("max_bad_fraction", MaxBadFraction, DEFAULT_MAX_BAD_FRACTION),
    ("keep_glitches", KeepGlitches, False),
    ("timezone", Timezone, None),
    ("time_format", TimeFormat, None),
    ("dayfirst", DayFirst, None),
    ("resample", Resample, None),
    ("delimiter", Delimiter, None),
    ("decimal", DecimalMark, None),
    ("sheet", Sheet, None),
    ("skip_rows", SkipRows, None),
    ("positions", PositionsFile, None),
    ("positions_tolerance", PositionsTolerance, DEFAULT_POSITIONS_TOLERANCE),
    ("positions_sheet", PositionsSheet, None),
    ("positions_truck", PositionsTruck, None),
    ("positions_max_gap", PositionsMaxGap, DEFAULT_POSITIONS_MAX_GAP),
    ("positions_offset", PositionsOffset, "auto"),
)
#: What a command's ``read`` parameter holds until :func:`reading` puts the options in
#: its place.
READ = cast("ReadOptions", None)


def reading(*, positions: bool = True) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """The reading options of a command, declared once: the command takes ``read:
    ReadOptions = READ`` and this decorator puts the group's options (without the
    positions file's where ``positions`` is false: the command reads the log alone) in
    that parameter's place in its signature, which typer reads, and calls it with the
    values packed into one :class:`~haulcli.api.ReadOptions` (a wrong value exit 2)."""
    group = [g for g in READ_OPTIONS if positions or not g[0].startswith("positions")]

    def pack(values: dict) -> ReadOptions:
        with user_errors(code=2):
            return read_options(**values)

    return lambda command: _grouped(command, "read", group, pack)


def analysing(command: Callable[..., None]) -> Callable[..., None]:
    """The analysis options analyze and batch share, declared once: the command takes
    ``analysis: Analysis = ANALYSIS_CHOICES`` and this decorator puts :data:`ANALYSIS_OPTIONS`
    in that parameter's place, as :func:`reading` does, and calls it with their values
    by name (checked with the command's own, :func:`analysis_keywords`)."""
    return _grouped(command, "analysis", ANALYSIS_OPTIONS, dict)


def _grouped(command: Callable[..., None], placeholder: str, group, pack) -> Callable[..., None]:
    """``command`` with the options of ``group`` (name, option, default) in the place of
    its parameter ``placeholder``, which it is called with: their values packed by
    ``pack``. An entry without an option is the command's own parameter of that name,
    moved to this place."""
    signature = inspect.signature(command)
    own = dict(signature.parameters)
    if placeholder not in own:
        raise TypeError(f"{command.__name__} takes no {placeholder} parameter")
    annotations = {k: v for k, v in command.__annotations__.items() if k != placeholder}
    options, names = [], []
    for name, annotation, default in group:
        if annotation is None:  # the command's own, moved here
            if name in own:
                options.append(own.pop(name))
            continue
        names.append(name)
        annotations[name] = annotation
        kind = inspect.Parameter.POSITIONAL_OR_KEYWORD
        options.append(inspect.Parameter(name, kind, default=default, annotation=annotation))
    params = []
    for param in own.values():
        params += options if param.name == placeholder else [param]

    @functools.wraps(command)
    def run(*args, **kwargs):
        values = {name: kwargs.pop(name) for name in names if name in kwargs}
        return command(*args, **{placeholder: pack(values)}, **kwargs)

    run.__signature__ = signature.replace(parameters=params)  # type: ignore[attr-defined]
    run.__annotations__ = annotations
    return run


def read_options(**values) -> ReadOptions:
    """The read options from the values of the group's options (typer gives a choice as
    an enum member, repeated options as lists): what the library takes; a field not
    given keeps its default."""
    if "units" in values:
        values["units"] = tuple(_plain(u) for u in values["units"]) if values["units"] else None
    if "column_map" in values:
        values["column_map"] = list(values["column_map"] or ())
    return api.read_options(**{k: _plain(v) for k, v in values.items()})


#: The analysis options analyze and batch share, one group (:func:`analysing`), in the
#: order ``--help`` lists them.
ANALYSIS_OPTIONS: tuple[tuple[str, object, object], ...] = (
    ("ground", GroundKind, GroundChoice.rigid),
    ("ground_mode", Mode, None),
    ("ground_pass", GroundPass, 1),
    ("target_payload", TargetPayload, None),
    ("payload_calibration", PayloadCalibrationFrom, PayloadFactorFrom.profile),
    ("balance", Balance, False),
    ("cycle_columns", CycleColumns, False),
    ("reference", ReferenceFrom, Reference.profile),
    ("ground_profile", GroundProfile, None),
    ("bands", Bands, False),
    ("road", Road, False),
    ("segment", SegmentSize, 25.0),
)
#: The values of :data:`ANALYSIS_OPTIONS` by name, as a command is called with them.
Analysis: TypeAlias = dict[str, Any]
#: What a command's ``analysis`` parameter holds until :func:`analysing` puts the options
#: in its place.
ANALYSIS_CHOICES = cast(Analysis, None)


def analysis_keywords(analysis: Analysis, *, passes: int, max_gap: float, crs: str | None) -> dict:
    """The library's analysis keywords, one for each field of
    :class:`~haulcli.api.Options` (the ground profile by name): the group's values, and
    the command's own pass (``--ground-pass`` or its older name), longest gap and grid."""
    return {
        "ground": _plain(analysis["ground"]),
        "ground_mode": _plain(analysis["ground_mode"]),
        "passes": passes,
        "max_gap": max_gap,
        "target_payload": analysis["target_payload"],
        "balance": analysis["balance"],
        "ground_profile": analysis["ground_profile"] or None,
        "bands": analysis["bands"],
        "payload_calibration": _plain(analysis["payload_calibration"]),
        "cycle_columns": analysis["cycle_columns"],
        "reference": _plain(analysis["reference"]),
        "road": analysis["road"],
        "segment_m": analysis["segment"],
        "crs": crs,
    }


Workbook = Annotated[
    bool,
    typer.Option(
        "--xlsx",
        rich_help_panel=OUTPUTS,
        help="Also an Excel workbook of the results (<stem>.xlsx, fleet.xlsx: a sheet "
        "a table, units in the header row).",
    ),
]


class DisplayUnit(StrEnum):
    kpa = "kpa"
    psi = "psi"
    bar = "bar"


DisplayUnits = Annotated[
    DisplayUnit,
    typer.Option(
        "--display-units",
        metavar="<kpa|psi|bar>",
        rich_help_panel=OUTPUTS,
        help="The pressures' unit in the --xlsx workbooks, the terminal's tables and the HTML "
        "and Markdown reports (named in their headers); the files keep kPa.",
    ),
]


# What the commands that write a profile share (calibrate-ground, calibrate-payload,
# fit-truck): each its own help.
def profile_out(help: str):
    """``--out FILE``: the profile (TOML) a command writes."""
    return typer.Option("--out", "-o", metavar="FILE", rich_help_panel=OUTPUTS, help=help)


def profile_name(help: str):
    """``--name NAME``: the name of the profile a command writes."""
    return typer.Option("--name", metavar="NAME", rich_help_panel=OUTPUTS, help=help)


def weighbridge_tickets(help: str):
    """``--weighbridge TICKETS.csv``: the weighbridge tickets a calibration is fitted to."""
    return typer.Option(
        "--weighbridge", metavar="TICKETS.csv", rich_help_panel=CALIBRATION, help=help
    )
