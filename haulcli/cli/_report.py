"""Rich renderings shared by commands: problems, per-position summaries, data quality."""

from __future__ import annotations

from rich.table import Table

from haulcli.io.validation import Problems

#: (summary key, header, format) of the per-position table analyze prints.
_POSITION_COLUMNS = (
    ("min_stroke_m", "min stroke m", "{:.4f}"),
    ("max_pressure_kpa", "max pressure kPa", "{:.0f}"),
    ("max_g_level", "max g", "{:.2f}"),
    ("bottoming_events", "bottoming events", "{}"),
    ("bottoming_seconds", "bottoming s", "{}"),
    ("max_suspension_strain", "max susp. strain", "{:.3f}"),
    ("max_tire_strain", "max tire strain", "{:.3f}"),
    ("max_total_strain", "max total strain", "{:.3f}"),
)
_OILSAND_COLUMNS = (
    ("max_sinkage_m", "max sinkage m", "{:.3f}"),
    ("max_ground_stress_kpa", "max ground stress kPa", "{:.0f}"),
    ("max_rut_depth_m", "max rut depth m", "{:.4f}"),
)


def _fmt(template: str, value) -> str:
    return "-" if value is None else template.format(value)


def positions_table(summary: dict) -> Table:
    """Per-position extremes and bottoming counts of one analyzed log."""
    columns = _POSITION_COLUMNS
    if summary["parameters"]["ground"] == "oilsand":
        columns += _OILSAND_COLUMNS
    table = Table("position", *(c[1] for c in columns), title=summary["input"]["file"])
    for position, entry in summary["positions"].items():
        table.add_row(position, *(_fmt(fmt, entry.get(key)) for key, _, fmt in columns))
    return table


def quality_line(summary: dict) -> str:
    """Data-quality counts of one log on one line."""
    q = summary["quality"]
    counts = ", ".join(f"{k} {n}" for k, n in q["problems"].items() if n)
    dropped = sum(q.get("dropped_samples", {}).values())
    return (
        f"{q.get('seconds', 0)} seconds, {q.get('gaps', 0)} gaps, {dropped} samples dropped; "
        f"{q['errors']} errors, {q['warnings']} warnings" + (f" ({counts})" if counts else "")
    )


def problems_table(problems: Problems) -> Table:
    """Every listed problem of one log (the title names the file): row, column, what, value."""
    table = Table(
        "row",
        "column",
        "severity",
        "kind",
        "what",
        "value",
        title=f"Problems in {problems.file}",
    )
    for p in problems.listed:
        style = "red" if p.severity == "error" else "yellow"
        table.add_row(
            "-" if p.row is None else str(p.row),
            p.column or "-",
            f"[{style}]{p.severity}[/]",
            p.kind,
            p.message,
            p.value or "",
        )
    listed = len(problems.listed)
    total = sum(problems.counts.values())
    if total > listed:
        table.caption = f"{listed} of {total} problems listed; the summary counts them all by kind"
    return table
