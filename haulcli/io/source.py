"""A log file as bytes: found or spooled from stdin, its format guessed, its header read.

:class:`Source` is the only part of the readers that touches the file: it finds it (or
spools standard input to a file), guesses its format and opens that format's reader
(:mod:`haulcli.io.formats`: CSV text, typed Parquet columns or a workbook's sheets), and
hands on its header and raw record batches, whatever the format.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pyarrow as pa

from haulcli.errors import HaulError, UsageError
from haulcli.io.formats import EXCEL_SUFFIXES as EXCEL_SUFFIXES
from haulcli.io.formats import guess_format, open_format
from haulcli.io.formats import is_workbook as is_workbook
from haulcli.io.formats.base import PREAMBLE_LINES as PREAMBLE_LINES
from haulcli.io.formats.csv import SkippedLines, decimal_option, delimiter_option
from haulcli.io.formats.csv import sniff_dialect as sniff_dialect
from haulcli.io.formats.csv import sniff_encoding as sniff_encoding
from haulcli.io.formats.parquet import PARQUET_SUFFIXES as PARQUET_SUFFIXES
from haulcli.io.formats.parquet import is_parquet as is_parquet
from haulcli.io.formats.trend import looks_trend
from haulcli.io.validation import Problems, ReadError

__all__ = ["Source", "decimal_option", "delimiter_option", "skip_rows_option"]


def skip_rows_option(value) -> int | None:
    """``--skip-rows``: lines above the header, a whole number >= 0; UsageError else."""
    if value is None:
        return None
    try:
        number = int(value)
    except (TypeError, ValueError):
        number = -1
    if number < 0 or str(number) != str(value).strip():
        raise UsageError(
            f"skip_rows {value!r}: the number of lines above the header (0 or more)",
            field="skip_rows",
        )
    return number


class Source:
    """One log file opened: its format (csv, parquet or xlsx), dialect and header.

    Parameters
    ----------
    path : str or Path
        The file, or ``-`` for CSV on standard input.
    delimiter, decimal : str, optional
        Force the CSV delimiter and decimal mark (else sniffed).
    sheet : str, optional
        In a workbook, the one sheet to read (else every sheet holding the log).
    skip_rows : int, optional
        Lines (sheet rows) above the header, skipped (``--skip-rows``); else the header is
        the first line that looks like one (:func:`~haulcli.io.plan.looks_like_header`)
        within :data:`PREAMBLE_LINES`, or the first line.
    mapped : collection of str, optional
        The columns ``--map`` names, which make a line a header too.

    Attributes
    ----------
    header_units : dict
        Header to the unit a units row under the header gives it (``kPa``); empty where
        there is no units row.
    trend : bool
        The header is a trend export's (intervals, not seconds).

    Raises
    ------
    HaulError
        The file is not there or is a folder.
    ReadError
        The file cannot be read as a log (``unreadable``) or holds nothing (``empty``).
    """

    def __init__(self, path, delimiter=None, decimal=None, sheet=None, skip_rows=None, mapped=()):
        self._spool = None
        self.path = self._local(path)
        self.format = guess_format(self.path)
        delimiter, decimal = delimiter_option(delimiter), decimal_option(decimal)
        self.skip_rows = skip_rows_option(skip_rows)
        self.mapped = tuple(mapped)
        try:
            self.file = open_format(
                self.format, self.path, delimiter, decimal, sheet, self.skip_rows, self.mapped
            )
        except ReadError:
            self.close()
            raise
        self.headers: list[str] = self.file.headers
        self.header_units: dict[str, str] = self.file.header_units
        self.decimal: str = self.file.decimal
        self.delimiter: str = getattr(self.file, "delimiter", delimiter or ",")
        self.encoding: str = getattr(self.file, "encoding", "utf-8")
        self.skipped: SkippedLines = getattr(self.file, "skipped", None) or SkippedLines()
        self.trend = looks_trend(self.headers)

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
        return p

    def batches(
        self, columns: list[str], batch_rows: int, block_bytes: int
    ) -> Iterator[pa.RecordBatch]:
        """The named columns, batch by batch (CSV cells as text, blanks as ``""``).

        Parquet batches hold ``batch_rows`` rows, CSV batches ``block_bytes`` of the file,
        a workbook's a sheet or ``batch_rows`` of one.
        """
        return self.file.batches(columns, batch_rows, block_bytes)

    def finish(self, problems: Problems) -> None:
        """After the last batch: rows renumbered as report rows, skipped lines reported."""
        self.file.finish(problems)

    @property
    def workbook(self):
        """The :class:`~haulcli.io.formats.workbook.Workbook` of an ``xlsx`` source (else
        None)."""
        return self.file if self.format == "xlsx" else None

    def line(self, row: int) -> int:
        """The report row of a 0-based data row: a CSV line, a sheet row or a Parquet row."""
        return self.file.line(row)

    def close(self) -> None:
        file = getattr(self, "file", None)
        if file is not None:
            file.close()
        if self._spool is not None:
            self._spool.close()
