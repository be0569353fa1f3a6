"""The output contract's files: the names of every output of a log (:class:`LogOutputs`),
of a fleet folder (:class:`FleetOutputs`) and of ``haulcli simulate``
(:class:`SimulateOutputs`), and the hashes a set's provenance is recorded by."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class LogOutputs:
    """Every output file of one log: ``<folder>/<stem>.<kind>``.

    The stem is the log's file name without its extension (``stdin`` for ``-``), with the
    machine id appended in a long export read with ``--machine``.
    """

    folder: Path
    stem: str
    seconds_format: str = "parquet"

    #: The file-name ending of each output, after the stem (a figure's: the reports'
    #: :func:`haulcli.reports.build.figure_name`).
    SECONDS_PARQUET = ".seconds.parquet"
    SECONDS_CSV = ".seconds.csv"
    EVENTS = ".events.csv"
    CYCLES = ".cycles.csv"
    CYCLES_PARQUET = ".cycles.parquet"
    ROAD = ".road.parquet"
    DAMAGE = ".damage.parquet"
    RAINFLOW = ".rainflow.parquet"
    SUMMARY = ".summary.json"
    #: A failed run's record where the last good run's set is kept (its summary's shape).
    FAILED = ".failed.json"
    ENVELOPES = ".envelopes.parquet"
    INTERVALS = ".intervals.parquet"
    MARKDOWN = ".report.md"
    HTML = ".report.html"
    FIGURE = ".png"
    #: File-name endings of analyze's outputs; a folder's files ending so are not logs.
    SUFFIXES = (
        SECONDS_PARQUET,
        SECONDS_CSV,
        EVENTS,
        CYCLES,
        CYCLES_PARQUET,
        ROAD,
        DAMAGE,
        RAINFLOW,
        SUMMARY,
        FAILED,
        ENVELOPES,
        INTERVALS,
        MARKDOWN,
        HTML,
        FIGURE,
    )

    @classmethod
    def of(cls, log: str, folder, seconds_format: str = "parquet", machine: str | None = None):
        """The outputs of ``log`` (a path, or ``-``) in ``folder``."""
        name = log_stem(log)
        if machine:
            name = f"{name}.{_safe(machine)}"
        return cls(Path(folder), name, seconds_format)

    @classmethod
    def beside(cls, path, suffix: str = SUMMARY) -> LogOutputs:
        """The outputs of the log whose output ``path`` is, the file ending in ``suffix``
        (one of :data:`SUFFIXES`, default the summary's): in its folder, with its stem."""
        path = Path(path)
        return cls(path.parent, path.name.removesuffix(suffix))

    def _path(self, suffix: str) -> Path:
        return self.folder / f"{self.stem}{suffix}"

    @property
    def seconds(self) -> Path:
        return self._path(f".seconds.{self.seconds_format}")

    @property
    def events(self) -> Path:
        return self._path(self.EVENTS)

    @property
    def cycles(self) -> Path:
        return self._path(self.CYCLES)

    @property
    def cycles_parquet(self) -> Path:
        """The cycles as ``<stem>.cycles.csv`` has them, typed (:func:`cycles_schema`)."""
        return self._path(self.CYCLES_PARQUET)

    @property
    def road(self) -> Path:
        """What each road segment did to the truck (:mod:`haulcli.pipeline.road`)."""
        return self._path(self.ROAD)

    @property
    def damage(self) -> Path:
        """Fatigue per haul cycle, per state of a cycle and over the log, per load series
        (:mod:`haulcli.pipeline.fatigue`)."""
        return self._path(self.DAMAGE)

    @property
    def rainflow(self) -> Path:
        """The log's rainflow matrix per load series (:mod:`haulcli.pipeline.fatigue`)."""
        return self._path(self.RAINFLOW)

    @property
    def summary(self) -> Path:
        return self._path(self.SUMMARY)

    @property
    def failed(self) -> Path:
        """The record of a run the data stopped, written beside the last good run's set
        (which it leaves as it was): the summary's shape, ``status`` ``failed``."""
        return self._path(self.FAILED)

    @property
    def envelopes(self) -> Path:
        """Per-bin min/mean/max, histograms and worst-second windows the figures are
        drawn from (:mod:`haulcli.pipeline.envelopes`)."""
        return self._path(self.ENVELOPES)

    @property
    def intervals(self) -> Path:
        """A trend export's interval table (:mod:`haulcli.pipeline.intervals`)."""
        return self._path(self.INTERVALS)

    @property
    def markdown(self) -> Path:
        return self._path(self.MARKDOWN)

    @property
    def html(self) -> Path:
        return self._path(self.HTML)

    def data_files(self) -> list[Path]:
        """Every table a run may write for this log (any per-second format)."""
        return [
            self._path(self.SECONDS_PARQUET),
            self._path(self.SECONDS_CSV),
            self.events,
            self.cycles,
            self.cycles_parquet,
            self.road,
            self.damage,
            self.rainflow,
            self.summary,
            self.failed,
            self.envelopes,
            self.intervals,
        ]


def log_stem(log: str) -> str:
    """Output name stem of a log: its file name without the extension (``stdin`` for -)."""
    return "stdin" if log == "-" else Path(log).stem


def is_output(path) -> bool:
    """Whether a file name is one of analyze's outputs rather than a log."""
    return str(path).endswith(LogOutputs.SUFFIXES)


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)


#: The folder below batch's ``--out`` that holds the fleet tables (:class:`FleetOutputs`).
FLEET_FOLDER = "fleet"


@dataclass(frozen=True)
class FleetOutputs:
    """Every file of a fleet folder (``<out>/fleet/``): the fleet tables batch writes
    (:mod:`haulcli.fleet.tables`) and the road files of a fleet with positions
    (:mod:`haulcli.fleet.road`)."""

    folder: Path

    CYCLES = "cycles.parquet"
    LOGS = "logs.csv"
    POLICY = "policy.csv"
    STRUTS = "struts.csv"
    DAMAGE = "damage.parquet"
    SUMMARY = "summary.json"
    ROAD = "road.parquet"
    ROAD_GEOJSON = "road.geojson"
    ROAD_CSV = "road.csv"
    ROADS_GEOJSON = "roads.geojson"
    #: The folder of what the fleet tables keep between runs (never a log).
    CACHE = "cache"
    #: The fleet tables, in the order they are listed.
    TABLES = (CYCLES, LOGS, POLICY, STRUTS, DAMAGE, SUMMARY)
    #: The road files.
    ROAD_FILES = (ROAD, ROAD_GEOJSON, ROAD_CSV, ROADS_GEOJSON)

    @classmethod
    def below(cls, out) -> FleetOutputs:
        """The fleet folder of the output folder ``out``: ``<out>/fleet``."""
        return cls(Path(out) / FLEET_FOLDER)

    @property
    def cycles(self) -> Path:
        """Every log's cycles, truck by truck."""
        return self.folder / self.CYCLES

    @property
    def logs(self) -> Path:
        """One row per log."""
        return self.folder / self.LOGS

    @property
    def policy(self) -> Path:
        """The 10/10/20 payload policy per truck and over the fleet."""
        return self.folder / self.POLICY

    @property
    def struts(self) -> Path:
        """Each truck's strut health."""
        return self.folder / self.STRUTS

    @property
    def damage(self) -> Path:
        """Fatigue damage per truck and over the fleet."""
        return self.folder / self.DAMAGE

    @property
    def summary(self) -> Path:
        return self.folder / self.SUMMARY

    @property
    def road(self) -> Path:
        """The road segments' tallies by day."""
        return self.folder / self.ROAD

    @property
    def road_geojson(self) -> Path:
        return self.folder / self.ROAD_GEOJSON

    @property
    def roads_geojson(self) -> Path:
        """The road network ``--roads`` gave, as the places were named by (WGS 84 lines),
        for the report's map."""
        return self.folder / self.ROADS_GEOJSON

    @property
    def road_csv(self) -> Path:
        """The ranked road segments."""
        return self.folder / self.ROAD_CSV


@dataclass(frozen=True)
class SimulateOutputs:
    """The files ``haulcli simulate --out`` writes: a run's time series, summary and
    figure (``simulate.timeseries.csv``, ``simulate.summary.json``, ``simulate.png``), or
    with ``sweep`` the name of the parameter swept, the sweep's (``sweep_<name>.csv``,
    ``.json``, ``.png``). Names of files, in the ``--out`` folder."""

    sweep: str | None = None

    #: The start of a sweep's file names.
    SWEEP_PREFIX = "sweep_"

    @classmethod
    def of(cls, path) -> SimulateOutputs:
        """The run or sweep a file of simulate's would be of, by its name."""
        name = Path(path).name
        if name.startswith(cls.SWEEP_PREFIX):
            return cls(Path(name).stem.removeprefix(cls.SWEEP_PREFIX))
        return cls()

    @property
    def table(self) -> str:
        return "simulate.timeseries.csv" if self.sweep is None else f"{self._sweep}.csv"

    @property
    def summary(self) -> str:
        return "simulate.summary.json" if self.sweep is None else f"{self._sweep}.json"

    @property
    def figure(self) -> str:
        return "simulate.png" if self.sweep is None else f"{self._sweep}.png"

    @property
    def _sweep(self) -> str:
        return f"{self.SWEEP_PREFIX}{self.sweep}"


def find_summaries(folder: Path) -> list[Path]:
    """Every ``<stem>.summary.json`` below an output folder of analyze or batch (not the
    fleet's, :data:`FLEET_FOLDER`), sorted by its path below ``folder``."""
    folder = Path(folder)
    found = [
        p
        for p in folder.rglob(f"*{LogOutputs.SUMMARY}")
        if FLEET_FOLDER not in p.relative_to(folder).parts[:-1]
    ]
    return sorted(found, key=lambda p: p.relative_to(folder).as_posix())


# -- provenance --------------------------------------------------------------------------


def file_hash(path) -> str | None:
    """``sha256:<hex>`` of a file's bytes, or None where it cannot be read (stdin)."""
    try:
        with open(path, "rb") as fh:
            return "sha256:" + hashlib.file_digest(fh, "sha256").hexdigest()
    except OSError:
        return None


def dumps_compact(data) -> str:
    """One-line JSON in the given key order, for file metadata."""
    return json.dumps(data, separators=(",", ":"), ensure_ascii=False, default=str)


def values_hash(obj) -> str:
    """``sha256:<hex>`` of a dataclass's values (a profile), independent of where it was read."""
    data = dataclasses.asdict(obj)
    for key in ("source", "description"):
        data.pop(key, None)
    text = json.dumps(data, sort_keys=True, default=str)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()
