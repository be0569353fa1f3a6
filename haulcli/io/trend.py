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
from haulcli.io.validation import LISTED_PER_KIND, PLAUSIBLE_CHANNELS, Problems, ReadError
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
    batch_rows: int | None = None,
    block_bytes: int | None = None,
) -> TrendLog:
    """Read the trend export ``source`` (an opened :class:`~haulcli.io.source.Source`);
    every problem into ``problems``, rows numbered as the file's lines.

    ``units`` is the ``--units`` option (a pressure unit for parameters whose name states
    none, or ``speed=mph`` and the like); ``time_options`` how times are read
    (:class:`~haulcli.io.time_forms.TimeOptions`).

    The export is read a batch at a time (``batch_rows`` rows of Parquet or a workbook,
    ``block_bytes`` of CSV, :meth:`~haulcli.io.source.Source.batches`; by default
    :data:`BATCH_ROWS` and :data:`CSV_BLOCK_BYTES`), each batch's rows made numbers
    and its text let go (:class:`_Rows`), so the memory needed is the rows' numbers of
    the strut, speed and payload parameters (about 60 bytes a row) and each distinct
    time once, not the file's text; what is judged over the whole export (the machines,
    the time form, the intervals) is judged once every batch is in, and the problems are
    those, in the order, a read of the file whole reports.

    Raises
    ------
    ReadError
        A file with no usable interval, or without any strut pressure parameter.
    """
    from haulcli.io.time_forms import TimeOptions

    columns = trend_columns(source.headers)
    if columns is None:
        raise ReadError("missing-column", "not a trend export")
    names = [c for c in source.headers if c in columns.values()]
    machine_column = next((h for h in source.headers if fold(h)[0] == "name"), None)
    if machine_column:
        names.append(machine_column)
    read = _Rows(columns, machine_column, machine, units, getattr(source, "decimal", "."))
    batches = source.batches(names, batch_rows or BATCH_ROWS, block_bytes or CSV_BLOCK_BYTES)
    for batch in batches:
        read.add(batch)
    read.check()
    parameters, met_units = read.parameters, read.met_units
    times, assumed = read.times(problems, time_options or TimeOptions())
    read.recorded.replay(problems)
    stats, channel_of, rows = read.stats, read.channel_of, read.rows
    keep = times.good.copy()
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
    rows_read, kind = read.rows_read, times.kind or "seconds"
    del read, stats, channel_of, rows, keep, seconds, where, times
    _give_back()
    return TrendLog(
        starts,
        length,
        interval,
        kind,
        channels,
        columns,
        parameters,
        rows_read,
        source.format,
        assumed,
    )


def _give_back() -> None:
    """What the batches were read in, given back to the system: Arrow's pool keeps what
    it freed for its next allocations, and glibc's heap the room of the many arrays of a
    batch's size (``malloc_trim``), which would stay in the process's memory otherwise
    (some 250 MB after a year's export)."""
    import sys

    pa.default_memory_pool().release_unused()
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None).malloc_trim(0)
        except (OSError, AttributeError):  # not glibc
            pass


class _Recorded(Problems):
    """Problems met batch by batch, held until every batch is in and then added in the
    order a read of the whole export adds them (:meth:`replay`): by where they are met
    (a site: the blank times, then each statistic's text cells), then by message (in
    ``ranks``' order), then by row. Only the first :data:`LISTED_PER_KIND` rows of each
    are kept, with the count of all, so what is held is bounded whatever the export."""

    def __init__(self, sites: list[str], ranks: dict[str, int]):
        super().__init__("")
        self._sites: dict[str, dict] = {site: {} for site in sites}
        self._ranks = ranks
        self.site = sites[0]

    def room(self, kind: str) -> int:
        return LISTED_PER_KIND

    def add_rows(self, kind: str, message: str, rows, column=None, values=None) -> None:
        rows = np.asarray(rows)
        if not rows.size:
            return
        held = self._sites[self.site].setdefault(
            (kind, message, column), {"rows": [], "values": [], "count": 0, "have": 0}
        )
        take = max(LISTED_PER_KIND - held["have"], 0)
        if take:
            held["rows"].extend(rows[:take].tolist())
            if values is not None:
                held["values"].extend(list(values)[:take])
            held["have"] = len(held["rows"])
        held["count"] += len(rows)

    def replay(self, problems: Problems) -> None:
        for groups in self._sites.values():
            order = sorted(groups, key=lambda key: self._ranks.get(key[1], len(self._ranks)))
            for kind, message, column in order:
                held = groups[(kind, message, column)]
                values = held["values"] or None
                problems.add_rows(kind, message, held["rows"], column, values)
                problems.counts[kind] += held["count"] - held["have"]


class _Growing:
    """A numpy array appended to batch by batch, its room grown by half when full: one block
    of memory, given back whole when it grows, where a list of a batch's pieces joined
    at the end would need twice the room and leave the heap in pieces."""

    def __init__(self, dtype):
        self._data = np.empty(1 << 12, dtype)
        self._size = 0

    def append(self, values: np.ndarray) -> None:
        end = self._size + len(values)
        if end > len(self._data):
            grown = np.empty(max(end, len(self._data) * 3 // 2), self._data.dtype)
            grown[: self._size] = self._data[: self._size]
            self._data = grown
        self._data[self._size : end] = values
        self._size = end

    @property
    def values(self) -> np.ndarray:
        return self._data[: self._size]


class _Rows:
    """A trend export's rows, batch by batch (:meth:`add`), as what the reader needs of
    them: each parameter met and its channel, each time cell as an index into the
    distinct times (in the order they are first met, with their first rows), and, of the
    rows of a channel (:data:`CHANNELS`), their rows, channels and statistics as numbers.
    What a batch holds that is wanted of no other (its text) is let go with it."""

    def __init__(self, columns, machine_column, machine, units, decimal):
        from haulcli.io.convert import TEXT_MESSAGES
        from haulcli.io.plan import unit_options

        self.columns, self.machine_column, self.machine = columns, machine_column, machine
        self.options = unit_options(units)
        self.decimal = decimal
        self.parameters: dict[str, str | None] = {}
        self.met_units: dict[str, str | None] = {}
        self._code: dict[str, int] = {}  # a parameter's name to its channel's index, or -1
        self._machines: set[str] = set()
        self.total = 0  # rows read, of every machine
        self.rows_read = 0  # rows of the machine read
        self._cells = 0  # the batches' distinct time cells so far
        self._distinct_pieces: list = []  # each batch's distinct time cells, in order met
        self._first: list[np.ndarray] = []  # each one's first row
        self._stamped: list | None = None  # timestamp cells (Parquet): every row's kept
        self._all_rows: list[np.ndarray] = []
        kinds = {"rows": np.int64, "time": np.int64, "channel": np.int8}
        self._held = {
            k: _Growing(kinds.get(k, np.float64)) for k in ("rows", "time", "channel", *STATS)
        }
        sites = ["blank", *(f"numbers:{stat}" for stat in STATS)]
        self.recorded = _Recorded(sites, {m: i for i, m in enumerate(TEXT_MESSAGES)})

    def add(self, batch) -> None:
        """One batch's rows (of the machine's, where the export names machines)."""
        from haulcli.io.convert import numbers

        n = batch.num_rows
        rows = np.arange(self.total, self.total + n)
        self.total += n
        if self.machine_column:
            column = batch.column(self.machine_column)
            if self.machine is None:
                text = pc.utf8_trim_whitespace(pc.cast(column, pa.string()))
                self._machines.update(m for m in pc.unique(text).to_pylist() if m)
            else:
                keep = pc.fill_null(pc.equal(pc.utf8_trim_whitespace(column), self.machine), False)
                batch, rows = batch.filter(keep), rows[np.asarray(keep, bool)]
        self.rows_read += batch.num_rows
        if not batch.num_rows:
            return
        columns = self.columns
        channel_of = self._channel_of(batch.column(columns["field"]))
        mine = np.flatnonzero(channel_of >= 0)
        time = self._time_indices(batch.column(columns["time"]), rows)
        scale = np.ones(batch.num_rows)
        for channel, unit in self.met_units.items():
            if unit is not None:
                scale[channel_of == CHANNELS.index(channel)] = UNITS[CHANNEL_KIND[channel]][unit]
        held = self._held
        for stat in STATS:
            if stat in columns:
                self.recorded.site = f"numbers:{stat}"
                values, _ = numbers(
                    batch.column(columns[stat]), rows, columns[stat], self.recorded, self.decimal
                )
                values = values if stat == "samples" else values * scale
                held[stat].append(values[mine])
            else:
                held[stat].append(np.full(mine.size, np.nan))
        held["rows"].append(rows[mine])
        held["time"].append(time[mine])
        held["channel"].append(channel_of[mine])

    def _channel_of(self, column) -> np.ndarray:
        """Each row's channel (an index of :data:`CHANNELS`, -1 for none); each parameter
        met for the first time named and its unit taken."""
        from haulcli.io.plan import field_channel

        encoded = pc.dictionary_encode(pc.utf8_trim_whitespace(pc.cast(column, pa.string())))
        names = encoded.dictionary.to_pylist()
        code_of_name = np.full(len(names) + 1, -1, dtype=np.int8)  # the last: a blank name
        for i, name in enumerate(names):
            if name is None:
                continue
            if name not in self._code:
                channel, unit = field_channel(name, self.options if self.options else None)
                if channel not in CHANNELS:
                    channel = None
                self.parameters[name] = channel
                self._code[name] = -1
                if channel is not None:
                    self.met_units.setdefault(channel, unit)
                    self._code[name] = CHANNELS.index(channel)
            code_of_name[i] = self._code[name]
        indices = encoded.indices.fill_null(len(names)).to_numpy(zero_copy_only=False)
        return code_of_name[indices]

    def _time_indices(self, column, rows: np.ndarray) -> np.ndarray:
        """Each row's time cell as an index into the distinct cells (-1: blank, reported
        as such); timestamps (Parquet) as the row's place among the rows read."""
        if pa.types.is_timestamp(column.type):
            if self._stamped is None:
                self._stamped = []
            at = self.rows_read - len(rows)
            self._stamped.append(column)
            self._all_rows.append(rows)
            return np.arange(at, at + len(rows))
        encoded = pc.dictionary_encode(column)
        indices = encoded.indices.fill_null(-1).to_numpy(zero_copy_only=False).astype(np.int64)
        valid = indices >= 0
        if (~valid).any():  # blank (null) time cells
            self.recorded.site = "blank"
            self.recorded.add_rows(
                "unreadable-time", "a blank time (the row dropped)", rows[~valid],
                self.columns["time"],
            )  # fmt: skip
        cells = encoded.dictionary
        first = np.zeros(len(cells), dtype=np.int64)
        order = np.flatnonzero(valid)[::-1]
        first[indices[order]] = order  # the last write wins: each cell's first row
        at = self._cells
        self._cells += len(cells)
        self._distinct_pieces.append(cells)
        self._first.append(rows[first])
        return np.where(valid, indices + at, -1)

    def check(self) -> None:
        """What the export as a whole must be: rows, of one machine (or ``--machine``),
        with a strut pressure parameter; the rows' numbers joined."""
        if self.total == 0:
            raise ReadError("empty", "the trend export holds no rows")
        if self.machine_column and self.machine is None and len(self._machines) > 1:
            raise ReadError(  # never one truck's intervals mixed with another's
                "unreadable",
                f"the trend export holds several machines ({', '.join(sorted(self._machines))}); "
                "pick one with --machine",
            )
        if not set(POSITIONS) & set(self.met_units):
            found = ", ".join(sorted(n for n in self.parameters)) or "none"
            raise ReadError(
                "missing-column",
                f"no LF, RF, LR, RR parameter in the trend export (parameters: {found})",
            )
        joined = {key: held.values for key, held in self._held.items()}
        self.rows, self._time, self.channel_of = joined["rows"], joined["time"], joined["channel"]
        self.stats = {stat: joined[stat] for stat in STATS}

    def _merged(self):
        """The distinct time cells of the whole export (in the order first met) and each
        channel row's index into them: the batches' own distinct cells (a cell met in
        two batches, at their border, is in both) encoded once more, each cell's first
        row the earliest of its batches'."""
        pieces, first = self._distinct_pieces, self._first
        self._distinct_pieces, self._first = [], []
        if not pieces:
            self._first_rows = np.zeros(0, np.int64)
            return pa.array([], pa.string()), self._time
        encoded = pc.dictionary_encode(pa.chunked_array(pieces).combine_chunks())
        of = encoded.indices.to_numpy(zero_copy_only=False).astype(np.int64)
        rows = np.concatenate(first)
        earliest = np.zeros(len(encoded.dictionary), np.int64)
        order = np.arange(len(of))[::-1]
        earliest[of[order]] = rows[order]  # the last write wins: the first batch's
        self._first_rows = earliest
        time = self._time
        return encoded.dictionary, np.where(time >= 0, of[np.maximum(time, 0)], -1)

    def times(self, problems: Problems, options):
        """The channel rows' times, each distinct cell read once (a trend export repeats
        its time on every parameter's row); a cell that cannot be read is reported at its
        first row. Returns (:class:`~haulcli.io.times.Times` of the channel rows, whether
        the dates were read day first unbidden)."""
        from dataclasses import replace

        from haulcli.io.time_forms import TimeForm
        from haulcli.io.times import TimeReader, Times

        name = self.columns["time"]
        if self._stamped is not None:
            column = pa.chunked_array(self._stamped).combine_chunks()
            rows = np.concatenate(self._all_rows)
            read = TimeReader(name, options, problems)(column, rows)
            at = self._time
            return Times(None, read.seconds[at], read.good[at], read.kind), False
        distinct, at = self._merged()
        form = TimeForm(name, options)
        try:
            form.learn(distinct)
        except ReadError:
            pass  # the reader below meets it again and reports it
        assumed = options.dayfirst is None and form.order_untold
        if assumed:  # no day above 12 tells: a VIMS trend export writes its dates day first
            options = replace(options, dayfirst=True)
        read = TimeReader(name, options, problems)(distinct, self._first_rows)
        valid = at >= 0
        seconds = np.where(valid, read.seconds[np.maximum(at, 0)], np.nan)
        good = valid & read.good[np.maximum(at, 0)]
        return Times(None, seconds, good, read.kind), assumed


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
