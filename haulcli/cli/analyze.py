"""``haulcli analyze`` and ``haulcli check``: the main job, and validation alone."""

from __future__ import annotations

import contextlib
from pathlib import Path

import typer
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from haulcli.cli._common import console, err_console, print_json, user_errors
from haulcli.cli._report import batch_table, positions_tables, problems_table, quality_line
from haulcli.errors import HaulError, UsageError
from haulcli.io.columns import PRESSURE_UNITS
from haulcli.io.readers import parse_column_map
from haulcli.io.writers import write_text
from haulcli.jobs import ReadOptions, Result, analyze_log, check_log, stem
from haulcli.pipeline import Options
from haulcli.profiles import load_truck

LOG_SUFFIXES = (".csv", ".parquet", ".pq")

LOGS = typer.Argument(
    ..., help="Log files (CSV or Parquet), folders of them, or - for CSV on stdin."
)
UNITS = typer.Option(
    None, "--units", help="Pressure unit where the header gives none: kpa, psi, bar, mpa."
)
MAP = typer.Option(
    None, "--map", help="Name a column: LR=COLUMN (repeatable).", metavar="CHANNEL=COLUMN"
)
STRICT = typer.Option(
    False, "--strict", help="Treat warnings (gaps, dropped samples, repeated seconds) as errors."
)
MAX_GAP = typer.Option(
    5.0, "--max-gap", help="Models with memory restart after a gap longer than this (s)."
)
MACHINE = typer.Option(
    None, "--machine", help="In a long export of several machines, the one to read."
)
QUIET = typer.Option(False, "--quiet", "-q", help="Print nothing but errors.")
JSON = typer.Option(False, "--json", help="Print the summary as JSON to stdout.")


def expand(logs: list[str]) -> list[str]:
    """Files as given; folders become the logs inside them, sorted."""
    files: list[str] = []
    for log in logs:
        path = Path(log)
        if log != "-" and path.is_dir():
            found = sorted(str(p) for p in path.iterdir() if p.suffix.lower() in LOG_SUFFIXES)
            if not found:
                raise HaulError(f"{log}: no .csv or .parquet logs in this folder")
            files += found
        else:
            files.append(log)
    stems: dict[str, str] = {}
    for f in files:
        if stem(f) in stems:
            raise HaulError(
                f"{stems[stem(f)]} and {f} would write the same outputs "
                f"({stem(f)}.*): analyze them into different --out folders"
            )
        stems[stem(f)] = f
    return files


@contextlib.contextmanager
def _progress(path: str, silent: bool):
    """A rows-done counter on stderr while a log is analyzed, only on a terminal."""
    if silent or not err_console.is_terminal:
        yield None
        return
    columns = (
        SpinnerColumn(),
        TextColumn("{task.description}"),
        TextColumn("{task.completed:,} s"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=err_console, transient=True) as bar:
        task = bar.add_task(f"analyzing {path}", total=None)
        yield lambda rows: bar.advance(task, rows)


def _read_options(units, column_map, machine, strict) -> ReadOptions:
    if units is not None and units.lower() not in PRESSURE_UNITS:
        raise HaulError(f"--units {units!r}: expected one of {', '.join(PRESSURE_UNITS)}")
    return ReadOptions(units, parse_column_map(column_map), machine, strict)


def _extras(result: Result, base: Path, plot: bool, report: bool) -> None:
    """The figure and the Markdown report of an analyzed log, beside its outputs."""
    figure = None
    if plot:
        from haulcli.reports.plots import plot_seconds

        figure = plot_seconds(result.outputs[0], base.with_name(base.name + ".png"))
        result.outputs.append(figure)
    if report:
        from haulcli.reports.markdown import render

        target = base.with_name(base.name + ".report.md")
        write_text(target, render(result.summary, figure.name if figure else None))
        result.outputs.append(target)


def _report(result: Result, quiet: bool) -> None:
    if result.problems.listed and (not quiet or result.failed):
        err_console.print(problems_table(result.problems))
    if result.failed:
        err_console.print(
            f"[bold red]Error:[/] {result.file}: the data stopped the analysis "
            f"({result.problems.errors} errors)",
            highlight=False,
        )


def analyze(
    logs: list[str] = LOGS,
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the outputs."),
    fmt: str = typer.Option("parquet", "--format", help="Per-second table format: parquet or csv."),
    truck: str = typer.Option("cat-797b", "--truck", help="Truck profile name or TOML file."),
    ground: str = typer.Option("rigid", "--ground", help="rigid or oilsand."),
    ground_mode: str = typer.Option(
        None, "--ground-mode", help="standing or moving, for logs without a speed channel."
    ),
    passes: int = typer.Option(1, "--pass", help="Which pass over this road (1 = fresh ground)."),
    plot: bool = typer.Option(
        False, "--plot", help="Also write <stem>.png: stroke and pressure over time."
    ),
    report: bool = typer.Option(
        False,
        "--report",
        help="Also write <stem>.report.md, a Markdown report (with --plot, embedding the figure).",
    ),
    units: str = UNITS,
    column_map: list[str] = MAP,
    machine: str = MACHINE,
    max_gap: float = MAX_GAP,
    strict: bool = STRICT,
    quiet: bool = QUIET,
    as_json: bool = JSON,
) -> None:
    """Compute every second for LF, RF, LR, RR and write <stem>.seconds.parquet (or .csv),
    <stem>.events.csv and <stem>.summary.json into --out.

    Exit code 0: analyzed (warnings allowed); 1: the data stopped the analysis of at least
    one log (the others are still analyzed); 2: a usage error.
    """
    with user_errors(code=2):
        if fmt not in ("parquet", "csv"):
            raise HaulError(f"--format {fmt!r}: expected parquet or csv")
        profile = load_truck(truck)
        options = Options(ground, ground_mode, passes, max_gap)
        read = _read_options(units, column_map, machine, strict)
        files = expand(logs)
    results = []
    for path in files:
        try:
            with _progress(path, quiet or as_json) as advance:
                result = analyze_log(path, out, profile, options, read, fmt, advance)
        except UsageError as exc:  # an option that does not fit this log (no speed channel)
            err_console.print(f"[bold red]Error:[/] {path}: {exc}", highlight=False)
            raise typer.Exit(code=2) from None
        if not result.failed:
            _extras(result, out / stem(path), plot, report)
        results.append(result)
        _report(result, quiet)
        if not quiet and not as_json and not result.failed:
            for table in positions_tables(result.summary):
                console.print(table)
            console.print(quality_line(result.summary), highlight=False)
            console.print("wrote " + ", ".join(str(p) for p in result.outputs), highlight=False)
    if len(results) > 1 and not quiet and not as_json:
        console.print(batch_table(results))
    if as_json:
        summaries = [r.summary for r in results]
        print_json(summaries[0] if len(summaries) == 1 else summaries)
    if any(r.failed for r in results):
        raise typer.Exit(code=1)


def check(
    logs: list[str] = LOGS,
    units: str = UNITS,
    column_map: list[str] = MAP,
    machine: str = MACHINE,
    max_gap: float = MAX_GAP,
    strict: bool = STRICT,
    quiet: bool = QUIET,
    as_json: bool = typer.Option(False, "--json", help="Print the problems as JSON to stdout."),
) -> None:
    """Validate logs without analyzing them: every problem, all at once.

    Exit code 0: clean or warnings only; 1: errors that would stop the analysis; 2: usage.
    """
    with user_errors(code=2):
        read = _read_options(units, column_map, machine, strict)
        files = expand(logs)
    results = [check_log(path, read, max_gap) for path in files]
    for result in results:
        if as_json:
            continue
        if result.problems.listed:
            err_console.print(problems_table(result.problems))
        if not quiet:
            console.print(f"{result.file}: {quality_line(result.summary)}", highlight=False)
    if as_json:
        data = [r.summary for r in results]
        print_json(data[0] if len(data) == 1 else data)
    if any(r.failed for r in results):
        raise typer.Exit(code=1)
