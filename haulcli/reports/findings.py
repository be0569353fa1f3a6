"""What a log's report opens on: what was found and what to do about it, from its summary.

One list for every renderer (HTML and Markdown), each finding a sentence with its level
(``bad``, ``warn``, ``ok``): the data's status, the deepest bottoming-out, the 10/10/20
verdict, the struts flagged, the loads badly placed, the tires over their rating. The
inputs (profile parameters, hashes) come at the end of a report, never first.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from haulcli.contract.text import percent_against
from haulcli.reports.fields import PRESSURE_SHOWN, number, pressure

#: What a strut's state asks of the maintenance crew.
STRUT_ACTIONS = {
    "under-charged": "check its gas charge and recharge it",
    "over-charged": "check its gas charge and bleed it to the profile's",
    "collapsed": "inspect it before the next shift: it is holding no gas column",
}
#: The 10/10/20 clauses, as what the loader is told.
CLAUSE_ACTIONS = {
    "mean_over_target": "the mean load is over the target: tell the loader operators",
    "over_110_above_10_percent": "more than 10 % of the loads are over 110 %: "
    "tell the loader operators",
    "load_over_120": "a load is over 120 %: the truck must not haul such a load",
}


class Finding(NamedTuple):
    """One line of a report's opening: ``level`` (``bad``, ``warn``, ``ok``), ``what``
    was found and ``action``, what to do (blank where nothing is to be done)."""

    level: str
    what: str
    action: str = ""


def findings(summary: dict[str, Any], unit: str = "kpa") -> list[Finding]:
    """What a log's summary says, worst first: the data stopped, bottoming-out, the
    10/10/20 verdict, the struts, placement and TKPH, the data's warnings; pressures in
    ``unit`` (``--display-units``)."""
    quality = summary["quality"]
    found: list[Finding] = []
    if quality.get("status") == "failed":
        first = next(
            (p for p in summary.get("problems") or [] if p.get("severity") == "error"), None
        )
        why = f": {first['message']}" if first else ""
        found.append(
            Finding("bad", f"the data stopped the analysis{why}", "fix the log and run again")
        )
        return found
    found += _bottoming(summary, unit)
    found += _cycles(summary)
    warnings = quality.get("warnings") or 0
    if warnings:
        kinds = [k for k, n in (quality.get("problems") or {}).items() if n]
        found.append(
            Finding(
                "warn",
                f"{number(warnings)} warning{'s' if warnings != 1 else ''} in the data "
                f"({', '.join(kinds)})",
                "see Data quality: the seconds they dropped are not in any figure",
            )
        )
    if not any(f.level != "ok" for f in found):
        found.append(Finding("ok", "nothing out of the ordinary in this log", ""))
    return found


def _bottoming(summary: dict[str, Any], unit: str = "kpa") -> list[Finding]:
    events = summary.get("events") or {}
    count, worst = events.get("count") or 0, events.get("worst") or []
    if not count or not worst:
        if summary.get("positions"):
            return [Finding("ok", "no strut bottomed out", "")]
        return []
    deepest = worst[0]
    positions = sorted({e["position"] for e in worst})
    where = f" in cycle {deepest['cycle']}" if deepest.get("cycle") is not None else ""
    return [
        Finding(
            "bad",
            f"{number(count)} bottoming-out event{'s' if count != 1 else ''}; the deepest "
            f"{deepest['position']} at {deepest['start']}{where}: "
            f"{number(deepest['min_stroke_m'], '{:.4f}')} m of stroke left at "
            f"{pressure(deepest['peak_pressure_kpa'], unit)} {PRESSURE_SHOWN[unit][0]}",
            f"check the charge of {', '.join(positions)} and the road where it happened",
        )
    ]


def _cycles(summary: dict[str, Any]) -> list[Finding]:
    cycles = summary.get("cycles") or {}
    found: list[Finding] = []
    policy = cycles.get("policy") or {}
    verdict = policy.get("verdict")
    if verdict:
        text = (
            f"10/10/20 payload policy: {verdict} over {number(policy.get('loads'))} loads "
            f"(mean {number(policy.get('mean_t'), '{:,.1f}')} t, "
            f"{percent_against(policy.get('mean_percent'))} % of the target)"
        )
        actions = "; ".join(CLAUSE_ACTIONS.get(c, c) for c in policy.get("failed") or [])
        found.append(Finding("bad" if verdict == "fail" else "ok", text, actions))
    for position, strut in (cycles.get("struts") or {}).items():
        state = strut.get("state")
        if state and state != "ok":
            found.append(
                Finding(
                    "bad",
                    f"strut {position} {state} (charge ratio "
                    f"{number(strut.get('charge_ratio'), '{:.3f}')} over "
                    f"{number(strut.get('cycles'))} cycles)",
                    f"{position}: {STRUT_ACTIONS.get(state, 'inspect it')}",
                )
            )
    placed = cycles.get("badly_placed_cycles") or 0
    if placed:
        found.append(
            Finding(
                "warn",
                f"{number(placed)} load{'s' if placed != 1 else ''} placed off the ideal",
                "tell the loader operators where the load sat (placement in the cycles)",
            )
        )
    over = (cycles.get("tkph") or {}).get("over_rated_cycles") or 0
    if over:
        found.append(
            Finding(
                "warn",
                f"{number(over)} cycle{'s' if over != 1 else ''} over the tires' rated TKPH",
                "slow the haul or shorten it: the tires run hot",
            )
        )
    return found
