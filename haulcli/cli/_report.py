"""Rich renderings shared by commands: problems, per-position summaries, data quality."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from rich.console import Group
from rich.table import Table
from rich.text import Text

from haulcli import api
from haulcli.cli._common import escape, plural

if TYPE_CHECKING:
    from haulcli.api import Problems


def positions_tables(summary: Mapping[str, Any], unit: str = "kpa") -> list[Table]:
    """Per-position extremes and bottoming counts of one analyzed log (and the ground's):
    a row per quantity and a column per position, so the table fits an 80-column
    terminal however many quantities it has; with ``--bands`` the ends of a quantity's
    band are rows of their own under it; pressures in ``unit`` (``--display-units``)."""
    positions = summary["positions"]
    tables: list[Table] = []
    for title, fields in api.summary_fields(summary, unit):
        table = Table(title=title)  # the log's name on a line of its own (log_name)
        table.add_column("")
        for position in positions:
            table.add_column(position, justify="right", overflow="fold")
        for f in fields:
            table.add_row(
                f"{f.label} {f.detail}", *(f.show(e.get(f.key)) for e in positions.values())
            )
            for end in ("low", "high"):
                band = [e.get(f"{f.key}_{end}") for e in positions.values()]
                if any(v is not None for v in band):
                    table.add_row(f"  band {end}", *(f.show(v) for v in band), style="dim")
        tables.append(table)
    return tables


def log_name(summary: Mapping[str, Any]) -> Text:
    """The log's name as the line above its tables: whole, folded at the terminal's
    width where it is longer (a table's title would break it, or cut it)."""
    return Text(summary["input"]["file"], style="bold", overflow="fold")


#: Cycles shown in the terminal; the cycles file has them all.
CYCLES_SHOWN = 20


def _number(value, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def cycles_table(summary: Mapping[str, Any], rows: list[dict]) -> Table | None:
    """The haul cycles of one analyzed log: passes, payload, policy, placement of its
    first :data:`CYCLES_SHOWN` ``rows`` (read from its cycles file,
    :func:`haulcli.io.cycle_file.cycle_rows`); the caption gives the set's 10/10/20 verdict
    and any strut flagged."""
    cycles = summary.get("cycles")
    if not cycles or not cycles["count"] or not rows:
        return None
    table = Table(
        "cycle",
        "passes",
        "payload\nt",
        "vs on-\nboard %",
        "policy",
        "front\nshare",
        "left\nshare",
        "placement",
        title="Haul cycles (* partial; the cycles file has every column)",
    )
    for row in rows[:CYCLES_SHOWN]:
        table.add_row(
            f"{row['cycle']}{'*' if row['partial'] else ''}",
            "-" if row["passes"] is None else str(row["passes"]),
            _number(row["payload_t"], 1),
            _number(row["payload_diff_pct"], 1),
            escape(row["policy"] or "-"),
            _number(row["front_share"], 3),
            _number(row["left_share"], 3),
            (row["placement"] or "-").replace("+", " + "),  # wraps in its cell
        )
    table.caption = escape(_cycles_caption(cycles))  # a note may name a file
    return table


def _cycles_caption(cycles: dict) -> str:
    policy = cycles["policy"]
    lines = []
    if cycles["count"] > CYCLES_SHOWN:
        lines.append(f"first {CYCLES_SHOWN} of {cycles['count']} cycles; the cycles file has all")
    if policy.get("verdict"):
        failed = f" ({', '.join(policy['failed'])})" if policy["failed"] else ""
        lines.append(
            f"10/10/20 over {policy['loads']} loads, target {policy['target_t']:g} t: "
            f"{policy['verdict']}{failed}"
        )
    flagged = [
        f"{p} {e['state']}" for p, e in cycles["struts"].items() if e["state"] not in (None, "ok")
    ]
    if flagged:
        lines.append("struts: " + ", ".join(flagged))
    calibration = _calibration_line(cycles.get("payload_calibration"))
    if calibration:
        lines.append(calibration)
    return "\n".join(lines)


def _calibration_line(calibration: dict | None) -> str | None:
    """The payload calibration the cycles carry, where it is not the uncalibrated 1 of
    the profile (None then)."""
    if not calibration:
        return None
    if calibration.get("source") == "onboard":
        return (
            f"payload calibration {calibration['factor']:.4f} "
            f"± {calibration['standard_error']:.4f}, fitted to {calibration['cycles']} cycles "
            "against the on-board channel (so it is no independent check here)"
        )
    if calibration.get("note"):
        return calibration["note"]
    if calibration.get("factor") != 1.0:
        return f"payload calibration {calibration['factor']:.4g} (truck profile)"
    return None


def quality_line(summary: Mapping[str, Any]) -> str:
    """Data-quality counts of one log on one line."""
    q = summary["quality"]
    counts = ", ".join(f"{k} {n}" for k, n in q["problems"].items() if n)
    resolution = summary.get("resolution")
    if resolution:  # a trend export: intervals, not seconds
        note = (summary.get("cycles") or {}).get("note")
        return (
            f"{plural(resolution['intervals'], 'interval')} of {resolution['interval_s']:g} s "
            f"(a trend export: no per-second values); "
            f"{plural(q['errors'], 'error')}, {plural(q['warnings'], 'warning')}"
            + (f" ({counts})" if counts else "")
            + (f"\nno haul cycles: {note}" if note else "")
        )
    dropped = sum(q.get("dropped_samples", {}).values())
    return (
        f"{plural(q.get('seconds', 0), 'second')}, {plural(q.get('gaps', 0), 'gap')}, "
        f"{plural(dropped, 'sample')} dropped; "
        f"{plural(q['errors'], 'error')}, {plural(q['warnings'], 'warning')}"
        + (f" ({counts})" if counts else "")
    )


def placing_line(summary: Mapping[str, Any]) -> str | None:
    """How a ``--positions`` file placed the log's seconds, on one line (None without
    one): its truck's fixes, the clocks' offset and how it was found, the seconds at a
    fix, between fixes and unplaced."""
    feed = (summary.get("input") or {}).get("positions")
    if not feed:
        return None
    seconds = feed.get("seconds") or {}
    offset = feed.get("offset") or {}
    if offset.get("source") == "auto" and offset.get("clear"):
        clock = f"clock offset {feed['offset_s']:+.0f} s (matched, r {offset.get('match'):.2f})"
    elif offset.get("source") == "given":
        clock = f"clock offset {feed['offset_s']:+.0f} s (given)"
    elif offset.get("source") == "none":
        clock = f"clocks not matched ({offset.get('reason')})"
    else:
        clock = "clocks not matched"
    truck = f" of {feed['truck']}" if feed.get("truck") else ""
    every = feed.get("median_fix_interval_s")
    interval = f", every {every:g} s" if every else ""
    return (
        f"positions: {feed.get('fixes', 0)} fixes{truck}{interval}; {clock}; "
        f"{seconds.get('interpolated', 0)} seconds between fixes, {seconds.get('fix', 0)} at "
        f"a fix, {seconds.get('unplaced', 0)} unplaced"
    )


def problem_lines(problems: Problems, errors_only: bool = False) -> Group:
    """Every listed problem of one log under a heading naming the file, alike problems
    (one kind, column and message) as one line: its severity, then kind, column and what,
    how many, the first and last row and one example (:func:`_grouped`), as one sentence
    that wraps under itself at the terminal's width; with ``errors_only`` (``--quiet``)
    only those that stopped it."""
    lines = Table.grid(padding=(0, 1))
    lines.add_column(no_wrap=True)
    lines.add_column()
    shown = [p for p in problems.listed if p.severity == "error" or not errors_only]
    listed = 0
    for severity, text, count in _grouped(shown, problems):
        style = "red" if severity == "error" else "yellow"
        lines.add_row(Text(severity, style=style), Text(text))  # from the log: no markup
        listed += count
    total = problems.errors if errors_only else sum(problems.counts.values())
    if total > listed:
        lines.add_row(
            "", f"{listed} of {total} problems listed; the summary counts them all by kind"
        )
    return Group(Text(f"Problems in {problems.file}", style="bold"), lines)  # Text: no markup


def _grouped(shown: list, problems: Problems) -> list[tuple[str, str, int]]:
    """(severity, text, how many it counts) a line: a problem alone as it is (kind, row,
    column, what and value); alike problems (one severity, kind, column and message) as
    one: kind, column, what, how many (all of the kind where they are its only group,
    the summary's count), the first and last row, and the first one's value."""
    groups: dict[tuple, list] = {}
    for p in shown:
        groups.setdefault((p.severity, p.kind, p.column, p.message), []).append(p)
    per_kind: dict[str, int] = {}
    for _, kind, _, _ in groups:
        per_kind[kind] = per_kind.get(kind, 0) + 1
    out = []
    for (severity, kind, column, message), alike in groups.items():
        first = alike[0]
        if len(alike) == 1:
            where = ", ".join(
                w for w in ("" if first.row is None else f"row {first.row}", column) if w
            )
            text = kind + (f", {where}" if where else "") + f": {message}"
            if first.value:
                text += f"; value {first.value}"
            out.append((severity, text, 1))
            continue
        count = len(alike)
        if per_kind[kind] == 1:
            count = max(count, int(problems.counts.get(kind, 0)))
        rows = [p.row for p in alike if p.row is not None]
        text = kind + (f", {column}" if column else "") + f": {message}: {count} times"
        if rows:
            listed = f"the first {len(alike)} in " if count > len(alike) else ""
            text += f", {listed}rows {min(rows)} to {max(rows)}"
        if first.value:
            at = "" if first.row is None else f" at row {first.row}"
            text += f"; e.g. value {first.value}{at}"
        out.append((severity, text, count))
    return out


def batch_table(results) -> Table:
    """One line per log of a batch: status, seconds, problems, bottoming, smallest stroke."""
    table = Table(title=plural(len(results), "log"))
    table.add_column("log", overflow="fold", ratio=3, min_width=12)
    for header in ("status", "seconds", "errors", "warnings", "bottoming\nevents", "min stroke\nm"):
        table.add_column(header)
    for result in results:
        summary = result.summary
        quality = summary["quality"]
        positions = summary.get("positions", {})
        events = sum(p["bottoming_events"] for p in positions.values())
        strokes = [p["min_stroke_m"] for p in positions.values() if p["min_stroke_m"] is not None]
        status = "[red]failed[/]" if result.failed else "ok"
        table.add_row(
            escape(result.file),
            status,
            str(quality.get("seconds", "-")),
            str(quality["errors"]),
            str(quality["warnings"]),
            str(events) if positions else "-",
            f"{min(strokes):.4f}" if strokes else "-",
        )
    return table
