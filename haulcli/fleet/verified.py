"""The logs the last batch into a folder found up to date or analyzed, remembered with
the stamps (inode, size, modification time in ns) their input and every output had then:
``<out>/fleet/cache/verified.json``, written with the fleet tables (:func:`text`), read
when the batch is planned (:func:`load`).

A log whose input, summary and every output recorded in its summary have the stamps
remembered, under the same options (a digest of the job's parameters, the haulcli
version among them, its read options and grading, the per-second format and the truck id
pattern), is up to date without its summary read or any of its bytes hashed
(:func:`result`): nothing it is made of was written since (every output haulcli writes
is written to a temporary and renamed in, so a file written again has another inode and
modification time; an input copied over or edited has another modification time). A
year of 36,500 day logs is then checked with some 300,000 ``stat`` calls, not 85 GB
hashed. A log whose stamps differ is checked in full
(:func:`~haulcli.fleet.worker.up_to_date`: its bytes hashed), and remembered again with
its new stamps. ``batch --force`` analyzes every log; without the file every log is
checked in full. The whole file is under the haulcli version that wrote it."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

from haulcli import contract
from haulcli._version import __version__
from haulcli.fleet.worker import Job, LogResult, read_summary, skipped

#: The file below the fleet's cache folder.
VERIFIED_FILE = "verified.json"
#: Bumped whenever what the file keeps changes.
VERIFIED_VERSION = 1

#: The logs found up to date by their stamps in this process (:func:`result`), by their
#: input and folder: their entries stand as remembered (:func:`entries`), not stamped again.
_FOUND: dict[tuple[str, str], dict] = {}


def load(cache: Path) -> dict[str, dict]:
    """The logs remembered by the last batch (``cache``: ``<out>/fleet/cache``), by log;
    none when the file is missing, unreadable, or of another haulcli or schema."""
    data = read_summary(Path(cache) / VERIFIED_FILE) or {}
    if data.get("version") != VERIFIED_VERSION or data.get("haulcli_version") != __version__:
        return {}
    if data.get("schema_version") != contract.SCHEMA_VERSION:
        return {}
    logs = data.get("logs")
    return logs if isinstance(logs, dict) else {}


class OptionsDigest:
    """The digest of the options a job's outputs depend on, made once for the jobs that
    share them (a batch's jobs share their parameters, read and analysis options)."""

    def __init__(self):
        self._made: dict[tuple, tuple] = {}

    def __call__(self, job: Job) -> str:
        import hashlib

        from haulcli.fleet.worker import _graded_alike

        held = (job.parameters, job.read, job.options)
        key = (*map(id, held), job.seconds_format, job.truck_id_from, job.model)
        if key not in self._made:
            read = job.read.record()
            text = json.dumps(
                [
                    job.parameters,
                    _graded_alike(read),
                    read.get("strict"),
                    repr(job.options),
                    job.seconds_format,
                    job.truck_id_from,
                    job.model,
                ],
                sort_keys=True,
                default=str,
            )
            self._made[key] = (hashlib.sha256(text.encode()).hexdigest()[:32], held)
        return self._made[key][0]


def remembered(job: Job, logs: dict[str, dict], options: OptionsDigest) -> dict | None:
    """The entry of ``job``'s log (as :attr:`Job.verified` holds it), if the last batch
    remembers it under these options."""
    found = logs.get(job.log)
    if not isinstance(found, dict) or found.get("options") != options(job):
        return None
    if found.get("input") != job.path or found.get("folder") != job.folder:
        return None
    return found


def marked(jobs: list[Job], logs: dict[str, dict]) -> list[Job]:
    """``jobs``, each whose log the last batch remembers up to date given its entry
    (:attr:`Job.verified`)."""
    if not logs:
        return jobs
    digest = OptionsDigest()
    return [
        job if (entry := remembered(job, logs, digest)) is None
        else dataclasses.replace(job, verified=entry)
        for job in jobs
    ]  # fmt: skip


def one_machine(logs: dict[str, dict]):
    """Whether a file is one machine's log as the last batch found it (a log of it
    remembered under its own name, not ``<file>#<machine>``) and unchanged since (its
    stamp): a function of the file's path, for :func:`~haulcli.fleet.discovery.discover`."""
    stamps = {
        entry.get("input"): entry.get("stamp")
        for log, entry in logs.items()
        if "#" not in log and isinstance(entry, dict)
    }

    def known(path) -> bool:
        stamp = stamps.get(str(path))
        return stamp is not None and _stamp(str(path)) == stamp

    return known


def _stamp(path: str) -> list[int] | None:
    try:
        stat = os.stat(path)
    except OSError:
        return None
    return [stat.st_ino, stat.st_size, stat.st_mtime_ns]


def result(job: Job) -> LogResult | None:
    """The result of a log up to date by its stamps (:attr:`Job.verified`): its input,
    summary and outputs as they were when last verified; else None (checked in full).
    A log whose report is drawn (``--report``) is checked in full."""
    entry = job.verified
    if entry is None or job.report is not None or job.force:
        return None
    if job.read.positions is not None:  # the position file's hash is checked in full
        return None
    folder = job.folder
    stamps = entry.get("stamps") or {}
    if _stamp(job.path) != entry.get("stamp"):
        return None
    for name, stamp in stamps.items():
        if stamp is None or _stamp(os.path.join(folder, name)) != stamp:
            return None
    _FOUND[(job.path, job.folder)] = entry
    got = entry["result"]
    return LogResult(
        job.log,
        job.path,
        "skipped",
        seconds=got.get("seconds") or 0,
        truck_id=got.get("truck_id"),
        first=got.get("first"),
        warnings=got.get("warnings") or 0,
    )


def entries(results: list[LogResult], jobs: list[Job]) -> dict[str, dict]:
    """The logs of a run to remember: each log analyzed or up to date, with the stamps
    of its input, summary and the outputs its summary records. A log found up to date
    by its stamps keeps its entry; the others' summaries are read for their outputs."""
    logs = {}
    options = OptionsDigest()
    for result, job in zip(results, jobs, strict=True):
        if result.status not in ("ok", "skipped"):
            continue
        kept = _FOUND.pop((job.path, job.folder), None)
        if kept is not None and result.status == "skipped":
            logs[job.log] = kept
            continue
        paths = job.outputs
        summary = read_summary(paths.summary) or {}
        records = summary.get("outputs")
        if (summary.get("quality") or {}).get("status") != "ok" or not isinstance(records, dict):
            continue
        names = [paths.summary.name, *records]
        stamps = {name: _stamp(os.path.join(job.folder, name)) for name in names}
        if None in stamps.values():
            continue
        found = skipped(job, summary)  # what a full check finds of it next time
        logs[job.log] = {
            "options": options(job),
            "input": job.path,
            "folder": job.folder,
            "stamp": _stamp(job.path),
            "stamps": stamps,
            "result": {
                "seconds": found.seconds,
                "truck_id": found.truck_id,
                "first": found.first,
                "warnings": found.warnings,
            },
        }
    return logs


def text(results: list[LogResult], jobs: list[Job]) -> str:
    """``verified.json``'s text for a run's results."""
    data = {
        "version": VERIFIED_VERSION,
        "haulcli_version": __version__,
        "schema_version": contract.SCHEMA_VERSION,
        "logs": dict(sorted(entries(results, jobs).items())),
    }
    _FOUND.clear()  # the batch is written: what its checks found is of no later one
    return json.dumps(data, separators=(",", ":")) + "\n"
