"""``haulcli simulate``: the thesis's two-mass truck model over a bump, a what-if tool."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from haulcli import simulation as sim
from haulcli.cli._common import console, print_json, user_errors
from haulcli.cli._options import DEFAULT_TRUCK, Json, Position, TruckName
from haulcli.cli._parse import parse_force, parse_load, parse_sweep
from haulcli.errors import HaulError, UsageError
from haulcli.io.writers import write_json, write_text
from haulcli.profiles import Truck, load_truck

DEFAULT_OUT = Path("simulation")

StrutPosition = Annotated[
    Position,
    typer.Option(
        "--position", case_sensitive=False, metavar="<LF|RF|LR|RR>", help="Strut position."
    ),
]
Force = Annotated[str | None, typer.Option("--force", help="Static strut load, e.g. 2080kN.")]
Load = Annotated[
    str | None, typer.Option("--load", help="Static load as a g-level, e.g. 1g or 1.2g.")
]
LogFile = Annotated[
    Path | None, typer.Option("--log", help="Take the static load from this log's pressure...")
]
At = Annotated[str | None, typer.Option("--at", help="...at this time (ISO 8601 or seconds).")]
Bump = Annotated[float | None, typer.Option("--bump", help="Bump height (m) (thesis [7.4]).")]
Pothole = Annotated[float | None, typer.Option("--pothole", help="Pothole depth (m).")]
Step = Annotated[float | None, typer.Option("--step", help="Step height (m).")]
RoadFile = Annotated[
    Path | None, typer.Option("--road", help="Road profile CSV: distance m, elevation m.")
]
Speed = Annotated[float, typer.Option("--speed", help="Speed over --road (km/h).")]
Start = Annotated[float, typer.Option("--start", help="Time the wheel meets the bump or step (s).")]
Length = Annotated[float, typer.Option("--length", help="Time the wheel takes over the bump (s).")]
Duration = Annotated[
    float | None,
    typer.Option("--duration", help="Simulated time (s) (default 3, or the road's length)."),
]
SweepRange = Annotated[
    str | None,
    typer.Option("--sweep", help="bump=START:STOP:STEP (m) or load=START:STOP:STEP (g)."),
]
ThesisConfig = Annotated[
    bool, typer.Option("--thesis-config", help="The thesis's setup: m2 = m1, one tire's k2.")
]
OutFolder = Annotated[
    Path, typer.Option("--out", "-o", help="Folder for the table, figure and summary.")
]


def _static_force(truck: Truck, position: str, force, load, log, at, spec) -> float | None:
    """The static strut load [kN] given one way; None for a load sweep (loads in g)."""
    if spec and spec[0] == "load":
        if force is not None or log is not None:
            raise UsageError("--sweep load=... takes its loads in g: leave out --force and --log")
        return None
    given = [x is not None for x in (force, load, log)]
    if sum(given) != 1:
        raise UsageError("give the static load one way: --force, --load or --log with --at")
    if force is not None:
        return parse_force(force)
    if load is not None:
        return parse_load(load) * truck.strut(position).force_1g_kn
    if at is None:
        raise UsageError("--log needs --at TIME (ISO 8601 or seconds, as the log writes it)")
    pressure = sim.pressure_at(log, at, position)
    return pressure * truck.strut(position).cylinder_area_m2


def _road(bump, pothole, step, road, speed, start, length, duration) -> sim.Road:
    given = [x is not None for x in (bump, pothole, step, road)]
    if sum(given) > 1:
        raise UsageError("give one road input: --bump, --pothole, --step or --road")
    if road is not None:
        return sim.profile_road(road, speed, duration)
    if step is not None:
        return sim.step_road(step, start, duration or 3.0)
    height = bump if bump is not None else -abs(pothole) if pothole is not None else 0.0
    return sim.bump_road(height, start, length, duration or 3.0)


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
    position: StrutPosition = Position.LR,
    force: Force = None,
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
    out: OutFolder = DEFAULT_OUT,
    as_json: Json = False,
) -> None:
    """Run the two-mass model [7.2]-[7.3] of one loaded strut over a bump, pothole, step
    or road profile: peaks, whether and when it bottoms out, a table and a figure.

    With --sweep, a table of peaks per bump height (or load) and the smallest value that
    bottoms the strut.
    """
    strut = position.value
    with user_errors(code=2):
        profile = load_truck(truck)
        spec = parse_sweep(sweep) if sweep else None
        road_input = _road(bump, pothole, step, road, speed, start, length, duration)
        static = _static_force(profile, strut, force, load, log, at, spec)
    if spec:
        with user_errors(code=1), _naming_the_second(log, at):
            found = sim.sweep(
                profile, strut, *spec, road_input, static, thesis_config, start, length
            )
        _show_sweep(found, strut, out, as_json)
        return
    with user_errors(code=1), _naming_the_second(log, at):
        setup = sim.setup(profile, strut, static, thesis_config)
        outcome = sim.run(setup, road_input)
    _show_run(setup, outcome, road_input, out, as_json)


def _show_run(setup: sim.Setup, outcome: sim.Outcome, road: sim.Road, out: Path, as_json):
    """Write the time series, summary and figure of one run; print its peaks."""
    summary = {**outcome.peaks, "parameters": sim.parameters(setup, road)}
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "simulate.timeseries.csv", outcome.table.to_csv(index=False))
    write_json(out / "simulate.summary.json", summary)
    from haulcli.reports.plots import plot_response

    title = f"{setup.position} at {setup.model.force:.0f} kN, {road.description}"
    plot_response(outcome.table, out / "simulate.png", setup.threshold, title)
    if as_json:
        print_json(summary)
        return
    table = Table("quantity", "value", title=title)
    for key, value in outcome.peaks.items():
        table.add_row(
            key,
            "-" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value),
        )
    console.print(table)
    console.print(
        f"wrote {out / 'simulate.timeseries.csv'}, {out / 'simulate.png'}, "
        f"{out / 'simulate.summary.json'}",
        highlight=False,
    )


def _sweep_table(result: sim.Sweep, position: str) -> Table:
    name, unit = result.name, result.unit
    table = Table(
        f"{name} [{unit}]",
        "min stroke m",
        "peak travel m",
        "peak tire kN",
        "bottoms out",
        "at s",
        "tire lifts",
        title=f"{position} sweep of {name}",
    )
    for r in result.rows:
        table.add_row(
            f"{r[name]:g}",
            f"{r['min_stroke_m']:.4f}",
            f"{r['peak_strut_travel_m']:.4f}",
            f"{r['peak_tire_force_kn']:.0f}",
            "yes" if r["bottoms_out"] else "no",
            "-" if r["bottoms_out_at_s"] is None else f"{r['bottoms_out_at_s']:.3f}",
            "yes" if r["tire_leaves_ground"] else "no",
        )
    return table


def _show_sweep(result: sim.Sweep, position: str, out: Path, as_json: bool) -> None:
    """Write a sweep's table as CSV and JSON; print it and where it bottoms out."""
    name, unit, found = result.name, result.unit, result.threshold
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / f"sweep_{name}.json", result.as_dict())
    import pandas as pd

    write_text(out / f"sweep_{name}.csv", pd.DataFrame(result.rows).to_csv(index=False))
    if as_json:
        print_json(result.as_dict())
        return
    console.print(_sweep_table(result, position))
    if found is None:
        console.print("the strut does not bottom out anywhere in this sweep")
    elif not found["exact"]:
        console.print(f"bottoms out already at {found['value']:g} {unit}, the first value")
    else:
        console.print(
            f"smallest {name} that bottoms the strut: {found['value']:.4f} {unit} "
            f"(to {found['tolerance']:g} {unit})"
        )
    console.print(
        f"wrote {out / f'sweep_{name}.csv'}, {out / f'sweep_{name}.json'}", highlight=False
    )
