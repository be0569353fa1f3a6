"""A Markdown report of one analyzed log, from its summary: for a shift report or a ticket."""

from __future__ import annotations

#: (summary key, header, format) for the per-position table.
_POSITIONS = (
    ("min_stroke_m", "min stroke (m)", "{:.4f}"),
    ("min_stroke_m_at", "at", "{}"),
    ("max_pressure_kpa", "max pressure (kPa)", "{:.0f}"),
    ("max_g_level", "max g", "{:.2f}"),
    ("bottoming_events", "bottoming events", "{}"),
    ("bottoming_seconds", "bottoming s", "{}"),
    ("max_suspension_strain", "max strut strain", "{:.3f}"),
    ("max_tire_strain", "max tire strain", "{:.3f}"),
)
_GROUND = (
    ("max_sinkage_m", "max sinkage (m)", "{:.3f}"),
    ("max_ground_stress_kpa", "max ground stress (kPa)", "{:.0f}"),
    ("max_ground_strain_permanent", "max permanent strain", "{:.5f}"),
    ("max_rut_depth_m", "max rut depth (m)", "{:.4f}"),
)
#: Events listed in the report; the events file has them all.
EVENTS_LISTED = 50


def _cell(template: str, value) -> str:
    return "–" if value is None else template.format(value)


def _table(headers: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def render(summary: dict, figure: str | None = None) -> str:
    """The report as Markdown text; ``figure`` is a PNG beside it to embed."""
    source, params, quality = summary["input"], summary["parameters"], summary["quality"]
    lines = [
        f"# haulcli report: {source['file']}",
        "",
        f"{source.get('first')} to {source.get('last')}: {quality.get('seconds', 0)} seconds; "
        f"truck `{params['truck']}`, {params['ground']} ground, haulcli "
        f"{params['haulcli_version']}.",
        "",
        "## Struts and tires",
        "",
    ]
    groups = [_POSITIONS] + ([_GROUND] if params["ground"] == "oilsand" else [])
    for columns in groups:
        rows = [
            [position] + [_cell(fmt, entry.get(key)) for key, _, fmt in columns]
            for position, entry in summary["positions"].items()
        ]
        lines += _table(["position"] + [c[1] for c in columns], rows) + [""]
    if figure:
        lines += [f"![stroke and pressure over time]({figure})", ""]
    events = summary["events"]
    lines += ["## Bottoming-out events", ""]
    if not events:
        lines += [f"None: the stroke stayed above {params['bottoming_threshold_m']} m.", ""]
    else:
        rows = [
            [
                e["position"],
                str(e["start"]),
                f"{e['duration_s']:g}",
                f"{e['min_stroke_m']:.4f}",
                f"{e['peak_pressure_kpa']:.0f}",
                _cell("{}", e.get("cycle")),
            ]
            for e in events[:EVENTS_LISTED]
        ]
        lines += _table(
            ["position", "start", "duration (s)", "min stroke (m)", "peak pressure (kPa)", "cycle"],
            rows,
        )
        if len(events) > EVENTS_LISTED:
            lines += ["", f"{len(events) - EVENTS_LISTED} more in the events file."]
        lines.append("")
    lines += [
        "## Data quality",
        "",
        f"Status **{quality['status']}**: {quality['errors']} errors, "
        f"{quality['warnings']} warnings; {quality.get('gaps', 0)} gaps "
        f"({quality.get('missing_seconds', 0):g} seconds missing).",
        "",
    ]
    counts = [[kind, str(n)] for kind, n in quality["problems"].items() if n]
    if counts:
        lines += _table(["problem", "count"], counts) + [""]
    dropped = quality.get("dropped_samples", {})
    if any(dropped.values()):
        lines += ["Dropped samples: " + ", ".join(f"{p} {n}" for p, n in dropped.items()), ""]
    lines += ["## Parameters", ""]
    lines += _table(["parameter", "value"], [[k, f"`{v}`"] for k, v in params.items()]) + [""]
    return "\n".join(lines)
