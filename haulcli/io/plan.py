"""Column resolution: which column of a log is each channel, and in which unit.

Pure functions of the header line and the options (``--map``, ``--units``); nothing here
reads a file. A :class:`ColumnPlan` is what a reader needs to know before it reads a row.
Problems that stop the reading are raised as :class:`~haulcli.io.validation.ReadError`.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

from haulcli.errors import HaulError, UsageError
from haulcli.io.columns import (
    CHANNEL_KIND,
    OPTIONAL_CHANNELS,
    UNIT_ALIASES,
    UNITS,
    fold,
    is_unit_text,
    spelling,
    stated_unit,
    unit_of,
    words,
)
from haulcli.io.formats.trend import looks_trend
from haulcli.io.validation import ReadError
from haulcli.profiles import POSITIONS

#: Channels ``--map`` may name, as spelled in the output.
MAPPABLE = (*POSITIONS, "time", "date", *OPTIONAL_CHANNELS)
#: Channels each layout cannot do without (a wide log needs one position at least).
NEEDED = {"wide": ("time",), "long": ("time", "field", "value")}
#: Unit of a pressure whose header and ``--units`` state none.
DEFAULT_UNIT = "kpa"
#: Units of the other channels whose header and ``--units`` state none.
DEFAULT_UNITS = {"pressure": DEFAULT_UNIT, "speed": "km/h", "payload": "t"}


@dataclass(frozen=True)
class ColumnPlan:
    """What each column of a log is.

    ``columns`` maps channel (LF..RR, time, date, speed, payload, cycle; name, field and
    value in the long layout) to its column, in the order the log report lists them;
    ``units`` maps each position to its pressure unit (wide layout; a long log states
    its units in its field names, see :func:`field_channel`).
    """

    layout: str
    """``wide`` (a column per channel) or ``long`` (time, field, value rows)."""
    columns: Mapping[str, str]
    units: Mapping[str, str]
    ignored: tuple[str, ...]
    """Columns read as no channel, in header order."""
    option_units: str | None = None
    """The ``--units`` option's pressure unit, lower case."""
    missing: tuple[str, ...] = ()
    """Positions without a column (wide layout): read as blank, analysed without."""
    channel_units: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    """The unit of speed and payload, where the log has them (wide layout)."""
    time_unit: str | None = None
    """What the time's header states: ``s``, ``ms`` or ``utc``; None: nothing."""
    options: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    """Every ``--units`` option: kind (pressure, speed, payload) to unit."""
    unit_sources: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    """Where each position's pressure unit came from: ``header`` (its header or the
    units row), ``option`` (``--units``) or ``default`` (kPa)."""

    @property
    def read(self) -> list[str]:
        """The columns to read, each once, in plan order."""
        return list(dict.fromkeys(self.columns.values()))

    @property
    def channels(self) -> tuple[str, ...]:
        """The optional channels with a column of their own (the wide layout's)."""
        return tuple(c for c in OPTIONAL_CHANNELS if c in self.columns)


def parse_column_map(pairs: list[str] | None) -> dict[str, str]:
    """``["LR=Press 3", ...]`` to ``{"LR": "Press 3"}``; channels as in the output."""
    known = {c.lower(): c for c in MAPPABLE}
    mapping = {}
    for pair in pairs or []:
        key, sep, column = pair.partition("=")
        channel = known.get(key.strip().lower())
        if not sep or not column or channel is None:
            raise HaulError(
                f"column_map {pair!r}: expected CHANNEL=COLUMN with CHANNEL one of "
                f"{', '.join(known.values())}",
                field="column_map",
            )
        mapping[channel] = column
    return mapping


#: What ``--units`` takes, for messages.
UNITS_HELP = (
    "a pressure unit (kpa, psi, bar, mpa) or CHANNEL=UNIT: pressure=psi, "
    "speed=km/h|mph|m/s, payload=t|tons|long-tons|kg"
)


def unit_option(value: str) -> tuple[str, str]:
    """One ``--units`` value as (kind, unit): ``psi``, ``speed=mph``, ``payload=tons``.

    Raises UsageError for anything else, listing what is taken.
    """
    key, sep, unit = str(value).strip().partition("=")
    kind = key.strip().lower() if sep else "pressure"
    spelled = "".join(words(unit if sep else key))
    if kind in CHANNEL_KIND and CHANNEL_KIND[kind] == "pressure":
        kind = "pressure"  # LF=psi reads as pressure=psi
    if kind not in UNITS:
        raise UsageError(f"units {value!r}: expected {UNITS_HELP}", field="units")
    found = UNIT_ALIASES[kind].get(spelled) or (spelled if spelled in UNITS[kind] else None)
    if found is None:
        known = ", ".join(UNITS[kind])
        raise UsageError(
            f"units {value!r}: {kind} units are {known} (expected {UNITS_HELP})", field="units"
        )
    return kind, found


def unit_options(units) -> dict[str, str]:
    """Every ``--units`` value (a string, several, or a mapping) as kind to unit."""
    if not units:
        return {}
    if isinstance(units, Mapping):
        units = [f"{k}={v}" for k, v in units.items()]
    elif isinstance(units, str):
        units = [units]
    options: dict[str, str] = {}
    for value in units:
        kind, unit = unit_option(value)
        if options.get(kind, unit) != unit:
            raise UsageError(
                f"units: two {kind} units given ({options[kind]} and {unit})", field="units"
            )
        options[kind] = unit
    return options


def looks_like_header(cells: Sequence, mapped: Collection[str] = ()) -> bool:
    """Whether a line (or sheet row) is a log's header: a time column and a strut
    pressure (or a long export's field and value columns), by the header aliases, or
    every column ``--map`` names. A preamble line above the header, a cover sheet's
    ``Report | VIMS export``, is none."""
    names = [str(c).strip() for c in cells if c is not None and str(c).strip()]
    if len(names) < 2:
        return False
    if mapped and set(mapped) <= set(names):
        return True
    channels = {fold(n)[0] for n in names} | {c for c in MAPPABLE if c in mapped}
    timed = "time" in channels or "time" in mapped
    if timed and "field" in channels and not set(POSITIONS) & channels:
        if looks_trend(names):  # a trend export: ReadTime, Parameter, Min, Max, Mean ...
            return True
    return timed and bool(set(POSITIONS) & channels or {"field", "value"} <= channels)


def units_row(cells: Sequence) -> list[str] | None:
    """The cells of a units row under the header (``s | kPa | kPa | km/h | t``), each a
    unit's text or ``""``; None where the row is data (or anything else): every filled
    cell must be a unit's spelling, and a pressure unit among them."""
    texts = ["" if c is None else str(c).strip() for c in cells]
    filled = [t for t in texts if t]
    if not filled or not all(is_unit_text(t) for t in filled):
        return None
    if not any(UNIT_ALIASES["pressure"].get(spelling(t)) for t in filled):
        return None
    return texts


def looks_long(headers: Sequence[str]) -> bool:
    """A long export: field and value columns, and no pressure column of its own."""
    channels = {fold(h)[0] for h in headers}
    return {"field", "value"} <= channels and not set(POSITIONS) & channels


def channel_unit(channel: str, stated: str | None, option: str | None) -> str:
    """A channel's unit: as its header states, else ``--units``, else the default.

    A pressure takes ``--units`` over what its header states (a header that lies about
    the unit is fixed so; the pressures are then checked against physics, see
    :mod:`~haulcli.io.unit_check`); for speed and payload the two must agree.
    """
    if CHANNEL_KIND[channel] == "pressure" and option:
        return option
    if stated and option and stated != option:
        raise ReadError("unit", f"{channel}: the header says {stated} but --units says {option}")
    return stated or option or DEFAULT_UNITS[CHANNEL_KIND[channel]]


def unit_source(channel: str, stated: str | None, option: str | None) -> str:
    """Where a pressure's unit comes from: ``option``, ``header`` or ``default``."""
    if option:
        return "option"
    return "header" if stated else "default"


class UnitMap(dict):
    """Position to pressure unit, with where each came from (:attr:`sources`)."""

    def __init__(self, units=(), sources=None):
        super().__init__(units)
        self.sources: dict[str, str] = dict(sources or {})


def header_unit(channel: str, header: str, row_unit: str | None = None) -> str | None:
    """The unit ``header`` states for ``channel`` (else ``row_unit``, the units row's
    text for it); ReadError (``unit``) if it is unknown."""
    stated = stated_unit(header)
    if stated is None and row_unit:
        stated = "".join(words(row_unit)) or None
    unit, known = unit_of(channel, stated)
    if not known:
        kind = CHANNEL_KIND[channel]
        raise ReadError(
            "unit",
            f"{header}: unknown {kind} unit {stated!r} (haulcli converts "
            f"{', '.join(UNITS[kind])}); rename the column or give --units {kind}=UNIT",
            stated,
            header,
        )
    if channel in POSITIONS and unit is None:
        unit = fold(header)[1]
    return unit


def field_channel(name: str, option) -> tuple[str | None, str | None]:
    """A long log's field name as (channel, unit); (None, None) for a field not read.

    ``option`` is the ``--units`` pressure unit, or every ``--units`` option by kind.
    """
    options = option if isinstance(option, Mapping) else {"pressure": option}
    channel, _ = fold(name)
    if channel in POSITIONS or channel in ("speed", "payload"):
        unit = header_unit(channel, name)
        return channel, channel_unit(channel, unit, options.get(CHANNEL_KIND[channel]))
    if channel in OPTIONAL_CHANNELS:
        return channel, None
    return None, None


def _found(headers: Sequence[str], column_map: Mapping[str, str]):
    """Channel to the columns that fold to it (``--map`` first), and the ignored ones."""
    found: dict[str, list[str]] = {}
    ignored: list[str] = []
    for header in headers:
        channel, _ = fold(header)
        if channel in column_map:
            continue  # --map decides this channel
        if channel is None:
            ignored.append(header)
            continue
        found.setdefault(channel, []).append(header)
    for channel, column in column_map.items():
        if column not in headers:
            raise ReadError(
                "missing-column",
                f"--map {channel}={column}: no column {column!r} (columns: {', '.join(headers)})",
            )
        found[channel] = [column]
        if column in ignored:
            ignored.remove(column)
    for channel, columns in found.items():
        if len(columns) > 1:
            raise ReadError(
                "missing-column",
                f"{len(columns)} columns read as {channel}: "
                f"{', '.join(columns)}; pick one with --map {channel}=COLUMN",
            )
    return found, ignored


def resolve(
    headers: Sequence[str],
    column_map: Mapping[str, str] | None = None,
    units=None,
    header_units: Mapping[str, str] | None = None,
) -> ColumnPlan:
    """Map headers to channels: aliases, then ``--map``; units; refuse what is missing.

    ``units`` is the ``--units`` option: a pressure unit, or values such as ``speed=mph``
    (see :func:`unit_options`). ``header_units`` maps headers to the unit a units row
    under the header gives them (used where the header itself states none). A wide log
    missing some positions is read without them (:attr:`ColumnPlan.missing`); one
    without any is refused.

    Raises
    ------
    ReadError
        A mapped column that is not there, two columns for one channel, a needed channel
        without a column (all ``missing-column``), a header unit contradicting
        ``--units`` or one haulcli does not convert, on a channel it reads (``unit``).
    """
    options = unit_options(units)
    column_map = dict(column_map or {})
    layout = "long" if looks_long(headers) else "wide"
    found, ignored = _found(headers, column_map)
    missing = [c for c in NEEDED[layout] if c not in found]
    if layout == "wide" and not set(POSITIONS) & set(found):
        missing += list(POSITIONS)
    if missing:
        raise ReadError(
            "missing-column",
            f"no {', '.join(missing)} column "
            f"(columns: {', '.join(headers)}); name them with --map CHANNEL=COLUMN",
        )
    columns = {c: found[c][0] for c in found if c != "name" or layout == "long"}
    plan_units: dict[str, str] = {}
    channel_units: dict[str, str] = {}
    sources: dict[str, str] = {}
    if layout == "wide":
        for channel in (*POSITIONS, "speed", "payload"):
            if channel in columns:
                header = columns[channel]
                option = options.get(CHANNEL_KIND[channel])
                try:
                    stated = header_unit(channel, header, (header_units or {}).get(header))
                except ReadError:
                    if not (option and channel in POSITIONS):
                        raise
                    stated = None  # --units gives the pressure unit the header garbles
                unit = channel_unit(channel, stated, option)
                (plan_units if channel in POSITIONS else channel_units)[channel] = unit
                if channel in POSITIONS:
                    sources[channel] = unit_source(channel, stated, option)
    time_unit = header_unit("time", columns["time"], (header_units or {}).get(columns["time"]))
    return ColumnPlan(
        layout,
        MappingProxyType(columns),
        MappingProxyType(plan_units),
        tuple(ignored),
        options.get("pressure"),
        tuple(p for p in POSITIONS if p not in columns) if layout == "wide" else (),
        MappingProxyType(channel_units),
        time_unit,
        MappingProxyType(options),
        MappingProxyType(sources),
    )
