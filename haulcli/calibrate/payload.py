"""A truck's own payload calibration: the strut payload fitted to a reference.

``haulcli calibrate-payload`` analyzes a truck's logs as ``analyze`` does (the same
reader, screen and :class:`~haulcli.pipeline.Analysis`, :func:`haulcli.jobs.
analyze_log` in memory), with the profile's ``payload_calibration`` set to 1, and takes the
whole cycles whose loading the logs hold (:meth:`~haulcli.pipeline.cycles.table.
CycleTable.whole_loads`). Each gives a strut payload (and its front and rear parts);
the reference is the logs' on-board payload channel over the same loaded travel, or
weighbridge tickets matched to the cycles by time (:func:`read_tickets`,
:func:`match_tickets`). :func:`~haulcli.pipeline.payload_fit.fit_factor` fits the factor
robustly, and :func:`fit_payload` puts it into a copy of the profile, which
:func:`~haulcli.profiles.truck.truck_toml` writes for ``--truck FILE``.

A ticket is never guessed onto a cycle: one that falls in no cycle of its truck's logs,
in a cycle that is not a whole load, or on a cycle another ticket also falls on, is
reported with the reason and left out.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from haulcli.contract import format_time
from haulcli.errors import HaulError, UsageError
from haulcli.pipeline.payload_fit import MIN_CYCLES, PayloadFit, fit_factor
from haulcli.profiles import Truck

#: A ticket this long after a cycle's last second (and in no cycle) still belongs to it:
#: the weighbridge may be passed after the log's cycle has closed. [s]
TICKET_TOLERANCE_S = 300.0
#: Header names of a ticket file's columns (case and surrounding blanks ignored).
TICKET_COLUMNS = {
    "truck": ("truck", "truck_id", "machine"),
    "time": ("time", "timestamp", "datetime"),
    "tonnes": ("tonnes", "net_t", "payload_t", "weight_t"),
}
#: Logs named in a profile's comment before the rest are counted.
NAMED_LOGS = 8


# -- weighbridge tickets ---------------------------------------------------------------


@dataclass(frozen=True)
class Ticket:
    """One weighbridge ticket: which truck, when, how many tonnes.

    Attributes
    ----------
    line : int
        Its line in the file (the header is line 1).
    truck : str or None
        The truck id it names; None where the file has no truck column.
    time : str
        The time as written.
    seconds : float
        The time in log seconds (epoch seconds for a date and time). [s]
    kind : str
        ``timestamp`` (a date and time) or ``seconds`` (seconds as a log timed in
        seconds has them).
    tonnes : float
        The net weight weighed. [t]
    """

    line: int
    truck: str | None
    time: str
    seconds: float
    kind: str
    tonnes: float

    def as_dict(self) -> dict:
        return {"line": self.line, "truck": self.truck, "time": self.time, "tonnes": self.tonnes}


def _ticket_time(text: str, zone: str | None) -> tuple[float, str]:
    """A ticket's time in seconds and its kind; naive date-times are in ``zone`` (UTC)."""
    try:
        return float(text), "seconds"
    except ValueError:
        pass
    import pandas as pd

    try:
        stamp = pd.Timestamp(text)
    except (ValueError, TypeError):
        raise ValueError(text) from None
    if stamp is pd.NaT:
        raise ValueError(text)
    if stamp.tzinfo is None:
        stamp = stamp.tz_localize(zone or "UTC")
    return stamp.timestamp(), "timestamp"


def _header(fields: list[str], path) -> dict[str, str | None]:
    """The ticket file's column for each of :data:`TICKET_COLUMNS` (truck optional)."""
    folded = {f.strip().lower(): f for f in fields if f is not None}
    found = {}
    for key, names in TICKET_COLUMNS.items():
        found[key] = next((folded[n] for n in names if n in folded), None)
    missing = [k for k in ("time", "tonnes") if found[k] is None]
    if missing:
        wanted = "; ".join(
            f"{k} ({', '.join(TICKET_COLUMNS[k])})" for k in ("truck", "time", "tonnes")
        )
        raise HaulError(
            f"{path}: no {' or '.join(missing)} column; a ticket file has the columns "
            f"{wanted} (truck optional when the logs are of one truck); "
            f"found: {', '.join(f for f in fields if f) or 'nothing'}"
        )
    return found


def read_tickets(path, timezone: str | None = None) -> list[Ticket]:
    """Read a weighbridge ticket file: a CSV (comma, semicolon or tab) with a ``time``
    (ISO 8601, or seconds for logs timed in seconds) and ``tonnes`` column (or
    ``net_t``, ``payload_t``, ``weight_t``), and optionally ``truck``.

    Parameters
    ----------
    path : path-like
        The ticket file.
    timezone : str, optional
        IANA zone of times written without one (default UTC), as ``--timezone`` for logs.

    Returns
    -------
    list of Ticket

    Raises
    ------
    HaulError
        The file cannot be read, a column is missing, or a line's time or tonnes is not
        usable (the line named).
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise HaulError(f"{path}: cannot read the weighbridge tickets ({reason})") from None
    first = text.splitlines()[0] if text.strip() else ""
    delimiter = max(",;\t", key=first.count) if first else ","
    reader = csv.DictReader(io.StringIO(text, newline=""), delimiter=delimiter)
    columns = _header(list(reader.fieldnames or []), path)
    tickets = []
    for line, row in enumerate(reader, start=2):
        when = (row.get(columns["time"]) or "").strip()
        weight = (row.get(columns["tonnes"]) or "").strip()
        truck = (row.get(columns["truck"]) or "").strip() if columns["truck"] else None
        if not when and not weight:
            continue
        try:
            seconds, kind = _ticket_time(when, timezone)
        except ValueError:
            raise HaulError(
                f"{path}:{line}: time {when!r} is neither an ISO 8601 time "
                "(2024-03-04T06:05:00Z) nor seconds"
            ) from None
        try:
            tonnes = float(weight)
        except ValueError:
            raise HaulError(f"{path}:{line}: tonnes {weight!r} is not a number") from None
        if not (math.isfinite(tonnes) and tonnes > 0):
            raise HaulError(f"{path}:{line}: tonnes {weight!r} must be > 0")
        tickets.append(Ticket(line, truck or None, when, seconds, kind, tonnes))
    if not tickets:
        raise HaulError(f"{path}: no tickets")
    return tickets


# -- the cycles of a log ---------------------------------------------------------------


@dataclass(frozen=True)
class LogCycles:
    """The cycles of one log, as a calibration reads them (one entry per cycle).

    Attributes
    ----------
    log : str
        The log's path.
    truck_id : str
        Its truck (the batch's rule: a long export's machine, ``--truck-id-from`` on the
        file name, else its stem).
    time_kind : str
        ``timestamp`` or ``seconds``.
    has_onboard : bool
        Whether the log has an on-board payload channel.
    cycle : ndarray of int
        The cycles' numbers.
    start, end : ndarray
        Their first and last second. [s]
    whole : ndarray of bool
        Whole loads (not partial, loading seen, a strut payload).
    strut_t, front_t, rear_t : ndarray
        Strut payload at calibration 1, and its parts on the front and rear struts. [t]
    onboard_t : ndarray
        The on-board channel over the same loaded travel (NaN without). [t]
    """

    log: str
    truck_id: str
    time_kind: str
    has_onboard: bool
    cycle: np.ndarray
    start: np.ndarray
    end: np.ndarray
    whole: np.ndarray
    strut_t: np.ndarray
    front_t: np.ndarray
    rear_t: np.ndarray
    onboard_t: np.ndarray

    def time(self, seconds: float):
        """A second of this log as its outputs write it."""
        return format_time(seconds, self.time_kind)


def uncalibrated(truck: Truck) -> Truck:
    """The profile with ``payload_calibration`` 1: the strut payload as the areas give it."""
    return dataclasses.replace(truck, payload_calibration=1.0)


def analyzed_uncalibrated(path: str, truck: Truck, options, read, progress=None):
    """One log analyzed in memory (nothing written) at calibration 1, as the fits take it
    (:func:`log_cycles`, :mod:`haulcli.calibrate.truck`): its run (``jobs.LogRun``, with
    its ``analysis``); :class:`HaulError` naming the first error if the data stopped it."""
    from haulcli.jobs import analyze_log

    result = analyze_log(
        path, None, uncalibrated(truck), options, read, "none", progress, intervals=False
    )
    if result.analysis is None:
        listed = [p for p in result.problems.listed if p.severity == "error"]
        first = listed[0].message if listed else "see haulcli check"
        raise HaulError(
            f"{path}: the data stopped the analysis ({first}); haulcli check lists every problem"
        )
    return result


def log_cycles(
    path: str, truck: Truck, options, read, truck_id_from: str | None = None, progress=None
) -> LogCycles:
    """Analyze one log (nothing written) and take its cycles at calibration 1.

    Parameters
    ----------
    path : str
        The log.
    truck : Truck
        The base profile (its ``payload_calibration`` is set to 1 here).
    options : haulcli.pipeline.Options
        How to analyze it (``payload_calibration`` ``profile``).
    read : haulcli.jobs.ReadOptions
        How to read it.
    truck_id_from : str, optional
        ``--truck-id-from``: the pattern whose first group is the truck id.
    progress : callable, optional
        Called with the rows of each chunk done (as :func:`haulcli.jobs.analyze_log`).

    Returns
    -------
    LogCycles

    Raises
    ------
    HaulError
        The data stopped the analysis (the first error named).
    """
    from haulcli.io.truck_id import log_truck_id

    result = analyzed_uncalibrated(path, truck, options, read, progress)
    analysis = result.analysis
    info = result.summary["input"]
    table = analysis.cycles.table
    col = table.column
    return LogCycles(
        log=path,
        truck_id=log_truck_id(path, info, read.machine, truck_id_from),
        time_kind=analysis.time_kind,
        has_onboard="payload" in (info.get("channels") or []),
        cycle=col("cycle").astype(int),
        start=col("start"),
        end=col("end"),
        whole=table.whole_loads(),
        strut_t=col("payload_t"),
        front_t=col("payload_front_t"),
        rear_t=col("payload_rear_t"),
        onboard_t=col("onboard_payload_t"),
    )


# -- the loads a fit reads ----------------------------------------------------------------


@dataclass
class Loads:
    """The loads a fit reads: per load its log and cycle, strut payload and parts, and
    the reference (with the ticket it came from, for weighbridge tickets)."""

    labels: list[dict] = dataclasses.field(default_factory=list)
    strut: list[float] = dataclasses.field(default_factory=list)
    front: list[float] = dataclasses.field(default_factory=list)
    rear: list[float] = dataclasses.field(default_factory=list)
    reference: list[float] = dataclasses.field(default_factory=list)

    def add(self, log: LogCycles, i: int, reference: float, ticket: Ticket | None = None):
        label = {
            "log": log.log,
            "truck_id": log.truck_id,
            "cycle": int(log.cycle[i]),
            "start": log.time(log.start[i]),
        }
        if ticket is not None:
            label["ticket_line"] = ticket.line
        self.labels.append(label)
        self.strut.append(float(log.strut_t[i]))
        self.front.append(float(log.front_t[i]))
        self.rear.append(float(log.rear_t[i]))
        self.reference.append(float(reference))


def onboard_loads(logs: list[LogCycles]) -> Loads:
    """Every whole load with an on-board reading, of every log.

    Raises
    ------
    UsageError
        A log has no on-board payload channel (named).
    """
    without = [log.log for log in logs if not log.has_onboard]
    if without:
        raise UsageError(
            f"{', '.join(without)}: no on-board payload channel to calibrate against; give "
            "weighbridge='TICKETS.csv', or leave such logs out (column_map='payload=COLUMN' names "
            "a channel the reader did not recognise)",
            field="weighbridge",
        )
    loads = Loads()
    for log in logs:
        for i in np.flatnonzero(log.whole & np.isfinite(log.onboard_t) & (log.onboard_t > 0)):
            loads.add(log, int(i), log.onboard_t[i])
    return loads


@dataclass
class TicketMatch:
    """Weighbridge tickets against cycles: the loads matched, and every ticket not used
    with the reason."""

    loads: Loads
    not_used: list[dict]
    """Each ticket not used: the ticket's line, truck, time and tonnes, and ``reason``."""
    other_trucks: int
    """Tickets of trucks none of the logs is of (ignored)."""


def _logs_of_ticket(tickets: list[Ticket], logs: list[LogCycles]) -> list[list[LogCycles]]:
    """The logs each ticket may be of: of its truck (every log when the file names no
    truck) and timed as it is."""
    ids = sorted({log.truck_id for log in logs})
    named = {t.truck for t in tickets if t.truck is not None}
    if any(t.truck is None for t in tickets) and len(ids) > 1:
        raise UsageError(
            f"tickets name no truck, and the logs are of {len(ids)} trucks "
            f"({', '.join(ids)}): give each ticket its truck, or give logs of one truck "
            "(truck_id_from='REGEX' gives the logs of one truck one id)",
            field="truck_id_from",
        )
    if named and not named & set(ids) and all(t.truck is not None for t in tickets):
        seen = sorted(named)
        raise UsageError(
            f"no ticket is of the logs' trucks ({', '.join(ids)}); the tickets name "
            f"{', '.join(seen[:10])}{' ...' if len(seen) > 10 else ''}: give "
            "truck_id_from='REGEX' so the logs' truck ids are the tickets' (a long "
            "export's machine column is its id)",
            field="truck_id_from",
        )
    return [
        list(logs) if t.truck is None else [log for log in logs if log.truck_id == t.truck]
        for t in tickets
    ]


def _landing(
    ticket: Ticket, logs: list[LogCycles], tolerance: float
) -> list[tuple[LogCycles, int]]:
    """The (log, cycle index) a ticket lands on: the cycles whose [start, end] (to the
    next second) hold its time, else those it follows within ``tolerance``."""
    inside: list[tuple[LogCycles, int]] = []
    after: list[tuple[LogCycles, int]] = []
    for log in logs:
        if log.time_kind != ticket.kind or not len(log.start):
            continue
        k = int(np.searchsorted(log.start, ticket.seconds, side="right")) - 1
        if k < 0:
            continue
        late = ticket.seconds - log.end[k]
        if late < 1.0:
            inside.append((log, k))
        elif late <= tolerance:
            after.append((log, k))
    return inside or after


def match_tickets(
    tickets: list[Ticket], logs: list[LogCycles], tolerance: float = TICKET_TOLERANCE_S
) -> TicketMatch:
    """Match weighbridge tickets to cycles by time, never guessing.

    A ticket belongs to the cycle of its truck's logs whose [start, end] holds its time
    (or, in none, the cycle it follows within ``tolerance`` seconds). It is not used, and
    reported, where it lands on no cycle, on more than one (logs that overlap), on a
    cycle that is not a whole load, or on a cycle another ticket lands on too. Tickets
    of trucks that none of the logs is of are ignored (counted).

    Parameters
    ----------
    tickets : list of Ticket
    logs : list of LogCycles
    tolerance : float, optional
        How long after a cycle's end a ticket may still be its. [s]

    Returns
    -------
    TicketMatch

    Raises
    ------
    UsageError
        The tickets name no truck while the logs are of several, or none of the logs'
        trucks; the tickets used are of more than one truck (one truck at a time).
    """
    candidates = _logs_of_ticket(tickets, logs)
    not_used, other = [], 0
    # (log, cycle index) landed on: the tickets on it, each with that log and index.
    landed: dict[tuple[int, int], list[tuple[Ticket, LogCycles, int]]] = {}
    for ticket, mine in zip(tickets, candidates, strict=True):
        if not mine:
            other += 1
            continue
        where = _landing(ticket, mine, tolerance)
        if not where:
            kinds = {log.time_kind for log in mine}
            reason = "in no cycle of its truck's logs"
            if ticket.kind not in kinds:
                reason = (
                    f"its time is {'seconds' if ticket.kind == 'seconds' else 'a date'}; "
                    f"the logs are timed {'in seconds' if 'seconds' in kinds else 'by date'}"
                )
            not_used.append(ticket.as_dict() | {"reason": reason})
        elif len(where) > 1:
            names = ", ".join(f"{log.log} cycle {log.cycle[k]}" for log, k in where)
            not_used.append(ticket.as_dict() | {"reason": f"on more than one cycle ({names})"})
        else:
            landed.setdefault((id(where[0][0]), where[0][1]), []).append((ticket, *where[0]))
    loads, trucks = Loads(), set()
    for group in landed.values():
        _, log, k = group[0]
        on = f"{log.log} cycle {log.cycle[k]}"
        if len(group) > 1:
            lines = ", ".join(str(t.line) for t, _, _ in group)
            for ticket, _, _ in group:
                not_used.append(
                    ticket.as_dict() | {"reason": f"tickets on lines {lines} all fall on {on}"}
                )
        elif not log.whole[k]:
            not_used.append(
                group[0][0].as_dict()
                | {"reason": f"{on} is not a whole load (partial, or its loading not logged)"}
            )
        else:
            loads.add(log, k, group[0][0].tonnes, group[0][0])
            trucks.add(log.truck_id)
    if len(trucks) > 1:
        raise UsageError(
            f"the tickets used are of {len(trucks)} trucks ({', '.join(sorted(trucks))}): "
            "calibrate one truck at a time"
        )
    not_used.sort(key=lambda t: t["line"])
    return TicketMatch(loads, not_used, other)


# -- the calibration -------------------------------------------------------------------


@dataclass(frozen=True)
class Calibration:
    """A fitted payload calibration and the profile carrying it.

    Attributes
    ----------
    truck : Truck
        The base profile with ``payload_calibration`` the fitted factor, named and
        described as calibrated.
    fit : PayloadFit
        The fit.
    reference : str
        ``onboard`` or ``weighbridge``.
    against : str
        The reference in words, as the profile's description says it.
    logs : list of str
        The logs read.
    loads : list of dict
        Per load: log, truck id, cycle, start (and the ticket's line), strut and
        reference tonnes, residual in %, whether it was ``used`` and whether it was an
        ``outlier`` (a load without a positive strut payload is neither).
    tickets_not_used : list of dict
        Weighbridge tickets not used, with the reason.
    other_trucks : int
        Weighbridge tickets of other trucks, ignored.
    """

    truck: Truck
    fit: PayloadFit
    reference: str
    against: str
    logs: list[str]
    loads: list[dict]
    tickets_not_used: list[dict]
    other_trucks: int

    @property
    def outliers(self) -> list[dict]:
        """The loads left out as outliers."""
        return [load for load in self.loads if load["outlier"]]

    def comment(self) -> str:
        """The lines at the top of the written profile: what was fitted, to what."""
        fit = self.fit
        names = [Path(log).name for log in self.logs]
        shown = ", ".join(names[:NAMED_LOGS])
        if len(names) > NAMED_LOGS:
            shown += f" and {len(names) - NAMED_LOGS} more"
        lines = [
            f"Written by haulcli calibrate-payload: payload_calibration = {fit.factor:.6g} "
            f"(standard error {fit.standard_error:.2g}),",
            f"fitted to {fit.used} whole cycles against {self.against}, "
            f"{len(fit.rejected)} outliers left out;",
            f"residual spread {fit.robust_spread_pct:.2f} % robust, "
            f"{fit.rms_spread_pct:.2f} % rms. Logs: {shown}.",
        ]
        if fit.per_axle is not None:
            lines.append(f"Per axle: {fit.per_axle.verdict}.")
        lines.append("Every other value is the base profile's.")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {
            "truck": self.truck.name,
            "reference": self.reference,
            "against": self.against,
            "logs": self.logs,
            **self.fit.as_dict(),
            "outliers": self.outliers,
            "loads": self.loads,
            "tickets_not_used": self.tickets_not_used,
            "tickets_other_trucks": self.other_trucks,
        }


def fit_payload(
    logs: list[LogCycles],
    base: Truck,
    tickets: list[Ticket] | None = None,
    tickets_name: str | None = None,
    name: str | None = None,
    tolerance: float = TICKET_TOLERANCE_S,
) -> Calibration:
    """Fit the payload calibration of ``base`` to the logs' whole loads.

    Parameters
    ----------
    logs : list of LogCycles
        The truck's logs' cycles (:func:`log_cycles`).
    base : Truck
        The profile the calibrated one copies.
    tickets : list of Ticket, optional
        Weighbridge tickets (:func:`read_tickets`); without them the reference is the
        logs' on-board payload channel.
    tickets_name : str, optional
        The tickets' file, as the profile's description names it.
    name : str, optional
        The calibrated profile's name (default ``<base>-calibrated``).
    tolerance : float, optional
        How long after a cycle's end a ticket may still be its. [s]

    Returns
    -------
    Calibration

    Raises
    ------
    UsageError
        Fewer than three loads to fit (or left after the outliers), a log without an
        on-board channel where that is the reference, tickets that cannot be told to
        be of one of the logs' trucks.
    """
    if tickets is None:
        loads, not_used, other = onboard_loads(logs), [], 0
        reference, against = "onboard", "the on-board payload channel"
    else:
        match = match_tickets(tickets, logs, tolerance)
        loads, not_used, other = match.loads, match.not_used, match.other_trucks
        reference = "weighbridge"
        against = f"weighbridge tickets ({Path(tickets_name).name if tickets_name else 'file'})"
    if len(loads.strut) < MIN_CYCLES:
        what = "on-board readings" if tickets is None else "matched weighbridge tickets"
        raise UsageError(
            f"{len(loads.strut)} whole cycles with {what}: at least {MIN_CYCLES} are needed "
            "to fit a payload calibration"
            + (f" ({len(not_used)} tickets not used)" if not_used else "")
        )
    fit = fit_factor(loads.strut, loads.reference, loads.front, loads.rear)
    rejected = set(fit.rejected)
    rows = [
        label
        | {
            "strut_t": s,
            "reference_t": r,
            "residual_pct": float(fit.residual_pct[i]),
            "used": i not in rejected and math.isfinite(fit.residual_pct[i]),
            "outlier": i in rejected,
        }
        for i, (label, s, r) in enumerate(
            zip(loads.labels, loads.strut, loads.reference, strict=True)
        )
    ]
    described = (
        f"{base.description}; " if base.description else ""
    ) + f"payload_calibration fitted to {fit.used} cycles against {against}"
    truck = dataclasses.replace(
        base,
        name=name or f"{base.name}-calibrated",
        description=described,
        payload_calibration=fit.factor,
        source="",
    )
    return Calibration(
        truck, fit, reference, against, [log.log for log in logs], rows, not_used, other
    )
