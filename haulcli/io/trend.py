"""Trend exports: one row per parameter per interval, read as intervals, never as seconds.

A VIMS trend export summarises each parameter over each interval (a minute, ten
minutes): ``ReadTime, Parameter, Samples, Min, Max, Mean, Median``, with times such as
``22/03/23 06:00`` (day first, minutes). A row is a summary of its interval, so this
reader keeps it one: :class:`TrendLog` gives, per interval, each channel's minimum,
maximum, mean and median and its number of samples, and nothing in between. What a
quantity's interval statistics follow from is the pipeline's business
(:mod:`haulcli.pipeline.intervals`).

The parameters are named as in the wide layout (``Left Front Suspension Cylinder``,
``Payload``, ``Ground Speed``) and recognised by the same aliases and units; any other
(``Engine Load``, ``Actual Gear (Transmission)``) is kept out of the way. The same layout
is read from CSV, Parquet and workbooks.

What a trend export can get wrong is reported as such: a row that cannot summarise an
interval (Samples 0, Min above Max, a mean or median outside them: ``trend-row``),
intervals missing (``gap``), a parameter missing in some intervals (``trend-missing``),
a repeated row (``duplicate-time``); each costs only its row.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from haulcli.errors import HaulError
from haulcli.io.columns import CHANNEL_KIND, UNITS, fold
from haulcli.io.formats.base import BATCH_ROWS, CSV_BLOCK_BYTES
from haulcli.io.formats.trend import STATS, trend_columns
from haulcli.io.unit_check import PLAUSIBLE_KPA
from haulcli.io.validation import PLAUSIBLE_CHANNELS, Problems, ReadError
from haulcli.profiles import POSITIONS

#: Channels a trend export is read for: the pressures, ground speed and payload.
CHANNELS = (*POSITIONS, "speed", "payload")


@dataclass
class Channel:
    """One channel's statistics per interval (NaN where its row is missing or dropped);
    pressures in kPa, speed in km/h, payload in t."""

    min: np.ndarray
    max: np.ndarray
    mean: np.ndarray
    median: np.ndarray
    samples: np.ndarray
    parameter: str
    unit: str | None


@dataclass
class TrendLog:
    """A trend export read whole: its intervals and each channel's statistics in them.

    Attributes
    ----------
    start : ndarray
        Each interval's start as read (epoch seconds, or log seconds). [s]
    length_s : ndarray
        Each interval's length: the time to the next interval, at most the export's
        interval (the last one's the export's). [s]
    interval_s : float
        The export's interval: the most common step between its times. [s]
    channels : dict
        Channel (``LF`` .. ``RR``, ``speed``, ``payload``) to its :class:`Channel`.
    """

    start: np.ndarray
    length_s: np.ndarray
    interval_s: float
    time_kind: str
    channels: dict[str, Channel]
    columns: dict[str, str]
    parameters: dict[str, str | None] = field(default_factory=dict)
    """Every parameter met, to the channel it is read as (None: kept out of the way)."""
    rows_read: int = 0
    format: str = "csv"
    dayfirst_assumed: bool = False
    """Day-month dates whose order nothing told, read day first (a trend export's form)."""

    @property
    def positions(self) -> list[str]:
        return [p for p in POSITIONS if p in self.channels]

    @property
    def units(self) -> dict[str, str | None]:
        return {c: ch.unit for c, ch in self.channels.items()}

    def __len__(self) -> int:
        return len(self.start)


class TrendExport(HaulError):
    """Raised on opening a trend export as a 1 Hz log: it is read as intervals
    (:func:`read_trend`), by the commands that can (``analyze``, ``check``). ``source``
    is the opened :class:`~haulcli.io.source.Source`, handed over to be read or closed."""

    def __init__(self, source):
        super().__init__(
            f"{source.path}: a trend export (one row per parameter per interval: "
            "ReadTime, Parameter, Min, Max, Mean ...), not a log of seconds; "
            "haulcli analyze and check read it as intervals"
        )
        self.source = source


def read_trend(
    source,
    problems: Problems,
    units=None,
    machine: str | None = None,
    time_options=None,
) -> TrendLog:
    """Read the trend export ``source`` (an opened :class:`~haulcli.io.source.Source`)
    whole; every problem into ``problems``, rows numbered as the file's lines.

    ``units`` is the ``--units`` option (a pressure unit for parameters whose name states
    none, or ``speed=mph`` and the like); ``time_options`` how times are read
    (:class:`~haulcli.io.time_forms.TimeOptions`).

    Raises
    ------
    ReadError
        A file with no usable interval, or without any strut pressure parameter.
    """
    from haulcli.io.convert import numbers
    from haulcli.io.time_forms import TimeOptions

    columns = trend_columns(source.headers)
    if columns is None:
        raise ReadError("missing-column", "not a trend export")
    table, rows = _table(source, columns, machine)
    parameters, met_units, channel_of = _parameters(table, columns, units)
    times, assumed = _times(
        table[columns["time"]].combine_chunks(), rows, columns["time"], problems,
        time_options or TimeOptions(),
    )  # fmt: skip
    decimal = getattr(source, "decimal", ".")
    scale = np.ones(table.num_rows)
    for channel, unit in met_units.items():
        if unit is not None:
            scale[channel_of == CHANNELS.index(channel)] = UNITS[CHANNEL_KIND[channel]][unit]
    stats = {}
    for stat in STATS:
        if stat in columns:
            values, _ = numbers(
                table[columns[stat]].combine_chunks(), rows, columns[stat], problems, decimal
            )
            stats[stat] = values if stat == "samples" else values * scale
        else:
            stats[stat] = np.full(table.num_rows, np.nan)
    keep = times.good & (channel_of >= 0)
    keep &= _check_rows(stats, channel_of, rows, problems, columns, keep)
    if not keep.any():
        raise ReadError("empty", "no trend row with a usable time and a strut pressure")
    seconds = times.seconds
    starts = np.unique(seconds[keep])
    interval = _interval(starts)
    length = np.minimum(np.diff(np.r_[starts, starts[-1] + interval]), interval)
    where = np.searchsorted(starts, seconds)
    named = (parameters, met_units)
    channels = _channels(starts, where, keep, channel_of, stats, rows, problems, columns, named)
    _report_gaps(starts, interval, problems, columns, assumed)
    _report_missing(channels, problems, columns)
    source.finish(problems)
    return TrendLog(
        starts,
        length,
        interval,
        times.kind or "seconds",
        channels,
        columns,
        parameters,
        int(table.num_rows),
        source.format,
        assumed,
    )


def _table(source, columns: dict[str, str], machine: str | None) -> tuple[pa.Table, np.ndarray]:
    """The export's rows (of ``machine``'s, where it names machines) and their 0-based
    rows; refused where it holds none, or several machines and no ``--machine``."""
    names = [c for c in source.headers if c in columns.values()]
    machine_column = next((h for h in source.headers if fold(h)[0] == "name"), None)
    if machine_column:
        names.append(machine_column)
    batches = list(source.batches(names, BATCH_ROWS, CSV_BLOCK_BYTES))
    table = pa.Table.from_batches(batches) if batches else None
    if table is None or table.num_rows == 0:
        raise ReadError("empty", "the trend export holds no rows")
    rows = np.arange(table.num_rows)
    if machine_column and machine is None:
        machines = [
            m
            for m in pc.unique(
                pc.utf8_trim_whitespace(
                    pc.cast(table[machine_column].combine_chunks(), pa.string())
                )
            ).to_pylist()
            if m
        ]
        if len(machines) > 1:  # never one truck's intervals mixed with another's
            raise ReadError(
                "unreadable",
                f"the trend export holds several machines ({', '.join(sorted(machines))}); "
                "pick one with --machine",
            )
    if machine_column and machine is not None:
        keep = pc.fill_null(
            pc.equal(pc.utf8_trim_whitespace(table[machine_column]), machine), False
        )
        table, rows = table.filter(keep), rows[np.asarray(keep, bool)]
    return table, rows


def _parameters(table: pa.Table, columns: dict[str, str], units):
    """Every parameter met, to the channel it is read as (None: not read); each channel's
    unit, as its parameter's name gives it; each row's channel (an index of
    :data:`CHANNELS`, -1 for none). Refused without a strut pressure parameter."""
    from haulcli.io.plan import field_channel, unit_options

    options = unit_options(units)
    parameters: dict[str, str | None] = {}
    met_units: dict[str, str | None] = {}
    text = pc.utf8_trim_whitespace(pc.cast(table[columns["field"]].combine_chunks(), pa.string()))
    encoded = pc.dictionary_encode(text)  # each parameter's name folded once, not per row
    names = encoded.dictionary.to_pylist()
    code_of_name = np.full(len(names) + 1, -1, dtype=np.int8)  # the last: a blank name
    for i, name in enumerate(names):
        if name is None:
            continue
        channel, unit = field_channel(name, options if options else None)
        if channel not in CHANNELS:
            channel = None
        parameters[name] = channel
        if channel is not None:
            met_units.setdefault(channel, unit)
            code_of_name[i] = CHANNELS.index(channel)
    if not set(POSITIONS) & set(met_units):
        found = ", ".join(sorted(n for n in parameters)) or "none"
        raise ReadError(
            "missing-column",
            f"no LF, RF, LR, RR parameter in the trend export (parameters: {found})",
        )
    indices = encoded.indices.fill_null(len(names)).to_numpy(zero_copy_only=False)
    channel_of = code_of_name[indices]
    return parameters, met_units, channel_of


def _channels(starts, where, keep, channel_of, stats, rows, problems: Problems, columns, named):
    """Each channel's statistics spread over the intervals (``where`` each row's), a
    second row of a channel for one interval dropped as a repeat; ``named`` the
    parameters and the channels' units (:func:`_parameters`)."""
    parameters, met_units = named
    channels: dict[str, Channel] = {}
    for channel in CHANNELS:
        mine = np.flatnonzero(keep & (channel_of == CHANNELS.index(channel)))
        if not mine.size:
            continue
        mine = mine[np.argsort(where[mine], kind="stable")]
        repeat = np.r_[False, where[mine][1:] == where[mine][:-1]]
        if repeat.any():
            problems.add_rows(
                "duplicate-time",
                f"a second row of {channel} for one interval (the repeat is dropped)",
                rows[mine[repeat]],
                column=columns["time"],
            )
        picked = mine[~repeat]
        slots = where[picked]

        def spread(values, at=slots, take=picked):
            out = np.full(len(starts), np.nan)
            out[at] = values[take]
            return out

        channels[channel] = Channel(
            spread(stats["min"]),
            spread(stats["max"]),
            spread(stats["mean"]),
            spread(stats["median"]),
            spread(stats["samples"]),
            next(n for n, c in parameters.items() if c == channel),
            met_units.get(channel),
        )
    return channels


def _times(column, rows, name: str, problems: Problems, options):
    """The rows' times, each distinct cell read once (a trend export repeats its time on
    every parameter's row); a cell that cannot be read is reported at its first row."""
    from dataclasses import replace

    from haulcli.io.time_forms import TimeForm
    from haulcli.io.times import TimeReader, Times

    encoded = pc.dictionary_encode(column) if not pa.types.is_timestamp(column.type) else None
    if encoded is None:
        return TimeReader(name, options, problems)(column, rows), False
    form = TimeForm(name, options)
    try:
        form.learn(encoded.dictionary)
    except ReadError:
        pass  # the reader below meets it again and reports it
    assumed = options.dayfirst is None and form.order_untold
    if assumed:  # no day above 12 tells: a VIMS trend export writes its dates day first
        options = replace(options, dayfirst=True)
    indices = encoded.indices.fill_null(-1).to_numpy(zero_copy_only=False)
    distinct = encoded.dictionary
    first = np.full(len(distinct), -1, dtype=np.int64)
    valid = indices >= 0
    order = np.flatnonzero(valid)[::-1]
    first[indices[order]] = order  # the last write wins: each cell's first row
    read = TimeReader(name, options, problems)(distinct, rows[np.maximum(first, 0)])
    seconds = np.where(valid, read.seconds[np.maximum(indices, 0)], np.nan)
    good = valid & read.good[np.maximum(indices, 0)]
    if (~valid).any():  # blank (null) time cells
        problems.add_rows("unreadable-time", "a blank time (the row dropped)", rows[~valid], name)
    return Times(None, seconds, good, read.kind), assumed


def _interval(starts: np.ndarray) -> float:
    """The export's interval: the most common step between its interval starts (60 s
    for one interval alone)."""
    steps = np.diff(starts)
    steps = steps[steps > 0]
    if not steps.size:
        return 60.0
    values, counts = np.unique(np.round(steps, 3), return_counts=True)
    return float(values[np.argmax(counts)])


def _check_rows(stats, channel_of, rows, problems: Problems, columns, keep) -> np.ndarray:
    """Rows that can summarise their interval; the others reported (``trend-row``,
    ``non-positive``, ``implausible``, ``missing-sample``)."""
    low, high, mean, median, samples = (
        stats[k] for k in ("min", "max", "mean", "median", "samples")
    )
    ok = np.ones(len(low), bool)
    checks = [
        (
            np.isnan(low) | np.isnan(high) | np.isnan(mean),
            "missing-sample",
            "a blank Min, Max or Mean (the row dropped)",
            "mean",
        ),
        (samples == 0, "trend-row", "Samples 0: the row summarises nothing (dropped)", "samples"),
        (low > high, "trend-row", "Min above Max (the row dropped)", "min"),
        (
            (mean < low) | (mean > high),
            "trend-row",
            "a Mean outside Min..Max (the row dropped)",
            "mean",
        ),
        (
            (median < low) | (median > high),
            "trend-row",
            "a Median outside Min..Max (the row dropped)",
            "median",
        ),
    ]
    pressure = (channel_of >= 0) & (channel_of < len(POSITIONS))
    checks.append(
        (
            pressure & (low <= 0),
            "non-positive",
            "a zero or negative pressure (the row dropped)",
            "min",
        )
    )
    # Far above what any strut holds (a pressure too low is the unit check's to judge).
    checks.append(
        (
            pressure & (high > PLAUSIBLE_KPA[1]),
            "implausible",
            f"a pressure above {PLAUSIBLE_KPA[1]:g} kPa (the row dropped)",
            "max",
        )
    )
    for channel in ("speed", "payload"):
        lo, hi = PLAUSIBLE_CHANNELS[channel]
        mine = channel_of == CHANNELS.index(channel)
        checks.append(
            (
                mine & ((low < lo) | (high > hi)),
                "implausible-channel",
                f"a {channel} out of range (the row dropped)",
                "max",
            )
        )
    for bad, kind, message, stat in checks:
        bad = bad & keep & ok
        if bad.any():
            values = stats[stat][bad]
            problems.add_rows(kind, message, rows[bad], columns.get(stat), values.tolist())
            ok &= ~bad
    return ok


#: A step between two intervals this long, in dates read day first because nothing told
#: the order, is the mark of month-first dates read the other way round. [s]
ORDER_JUMP_S = 20 * 86400.0


def _report_gaps(starts, interval, problems: Problems, columns, assumed: bool = False) -> None:
    steps = np.diff(starts)
    gaps = np.flatnonzero(steps > 1.5 * interval)
    for at in gaps[: problems.room("gap")]:
        missing = int(round(steps[at] / interval)) - 1
        hint = ""
        if assumed and steps[at] >= ORDER_JUMP_S:
            hint = (
                f"; the dates, read day first as a trend export writes them (no day above "
                f"12 told), jump {steps[at] / 86400:.0f} days: are they month first? "
                "(pass --monthfirst)"
            )
        problems.add(
            "gap",
            f"{missing:,} interval{'s' if missing != 1 else ''} missing ({steps[at]:,.0f} s "
            f"between two intervals of {interval:g} s){hint}",
            column=columns["time"],
            value=f"{steps[at]:.0f}",
        )
    if len(gaps) > problems.room("gap") >= 0:
        problems.counts["gap"] += len(gaps) - max(problems.room("gap"), 0)


def _report_missing(channels: Mapping[str, Channel], problems: Problems, columns) -> None:
    for values in channels.values():
        missing = int(np.isnan(values.mean).sum())
        if missing:
            problems.add(
                "trend-missing",
                f"{values.parameter} is missing in {missing} of {len(values.mean)} intervals "
                "(those intervals are analysed without it)",
                column=columns["field"],
                value=values.parameter,
                count=missing,
            )
