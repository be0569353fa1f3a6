"""The logs the data stopped, remembered between batches into one folder, so that a
re-run does not analyze again a log whose bytes, haulcli version and options are those
that failed (the same bytes give the same problems): ``<out>/fleet/cache/failed.json``,
written with the fleet tables (:func:`write`), read when the batch is planned
(:func:`load`).

A failed log's own record (its ``<stem>.summary.json``, or ``<stem>.failed.json`` beside
a last good set) has no parameters: the data stopped it before they were settled. This
file keeps what the log was tried with: the input's content hash (as the record has it),
and a digest of the job's parameters (the haulcli version among them) and read options;
the whole file is under the haulcli version that wrote it, and none of it is used by
another. ``batch --retry-failed`` tries every such log again."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from haulcli._version import __version__
from haulcli.fleet.worker import Job, LogResult, read_summary
from haulcli.fleet.worker import failed_memo as memo

#: The file below the fleet's cache folder.
FAILED_FILE = "failed.json"
#: Bumped whenever what the file keeps changes.
FAILED_VERSION = 1


def load(cache: Path) -> dict[str, dict]:
    """The logs remembered by the last batch (``cache``: ``<out>/fleet/cache``), by log,
    each with its ``content_hash`` and ``options``
    (:func:`~haulcli.fleet.worker.failed_memo`); none when the file is
    missing, unreadable, or of another haulcli."""
    data = read_summary(Path(cache) / FAILED_FILE) or {}
    if data.get("version") != FAILED_VERSION or data.get("haulcli_version") != __version__:
        return {}
    logs = data.get("logs")
    return logs if isinstance(logs, dict) else {}


def remembered(job: Job, logs: dict[str, dict]) -> dict | None:
    """The memo of ``job``'s log with its input's hash (as :attr:`Job.failed` holds it),
    if the last batch remembers it failed."""
    found = logs.get(job.log)
    if not isinstance(found, dict) or found.get("options") != memo(job)["options"]:
        return None
    return {"options": found["options"], "content_hash": found.get("content_hash")}


def marked(jobs: list[Job], logs: dict[str, dict]) -> list[Job]:
    """``jobs``, each whose log the data stopped last time given that failure
    (:attr:`Job.failed`)."""
    if not logs:
        return jobs
    return [dataclasses.replace(job, failed=remembered(job, logs)) for job in jobs]


def entries(results: list[LogResult], jobs: list[Job]) -> dict[str, dict]:
    """The failed logs of a run to remember: each with its record's content hash."""
    logs = {}
    for result, job in zip(results, jobs, strict=True):
        if result.status != "failed":
            continue
        paths = job.outputs
        summary = read_summary(paths.failed) if paths.failed.is_file() else None
        summary = summary or read_summary(paths.summary) or {}
        hashed = (summary.get("input") or {}).get("content_hash")
        if hashed is not None:
            logs[job.log] = memo(job) | {"content_hash": hashed}
    return logs


def text(results: list[LogResult], jobs: list[Job]) -> str:
    """``failed.json``'s text for a run's results."""
    data = {
        "version": FAILED_VERSION,
        "haulcli_version": __version__,
        "logs": dict(sorted(entries(results, jobs).items())),
    }
    return json.dumps(data, indent=1, sort_keys=False) + "\n"
