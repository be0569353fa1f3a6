"""A log's cycles file read back: its rows as dicts (:func:`cycle_rows`), as the cycles
CSV reads, from ``<stem>.cycles.parquet`` (else an earlier haulcli's ``.cycles.csv``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from haulcli.contract import LogOutputs, csv_cell, format_times


def cycle_rows(
    summary: Mapping[str, Any], outputs: LogOutputs, limit: int | None = None
) -> list[dict]:
    """A log's cycle rows as dicts keyed by :data:`CYCLE_COLUMNS`, valued as
    ``<stem>.cycles.csv`` reads (:func:`haulcli.contract.csv_cell`; times as
    :func:`haulcli.contract.format_time` writes them), from its
    ``<stem>.cycles.parquet`` (else, from an earlier haulcli, its ``<stem>.cycles.csv``)
    beside the summary in ``outputs``.

    Parameters
    ----------
    summary : dict
        The log's summary: a log whose summary counts no cycle has none (never a stale
        file beside it).
    outputs : LogOutputs
        Where the log's outputs are.
    limit : int, optional
        Read no more than this many cycles, the first ones.

    Returns
    -------
    list of dict
        One per cycle in the file's order; [] where there are none or neither file can
        be read.
    """
    if not (summary.get("cycles") or {}).get("count"):
        return []
    table = read_cycles(outputs, limit)
    if table is not None:
        return cycle_dicts(table)
    import csv
    import itertools

    try:
        with open(outputs.cycles, newline="", encoding="utf-8") as fh:
            rows = itertools.islice(csv.DictReader(fh), limit)
            return [{k: csv_cell(v) for k, v in r.items()} for r in rows]
    except OSError:
        return []


def read_cycles(outputs: LogOutputs, limit: int | None = None, columns=None):
    """A log's ``<stem>.cycles.parquet`` as an Arrow table
    (:func:`haulcli.contract.cycles_schema`): its first ``limit`` cycles, the ``columns``
    named (default all); None where there is no such file or it cannot be read."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        if limit is None:
            return pq.read_table(outputs.cycles_parquet, columns=columns)
        with pq.ParquetFile(outputs.cycles_parquet) as source:
            batches = source.iter_batches(batch_size=max(limit, 1), columns=columns)
            first = next(batches, None)
            schema = source.schema_arrow
            if columns is not None:
                schema = pa.schema([schema.field(c) for c in columns])
            return pa.Table.from_batches([] if first is None else [first[:limit]], schema)
    except (OSError, pa.ArrowException):
        return None


def cycle_dicts(table) -> list[dict]:
    """The rows of a cycles table (:func:`haulcli.contract.cycles_schema`) as dicts,
    valued as :func:`cycle_rows` gives them: times written as
    :func:`haulcli.contract.format_time` writes them, blanks None."""
    import pyarrow as pa

    columns = {}
    for name in table.column_names:
        column = table.column(name)
        if name in ("start", "end") and pa.types.is_timestamp(column.type):
            columns[name] = format_times(column, "timestamp").to_pylist()
        else:  # float seconds are written as read
            columns[name] = column.to_pylist()
    names = list(columns)
    return [dict(zip(names, row, strict=True)) for row in zip(*columns.values(), strict=True)]
