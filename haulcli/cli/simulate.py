"""``haulcli simulate``: the thesis's two-mass truck model over a bump, a what-if tool."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import typer
from rich.table import Table

from haulcli import simulation as sim
from haulcli.cli._common import console, print_json, user_errors
from haulcli.errors import UsageError
from haulcli.io.writers import write_json, write_text
from haulcli.profiles import load_truck
from haulcli.reports.plots import plot_response


def _force(truck, position, force, load, log, at) -> float:
    given = [x is not None for x in (force, load, log)]
    if sum(given) != 1:
        raise UsageError("give the static load one way: --force, --load or --log with --at")
    if force is not None:
        return sim.parse_force(force)
    if load is not None:
        return sim.parse_load(load) * truck.strut(position).force_1g_kn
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


def simulate(
    position: str = typer.Option("LR", "--position", help="Strut position: LF, RF, LR, RR."),
    force: str = typer.Option(None, "--force", help="Static strut load, e.g. 2080kN."),
    load: str = typer.Option(None, "--load", help="Static load as a g-level, e.g. 1g or 1.2g."),
    log: Path = typer.Option(
        None, "--log", help="Take the static load from this log's pressure..."
    ),
    at: str = typer.Option(None, "--at", help="...at this time (ISO 8601 or seconds)."),
    bump: float = typer.Option(None, "--bump", help="Bump height (m) (thesis [7.4])."),
    pothole: float = typer.Option(None, "--pothole", help="Pothole depth (m)."),
    step: float = typer.Option(None, "--step", help="Step height (m)."),
    road: Path = typer.Option(None, "--road", help="Road profile CSV: distance m, elevation m."),
    speed: float = typer.Option(20.0, "--speed", help="Speed over --road (km/h)."),
    start: float = typer.Option(0.5, "--start", help="Time the wheel meets the bump or step (s)."),
    length: float = typer.Option(0.25, "--length", help="Time the wheel takes over the bump (s)."),
    duration: float = typer.Option(
        None, "--duration", help="Simulated time (s) (default 3, or the road's length)."
    ),
    sweep: str = typer.Option(
        None, "--sweep", help="bump=START:STOP:STEP (m) or load=START:STOP:STEP (g)."
    ),
    thesis_config: bool = typer.Option(
        False, "--thesis-config", help="The thesis's setup: m2 = m1, one tire's k2."
    ),
    truck: str = typer.Option("cat-797b", "--truck", help="Truck profile name or TOML file."),
    out: Path = typer.Option(
        Path("simulation"), "--out", "-o", help="Folder for the table, figure and summary."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the peaks as JSON."),
) -> None:
    """Run the two-mass model [7.2]-[7.3] of one loaded strut over a bump, pothole, step
    or road profile: peaks, whether and when it bottoms out, a table and a figure.

    With --sweep, a table of peaks per bump height (or load) and the smallest value that
    bottoms the strut.
    """
    with user_errors(code=2):
        profile = load_truck(truck)
        position = position.upper()
        if position not in profile.struts:
            raise UsageError(
                f"--position {position!r}: expected one of {', '.join(profile.struts)}"
            )
        sweep_spec = sim.parse_sweep(sweep) if sweep else None
        road_input = _road(bump, pothole, step, road, speed, start, length, duration)
        if sweep_spec and sweep_spec[0] == "load":
            if force is not None or log is not None:
                raise UsageError(
                    "--sweep load=... takes its loads in g: leave out --force and --log"
                )
            static = profile.strut(position).force_1g_kn
        else:
            static = _force(profile, position, force, load, log, at)
    with user_errors(code=1):
        if sweep_spec:
            _sweep(
                profile,
                position,
                static,
                road_input,
                sweep_spec,
                thesis_config,
                start,
                length,
                out,
                as_json,
            )
            return
        setup = sim.setup(profile, position, static, thesis_config)
        outcome = sim.run(setup, road_input)
    summary = {**outcome.peaks, "parameters": sim.parameters(setup, road_input)}
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "simulate.timeseries.csv", outcome.table.to_csv(index=False))
    write_json(out / "simulate.summary.json", summary)
    plot_response(outcome.table, out / "simulate.png", setup.threshold, road_input.description)
    if as_json:
        print_json(summary)
        return
    table = Table(
        "quantity", "value", title=f"{position} at {static:.0f} kN, {road_input.description}"
    )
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


def _sweep(profile, position, static, road_input, spec, thesis_config, start, length, out, as_json):
    name, values = spec
    rows = []

    def case(value):
        if name == "bump":
            road_value = sim.bump_road(value, start, length, road_input.duration)
            return sim.setup(profile, position, static, thesis_config), road_value
        return sim.setup(
            profile, position, value * profile.strut(position).force_1g_kn, thesis_config
        ), road_input

    for value in values:
        setup, road_value = case(value)
        rows.append({name: float(value), **sim.run(setup, road_value).peaks})
    found = None
    flags = [r["bottoms_out"] for r in rows]
    if any(flags):
        first = flags.index(True)
        if first == 0:
            found = {
                "value": rows[0][name],
                "exact": False,
                "note": "already bottoms at the first value of the sweep",
            }
        else:
            tolerance = 1e-4 if name == "bump" else 1e-3
            value = sim.threshold(
                lambda v: sim.run(*case(v)).peaks["bottoms_out"],
                rows[first - 1][name],
                rows[first][name],
                tolerance,
            )
            found = {"value": value, "exact": True, "tolerance": tolerance}
    unit = "m" if name == "bump" else "g"
    label = "bump" if name == "bump" else "load"
    result = {"sweep": name, "unit": unit, "rows": rows, "threshold": found}
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / f"sweep_{name}.json", result)
    write_text(out / f"sweep_{name}.csv", pd.DataFrame(rows).to_csv(index=False))
    if as_json:
        print_json(result)
        return
    table = Table(
        f"{label} [{unit}]",
        "min stroke m",
        "peak travel m",
        "peak tire kN",
        "bottoms out",
        "at s",
        "tire lifts",
        title=f"{position} sweep of {label}",
    )
    for r in rows:
        table.add_row(
            f"{r[name]:g}",
            f"{r['min_stroke_m']:.4f}",
            f"{r['peak_strut_travel_m']:.4f}",
            f"{r['peak_tire_force_kn']:.0f}",
            "yes" if r["bottoms_out"] else "no",
            "-" if r["bottoms_out_at_s"] is None else f"{r['bottoms_out_at_s']:.3f}",
            "yes" if r["tire_leaves_ground"] else "no",
        )
    console.print(table)
    if found is None:
        console.print("the strut does not bottom out anywhere in this sweep")
    elif not found["exact"]:
        console.print(f"bottoms out already at {found['value']:g} {unit}, the first value")
    else:
        what = "smallest bump" if name == "bump" else "smallest load"
        console.print(
            f"{what} that bottoms the strut: {found['value']:.4f} {unit} "
            f"(to {found['tolerance']:g} {unit})"
        )
    console.print(
        f"wrote {out / f'sweep_{name}.csv'}, {out / f'sweep_{name}.json'}", highlight=False
    )
