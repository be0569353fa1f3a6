"""The fleet tables, made from the logs' outputs on disk once the logs are done:
``cycles.parquet``, ``logs.csv``, ``policy.csv``, ``struts.csv`` and ``summary.json`` in
``<out>/fleet/``, in an order that depends only on the logs (truck, first time, log), so
they are the same byte for byte whichever executor ran, with however many workers, and
whether a log was analyzed now or skipped as up to date.

Each log's summary (a few kilobytes, whatever its length) gives its row of ``logs.csv``;
its cycles are read, a truck's logs at a time, from their ``<stem>.cycles.parquet`` files
(a file at a time, :class:`_Stream`), and every table is made from those Arrow columns.

On a re-run only the logs whose outputs changed are read: ``<out>/fleet/cache/`` keeps
each truck's and each log's piece of the tables (:class:`_Cache`), the last
``cycles.parquet`` gives the other logs' cycles, and the tables are made again from the
pieces, the same bytes as from scratch."""

from __future__ import annotations

import hashlib
import json
import uuid
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from haulcli import contract
from haulcli._version import __version__
from haulcli.contract import FleetOutputs
from haulcli.fleet import dataset, failed, verified
from haulcli.fleet.worker import Job, LogResult, first_error, name_truck_id, read_summary
from haulcli.io.cycle_file import cycle_rows
from haulcli.io.writers import OutputSet, dumps_json, rows_csv, sweep
from haulcli.pipeline import policy as policy_module
from haulcli.pipeline.policy import POLICY_KEYS, finite_number
from haulcli.profiles import POSITIONS

#: The folder below ``--out`` that holds the fleet tables.
FLEET_FOLDER = contract.FLEET_FOLDER
#: The fleet tables, in the order they are listed.
FLEET_FILES = FleetOutputs.TABLES
#: Bumped whenever a column of a fleet table or a key of the fleet summary changes (4:
#: ``damage.parquet``, the ``fatigue`` key, the cycles' fatigue columns; 6: the sums of a
#: log's loads ``total_payload_t`` and ``total_onboard_payload_t``, the fleet's
#: ``total_payload_t``).
FLEET_SCHEMA_VERSION = 6
#: The folder below the fleet folder that keeps the pieces of the fleet tables between
#: runs (each truck's rows, each log's row and where its cycles are in ``cycles.parquet``),
#: so that a re-run reads again only the logs whose outputs changed (:class:`_Cache`).
CACHE_FOLDER = FleetOutputs.CACHE
#: Bumped whenever what the cache keeps changes: a cache of another version is not used.
CACHE_VERSION = 4  # 2: a truck whose every log failed has no policy or strut rows;
# 3: the cycles partitioned by truck and month; 4: each truck's health columns in a file
#: The folder below the cache that keeps each truck's cycles as the columns its rows of
#: the tables are made from (:data:`_TRUCK_COLUMNS`), in the fleet's order, a Parquet
#: file a truck: a truck with a new log reads its other logs' cycles from that one file,
#: not from each of its months' partitions.
HEALTH_FOLDER = "health"


# -- fleet tables --------------------------------------------------------------------------

#: Columns of ``fleet/logs.csv``, one row per log.
LOG_COLUMNS = (
    "log",
    "truck_id",
    "status",
    "message",
    "format",
    "layout",
    "first",
    "last",
    "overlap_s",
    "overlaps",
    "seconds",
    "gaps",
    "missing_seconds",
    "dropped_samples",
    "errors",
    "warnings",
    "cycles",
    "loads",
    "total_payload_t",
    "mean_payload_t",
    "total_onboard_payload_t",
    "policy",
    "payload_calibration",
    "payload_calibration_source",
    *(f"bottoming_events_{p}" for p in POSITIONS),
    *(f"bottoming_seconds_{p}" for p in POSITIONS),
    "content_hash",
)
#: Columns of ``fleet/policy.csv``: the 10/10/20 policy per truck, then the fleet's.
POLICY_COLUMNS = ("scope", "truck_id", "logs", "cycles", *POLICY_KEYS)
#: Columns of ``fleet/struts.csv``: strut health and the empty-stroke trend per truck
#: and position, over the truck's cycles in time order.
STRUT_COLUMNS = (
    "truck_id",
    "position",
    "state",
    "cycles",
    "cycles_out_of_band",
    "charge_ratio",
    "partner_ratio",
    "payload_ratio",
    "first_charge_ratio",
    "last_charge_ratio",
    "empty_stroke_cycles",
    "first_empty_stroke_m",
    "last_empty_stroke_m",
    "empty_stroke_change_m",
    "empty_stroke_trend_m_per_cycle",
    "empty_stroke_trend_m_per_day",
)
#: Columns of ``fleet/damage.parquet``: fatigue per truck and load series, then the
#: fleet's, over the logs' summaries (their ``fatigue`` blocks).
DAMAGE_COLUMNS = (
    "scope",
    "truck_id",
    "series",
    "label",
    "logs",
    "seconds",
    "cycles",
    "largest_range_kn",
    "damage",
    "moment",
    "equivalent_range_kn",
    "tonnes",
    "km",
    "damage_per_t",
    "damage_per_km",
)
#: Columns ``fleet/cycles.parquet`` puts before each log's cycle columns.
CYCLE_KEYS = ("log", "truck_id", "date")
#: Cycle columns written as text (times are text as in ``<stem>.cycles.csv``).
_TEXT_CYCLE_COLUMNS = {
    "start",
    "end",
    "pass_times",
    "load_flags",
    "policy",
    "empty_reference",
    "placement",
    "tkph_over_rated",
}


def read_text(path: Path) -> str | None:
    """A file's text, None where it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeError):
        return None


def _total(values) -> float | None:
    values = [v for v in values if finite_number(v)]
    return float(sum(values)) if values else None


def write_fleet(
    folder: Path,
    results: list[LogResult],
    jobs: list[Job],
    band: float,
    target_t: float | None,
    record: dict,
) -> dict:
    """The fleet tables from the results of a run and the logs' outputs on disk, written
    into ``folder`` together (with the cache of their pieces, :class:`_Cache`).

    Logs are ordered by truck, first time and log; cycles within a log as the log has
    them. The tables are made truck by truck, so the memory needed is one truck's
    cycles, whatever the size of the fleet. Loads are counted as
    :func:`pipeline.policy.counted_loads` counts them, so a load split across two logs of
    a truck counts once.

    Incremental: a log whose outputs are those of the last run (the same summary and
    cycles files, by inode, size and modification time) is not read again, its row taken
    from the cache and its cycles from the last run's partitions of ``cycles.parquet/``
    (:mod:`haulcli.fleet.dataset`); only the partitions whose logs changed are written;
    a truck none of whose logs changed keeps its rows of every table. The fleet's figures
    are made again from those pieces, in the same order, so the tables are those a build
    from scratch writes, byte for byte; when nothing changed at all and the tables are as
    written, nothing is written.

    Returns
    -------
    dict
        ``summary`` (``summary.json``), ``policy`` and ``struts`` (the rows of the
        tables of the same names).
    """
    folder = Path(folder)
    root = folder / FleetOutputs.CYCLES
    if root.is_file() or root.is_symlink():  # an earlier haulcli's single file: the dataset
        root.unlink()  # of partitions takes its name (its rows are made again below)
    parts = dataset.folders(root)
    cache_folder = folder / CACHE_FOLDER
    for below in (
        folder,
        cache_folder,
        cache_folder / "trucks",
        cache_folder / HEALTH_FOLDER,
        *parts,
    ):
        sweep(below)  # what a run killed while it wrote them left (the batch's lock is held)
    fleet = _Fleet(results, jobs, target_t)
    versions = [CACHE_VERSION, FLEET_SCHEMA_VERSION, contract.SCHEMA_VERSION, __version__]
    cache = _Cache(
        folder, [*versions, band, target_t, sorted(fleet.target_of.items()), fleet.by_model]
    )
    trucks = fleet.trucks(cache)
    fleet_key = _digest([cache.options, record, [(tid, key) for tid, key, _ in trucks]])
    unchanged = cache.unchanged(fleet_key)
    known = verified.text(results, jobs)
    if unchanged is not None:
        if read_text(folder / CACHE_FOLDER / verified.VERIFIED_FILE) != known:
            with OutputSet() as outputs:
                outputs.text(folder / CACHE_FOLDER / verified.VERIFIED_FILE, known)
                outputs.commit()
        return unchanged
    found, kept, plan = [], {}, []
    for tid, key, logs_of in trucks:
        same = cache.truck(tid, key)  # every row of the truck's, from the last run
        if same is not None:
            kept[tid] = same
        old = same or cache.truck(tid)  # its logs' rows still as they were
        valid = dataset.valid_parts(folder / FleetOutputs.CYCLES, tid, cache.parts(tid))
        truck = [
            cache.entry(old, k, job, same is not None) or _entry(tid, log, result, job)
            for _, k, log, result, job in logs_of
        ]
        for entry, (_, k, *_rest) in zip(truck, logs_of, strict=True):
            entry["key"] = k
            entry["at"] = dataset.located(cache.parts(tid), valid, k)
        found += truck
        plan.append((tid, key, truck, valid, cache.health(tid)))
    with OutputSet() as outputs:
        pieces = _write_trucks(folder, plan, kept, fleet, band, outputs)
        tables = _write_tables(folder, found, pieces, fleet, record, target_t, outputs)
        written = tables.pop("written")
        cache.write(outputs, fleet_key, pieces, kept, written, tables)
        outputs.text(folder / CACHE_FOLDER / failed.FAILED_FILE, failed.text(results, jobs))
        outputs.text(folder / CACHE_FOLDER / verified.VERIFIED_FILE, known)
        outputs.commit()
    dataset.prune(folder / FleetOutputs.CYCLES)
    return tables


class _Fleet:
    """The logs of a run in the fleet's order (truck, first time, log), and each truck's
    10/10/20 target and model: its profile's (a fleet file gives trucks profiles of their
    own), else the batch's."""

    def __init__(self, results: list[LogResult], jobs: list[Job], target_t: float | None):
        entries = [
            (result.truck_id or name_truck_id(job), _first(result), job.log, result, job)
            for result, job in zip(results, jobs, strict=True)
        ]
        entries.sort(key=lambda e: e[:3])
        self.entries = entries
        self.target_of: dict = {}
        self.model_of: dict = {}
        self.by_model = False
        for tid, _, _, _, job in entries:
            if tid not in self.target_of:
                own = (job.parameters or {}).get("target_payload_t")
                self.target_of[tid] = own if own is not None else target_t
                self.model_of[tid] = job.model or job.truck.make_model
                self.by_model |= job.model is not None

    def trucks(self, cache: _Cache) -> list:
        """(truck id, its key, its logs (truck id, log key, log, result, job)) a truck."""
        import itertools

        keyed = [
            (tid, _log_key(tid, log, result, job), log, result, job)
            for tid, _, log, result, job in self.entries
        ]
        trucks = []
        for tid, group in itertools.groupby(keyed, key=lambda e: e[0]):
            logs_of = list(group)
            trucks.append((tid, cache.truck_key(tid, [e[1] for e in logs_of]), logs_of))
        return trucks


#: The cycle columns the truck's rows of the tables are made from (overlaps, loads, the
#: policy and the struts): a truck's other cycles are read back as these alone.
_TRUCK_COLUMNS = (
    "log",
    "truck_id",
    "date",
    "start",
    "cycle",
    "loading_s",
    "payload_t",
    "onboard_payload_t",
    "load_flags",
    *policy_module.HEALTH_COLUMNS,
)


def _write_trucks(folder: Path, plan: list, kept: dict, fleet: _Fleet, band: float, outputs):
    """Each truck's partitions that changed written into ``outputs``, and its piece of
    the tables (its rows of ``policy.csv``, ``struts.csv`` and ``damage.parquet``, its
    loads; a kept truck's from the cache), by truck id: (key, entries, sizes, manifest,
    piece).

    A truck is one task (:func:`truck_task`): run here one after the other, the logs'
    cycles files read as one dataset ahead of them; run in a task of a dask cluster
    (``batch --executor dask``: the fleet tables are made on one of its workers), each
    truck is a task of its own on the cluster's workers, whose partitions' temporaries
    are renamed in with the tables here."""
    tasks = [
        (folder, tid, truck, valid, tid in kept, fleet.target_of[tid], band, health)
        for tid, _, truck, valid, health in plan
    ]
    client = _cluster_client()
    if client is None:
        stream = FleetCycles([e for _, _, truck, *_ in plan for e in truck])
        done = [truck_task(*task, stream=stream) for task in tasks]
    else:
        with client as on:  # this task's thread leaves the worker's pool meanwhile
            keys = [f"haulcli-fleet-truck-{uuid.uuid4().hex}" for _ in tasks]
            futures = [
                on.submit(truck_task, *task, key=key, pure=False)
                for task, key in zip(tasks, keys, strict=True)
            ]
            done = on.gather(futures)
    pieces = {}
    for (tid, key, *_), (truck, sizes, manifest, piece, pending) in zip(plan, done, strict=True):
        outputs.adopt(pending)
        pieces[tid] = (key, truck, sizes, manifest, kept[tid] if piece is None else piece)
    return pieces


def _cluster_client():
    """A client of the dask cluster this runs on as a task (``worker_client``: the task
    leaves its worker's thread while its own tasks run), else None (no dask imported: not
    on a cluster)."""
    import sys

    if "distributed" not in sys.modules:
        return None
    import distributed

    try:
        distributed.get_worker()
    except ValueError:  # not in a task
        return None
    return distributed.worker_client()


def truck_task(folder, tid, truck, valid, kept, target, band, health=None, stream=None):
    """One truck's part of the fleet tables: its partitions that changed written to
    temporaries (:func:`haulcli.fleet.dataset.write_truck`), its logs' rows completed
    and its piece made (:func:`_truck_piece`; None where ``kept``: the cache's stands).
    ``stream`` reads its logs' cycles files (a dataset of the fleet's, read ahead);
    without one, a dataset of the truck's own. ``health`` is the truck's health file of
    the last run (:meth:`_Cache.health`): its logs' cycles as the piece needs them, read
    from it rather than from the partitions; written again with the new ones.

    Returns
    -------
    tuple
        The truck's entries, each entry's rows, its manifest, its piece, and the
        temporaries written with their targets (:meth:`OutputSet.detach`), for the set
        that renames the tables in.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    root = Path(folder) / FleetOutputs.CYCLES
    stream = stream or FleetCycles(truck)
    with OutputSet() as outputs:  # left without a commit: a failure removes its files
        fresh = stream.logs(truck)
        columns = None if kept else list(_TRUCK_COLUMNS)
        parts, sizes, manifest = dataset.write_truck(
            root, tid, truck, fresh, valid, outputs, columns, health
        )
        piece = None
        if kept:
            manifest["health"] = health and {"logs": health["logs"], "stamp": health["stamp"]}
        else:
            empty = cycle_schema().empty_table().select(list(_TRUCK_COLUMNS))
            table = pa.concat_tables(parts or [empty]).combine_chunks()
            piece = _truck_piece(tid, truck, table, sizes, target, band)
            path = Path(folder) / CACHE_FOLDER / HEALTH_FOLDER / _health_file(tid)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = outputs.path(path)
            pq.write_table(table, tmp, compression="snappy")
            logs = [[e["key"], n] for e, n in zip(truck, sizes, strict=True)]
            manifest["health"] = {"logs": logs, "temporary": str(tmp)}
        return truck, sizes, manifest, piece, outputs.detach()


def _truck_piece(tid: str, truck: list[dict], table, sizes: list[int], target, band) -> dict:
    """One truck's rows of the tables from its cycles (``table``: the columns of
    :data:`_TRUCK_COLUMNS`, each entry's ``sizes`` rows in turn); its logs' rows
    completed with their overlaps and loads."""
    import pyarrow.compute as pc

    analyzed = sum(entry["row"]["status"] == "ok" for entry in truck)
    if not analyzed:  # a failed log is no truck: listed in logs.csv alone
        return {"policy": None, "struts": [], "damage": [], "loads": []}
    seen = _overlaps(truck, table, sizes)
    counted = pc.and_(_counted(table), seen)
    payload = _floats(table.column("payload_t"))
    onboard = _floats(table.column("onboard_payload_t"))
    flags = np.asarray(counted.to_numpy(zero_copy_only=False), bool)
    first = 0
    for entry, size in zip(truck, sizes, strict=True):
        at = slice(first, first + size)
        _add_loads(entry, payload[at][flags[at]], onboard[at][flags[at]])
        first += size
    loads = table.column("payload_t").filter(counted).to_pylist()
    return {
        "policy": _policy_row("truck", tid, analyzed, table.num_rows, loads, target),
        "struts": _strut_rows(tid, table.filter(seen), band),
        "damage": _damage_rows("truck", tid, [e["fatigue"] for e in truck]),
        "loads": loads,
    }


def _fleet_policies(pieces: dict, fleet: _Fleet, analyzed: int, cycles: int, target_t):
    """The rows of ``policy.csv``: each truck's, each model's (a fleet file), and the
    fleet's (the last, apart)."""
    policies = [p["policy"] for *_, p in pieces.values() if p["policy"] is not None]
    loads_of = {tid: p["loads"] for tid, (*_, p) in pieces.items() if p["policy"]}
    target_of = fleet.target_of
    if fleet.by_model:  # a fleet file: the policy of each model's trucks too
        for model in sorted({fleet.model_of[t] for t in loads_of}):
            tids = [t for t in loads_of if fleet.model_of[t] == model]
            row = _mixed_policy_row(
                "model",
                model,
                sum(p["logs"] for p in policies if p["truck_id"] in tids),
                sum(p["cycles"] for p in policies if p["truck_id"] in tids),
                [(x, target_of[t]) for t in tids for x in loads_of[t]],
                {target_of[t] for t in tids},
            )
            policies.append(row)
    if len(set(target_of.values())) > 1:
        fleet_policy = _mixed_policy_row(
            "fleet",
            None,
            analyzed,
            cycles,
            [(x, target_of[t]) for t in loads_of for x in loads_of[t]],
            set(target_of.values()),
        )
    else:
        every = [x for t in loads_of for x in loads_of[t]]
        fleet_policy = _policy_row("fleet", None, analyzed, cycles, every, target_t)
    return policies, fleet_policy


def _logs_csv(pieces: dict) -> str:
    """``logs.csv``'s text: each log's line as the last run wrote it where its row is the
    same (:meth:`_Cache.entry` keeps both), else written now; each entry keeps its line
    for the cache. Writing a row's numbers is the costly part of a year's 36,500 rows."""
    header = rows_csv([], LOG_COLUMNS)
    lines = [header]
    for _, truck, *_ in pieces.values():
        for entry in truck:
            row, line = entry.get("written") or (None, None)
            if line is None or row != entry["row"]:
                line = rows_csv([entry["row"]], LOG_COLUMNS)[len(header) :]
            entry["line"] = line
            lines.append(line)
    return "".join(lines)


def _write_tables(folder, found, pieces, fleet, record, target_t, outputs) -> dict:
    """``logs.csv``, ``policy.csv``, ``struts.csv``, ``damage.parquet`` and
    ``summary.json`` into ``outputs`` from the trucks' pieces; what :func:`write_fleet`
    returns, and ``written`` (the temporaries by table)."""
    cycles = sum(sum(sizes) for _, _, sizes, _, _ in pieces.values())
    logs = [entry["row"] for _, truck, *_ in pieces.values() for entry in truck]
    struts = [row for *_, piece in pieces.values() for row in piece["struts"]]
    damage = [row for *_, piece in pieces.values() for row in piece["damage"]]
    analyzed = sum(entry["row"]["status"] == "ok" for entry in found)
    policies, fleet_policy = _fleet_policies(pieces, fleet, analyzed, cycles, target_t)
    damage += _damage_rows("fleet", None, [e["fatigue"] for e in found])
    summary = _fleet_summary(logs, cycles, policies, fleet_policy, struts, record)
    summary = _with_fatigue(summary, found, damage)
    written = {FleetOutputs.DAMAGE: outputs.path(folder / FleetOutputs.DAMAGE)}
    _write_damage(written[FleetOutputs.DAMAGE], damage)
    for name, text in (
        (FleetOutputs.LOGS, _logs_csv(pieces)),
        (FleetOutputs.POLICY, rows_csv([*policies, fleet_policy], POLICY_COLUMNS)),
        (FleetOutputs.STRUTS, rows_csv(struts, STRUT_COLUMNS)),
        (FleetOutputs.SUMMARY, dumps_json(summary)),
    ):
        written[name] = outputs.path(folder / name)
        written[name].write_text(text, encoding="utf-8")
    root = folder / FleetOutputs.CYCLES
    wanted = {tid: set(manifest["parts"]) for tid, (_, _, _, manifest, _) in pieces.items()}
    for tid, months in dataset.existing(root).items():  # trucks or months gone, strays
        for month in months - wanted.get(tid, set()):
            outputs.remove(dataset.part_path(root, tid, month))
    tables = {"summary": summary, "policy": [*policies, fleet_policy], "struts": struts}
    return tables | {"written": written}


def _overlaps(truck: list[dict], table, sizes: list[int]):
    """Exports of one truck that overlap in time (two exports of one period, or of
    periods that overlap): each log's ``overlap_s`` and ``overlaps`` (the earlier log it
    overlaps) in its row, and which of the truck's cycles are first seen (a flag a
    cycle of ``table``): a cycle that starts before an earlier log of the truck ended
    is counted there, so the loads and the strut trends count the overlap once.

    Logs are in time order (by first second); logs timed in seconds from their start
    cannot be placed against each other and never overlap.
    """
    import datetime as dt

    import pyarrow as pa
    import pyarrow.compute as pc

    def when(text):
        if not isinstance(text, str) or "T" not in text:
            return None
        return dt.datetime.fromisoformat(text.replace("Z", "+00:00"))

    seen, at = [], 0
    ended, ended_text, by = None, None, None  # the latest end of the earlier logs, whose
    for entry, size in zip(truck, sizes, strict=True):
        row = entry["row"]
        first, last = when(row.get("first")), when(row.get("last"))
        part = table.slice(at, size)
        at += size
        fresh = pa.array(np.ones(size, bool))
        if first is not None and ended is not None and first <= ended:
            row["overlap_s"] = (min(last, ended) - first).total_seconds() + 1
            row["overlaps"] = by
            start = part.column("start").combine_chunks()
            fresh = pc.invert(pc.less_equal(start, ended_text)).fill_null(True)
        seen.append(fresh)
        if last is not None and (ended is None or last > ended):
            ended, ended_text, by = last, row.get("last"), row["log"]
    return pa.concat_arrays(seen) if seen else pa.array([], pa.bool_())


def _first(result: LogResult) -> str:
    first = result.first
    return first if isinstance(first, str) else ""


def _entry(tid: str, log: str, result: LogResult, job: Job) -> dict:
    """One log for the fleet tables, its summary read once and let go: ``log``,
    ``truck_id``, ``row`` (its row of ``logs.csv`` but the loads, :func:`_add_loads`),
    ``section`` (whether its summary has a cycles section), ``count`` and ``kind`` (its
    cycles, their time kind) and ``cycles`` (its outputs, where the summary says it was
    analyzed and found some; else None)."""
    summary = None
    if result.status == "failed":  # beside a last good set kept as it was, its own record
        summary = read_summary(job.outputs.failed) if job.outputs.failed.is_file() else None
    if result.status in ("ok", "failed", "skipped") and summary is None:
        summary = read_summary(job.outputs.summary)
    ok = summary is not None and (summary.get("quality") or {}).get("status") == "ok"
    section = (summary or {}).get("cycles")
    count = (section or {}).get("count") or 0
    return {
        "log": log,
        "truck_id": tid,
        "row": _log_row(log, tid, result, summary),
        "section": section is not None,
        "count": count,
        "kind": ((summary or {}).get("input") or {}).get("time") or "timestamp",
        "cycles": job.outputs if ok and count else None,
        "fatigue": (summary or {}).get("fatigue") if ok else None,
    }


def _floats(column) -> np.ndarray:
    """A float column as numpy (null as NaN)."""
    return np.asarray(column.to_numpy(), float)


def _add_loads(entry: dict, payload: np.ndarray, onboard: np.ndarray) -> None:
    """Complete a log's row of ``logs.csv`` with its loads: the strut and on-board
    payloads of its cycles counted (:func:`_counted` and first seen, in order)."""
    loads = payload.tolist()  # finite, by counted
    onboard = onboard[np.isfinite(onboard)].tolist()
    entry["row"] |= {
        "loads": len(loads) if entry["section"] else None,
        "total_payload_t": float(sum(loads)) if loads else None,  # summed in order, as _total
        "mean_payload_t": float(np.mean(loads)) if loads else None,
        "total_onboard_payload_t": float(sum(onboard)) if onboard else None,
    }


def _log_row(log: str, tid: str, result: LogResult, summary: dict | None) -> dict:
    """The log's row of ``logs.csv`` from its result and summary; its loads are
    :func:`_add_loads`'s (None until then)."""
    summary = summary or {}
    info, quality = summary.get("input") or {}, summary.get("quality") or {}
    positions = summary.get("positions") or {}
    cycle_section = summary.get("cycles") or {}
    calibration = cycle_section.get("payload_calibration") or {}
    status = quality.get("status") or result.status
    message = result.message if status == "error" else None
    if status == "failed":
        message = first_error(summary) or result.reason
    dropped = quality.get("dropped_samples")
    return {
        "log": log,
        "truck_id": tid,
        "status": status,
        "message": message,
        "format": info.get("format"),
        "layout": info.get("layout"),
        "first": info.get("first"),
        "last": info.get("last"),
        "overlap_s": None,
        "overlaps": None,
        "seconds": quality.get("seconds"),
        "gaps": quality.get("gaps"),
        "missing_seconds": quality.get("missing_seconds"),
        "dropped_samples": sum(dropped.values()) if dropped else None,
        "errors": quality.get("errors"),
        "warnings": quality.get("warnings"),
        "cycles": cycle_section.get("count"),
        "loads": None,
        "total_payload_t": None,
        "mean_payload_t": None,
        "total_onboard_payload_t": None,
        "policy": (cycle_section.get("policy") or {}).get("verdict"),
        "payload_calibration": calibration.get("factor"),
        "payload_calibration_source": calibration.get("source"),
        **{
            f"bottoming_events_{p}": positions.get(p, {}).get("bottoming_events") for p in POSITIONS
        },
        **{
            f"bottoming_seconds_{p}": positions.get(p, {}).get("bottoming_seconds")
            for p in POSITIONS
        },
        "content_hash": info.get("content_hash"),
    }


# -- fatigue: damage per truck and series ---------------------------------------------------


def _damage_rows(scope: str, tid, blocks: list) -> list[dict]:
    """Rows of ``damage.parquet`` for one truck (or the fleet): per load series, the
    logs' ``fatigue`` blocks (None: a log without one) added up. Damage, moments,
    seconds, cycles, tonnes and km add; the equivalent range is made from the summed
    moments and seconds, ``(Σ moment / Σ seconds)^(1/m)``, so it is the truck's exact
    one. Logs on another S-N curve than the first log's are left out."""
    from haulcli.contract import FATIGUE_SERIES

    blocks = [b for b in blocks if b]
    if not blocks:
        return []
    curve = blocks[0]["curve"]
    blocks = [b for b in blocks if b["curve"] == curve]
    m = float(curve["exponent"])
    tonnes = _total(b.get("tonnes") for b in blocks)
    km = _total(b.get("km") for b in blocks)
    rows = []
    for name in FATIGUE_SERIES:
        each = [b["series"][name] for b in blocks if name in (b.get("series") or {})]
        seconds = sum(e.get("seconds") or 0 for e in each)
        moment = float(sum(e.get("moment") or 0.0 for e in each))
        total = _total(e.get("damage") for e in each)
        largest = [e["largest_range_kn"] for e in each if finite_number(e.get("largest_range_kn"))]
        rows.append(
            {
                "scope": scope,
                "truck_id": tid,
                "series": name,
                "label": blocks[0]["label"],
                "logs": len(blocks),
                "seconds": seconds,
                "cycles": float(sum(e.get("cycles") or 0.0 for e in each)),
                "largest_range_kn": max(largest) if largest else None,
                "damage": total,
                "moment": moment,
                "equivalent_range_kn": (moment / seconds) ** (1.0 / m) if seconds else None,
                "tonnes": tonnes,
                "km": km,
                "damage_per_t": total / tonnes if total is not None and tonnes else None,
                "damage_per_km": total / km if total is not None and km else None,
            }
        )
    return rows


def _write_damage(path: Path, rows: list[dict]) -> None:
    """``fleet/damage.parquet`` from its rows (:data:`DAMAGE_COLUMNS`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    kinds = {"scope": pa.string(), "truck_id": pa.string(), "series": pa.string(),
             "label": pa.string(), "logs": pa.int64(), "seconds": pa.int64()}  # fmt: skip
    schema = pa.schema([(c, kinds.get(c, pa.float64())) for c in DAMAGE_COLUMNS])
    columns = {c: [row[c] for row in rows] for c in DAMAGE_COLUMNS}
    table = pa.table(columns, schema=schema)
    meta = {
        "haulcli.fleet_schema_version": str(FLEET_SCHEMA_VERSION),
        "haulcli.version": __version__,
    }
    pq.write_table(table.replace_schema_metadata(meta), path, compression="snappy")


def _with_fatigue(summary: dict, entries: list[dict], rows: list[dict]) -> dict:
    """The fleet summary with its ``fatigue`` key (before ``failures``): the S-N curve
    and its label (what every damage of the fleet tables is), and the fleet's damage
    per load series."""
    blocks = [e["fatigue"] for e in entries if e["fatigue"]]
    fleet = [r for r in rows if r["scope"] == "fleet"]
    block = None
    if blocks:
        block = {
            "label": blocks[0]["label"],
            "curve": blocks[0]["curve"],
            "logs": fleet[0]["logs"] if fleet else 0,
            "series": {
                r["series"]: {
                    k: r[k]
                    for k in ("damage", "equivalent_range_kn", "damage_per_t", "damage_per_km")
                }
                for r in fleet
            },
        }
    out = {}
    for key, value in summary.items():
        if key == "failures":
            out["fatigue"] = block
        out[key] = value
    return out


# -- the cache: the pieces of the last run's fleet tables -----------------------------------

#: A log's fields of ``logs.csv`` that depend on its truck's other logs (overlaps, loads).
_TRUCK_FIELDS = (
    "overlap_s",
    "overlaps",
    "loads",
    "total_payload_t",
    "mean_payload_t",
    "total_onboard_payload_t",
)


_stamp = dataset.stamp


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON")


def _dumps(data) -> str:
    """JSON that reads back as the same values: floats in full, NaN as ``NaN``."""
    return json.dumps(data, separators=(",", ":"), ensure_ascii=False, default=_plain)


def _digest(data) -> str:
    """A key: the digest of a JSON value."""
    text = json.dumps(data, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _log_key(tid: str, log: str, result: LogResult, job: Job) -> str:
    """The key of a log's piece of the fleet tables: what :func:`_entry` reads it from
    (its name and truck, what its result says and its summary and cycles files' stamps,
    not their paths: the same folder may be named otherwise from another folder, and a
    stamp names its file; analyzed now or up to date is all one, the summary says it)."""
    status, paths = result.status, job.outputs
    return _digest(
        [
            log,
            tid,
            "ok" if status == "skipped" else status,
            result.message if status == "error" else None,
            result.reason if status == "failed" else None,
            _stamp(paths.summary),
            _stamp(paths.failed),
            _stamp(paths.cycles_parquet),
            _stamp(paths.cycles),
        ]
    )


def _truck_file(tid: str) -> str:
    return hashlib.sha256(tid.encode()).hexdigest()[:16] + ".json"


def _health_file(tid: str) -> str:
    return hashlib.sha256(tid.encode()).hexdigest()[:16] + ".parquet"


class _Cache:
    """What the last run's fleet tables were made of, kept in ``<fleet>/cache/``:

    - ``fleet.json``: the key of the whole fleet, the stamps (:func:`_stamp`) of the
      tables written with it, each truck's key, each of its logs' key and where its
      cycles are in the truck's partitions of ``cycles.parquet/`` (month, first row, rows), each
      partition's logs (key and rows) and file stamp, and the rows :func:`write_fleet`
      returns;
    - ``trucks/<hash>.json``, one a truck: its key, its logs' entries (:func:`_entry`)
      with their rows as ``logs.csv`` has them, its rows of ``policy.csv``,
      ``struts.csv`` and ``damage.parquet`` and its loads.

    Every key is a digest of what its piece is made from: a log's, :func:`_log_key`; a
    truck's, its logs' keys in order and ``options`` (the versions of this cache, of the
    fleet tables, of the logs' outputs and of haulcli, the strut band and the target
    payload); the fleet's, the trucks' and the options the summary records. A piece
    whose key is not the one wanted now is not used, nor are a partition's rows unless it
    is the file written with ``fleet.json``; a cache that cannot be read is none, and the
    tables are made from the logs' outputs."""

    def __init__(self, folder: Path, options: list):
        self.fleet = Path(folder)
        self.folder = self.fleet / CACHE_FOLDER
        self.options = _digest(options)
        manifest = read_summary(self.folder / "fleet.json") or {}
        if manifest.get("version") != CACHE_VERSION or manifest.get("options") != self.options:
            manifest = {}
        self.manifest = manifest
        self._trucks: dict[str, dict | None] = {}
        self._parts = {t["truck_id"]: t for t in manifest.get("trucks") or []}

    def truck_key(self, tid: str, log_keys: list[str]) -> str:
        return _digest([self.options, tid, log_keys])

    def unchanged(self, fleet_key: str) -> dict | None:
        """What :func:`write_fleet` returns, when the fleet is the last run's (its key)
        and every table and partition is as written then; else None."""
        manifest = self.manifest
        if not manifest or manifest.get("fleet") != fleet_key:
            return None
        tables = manifest.get("tables") or {}
        for name in FLEET_FILES:
            if name == FleetOutputs.CYCLES:
                continue
            if tables.get(name) is None or tables[name] != _stamp(self.fleet / name):
                return None
        root = self.fleet / FleetOutputs.CYCLES
        on_disk = dataset.existing(root)
        for tid, truck in self._parts.items():
            valid = dataset.valid_parts(root, tid, truck)
            if len(valid) != len(truck.get("parts") or {}) or on_disk.pop(tid, set()) != set(valid):
                return None
        summary = read_summary(self.fleet / FleetOutputs.SUMMARY)
        if summary is None or on_disk:  # a partition of a truck gone: written again
            return None
        return {"summary": summary, "policy": manifest["policy"], "struts": manifest["struts"]}

    def truck(self, tid: str, key: str | None = None) -> dict | None:
        """A truck's piece of the last run (its file), if its key is ``key`` (any key
        without one: its logs' entries are each checked by their own)."""
        if tid not in self._trucks:
            piece = (
                read_summary(self.folder / "trucks" / _truck_file(tid)) if self.manifest else None
            )
            mine = {"version": CACHE_VERSION, "options": self.options, "truck_id": tid}
            if piece is not None and any(piece.get(k) != v for k, v in mine.items()):
                piece = None
            self._trucks[tid] = piece
        piece = self._trucks[tid]
        if piece is None or (key is not None and piece.get("key") != key):
            return None
        return piece

    def health(self, tid: str) -> dict | None:
        """The truck's health file as the last run wrote it (its path, its logs' keys
        and rows in order, its stamp), if it is still that file; else None."""
        health = (self._parts.get(tid) or {}).get("health")
        if not isinstance(health, dict):
            return None
        path = self.folder / HEALTH_FOLDER / _health_file(tid)
        if health.get("stamp") is None or health["stamp"] != _stamp(path):
            return None
        return {"path": str(path), "logs": health["logs"], "stamp": health["stamp"]}

    def parts(self, tid: str) -> dict | None:
        """The truck's partitions as the last run wrote them: ``logs`` (each log's
        pieces by key) and ``parts`` (each month's logs and file stamp)."""
        return self._parts.get(tid)

    def entry(self, truck: dict | None, key: str, job: Job, final: bool) -> dict | None:
        """A log's entry (:func:`_entry`) as the last run made it, if its key is ``key``;
        its row as ``logs.csv`` had it if ``final`` (its truck is the same), else
        without the fields its truck's other logs give it (:data:`_TRUCK_FIELDS`)."""
        kept = ((truck or {}).get("logs") or {}).get(key)
        if kept is None:
            return None
        entry = dict(kept)
        entry["row"] = dict(kept["row"])
        entry["written"] = (kept["row"], entry.pop("line", None))  # logs.csv's line of it
        if not final:
            entry["row"] |= dict.fromkeys(_TRUCK_FIELDS)
        entry["cycles"] = job.outputs if entry.pop("has_cycles") else None
        return entry

    def write(self, outputs, fleet_key, pieces: dict, kept: dict, written: dict, tables):
        """Add the cache of these tables to ``outputs`` (committed with them): the file
        of every truck that changed, ``fleet.json`` with the stamps of the tables and
        partitions ``written`` (temporaries: renaming keeps a file's stamp), the files of
        trucks gone removed."""
        folder = self.folder / "trucks"
        folder.mkdir(parents=True, exist_ok=True)
        trucks, names = [], set()
        for tid, (key, truck, _sizes, manifest, piece) in pieces.items():
            names.add(_truck_file(tid))
            parts = {}
            for month, part in manifest["parts"].items():
                at = part.get("stamp") or _stamp(Path(part["temporary"]))
                parts[month] = {"logs": part["logs"], "stamp": at}
            health = manifest.get("health")
            if health is not None and "temporary" in health:
                health = {"logs": health["logs"], "stamp": _stamp(Path(health["temporary"]))}
            trucks.append(
                {"truck_id": tid, "key": key, "logs": manifest["logs"], "parts": parts}
                | {"health": health}
            )
            if tid in kept:  # its file is the one read
                continue
            entries = {e["key"]: _kept_entry(e) for e in truck}
            data = {"version": CACHE_VERSION, "options": self.options, "truck_id": tid}
            data |= {"key": key, "logs": entries}
            path = outputs.path(folder / _truck_file(tid))
            path.write_text(_dumps(data | piece), encoding="utf-8")
        for old in folder.glob("*.json"):
            if old.name not in names:
                outputs.remove(old)
        health = {_health_file(tid) for tid in pieces}
        for old in (self.folder / HEALTH_FOLDER).glob("*.parquet"):  # trucks gone
            if old.name not in health:
                outputs.remove(old)
        manifest = {
            "version": CACHE_VERSION,
            "options": self.options,
            "fleet": fleet_key,
            "tables": {name: _stamp(path) for name, path in written.items()},
            "trucks": trucks,
            "policy": tables["policy"],
            "struts": tables["struts"],
        }
        outputs.path(self.folder / "fleet.json").write_text(_dumps(manifest), encoding="utf-8")


def _kept_entry(entry: dict) -> dict:
    """An entry as the cache keeps it: its outputs' paths are the job's."""
    kept = {k: v for k, v in entry.items() if k not in ("cycles", "key", "at", "written")}
    return kept | {"has_cycles": entry["cycles"] is not None}


# -- a truck's cycles, read from its logs' cycles files -------------------------------------


class FleetCycles:
    """Every log's ``<stem>.cycles.parquet`` of a fleet, read a file at a time in its time
    kind's schema (:class:`_Stream`) and handed out a truck at a time, so the memory
    needed is one truck's new cycles, whatever the fleet.

    Parameters
    ----------
    entries : list of dict
        Every log of the fleet (:func:`_entry`), in the fleet's order; their cycles are
        asked for (:meth:`logs`) in that order. An entry with an ``at`` (its cycles'
        place in the last run's partitions, :func:`haulcli.fleet.dataset.located`) is
        not read: its cycles are there, keyed already.
    """

    def __init__(self, entries: list[dict]):
        files: dict[str, list[str]] = {}
        for entry in entries:
            if entry.get("at") is not None:
                continue
            if entry["cycles"] is not None and entry["cycles"].cycles_parquet.is_file():
                files.setdefault(entry["kind"], []).append(str(entry["cycles"].cycles_parquet))
        self._streams = {kind: _Stream(paths, kind) for kind, paths in files.items()}

    def logs(self, entries: list[dict]) -> dict:
        """The cycles of one truck's logs (its :func:`_entry`, in the fleet's order) that
        are not in the last run's partitions, by their ``key``.

        A log without a ``<stem>.cycles.parquet`` (an earlier haulcli's outputs) gives its
        rows from its cycles CSV (:func:`haulcli.io.cycle_file.cycle_rows`).

        Returns
        -------
        dict
            An Arrow table of :func:`cycle_schema` a log: its rows in the log's order,
            keyed by log, truck and date (the start's, for timestamped logs), the times
            as text as ``<stem>.cycles.csv`` writes them.
        """
        found = {}
        for entry in entries:
            paths, kind = entry["cycles"], entry["kind"]
            if paths is None or entry.get("at") is not None:
                continue
            if kind in self._streams and paths.cycles_parquet.is_file():
                table = self._streams[kind].take(str(paths.cycles_parquet))
            else:
                rows = cycle_rows({"cycles": {"count": entry["count"]}}, paths)
                table = _rows_table(rows)
            logs = [(entry["log"], table.num_rows)]
            found[entry["key"]] = _keyed(table, logs, entry["truck_id"], kind == "timestamp")
        return found


class _Stream:
    """The cycles files of one time kind, each read whole when it is taken (:meth:`take`),
    in its kind's schema. Not one Arrow dataset of them all, scanned ahead: a dataset's
    scan keeps some 0.2 MB a small file that it never gives back, even once the dataset is
    gone (measured: 215 MB after 1,000 day logs' cycles files; 1.3 GB for a fleet of
    6,000 logs), where reading each file alone takes as long and keeps nothing."""

    def __init__(self, files: list[str], kind: str):
        self.schema = contract.cycles_schema(kind)
        self._files = set(files)

    def take(self, path: str):
        """The cycles of the file at ``path`` (one of the files) as a table."""
        import pyarrow.parquet as pq

        if path not in self._files:
            raise KeyError(path)
        return pq.read_table(path, schema=self.schema)


def _keyed(table, logs: list[tuple[str, int]], tid: str, timed: bool):
    """Logs' cycles one after another (:func:`contract.cycles_schema` of one time kind, or
    the fleet's types already, :func:`_rows_table`) with the fleet's keys in front and its
    types (:func:`cycle_schema`): the times as text; ``logs`` names the log and the number
    of rows of each in turn, ``tid`` their truck, ``timed`` whether they are timestamped
    (their date is the start's)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from haulcli.io.writers import float_strings

    columns = {}
    for name in ("start", "end"):
        column = table.column(name)
        if pa.types.is_timestamp(column.type):
            column = contract.format_times(column, "timestamp")
        elif pa.types.is_floating(column.type):  # seconds as read, as str() writes them
            column = float_strings(column)
        columns[name] = column
    n = table.num_rows
    names = pa.array([name for name, _ in logs], pa.string())
    at = np.repeat(np.arange(len(logs)), [size for _, size in logs])
    columns["log"] = names.take(pa.array(at))
    columns["truck_id"] = pa.array([tid] * n, pa.string())
    start = columns["start"]
    columns["date"] = pc.utf8_slice_codeunits(start, 0, 10) if timed else pa.nulls(n, pa.string())
    arrays = []
    for field in cycle_schema():
        value = columns[field.name] if field.name in columns else table.column(field.name)
        arrays.append(value if value.type == field.type else pc.cast(value, field.type))
    return pa.Table.from_arrays(arrays, schema=cycle_schema())


def _rows_table(rows: list[dict]):
    """Cycle rows as dicts (read from a cycles CSV) as a table of the fleet's types but
    the keys (:func:`cycle_schema`); text cells that are not text written as JSON."""
    import pyarrow as pa

    schema = cycle_schema()
    columns = []
    for field in schema:
        if field.name in CYCLE_KEYS:
            values = [None] * len(rows)
        else:
            values = [row.get(field.name) for row in rows]
        if pa.types.is_string(field.type):
            values = [v if v is None or isinstance(v, str) else json.dumps(v) for v in values]
        columns.append(pa.array(values, type=field.type))
    return pa.Table.from_arrays(columns, schema=schema)


def _counted(table):
    """Which cycles are loads :func:`pipeline.policy.counted_rows` counts (their loading
    in the log, and a finite strut payload): a boolean array."""
    import pyarrow.compute as pc

    payload = table.column("payload_t")
    finite = pc.and_(pc.is_finite(payload), pc.is_valid(payload))
    counted = pc.and_(pc.greater(table.column("loading_s"), 0), finite).fill_null(False)
    if "load_flags" not in table.column_names:  # a fleet table written before the flags
        return counted
    face = pc.match_substring(table.column("load_flags"), "face_dump").fill_null(False)
    return pc.and_(counted, pc.invert(face))


def _policy_row(scope: str, tid, logs: int, cycles: int, loads: list, target) -> dict:
    from haulcli.pipeline import policy

    verdict = policy.payload_policy(loads, target)
    return {
        "scope": scope,
        "truck_id": tid,
        "logs": logs,
        "cycles": cycles,
        **{k: verdict[k] for k in POLICY_COLUMNS[4:-1]},
        "failed": ";".join(verdict["failed"]),
    }


def _mixed_policy_row(scope: str, name, logs: int, cycles: int, loads: list, targets: set) -> dict:
    """The 10/10/20 policy over loads each with its own truck's target (``loads``:
    (payload, target) pairs; ``targets`` the trucks'): as :func:`_policy_row` where the
    targets agree; else each load as a share of its target, the mean as a percentage
    (``target_t`` blank)."""
    if len(targets) == 1:
        return _policy_row(scope, name, logs, cycles, [x for x, _ in loads], next(iter(targets)))
    from haulcli.pipeline import policy

    share = [100.0 * x / t for x, t in loads if policy.finite_number(x) and t]
    verdict = policy.payload_policy(share, 100.0)
    weights = [x for x, _ in loads if policy.finite_number(x)]
    return {
        "scope": scope,
        "truck_id": name,
        "logs": logs,
        "cycles": cycles,
        **{k: verdict[k] for k in POLICY_COLUMNS[4:-1]},
        "target_t": None,
        "mean_t": float(np.mean(weights)) if weights else None,
        "failed": ";".join(verdict["failed"]),
    }


def _slope(x: np.ndarray, y: np.ndarray) -> float | None:
    """Least-squares slope of y over x (None with fewer than two distinct x)."""
    if len(x) < 2 or np.ptp(x) == 0:
        return None
    dx = x - x.mean()
    return float((dx * (y - y.mean())).sum() / (dx * dx).sum())


def _days(table, have: np.ndarray) -> np.ndarray | None:
    """The start times of the cycles ``have`` (indices into a truck's ``table``) as days
    since the first of them (None unless all are timestamps: their ``date`` set)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if not len(have):
        return None
    picked = pa.array(have)
    if table.column("date").take(picked).null_count:
        return None
    text = pc.utf8_rtrim(table.column("start").take(picked), "Z")
    stamps = pc.cast(text, pa.timestamp("ms")).cast(pa.int64()).to_numpy(zero_copy_only=False)
    return (stamps - stamps[0]).astype(float) / 86_400_000.0


def _strut_rows(tid: str, table, band: float) -> list[dict]:
    """Strut health and the empty-stroke trend per position over a truck's ``table`` of
    cycles (:func:`truck_cycles`, in time order), vectorised
    (:func:`pipeline.policy.strut_health_columns`)."""
    from haulcli.pipeline import policy

    columns = {
        c: table.column(c).to_numpy(zero_copy_only=False).astype(float)
        for c in policy.HEALTH_COLUMNS
    }
    health = policy.strut_health_columns(columns, table.column("cycle").to_pylist(), band)
    out = []
    for p in POSITIONS:
        h = health[p]
        stroke = columns[f"empty_stroke_m_{p}"]
        have = np.flatnonzero(np.isfinite(stroke))
        strokes = stroke[have]
        days = _days(table, have)
        out.append(
            {
                "truck_id": tid,
                "position": p,
                **{k: h[k] for k in STRUT_COLUMNS[2:10]},
                "empty_stroke_cycles": len(have),
                "first_empty_stroke_m": float(strokes[0]) if len(have) else None,
                "last_empty_stroke_m": float(strokes[-1]) if len(have) else None,
                "empty_stroke_change_m": float(strokes[-1] - strokes[0]) if len(have) else None,
                "empty_stroke_trend_m_per_cycle": _slope(
                    np.arange(len(have), dtype=float), strokes
                ),
                "empty_stroke_trend_m_per_day": (
                    _slope(days, strokes) if days is not None else None
                ),
            }
        )
    return out


def _fleet_summary(logs, cycles, policies, fleet_policy, struts, record) -> dict:
    status = [row["status"] for row in logs]
    failures = [
        {
            "log": row["log"],
            "truck_id": row["truck_id"],
            "status": row["status"],
            "message": row["message"],
        }
        for row in logs
        if row["status"] != "ok"
    ]
    return {
        "fleet_schema_version": FLEET_SCHEMA_VERSION,
        "haulcli_version": __version__,
        "options": record,
        "logs": {
            "total": len(logs),
            "ok": status.count("ok"),
            "failed": status.count("failed"),
            "error": status.count("error"),
        },
        "trucks": len(policies),
        "seconds": sum(row["seconds"] or 0 for row in logs if row["status"] == "ok"),
        "missing_seconds": sum(
            row["missing_seconds"] or 0 for row in logs if row["status"] == "ok"
        ),
        "cycles": cycles,
        "loads": fleet_policy["loads"],
        "total_payload_t": _total(row["total_payload_t"] for row in logs),
        "policy": {k: fleet_policy[k] for k in POLICY_COLUMNS[4:-1]}
        | {"failed": [c for c in fleet_policy["failed"].split(";") if c]},
        "trucks_failing_policy": [row["truck_id"] for row in policies if row["verdict"] == "fail"],
        "struts_flagged": [
            {"truck_id": row["truck_id"], "position": row["position"], "state": row["state"]}
            for row in struts
            if row["state"] not in (None, "ok")
        ],
        "overlaps": [
            {
                "log": row["log"],
                "truck_id": row["truck_id"],
                "overlaps": row["overlaps"],
                "overlap_s": row["overlap_s"],
            }
            for row in logs
            if row["overlaps"] is not None
        ],  # fmt: skip
        "failures": failures,
        "tables": list(FLEET_FILES),
    }


#: Cycle columns of whole numbers (the rest are floats unless text or ``partial``).
_INT_CYCLE_COLUMNS = {
    "cycle",
    "passes",
    "log_cycle",
    *(f"{state}_s" for state in contract.CYCLE_STATES),
    *(f"bottoming_s_{p}" for p in POSITIONS),
}


def cycle_schema():
    """The Arrow schema of ``fleet/cycles.parquet``: the keys, then the contract's cycle
    columns (text, the ``partial`` flag, whole numbers and floats)."""
    import pyarrow as pa

    def kind(name: str):
        if name in CYCLE_KEYS or name in _TEXT_CYCLE_COLUMNS:
            return pa.string()
        if name == "partial":
            return pa.bool_()
        return pa.int64() if name in _INT_CYCLE_COLUMNS else pa.float64()

    names = dict.fromkeys([*CYCLE_KEYS, *contract.CYCLE_COLUMNS])
    return pa.schema([(name, kind(name)) for name in names])


def log_seconds(results: Iterable[LogResult], statuses=("ok",)) -> int:
    """Log-seconds of the results with these statuses (``ok``: analyzed now)."""
    return sum(r.seconds or 0 for r in results if r.status in statuses)
