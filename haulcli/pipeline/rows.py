"""The per-second table's rows: one row per valid sample, by time then position.

:class:`SecondsRows` builds a chunk's rows from the per-position values the pipeline
computed (and the places on the road, the load balance where asked); with the cycle
columns it holds the chunks' rows back until the cycle tracker has given every second
in them its cycle and state, and gives them then, in order, the two columns joined by
the order of the seconds kept.
"""

from __future__ import annotations

import functools
from collections import deque
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from haulcli import contract
from haulcli.models.frame import balance
from haulcli.profiles import POSITIONS


class SecondsRows:
    """The per-second table of one log: its schema and columns, each chunk's rows, and
    with ``cycle_columns`` the rows held until their seconds' states are known.

    Parameters
    ----------
    options : Options
        The analysis's options (ground, balance, cycle columns).
    time_kind : str
        ``timestamp`` or ``seconds``.
    bands : bool
        Whether the oil-sand band columns are written.
    located : bool
        Whether the log's seconds are placed on the road (the place columns).
    """

    def __init__(self, options, time_kind: str, bands: bool, located: bool):
        with_cycles = options.cycle_columns
        self.balance = options.balance
        self.schema = contract.schema(
            options.ground, time_kind, options.balance, bands, with_cycles, located
        )
        self.columns = contract.columns(
            options.ground, options.balance, bands, with_cycles, located
        )
        # The columns computed with the chunk (all but the cycle columns) and their schema.
        self._computed = contract.columns(options.ground, options.balance, bands, location=located)[
            2:
        ]
        #: The chunk's place columns (:meth:`place`), by name.
        self.placed: dict = {}
        self._computed_schema = self.schema
        #: With the cycle columns: the chunks' rows held back (else None).
        self.held: deque[_Held] | None = None
        if with_cycles:
            names = contract.CYCLE_STATE_COLUMNS
            self._computed_schema = pa.schema([f for f in self.schema if f.name not in names])
            self.held = deque()
            self._kept = 0  # seconds kept so far, over the log
            self._taken = 0  # of those, the seconds whose state the tracker has given
            self._codes = np.empty(0, np.int8)  # states of the last seconds taken ...
            self._numbers = np.empty(0, np.int32)  # ... and their cycles
            self._state_names = pa.array(contract.CYCLE_STATES)

    def place(self, chunk, placed) -> None:
        """Keep the chunk's place columns (``x_m``, ``y_m``, ``segment``, ``placed``) of
        its seconds on the grid (``placed``, :class:`~haulcli.pipeline.road.Placed`)."""
        from haulcli.pipeline.road import cell_label

        ok = placed.placed
        ix, iy = placed.ix[ok], placed.iy[ok]
        index = np.full(len(chunk), -1, np.int32)
        labels = np.empty(0, str)
        if len(ix):
            # One int64 key a cell (the chunk's cells lie within 2³¹ cells of each other).
            low_x, low_y = ix.min(), iy.min()
            key = ((ix - low_x) << 32) | (iy - low_y)
            unique, inverse = np.unique(key, return_inverse=True)
            labels = cell_label((unique >> 32) + low_x, (unique & 0xFFFFFFFF) + low_y)
            index[ok] = inverse.reshape(-1)
        how = chunk.optional.get("placed")  # a position file's: 1 a fix, 2 between two
        code = np.where(ok, 0, -1).astype(np.int8)
        if how is not None:
            code = np.where(ok, np.nan_to_num(how, nan=0.0).astype(np.int8) - 1, -1)
            code = np.where(code < 0, -1, code).astype(np.int8)
            code[ok & (code < 0)] = 0  # a fix a screen kept but the file did not say
        self.placed = {
            "x_m": placed.x,
            "y_m": placed.y,
            "segment": (index, pa.array(labels, pa.string())),
            "placed": (code, _PLACED_LABELS),
        }

    def table(self, chunk, screened, per_position) -> pa.Table:
        """The chunk's per-second rows: one per valid sample, by time then position.

        Each column is one ``np.stack`` of the four positions' arrays, side by side, so
        that the ``(n, 4)`` block read row by row is the table's order; Arrow wraps it
        without a copy (its type given, so nothing is inferred). Only where a sample is
        invalid are rows dropped, by one flat index for every column; a chunk with every
        sample valid takes its times and positions from cached indices.
        """
        n, k = len(chunk), len(POSITIONS)
        valid = np.stack([screened.valid[p] for p in POSITIONS], axis=1).reshape(-1)
        keep = None if valid.all() else np.flatnonzero(valid)
        if keep is None:
            rows, positions = _long_rows(n), _long_positions(n)
        else:
            rows = keep // k
            positions = _long_positions(n).take(pa.array(keep, pa.int64()))
        arrays = [chunk.time.take(pa.array(rows, pa.int64())), positions]
        each_second = {}
        if self.balance:
            forces = np.stack([per_position[p]["strut_force_kn"] for p in POSITIONS], axis=1)
            each_second = balance(forces)
        schema = self._computed_schema
        for name in self._computed:
            if name in each_second:
                column = each_second[name][rows]
            elif name in ("segment", "placed"):
                index, labels = self.placed[name]
                kind = pa.int32() if name == "segment" else pa.int8()
                codes = pa.array(index[rows], kind, mask=index[rows] < 0)
                arrays.append(pa.DictionaryArray.from_arrays(codes, labels))
                continue
            elif name in self.placed:
                column = self.placed[name][rows]
            else:
                column = np.stack([per_position[p][name] for p in POSITIONS], axis=1)
                column = column.reshape(-1) if keep is None else column.reshape(-1)[keep]
            arrays.append(pa.array(column, schema.field(name).type))
        return pa.Table.from_arrays(arrays, schema=schema)

    # -- the cycle columns (cycle_columns) -------------------------------------------------

    def hold(self, chunk, screened, per_position, table: bool, codes, numbers) -> pa.Table | None:
        """Hold the chunk's rows back until the cycle tracker has given the state of
        every second in them; the rows (of this chunk and earlier ones) now complete."""
        kept = screened.keep
        count = int(np.count_nonzero(kept))
        if table:
            rows = self.table(chunk, screened, per_position)
            valid = np.stack([screened.valid[p] for p in POSITIONS], axis=1).ravel()
            second = np.repeat(np.arange(len(chunk)), len(POSITIONS))[valid]
            # Each row's place among the chunk's kept seconds (a valid sample is kept).
            place = (np.cumsum(kept) - 1)[second]
            assert self.held is not None  # rows are held with the cycle columns
            self.held.append(_Held(rows, self._kept, count, place))
        self._kept += count
        return self.release(codes, numbers)

    def release(self, codes, numbers) -> pa.Table | None:
        """The held rows whose seconds all have their state now (``codes`` and
        ``numbers``: the states and cycles taken since the last call), the two columns
        joined; None where there are none."""
        assert self.held is not None  # rows are held with the cycle columns
        if len(codes):
            self._codes = np.concatenate([self._codes, codes]) if len(self._codes) else codes
            self._numbers = (
                np.concatenate([self._numbers, numbers]) if len(self._numbers) else numbers
            )
            self._taken += len(codes)
        since = self._taken - len(self._codes)  # the first second of self._codes
        done = []
        while self.held and self.held[0].start + self.held[0].count <= self._taken:
            held = self.held.popleft()
            at = held.start - since
            state = self._codes[at : at + held.count][held.place]
            cycle = self._numbers[at : at + held.count][held.place]
            columns = [
                *held.rows.columns,
                pa.array(cycle.astype(np.int64)),
                pa.DictionaryArray.from_arrays(pa.array(state, pa.int8()), self._state_names),
            ]
            done.append(pa.Table.from_arrays(columns, schema=self.schema))
        # The states no held chunk needs any more are dropped.
        needed = min(self.held[0].start, self._taken) if self.held else self._taken
        if needed > since:
            self._codes = self._codes[needed - since :]
            self._numbers = self._numbers[needed - since :]
        if not done:
            return None
        return done[0] if len(done) == 1 else pa.concat_tables(done)


#: The ``placed`` column's dictionary.
_PLACED_LABELS = pa.array(contract.PLACED, pa.string())


def _long_rows(n: int) -> np.ndarray:
    """Each per-second row's second in a chunk of ``n`` seconds with every sample valid:
    ``0, 0, 0, 0, 1, 1, ...`` (read-only; a view of :func:`_rows_upto`)."""
    return _rows_upto(_capacity(n))[: len(POSITIONS) * n]


def _long_positions(n: int) -> pa.Array:
    """The ``position`` column of a chunk of ``n`` seconds with every sample valid:
    ``LF, RF, LR, RR, LF, ...`` (a slice of :func:`_positions_upto`)."""
    return _positions_upto(_capacity(n)).slice(0, len(POSITIONS) * n)


def _capacity(n: int) -> int:
    """The power of two at or above ``n``: the chunk size the cached indices are made for
    (chunks are mostly of one size; a CSV log's vary a little)."""
    return 1 << max(n - 1, 0).bit_length()


@functools.lru_cache(maxsize=2)
def _rows_upto(n: int) -> np.ndarray:
    rows = np.repeat(np.arange(n), len(POSITIONS))
    rows.setflags(write=False)
    return rows


@functools.lru_cache(maxsize=2)
def _positions_upto(n: int) -> pa.Array:
    codes = np.tile(np.arange(len(POSITIONS)), n)
    return pa.array(POSITIONS).take(pa.array(codes, pa.int64()))


@dataclass
class _Held:
    """The per-second rows of one chunk, held back until their states are known."""

    rows: pa.Table
    start: int
    """The chunk's first kept second, counted over the log's kept seconds."""
    count: int
    """The chunk's kept seconds."""
    place: np.ndarray
    """Each row's place among the chunk's kept seconds."""
