"""``haulcli batch``: a fleet's logs in one run, on every core or on a dask cluster."""

from __future__ import annotations

import contextlib
import dataclasses
import time
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import (
    BarColumn,
    Progress,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Column, Table

from haulcli import api
from haulcli.cli._common import (
    console,
    err_console,
    escape,
    plural,
    print_json,
    say,
    user_errors,
    write_workbooks,
)
from haulcli.cli._guard import Stopped, raise_if_signalled
from haulcli.cli._options import (
    ANALYSIS_CHOICES,
    DEFAULT_MAX_GAP,
    DEFAULT_TRUCK,
    OUTPUTS,
    READ,
    RUNNING,
    Analysis,
    Crs,
    DisplayUnit,
    DisplayUnits,
    Json,
    MaxGap,
    OldPass,
    OutFolder,
    Quiet,
    RoadsFile,
    Seconds,
    TableFormat,
    TruckName,
    Workbook,
    analysing,
    analysis_keywords,
    reading,
    renamed,
)
from haulcli.contract import FleetOutputs

if TYPE_CHECKING:
    from haulcli.api import BatchPlan, BatchResult, LogResult, ReadOptions

#: Trucks shown in the terminal's policy table (then the fleet's row); policy.csv has all.
TRUCKS_SHOWN = 40
#: Logs with warnings named after a run (the rest counted).
WARNED_SHOWN = 5


class Executor(StrEnum):
    """Where the logs are analyzed."""

    process = "process"
    dask = "dask"


Inputs = Annotated[
    list[str],
    typer.Argument(
        metavar="DIR|GLOB|FILE",
        help="Folders (searched recursively), glob patterns or log files: CSV, Parquet or "
        "Excel workbooks (.xlsx).",
    ),
]
Jobs = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        "-j",
        min=1,
        metavar="N",
        rich_help_panel=RUNNING,
        help="Logs analyzed at once: worker processes, or a LocalCluster's workers with "
        "--executor dask (default: the CPU count).",
    ),
]
ExecutorKind = Annotated[
    Executor,
    typer.Option(
        "--executor",
        rich_help_panel=RUNNING,
        help="process: a pool on this machine; dask: a dask.distributed cluster.",
    ),
]
Scheduler = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        rich_help_panel=RUNNING,
        help="With --executor dask, the scheduler of a running cluster (tcp://host:8786); "
        "without it a LocalCluster is started. Workers must reach the logs and --out by path.",
    ),
]
Force = Annotated[
    bool,
    typer.Option(
        "--force",
        rich_help_panel=RUNNING,
        help="Analyze every log again, even those up to date.",
    ),
]
RetryFailed = Annotated[
    bool,
    typer.Option(
        "--retry-failed",
        rich_help_panel=RUNNING,
        help="Try again the logs the data stopped, though their bytes and haulcli are the same.",
    ),
]
TruckIdFrom = Annotated[
    str | None,
    typer.Option(
        "--truck-id-from",
        metavar="REGEX",
        rich_help_panel=RUNNING,
        help="Take the truck id from the file name: the first group of this pattern "
        "(a long export's machine column comes first; else the file's stem).",
    ),
]


FleetFile = Annotated[
    Path | None,
    typer.Option(
        "--fleet",
        metavar="TRUCKS.csv",
        rich_help_panel=RUNNING,
        help="A fleet file (truck_id, profile; optional model, site, target_t): each "
        "truck's logs analyzed with its profile, judged against its target or its model's "
        "rated payload (a truck without a row uses --truck).",
    ),
]


@contextlib.contextmanager
def _progress(files: int, total_bytes: int, silent: bool):
    """Files done, log-seconds, rate and ETA on stderr, only on a terminal."""
    if silent or not err_console.is_terminal:
        yield None
        return
    columns = (
        SpinnerColumn(),
        TextColumn("batch"),
        BarColumn(),
        TextColumn("{task.fields[files]}/{task.fields[of]} files"),
        TextColumn("{task.fields[seconds]:,} log-s"),
        TextColumn("{task.fields[reports]}"),
        TextColumn("{task.fields[rate]:,.0f} log-s/s"),
        TimeRemainingColumn(),
        TimeElapsedColumn(),
    )
    start = time.monotonic()
    state = {"files": 0, "seconds": 0}
    with Progress(*columns, console=err_console, transient=True) as bar:
        task = bar.add_task(
            "", total=max(total_bytes, 1), files=0, of=files, seconds=0, rate=0, reports=""
        )

        def advance(result: LogResult, size: int) -> None:
            state["files"] += 1
            if result.status == "ok":
                state["seconds"] += result.seconds or 0
            state["reports"] = state.get("reports", 0) + (result.report_s > 0)
            rate = state["seconds"] / max(time.monotonic() - start, 1e-9)
            reports = plural(state["reports"], "report") if state["reports"] else ""
            bar.update(
                task,
                advance=size,
                files=state["files"],
                seconds=state["seconds"],
                rate=rate,
                reports=reports,
            )

        yield advance


def _size(path: str) -> int:
    try:
        return Path(path).stat().st_size
    except OSError:
        return 0


def _say_failure(result: LogResult) -> None:
    """The line analyze says for a log it could not analyze."""
    say("[bold red]Error:[/] {}: {}", result.file, result.message, err=True)


def _failures_table(results: list[LogResult]) -> Table:
    table = Table(
        Column("log", overflow="fold", ratio=2, min_width=12),
        "status",
        Column("message", ratio=2),
        Column("first problem", ratio=3),
        title="Logs not analyzed",
    )
    for r in results:
        if r.bad:
            cells = (r.file, r.status, r.message or "", r.reason or "-")
            table.add_row(*(escape(c) for c in cells))
    return table


def _number(value, digits: int = 1) -> str:
    return "-" if value is None else f"{value:,.{digits}f}"


def _policy_table(rows: list[dict]) -> Table:
    table = Table(
        Column("truck", overflow="fold"),
        "logs",
        "loads",
        "mean t",
        "mean %",
        ">110 %",
        ">120",
        "verdict",
        title="10/10/20 payload policy",
    )
    from haulcli.contract import percent_against  # the text rules load numpy: not for --help

    shown = rows if len(rows) <= TRUCKS_SHOWN + 1 else [*rows[:TRUCKS_SHOWN], rows[-1]]
    if len(shown) < len(rows):
        table.caption = (
            f"{len(rows) - 1} trucks: the first {TRUCKS_SHOWN} shown, policy.csv has all"
        )
    for row in shown:
        table.add_row(
            escape(row["truck_id"]) if row["truck_id"] else "[bold]fleet[/]",
            str(row["logs"]),
            str(row["loads"]),
            _number(row["mean_t"]),
            percent_against(row["mean_percent"]),
            _number(None if row["over_110_share"] is None else 100 * row["over_110_share"]),
            str(row["over_120"]),
            row["verdict"] or "-",
        )
    return table


BatchReport = Annotated[
    bool,
    typer.Option(
        "--report",
        rich_help_panel=OUTPUTS,
        help="Also write a self-contained HTML report of every log and of the fleet "
        "(as haulcli report does on the outputs); a log skipped as up to date keeps its "
        "report where that is newer than its outputs.",
    ),
]


@reading()
@analysing
def batch(
    inputs: Inputs,
    out: OutFolder,
    jobs: Jobs = None,
    executor: ExecutorKind = Executor.process,
    scheduler: Scheduler = None,
    force: Force = False,
    retry_failed: RetryFailed = False,
    truck_id_from: TruckIdFrom = None,
    fleet: FleetFile = None,
    seconds: Seconds = TableFormat.none,
    truck: TruckName = DEFAULT_TRUCK,
    analysis: Analysis = ANALYSIS_CHOICES,
    roads: RoadsFile = None,
    crs: Crs = None,
    read: ReadOptions = READ,
    max_gap: MaxGap = DEFAULT_MAX_GAP,
    report: BatchReport = False,
    xlsx: Workbook = False,
    display_units: DisplayUnits = DisplayUnit.kpa,
    quiet: Quiet = False,
    as_json: Json = False,
    old_pass: OldPass = None,
) -> None:
    """Analyze every log of folders, patterns and files, in parallel, into --out (mirroring
    the input folders), then write the fleet tables into --out/fleet/: logs.csv,
    policy.csv, struts.csv, summary.json and the cycles dataset cycles.parquet/.

    A re-run skips the logs whose outputs are up to date (same input bytes, haulcli version
    and options, every output as its summary records it) and the logs the data stopped
    whose bytes are the same (--retry-failed tries them); --force redoes them all. With
    --payload-calibration onboard each log's factor is fitted to its own cycles (for one
    factor per truck, run haulcli calibrate-payload and pass its profile with --truck). One
    batch at a time writes into a folder. Exit code 0: every log analyzed; 1: a log could
    not be (the others are) or the fleet tables could not be written; 2: a usage error, or
    another batch writing into --out; 130/143: interrupted (a re-run picks up where it
    stopped).
    """
    start = time.monotonic()
    passes = renamed(analysis["ground_pass"], old_pass, "--ground-pass", "--pass", 1)
    # A wrong option, no logs, no cluster: 2 (the workers start as the logs are found).
    from haulcli.profiles import load_truck  # here: --help loads no numpy

    with user_errors(code=2):
        api.check_executor(executor.value, scheduler)  # first: where the logs go
        profile = load_truck(truck)
        done = api.batch(
            inputs,
            out,
            truck=profile,
            jobs=jobs,
            executor=executor.value,
            scheduler=scheduler,
            force=force,
            retry_failed=retry_failed,
            truck_id_from=truck_id_from,
            fleet_file=fleet,
            seconds=seconds.value,
            roads=roads,
            report=report,
            display_units=display_units.value,
            run=lambda plan: _run(plan, quiet or as_json),
            **analysis_keywords(analysis, passes=passes, max_gap=max_gap, crs=crs),
            **dataclasses.asdict(read),
        )
    if xlsx:  # every analyzed log's workbook and the fleet's
        _workbooks(out, display_units.value, quiet or as_json)
    _said(done, time.monotonic() - start, executor, scheduler, quiet, as_json)


def _workbooks(out, unit: str, silent: bool) -> None:
    """Every analyzed log's workbook and the fleet's (``--xlsx``)."""
    written = write_workbooks(out, unit)
    if not silent:
        say("wrote {} workbooks in {}", len(written), out)


def _said(done: BatchResult, wall: float, executor, scheduler, quiet: bool, as_json: bool):
    """What a finished batch says: the logs not analyzed, then the run and the fleet (or
    its JSON); exit 1 where a log could not be analyzed."""
    failed = [r for r in done.logs if r.bad]
    if failed:
        err_console.print(_failures_table(done.logs))
    if as_json:
        print_json(done.summary)
    elif not quiet:
        _print_run(done, wall, executor, scheduler)
        if done.road is not None:
            from haulcli.cli.road import print_road

            print_road(done.road, console)
    if failed:
        raise typer.Exit(code=1)


def _run(plan: BatchPlan, silent: bool) -> list[LogResult]:
    """Run the planned batch: its notes and why it redoes every log first, the progress
    bar and each failure as it comes, a line on how far it got when stopped."""
    for note in plan.notes:
        say("[yellow]Warning:[/] {}", note, err=True)
    if plan.redo_reason and not silent:
        say("{}", plan.redo_reason)
    sizes = {path: _size(path) for path in plan.files}
    finished: list[LogResult] = []
    try:
        with _progress(len(sizes), sum(sizes.values()), silent) as advance:

            def on_result(result: LogResult) -> None:
                finished.append(result)
                if advance is not None:
                    advance(result, sizes.get(result.file, 0))
                if result.bad:
                    _say_failure(result)
                if result.note:  # its outputs were not what its summary said
                    say("[yellow]Note:[/] {}: {}", result.file, result.note, err=True)

            with user_errors(code=2):  # a cluster that cannot be reached
                # check: at every chunk of the logs this process analyzes itself
                return plan.run(on_result, check=raise_if_signalled)
    except (KeyboardInterrupt, Stopped):
        # Logs a worker finished whose result had not come back yet count too.
        done = plan.done(finished)
        err_console.print(
            f"{done} of {len(sizes)} logs were done before the stop; the same command "
            "goes on from there",
            highlight=False,
        )
        raise


def _loaded_trucks(rows: list[dict]) -> int:
    """The trucks whose loads the fleet's verdict is over (a truck whose every log failed
    has none)."""
    return sum(1 for r in rows if r["scope"] == "truck" and r["loads"])


def _failed_logs(summary: dict) -> str:
    """``; 3 logs failed (no truck, no loads: logs.csv lists them)``, or nothing."""
    counts = summary.get("logs") or {}
    failed = (counts.get("failed") or 0) + (counts.get("error") or 0)
    if not failed:
        return ""
    return f"; {plural(failed, 'log')} failed (not counted: logs.csv lists them)"


def _print_run(done: BatchResult, wall: float, executor: Executor, scheduler) -> None:
    summary, results, workers = done.summary, done.logs, done.workers
    counts = {s: sum(r.status == s for r in results) for s in ("ok", "skipped")}
    bad = len(results) - counts["ok"] - counts["skipped"]
    analyzed = done.seconds
    where = (
        f"on {escape(scheduler)}"
        if scheduler
        else f"{workers} {'dask ' if executor is Executor.dask else ''}worker"
        + ("s" if workers != 1 else "")
    )
    rate = f" ({analyzed / max(wall, 1e-9):,.0f} log-s/s, {where})" if analyzed else ""
    drawn = [r for r in results if r.report_s > 0]
    reports = ""
    if drawn:  # a re-run that only draws reports says where its time went
        spent = sum(r.report_s for r in drawn)
        reports = (
            f"; {plural(len(drawn), 'report')} drawn ({spent:.1f} s of the workers' time, "
            f"{spent / len(drawn):.2f} s a log)"
        )
    if done.reports_kept:  # a re-run's reports found up to date
        reports += f"; {plural(done.reports_kept, 'report')} up to date"
    if done.report_s > 0:  # after the workers: the fleet's, and any log's found stale
        after = "the fleet report" + (
            f" and {plural(done.reports_after, 'log report')}" if done.reports_after else ""
        )
        reports += f"; {after} drawn ({done.report_s:.1f} s)"
    console.print(
        f"{plural(len(results), 'log')}: {counts['ok']} analyzed, {counts['skipped']} up to date, "
        f"{bad} not analyzed; {analyzed:,} log-seconds in {wall:.1f} s{rate}{reports}",
        highlight=False,
    )
    for r in results:
        if r.report_error:
            say("[yellow]Warning:[/] {}: {}", r.file, r.report_error, err=True)
    if counts["skipped"]:
        console.print(
            f"skipped {plural(counts['skipped'], 'log')} already up to date (same input, "
            "haulcli version and options; --force redoes them)",
            highlight=False,
        )
    warned = [escape(r.log) for r in results if r.done and r.warnings]
    if warned:
        more = f" and {len(warned) - WARNED_SHOWN} more" if len(warned) > WARNED_SHOWN else ""
        console.print(
            f"[yellow]{plural(len(warned), 'analyzed log')} "
            f"{'has' if len(warned) == 1 else 'have'} warnings[/] (dropped samples, times "
            f"read as UTC ...; each summary lists them, fleet/logs.csv counts them): "
            f"{', '.join(warned[:WARNED_SHOWN])}{more}",
            highlight=False,
        )
    console.print(_policy_table(done.policy))
    verdict = summary["policy"]["verdict"]
    failed = ", ".join(summary["policy"]["failed"])
    loaded = _loaded_trucks(done.policy)
    console.print(
        f"fleet 10/10/20 verdict: {verdict or 'no loads'}"
        + (f" ({failed})" if failed else "")
        + f" over {plural(summary['loads'], 'load')} of {plural(loaded, 'truck')}"
        + (f" ({summary['trucks']} in the fleet)" if summary["trucks"] != loaded else "")
        + _failed_logs(summary),
        highlight=False,
    )
    for flag in summary["struts_flagged"]:
        say("strut {} {}: {}", flag["truck_id"], flag["position"], flag["state"])
    names = ", ".join(FleetOutputs.TABLES)
    say("wrote {}/{{{}}}", done.fleet.folder, names)
