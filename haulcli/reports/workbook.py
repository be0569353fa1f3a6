"""The results as an Excel workbook, a sheet a table, with units in the header row:
``<stem>.xlsx`` beside a log's report (cycles, events, policy, struts, road places) and
``fleet.xlsx`` beside the fleet's (the fleet tables, every log's events).

Made from the outputs, as the reports are (the model is not run again). Pressures are in
the user's unit (``--display-units psi|bar|kpa``), the column's name and header saying
which (``peak_pressure_psi [psi]``); every other number in the files' own units.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from haulcli import contract
from haulcli.contract import FleetOutputs, LogOutputs, display_pressure, find_summaries

#: The file name of a log's workbook, beside its report.
LOG_WORKBOOK = "{stem}.xlsx"
#: The fleet's, beside the fleet report.
FLEET_WORKBOOK = "fleet.xlsx"


def _sheet(title: str, rows: list[dict], unit: str, columns=None) -> tuple:
    """A sheet of dict rows, its pressures in ``unit``: (title, columns, rows)."""
    columns = list(columns) if columns is not None else list(rows[0]) if rows else []
    shown = [display_pressure(c, None, unit)[0] for c in columns]
    converted = []
    for row in rows:
        out = {}
        for column in columns:
            name, value = display_pressure(column, row.get(column), unit)
            out[name] = value
        converted.append(out)
    return title, shown, converted


def _csv_rows(path: Path) -> list[dict]:
    try:
        with path.open(encoding="utf-8", newline="") as fh:
            return [{k: contract.csv_cell(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    except OSError:
        return []


def _csv_columns(path: Path) -> list[str]:
    try:
        with path.open(encoding="utf-8", newline="") as fh:
            return next(csv.reader(fh), [])
    except OSError:
        return []


def _parquet_rows(path: Path) -> tuple[list[str], list[dict]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from haulcli.io.writers import text_times

    try:
        table = text_times(pq.read_table(path, partitioning=None))  # a file, or the fleet's
    except (OSError, pa.ArrowException):  # dataset of partitions
        return [], []
    return table.column_names, table.to_pylist()


def _policy_rows(summary: dict) -> list[dict]:
    policy = (summary.get("cycles") or {}).get("policy") or {}
    if not policy:
        return []
    row = {k: v for k, v in policy.items() if k != "failed"}
    row["failed"] = ";".join(policy.get("failed") or [])
    return [row]


def _strut_rows(summary: dict) -> list[dict]:
    struts = (summary.get("cycles") or {}).get("struts") or {}
    return [{"position": p, **entry} for p, entry in struts.items()]


def log_workbook(paths: LogOutputs, target: Path, unit: str = "kpa") -> Path:
    """The workbook of one analyzed log at ``target``: its cycles, events, the 10/10/20
    policy and strut health of its summary, and its road segments where it has them."""
    from haulcli.io.writers import write_workbook

    summary: dict[str, Any] = json.loads(paths.summary.read_text(encoding="utf-8"))
    cycle_columns, cycles = _parquet_rows(paths.cycles_parquet)
    road_columns, road = _parquet_rows(paths.road)
    sheets = [
        _sheet("cycles", cycles, unit, cycle_columns),
        _sheet("events", _csv_rows(paths.events), unit, _csv_columns(paths.events)),
        _sheet("policy", _policy_rows(summary), unit),
        _sheet("struts", _strut_rows(summary), unit),
        _sheet("road places", road, unit, road_columns),
    ]
    write_workbook(target, sheets)
    return target


def fleet_workbook(folder: Path, target: Path, unit: str = "kpa") -> Path:
    """The workbook of a batch's fleet (``folder`` the batch's ``--out``): every cycle,
    every log's events (with its ``log``), the policy per truck, the struts, and the
    road places ranked where the batch has them."""
    from haulcli.io.writers import write_workbook

    fleet = FleetOutputs.below(folder)
    cycle_columns, cycles = _parquet_rows(fleet.cycles)
    events: list[dict] = []
    event_columns = ["log", *contract.EVENT_COLUMNS]
    for path in find_summaries(folder):
        paths = LogOutputs.beside(path)
        log = path.relative_to(folder).as_posix().removesuffix(LogOutputs.SUMMARY)
        events += [{"log": log, **row} for row in _csv_rows(paths.events)]
    road = fleet.road_csv
    sheets = [
        _sheet("cycles", cycles, unit, cycle_columns),
        _sheet("events", events, unit, event_columns),
        _sheet("policy", _csv_rows(fleet.policy), unit, _csv_columns(fleet.policy)),
        _sheet("struts", _csv_rows(fleet.struts), unit, _csv_columns(fleet.struts)),
        _sheet("road places", _csv_rows(road), unit, _csv_columns(road)),
    ]
    write_workbook(target, sheets)
    return target
