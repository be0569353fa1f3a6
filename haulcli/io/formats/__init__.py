"""The formats a log comes in, one module each behind one reader protocol
(:class:`~haulcli.io.formats.base.LogFile`), and the one place that guesses which a file
is (as xarray's backends do): :func:`guess_format` by its name or first bytes,
:func:`open_format` the guessed format's reader. A trend export is a table of intervals
in any of them, told by its header (:mod:`~haulcli.io.formats.trend`)."""

from __future__ import annotations

from pathlib import Path

from haulcli.io.formats.base import LogFile
from haulcli.io.formats.csv import CsvFile
from haulcli.io.formats.parquet import ParquetFile, is_parquet

#: The workbooks' names (pandas reads them: openpyxl, calamine, odf).
EXCEL_SUFFIXES = (".xlsx", ".xlsm", ".xlsb", ".xls", ".ods")
#: The formats, by the name :func:`guess_format` gives (a log's summary records it).
FORMATS = ("csv", "parquet", "xlsx")


def is_workbook(path: Path) -> bool:
    """An Excel or OpenDocument workbook, by its name."""
    return path.suffix.lower() in EXCEL_SUFFIXES


def guess_format(path: Path) -> str:
    """Which format a file is: ``xlsx`` a workbook by its name, ``parquet`` by its name
    or its magic bytes, else ``csv``."""
    parquet = is_parquet(path)  # first: a file that cannot be opened says so here
    if is_workbook(path):
        return "xlsx"
    return "parquet" if parquet else "csv"


def open_format(
    kind: str, path: Path, delimiter=None, decimal=None, sheet=None, skip_rows=None, mapped=()
) -> LogFile:
    """The reader of ``path`` in its format ``kind`` (:func:`guess_format`), opened: its
    header read (a :class:`~haulcli.io.validation.ReadError` where it cannot be).
    ``delimiter`` and ``decimal`` are a CSV's, ``sheet`` a workbook's; ``skip_rows`` and
    ``mapped`` (the columns ``--map`` names) say where the header is in either."""
    if kind == "parquet":
        return ParquetFile(path)
    if kind == "xlsx":
        from haulcli.io.formats.workbook import Workbook  # pandas: only for a workbook

        return Workbook(path, sheet, skip_rows, mapped)
    return CsvFile(path, delimiter, decimal, skip_rows, mapped)
