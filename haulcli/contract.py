"""The output contract in one place: per-second columns, event rows, file names, summary.

Other tools read what haulcli writes, so everything they rely on is declared here and
nowhere else: the strut positions, the per-second table's columns and Arrow schema (in
contract order) with the type of its times, the event row, the names of every output
file of a log (:class:`LogOutputs`), of a fleet folder (:class:`FleetOutputs`) and of
``haulcli simulate`` (:class:`SimulateOutputs`), the summary's typed shape and its schema
version, how times are written, and the default longest gap between samples. The figures'
names are the reports' own (:mod:`haulcli.reports.build`). The contract imports nothing
of haulcli's (but the error it raises), so every layer may import it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Required, TypedDict

import numpy as np

#: Bumped whenever a key of the summary is added, renamed or changes meaning (7: the
#: cycle rows left the summary for ``<stem>.cycles.parquet`` and ``.csv``; the counts
#: ``badly_placed_cycles`` and ``tkph.over_rated_cycles`` and the ``worst`` cycles came;
#: 8: the ``fatigue`` block, and the cycles' ``damage_<series>`` and ``eq_range_`` columns;
#: 9: the trend export's ``resolution`` block and ``<stem>.intervals.parquet``, and the
#: problem kinds ``trend-row`` and ``trend-missing`` counted in every summary; 10: the
#: summary's ``outputs``, each file's size and sha256; 11: the events' on-board payload
#: named ``onboard_payload_t``, the ``glitch`` problems counted, ``keep_glitches`` among
#: the read options).
SCHEMA_VERSION = 11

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
#: The precision rule (docs/outputs.md, "Numbers"): the decimals a number is written to
#: in every text a person or a spreadsheet reads (the CSV files, the terminal's tables,
#: the reports), by the unit its name ends in (a position's ``_LF`` .. ``_RR``, a
#: series' ``_rack``/``_pitch`` and a band's ``_low``/``_high`` aside), longest first:
#: each quantity to the step its sensors and its model can tell apart, never float noise
#: such as ``329.90000000000003``. 0.1 kPa is below any strut transducer's step (1 kPa,
#: 0.1 psi = 0.7 kPa); through the 797B's 0.1 m² struts that is 0.01 kN, and it moves a
#: stroke by about 1e-5 m; a rut or a sinkage, a fraction of a millimetre a pass that
#: adds up over many, to 1e-6 m; strains to 1e-7 (a pass's permanent ground strain is
#: tens of microstrain); tonnes to 10 kg, below any scale's. Parquet files keep every
#: digit; whole numbers, words and times are written as they are.
UNIT_DECIMALS = (
    ("_kn_s_per_m", 1),
    ("_kn_per_m", 1),
    ("_m_per_cycle", 6),
    ("_m_per_day", 6),
    ("rut_depth_m", 6),
    ("sinkage_m", 6),
    ("strain", 7),
    ("_kpa", 1),
    ("_psi", 2),
    ("_bar", 3),
    ("_mpa", 4),
    ("tkph", 1),
    ("_kn", 2),
    ("_t", 2),
    ("_pct", 2),
    ("_percent", 2),
    ("_kmh", 2),
    ("_km", 3),
    ("_m2", 4),
    ("_hz", 3),
    ("_s", 3),
    ("_m", 5),
    ("lat", 7),
    ("lon", 7),
)
#: Decimals of the numbers without a unit: shares, ratios, g-levels, damping ratios.
DIMENSIONLESS_DECIMALS = 4
#: Significant digits of a fatigue damage or moment (a damage of one cycle is small:
#: decimals would round it away).
DAMAGE_SIGNIFICANT = 6
#: Names that are times or counts written as read, never rounded.
UNROUNDED = ("time", "start", "end", "seconds")
#: How every text file and screen spells a boolean: the per-second CSV's (Arrow's) form.
TRUE_TEXT, FALSE_TEXT = "true", "false"
# The names the cycles CSV's rule had before it was everyone's (tests and tools use them).
CSV_DIGITS = dict(UNIT_DECIMALS)
CSV_DIGITS_DIMENSIONLESS = DIMENSIONLESS_DECIMALS
CSV_DAMAGE_SIGNIFICANT = DAMAGE_SIGNIFICANT

_QUALIFIERS = (*(f"_{p}" for p in POSITIONS), "_rack", "_pitch", "_low", "_high")


def _base_name(name: str) -> str:
    """``name`` without its position, series or band (``min_stroke_m_LF`` is
    ``min_stroke_m``; ``rut_depth_m_low`` is ``rut_depth_m``)."""
    for qualifier in _QUALIFIERS:
        if name.endswith(qualifier) and len(name) > len(qualifier):
            return name[: -len(qualifier)]
    return name


def csv_significant(name: str) -> int | None:
    """The significant digits the float column ``name`` is written to
    (:data:`DAMAGE_SIGNIFICANT` for a damage or a moment), None where :func:`csv_digits`
    says."""
    base = _base_name(name)
    damage = name.startswith("damage") or "_damage" in name or base in ("damage", "moment")
    return DAMAGE_SIGNIFICANT if damage else None


def csv_digits(name: str) -> int | None:
    """The decimals the precision rule (:data:`UNIT_DECIMALS`) gives the number named
    ``name`` (None for :data:`UNROUNDED` names, times and counts written as read, and
    for a damage, written to :data:`DAMAGE_SIGNIFICANT` significant digits:
    :func:`csv_significant`)."""
    if name in UNROUNDED or csv_significant(name) is not None:
        return None
    base = _base_name(name)
    for suffix, digits in UNIT_DECIMALS:
        if base.endswith(suffix) or (suffix == "strain" and "strain" in base):
            return digits
    return DIMENSIONLESS_DECIMALS


def round_number(value: float, name: str) -> float:
    """``value`` rounded as the precision rule says for ``name`` (a negative zero made
    zero; NaN and infinities as they are)."""
    if value != value or value in (float("inf"), float("-inf")):
        return value
    figures = csv_significant(name)
    if figures is not None:
        return float(f"{value:.{figures - 1}e}") + 0.0
    digits = csv_digits(name)
    return value if digits is None else float(np.round(value, digits)) + 0.0


def rounded(value, name: str = ""):
    """``value`` with every float in it rounded by the precision rule
    (:func:`round_number`) for the key it sits under: a mapping's values by their keys
    (those keyed by position, ``LF`` ..., by the mapping's own name), a list's items by
    the list's; integers, booleans and text as they are."""
    if isinstance(value, bool | np.bool_):
        return value
    if isinstance(value, float | np.floating):
        return round_number(float(value), name)
    if isinstance(value, Mapping):
        return {
            k: rounded(v, name if k in POSITIONS or not isinstance(k, str) else k)
            for k, v in value.items()
        }
    if isinstance(value, list | tuple):
        return [rounded(v, name) for v in value]
    return value


def number_text(value, name: str = "") -> str:
    """One number as every text of haulcli writes it: rounded by the precision rule for
    ``name`` (:func:`csv_digits`), in positional form (``0.0000503``, never ``5.03e-05``;
    a damage in exponent form, ``7.60776e-12``), a whole float with ``.0``, never
    ``-0.0``; booleans :data:`TRUE_TEXT`/:data:`FALSE_TEXT`; None and NaN blank."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return TRUE_TEXT if value else FALSE_TEXT
    if isinstance(value, int | np.integer):
        return str(int(value))
    value = float(value)
    if value != value:
        return ""
    if value in (float("inf"), float("-inf")):
        return "inf" if value > 0 else "-inf"
    value = round_number(value, name)
    if csv_significant(name) is not None:
        return repr(value)
    digits = csv_digits(name)
    if digits is None:
        return repr(value)
    return np.format_float_positional(value, precision=digits, unique=True, trim="0")


#: The unit a column's name ends in, as a header shows it (``payload_t [t]``), longest
#: first (the suffixes of :data:`UNIT_DECIMALS`); a name without one has no unit.
UNIT_LABELS = (
    ("_kn_s_per_m", "kN·s/m"),
    ("_kn_per_m", "kN/m"),
    ("_m_per_cycle", "m/cycle"),
    ("_m_per_day", "m/day"),
    ("_kpa", "kPa"),
    ("_psi", "psi"),
    ("_bar", "bar"),
    ("_mpa", "MPa"),
    ("tkph", "t·km/h"),
    ("_kn", "kN"),
    ("_t", "t"),
    ("_pct", "%"),
    ("_percent", "%"),
    ("_kmh", "km/h"),
    ("_km", "km"),
    ("_m2", "m²"),
    ("_hz", "Hz"),
    ("_s", "s"),
    ("_m", "m"),
    ("lat", "°"),
    ("lon", "°"),
)
#: kPa in one of each unit a user may read pressures in (``--display-units``).
PRESSURE_UNITS = {"kpa": 1.0, "psi": 6.894757293168361, "bar": 100.0}


def unit_of(name: str) -> str:
    """The unit of the number named ``name`` (``kPa`` for ``travel_pressure_kpa_LF``),
    blank for a number without one."""
    base = _base_name(name)
    for suffix, label in UNIT_LABELS:
        if base.endswith(suffix) or base == suffix.lstrip("_"):
            return label
    return ""


def display_pressure(name: str, value, unit: str = "kpa"):
    """A pressure column's name and value in the user's ``unit`` (``psi``, ``bar`` or
    ``kpa``: :data:`PRESSURE_UNITS`): ``peak_pressure_kpa`` 26965.5 is
    ``peak_pressure_psi`` 3911.0 in psi; any other column as it is."""
    if unit == "kpa" or "_kpa" not in name:
        return name, value
    renamed = name.replace("_kpa", f"_{unit}")
    if isinstance(value, int | float) and not isinstance(value, bool):
        value = value / PRESSURE_UNITS[unit]
    return renamed, value


def formatted(value, fmt: str) -> str:
    """``value`` by the format ``fmt`` (``{:+.4f}``), with no sign on a value it rounds to
    zero (``0.0000``, never ``-0.0000``, nor ``+0.0000``)."""
    text = fmt.format(value)
    if text[:1] in "+-" and not any(c in "123456789" for c in text):
        text = text[1:]
    return text


def display_value(value, name: str = "") -> str:
    """A value as a person reads it on a screen or in a report: a number as
    :func:`number_text` rounds it for ``name``, with thousands separators
    (``26,965.5``); ``yes``/``no`` for a boolean; ``–`` for None and NaN; a mapping as
    ``LF 2,020, RF 2,020`` (each value by its key's unit: ``name`` with the key), a list
    ``;``-joined; text as it is. Never a Python repr (``True``, ``{'LF': 2020.0}``,
    ``-0.0000``)."""
    if value is None or (isinstance(value, float) and value != value):
        return "–"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, Mapping):
        return ", ".join(f"{k} {display_value(v, name)}" for k, v in value.items())
    if isinstance(value, list | tuple):
        return "; ".join(display_value(v, name) for v in value)
    if isinstance(value, int | np.integer):
        return f"{int(value):,}"
    if isinstance(value, float | np.floating):
        text = number_text(value, name)
        if "e" in text or "n" in text:  # a damage's exponent form, inf
            return text
        sign, digits = ("-", text[1:]) if text.startswith("-") else ("", text)
        whole, _, decimals = digits.partition(".")
        whole = f"{sign}{int(whole or 0):,}"
        return whole if decimals in ("", "0") else f"{whole}.{decimals}"
    return str(value)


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


def __getattr__(name: str):
    # TIME_TYPE is built on first use, so importing the contract does not load pyarrow.
    if name == "TIME_TYPE":
        return time_type()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


def parse_time(text: str, time_kind: str, what: str = "time", field: str | None = None) -> float:
    """The inverse of :func:`format_time`: a time as a user writes it, in log seconds.

    ISO 8601 for timestamped logs (UTC where it has no offset), seconds for logs timed
    in seconds; ``what`` names the option or column in the message, ``field`` the
    option's keyword the error carries.

    Raises
    ------
    UsageError
        The text is not a time of the log's kind.
    """
    from haulcli.errors import UsageError

    if time_kind == "seconds":
        try:
            return float(text)
        except ValueError:
            raise UsageError(
                f"{what} {text!r}: this log is timed in seconds; give seconds", field=field
            ) from None
    import pandas as pd

    try:
        stamp = pd.Timestamp(text)
    except ValueError:
        raise UsageError(
            f"{what} {text!r}: expected an ISO 8601 time such as 2024-03-04T06:05:00Z",
            field=field,
        ) from None
    stamp = stamp.tz_localize("UTC") if stamp.tzinfo is None else stamp
    return stamp.timestamp()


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
    time: str | None
    """``timestamp`` or ``seconds``; None: no time in the log is usable."""
    channels: list[str]
    rows_read: int
    rate_hz: float | None
    first: Any
    last: Any
    read: dict[str, Any]
    """The read options the log was read with, every one (``--units`` ... ``--sheet``)."""
    interval_s: float
    """A trend export's: the length of its intervals. [s]"""
    intervals: int
    """A trend export's: how many intervals it holds."""
    parameters: dict[str, str | None]
    """A trend export's: each parameter it names, to the channel read from it (None: not
    read)."""
    date_order: str | None
    """A trend export's: how day-month dates were read where nothing told their order."""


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
        "ground_profile": str | None,
        "ground_profile_hash": str | None,
        "bands": bool,
        "ground_mode": str | None,
        "pass": int,
        "max_gap_s": float,
        "bottoming_threshold_m": float,
        "damping_frequency_hz": float,
        "standing_speed_kmh": float | None,
        "target_payload_t": float,
        "balance": bool,
        "cycle_columns": bool,
        # Where P_u came from (--reference: "profile" or "log"), and the P_u used per
        # position. [kPa]
        "reference": str,
        "reference_pressure_kpa": dict[str, float | None],
        # The road tally (--road), its grid's cell edge [m], what the log's positions
        # are (None: it has none) and their coordinate system.
        "road": bool,
        "segment_m": float,
        "location": str | None,
        "crs": str | None,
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
    unplaced_seconds: int
    intervals: int  # a trend export's intervals
    standing_intervals: int  # a trend export's intervals spent standing (oil sand)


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
    max_ground_strain_total: float | None
    max_ground_strain_permanent: float | None
    max_rut_depth_m: float | None
    # When each extreme happened (a time as format_time writes it; None: no extreme).
    min_stroke_m_at: str | float | None
    max_pressure_kpa_at: str | float | None
    max_g_level_at: str | float | None
    max_suspension_strain_at: str | float | None
    max_tire_strain_at: str | float | None
    max_total_strain_at: str | float | None
    max_sinkage_m_at: str | float | None
    max_ground_stress_kpa_at: str | float | None
    max_ground_strain_total_at: str | float | None
    max_ground_strain_permanent_at: str | float | None
    max_rut_depth_m_at: str | float | None
    # With bands: the largest value of each band end.
    max_ground_strain_total_low: float | None
    max_ground_strain_total_high: float | None
    max_ground_strain_permanent_low: float | None
    max_ground_strain_permanent_high: float | None
    max_rut_depth_m_low: float | None
    max_rut_depth_m_high: float | None
    bottoming_events: int
    bottoming_seconds: int
    topping_out_seconds: int


class EventsSummary(TypedDict):
    """How many bottoming-out events, and the worst few (the events file has all)."""

    count: int
    worst: list[dict]


class CyclePayload(TypedDict):
    """The loads of a log's cycles, from the struts, against the on-board channel."""

    loads: int
    mean_t: float | None
    min_t: float | None
    max_t: float | None
    onboard_cycles: int
    onboard_diff_pct: float | None
    """(Σ strut payload − Σ on-board payload) / Σ on-board, over the cycles with both. [%]"""
    profile_note: str | None
    """Where the struts and the on-board payload disagree by more than an uncalibrated
    payload meter does (:data:`haulcli.pipeline.cycles.table.PROFILE_MISMATCH_PCT`): that
    the truck profile may not be this truck's, and what to pass; else None."""


class PayloadPolicy(TypedDict, total=False):
    """The 10/10/20 policy over a set of loads (``pipeline.policy.payload_policy``)."""

    loads: int
    target_t: float
    mean_t: float | None
    mean_percent: float | None
    over_110: int
    over_120: int
    over_110_share: float | None
    verdict: str | None
    failed: list[str]


class StrutHealth(TypedDict):
    """One strut over the cycles: its state and the evidence (``pipeline.policy``)."""

    state: str | None
    cycles: int
    cycles_out_of_band: int
    charge_ratio: float | None
    partner_ratio: float | None
    payload_ratio: float | None
    first_charge_ratio: float | None
    last_charge_ratio: float | None
    first_empty_stroke_m: float | None
    last_empty_stroke_m: float | None
    first_cycle: int | None
    last_cycle: int | None
    recent_charge_ratio: float | None
    recent_payload_ratio: float | None
    short_since: int | None


class CycleTkph(TypedDict):
    """Tire TKPH: the rating, the largest per position, how many cycles went above the
    rating (their ``tkph_over_rated`` in the cycles file names the positions)."""

    rated: float | None
    max: dict[str, float | None]
    over_rated_cycles: int


class HeavyLoad(TypedDict):
    """One of the heaviest loads (a counted load: its loading in the log)."""

    cycle: int
    start: Any
    partial: bool
    payload_t: float
    onboard_payload_t: float | None
    policy: str | None


class SmallStroke(TypedDict):
    """One of the cycles with the smallest stroke, at the position that had it."""

    cycle: int
    start: Any
    partial: bool
    position: str
    min_stroke_m: float
    bottoming_s: int | None


class WorstCycles(TypedDict):
    """The worst few cycles (:data:`WORST_CYCLES` of each; the cycles file has all):
    ``heaviest``, the heaviest loads, heaviest first; ``smallest_stroke``, the cycles
    with the smallest stroke of any position, smallest first; ties by cycle order."""

    heaviest: list[HeavyLoad]
    smallest_stroke: list[SmallStroke]


class LogCounter(TypedDict):
    """The log's own cycle counter against the loading starts found."""

    steps: int
    loading_starts: int
    agreeing: int
    tolerance_s: float


class PayloadCalibration(TypedDict):
    """The factor the cycles' payloads carry, and where it came from."""

    requested: str  # --payload-calibration: "profile" | "onboard"
    factor: float
    source: str  # "profile" | "onboard": where the factor used came from
    standard_error: float | None
    cycles: int | None  # loads fitted (onboard)
    rejected: int | None  # outliers left out (onboard)
    note: str | None  # why onboard fell back to the profile's factor


class CycleLevels(TypedDict):
    """The empty and loaded levels the cycles were judged against (``pipeline.cycles.
    levels``): learned from the log (``source`` ``log``) or the profile's."""

    source: str
    seconds: int
    empty_kn: float
    loaded_kn: float
    span_t: float
    quiet_kpa: float | None
    empty_pressure_kpa: dict[str, float | None]
    standing_empty_pressure_kpa: dict[str, float | None]


class CyclesSummary(TypedDict, total=False):
    """The haul cycles found in the log, summed up: its size does not grow with the log's
    length. Every cycle's row is in ``<stem>.cycles.parquet`` and ``<stem>.cycles.csv``
    (:func:`cycle_rows` reads them). A trend export whose intervals are too long for
    cycles has ``count`` 0 and the ``note`` saying so, nothing else."""

    count: Required[int]
    note: str
    whole: int
    partial: int
    seconds: dict[str, int] | None
    """Seconds in each state; None for a trend export (an interval mixes states)."""
    levels: CycleLevels
    payload: CyclePayload
    payload_calibration: PayloadCalibration
    policy: PayloadPolicy
    badly_placed_cycles: int
    struts: dict[str, StrutHealth]
    tkph: CycleTkph
    log_counter: LogCounter | None
    worst: WorstCycles


class FatigueCurve(TypedDict):
    """The S-N curve damage is counted on (the truck profile's ``[fatigue]`` table)."""

    exponent: float
    reference_range_kn: float
    reference_cycles: float
    endurance_limit_kn: float | None
    calibrated: bool


class FatigueSeries(TypedDict):
    """One load series over the log (:mod:`haulcli.pipeline.fatigue`)."""

    seconds: int
    """Seconds counted: those with a valid sample of the series (``N_eq``)."""
    cycles: float
    """Rainflow cycles counted, a half cycle as 0.5."""
    largest_range_kn: float | None
    damage: float | None
    """Miner's sum on the curve: a *relative damage index* where it is not calibrated."""
    moment: float
    """``Σ n S^m`` over every cycle counted (no endurance limit). [kN^m]"""
    equivalent_range_kn: float | None
    """``(moment / seconds)^(1/m)``: the range that, once a second, does the damage."""
    damage_per_t: float | None
    """Damage per tonne hauled (the log's counted loads). [1/t]"""
    damage_per_km: float | None
    """Damage per kilometre driven. [1/km]"""


class FatigueSummary(TypedDict):
    """What the log cost the truck: rainflow cycles and damage per load series; every
    haul cycle's are in the cycles files and ``<stem>.damage.parquet``."""

    label: str
    """What a damage here is: ``relative damage index`` (the curve is not calibrated)
    or ``Miner damage``."""
    curve: FatigueCurve
    equivalent_cycles: str
    """``N_eq`` of the equivalent ranges: ``seconds``, each series' seconds counted."""
    tonnes: float | None
    """Payload hauled: the log's counted loads summed (None: no load). [t]"""
    km: float | None
    """Distance driven, the ground speed integrated (None: no speed). [km]"""
    series: dict[str, FatigueSeries]


class OutputRecord(TypedDict):
    """One output file as it was written: what an up-to-date check verifies it by."""

    bytes: int
    sha256: str
    """``sha256:<hex>`` of its bytes (:func:`file_hash`)."""


class Summary(TypedDict, total=False):
    """``<stem>.summary.json``, in key order."""

    schema_version: int
    input: InputInfo
    parameters: Parameters | None
    quality: Quality
    resolution: dict
    """A trend export's: its interval, and what can and cannot be said at it
    (:mod:`haulcli.pipeline.intervals`)."""
    positions: dict[str, PositionSummary]
    events: EventsSummary
    cycles: CyclesSummary
    fatigue: FatigueSummary
    problems: list[dict]
    outputs: dict[str, OutputRecord]
    """Every other file of the set written with it, by name: its size and hash when
    written (schema 10 on), so a file changed, truncated or copied over since is found
    (:func:`haulcli.fleet.worker.up_to_date`)."""


def summary(
    input_info: InputInfo,
    quality: Quality,
    problems: list[dict],
    parameters: Parameters | None = None,
    positions: dict[str, PositionSummary] | None = None,
    events: list[dict] | None = None,
    cycles: CyclesSummary | None = None,
    fatigue: FatigueSummary | None = None,
) -> Summary:
    """The one place a summary is assembled (a failed log has no parameters or positions),
    its results' numbers rounded by the precision rule (:func:`rounded`; the parameters
    as given)."""
    out: Summary = {"schema_version": SCHEMA_VERSION, "input": input_info}
    out["parameters"] = parameters  # the inputs as given: what a re-run is checked against
    out["quality"] = rounded(quality)
    if positions is not None:
        out["positions"] = rounded(positions)
    if events is not None:
        out["events"] = {"count": len(events), "worst": rounded(worst_events(events))}
    if cycles is not None:
        out["cycles"] = rounded(cycles)
    if fatigue is not None:
        out["fatigue"] = rounded(fatigue)
    out["problems"] = problems
    return out


#: Text a spreadsheet would take for a formula (OWASP's CSV injection): a cell beginning
#: with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return ...
FORMULA_START = r"^[=+\-@\t\r]"
#: ... unless it is a plain number (``-12.5``, ``+3``, ``1e-05``), which a spreadsheet
#: reads as the number it is.
PLAIN_NUMBER = r"^[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?$"
_FORMULA_START, _PLAIN_NUMBER = re.compile(FORMULA_START), re.compile(PLAIN_NUMBER)


def spreadsheet_text(value):
    """A cell of a CSV haulcli writes for people, safe to open in a spreadsheet: text a
    spreadsheet would run as a formula (:data:`FORMULA_START`, not a plain number)
    gets a single quote in front (``'=HYPERLINK(...)``), which a spreadsheet shows as
    text; anything else (numbers, plain text) is returned as it is. Every CSV writer
    calls it (:func:`haulcli.io.writers.rows_csv`, :func:`haulcli.io.writers.csv_cells`
    with the same patterns); :func:`csv_cell` reads such a cell back."""
    if isinstance(value, str) and _FORMULA_START.match(value) and not _PLAIN_NUMBER.match(value):
        return "'" + value
    return value


def spreadsheet_value(text: str) -> str:
    """A text cell of a haulcli CSV as it was before :func:`spreadsheet_text`."""
    if text.startswith("'") and _FORMULA_START.match(text[1:]):
        if not _PLAIN_NUMBER.match(text[1:]):
            return text[1:]
    return text


def csv_cell(text: str | None):
    """A cell of an output CSV as the summary holds it: None (blank), bool, int, float
    or text (as it was before :func:`spreadsheet_text`)."""
    if text is None or text == "":
        return None
    text = spreadsheet_value(text)
    if text in (TRUE_TEXT, FALSE_TEXT, "True", "False"):  # and an earlier haulcli's
        return text in (TRUE_TEXT, "True")
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def cycle_rows(
    summary: Mapping[str, Any], outputs: LogOutputs, limit: int | None = None
) -> list[dict]:
    """A log's cycle rows as dicts keyed by :data:`CYCLE_COLUMNS`, valued as
    ``<stem>.cycles.csv`` reads (:func:`csv_cell`; times as :func:`format_time` writes
    them), from its ``<stem>.cycles.parquet`` (else, from an earlier haulcli, its
    ``<stem>.cycles.csv``) beside the summary in ``outputs``.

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
    """A log's ``<stem>.cycles.parquet`` as an Arrow table (:func:`cycles_schema`): its
    first ``limit`` cycles, the ``columns`` named (default all); None where there is no
    such file or it cannot be read."""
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
    """The rows of a cycles table (:func:`cycles_schema`) as dicts, valued as
    :func:`cycle_rows` gives them: times written as :func:`format_time` writes them,
    blanks None."""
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
