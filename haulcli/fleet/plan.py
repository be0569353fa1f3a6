"""The batch as a whole: its logs found, their jobs, the run, and the fleet tables written
from the results (:class:`Batch`)."""

from __future__ import annotations

import dataclasses
import functools
import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from haulcli.contract import FleetOutputs
from haulcli.errors import UsageError
from haulcli.fleet import failed, verified
from haulcli.fleet.discovery import Found, discover
from haulcli.fleet.executors import Runner
from haulcli.fleet.tables import CACHE_FOLDER, write_fleet
from haulcli.fleet.worker import (
    Job,
    LogResult,
    Reporter,
    changed_read_options,
    parameters,
    read_summary,
    truck_id_pattern,
)
from haulcli.io.writers import dumps_json
from haulcli.profiles import Truck

if TYPE_CHECKING:  # the pipeline loads in the workers and when the logs are found
    from haulcli.jobs import ReadOptions
    from haulcli.pipeline import Options

# -- the batch: jobs in, fleet tables out --------------------------------------------------


@dataclass
class Batch:
    """One batch: the logs found, how to analyze them, and where.

    Build it with :meth:`plan`; :meth:`run` analyzes (or skips) every log and
    :meth:`write_fleet` writes the fleet tables from the logs' summaries.
    """

    out: Path
    found: list[Found]
    truck: Truck
    options: Options
    read: ReadOptions
    seconds_format: str = "none"
    force: bool = False
    truck_id_from: str | None = None
    notes: list[str] = dataclasses.field(default_factory=list)
    redo_reason: str | None = None
    retry_failed: bool = False
    """Analyze again the logs the data stopped last time, although nothing changed
    (``batch --retry-failed``; see :func:`~haulcli.fleet.worker.failed_before`)."""
    report: Reporter | None = None
    """Each log's report (figures, HTML, Markdown) drawn by the worker that analyzed it,
    or that found its report older than its outputs (``batch --report``)."""
    """Why every log is analyzed again although ``force`` was not given, if it is."""
    verified: dict | None = None
    """The logs the last batch into ``out`` found up to date or analyzed, with their
    files' stamps (:mod:`haulcli.fleet.verified`; None: not read yet)."""
    fleet: dict | None = None
    """A fleet file's trucks by truck id (:func:`~haulcli.fleet.trucks.read_fleet`):
    each log of one of them is analyzed with its profile, the others with ``truck``."""

    @classmethod
    def plan(
        cls,
        inputs: Iterable[str],
        out,
        truck: Truck,
        options: Options,
        read: ReadOptions,
        seconds_format: str = "none",
        force: bool = False,
        truck_id_from: str | None = None,
        fleet: str | None = None,
    ) -> Batch:
        """Find the logs and settle how each is analyzed (nothing is written); with
        ``fleet`` (a fleet file) each truck's logs with its profile."""
        if seconds_format not in ("parquet", "csv", "none"):
            raise UsageError(
                f"seconds {seconds_format!r}: expected parquet, csv or none", field="seconds"
            )
        pattern = truck_id_pattern(truck_id_from)
        skip = [read.positions] if read.positions is not None else []
        cache = FleetOutputs.below(Path(out)).folder / CACHE_FOLDER
        known = {} if force else verified.load(cache)  # the logs up to date last time
        found, notes = discover(inputs, out, read.machine, skip, verified.one_machine(known))
        batch = cls(Path(out), found, truck, options, read, seconds_format, force, pattern, notes)
        batch.verified = known
        if fleet is not None:
            from haulcli.fleet.trucks import read_fleet

            batch.fleet = read_fleet(fleet)
            missing = sorted({batch.truck_id(f) for f in found} - set(batch.fleet))
            for tid in missing:
                batch.notes.append(
                    f"truck {tid}: no row in the fleet file {Path(fleet).name}; its logs are "
                    f"analyzed with --truck {truck.name}"
                )
        last = read_summary(FleetOutputs(batch.fleet_folder).summary) or {}
        recorded = (last.get("options") or {}).get("read")
        changed = changed_read_options(recorded, read) if isinstance(recorded, dict) else []
        if changed and not force:  # each log's summary says so too (up_to_date)
            batch.redo_reason = (
                f"the read options ({', '.join(changed)}) differ from the last run into "
                "this folder: its logs are analyzed again"
            )
        return batch

    @property
    def fleet_folder(self) -> Path:
        return FleetOutputs.below(self.out).folder

    @functools.cached_property
    def parameters(self) -> dict:
        """The parameters every log's summary has when up to date (of ``truck``'s logs:
        a fleet file's truck has its own, :meth:`parameters_of`)."""
        return parameters(self.truck, self.options)

    def parameters_of(self, truck: Truck) -> dict:
        """The parameters an up-to-date summary of a log analyzed with ``truck`` has."""
        if truck is self.truck:
            return self.parameters
        made = self.__dict__.setdefault("_parameters_of", {})
        key = (truck.name, truck.target_payload_t, id(truck))
        if key not in made:
            made[key] = parameters(truck, self.options)
        return made[key]

    def truck_id(self, found: Found) -> str:
        """The truck id of a log found, from its machine or file name (as a fleet file
        names it)."""
        from haulcli.io.truck_id import file_truck_id

        return found.machine or file_truck_id(found.path, self.truck_id_from)

    def jobs(self) -> list[Job]:
        """One job per log, in the order found (a machine of a long export of several
        read with its ``--machine``); with a fleet file, each with its truck's profile."""
        jobs = []
        for f in self.found:
            truck, model = self.truck, None
            if self.fleet is not None and self.truck_id(f) in self.fleet:
                entry = self.fleet[self.truck_id(f)]
                truck, model = entry.truck, entry.model
            jobs.append(
                Job(
                    f.path,
                    f.log,
                    f.folder,
                    truck,
                    self.options,
                    dataclasses.replace(self.read, machine=f.machine) if f.machine else self.read,
                    self.seconds_format,
                    self.parameters_of(truck),
                    self.force,
                    self.truck_id_from,
                    report=self.report,
                    model=model,
                    retry_failed=self.retry_failed,
                )
            )
        # the logs the data stopped last time, by what they were tried with
        jobs = failed.marked(jobs, failed.load(self.fleet_folder / CACHE_FOLDER))
        if not self.force:  # the logs up to date last time, by the stamps of their files
            if self.verified is None:
                self.verified = verified.load(self.fleet_folder / CACHE_FOLDER)
            jobs = verified.marked(jobs, self.verified)
        return jobs

    def record(self) -> dict:
        """The options of this batch, as the fleet summary records them."""
        return json.loads(
            dumps_json(
                {
                    "parameters": self.parameters,
                    "payload_calibration": self.options.payload_calibration,
                    "read": self.read.record(),
                    "seconds": self.seconds_format,
                    "truck_id_from": self.truck_id_from,
                    **(
                        {
                            "fleet": {
                                tid: {"profile": e.truck.name, "model": e.model, "site": e.site}
                                for tid, e in sorted(self.fleet.items())
                            }
                        }
                        if self.fleet is not None
                        else {}
                    ),
                }
            )
        )

    def summary_stamps(self) -> dict[str, int | None]:
        """Each log's summary's modification time (ns), None where it has none yet: taken
        before a run, for :meth:`written_since`."""
        stamps: dict[str, int | None] = {}
        for job in self.jobs():
            try:
                stamps[job.path] = job.outputs.summary.stat().st_mtime_ns
            except OSError:
                stamps[job.path] = None
        return stamps

    def written_since(self, stamps: dict[str, int | None]) -> set[str]:
        """The logs whose summary was written after ``stamps`` (:meth:`summary_stamps`)
        were taken, however the run ended: a stopped run's finished logs. No clock is
        compared, so a file system's clock or its mtime resolution does not matter."""
        return {path for path, stamp in self.summary_stamps().items() if stamp != stamps.get(path)}

    def run(
        self, runner: Runner | None = None, on_result: Callable[[LogResult], None] | None = None
    ) -> list[LogResult]:
        """Analyze every log not up to date on ``runner`` (:func:`start_executor`; this
        process without one); the results in found order (see :meth:`Runner.run`)."""
        return (runner or Runner()).run(self.jobs(), on_result)

    def write_fleet(self, results: list[LogResult], runner: Runner | None = None) -> dict:
        """Write the fleet tables into ``<out>/fleet/`` (all five appear together) from
        the results of :meth:`run` and the logs' outputs; return the fleet summary, and
        the rows of ``policy.csv`` and ``struts.csv`` (see :func:`write_fleet`). Made
        where ``runner`` does its work (:meth:`Runner.call`: on the cluster for dask),
        in this process without one."""
        return (runner or Runner()).call(
            write_fleet,
            self.fleet_folder,
            results,
            self.jobs(),
            self.truck.strut_band,
            self.parameters.get("target_payload_t"),
            self.record(),
        )

    def write_road(
        self, results: list[LogResult], runner: Runner | None = None, roads=None
    ) -> dict:
        """Write the fleet's road files into ``<out>/fleet/`` from the road tables of
        the logs analyzed (now or before) without error, where ``runner`` does its work
        (as :meth:`write_fleet`), the places named by the ``roads`` file's lines; see
        :func:`haulcli.fleet.road.write_road`."""
        from haulcli.fleet.road import write_road
        from haulcli.fleet.worker import name_truck_id

        tables = []
        for result, job in zip(results, self.jobs(), strict=True):
            road = job.outputs.road
            if result.done and road.is_file():
                tables.append((road, result.truck_id or name_truck_id(job)))
        return (runner or Runner()).call(write_road, self.fleet_folder, tables, roads)
