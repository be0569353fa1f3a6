"""A log file as bytes: found or spooled from stdin, its format sniffed, its header read.

:class:`Source` is the only part of the readers that touches the file. It yields raw
record batches of text (CSV, every column read as a string) or typed Parquet columns,
and keeps the CSV lines the parser skipped for a wrong field count
(:class:`SkippedLines`) so that rows map back to line numbers.
"""

from __future__ import annotations

import csv
import shutil
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from haulcli.errors import HaulError
from haulcli.io.validation import Problems, ReadError

#: Bytes of a CSV file's start read to check it and find its header.
HEAD_BYTES = 1 << 16
#: Lines with a wrong field count whose line numbers are looked up; the rest are counted.
INVALID_LINES_KEPT = 10_000
#: Characters of a skipped line quoted in its problem.
QUOTED_CHARS = 80
PARQUET_SUFFIXES = (".parquet", ".pq", ".parq")
EXCEL_SUFFIXES = (".xlsx", ".xls")


def is_parquet(path: Path) -> bool:
    """A Parquet file, by its name or its magic bytes."""
    if path.suffix.lower() in PARQUET_SUFFIXES:
        return True
    with open(path, "rb") as fh:
        return fh.read(4) == b"PAR1"


@dataclass(frozen=True)
class Skipped:
    """A CSV line the parser skipped, as pyarrow reported it."""

    text: str
    fields: int
    expected: int


class SkippedLines:
    """The CSV lines with a wrong field count: kept as met, then located and reported.

    Called by pyarrow's streaming CSV reader as its invalid-row handler.
    """

    def __init__(self):
        self.kept: list[Skipped] = []
        self.count = 0
        self.lines: list[int] | None = None
        """Line numbers of the kept lines, once :meth:`locate` has run."""

    def __call__(self, row) -> str:
        self.count += 1
        if len(self.kept) < INVALID_LINES_KEPT:
            self.kept.append(Skipped(row.text, row.actual_columns, row.expected_columns))
        return "skip"

    def locate(self, path: Path, encoding: str) -> None:
        """Find the line numbers of the kept lines."""
        self.lines = []
        if not self.kept:
            return
        # The streaming reader does not report line numbers (InvalidRow.number is None).
        wanted = {s.text for s in self.kept}
        with open(path, encoding=encoding, errors="replace", newline="") as fh:
            for number, line in enumerate(fh, start=1):
                if number > 1 and line.rstrip("\r\n") in wanted:
                    self.lines.append(number)

    def line(self, row: int) -> int:
        """The CSV line of a 0-based data row (the header is line 1)."""
        line = row + 2
        for bad in self.lines or []:
            if bad <= line:
                line += 1
        return line

    def report(self, problems: Problems) -> None:
        """Add a problem per kept line, and one for the lines beyond those."""
        lines = self.lines or []
        lines = lines + [None] * (len(self.kept) - len(lines))
        for skipped, line in zip(self.kept, lines, strict=False):
            problems.add(
                "truncated-line",
                f"{skipped.fields} fields where the header has {skipped.expected}",
                row=line,
                value=skipped.text[:QUOTED_CHARS],
            )
        unlisted = self.count - len(self.kept)
        if unlisted:
            problems.add(
                "truncated-line",
                f"{unlisted} more lines with the wrong number of fields",
                count=unlisted,
            )


class Source:
    """One log file opened: its format (csv or parquet), encoding and header.

    Raises
    ------
    HaulError
        The file is not there or is a folder.
    ReadError
        The file cannot be read as a log (``unreadable``) or holds nothing (``empty``).
    """

    def __init__(self, path):
        self._spool = None
        self.path = self._local(path)
        self.format = "parquet" if is_parquet(self.path) else "csv"
        self.encoding = "utf8"
        self.skipped = SkippedLines()
        try:
            self.headers = self._parquet_headers() if self.format == "parquet" else self._headers()
        except ReadError:
            self.close()
            raise

    def _local(self, path) -> Path:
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
        if p.suffix.lower() in EXCEL_SUFFIXES:
            raise ReadError("unreadable", "Excel workbooks are not read: export the sheet as CSV")
        return p

    def _parquet_headers(self) -> list[str]:
        try:
            self._parquet = pq.ParquetFile(self.path)
        except (pa.ArrowException, OSError) as exc:
            raise ReadError(
                "unreadable", f"not a readable Parquet file (truncated or corrupt?): {exc}"
            ) from exc
        if self._parquet.metadata.num_rows == 0:
            raise ReadError("empty", "the Parquet file holds no rows")
        return list(self._parquet.schema_arrow.names)

    def _headers(self) -> list[str]:
        with open(self.path, "rb") as fh:
            head = fh.read(HEAD_BYTES)
        if not head.strip():
            raise ReadError("empty", "the file is empty")
        if b"\x00" in head:
            raise ReadError("unreadable", "not a text CSV file (binary content)")
        try:
            first = head.decode("utf-8-sig").splitlines()[0]
        except UnicodeDecodeError:  # an export from an older Windows tool
            self.encoding = "latin1"
            first = head.decode("latin-1").splitlines()[0]
        headers = next(csv.reader([first]))
        if len(headers) < 2:
            raise ReadError(
                "unreadable", f"not a CSV log: the first line has one field ({first[:60]!r})"
            )
        return [h.strip() for h in headers]

    def batches(
        self, columns: list[str], batch_rows: int, block_bytes: int
    ) -> Iterator[pa.RecordBatch]:
        """The named columns, batch by batch (CSV cells as text, blanks as ``""``).

        Parquet batches hold ``batch_rows`` rows, CSV batches ``block_bytes`` of the file.
        """
        if self.format == "parquet":
            try:
                yield from self._parquet.iter_batches(batch_size=batch_rows, columns=columns)
            except (pa.ArrowException, OSError) as exc:
                raise ReadError(
                    "unreadable", f"the Parquet file is truncated or corrupt: {exc}"
                ) from exc
            return
        try:
            yield from pacsv.open_csv(
                self.path,
                read_options=pacsv.ReadOptions(block_size=block_bytes, encoding=self.encoding),
                parse_options=pacsv.ParseOptions(invalid_row_handler=self.skipped),
                convert_options=pacsv.ConvertOptions(
                    column_types={h: pa.string() for h in self.headers},
                    include_columns=columns,
                    strings_can_be_null=False,
                ),
            )
        except (pa.ArrowException, OSError, UnicodeDecodeError) as exc:
            raise ReadError("unreadable", f"the CSV file cannot be parsed: {exc}") from exc

    def finish(self, problems: Problems) -> None:
        """After the last batch: rows renumbered as report rows, skipped lines reported."""
        if self.format == "csv":
            self.skipped.locate(self.path, self.encoding)
        problems.shift_rows(self.line)
        self.skipped.report(problems)

    def line(self, row: int) -> int:
        """The report row of a 0-based data row: a CSV line or a 1-based Parquet row."""
        return row + 1 if self.format == "parquet" else self.skipped.line(row)

    def close(self) -> None:
        if self._spool is not None:
            self._spool.close()
