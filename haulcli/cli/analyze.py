"""``haulcli analyze`` and ``haulcli check``: the main job, and validation alone."""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
from rich.table import Table

from haulcli import api
from haulcli.cli._common import (
    console,
    err_console,
    error_text,
    escape,
    plural,
    print_json,
    say,
    user_errors,
    write_workbooks,
)
from haulcli.cli._guard import current, raise_if_signalled
from haulcli.cli._options import (
    ANALYSIS_CHOICES,
    DEFAULT_MAX_GAP,
    DEFAULT_TRUCK,
    OUTPUTS,
    READ,
    Analysis,
    Crs,
    DisplayUnit,
    DisplayUnits,
    Json,
    Logs,
    MaxGap,
    OldFormat,
    OldPass,
    OutFolder,
    Quiet,
    Seconds,
    TableFormat,
    TruckName,
    Workbook,
    analysing,
    analysis_keywords,
    reading,
    renamed,
)
from haulcli.cli._report import (
    CYCLES_SHOWN,
    batch_table,
    cycles_table,
    log_name,
    placing_line,
    positions_tables,
    problem_lines,
    quality_line,
)
from haulcli.contract import POSITIONS, LogOutputs
from haulcli.errors import UsageError, os_reason

if TYPE_CHECKING:  # the pipeline loads when a command runs, not for --help
    from haulcli.api import ReadOptions, Result

Plot = Annotated[
    bool,
    typer.Option(
        "--plot",
        rich_help_panel=OUTPUTS,
        help="Also write the figures as PNG (<stem>.png, <stem>.tires.png ...: "
        "docs/outputs.md lists them); they work with --seconds none.",
    ),
]
Report = Annotated[
    bool,
    typer.Option(
        "--report",
        rich_help_panel=OUTPUTS,
        help="Also write <stem>.report.html (one file, the figures inside) and "
        "<stem>.report.md; haulcli report redraws them later.",
    ),
]


@contextlib.contextmanager
def _progress(path: str, silent: bool):
    """Called at every chunk: a signal a library swallowed is raised again; and a
    rows-done counter on stderr while a log is analyzed, only on a terminal."""
    if silent or not err_console.is_terminal:
        yield lambda rows: raise_if_signalled()
        return
    columns = (
        SpinnerColumn(),
        TextColumn("{task.description}"),
        TextColumn("{task.completed:,} s"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=err_console, transient=True) as bar:
        task = bar.add_task(f"analyzing {escape(str(path))}", total=None)

        def advance(rows: int) -> None:
            raise_if_signalled()
            bar.advance(task, rows)

        yield advance


def _report(result: Result, quiet: bool) -> None:
    if result.found.listed and (not quiet or result.failed):
        err_console.print(problem_lines(result.found, errors_only=quiet))
    if result.failed:
        err_console.print(
            f"[bold red]Error:[/] {escape(result.file)}: the data stopped the analysis "
            f"({plural(result.found.errors, 'error')})",
            highlight=False,
        )
        if result.kept is not None:
            failed = LogOutputs.beside(result.kept).failed
            err_console.print(
                f"the last good outputs are kept as they were ({escape(str(result.kept))} "
                f"and the rest of its set); this run's problems: {escape(str(failed))}",
                highlight=False,
            )


@reading()
@analysing
def analyze(
    logs: Logs,
    out: OutFolder,
    seconds: Seconds = TableFormat.parquet,
    truck: TruckName = DEFAULT_TRUCK,
    plot: Plot = False,
    report: Report = False,
    xlsx: Workbook = False,
    display_units: DisplayUnits = DisplayUnit.kpa,
    analysis: Analysis = ANALYSIS_CHOICES,
    read: ReadOptions = READ,
    max_gap: MaxGap = DEFAULT_MAX_GAP,
    crs: Crs = None,
    quiet: Quiet = False,
    as_json: Json = False,
    table_format: OldFormat = None,
    old_pass: OldPass = None,
) -> None:
    """Compute every second for LF, RF, LR, RR and write <stem>.seconds.parquet (or .csv,
    or none), <stem>.events.csv, <stem>.cycles.csv and .parquet and <stem>.summary.json
    into --out.

    Exit code 0: analyzed (warnings allowed); 1: the data stopped the analysis of at least
    one log (the others are still analyzed); 2: a usage error.
    """
    seconds = renamed(seconds, table_format, "--seconds", "--format", TableFormat.parquet)
    passes = renamed(analysis["ground_pass"], old_pass, "--ground-pass", "--pass", 1)
    from haulcli.profiles import load_truck  # here: --help loads no numpy

    with user_errors(code=2):
        profile = load_truck(truck)
        keywords = analysis_keywords(analysis, passes=passes, max_gap=max_gap, crs=crs)
        options = api.analysis_options(**keywords)
        files = api.logs_to_analyze(logs, out, options=options, read=read)
    results, unwritten = [], 0
    for path in files:
        current["file"] = path
        result = _analyze_one(
            path, out, profile, options, read, seconds.value, (plot, report, display_units.value),
            quiet, as_json,
        )  # fmt: skip
        if result is None:
            unwritten += 1
            continue
        results.append(result)
    if len(results) > 1 and not quiet and not as_json:
        console.print(batch_table(results))
    if xlsx:
        _workbooks(out, results, display_units.value, quiet or as_json)
    if as_json:
        summaries = [r.summary for r in results]
        print_json(summaries[0] if len(summaries) == 1 else summaries)
    if unwritten or any(r.failed for r in results):
        raise typer.Exit(code=1)


def _workbooks(out, results, unit: str, silent: bool) -> None:
    """The analyzed logs' workbooks beside their outputs (``--xlsx``)."""
    summaries = [r.paths.summary for r in results if not r.failed and r.paths is not None]
    written = write_workbooks(out, unit, logs=summaries)
    if not silent and written:
        say("wrote {}", ", ".join(str(p) for p in written))


def _analyze_one(path, out, profile, options, read, seconds: str, drawn, quiet, as_json):
    """Analyze one log of the command and say what came of it (``drawn``: --plot,
    --report and --display-units); None where nothing of it was written: an option this
    log contradicts (a ground mode it needs), or outputs that could not be written (said
    on stderr; the other logs go on, and the exit is 1)."""
    plot, report, unit = drawn
    try:
        with _progress(path, quiet or as_json) as advance:
            try:
                result = api.analyze(
                    path, out, truck=profile, options=options, read=read, seconds=seconds,
                    progress=advance,
                )  # fmt: skip
            except api.AnalysisError as stopped:  # its failed summary is written
                assert stopped.result is not None
                result = stopped.result
    except UsageError as exc:  # an option that does not fit this log (no speed channel)
        say("[bold red]Error:[/] {}: {}", path, error_text(exc), err=True)
        return None
    except OSError as exc:  # a full disk, a mount gone read-only: this log's set is gone
        reason = os_reason(exc)
        err_console.print(
            f"[bold red]Error:[/] {escape(path)}: cannot write its outputs in "
            f"{escape(str(out))} ({escape(reason)}); "
            "nothing of this log was written",
            highlight=False,
        )
        return None
    if not result.failed:
        try:
            result.draw(plot=plot, report=report, display_units=unit)
        except OSError as exc:  # a full disk: the outputs stand, the figures cannot
            say(
                "[bold red]Error:[/] {}: cannot write its figures and reports in {} ({}); "
                "its outputs are written",
                path,
                out,
                os_reason(exc),
                err=True,
            )
            return None
        if not quiet:
            _notes(result, path)
    _report(result, quiet)
    if not quiet and not as_json and not result.failed:
        _print_log(result, unit)
    return result


def _notes(result: Result, path: str) -> None:
    """The warnings on an analyzed log's payload: its calibration's, its profile's."""
    block: dict = dict(result.summary.get("cycles") or {})
    calibration = block.get("payload_calibration")
    note = calibration.get("note") if calibration else None
    profile = (block.get("payload") or {}).get("profile_note")
    for text in (note, profile):
        if text:
            err_console.print(f"[yellow]Warning:[/] {escape(f'{path}: {text}')}", highlight=False)


def _print_log(result: Result, unit: str = "kpa") -> None:
    """An analyzed log on the terminal: its positions (pressures in ``unit``), its
    cycles, its quality, its files."""
    console.print(log_name(result.summary))
    for table in positions_tables(result.summary, unit):
        console.print(table)
    assert result.paths is not None  # analyzed into out
    rows = api.cycle_rows(result.summary, result.paths, limit=CYCLES_SHOWN)
    cycles = cycles_table(result.summary, rows)
    if cycles is not None:
        console.print(cycles)
    console.print(quality_line(result.summary), highlight=False)
    placing = placing_line(result.summary)
    if placing:
        console.print(escape(placing), highlight=False)
    wrote = ", ".join(str(p) for p in result.files)
    console.print(f"wrote {escape(wrote)}", highlight=False)


#: The channels ``check`` lists first, in this order (others after them).
MAPPED_CHANNELS = (
    "time",
    *POSITIONS,
    "speed",
    "payload",
    "cycle",
    "lat",
    "lon",
    "x",
    "y",
)


def column_mapping(summary: Mapping[str, Any]) -> Table | None:
    """Which column of a log became which channel, with its unit: the terminal's copy
    of the summary's ``input.columns`` and ``input.units``; None where the log could not
    be opened. A long export names its time, machine, field and value columns."""
    info = summary.get("input") or {}
    columns = info.get("columns") or {}
    if not columns:
        return None
    units = info.get("units") or {}
    if info.get("layout") == "trend":
        return _trend_mapping(info, columns, units)
    wide = info.get("layout") != "long"
    table = Table(
        "channel",
        "column",
        "unit",
        title=f"{escape(str(info.get('file')))}: columns",
        title_justify="left",
    )
    for channel in [*MAPPED_CHANNELS, *(c for c in columns if c not in MAPPED_CHANNELS)]:
        unit = info.get("time") if channel == "time" else units.get(channel)
        if channel in columns:
            table.add_row(channel, escape(str(columns[channel])), unit or "")
        elif channel in ("speed", "payload") and wide:
            table.add_row(channel, "[dim](none in this log)[/]", "")
    if not wide:
        channels = set(info.get("channels") or ()) | set(units)
        for channel in [c for c in MAPPED_CHANNELS[1:] if c in channels]:
            table.add_row(channel, "[dim](a field of the long export)[/]", units.get(channel, ""))
    ignored = info.get("ignored_columns") or []
    if ignored:
        table.caption = escape(f"ignored: {', '.join(map(str, ignored))}")
    return table


def _trend_mapping(info: dict, columns: dict, units: dict) -> Table:
    """A trend export's columns (time, parameter, statistics) and which parameter became
    which channel."""
    table = Table(
        "channel",
        "column or parameter",
        "unit",
        title=f"{escape(str(info.get('file')))}: a trend export, intervals of "
        f"{info.get('interval_s', 0):g} s",
        title_justify="left",
    )
    for key, column in columns.items():
        table.add_row(key, escape(str(column)), info.get("time") if key == "time" else "")
    parameters = info.get("parameters") or {}
    for name, channel in parameters.items():
        if channel is not None:
            table.add_row(channel, escape(str(name)), units.get(channel) or "")
    ignored = [n for n, c in parameters.items() if c is None]
    if ignored:
        table.caption = escape(f"parameters not read: {', '.join(ignored)}")
    return table


@reading(positions=False)
def check(
    logs: Logs,
    read: ReadOptions = READ,
    max_gap: MaxGap = DEFAULT_MAX_GAP,
    quiet: Quiet = False,
    as_json: Json = False,
) -> None:
    """Validate logs without analyzing them: every problem, all at once.

    Exit code 0: clean or warnings only; 1: errors that would stop the analysis; 2: usage.
    """
    with user_errors(code=2):
        files = api.find_logs(logs, machine=read.machine)
    results = []
    for path in files:
        current["file"] = path  # named by the guard should something unexpected happen
        results.append(api.check(path, read=read, max_gap=max_gap))
    for result in results:
        if as_json:
            if result.failed:  # the problems are in the JSON; stderr still says why exit 1
                err_console.print(
                    f"[bold red]Error:[/] {escape(result.file)}: "
                    f"{plural(result.found.errors, 'error')} would stop the analysis "
                    "(listed in the JSON)",
                    highlight=False,
                )
            continue
        if result.found.listed and (not quiet or result.failed):
            err_console.print(problem_lines(result.found, errors_only=quiet))
        if not quiet:
            mapping = column_mapping(result.summary)
            if mapping is not None:
                console.print(mapping)
            line = f"{result.file}: {quality_line(result.summary)}"
            console.print(escape(line), highlight=False)
    if as_json:
        data = [r.summary for r in results]
        print_json(data[0] if len(data) == 1 else data)
    if any(r.failed for r in results):
        raise typer.Exit(code=1)
