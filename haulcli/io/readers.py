"""Readers: CSV or Parquet, wide or long layout, into one canonical chunked form.

Whatever the export looks like, a reader yields :class:`Chunk` objects: the time as read,
the time in seconds, the source row, the four strut pressures in kPa and the optional
channels (ground speed km/h, payload t, cycle). Parquet is read in record batches and CSV
with pyarrow's streaming reader, so memory stays bounded for a log of any length. Every
problem met on the way is added to a :class:`~haulcli.io.validation.Problems`; nothing
raises for bad data except a file that cannot be read at all.
"""

from __future__ import annotations

import csv
import shutil
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from haulcli.errors import HaulError, UsageError
from haulcli.io.columns import OPTIONAL_CHANNELS, PRESSURE_CHANNELS, PRESSURE_UNITS, fold
from haulcli.io.validation import Problems

#: Rows per chunk for Parquet; CSV blocks of this many bytes hold about as many rows.
BATCH_ROWS = 1 << 16
CSV_BLOCK_BYTES = 1 << 22
#: Numbers above this are epoch seconds (after 1973), below it seconds from the start.
EPOCH_THRESHOLD = 1e8
TIME_TYPE = pa.timestamp("ms", tz="UTC")
#: Lines with a wrong field count whose line numbers are looked up; the rest are counted.
INVALID_LINES_KEPT = 10_000

_NUMBER = r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$"
_BLANKS = ["", "nan", "NaN", "NAN", "NA", "N/A", "n/a", "null", "NULL", "None", "-"]


@dataclass
class Chunk:
    """Part of a log in canonical form; all arrays have one entry per sample row."""

    time: pa.Array
    """Time as read: ``timestamp[ms, UTC]`` or float seconds from the start."""
    seconds: np.ndarray
    """Time in seconds (epoch seconds for timestamps). [s]"""
    row: np.ndarray
    """Source row: 0-based data row (see :meth:`LogReader.line`)."""
    pressure: dict[str, np.ndarray]
    """LF, RF, LR, RR strut pressure in kPa; NaN where blank or unreadable. [kPa]"""
    text: dict[str, np.ndarray]
    """Per position, True where the cell held text (already reported)."""
    optional: dict[str, np.ndarray] = field(default_factory=dict)
    """speed [km/h], payload [t], cycle [-], where the log has them."""

    def __len__(self) -> int:
        return len(self.seconds)


def parse_column_map(pairs: list[str] | None) -> dict[str, str]:
    """``["LR=Press 3", ...]`` to ``{"LR": "Press 3"}``; channels as in the output."""
    known = {c.lower(): c for c in (*PRESSURE_CHANNELS, "time", "date", *OPTIONAL_CHANNELS)}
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


def _is_parquet(path: Path) -> bool:
    if path.suffix.lower() in (".parquet", ".pq", ".parq"):
        return True
    with open(path, "rb") as fh:
        return fh.read(4) == b"PAR1"


class LogReader:
    """One log file, opened: its layout, columns and units, and its chunks.

    Parameters
    ----------
    path : str
        A CSV or Parquet file, or ``-`` for CSV on standard input.
    problems : Problems
        Where problems are recorded.
    units : str, optional
        Pressure unit for columns whose header states none: kpa, psi, bar or mpa.
    column_map : dict, optional
        Channel to exact column name, for headers the aliases do not know.
    machine : str, optional
        In a long export holding several machines, the one to read.

    Raises
    ------
    HaulError
        The file is missing, not readable as CSV or Parquet, or has no usable columns.
        The same problems are also in ``problems``.
    """

    def __init__(self, path, problems: Problems, units=None, column_map=None, machine=None):
        self.name = str(path)
        self.problems = problems
        self.option_units = units.lower() if units else None
        if self.option_units and self.option_units not in PRESSURE_UNITS:
            raise UsageError(f"--units {units!r}: expected one of {', '.join(PRESSURE_UNITS)}")
        self.column_map = dict(column_map or {})
        self.machine = machine
        self._spool = None
        self.path = self._local_path(path)
        self.format = "parquet" if _is_parquet(self.path) else "csv"
        self._invalid_rows: list[str] = []
        self._invalid_count = 0
        self._encoding = "utf8"
        self._invalid_lines: list[int] | None = None
        self.headers = self._headers()
        self.layout = "long" if self._looks_long() else "wide"
        self.columns: dict[str, str] = {}
        self.units: dict[str, str] = {}
        self.ignored: list[str] = []
        self.time_kind: str | None = None
        self.rows_read = 0
        self._optional_seen: set[str] = set()
        self._resolve_columns()

    # -- opening -------------------------------------------------------------------

    def _fail(self, kind: str, message: str):
        self.problems.add(kind, message)
        raise HaulError(f"{self.name}: {message}")

    def _local_path(self, path) -> Path:
        if str(path) == "-":
            self._spool = tempfile.NamedTemporaryFile(prefix="haulcli-stdin-", suffix=".csv")
            shutil.copyfileobj(sys.stdin.buffer, self._spool)
            self._spool.flush()
            return Path(self._spool.name)
        p = Path(path)
        if not p.exists():
            raise HaulError(f"{path}: no such file")
        if p.is_dir():
            raise HaulError(f"{path}: is a folder, not a log file")
        if p.suffix.lower() in (".xlsx", ".xls"):
            self._fail("unreadable", "Excel workbooks are not read: export the sheet as CSV")
        return p

    def _headers(self) -> list[str]:
        if self.format == "parquet":
            try:
                self._parquet = pq.ParquetFile(self.path)
            except (pa.ArrowException, OSError) as exc:
                self._fail(
                    "unreadable", f"not a readable Parquet file (truncated or corrupt?): {exc}"
                )
            if self._parquet.metadata.num_rows == 0:
                self._fail("empty", "the Parquet file holds no rows")
            return list(self._parquet.schema_arrow.names)
        with open(self.path, "rb") as fh:
            head = fh.read(1 << 16)
        if not head.strip():
            self._fail("empty", "the file is empty")
        if b"\x00" in head:
            self._fail("unreadable", "not a text CSV file (binary content)")
        try:
            first = head.decode("utf-8-sig").splitlines()[0]
        except UnicodeDecodeError:  # an export from an older Windows tool
            self._encoding = "latin1"
            first = head.decode("latin-1").splitlines()[0]
        headers = next(csv.reader([first]))
        if len(headers) < 2:
            self._fail(
                "unreadable", f"not a CSV log: the first line has one field ({first[:60]!r})"
            )
        return [h.strip() for h in headers]

    def _looks_long(self) -> bool:
        channels = {fold(h)[0] for h in self.headers}
        return {"field", "value"} <= channels and not set(PRESSURE_CHANNELS) & channels

    def _resolve_columns(self) -> None:
        """Map headers to channels (aliases, then --map); record units; refuse what's missing."""
        found: dict[str, list[str]] = {}
        header_units: dict[str, str] = {}
        for header in self.headers:
            channel, unit = fold(header)
            if channel in self.column_map:
                continue  # --map decides this channel
            if channel is None:
                self.ignored.append(header)
                continue
            found.setdefault(channel, []).append(header)
            if unit:
                header_units[header] = unit
        for channel, column in self.column_map.items():
            if column not in self.headers:
                self._fail(
                    "missing-column",
                    f"--map {channel}={column}: no column {column!r} "
                    f"(columns: {', '.join(self.headers)})",
                )
            found[channel] = [column]
            if column in self.ignored:
                self.ignored.remove(column)
            unit = fold(column)[1]
            if unit:
                header_units[column] = unit
        for channel, columns in found.items():
            if len(columns) > 1:
                self._fail(
                    "missing-column",
                    f"{len(columns)} columns read as {channel}: "
                    f"{', '.join(columns)}; pick one with --map {channel}=COLUMN",
                )
        needed = (
            ["time", "field", "value"] if self.layout == "long" else ["time", *PRESSURE_CHANNELS]
        )
        missing = [c for c in needed if c not in found]
        if missing:
            self._fail(
                "missing-column",
                f"no {', '.join(missing)} column "
                f"(columns: {', '.join(self.headers)}); name them with --map CHANNEL=COLUMN",
            )
        self.columns = {c: found[c][0] for c in found if c != "name" or self.layout == "long"}
        if self.layout == "wide":
            for channel in PRESSURE_CHANNELS:
                self.units[channel] = self._unit(channel, header_units.get(self.columns[channel]))

    def _unit(self, channel: str, header_unit: str | None) -> str:
        if header_unit and self.option_units and header_unit != self.option_units:
            self._fail(
                "unit",
                f"{channel}: the header says {header_unit} but --units says {self.option_units}",
            )
        return header_unit or self.option_units or "kpa"

    # -- raw batches -----------------------------------------------------------------

    def _raw_batches(self) -> Iterator[pa.RecordBatch]:
        wanted = list(dict.fromkeys(self.columns.values()))
        if self.format == "parquet":
            try:
                yield from self._parquet.iter_batches(batch_size=BATCH_ROWS, columns=wanted)
            except (pa.ArrowException, OSError) as exc:
                self._fail("unreadable", f"the Parquet file is truncated or corrupt: {exc}")
            return

        def invalid(row):
            self._invalid_count += 1
            if len(self._invalid_rows) < INVALID_LINES_KEPT:
                self._invalid_rows.append(row.text)
            return "skip"

        try:
            reader = pacsv.open_csv(
                self.path,
                read_options=pacsv.ReadOptions(block_size=CSV_BLOCK_BYTES, encoding=self._encoding),
                parse_options=pacsv.ParseOptions(invalid_row_handler=invalid),
                convert_options=pacsv.ConvertOptions(
                    column_types={h: pa.string() for h in self.headers},
                    include_columns=wanted,
                    strings_can_be_null=False,
                ),
            )
            yield from reader
        except (pa.ArrowException, OSError, UnicodeDecodeError) as exc:
            self._fail("unreadable", f"the CSV file cannot be parsed: {exc}")

    # -- conversion ------------------------------------------------------------------

    def numbers(self, array: pa.Array, rows: np.ndarray, column: str):
        """A column as float64 with NaN for blanks; text cells reported and NaN.

        Returns (values, text_mask).
        """
        if pa.types.is_integer(array.type) or pa.types.is_floating(array.type):
            values = pc.cast(array, pa.float64()).to_numpy(zero_copy_only=False)
            return np.where(np.isnan(values), np.nan, values), np.zeros(len(values), bool)
        if not pa.types.is_string(array.type) and not pa.types.is_large_string(array.type):
            array = pc.cast(array, pa.string())
        trimmed = pc.utf8_trim_whitespace(array)
        blank = pc.fill_null(pc.is_in(trimmed, pa.array(_BLANKS)), True)
        number = pc.fill_null(pc.match_substring_regex(trimmed, _NUMBER), False)
        values = pc.cast(pc.if_else(number, trimmed, None), pa.float64())
        values = values.to_numpy(zero_copy_only=False)
        text = ~(np.asarray(number) | np.asarray(blank))
        if text.any():
            where = np.flatnonzero(text)
            self.problems.add_rows(
                "text-in-number",
                "text in a numeric column",
                rows[where],
                column,
                trimmed.take(pa.array(where)).to_pylist(),
            )
        return values, text

    def _times(self, array: pa.Array, rows: np.ndarray):
        """(time as read, seconds, usable mask) for a time column."""
        column = self.columns["time"]
        if pa.types.is_timestamp(array.type):
            stamps = array if array.type.tz else pc.assume_timezone(array, "UTC")
            return self._from_stamps(pc.cast(stamps, TIME_TYPE, safe=False), rows, column)
        if pa.types.is_string(array.type) or pa.types.is_large_string(array.type):
            trimmed = pc.utf8_trim_whitespace(array)
            numeric = pc.fill_null(pc.match_substring_regex(trimmed, _NUMBER), False)
            if pc.all(numeric).as_py() and self.time_kind != "timestamp":
                return self._from_numbers(pc.cast(trimmed, pa.float64()), rows, column)
            return self._from_stamps(self._parse_iso(trimmed), rows, column)
        if pa.types.is_integer(array.type) or pa.types.is_floating(array.type):
            return self._from_numbers(pc.cast(array, pa.float64()), rows, column)
        if pa.types.is_date(array.type):
            return self._from_stamps(
                pc.cast(pc.cast(array, pa.timestamp("ms")), TIME_TYPE), rows, column
            )
        self._fail("bad-time", f"time column {column!r} has type {array.type}, not a time")

    @staticmethod
    def _parse_iso(text: pa.Array) -> pa.Array:
        for target in (pa.timestamp("ms"), TIME_TYPE):
            try:
                parsed = pc.cast(text, target)
            except pa.ArrowInvalid:
                continue
            return parsed if parsed.type.tz else pc.assume_timezone(parsed, "UTC")
        parsed = pd.to_datetime(
            pd.Series(text.to_numpy(zero_copy_only=False), dtype=object),
            utc=True,
            format="ISO8601",
            errors="coerce",
        )
        return pa.array(parsed, type=TIME_TYPE, from_pandas=True)

    def _from_stamps(self, stamps: pa.Array, rows, column):
        if self.time_kind == "seconds":
            good = np.zeros(len(stamps), bool)
            self.problems.add_rows(
                "bad-time", "a timestamp in a log timed in seconds", rows, column
            )
            return stamps, np.zeros(len(stamps)), good
        self.time_kind = "timestamp"
        good = np.asarray(pc.is_valid(stamps))
        if not good.all():
            where = np.flatnonzero(~good)
            self.problems.add_rows(
                "bad-time", "a time that is not ISO 8601 or a number", rows[where], column
            )
        millis = pc.fill_null(pc.cast(stamps, pa.int64()), 0).to_numpy(zero_copy_only=False)
        return stamps, millis / 1000.0, good

    def _from_numbers(self, numbers: pa.Array, rows, column):
        values = numbers.to_numpy(zero_copy_only=False)
        good = np.isfinite(values)
        if self.time_kind is None and good.any():
            epoch = np.nanmedian(values[good]) > EPOCH_THRESHOLD
            self.time_kind = "timestamp" if epoch else "seconds"
        if not good.all():
            where = np.flatnonzero(~good)
            self.problems.add_rows("bad-time", "a blank time", rows[where], column)
        if self.time_kind == "timestamp":
            millis = np.round(np.where(good, values, 0.0) * 1000.0).astype(np.int64)
            return pa.array(millis, pa.int64()).cast(TIME_TYPE), values, good
        return pa.array(values, pa.float64()), values, good

    # -- chunks ----------------------------------------------------------------------

    def chunks(self) -> Iterator[Chunk]:
        """The log as canonical chunks, in file order."""
        source = self._long_chunks() if self.layout == "long" else self._wide_chunks()
        for chunk in source:
            if len(chunk):
                yield chunk
        if self.rows_read == 0:
            self._fail("empty", "the file holds a header but no data rows")
        self._locate_invalid_lines()
        self.problems.shift_rows(self.line)
        self._report_invalid_lines()

    def _time_text(self, batch: pa.RecordBatch) -> pa.Array:
        """The time column; with separate Date and Time columns, the two joined."""
        time = batch.column(self.columns["time"])
        if "date" not in self.columns:
            return time
        date = pc.cast(batch.column(self.columns["date"]), pa.string())
        return pc.binary_join_element_wise(date, pc.cast(time, pa.string()), " ")

    def _wide_chunks(self) -> Iterator[Chunk]:
        for batch in self._raw_batches():
            rows = np.arange(self.rows_read, self.rows_read + batch.num_rows)
            self.rows_read += batch.num_rows
            time, seconds, good = self._times(self._time_text(batch), rows)
            pressure, text = {}, {}
            for channel in PRESSURE_CHANNELS:
                column = self.columns[channel]
                values, bad = self.numbers(batch.column(column), rows, column)
                pressure[channel] = values * PRESSURE_UNITS[self.units[channel]]
                text[channel] = bad
            optional = {}
            for channel in OPTIONAL_CHANNELS:
                if channel in self.columns:
                    column = self.columns[channel]
                    optional[channel] = self.numbers(batch.column(column), rows, column)[0]
            yield _select(Chunk(time, seconds, rows, pressure, text, optional), good)

    def _long_channels(self, fields: list[str]) -> dict[str, tuple[str, str | None]]:
        out = {}
        for name in fields:
            channel, unit = fold(name)
            if channel in PRESSURE_CHANNELS:
                out[name] = (channel, self._unit(channel, unit))
                self.units.setdefault(channel, out[name][1])
            elif channel in OPTIONAL_CHANNELS:
                out[name] = (channel, None)
        return out

    def _long_chunks(self) -> Iterator[Chunk]:
        mapping: dict[str, tuple[str, str | None]] = {}
        names_seen: set[str] = set()
        carry = None
        channels = [*PRESSURE_CHANNELS, *OPTIONAL_CHANNELS]
        for batch in [*self._raw_batches(), None]:
            if batch is not None:
                rows = np.arange(self.rows_read, self.rows_read + batch.num_rows)
                self.rows_read += batch.num_rows
                frame = self._long_frame(batch, rows, mapping, names_seen)
                frame = frame if carry is None else pd.concat([carry, frame], ignore_index=True)
                if frame.empty:
                    continue
                last = frame["seconds"].iloc[-1]
                hold = (frame["seconds"] == last).to_numpy()
                carry, frame = frame[hold], frame[~hold]
            else:
                frame, carry = carry, None
            if frame is None or frame.empty:
                continue
            yield self._pivot(frame, channels)
        missing = [c for c in PRESSURE_CHANNELS if c not in self.units]
        if missing and self.rows_read:
            self._fail(
                "missing-column",
                f"no {', '.join(missing)} field in the long log "
                f"(fields read: {', '.join(sorted(mapping)) or 'none'})",
            )

    def _long_frame(self, batch, rows, mapping, names_seen) -> pd.DataFrame:
        fields = batch.column(self.columns["field"])
        if "name" in self.columns:
            names = pc.utf8_trim_whitespace(
                pc.cast(batch.column(self.columns["name"]), pa.string())
            )
            names_seen.update(pc.unique(names).to_pylist())
            if self.machine is not None:
                keep = pc.equal(names, self.machine)
                batch, rows = batch.filter(keep), rows[np.asarray(keep)]
                fields = batch.column(self.columns["field"])
            elif len(names_seen) > 1:
                self._fail(
                    "unreadable",
                    f"the long log holds several machines "
                    f"({', '.join(sorted(map(str, names_seen)))}); pick one with --machine",
                )
        fields = pc.utf8_trim_whitespace(pc.cast(fields, pa.string()))
        unknown = [f for f in pc.unique(fields).to_pylist() if f not in mapping]
        mapping.update(self._long_channels(unknown))
        for f in unknown:
            mapping.setdefault(f, (None, None))
        codes = pd.Series(fields.to_numpy(zero_copy_only=False), dtype=object).map(
            {f: c for f, (c, _) in mapping.items()}
        )
        known = codes.notna().to_numpy()
        if not known.all():
            batch, rows, codes = batch.filter(pa.array(known)), rows[known], codes[known]
        _, seconds, good = self._times(batch.column(self.columns["time"]), rows)
        values, text = self.numbers(
            batch.column(self.columns["value"]), rows, self.columns["value"]
        )
        factor = codes.map({c: PRESSURE_UNITS[u] for c, u in self.units.items()}).fillna(1.0)
        frame = pd.DataFrame(
            {
                "seconds": seconds,
                "channel": codes.to_numpy(),
                "value": values * factor.to_numpy(),
                "text": text,
                "row": rows,
            }
        )
        return frame[good]

    def _pivot(self, frame: pd.DataFrame, channels: list[str]) -> Chunk:
        dup = frame.duplicated(["seconds", "channel"]).to_numpy()
        if dup.any():
            self.problems.add_rows(
                "duplicate-time",
                "a repeated timestamp for this channel",
                frame["row"].to_numpy()[dup],
                self.columns["time"],
            )
            frame = frame[~dup]
        codes, uniques = pd.factorize(frame["seconds"], sort=False)
        n = len(uniques)
        seconds = np.asarray(uniques, dtype=float)
        first = np.full(n, np.iinfo(np.int64).max)
        np.minimum.at(first, codes, frame["row"].to_numpy())
        channel_index = frame["channel"].map({c: i for i, c in enumerate(channels)}).to_numpy()
        table = np.full((n, len(channels)), np.nan)
        table[codes, channel_index] = frame["value"].to_numpy()
        flags = np.zeros((n, len(channels)), bool)
        flags[codes, channel_index] = frame["text"].to_numpy()
        if self.time_kind == "timestamp":
            time = pa.array(np.round(seconds * 1000).astype(np.int64)).cast(TIME_TYPE)
        else:
            time = pa.array(seconds, pa.float64())
        pressure = {c: table[:, i] for i, c in enumerate(channels) if c in PRESSURE_CHANNELS}
        text = {c: flags[:, i] for i, c in enumerate(channels) if c in PRESSURE_CHANNELS}
        self._optional_seen.update(set(frame["channel"].unique()) & set(OPTIONAL_CHANNELS))
        optional = {
            c: table[:, channels.index(c)] for c in OPTIONAL_CHANNELS if c in self._optional_seen
        }
        return Chunk(time, seconds, first, pressure, text, optional)

    @property
    def channels(self) -> list[str]:
        """The optional channels (speed, payload, cycle) this log has."""
        seen = self._optional_seen if self.layout == "long" else set(self.columns)
        return [c for c in OPTIONAL_CHANNELS if c in seen]

    # -- line numbers ----------------------------------------------------------------

    def _locate_invalid_lines(self) -> None:
        """Find the line numbers of the lines the CSV parser skipped (wrong field count)."""
        self._invalid_lines = []
        if not self._invalid_rows:
            return
        wanted = set(self._invalid_rows)
        with open(self.path, encoding=self._encoding, errors="replace", newline="") as fh:
            for number, line in enumerate(fh, start=1):
                if number > 1 and line.rstrip("\r\n") in wanted:
                    self._invalid_lines.append(number)

    def _report_invalid_lines(self) -> None:
        lines = self._invalid_lines + [None] * (len(self._invalid_rows) - len(self._invalid_lines))
        for text, line in zip(self._invalid_rows, lines, strict=False):
            fields = len(next(csv.reader([text]))) if text else 0
            self.problems.add(
                "truncated-line",
                f"{fields} fields where the header has {len(self.headers)}",
                row=line,
                value=text[:80],
            )
        unlisted = self._invalid_count - len(self._invalid_rows)
        if unlisted:
            self.problems.add(
                "truncated-line",
                f"{unlisted} more lines with the wrong number of fields",
                count=unlisted,
            )

    def line(self, row: int) -> int:
        """The report row for a 0-based data row: a CSV line number or a 1-based Parquet row."""
        if self.format == "parquet":
            return row + 1
        skipped = self._invalid_lines or []
        line = row + 2
        for bad in skipped:
            if bad <= line:
                line += 1
        return line

    def close(self) -> None:
        if self._spool is not None:
            self._spool.close()


def _select(chunk: Chunk, keep: np.ndarray) -> Chunk:
    """The rows of a chunk where ``keep`` is true."""
    if keep.all():
        return chunk
    where = pa.array(np.flatnonzero(keep))
    return Chunk(
        chunk.time.take(where),
        chunk.seconds[keep],
        chunk.row[keep],
        {k: v[keep] for k, v in chunk.pressure.items()},
        {k: v[keep] for k, v in chunk.text.items()},
        {k: v[keep] for k, v in chunk.optional.items()},
    )
