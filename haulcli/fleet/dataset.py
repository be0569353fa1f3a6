"""The fleet's cycles as a Hive-partitioned dataset: a Parquet file per truck and month,

    <fleet>/cycles.parquet/truck=<truck id>/month=<YYYY-MM>/part-0.parquet

(the truck id percent-encoded as Hive paths are; ``month=__HIVE_DEFAULT_PARTITION__``,
Hive's null, for the logs timed in seconds from their start). A cycle's month is that
of its ``date`` (the UTC day of its start), so a log that runs over a month's end gives
rows to two partitions. Each file holds its truck's cycles of that month in the fleet's
order (first time, then log, then the log's own order), with every column of
:func:`haulcli.fleet.tables.cycle_schema`; the folder reads as one dataset
(``pyarrow.dataset.dataset(folder, partitioning="hive")``,
``polars.scan_parquet(folder / "**/*.parquet", hive_partitioning=True)``, duckdb's
``read_parquet('<folder>/**/*.parquet', hive_partitioning = true)``), the partition
keys ``truck`` and ``month`` added as columns.

Per truck and month, not per day: a day log of a truck has a few dozen cycles, so a file a
day would be 36,500 files of a few kilobytes for a 100-truck year (a reader pays a file's
opening and footer each), where a month gives 1,200 files of about a thousand cycles. A
new day rewrites its truck's month (the month's other days are read back from the file:
some 30 days' cycles, a few hundred kilobytes), never the rest of the year.

:func:`write_truck` writes one truck's partitions: only those whose logs (their keys and
their numbers of rows in the month) are not those of the last run, or whose file is not
the one written then; the rows of the logs that did not change are read back from the
last run's partitions, not from the logs' outputs."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any
from urllib.parse import quote, unquote

#: The file of each partition.
PART_FILE = "part-0.parquet"
#: The month of the cycles of a log timed in seconds from its start (no date): Hive's
#: name for a null key, which pyarrow and polars read as null.
UNDATED = "__HIVE_DEFAULT_PARTITION__"


def partition(tid: str, month: str) -> str:
    """A partition's folder below the dataset's: ``truck=<id>/month=<month>``."""
    return f"truck={quote(tid, safe='')}/month={month}"


def part_path(root: Path, tid: str, month: str) -> Path:
    return Path(root) / partition(tid, month) / PART_FILE


def stamp(path: Path) -> list[int] | None:
    """A file's inode, size and modification time (ns); None where there is none. Every
    file is written to a temporary and renamed in, so a file written again has a new
    stamp (and a file renamed keeps its own)."""
    try:
        stat = os.stat(path)
    except OSError:
        return None
    return [stat.st_ino, stat.st_size, stat.st_mtime_ns]


def months(table):
    """Each cycle's month (``YYYY-MM`` of its ``date``, :data:`UNDATED` without one), as
    an Arrow array."""
    import pyarrow.compute as pc

    return pc.utf8_slice_codeunits(table.column("date"), 0, 7).fill_null(UNDATED)


def month_order(month: str) -> str:
    """The order of a truck's months in the fleet's: the undated logs (whose first time is
    no timestamp) first, then the months in time order."""
    return "" if month == UNDATED else month


def files(root: Path) -> list[Path]:
    """The partitions' files in the fleet's order: by truck, then month (the undated
    first, as their logs' first times are no timestamps), so that reading them one after
    another gives each truck's cycles in time order."""
    found = existing(root)
    return [
        part_path(root, tid, month)
        for tid in sorted(found)
        for month in sorted(found[tid], key=month_order)
    ]


def existing(root: Path) -> dict[str, set[str]]:
    """The partitions on disk: truck (decoded) -> its months with a part file."""
    found: dict[str, set[str]] = {}
    with contextlib.suppress(OSError):
        for truck in os.scandir(root):
            if not (truck.is_dir() and truck.name.startswith("truck=")):
                continue
            tid = unquote(truck.name.removeprefix("truck="))
            with contextlib.suppress(OSError):
                for month in os.scandir(truck.path):
                    name = month.name.removeprefix("month=")
                    if month.name.startswith("month=") and os.path.isfile(
                        os.path.join(month.path, PART_FILE)
                    ):
                        found.setdefault(tid, set()).add(name)
    return found


class _Old:
    """The last run's partitions of one truck, each file read at most once (all its
    columns, or only ``columns`` when no partition of it is written again)."""

    def __init__(self, root: Path, tid: str, parts: dict):
        self.root, self.tid, self.parts = Path(root), tid, parts
        self._read: dict[tuple[str, bool], object] = {}

    def rows(self, month: str, offset: int, size: int, columns=None):
        import pyarrow.parquet as pq

        full = columns is None
        if (month, True) in self._read:
            table = self._read[(month, True)]
        else:
            if (month, full) not in self._read:
                path = part_path(self.root, self.tid, month)
                self._read[(month, full)] = pq.read_table(path, columns=columns)
            table = self._read[(month, full)]
        table = table.slice(offset, size)  # type: ignore[attr-defined]
        return table if full else table.select(columns)


def valid_parts(root: Path, tid: str, old: dict | None) -> dict:
    """The last run's partitions of a truck (``old``: its manifest, ``parts`` by month:
    their logs and file stamp) whose file is still the one written then."""
    parts = (old or {}).get("parts") or {}
    return {
        month: part
        for month, part in parts.items()
        if part.get("stamp") is not None and part["stamp"] == stamp(part_path(root, tid, month))
    }


def located(old: dict | None, valid: dict, key: str) -> list | None:
    """Where a log's cycles are in its truck's last partitions (month, first row, rows),
    if every one of them is still valid; else None (read from the log's outputs)."""
    pieces = ((old or {}).get("logs") or {}).get(key)
    if pieces is None or any(month not in valid for month, _, _ in pieces):
        return None
    return pieces


def write_truck(
    root: Path,
    tid: str,
    entries: list[dict],
    fresh: dict,
    valid: dict,
    outputs,
    columns,
    health: dict | None = None,
):
    """Write one truck's partitions that changed into ``outputs`` (an ``OutputSet``).

    ``entries`` are the truck's logs in the fleet's order, each with its ``key`` and
    ``at`` (:func:`located`, or None); ``fresh`` the full keyed cycles table of each log
    not located (by key), read from its outputs; ``valid`` the truck's last partitions
    still on disk (:func:`valid_parts`). Returns the truck's cycles in the fleet's order
    (only ``columns`` of them, or None when ``columns`` is None: nothing needs them), the
    number of rows of each entry, and the truck's manifest: ``logs`` (each log's pieces,
    :func:`located`), ``parts`` (each month's logs and the temporary written, or the
    stamp kept) and ``written`` (the months written). ``health``, the truck's health file
    of the last run (its ``path`` and its logs' ``[key, rows]`` in order), gives the
    ``columns`` of the logs it holds (located, of the same rows), read once, where the
    partitions would be read each."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    old = _Old(root, tid, valid)
    pieces: dict[str, list] = {}  # key: [(month, table or None, offset, size)]
    for entry in entries:
        key = entry["key"]
        if entry.get("at") is not None:
            pieces[key] = [(m, None, offset, size) for m, offset, size in entry["at"]]
            continue
        table = fresh.get(key)
        if table is None or not table.num_rows:
            pieces[key] = []
            continue
        month_of = months(table)
        found = sorted(set(month_of.to_pylist()), key=month_order)
        pieces[key] = [(m, table.filter(pc.equal(month_of, m)), None, None) for m in found]
    parts: dict[str, list] = {}
    for entry in entries:
        for month, table, _, size in pieces[entry["key"]]:
            rows = size if table is None else table.num_rows
            parts.setdefault(month, []).append([entry["key"], rows])
    manifest: dict = {"logs": {}, "parts": {}, "written": []}
    for month in sorted(parts, key=month_order):
        at, kept = 0, month in valid and valid[month]["logs"] == parts[month]
        chunks = []
        for entry in entries:
            for m, table, offset, size in pieces[entry["key"]]:
                if m != month:
                    continue
                rows = size if table is None else table.num_rows
                manifest["logs"].setdefault(entry["key"], []).append([month, at, rows])
                at += rows
                if not kept:
                    chunks.append(table if table is not None else old.rows(m, offset, size))
        if kept:
            manifest["parts"][month] = {"logs": parts[month], "stamp": valid[month]["stamp"]}
            continue
        path = part_path(root, tid, month)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = outputs.path(path)
        pq.write_table(pa.concat_tables(chunks).combine_chunks(), tmp, compression="snappy")
        manifest["parts"][month] = {"logs": parts[month], "temporary": str(tmp)}
        manifest["written"].append(month)
    if columns is None:
        return None, _sizes(entries, pieces), manifest
    tables = []
    held = _Health(health, columns)
    for entry in entries:
        rows = sum(size or 0 for _, table, _, size in pieces[entry["key"]] if table is None)
        if entry.get("at") is not None and (kept := held.rows(entry["key"], rows)) is not None:
            tables.append(kept)
            continue
        for month, table, offset, size in pieces[entry["key"]]:
            if table is not None:
                tables.append(table.select(columns))
            elif month in manifest["written"]:
                tables.append(old.rows(month, offset, size))  # read in full already
                tables[-1] = tables[-1].select(columns)
            else:
                tables.append(old.rows(month, offset, size, columns))
    return tables, _sizes(entries, pieces), manifest


class _Health:
    """A truck's health file of the last run (:func:`write_truck`): each log's rows by
    its key, the file read at the first asked for."""

    def __init__(self, health: dict | None, columns):
        self._path = (health or {}).get("path")
        self._columns = columns
        self._at: dict[str, tuple[int, int]] = {}
        at = 0
        for key, rows in (health or {}).get("logs") or []:
            self._at[key] = (at, rows)
            at += rows
        self._table: Any = None

    def rows(self, key: str, rows: int):
        """The log's ``rows`` rows, if the file holds as many of it; else None."""
        import pyarrow.parquet as pq

        if self._path is None or self._columns is None or self._at.get(key, (0, -1))[1] != rows:
            return None
        if self._table is None:
            try:
                self._table = pq.read_table(self._path, columns=self._columns)
            except (OSError, ValueError):  # gone or damaged: the partitions are read
                self._path = None
                return None
        at, _ = self._at[key]
        return self._table.slice(at, rows)


def _sizes(entries: list[dict], pieces: dict) -> list[int]:
    return [
        sum(size if table is None else table.num_rows for _, table, _, size in pieces[e["key"]])
        for e in entries
    ]


def folders(root: Path) -> list[Path]:
    """Every partition's folder on disk (``truck=*/month=*``), whether or not its file is
    there."""
    return sorted(p for p in Path(root).glob("truck=*/month=*") if p.is_dir())


def prune(root: Path) -> None:
    """Remove the folders of the partitions gone (empty once their file was removed)."""
    with contextlib.suppress(OSError):
        for truck in os.scandir(root):
            if truck.is_dir() and truck.name.startswith("truck="):
                with contextlib.suppress(OSError):
                    for month in os.scandir(truck.path):
                        if month.is_dir():
                            with contextlib.suppress(OSError):
                                os.rmdir(month.path)  # only when empty
                    os.rmdir(truck.path)
