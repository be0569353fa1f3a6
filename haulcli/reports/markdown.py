"""A Markdown report of one analyzed log, from its summary: for a shift report or a ticket."""

from __future__ import annotations

from haulcli.contract import local_time
from haulcli.contract.text import percent_against
from haulcli.reports.fields import PRESSURE_SHOWN, field_groups, number, pressure
from haulcli.reports.findings import findings


def _s(noun: str, count) -> str:
    """The noun for ``count``: ``gap`` for 1, ``gaps`` else."""
    return noun if count == 1 else f"{noun}s"


def _plural(count, noun: str) -> str:
    """``1 gap``, ``2 gaps``."""
    return f"{count} {_s(noun, count)}"


def _table(headers: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


#: Characters Markdown (or the HTML it may hold) would read as syntax in running text.
_MARKDOWN_SYNTAX = set("\\`*_[]|~")


def _text(value) -> str:
    """Text from outside (a file name, a profile's name) as Markdown shows it literally:
    no raw HTML (``<``, ``>`` and ``&`` as entities), its Markdown punctuation escaped,
    on one line."""
    text = " ".join(str(value).split())
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return "".join("\\" + c if c in _MARKDOWN_SYNTAX else c for c in text)


def _link(name: str) -> str:
    """A file name beside the report as a link's target (percent-encoded)."""
    from urllib.parse import quote

    return quote(name)


def _value(value) -> str:
    """A parameter's value: text as code where that shows it literally; numbers,
    booleans and mappings as a person reads them (:func:`~haulcli.reports.fields.
    number`), never a Python repr."""
    if value is None:
        return "-"
    if not isinstance(value, str):
        return number(value)
    text = " ".join(value.split())
    if "`" in text:
        return _text(text)
    return "`" + text.replace("|", "\\|") + "`"


def render(
    summary: dict,
    figure: str | None = None,
    figures=(),
    zone: str | None = None,
    rows: list[dict] | None = None,
    unit: str = "kpa",
) -> str:
    """The report as Markdown text; ``figures`` are (file name, alternative text) of the
    PNGs beside it to embed (``figure``: one file, shown as stroke and pressure); with
    ``zone`` (an IANA name) the times also on that zone's clock, beside UTC; ``rows``
    the log's cycle rows (the cycles file's) for the haul-cycle section; the tables'
    pressures in ``unit`` (``--display-units``: kpa, psi, bar)."""
    figures = list(figures) or ([(figure, "stroke and pressure over time")] if figure else [])
    lines = _opening(summary, zone, unit)
    lines += _events(summary, zone, unit)
    lines += _cycles(summary, list(rows or []), zone)
    lines += _struts(summary, unit)
    if figures:
        lines += [f"![{_text(figures[0][1])}]({_link(figures[0][0])})", ""]
    lines += _quality(summary)
    lines += _fatigue(summary.get("fatigue"))
    if len(figures) > 1:
        lines += ["## Figures", ""]
        for name, alt in figures[1:]:
            lines += [f"![{_text(alt)}]({_link(name)})", ""]
    params = summary["parameters"]
    lines += ["## Inputs: the parameters of the analysis", ""]
    lines += _table(["parameter", "value"], [[k, _value(v)] for k, v in params.items()]) + [""]
    return "\n".join(lines)


def _opening(summary: dict, zone: str | None, unit: str = "kpa") -> list[str]:
    """The title, the log's span and truck, what intervals can tell (a trend export),
    and what was found."""
    source, params, quality = summary["input"], summary["parameters"], summary["quality"]
    local = ""
    if zone:
        first, last = (local_time(source.get(k), zone) for k in ("first", "last"))
        local = f" ({first} to {last}, {zone})"
    resolution = summary.get("resolution")
    span = f"{number(quality.get('seconds', 0))} seconds"
    if resolution:
        span = (
            f"a trend export, {resolution['intervals']} intervals of {resolution['interval_s']:g} s"
        )
    lines = [
        f"# haulcli report: {_text(source['file'])}",
        "",
        f"{source.get('first')} to {source.get('last')}{local}: {span}; "
        f"truck {_value(params['truck'])}, {_text(params['ground'])} ground, haulcli "
        f"{params['haulcli_version']}.",
        "",
    ]
    if resolution and resolution.get("can"):
        lines += ["## What intervals can and cannot tell", "", "Said from the intervals:", ""]
        lines += [f"- {c}" for c in resolution["can"]] + ["", "Not said at this resolution:", ""]
        lines += [f"- {c}" for c in resolution["cannot"]] + [""]
    lines += ["## What was found", ""]
    marks = {"bad": "**act**", "warn": "look", "ok": "ok"}
    lines += _table(
        ["", "found", "what to do"],
        [[marks[f.level], _text(f.what), _text(f.action or "–")] for f in findings(summary, unit)],
    ) + [""]
    return lines


def _events(summary: dict, zone: str | None, unit: str = "kpa") -> list[str]:
    """The deepest bottoming-out events."""
    events = summary["events"]["worst"]
    count = summary["events"]["count"]
    lines = ["## Bottoming-out events", ""]
    if not count:
        threshold = summary["parameters"]["bottoming_threshold_m"]
        return lines + [f"None: the stroke stayed above {threshold} m.", ""]
    cells = [
        [
            e["position"],
            str(e["start"]),
            *([str(local_time(e["start"], zone))] if zone else []),
            f"{e['duration_s']:g}",
            f"{e['min_stroke_m']:.4f}",
            pressure(e["peak_pressure_kpa"], unit),
            "-" if e.get("cycle") is None else str(e["cycle"]),
        ]
        for e in events
    ]
    headers = ["position", "start", *([f"start ({zone})"] if zone else [])]
    headers += ["duration (s)", "min stroke (m)", f"peak pressure ({PRESSURE_SHOWN[unit][0]})"]
    headers += ["cycle"]
    lines += _table(headers, cells)
    if count > len(events):
        lines += [
            "",
            f"The {len(events)} deepest of {count}, deepest first; the events file has them all.",
        ]
    return lines + [""]


def _struts(summary: dict, unit: str = "kpa") -> list[str]:
    """Each position's struts and tires (and ground on oil sand) figures."""
    lines = ["## Struts and tires", ""]
    for _, fields in field_groups(summary, unit):
        headers = ["position"] + [f"{f.label} ({f.detail})" for f in fields]
        cells = [
            [position] + [f.cell(entry) for f in fields]
            for position, entry in summary["positions"].items()
        ]
        lines += _table(headers, cells) + [""]
    return lines


def _quality(summary: dict) -> list[str]:
    """The data quality: status, gaps, problem counts and dropped samples."""
    quality = summary["quality"]
    gaps, seconds = quality.get("gaps", 0), quality.get("missing_seconds", 0)
    missing = f"{_plural(gaps, 'gap')} ({number(seconds)} {_s('second', seconds)} missing)"
    if summary.get("resolution"):
        missing = f"{_plural(quality['problems'].get('gap', 0), 'gap')} between intervals"
    lines = [
        "## Data quality",
        "",
        f"Status **{quality['status']}**: {quality['errors']} errors, "
        f"{quality['warnings']} warnings; {missing}.",
        "",
    ]
    counts = [[kind, str(n)] for kind, n in quality["problems"].items() if n]
    if counts:
        lines += _table(["problem", "count"], counts) + [""]
    dropped = quality.get("dropped_samples", {})
    if any(dropped.values()):
        lines += ["Dropped samples: " + ", ".join(f"{p} {n}" for p, n in dropped.items()), ""]
    return lines


def _fatigue(fatigue: dict | None) -> list[str]:
    """Rainflow cycles and Miner damage per series, where the log has them."""
    if not fatigue:
        return []
    label = fatigue["label"]
    lines = [
        "## Fatigue",
        "",
        f"Rainflow cycles and Miner damage on the truck's S-N curve (m = "
        f"{fatigue['curve']['exponent']:g}): every damage is a **{label}**.",
        "",
    ]
    headers = ["series", "cycles", label, "equivalent range (kN)", f"{label} per km"]
    cells = [
        [
            name,
            number(entry.get("cycles"), "{:,.1f}"),
            number(entry.get("damage"), "{:.4g}"),
            number(entry.get("equivalent_range_kn"), "{:,.1f}"),
            number(entry.get("damage_per_km"), "{:.4g}"),
        ]
        for name, entry in (fatigue.get("series") or {}).items()
    ]
    return lines + _table(headers, cells) + [""]


#: The 10/10/20 policy's clauses: failure key, what is checked, the limit.
_CLAUSES = (
    ("mean_over_target", "mean payload", "≤ 100 % of target"),
    ("over_110_above_10_percent", "loads over 110 %", "≤ 10 % of loads"),
    ("load_over_120", "loads over 120 %", "none"),
)


def _cycles(summary: dict, rows: list[dict], zone: str | None) -> list[str]:
    """The haul cycles: the 10/10/20 verdict clause by clause, strut health, and the
    cycle table (the HTML report's, :func:`haulcli.reports.html._cycles`)."""
    from haulcli.reports.html import _cycles as context

    cycles = context(summary, rows, zone)
    if cycles is None:
        return []
    lines = [
        "## Haul cycles",
        "",
        f"{cycles['count']} cycles ({number(cycles['whole'])} whole, "
        f"{number(cycles['partial'])} partial).",
        "",
    ]
    note = ((summary.get("cycles") or {}).get("payload") or {}).get("profile_note")
    if note:  # the wrong truck, or a payload the on-board channel denies
        lines += [f"**Note:** {_text(note)}", ""]
    policy = cycles["policy"]
    if policy.get("verdict"):
        failed = policy.get("failed") or []
        lines += [
            f"10/10/20 policy over {policy['loads']} loads, target "
            f"{number(policy.get('target_t'))} t: **{policy['verdict']}**.",
            "",
        ]
        values = {
            "mean_over_target": f"{number(policy.get('mean_t'), '{:,.1f}')} t "
            f"({percent_against(policy.get('mean_percent'))} %)",
            "over_110_above_10_percent": f"{policy.get('over_110')} "
            f"({number(100 * (policy.get('over_110_share') or 0), '{:,.1f}')} %)",
            "load_over_120": str(policy.get("over_120")),
        }
        table = [
            [what, values[key], limit, "fail" if key in failed else "pass"]
            for key, what, limit in _CLAUSES
        ]
        lines += _table(["clause", "value", "limit", "result"], table) + [""]
    else:
        lines += ["No load was read in full, so no 10/10/20 verdict.", ""]
    if cycles["struts"]:
        lines += ["### Strut health", ""]
        table = [
            [
                p,
                s.get("state") or "too few cycles to judge",
                number(s.get("cycles")),
                number(s.get("cycles_out_of_band")),
                number(s.get("charge_ratio"), "{:.3f}"),
                number(s.get("first_empty_stroke_m"), "{:.4f}"),
                number(s.get("last_empty_stroke_m"), "{:.4f}"),
            ]
            for p, s in cycles["struts"]
        ]
        headers = ["position", "state", "cycles", "out of band", "charge ratio"]
        headers += ["first empty stroke (m)", "last empty stroke (m)"]
        lines += _table(headers, table) + [""]
    lines += ["### Cycles", ""]
    table = [
        [c + ("*" if i == 0 and r["partial"] else "") for i, c in enumerate(r["cells"])]
        for r in cycles["rows"]
    ]
    lines += _table(cycles["headers"], table) + [""]
    note = "\\* partial: the log began or ended inside the cycle."
    if cycles["more"]:
        note += (
            f" The first {len(cycles['rows'])} cycles of {cycles['count']}; the cycles file "
            "has them all."
        )
    return lines + [note, ""]
