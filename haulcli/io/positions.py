"""A position file beside a log (``--positions FILE``): GPS fixes joined to the log's
seconds by time.

The file is a CSV or Parquet table with a time column and either latitude and longitude
(degrees) or x and y (metres on the ``--crs`` grid), recognised by the same header
aliases as a log's (:func:`haulcli.io.columns.fold`: ``Latitude``, ``GPS Lat``,
``Easting`` ...; a time column's header need only hold the word: ``GPS Time``), its
times read as a log's are (the same ``--timezone``,
``--time-format`` and ``--dayfirst``). Each second of the log takes the fix nearest in
time, if one lies within the tolerance (an as-of join in both directions); a second
with none is unplaced, counted, and never placed by interpolating across the gap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from haulcli.errors import UsageError
from haulcli.io.columns import POSITION_CHANNELS, fold, words

#: Default largest time between a second and the fix it takes. [s]
TOLERANCE_S = 2.0


class Positions:
    """The fixes of a position file, sorted by time.

    Parameters
    ----------
    path : str or Path
        The CSV or Parquet file.
    tolerance_s : float
        A second takes the nearest fix within this time. [s]
    time_options : TimeOptions, optional
        How its times are read (zone, format, date order), as the log's are.

    Raises
    ------
    UsageError
        A file that cannot be read, without a time column or a pair of position
        columns, or without a usable fix; the message names the file and what it holds.
    """

    def __init__(self, path, tolerance_s: float = TOLERANCE_S, time_options=None):
        from haulcli.io.time_forms import TimeOptions
        from haulcli.io.times import TimeReader
        from haulcli.io.validation import Problems

        self.path = Path(path)
        if not tolerance_s > 0:
            raise UsageError(
                f"positions_tolerance {tolerance_s:g}: seconds, > 0", field="positions_tolerance"
            )
        self.tolerance_s = float(tolerance_s)
        table = _read(self.path)
        channels: dict[str, str] = {}
        for name in table.column_names:
            channel, _ = fold(name)
            if channel is not None and channel not in channels:
                channels[channel] = name
        if "time" not in channels:  # a GPS logger's own: ``GPS Time``, ``UTC time``
            named = [n for n in table.column_names if {"time", "timestamp"} & set(words(n))]
            if named:
                channels["time"] = named[0]
        kind = next(
            (k for k, pair in POSITION_CHANNELS.items() if all(c in channels for c in pair)), None
        )
        if "time" not in channels or kind is None:
            raise UsageError(
                f"positions {self.path}: expected a time column and latitude/longitude or "
                f"x/y columns (columns: {', '.join(table.column_names)})",
                field="positions",
            )
        self.kind = kind
        problems = Problems(str(self.path))
        reader = TimeReader(channels["time"], time_options or TimeOptions(), problems)
        column = table.column(channels["time"]).combine_chunks()
        times = reader(column, np.arange(len(column)))
        a, b = (_floats(table.column(channels[c])) for c in POSITION_CHANNELS[kind])
        good = times.good & np.isfinite(a) & np.isfinite(b)
        if not good.any():
            raise UsageError(
                f"positions {self.path}: no row with a usable time and position", field="positions"
            )
        order = np.argsort(times.seconds[good], kind="stable")
        self.seconds = times.seconds[good][order]
        self.a, self.b = a[good][order], b[good][order]
        self.time_kind = times.kind
        self.rows = len(table)
        self.bad_rows = int(np.count_nonzero(~good))

    def join(self, seconds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The fix nearest each of ``seconds`` within the tolerance: the two position
        columns (latitude and longitude, or x and y), NaN where no fix is near."""
        seconds = np.asarray(seconds, dtype=float)
        at = np.searchsorted(self.seconds, seconds)
        before = np.clip(at - 1, 0, len(self.seconds) - 1)
        after = np.clip(at, 0, len(self.seconds) - 1)
        take_after = np.abs(self.seconds[after] - seconds) < np.abs(seconds - self.seconds[before])
        nearest = np.where(take_after, after, before)
        near = np.abs(self.seconds[nearest] - seconds) <= self.tolerance_s
        a = np.where(near, self.a[nearest], np.nan)
        b = np.where(near, self.b[nearest], np.nan)
        return a, b

    @property
    def channels(self) -> tuple[str, str]:
        """The two channels the join gives: ``lat, lon`` or ``x, y``."""
        return POSITION_CHANNELS[self.kind]


def _read(path: Path):
    import pyarrow as pa
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    if not path.is_file():
        raise UsageError(f"positions {path}: no such file", field="positions")
    try:
        if path.suffix.lower() in (".parquet", ".pq"):
            return pq.read_table(path)
        text = pcsv.ConvertOptions(strings_can_be_null=True)
        return pcsv.read_csv(path, convert_options=text)
    except (pa.ArrowInvalid, OSError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(
            f"positions {path}: not a CSV or Parquet table ({first})", field="positions"
        ) from None


def _floats(column) -> np.ndarray:
    import pyarrow as pa
    import pyarrow.compute as pc

    column = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if pa.types.is_floating(column.type) or pa.types.is_integer(column.type):
        return np.asarray(column.cast(pa.float64()).to_numpy(zero_copy_only=False), dtype=float)
    import pandas as pd

    text = pc.utf8_trim_whitespace(column.cast(pa.string())).to_pandas()
    return pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
