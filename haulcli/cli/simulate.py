"""``haulcli simulate``: the thesis's two-mass truck model over a bump, a what-if tool."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from haulcli import api, contract
from haulcli.cli._common import console, err_console, escape, print_json, say, user_errors
from haulcli.cli._options import (
    ANALYSIS,
    DEFAULT_TRUCK,
    OUTPUTS,
    Json,
    Position,
    TruckName,
    renamed,
)
from haulcli.cli._parse import parse_force, parse_load, parse_sweep
from haulcli.errors import HaulError, UsageError

if TYPE_CHECKING:
    from haulcli.profiles import Truck

#: Panels of simulate's help beside Analysis and Outputs: the strut's load, and the road.
LOAD, ROAD = "Load", "Road"


def _option(*names: str, metavar: str, panel: str, help: str):
    return typer.Option(*names, metavar=metavar, rich_help_panel=panel, help=help)


#: The strut ``simulate`` runs by default.
LEFT_REAR = Position("LR")
StrutPosition = Annotated[
    Position,
    typer.Option(
        "--position",
        case_sensitive=False,
        metavar="<LF|RF|LR|RR>",
        rich_help_panel=LOAD,
        help="Strut position.",
    ),
]
StrutForce = Annotated[
    str | None,
    _option("--strut-force", metavar="FORCE", panel=LOAD, help="Static strut load, e.g. 2080kN."),
]
#: The older name of ``--strut-force`` (hidden; a deprecation note where given).
OldForce = Annotated[str | None, typer.Option("--force", hidden=True)]
Load = Annotated[
    str | None,
    _option("--load", metavar="G", panel=LOAD, help="Static load as a g-level, e.g. 1g or 1.2g."),
]
LogFile = Annotated[
    Path | None,
    _option(
        "--log", metavar="LOG", panel=LOAD, help="Take the static load from this log's pressure..."
    ),
]
At = Annotated[
    str | None,
    _option(
        "--at",
        metavar="TIME",
        panel=LOAD,
        help="...at this time: ISO 8601 (UTC if no offset), or seconds: a log timed in "
        "seconds its own, a timestamped log's seconds after its first sample (--at 226).",
    ),
]
Bump = Annotated[
    float | None,
    _option("--bump", metavar="M", panel=ROAD, help="Bump height (m) (thesis [7.4])."),
]
Pothole = Annotated[
    float | None, _option("--pothole", metavar="M", panel=ROAD, help="Pothole depth (m).")
]
Step = Annotated[float | None, _option("--step", metavar="M", panel=ROAD, help="Step height (m).")]
RoadFile = Annotated[
    Path | None,
    _option(
        "--road", metavar="FILE", panel=ROAD, help="Road profile CSV: distance m, elevation m."
    ),
]
Speed = Annotated[
    float, _option("--speed", metavar="KMH", panel=ROAD, help="Speed over --road (km/h).")
]
Start = Annotated[
    float,
    _option(
        "--start", metavar="SECONDS", panel=ROAD, help="Time the wheel meets the bump or step (s)."
    ),
]
Length = Annotated[
    float,
    _option(
        "--length", metavar="SECONDS", panel=ROAD, help="Time the wheel takes over the bump (s)."
    ),
]
Duration = Annotated[
    float | None,
    _option(
        "--duration",
        metavar="SECONDS",
        panel=ROAD,
        help="Simulated time (s) (default 3, or the road's length).",
    ),
]
SweepRange = Annotated[
    str | None,
    _option(
        "--sweep",
        metavar="NAME=START:STOP:STEP",
        panel=ROAD,
        help="bump=START:STOP:STEP (m) or load=START:STOP:STEP (g).",
    ),
]
ThesisConfig = Annotated[
    bool,
    typer.Option(
        "--thesis-config",
        rich_help_panel=ANALYSIS,
        help="The thesis's setup: m2 = m1, one tire's k2.",
    ),
]
OutFolder = Annotated[
    Path | None,
    typer.Option(
        "--out",
        "-o",
        metavar="DIR",
        rich_help_panel=OUTPUTS,
        help="Write the time series (or the sweep's table), the summary and the figure "
        "into this folder, all or none (default: print the result and write nothing).",
    ),
]


def _static_force(
    truck: Truck, position: str, force, load, log, at, spec
) -> tuple[float | None, dict]:
    """The static strut load [kN] given one way (None for a load sweep, its loads in g),
    and where it came from: the log and its second, for the summary."""
    if spec and spec[0] == "load":
        if force is not None or log is not None:
            raise UsageError(
                "--sweep load=... takes its loads in g: leave out --strut-force and --log"
            )
        return None, {}
    given = [x is not None for x in (force, load, log)]
    if sum(given) != 1:
        raise UsageError("give the static load one way: --strut-force, --load or --log with --at")
    if at is not None and log is None:
        raise UsageError("--at names a second of a log: give the log with --log LOG")
    if force is not None:
        return parse_force(force), {}
    if load is not None:
        return parse_load(load) * truck.strut(position).force_1g_kn, {}
    if at is None:
        raise UsageError(
            "--log needs --at TIME (ISO 8601, or seconds: after the first sample of a "
            "timestamped log)"
        )
    return api.load_from_log(log, at, truck=truck, position=position)


def _road(bump, pothole, step, road, speed, start, length, duration) -> api.Road:
    given = [x is not None for x in (bump, pothole, step, road)]
    if sum(given) > 1:
        raise UsageError("give one road input: --bump, --pothole, --step or --road")
    return api.road_input(
        bump_m=bump,
        pothole_m=pothole,
        step_m=step,
        road=road,
        speed=speed,
        start_s=start,
        length_s=length,
        duration_s=duration,
    )


@contextlib.contextmanager
def _naming_the_second(log: Path | None, at: str | None):
    """A load the model refuses, taken from a log, names the log and the second."""
    try:
        yield
    except HaulError as exc:
        if log is None or isinstance(exc, UsageError):
            raise
        raise HaulError(f"{log} at {at}: {exc}", exc.details) from None


def simulate(
    position: StrutPosition = LEFT_REAR,
    strut_force: StrutForce = None,
    load: Load = None,
    log: LogFile = None,
    at: At = None,
    bump: Bump = None,
    pothole: Pothole = None,
    step: Step = None,
    road: RoadFile = None,
    speed: Speed = 20.0,
    start: Start = 0.5,
    length: Length = 0.25,
    duration: Duration = None,
    sweep: SweepRange = None,
    thesis_config: ThesisConfig = False,
    truck: TruckName = DEFAULT_TRUCK,
    out: OutFolder = None,
    as_json: Json = False,
    force: OldForce = None,
) -> None:
    """Run the two-mass model [7.2]-[7.3] of one loaded strut over a bump, pothole, step
    or road profile: peaks, whether and when it bottoms out and meets its stop (a rigid
    stop: the stroke never goes below 0), printed; with --out the time series, summary
    and figure (simulate.timeseries.csv, simulate.summary.json, simulate.png).

    With --sweep, a table of peaks per bump height (or load) and the smallest value that
    bottoms the strut; with --out also sweep_<name>.csv, .json and a figure
    sweep_<name>.png of the smallest stroke and the tire forces against the value.

    Exit code 0: run; 1: the model refuses the load, or writing into --out fails; 2: a
    usage error (an --out that cannot be written among them).
    """
    strut = position.value
    force = renamed(strut_force, force, "--strut-force", "--force")
    from haulcli.profiles import load_truck  # here: --help loads no numpy

    with user_errors(code=2):
        profile = load_truck(truck)
        if out is not None:  # before any work, as every command checks its --out
            api.check_out(out)
        spec = parse_sweep(sweep) if sweep else None
        road_input = _road(bump, pothole, step, road, speed, start, length, duration)
        static, source = _static_force(profile, strut, force, load, log, at, spec)
    # a load the model refuses, a write into --out that fails: 1
    if spec:
        with user_errors(code=1), _naming_the_second(log, at):
            found = api.sweep(
                *spec,
                truck=profile,
                position=strut,
                road=road_input,
                strut_force_kn=static,
                thesis_config=thesis_config,
                start_s=start,
                length_s=length,
                out=out,
            )
        _show_sweep(found, as_json)
        return
    assert static is not None  # None only for a load sweep
    with user_errors(code=1), _naming_the_second(log, at):
        run = api.simulate(
            truck=profile,
            position=strut,
            strut_force_kn=static,
            road=road_input,
            thesis_config=thesis_config,
            source=source,
            out=out,
        )
    _show_run(run, as_json)


def _wrote(paths: list[Path]) -> None:
    say("wrote {}", ", ".join(str(p) for p in paths))


def _show_run(run: api.Simulation, as_json: bool) -> None:
    """Print one run's peaks (or its summary as JSON)."""
    if as_json:
        print_json(run.summary)
        return
    table = Table("quantity", "value", title=escape(run.title))
    for key, value in run.peaks.items():
        table.add_row(
            key,
            contract.display_value(value, key),
        )
    console.print(table)
    source = run.source
    if source:
        say(
            "static load: {} at {} kPa in {} at {}",
            run.position,
            f"{source['pressure_kpa']:.0f}",
            source["log"],
            source["at"],
        )
    _say_the_stop(run.peaks)
    if run.written:
        _wrote(run.written)
    else:
        err_console.print(
            "[dim]--out FOLDER writes the time series, the summary and the figure[/]",
            highlight=False,
        )


def _say_the_stop(peaks: dict) -> None:
    """One line where a run reached the strut's stop: a rigid stop, so no negative stroke."""
    if not peaks["reaches_stop"]:
        return
    console.print(
        f"the strut meets its stop at {peaks['reaches_stop_at_s']:.3f} s: no stroke left "
        f"(available stroke held at 0), up to {peaks['peak_stop_force_kn']:.0f} kN on the "
        f"stop, impact impulse up to {peaks['peak_stop_impulse_kn_s']:.3g} kN·s",
        highlight=False,
    )


def _sweep_table(result: api.SweepResult, title: str) -> Table:
    name, unit = result.name, result.unit
    table = Table(
        f"{name} [{unit}]",
        "min stroke m",
        "peak travel m",
        "peak kN per tire",
        "bottoms out",
        "at s",
        "meets stop",
        "tire lifts",
        title=escape(title),
    )
    for r in result.rows:
        table.add_row(
            f"{r[name]:g}",
            f"{r['min_stroke_m']:.4f}",
            f"{r['peak_strut_travel_m']:.4f}",
            f"{r['peak_tire_force_kn']:.0f}",
            "yes" if r["bottoms_out"] else "no",
            "-" if r["bottoms_out_at_s"] is None else f"{r['bottoms_out_at_s']:.3f}",
            "yes" if r["reaches_stop"] else "no",
            "yes" if r["tire_leaves_ground"] else "no",
        )
    return table


def _show_sweep(result: api.SweepResult, as_json: bool) -> None:
    """Print a sweep's table and where it bottoms out (or the sweep as JSON)."""
    unit, found = result.unit, result.threshold
    if as_json:
        print_json(result.as_dict())
        return
    console.print(_sweep_table(result, result.title))
    if found is None:
        console.print("the strut does not bottom out anywhere in this sweep")
    elif not found["exact"]:
        console.print(f"bottoms out already at {found['value']:g} {unit}, the first value")
    else:
        console.print(
            f"smallest {result.name} that bottoms the strut: {found['value']:.4f} {unit} "
            f"(to {found['tolerance']:g} {unit})"
        )
    if result.written:
        _wrote(result.written)
    else:
        err_console.print(
            "[dim]--out FOLDER writes the sweep's table (CSV, JSON) and its figure[/]",
            highlight=False,
        )
