"""One batch of a log as read into canonical form: times converted, pressures in kPa, the
optional channels in their canonical units, each bad cell reported and blanked.

:class:`BatchConverter` is what :class:`~haulcli.io.readers.LogReader` does with every
batch once the columns are resolved (:mod:`~haulcli.io.plan`): a wide batch becomes a
:class:`~haulcli.io.chunk.Chunk`, a long one a frame of samples for the pivot.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np
import pandas as pd
import pyarrow as pa

from haulcli.io import convert
from haulcli.io.chunk import Chunk, select
from haulcli.io.columns import CHANNEL_KIND, UNITS
from haulcli.io.pivot import LongFields
from haulcli.io.plan import ColumnPlan
from haulcli.io.times import TimeOptions, TimeReader
from haulcli.io.validation import Problems
from haulcli.profiles import POSITIONS

#: Batches looked at to decide how times are written (while no cell tells, such as a
#: day-month order no day above 12 settles) before the reading is refused.
LOOKAHEAD_BATCHES = 16


def _scaled(values: np.ndarray, factor: float) -> np.ndarray:
    """Values in another unit; a huge one becomes an infinite one, silently."""
    with np.errstate(over="ignore"):
        return values * factor


class BatchConverter:
    """Converts the batches of one log.

    Parameters
    ----------
    plan : ColumnPlan
        The resolved columns and channels.
    units, channel_units : dict
        Each position's pressure unit and each optional channel's unit (a long log's
        filled in by its fields as they are met).
    time_options : TimeOptions
        How to read the times.
    problems : Problems
        Where bad cells are reported.
    file_format : str
        ``csv``, ``parquet`` or ``xlsx`` (text-typed Parquet columns get a warning).
    decimal : str
        The log's decimal mark.
    missing : list of str
        Positions without a column (read as blank).
    long : LongFields, optional
        The long layout's fields, for frames.
    """

    def __init__(
        self,
        plan: ColumnPlan,
        units: dict,
        channel_units: dict,
        time_options: TimeOptions,
        problems: Problems,
        file_format: str,
        decimal: str,
        missing: list[str],
        long: LongFields | None = None,
    ):
        self.plan, self.problems = plan, problems
        self.columns, self.units, self.channel_units = plan.columns, units, channel_units
        self.format, self.decimal, self.missing, self.long = file_format, decimal, missing, long
        self.times = TimeReader(self.columns["time"], time_options, problems)
        self.time_kind: str | None = None
        """``timestamp`` or ``seconds`` once a usable time has been read."""
        self._warned_text: set[str] = set()

    def convert(self, items: Iterator[tuple]) -> Iterator:
        """Each ``(batch, rows, channels)`` read converted, a chunk (wide) or a frame
        (long), once the first batches have told how the times are written.

        Raises ReadError where they cannot tell (:meth:`TimeReader.settle`) or a batch
        cannot be read at all.
        """
        ahead = []
        for item in items:
            ahead.append(item)
            if self.times.learn(self.time_array(item[0])) or len(ahead) >= LOOKAHEAD_BATCHES:
                break
        self.times.settle()
        for item in itertools.chain(ahead, items):
            yield self.wide(*item[:2]) if self.long is None else self.frame(*item)

    def time_array(self, batch: pa.RecordBatch) -> pa.Array:
        """The batch's time cells (a separate date column joined to them)."""
        time = batch.column(self.columns["time"])
        if "date" in self.columns and self.long is None:
            time = convert.join_date(batch.column(self.columns["date"]), time)
        return time

    def _times(self, batch: pa.RecordBatch, rows: np.ndarray):
        times = self.times(self.time_array(batch), rows)
        if times.kind is not None:
            self.time_kind = times.kind
        return times

    def _numbers(self, batch: pa.RecordBatch, rows: np.ndarray, channel: str):
        column = self.columns[channel]
        array = batch.column(column)
        if self.format == "parquet" and column not in self._warned_text:
            self._warned_text.add(column)
            if convert.is_text(array) or pa.types.is_dictionary(array.type):
                self.problems.add(
                    "text-column",
                    f"{column} holds numbers stored as text; read as numbers",
                    column=column,
                    value=str(array.type),
                )
        return convert.numbers(array, rows, column, self.problems, self.decimal)

    def wide(self, batch: pa.RecordBatch, rows: np.ndarray) -> Chunk:
        """A wide batch (``rows`` its data rows) as a chunk of its usable times."""
        times = self._times(batch, rows)
        pressure, text = {}, {}
        for position in POSITIONS:
            if position in self.missing:
                pressure[position] = np.full(batch.num_rows, np.nan)
                text[position] = np.zeros(batch.num_rows, bool)
                continue
            values, text[position] = self._numbers(batch, rows, position)
            pressure[position] = _scaled(values, UNITS["pressure"][self.units[position]])
        optional = {}
        for channel in self.plan.channels:
            values = self._numbers(batch, rows, channel)[0]
            unit = self.channel_units.get(channel)
            optional[channel] = _scaled(values, UNITS[CHANNEL_KIND[channel]][unit] if unit else 1)
        absent = frozenset(self.missing)
        chunk = Chunk(times.time, times.seconds, rows, pressure, text, optional, absent)
        return select(chunk, times.good)

    def frame(self, batch: pa.RecordBatch, rows: np.ndarray, channels) -> pd.DataFrame:
        """A long batch's samples (``channels``: each row's channel) for the pivot."""
        times = self._times(batch, rows)
        values, text = self._numbers(batch, rows, "value")
        assert self.long is not None  # a long log's batch
        return self.long.frame(channels, times.seconds, values, text, rows, times.good)
