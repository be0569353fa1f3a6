"""The output contract's columns: the strut positions, the per-second table's columns
and Arrow schema (in contract order) with the type of its times, the cycles' columns and
schema, how times are written, the event row, and the default longest gap between samples."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

#: The strut positions, in the order of every per-position output: left front, right
#: front, left rear, right rear.
POSITIONS = ("LF", "RF", "LR", "RR")
#: The longest step between two samples that is not a gap (``--max-gap``'s default):
#: longer, and the screen counts a gap and the pipeline's memories restart. [s]
DEFAULT_MAX_GAP = 5.0
#: The default longest time between two fixes of a position file that the seconds between
#: are placed across (``--positions-max-gap``; :mod:`haulcli.io.positions`). [s]
DEFAULT_POSITIONS_MAX_GAP = 120.0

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
#: Load-balance columns ``analyze --balance`` adds after the others (one value a second,
#: repeated on its four position rows).
BALANCE_COLUMNS = ("front_share", "left_share", "rack_kn", "pitch_kn", "bias_kn")
#: Columns ``analyze --cycle-columns`` adds last: each second's haul cycle (its number in
#: ``<stem>.cycles.csv``) and state (one of :data:`CYCLE_STATES`), the same on its rows.
CYCLE_STATE_COLUMNS = ("cycle", "state")
#: Columns a log with positions adds before the cycle columns: each second's place on the
#: metric grid, its road segment (:mod:`haulcli.pipeline.road`) and how it was placed
#: (one of :data:`PLACED`, blank where unplaced), the same on its rows.
LOCATION_COLUMNS = ("x_m", "y_m", "segment", "placed")
#: How a second was placed (``placed``): at a fix of its own (a GPS column of the log, or
#: a position file's fix at or near it), or between two fixes (:mod:`haulcli.io.positions`).
PLACED = ("fix", "interpolated")
#: Worst events kept in the summary; the events file has them all.
WORST_EVENTS = 10

#: Haul-cycle states, in the order of their codes.
CYCLE_STATES = (
    "stopped_empty",
    "loading",
    "travel_loaded",
    "stopped_loaded",
    "dumping",
    "travel_empty",
)
#: Per-position quantities of a cycle, each a column ``<quantity>_<P>`` for LF..RR.
CYCLE_POSITION_COLUMNS = (
    "min_stroke_m",
    "empty_stroke_m",
    "bottoming_s",
    "max_g_level",
    "tkph",
    "travel_pressure_kpa",
    "partner_ratio",
    "payload_ratio",
    "charge_ratio",
)
#: The load series fatigue is counted on (:data:`haulcli.models.fatigue.SERIES`): the
#: strut forces, then the frame's rack and pitch.
FATIGUE_SERIES = (*POSITIONS, "rack", "pitch")
#: The cycles' fatigue columns (:mod:`haulcli.pipeline.fatigue`): each series' damage on
#: the truck's S-N curve (a *relative damage index* on an uncalibrated one), then its
#: equivalent range over the cycle's seconds.
FATIGUE_CYCLE_COLUMNS = (
    *(f"damage_{s}" for s in FATIGUE_SERIES),
    *(f"eq_range_{s}_kn" for s in FATIGUE_SERIES),
)
#: Columns of ``<stem>.cycles.csv`` and ``<stem>.cycles.parquet``, in order.
CYCLE_COLUMNS = (
    "cycle",
    "partial",
    "start",
    "end",
    "duration_s",
    "loading_s",
    "travel_loaded_s",
    "stopped_loaded_s",
    "dumping_s",
    "travel_empty_s",
    "stopped_empty_s",
    "passes",
    "pass_times",
    "load_flags",
    "payload_t",
    "onboard_payload_t",
    "payload_diff_pct",
    "payload_front_t",
    "payload_rear_t",
    "policy",
    "empty_reference",
    "front_share",
    "left_share",
    "placement",
    "peak_rack_kn",
    "peak_pitch_kn",
    "peak_bias_kn",
    "max_speed_kmh",
    "mean_speed_kmh",
    "tkph_over_rated",
    "log_cycle",
    *(f"{q}_{p}" for q in CYCLE_POSITION_COLUMNS for p in POSITIONS),
    *FATIGUE_CYCLE_COLUMNS,
)
#: Cycle columns of words (the rest are numbers; ``start`` and ``end`` are times).
CYCLE_TEXT_COLUMNS = (
    "pass_times",
    "load_flags",
    "policy",
    "empty_reference",
    "placement",
    "tkph_over_rated",
)
#: What ``load_flags`` may hold (``+``-joined): ``loading_estimated``, the loading's
#: start where the level left empty, no pass seen first (its ``loading_s`` the seconds
#: seen); ``face_dump``, a load lifted and dropped again at the face, not a haul (not
#: counted).
LOAD_FLAGS = ("loading_estimated", "face_dump")
#: Cycle columns of whole numbers (blank where unknown).
CYCLE_INT_COLUMNS = (
    "cycle",
    "passes",
    "log_cycle",
    *(f"{state}_s" for state in CYCLE_STATES),
    *(f"bottoming_s_{p}" for p in POSITIONS),
)
#: Cycles of each kind the summary names in ``cycles.worst`` (the heaviest loads, the
#: smallest strokes); the cycles file has them all.
WORST_CYCLES = 5
#: Columns the cycles files gain, last, for a timestamped log read with ``--timezone``:
#: ``start`` and ``end`` on that zone's wall clock with its UTC offset
#: (:func:`local_time`); ``start`` and ``end`` stay UTC, the canonical times.
LOCAL_CYCLE_COLUMNS = ("start_local", "end_local")

#: Oil-sand columns that depend on ranged ground parameters: with ``--bands`` each gets
#: ``<column>_low`` and ``<column>_high`` (the least and the most strain).
BANDED_COLUMNS = (
    "ground_strain_delayed",
    "ground_strain_permanent",
    "ground_strain_total",
    "rut_depth_m",
)
BAND_COLUMNS = tuple(f"{c}_{end}" for c in BANDED_COLUMNS for end in ("low", "high"))


def columns(
    ground: str,
    balance: bool = False,
    bands: bool = False,
    cycle_columns: bool = False,
    location: bool = False,
) -> list[str]:
    """The per-second table's columns for a ground (``rigid`` or ``oilsand``), in order;
    after the contract's, :data:`BAND_COLUMNS` with ``bands`` (oil sand),
    :data:`BALANCE_COLUMNS` with ``balance``, :data:`LOCATION_COLUMNS` with ``location``
    (a log with positions) and :data:`CYCLE_STATE_COLUMNS` with ``cycle_columns``."""
    extra = OILSAND_COLUMNS if ground == "oilsand" else ()
    banded = BAND_COLUMNS if bands and ground == "oilsand" else ()
    after = (
        *(BALANCE_COLUMNS if balance else ()),
        *(LOCATION_COLUMNS if location else ()),
        *(CYCLE_STATE_COLUMNS if cycle_columns else ()),
    )
    return ["time", "position", *RIGID_COLUMNS, *extra, "total_strain", *banded, *after]


def time_type(time_kind: str = "timestamp"):
    """The Arrow type of the times (the per-second ``time``, the cycles' ``start`` and
    ``end``): ``timestamp[ms, UTC]`` for a timestamped log (``time_kind``
    ``timestamp``; :data:`TIME_TYPE`), float64 seconds as read for one timed in seconds."""
    import pyarrow as pa

    return pa.timestamp("ms", tz="UTC") if time_kind == "timestamp" else pa.float64()


def schema(
    ground: str,
    time_kind: str,
    balance: bool = False,
    bands: bool = False,
    cycle_columns: bool = False,
    location: bool = False,
):
    """The per-second table's Arrow schema; ``time_kind`` is ``timestamp`` or ``seconds``.

    The time is ``timestamp[ms, UTC]`` (:data:`TIME_TYPE`) or float seconds as read;
    ``cycle`` is int64, ``state`` a dictionary of the :data:`CYCLE_STATES` (int8 codes in
    their order; text in CSV), ``segment`` a dictionary of text (blank: unplaced),
    ``placed`` a dictionary of the :data:`PLACED` (int8 codes; blank: unplaced).
    """
    import pyarrow as pa

    types = {
        "time": time_type(time_kind),
        "position": pa.string(),
        "bottoming_out": pa.bool_(),
        "cycle": pa.int64(),
        "state": pa.dictionary(pa.int8(), pa.string()),
        "segment": pa.dictionary(pa.int32(), pa.string()),
        "placed": pa.dictionary(pa.int8(), pa.string()),
    }
    names = columns(ground, balance, bands, cycle_columns, location)
    return pa.schema([(c, types.get(c, pa.float64())) for c in names])


def cycles_schema(time_kind: str):
    """The Arrow schema of ``<stem>.cycles.parquet``: the :data:`CYCLE_COLUMNS` in order.

    ``start`` and ``end`` are times as the per-second table's ``time`` is
    (``timestamp[ms, UTC]``, or float seconds as read; ``time_kind`` ``timestamp`` or
    ``seconds``), ``partial`` a bool, :data:`CYCLE_INT_COLUMNS` int64,
    :data:`CYCLE_TEXT_COLUMNS` text (``pass_times`` as in the CSV, ``;``-joined), the
    rest float64; null where the CSV is blank. A log read with ``--timezone`` has the
    :data:`LOCAL_CYCLE_COLUMNS` after these (:func:`with_local_times`).
    """
    import pyarrow as pa

    time = time_type(time_kind)
    whole, text = set(CYCLE_INT_COLUMNS), set(CYCLE_TEXT_COLUMNS)

    def kind(name: str):
        if name in ("start", "end"):
            return time
        if name == "partial":
            return pa.bool_()
        if name in text:
            return pa.string()
        return pa.int64() if name in whole else pa.float64()

    return pa.schema([(name, kind(name)) for name in CYCLE_COLUMNS])


def format_times(times, time_kind: str):
    """:func:`format_time` over an array at once: the times in ``times`` (log seconds,
    a numpy array; or a ``timestamp[ms]`` Arrow array) as a pyarrow array, null for NaN:
    ISO 8601 text as :func:`format_time` writes it, or for logs timed in seconds
    (``time_kind`` ``seconds``) the float seconds as read."""
    import numpy as np  # here, so the column names load without numpy (the CLI's --help)
    import pyarrow as pa
    import pyarrow.compute as pc

    if time_kind != "timestamp":
        return pa.array(np.asarray(times, dtype=float), from_pandas=True)
    if isinstance(times, pa.ChunkedArray):
        times = times.combine_chunks()
    if isinstance(times, pa.Array):
        missing = times.is_null().to_numpy(zero_copy_only=False)
        ms = pc.cast(times, pa.int64()).fill_null(0).to_numpy()
    else:
        seconds = np.asarray(times, dtype=float)
        missing = np.isnan(seconds)
        ms = np.round(np.where(missing, 0, seconds) * 1000).astype(np.int64)
    text = pa.array(np.datetime_as_string(ms.astype("datetime64[ms]"), unit="ms"))
    text = pc.replace_substring_regex(text, r"\.0+$", "")  # 06:00:10.000 → 06:00:10
    text = pc.replace_substring_regex(text, r"(\.\d*[1-9])0+$", r"\1")  # .500 → .5
    text = pc.binary_join_element_wise(text, pa.scalar("Z"), "")
    return pc.if_else(pa.array(missing), pa.scalar(None, pa.string()), text)


def format_time(seconds: float, time_kind: str):
    """A time for events, cycles and the summary: ISO 8601 UTC to the millisecond with
    trailing zeros dropped (``2024-03-04T06:00:00Z``), or seconds as read; None for NaN."""
    if seconds != seconds:
        return None
    if time_kind == "timestamp":
        import numpy as np

        text = np.datetime64(int(round(seconds * 1000)), "ms").astype(str)[:23]
        return text.rstrip("0").rstrip(".") + "Z"
    return float(seconds)


def local_time(value, zone: str) -> str | None:
    """A time on the wall clock of the IANA ``zone``, ISO 8601 with the zone's UTC
    offset, to the millisecond with trailing zeros dropped (``2024-03-03T23:00:55-07:00``);
    ``value`` in epoch seconds or written as :func:`format_time` writes it. None for
    None or NaN."""
    from datetime import UTC, datetime
    from zoneinfo import ZoneInfo

    if value is None or value != value:
        return None
    if isinstance(value, str):
        stamp = datetime.fromisoformat(value)
        stamp = stamp if stamp.tzinfo is not None else stamp.replace(tzinfo=UTC)
    else:
        stamp = datetime.fromtimestamp(round(value * 1000) / 1000, UTC)
    text = stamp.astimezone(ZoneInfo(zone)).isoformat(timespec="milliseconds")
    return text[:23].rstrip("0").rstrip(".") + text[23:]


def with_local_times(table, zone: str):
    """A cycles table (:func:`cycles_schema`, timestamped) with the
    :data:`LOCAL_CYCLE_COLUMNS` after its columns: ``start`` and ``end`` on the wall
    clock of ``zone`` (:func:`local_time`, text; null where the time is)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    for name, local in zip(("start", "end"), LOCAL_CYCLE_COLUMNS, strict=True):
        ms = pc.cast(table.column(name), pa.int64()).to_pylist()
        values = [None if v is None else local_time(v / 1000, zone) for v in ms]
        table = table.append_column(pa.field(local, pa.string()), pa.array(values, pa.string()))
    return table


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
    onboard_payload_t: float | None
    """The log's on-board payload channel at the first second, where it has one (the
    struts' payload of a load is the cycles' ``payload_t``)."""
    speed_kmh: float | None


EVENT_COLUMNS = tuple(f.name for f in dataclasses.fields(Event))


def worst_events(events: list[dict], n: int = WORST_EVENTS) -> list[dict]:
    """The ``n`` deepest events (smallest stroke first; then the longest, then earliest;
    a trend export's, whose seconds are unknown, by their duration)."""
    order = sorted(
        range(len(events)),
        key=lambda i: (
            events[i]["min_stroke_m"],
            -(
                events[i]["seconds"]
                if events[i]["seconds"] is not None
                else events[i]["duration_s"]
            ),
            i,
        ),
    )
    return [events[i] for i in order[:n]]
