"""Column resolution: which column of a log is each channel, and in which unit.

Pure functions of the header line and the options (``--map``, ``--units``); nothing here
reads a file. A :class:`ColumnPlan` is what a reader needs to know before it reads a row.
Problems that stop the reading are raised as :class:`~haulcli.io.validation.ReadError`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from haulcli.errors import HaulError, UsageError
from haulcli.io.columns import OPTIONAL_CHANNELS, PRESSURE_UNITS, fold
from haulcli.io.validation import ReadError
from haulcli.profiles import POSITIONS

#: Channels ``--map`` may name, as spelled in the output.
MAPPABLE = (*POSITIONS, "time", "date", *OPTIONAL_CHANNELS)
#: Channels each layout cannot do without.
NEEDED = {"wide": ("time", *POSITIONS), "long": ("time", "field", "value")}
#: Unit of a pressure whose header and ``--units`` state none.
DEFAULT_UNIT = "kpa"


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
    """The ``--units`` option, lower case."""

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
                f"--map {pair!r}: expected CHANNEL=COLUMN with CHANNEL one of "
                f"{', '.join(known.values())}"
            )
        mapping[channel] = column
    return mapping


def units_option(units: str | None) -> str | None:
    """The ``--units`` option checked and in lower case (None when not given)."""
    option = units.lower() if units else None
    if option and option not in PRESSURE_UNITS:
        raise UsageError(f"--units {units!r}: expected one of {', '.join(PRESSURE_UNITS)}")
    return option


def looks_long(headers: Sequence[str]) -> bool:
    """A long export: field and value columns, and no pressure column of its own."""
    channels = {fold(h)[0] for h in headers}
    return {"field", "value"} <= channels and not set(POSITIONS) & channels


def pressure_unit(channel: str, stated: str | None, option: str | None) -> str:
    """The unit of a pressure: as its header states, else ``--units``, else kPa."""
    if stated and option and stated != option:
        raise ReadError("unit", f"{channel}: the header says {stated} but --units says {option}")
    return stated or option or DEFAULT_UNIT


def field_channel(name: str, option: str | None) -> tuple[str | None, str | None]:
    """A long log's field name as (channel, unit); (None, None) for a field not read."""
    channel, stated = fold(name)
    if channel in POSITIONS:
        return channel, pressure_unit(channel, stated, option)
    if channel in OPTIONAL_CHANNELS:
        return channel, None
    return None, None


def resolve(
    headers: Sequence[str], column_map: Mapping[str, str] | None = None, units: str | None = None
) -> ColumnPlan:
    """Map headers to channels: aliases, then ``--map``; units; refuse what is missing.

    Raises
    ------
    ReadError
        A mapped column that is not there, two columns for one channel, a needed channel
        without a column (all ``missing-column``), or a header unit contradicting
        ``--units`` (``unit``).
    """
    option = units_option(units)
    column_map = dict(column_map or {})
    layout = "long" if looks_long(headers) else "wide"
    found: dict[str, list[str]] = {}
    stated: dict[str, str] = {}
    ignored: list[str] = []
    for header in headers:
        channel, unit = fold(header)
        if channel in column_map:
            continue  # --map decides this channel
        if channel is None:
            ignored.append(header)
            continue
        found.setdefault(channel, []).append(header)
        if unit:
            stated[header] = unit
    for channel, column in column_map.items():
        if column not in headers:
            raise ReadError(
                "missing-column",
                f"--map {channel}={column}: no column {column!r} (columns: {', '.join(headers)})",
            )
        found[channel] = [column]
        if column in ignored:
            ignored.remove(column)
        unit = fold(column)[1]
        if unit:
            stated[column] = unit
    for channel, columns in found.items():
        if len(columns) > 1:
            raise ReadError(
                "missing-column",
                f"{len(columns)} columns read as {channel}: "
                f"{', '.join(columns)}; pick one with --map {channel}=COLUMN",
            )
    missing = [c for c in NEEDED[layout] if c not in found]
    if missing:
        raise ReadError(
            "missing-column",
            f"no {', '.join(missing)} column "
            f"(columns: {', '.join(headers)}); name them with --map CHANNEL=COLUMN",
        )
    columns = {c: found[c][0] for c in found if c != "name" or layout == "long"}
    plan_units = {}
    if layout == "wide":
        plan_units = {p: pressure_unit(p, stated.get(columns[p]), option) for p in POSITIONS}
    return ColumnPlan(
        layout, MappingProxyType(columns), MappingProxyType(plan_units), tuple(ignored), option
    )
