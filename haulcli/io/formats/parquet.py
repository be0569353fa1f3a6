"""A Parquet log: typed columns, read in record batches, its text checked as UTF-8."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from haulcli.io.validation import Problems, ReadError

PARQUET_SUFFIXES = (".parquet", ".pq", ".parq")


def valid_text(batch: pa.RecordBatch) -> pa.RecordBatch:
    """A Parquet batch whose text columns hold only UTF-8: Parquet does not check plain
    strings, so a corrupt byte is read as it is; here it becomes U+FFFD, and the cell then
    fails to read as a time or a number and costs only itself. (pyarrow checks a
    dictionary-encoded column's dictionary itself: a corrupt one makes the file
    unreadable.)"""
    columns = list(batch.columns)
    for i, column in enumerate(columns):
        if not (pa.types.is_string(column.type) or pa.types.is_large_string(column.type)):
            continue
        try:
            column.validate(full=True)
        except pa.ArrowInvalid:
            binary = pa.large_binary() if pa.types.is_large_string(column.type) else pa.binary()
            raw = column.cast(binary).to_pylist()
            text = [None if v is None else v.decode("utf-8", "replace") for v in raw]
            columns[i] = pa.array(text, column.type)
    if all(c is d for c, d in zip(columns, batch.columns, strict=True)):
        return batch
    return pa.RecordBatch.from_arrays(columns, names=batch.schema.names)


def is_parquet(path: Path) -> bool:
    """A Parquet file, by its name or its magic bytes."""
    if path.suffix.lower() in PARQUET_SUFFIXES:
        return True
    with open(path, "rb") as fh:
        return fh.read(4) == b"PAR1"


class ParquetFile:
    """A Parquet log opened (:class:`~haulcli.io.formats.base.LogFile`): its schema's
    names the header, its rows numbered from 1."""

    decimal = "."

    def __init__(self, path: Path):
        self.header_units: dict[str, str] = {}
        try:
            # Not pre-buffered: a pre-buffering reader keeps every row group it has read
            # until it is closed, so its memory would grow with the log's length.
            self._file = pq.ParquetFile(path, pre_buffer=False)
        except (pa.ArrowException, OSError, UnicodeError) as exc:  # a name's bytes cut
            raise ReadError(
                "unreadable", f"not a readable Parquet file: {_parquet_why(exc)}"
            ) from exc
        if self._file.metadata.num_rows == 0:
            raise ReadError("empty", "the Parquet file holds no rows")
        self.headers: list[str] = list(self._file.schema_arrow.names)

    def batches(
        self, columns: list[str], batch_rows: int, block_bytes: int = 0
    ) -> Iterator[pa.RecordBatch]:
        """The named columns in batches of ``batch_rows`` rows."""
        try:
            for batch in self._file.iter_batches(batch_size=batch_rows, columns=columns):
                yield valid_text(batch)
        except (pa.ArrowException, OSError, UnicodeError) as exc:
            raise ReadError(
                "unreadable", f"the Parquet file cannot be read on: {_parquet_why(exc)}"
            ) from exc

    def finish(self, problems: Problems) -> None:
        problems.shift_rows(self.line)

    def line(self, row: int) -> int:
        """The 1-based row of a 0-based data row."""
        return row + 1

    def close(self) -> None:
        pass


def _parquet_why(exc: BaseException) -> str:
    """What a Parquet reader's error means to a user, in words (never its internals)."""
    text = str(exc).lower()
    if "magic bytes" in text or "file size" in text or "footer" in text:
        return (
            "its end (the footer every Parquet file closes with) is missing: the file was "
            "cut short (copied or downloaded in part?) or is not Parquet"
        )
    if isinstance(exc, UnicodeError):
        return "a column name or value is not valid text (the file is damaged)"
    if "compression" in text or "codec" in text or "not supported" in text:
        return "it is written with a compression or type this reader does not support"
    return "its data cannot be decoded (the file is damaged or was cut short)"
