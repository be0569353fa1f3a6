"""Excel workbooks (``.xlsx``, also ``.xlsm``, ``.xlsb``, ``.xls`` and ``.ods``) as a log.

Read with python-calamine: every sheet that holds the log, in order (a VIMS export often
holds a sheet a day), or the one ``--sheet`` names. A sheet's header is its first row
that looks like a log's header (a time column and strut pressures, within
:data:`~haulcli.io.formats.base.PREAMBLE_LINES` rows: a title above it is passed over), or the
row ``--skip-rows`` says; a units row under it is read as the columns' units. A sheet
holding no log (a cover sheet: ``Report | VIMS export``) is passed over whatever its
place; a sheet that does but lacks one of the log's columns (by name, in any order) is
skipped with a warning; with no sheet holding a log, the first sheet's first row of two
filled cells is taken, and a refusal names the sheets and ``--sheet``. Typed cells stay
typed (numbers, dates and times, which the time reader takes as it takes a Parquet
timestamp); a column mixing types is read as text, as a CSV's is. Rows are numbered as
Excel numbers them, and with several sheets a problem's column is ``SHEET!COLUMN``. Blank
rows are passed over.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from haulcli.io.formats.base import PREAMBLE_LINES
from haulcli.io.validation import Problems, ReadError

#: Excel's own limit of a sheet's rows: a workbook that says it holds more is refused
#: before any of it is read (:func:`check_declared`).
MAX_ROWS = 1_048_576
#: The most one member of the workbook's zip (a sheet's XML, the shared strings) may
#: inflate to: a sheet of Excel's whole million rows and a dozen columns is well below.
MAX_MEMBER_BYTES = 1 << 30
#: The most a member above :data:`RATIO_FROM_BYTES` may inflate per compressed byte: a
#: sheet's XML of numbers and times compresses some 5 to 50 times; a zip bomb, a
#: thousand.
MAX_RATIO = 200
RATIO_FROM_BYTES = 16 << 20
#: Bytes of a sheet's XML read for its ``<dimension>`` (it comes first).
_HEAD_BYTES = 1 << 16
_DIMENSION = re.compile(rb'<(?:\w+:)?dimension\s+ref="\$?[A-Z]+\$?\d+(?::\$?[A-Z]+\$?(\d+))?"')


def check_declared(path: Path) -> None:
    """Refuse a workbook before it is read whose zip declares more than a log can be:
    a member that inflates past :data:`MAX_MEMBER_BYTES` or :data:`MAX_RATIO` times its
    compressed size, or a sheet of more than Excel's :data:`MAX_ROWS` rows (its
    ``<dimension>``, else its rows counted as the XML streams by, never held). A file
    that is not a zip is left to the workbook reader to refuse.

    Raises
    ------
    ReadError
        ``unreadable``: what the workbook declares and the cap it passes.
    """
    import zipfile

    try:
        book = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, ValueError):
        return
    with book:
        for info in book.infolist():
            size, packed = info.file_size, max(info.compress_size, 1)
            if size > MAX_MEMBER_BYTES or (size > RATIO_FROM_BYTES and size > MAX_RATIO * packed):
                raise ReadError(
                    "unreadable",
                    f"the workbook's {info.filename} inflates to {size / 1e6:,.0f} MB from "
                    f"{packed / 1e6:,.1f} MB (more than {MAX_MEMBER_BYTES >> 20:,} MiB, or "
                    f"{MAX_RATIO} times its packed size): not read (a zip bomb?)",
                )
        for info in book.infolist():
            name = info.filename
            if name.startswith("xl/worksheets/") and name.endswith(".xml"):
                rows = _sheet_rows(book, info)
                if rows > MAX_ROWS:
                    raise ReadError(
                        "unreadable",
                        f"the workbook's {name} holds {rows:,} rows, more than Excel's "
                        f"{MAX_ROWS:,}: not read (export the log as CSV or Parquet)",
                    )


def _sheet_rows(book, info) -> int:
    """A sheet's rows, as its ``<dimension>`` says, else counted in its XML (streamed,
    stopping past :data:`MAX_ROWS`)."""
    import zipfile

    try:
        with book.open(info) as fh:
            head = fh.read(_HEAD_BYTES)
            found = _DIMENSION.search(head)
            if found:
                return int(found.group(1) or 1)
            rows, tail = head.count(b"<row "), head[-8:]
            while rows <= MAX_ROWS:
                chunk = fh.read(1 << 20)
                if not chunk:
                    break
                rows += (tail + chunk).count(b"<row ") - tail.count(b"<row ")
                tail = chunk[-8:]
            return rows
    except (zipfile.BadZipFile, OSError, EOFError, RuntimeError, ValueError):
        return 0  # the workbook reader says what is wrong with it


def _open(path: Path):
    import python_calamine

    check_declared(path)
    try:
        return python_calamine.CalamineWorkbook.from_path(str(path))
    except Exception as exc:  # calamine raises its own errors for zip, XML and format faults
        raise ReadError(
            "unreadable", f"not a readable workbook (corrupt, or password protected?): {exc}"
        ) from None


def _header_row(rows: list[list]) -> int | None:
    """The index of a sheet's first row with two filled cells or more."""
    for i, row in enumerate(rows):
        if sum(1 for cell in row if cell not in ("", None)) >= 2:
            return i
    return None


def _log_header_row(rows: list[list], skip_rows: int | None, mapped) -> int | None:
    """The index of a sheet's log header: row ``skip_rows`` (``--skip-rows``), else the
    first that looks like one within the preamble rows; None where none does."""
    from haulcli.io.plan import looks_like_header

    if skip_rows is not None:
        return skip_rows if skip_rows < len(rows) else None
    for i, row in enumerate(rows[:PREAMBLE_LINES]):
        if looks_like_header(row, mapped):
            return i
    return None


def _cells(row: list) -> list[str]:
    return ["" if c is None else str(c).strip() for c in row]


def _column(values: pd.Series) -> pa.Array:
    """A sheet's column as typed Arrow cells, or as text where its types are mixed."""
    values = values.where(values != "", None)
    try:
        return pa.array(values, from_pandas=True)
    except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError):
        return pa.array(values.astype("string"), pa.string(), from_pandas=True)


class Workbook:
    """A workbook's sheets, read one after the other as one log.

    Raises
    ------
    ReadError
        Not a readable workbook, no such sheet (``unreadable``), or no sheet holding a
        header and data (``empty``).
    """

    #: Numbers are cells of their own: no decimal mark to sniff.
    decimal = "."

    def __init__(self, path: Path, sheet: str | None = None, skip_rows=None, mapped=()):
        self._book = _open(path)
        self.sheets = list(self._book.sheet_names)
        names = list(self.sheets)
        if sheet is not None:
            if sheet not in names:
                raise ReadError(
                    "unreadable",
                    f"no sheet {sheet!r} in the workbook (sheets: {', '.join(names)})",
                )
            names = [sheet]
        self.skip_rows, self.mapped = skip_rows, tuple(mapped)
        self.headers: list[str] = []
        self.header_units: dict[str, str] = {}
        self.first_rows: dict[str, list[str]] = {}
        """Each sheet's first row of two filled cells (or none), for a refusal's message."""
        self.skipped: list[tuple[str, list[str]]] = []
        self._lines: list[np.ndarray] = []
        self._sheet_rows: list[tuple[int, str]] = []  # (first data row, sheet) per sheet
        self._read = 0
        self._at: dict[str, int] = {}  # each sheet's header row
        for name in names:  # a sheet's head only: its log header is near its top
            rows = self._rows(name, PREAMBLE_LINES + 2 if skip_rows is None else skip_rows + 2)
            first = _header_row(rows)
            self.first_rows[name] = [] if first is None else [c for c in _cells(rows[first]) if c]
            at = _log_header_row(rows, skip_rows, self.mapped)
            if at is not None:
                self._at[name] = at
        if self._at:  # the sheets that hold the log, whatever their order
            names = [n for n in names if n in self._at]
        else:  # none looks like a log: the first header, for the plan to refuse or read
            for name in names:
                rows = self._rows(name, PREAMBLE_LINES + 2)
                first = _header_row(rows) if skip_rows is None else skip_rows
                if first is not None and first < len(rows):
                    self._at[name] = first
                    break
        self.names = names
        for name in names:
            if name in self._at:
                rows = self._rows(name, self._at[name] + 2)
                self.headers = _cells(rows[self._at[name]])
                self.header_units = self._units(rows, self._at[name])
                break
        if not self.headers:
            raise ReadError("empty", "no sheet of the workbook holds a header and data")

    def describe(self) -> str:
        """The workbook's sheets and their first rows, for a message: ``'Cover' (Report,
        VIMS export), 'Data' (...)``."""
        parts = []
        for name in self.sheets:
            cells = self.first_rows.get(name)
            if cells is None:
                try:
                    rows = self._rows(name, PREAMBLE_LINES)
                except ReadError:
                    rows = []
                first = _header_row(rows)
                cells = [] if first is None else [c for c in _cells(rows[first]) if c]
            more = ", ..." if len(cells) > 6 else ""
            parts.append(f"{name!r} ({', '.join(cells[:6]) or 'empty'}{more})")
        return ", ".join(parts)

    def _units(self, rows: list[list], at: int) -> dict[str, str]:
        """The units row under a sheet's header (:func:`~haulcli.io.plan.units_row`),
        as header to unit; empty where there is none."""
        from haulcli.io.plan import units_row

        if at + 1 >= len(rows):
            return {}
        units = units_row(rows[at + 1])
        if units is None:
            return {}
        return {h: u for h, u in zip(_cells(rows[at]), units, strict=False) if u}

    def _rows(self, name: str, nrows: int | None = None) -> list[list]:
        """A sheet's rows (its first ``nrows`` only, where given)."""
        try:
            sheet = self._book.get_sheet_by_name(name)
            if nrows is not None:
                return sheet.to_python(skip_empty_area=False, nrows=nrows)
            return sheet.to_python(skip_empty_area=False)
        except Exception as exc:  # a sheet calamine cannot parse
            raise ReadError("unreadable", f"sheet {name!r} cannot be read: {exc}") from None

    def batches(
        self, columns: list[str], batch_rows: int, block_bytes: int = 0
    ) -> Iterator[pa.RecordBatch]:
        """The named columns of every sheet in order, ``batch_rows`` rows at a time."""
        for name in self.names:
            rows = self._rows(name)
            at = self._at.get(name)
            if at is None:
                at = _log_header_row(rows, self.skip_rows, self.mapped)
            if at is None or len(rows) <= at + 1:
                continue
            headers = _cells(rows[at])
            lacking = [c for c in columns if c not in headers]
            if lacking:
                self.skipped.append((name, lacking))
                continue
            first = at + 1 + bool(self._units(rows, at))  # a units row is not data
            frame = pd.DataFrame(rows[first:], dtype=object)
            arrays = [_column(frame.iloc[:, headers.index(c)]) for c in columns]
            table = pa.table(arrays, names=columns)
            filled = np.zeros(table.num_rows, bool)
            for array in arrays:
                filled |= np.asarray(array.is_valid(), bool)
            keep = np.flatnonzero(filled)
            table = table.take(pa.array(keep))
            self._sheet_rows.append((self._read, name))
            self._lines.append(keep + first + 1)  # Excel numbers rows from 1
            self._read += table.num_rows
            yield from table.to_batches(max_chunksize=batch_rows)

    def line(self, row: int) -> int:
        """The sheet row (as Excel numbers it) of a 0-based data row."""
        lines = np.concatenate(self._lines) if self._lines else np.zeros(0, int)
        return int(lines[row]) if row < len(lines) else row + 2

    def sheet(self, row: int) -> str:
        """The sheet of a 0-based data row."""
        starts = [start for start, _ in self._sheet_rows]
        at = max(int(np.searchsorted(starts, row, side="right")) - 1, 0)
        return self._sheet_rows[at][1] if self._sheet_rows else self.names[0]

    def finish(self, problems: Problems) -> None:
        """After the last batch: rows as sheet rows (and sheets), skipped sheets reported."""
        several = len({name for _, name in self._sheet_rows}) > 1
        problems.shift_rows(self.line, self.sheet if several else None)
        for name, lacking in self.skipped:
            problems.add(
                "skipped-sheet",
                f"sheet {name!r} has no {', '.join(lacking)} column (skipped)",
                value=name,
            )

    def close(self) -> None:
        close = getattr(self._book, "close", None)
        if close is not None:
            close()
