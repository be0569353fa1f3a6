"""Self-contained HTML reports, through jinja2 templates with autoescaping.

A report is one file: its style inline, its figures PNG data URIs, no script and nothing
fetched, so it opens offline and can be mailed. Everything shown comes from the outputs
(summary, cycle rows, fleet tables) and the profiles; the only times in it are the log's
own and the only version haulcli's, so two runs give the same bytes.
"""

from __future__ import annotations

import base64
import functools
from pathlib import Path
from typing import Any

from haulcli.contract import local_time
from haulcli.contract.text import percent_against
from haulcli.pipeline.policy import POLICY_KEYS
from haulcli.profiles import POSITIONS
from haulcli.reports.fields import PRESSURE_SHOWN, field_groups, number, pressure
from haulcli.reports.findings import findings

#: Cycles listed in a log's report; the cycles file has them all.
CYCLES_SHOWN = 200
#: Columns of the cycle tables in a log's report, (column, header, format): the loads
#: (:data:`LOAD_TABLE`) and what each cycle did to the struts and the frame
#: (:data:`STRUT_TABLE`), two tables of a dozen columns each, so neither is wider than
#: the page.
LOAD_TABLE = (
    ("cycle", "cycle", "{}"),
    ("start", "start", "{}"),
    ("duration_s", "duration s", "{:,.0f}"),
    ("passes", "passes", "{}"),
    ("payload_t", "payload t", "{:,.1f}"),
    ("onboard_payload_t", "on-board t", "{:,.1f}"),
    ("payload_diff_pct", "vs on-board %", "{:+.1f}"),
    ("policy", "policy", "{}"),
    ("front_share", "front share", "{:.3f}"),
    ("left_share", "left share", "{:.3f}"),
    ("placement", "placement", "{}"),
)
STRUT_TABLE = (
    ("cycle", "cycle", "{}"),
    ("peak_rack_kn", "peak rack kN", "{:,.0f}"),
    ("peak_pitch_kn", "peak pitch kN", "{:,.0f}"),
    *((f"min_stroke_m_{p}", f"{p} min stroke m", "{:.3f}") for p in POSITIONS),
    *((f"bottoming_s_{p}", f"{p} bottoming s", "{}") for p in POSITIONS),
)
#: Both, as one table (the Markdown report's, where a page has no width).
CYCLE_TABLE = (*LOAD_TABLE, *STRUT_TABLE[1:])
#: The truck profile's fields shown: (attribute, label, unit).
TRUCK_FIELDS = (
    ("bottoming_threshold_m", "bottoming threshold S_min", "m"),
    ("damping_frequency_hz", "damped frequency assumed", "Hz"),
    ("target_payload_t", "target payload", "t"),
    ("payload_calibration", "payload calibration", "-"),
    ("ideal_front_share", "ideal front share", "-"),
    ("ideal_left_share", "ideal left share", "-"),
    ("front_share_tolerance", "front share tolerance", "-"),
    ("left_share_tolerance", "left share tolerance", "-"),
    ("strut_band", "strut band", "-"),
)
TIRE_FIELDS = (
    ("diameter_m", "diameter φ_t", "m"),
    ("width_m", "section width w_t", "m"),
    ("inflation_kpa", "inflation p_i", "kPa"),
    ("rated_load_kn", "rated load F_1g", "kN"),
    ("rated_tkph", "rated TKPH", "t·km/h"),
    ("radial_stiffness", "radial stiffness k_r [3.4]", "kN/m"),
)
STRUT_FIELDS = (
    ("tires", "tires", ""),
    ("reference_pressure_kpa", "reference pressure P_u", "kPa"),
    ("reference_stroke_m", "reference stroke S_u", "m"),
    ("cylinder_area_m2", "cylinder area A_c", "m²"),
    ("gamma", "gas exponent γ", "-"),
    ("force_1g_kn", "strut force at 1 g", "kN"),
    ("empty_pressure_kpa", "empty-truck pressure", "kPa"),
    ("full_extension_stroke_m", "full-extension stroke", "m"),
)
GROUND_FIELDS = (
    ("kelvin_modulus_mpa", "Kelvin modulus E1", "MPa"),
    ("kelvin_viscosity_mpa_s", "Kelvin viscosity η1", "MPa·s"),
    ("maxwell_modulus_mpa", "Maxwell modulus E2", "MPa"),
    ("maxwell_viscosity_mpa_s", "Maxwell viscosity η2", "MPa·s"),
    ("pressure_stiffness_kpa_per_m", "pressure stiffness k_p", "kPa/m"),
    ("c_first_cycle", "oil-sand constant C, first loading", "-"),
    ("c_settled", "oil-sand constant C, settled", "-"),
    ("settled_cycle", "loading at which C settles", "-"),
)


#: The 10/10/20 clauses a set of loads can fail, in words.
CLAUSE_WORDS = {
    "mean_over_target": "mean payload over the target",
    "over_110_above_10_percent": "more than 10 % of loads over 110 %",
    "load_over_120": "a load over 120 %",
}


def clauses(failed) -> str:
    """The failed clauses of a 10/10/20 verdict, in words."""
    return "; ".join(CLAUSE_WORDS.get(c, c) for c in failed or [])


def data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


@functools.cache
def environment():
    """The jinja2 environment of the report templates (autoescaped, strict)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("haulcli.reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["num"] = number
    env.filters["percent"] = percent_against
    env.filters["clauses"] = clauses
    env.filters["data_uri"] = data_uri
    return env


# -- one log -----------------------------------------------------------------------------


def _profile_rows(obj, table) -> list[tuple[str, str, str]]:
    return [(label, number(getattr(obj, key, None)), unit) for key, label, unit in table]


def _truck(truck) -> dict | None:
    if truck is None:
        return None
    return {
        "name": truck.name,
        "description": truck.description,
        "source": truck.source,
        "rows": _profile_rows(truck, TRUCK_FIELDS),
        "tire": {
            "name": truck.tire.name,
            "description": truck.tire.description,
            "rows": _profile_rows(truck.tire, TIRE_FIELDS),
        },
        "strut_headers": [
            f"{label}" + (f" [{unit}]" if unit else "") for _, label, unit in STRUT_FIELDS
        ],
        "struts": [
            (p, [number(getattr(truck.strut(p), key)) for key, _, _ in STRUT_FIELDS])
            for p in POSITIONS
        ],
    }


def _ground(params: dict, ground) -> dict:
    if params.get("ground") != "oilsand":
        return {
            "kind": "rigid",
            "text": "Rigid ground: the tire deflects on an unyielding surface (thesis "
            "[3.6]–[3.10]); no sinkage, no ground strain.",
            "rows": [],
        }
    rows = []
    if ground is not None:
        for key, label, unit in GROUND_FIELDS:
            band = ""
            for suffix in ("_mpa_s", "_mpa"):
                if key.endswith(suffix):
                    base = key[: -len(suffix)]
                    low = getattr(ground, f"{base}_low{suffix}", None)
                    high = getattr(ground, f"{base}_high{suffix}", None)
                    if low is not None and high is not None:
                        band = f"{number(low)}–{number(high)}"
                    break
            rows.append((label, number(getattr(ground, key)), unit, band))
    return {
        "kind": "oilsand",
        "name": params.get("ground_profile"),
        "description": getattr(ground, "description", ""),
        "reference": getattr(ground, "reference", ""),
        "source": getattr(ground, "source", ""),
        "rows": rows,
        "text": "Oil sand: sinkage [4.1]–[4.12] and a Burgers body for the ground strain "
        "(elastic, delayed elastic, permanent) [6.14]–[6.15].",
    }


def _quality(summary: dict) -> dict:
    from haulcli.io.validation import KINDS

    quality = summary["quality"]
    first: dict = {}
    for problem in summary.get("problems") or []:
        first.setdefault(problem["kind"], problem)
    kinds = []
    for kind, count in (quality.get("problems") or {}).items():
        severity, what = KINDS.get(kind, ("warning", ""))
        kinds.append(
            {
                "kind": kind,
                "what": what,
                "severity": first.get(kind, {}).get("severity", severity),
                "count": count,
                "first": first.get(kind),
            }
        )
    return {
        "status": quality["status"],
        "errors": quality["errors"],
        "warnings": quality["warnings"],
        "seconds": quality.get("seconds"),
        "gaps": quality.get("gaps"),
        "missing_seconds": quality.get("missing_seconds"),
        "restarts": quality.get("restarts"),
        "standing_seconds": quality.get("standing_seconds"),
        "dropped": quality.get("dropped_samples") or {},
        "kinds": kinds,
        "found": [k for k in kinds if k["count"]],
    }


def _positions(summary: dict, unit: str = "kpa") -> list[dict]:
    if not summary.get("positions"):
        return []
    groups = []
    for title, fields in field_groups(summary, unit):
        groups.append(
            {
                "title": title,
                "headers": [f"{f.label} ({f.detail})" for f in fields],
                "rows": [
                    (p, [f.cell(entry) for f in fields])
                    for p, entry in summary["positions"].items()
                ],
            }
        )
    return groups


def _cycles(summary: dict, rows: list[dict], zone: str | None = None) -> dict | None:
    """The cycle table of a log's report; with ``zone``, each start on its clock too."""
    if not rows:
        return None
    section = summary.get("cycles") or {}
    policy = section.get("policy") or {}
    shown = rows[:CYCLES_SHOWN]
    columns = list(CYCLE_TABLE)
    loads = list(LOAD_TABLE)
    if zone:  # the local start beside the UTC one
        columns.insert(2, ("start_local", f"start ({zone})", "{}"))
        loads.insert(2, ("start_local", f"start ({zone})", "{}"))
        shown = [r | {"start_local": local_time(r.get("start"), zone)} for r in shown]

    def table(title: str, columns) -> dict:
        keys = [key for key, _, _ in columns]
        return {
            "title": title,
            "headers": [header for _, header, _ in columns],
            "policy_at": keys.index("policy") if "policy" in keys else -1,
            "rows": [
                {
                    "partial": bool(r.get("partial")),
                    "policy": r.get("policy"),
                    "cells": [number(r.get(key), fmt) for key, _, fmt in columns],
                }
                for r in shown
            ],
        }

    every = table("Cycles", columns)
    return {
        "count": section.get("count", len(rows)),
        "whole": section.get("whole"),
        "partial": section.get("partial"),
        "policy": policy,
        "headers": every["headers"],
        "policy_at": every["policy_at"],
        "rows": every["rows"],
        "parts": [
            table("Loads", loads),
            table("Struts and frame, cycle by cycle", STRUT_TABLE),
        ],
        "more": len(rows) - len(shown),
        "struts": [(p, entry) for p, entry in (section.get("struts") or {}).items()],
        "badly_placed_cycles": section.get("badly_placed_cycles") or 0,
        "tkph": section.get("tkph") or {},
    }


def _fatigue(summary: dict) -> dict | None:
    """The fatigue section of a log's report: the curve, its label, each series' count."""
    block = summary.get("fatigue")
    if not block:
        return None
    return {
        "label": block["label"],
        "curve": block["curve"],
        "tonnes": block.get("tonnes"),
        "km": block.get("km"),
        "series": list((block.get("series") or {}).items()),
    }


def render_log(
    summary, images, truck=None, ground=None, rows=(), notes=(), env=None, zone=None, unit="kpa"
) -> str:
    """The HTML report of one log; with ``zone`` (an IANA name) its times also on that
    zone's clock, beside UTC; the tables' pressures in ``unit`` (``--display-units``)."""
    params = summary.get("parameters") or {}
    source: dict[str, Any] = {"first": None, "last": None, **summary["input"]}
    events = summary.get("events") or {"count": 0, "worst": []}
    shown = [
        e | {"peak_pressure": pressure(e.get("peak_pressure_kpa"), unit)} for e in events["worst"]
    ]
    events = events | {"worst": shown}
    local = None
    if zone:
        local = {
            "zone": zone,
            "first": local_time(source["first"], zone),
            "last": local_time(source["last"], zone),
        }
        worst = [e | {"start_local": local_time(e.get("start"), zone)} for e in events["worst"]]
        events = events | {"worst": worst}
    context = {
        "file": source["file"],
        "name": Path(source["file"]).name,
        "source": source,
        "params": params,
        "parameter_rows": [(k, number(v)) for k, v in params.items()],
        "version": params.get("haulcli_version") or _version(),
        "truck": _truck(truck),
        "ground": _ground(params, ground),
        "quality": _quality(summary),
        "positions": _positions(summary, unit),
        "pressure_unit": PRESSURE_SHOWN[unit][0],
        "events": events,
        "threshold": params.get("bottoming_threshold_m"),
        "cycles": _cycles(summary, list(rows), zone),
        "fatigue": _fatigue(summary),
        "findings": findings(summary, unit),
        "local": local,
        "images": images,
        "notes": list(notes),
        "resolution": env.width_s if env is not None and not env.empty else None,
        "intervals": summary.get("resolution"),
    }
    return environment().get_template("log.html.j2").render(**context)


def _version() -> str:
    from haulcli._version import __version__

    return __version__


# -- the fleet ---------------------------------------------------------------------------


#: Columns of a fleet's logs table the report shows (a table without one shows "–").
FLEET_LOG_KEYS = (
    "log",
    "truck_id",
    "status",
    "message",
    "first",
    "last",
    "seconds",
    "gaps",
    "cycles",
    "loads",
    "mean_payload_t",
    "policy",
    *(f"bottoming_seconds_{p}" for p in POSITIONS),
)
FLEET_POLICY_KEYS = (
    "truck_id",
    "logs",
    "cycles",
    "loads",
    "mean_t",
    "mean_percent",
    "over_110",
    "over_120",
    "verdict",
)
FLEET_STRUT_KEYS = (
    "truck_id",
    "position",
    "state",
    "cycles",
    "charge_ratio",
    "first_empty_stroke_m",
    "last_empty_stroke_m",
    "empty_stroke_change_m",
    "empty_stroke_trend_m_per_day",
)


def _rows(rows, keys) -> list[dict]:
    return [{key: row.get(key) for key in keys} for row in rows]


def relative_link(path: str) -> str:
    """A relative path (``/``-separated) as a link's ``href``: every character but the
    separators percent-encoded (``:`` too) and no leading ``/``, so no name
    (``javascript:alert(1)``, ``//host``) is ever read as a scheme or another host."""
    from urllib.parse import quote

    return quote(path.lstrip("/"), safe="/")


def render_fleet(tables: dict, policy: dict, images, links: dict) -> str:
    """The HTML report of a fleet: its verdict, a row per log (linked to its report),
    strut flags, the per-truck policy and the fleet figures."""
    summary = tables["summary"] or {}
    counts = summary.get("logs") or {}
    struts = _rows(tables["struts"], FLEET_STRUT_KEYS)
    context = {
        "facts": {
            "trucks": summary.get("trucks"),
            "seconds": summary.get("seconds"),
            "cycles": summary.get("cycles"),
            "ok": counts.get("ok"),
            "failed": counts.get("failed"),
            "error": counts.get("error"),
        },
        "version": summary.get("haulcli_version") or _version(),
        "policy": {key: policy.get(key) for key in POLICY_KEYS}
        | {"failed": list(policy.get("failed") or [])},
        "trucks": _rows(
            [r for r in tables["policy"] if r.get("scope") == "truck"], FLEET_POLICY_KEYS
        ),
        # A fleet file's models (batch --fleet): each model's trucks together.
        "models": _rows(
            [r for r in tables["policy"] if r.get("scope") == "model"],
            (*FLEET_POLICY_KEYS, "target_t"),
        ),
        "logs": _rows(tables["logs"], FLEET_LOG_KEYS),
        "links": links,
        "struts": struts,
        "flagged": [r for r in struts if r["state"] not in (None, "ok")],
        "images": images,
        "positions": POSITIONS,
        "road": _road_context(tables.get("road")),
        "fatigue": _fleet_fatigue(summary, tables.get("damage") or []),
    }
    return environment().get_template("fleet.html.j2").render(**context)


def _fleet_fatigue(summary: dict, rows: list[dict]) -> dict | None:
    """The fleet report's fatigue section: per truck (and the fleet) each load series'
    damage per km and per tonne, labelled with the curve's label."""
    block = summary.get("fatigue")
    if not block or not rows:
        return None
    series = list(dict.fromkeys(r["series"] for r in rows))
    scopes: dict = {}
    for r in rows:
        key = (r["scope"], r["truck_id"])
        entry = scopes.setdefault(key, {"truck_id": r["truck_id"] or "fleet", "km": r["km"],
                                        "tonnes": r["tonnes"], "logs": r["logs"],
                                        "per_km": {}, "per_t": {}})  # fmt: skip
        entry["per_km"][r["series"]] = r["damage_per_km"]
        entry["per_t"][r["series"]] = r["damage_per_t"]
    return {"label": block["label"], "curve": block["curve"], "series": series,
            "rows": list(scopes.values())}  # fmt: skip


#: Ranked road segments the fleet report lists.
ROAD_ROWS = 15


def _road_context(road: dict | None) -> dict | None:
    """The fleet report's road section: the grid and the first ranked segments."""
    if road is None:
        return None
    places = road["places"]
    ranked = places[places["rank"].notna()].head(ROAD_ROWS)
    rows = [
        {k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()}
        for r in ranked.to_dict(orient="records")
    ]
    return {
        "grid": road["grid"],
        "segments": len(places),
        "rows": rows,
        "rut": bool(places["rut_depth_m"].notna().any()),
        "named": any(isinstance(r.get("road"), str) and r["road"] for r in rows),
    }
