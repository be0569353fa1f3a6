"""The output contract in one place: per-second columns, event rows, file names, summary.

Other tools read what haulcli writes, so everything they rely on is declared here and
nowhere else: the per-second table's columns and Arrow schema (in contract order), the
event row, the names of every output file of a log, the summary's typed shape and its
schema version, and how times are written.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
import pyarrow as pa

#: Bumped whenever a key of the summary is added, renamed or changes meaning.
SCHEMA_VERSION = 2

#: Per-second table, rigid-ground columns after ``time`` and ``position``, in order.
RIGID_COLUMNS = (
    "pressure_kpa",
    "strut_force_kn",
    "stroke_m",
    "strut_travel_m",
    "suspension_strain",
    "bottoming_out",
    "tire_force_kn",
    "g_level",
    "tire_deflection_m",
    "footprint_m2",
    "tire_strain",
    "spring_stiffness_kn_per_m",
    "damping_ratio",
    "damping_kn_s_per_m",
)
#: Columns added on oil sand, before ``total_strain``.
OILSAND_COLUMNS = (
    "sinkage_m",
    "tire_deflection_oilsand_m",
    "contact_area_m2",
    "ground_stress_kpa",
    "ground_strain_elastic",
    "ground_strain_delayed",
    "ground_strain_permanent",
    "ground_strain_total",
    "rut_depth_m",
)
#: How a log's time is written: a UTC timestamp, or seconds from the start as read.
TIME_TYPE = pa.timestamp("ms", tz="UTC")
#: Worst events kept in the summary; the events file has them all.
WORST_EVENTS = 10


def columns(ground: str) -> list[str]:
    """The per-second table's columns for a ground (``rigid`` or ``oilsand``), in order."""
    extra = OILSAND_COLUMNS if ground == "oilsand" else ()
    return ["time", "position", *RIGID_COLUMNS, *extra, "total_strain"]


def schema(ground: str, time_kind: str) -> pa.Schema:
    """The per-second table's Arrow schema; ``time_kind`` is ``timestamp`` or ``seconds``."""
    types = {
        "time": TIME_TYPE if time_kind == "timestamp" else pa.float64(),
        "position": pa.string(),
        "bottoming_out": pa.bool_(),
    }
    return pa.schema([(c, types.get(c, pa.float64())) for c in columns(ground)])


def format_time(seconds: float, time_kind: str):
    """A time for events, cycles and the summary: ISO 8601 UTC to the millisecond with
    trailing zeros dropped (``2024-03-04T06:00:00Z``), or seconds as read; None for NaN."""
    if seconds != seconds:
        return None
    if time_kind == "timestamp":
        text = np.datetime64(int(round(seconds * 1000)), "ms").astype(str)[:23]
        return text.rstrip("0").rstrip(".") + "Z"
    return float(seconds)


@dataclass(frozen=True)
class Event:
    """One bottoming-out event: consecutive seconds of one position below ``S_min``.

    Attributes are the columns of ``<stem>.events.csv``, in order.
    """

    position: str
    start: Any
    """First second (ISO 8601 UTC, or seconds as read)."""
    end: Any
    """Last second."""
    duration_s: float
    """``end − start + 1``. [s]"""
    seconds: int
    """Seconds logged in the event (fewer than the duration across a bridged gap)."""
    min_stroke_m: float
    peak_pressure_kpa: float
    cycle: int | None
    """The log's cycle counter at the first second, where it has one."""
    payload_t: float | None
    speed_kmh: float | None


EVENT_COLUMNS = tuple(f.name for f in dataclasses.fields(Event))


def worst_events(events: list[dict], n: int = WORST_EVENTS) -> list[dict]:
    """The ``n`` deepest events (smallest stroke first; then the longest, then earliest)."""
    order = sorted(
        range(len(events)),
        key=lambda i: (events[i]["min_stroke_m"], -events[i]["seconds"], i),
    )
    return [events[i] for i in order[:n]]


@dataclass(frozen=True)
class LogOutputs:
    """Every output file of one log: ``<folder>/<stem>.<kind>``.

    The stem is the log's file name without its extension (``stdin`` for ``-``), with the
    machine id appended in a long export read with ``--machine``.
    """

    folder: Path
    stem: str
    seconds_format: str = "parquet"

    #: File-name endings of analyze's outputs; a folder's files ending so are not logs.
    SUFFIXES = (
        ".seconds.parquet",
        ".seconds.csv",
        ".events.csv",
        ".cycles.csv",
        ".summary.json",
        ".report.md",
        ".png",
    )

    @classmethod
    def of(cls, log: str, folder, seconds_format: str = "parquet", machine: str | None = None):
        """The outputs of ``log`` (a path, or ``-``) in ``folder``."""
        name = log_stem(log)
        if machine:
            name = f"{name}.{_safe(machine)}"
        return cls(Path(folder), name, seconds_format)

    def _path(self, kind: str) -> Path:
        return self.folder / f"{self.stem}.{kind}"

    @property
    def seconds(self) -> Path:
        return self._path(f"seconds.{self.seconds_format}")

    @property
    def events(self) -> Path:
        return self._path("events.csv")

    @property
    def cycles(self) -> Path:
        return self._path("cycles.csv")

    @property
    def summary(self) -> Path:
        return self._path("summary.json")

    @property
    def figure(self) -> Path:
        return self._path("png")

    @property
    def markdown(self) -> Path:
        return self._path("report.md")

    def data_files(self) -> list[Path]:
        """Every table a run may write for this log (any per-second format)."""
        return [
            self._path("seconds.parquet"),
            self._path("seconds.csv"),
            self.events,
            self.cycles,
            self.summary,
        ]


def log_stem(log: str) -> str:
    """Output name stem of a log: its file name without the extension (``stdin`` for -)."""
    return "stdin" if log == "-" else Path(log).stem


def is_output(path) -> bool:
    """Whether a file name is one of analyze's outputs rather than a log."""
    return str(path).endswith(LogOutputs.SUFFIXES)


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)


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


# -- the summary ------------------------------------------------------------------------


class InputInfo(TypedDict, total=False):
    """What was read: the file, its layout, which column is each channel, its times."""

    file: str
    content_hash: str | None
    format: str
    layout: str
    columns: dict[str, str]
    units: dict[str, str | None]
    ignored_columns: list[str]
    time: str
    channels: list[str]
    rows_read: int
    first: Any
    last: Any


#: How the outputs were made, so any of them can be traced back (``pass``: which pass
#: over the road; a keyword, hence the functional form).
Parameters = TypedDict(
    "Parameters",
    {
        "haulcli_version": str,
        "truck": str,
        "truck_source": str,
        "truck_hash": str,
        "ground": str,
        "ground_mode": str | None,
        "pass": int,
        "max_gap_s": float,
        "bottoming_threshold_m": float,
        "damping_frequency_hz": float,
        "standing_speed_kmh": float | None,
    },
)


class Quality(TypedDict, total=False):
    """Data quality: status, problem counts and what the screen kept and dropped."""

    status: str
    errors: int
    warnings: int
    problems: dict[str, int]
    seconds: int
    gaps: int
    missing_seconds: int
    dropped_samples: dict[str, int]
    restarts: int
    standing_seconds: int
    cycles: int


class PositionSummary(TypedDict, total=False):
    """One position's extremes (each with ``<name>_at``, when) and bottoming counts."""

    samples: int
    min_stroke_m: float | None
    max_pressure_kpa: float | None
    max_g_level: float | None
    max_suspension_strain: float | None
    max_tire_strain: float | None
    max_total_strain: float | None
    max_sinkage_m: float | None
    max_ground_stress_kpa: float | None
    max_ground_strain_permanent: float | None
    max_rut_depth_m: float | None
    bottoming_events: int
    bottoming_seconds: int
    topping_out_seconds: int


class EventsSummary(TypedDict):
    """How many bottoming-out events, and the worst few (the events file has all)."""

    count: int
    worst: list[dict]


class Summary(TypedDict, total=False):
    """``<stem>.summary.json``, in key order."""

    schema_version: int
    input: InputInfo
    parameters: Parameters | None
    quality: Quality
    positions: dict[str, PositionSummary]
    events: EventsSummary
    problems: list[dict]


def summary(
    input_info: InputInfo,
    quality: Quality,
    problems: list[dict],
    parameters: Parameters | None = None,
    positions: dict[str, PositionSummary] | None = None,
    events: list[dict] | None = None,
) -> Summary:
    """The one place a summary is assembled (a failed log has no parameters or positions)."""
    out: Summary = {"schema_version": SCHEMA_VERSION, "input": input_info}
    out["parameters"] = parameters
    out["quality"] = quality
    if positions is not None:
        out["positions"] = positions
    if events is not None:
        out["events"] = {"count": len(events), "worst": worst_events(events)}
    out["problems"] = problems
    return out
