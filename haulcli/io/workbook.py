"""Excel workbooks (``.xlsx``, also ``.xlsm``, ``.xlsb``, ``.xls`` and ``.ods``) as a log.

Read with python-calamine: every sheet in order (a VIMS export often holds a sheet a
day) or the one ``--sheet`` names. A sheet's header is its first row with two filled
cells or more; every sheet must have the log's columns (by name, in any order), and a
sheet without them is skipped with a warning. Typed cells stay typed (numbers, dates and
times, which the time reader takes as it takes a Parquet timestamp); a column mixing
types is read as text, as a CSV's is. Rows are numbered as Excel numbers them, and with
several sheets a problem's column is ``SHEET!COLUMN``. Blank rows are passed over.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from haulcli.io.validation import Problems, ReadError


def _open(path: Path):
    import python_calamine

    try:
        return python_calamine.CalamineWorkbook.from_path(str(path))
    except Exception as exc:  # calamine raises its own errors for zip, XML and format faults
        raise ReadError(
            "unreadable", f"not a readable workbook (corrupt, or password protected?): {exc}"
        ) from None


def _header_row(rows: list[list]) -> int | None:
    """The index of a sheet's header: its first row with two filled cells or more."""
    for i, row in enumerate(rows):
        if sum(1 for cell in row if cell not in ("", None)) >= 2:
            return i
    return None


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

    def __init__(self, path: Path, sheet: str | None = None):
        self._book = _open(path)
        names = list(self._book.sheet_names)
        if sheet is not None:
            if sheet not in names:
                raise ReadError(
                    "unreadable",
                    f"no sheet {sheet!r} in the workbook (sheets: {', '.join(names)})",
                )
            names = [sheet]
        self.names = names
        self.headers: list[str] = []
        self.skipped: list[tuple[str, list[str]]] = []
        self._lines: list[np.ndarray] = []
        self._sheet_rows: list[tuple[int, str]] = []  # (first data row, sheet) per sheet
        self._read = 0
        for name in names:
            rows = self._rows(name)
            at = _header_row(rows)
            if at is not None:
                self.headers = [str(c).strip() for c in rows[at]]
                break
        if not self.headers:
            raise ReadError("empty", "no sheet of the workbook holds a header and data")

    def _rows(self, name: str) -> list[list]:
        try:
            return self._book.get_sheet_by_name(name).to_python(skip_empty_area=False)
        except Exception as exc:  # a sheet calamine cannot parse
            raise ReadError("unreadable", f"sheet {name!r} cannot be read: {exc}") from None

    def batches(self, columns: list[str], batch_rows: int) -> Iterator[pa.RecordBatch]:
        """The named columns of every sheet in order, ``batch_rows`` rows at a time."""
        for name in self.names:
            rows = self._rows(name)
            at = _header_row(rows)
            if at is None or len(rows) <= at + 1:
                continue
            headers = [str(c).strip() for c in rows[at]]
            lacking = [c for c in columns if c not in headers]
            if lacking:
                self.skipped.append((name, lacking))
                continue
            frame = pd.DataFrame(rows[at + 1 :], dtype=object)
            arrays = [_column(frame.iloc[:, headers.index(c)]) for c in columns]
            table = pa.table(arrays, names=columns)
            filled = np.zeros(table.num_rows, bool)
            for array in arrays:
                filled |= np.asarray(array.is_valid(), bool)
            keep = np.flatnonzero(filled)
            table = table.take(pa.array(keep))
            self._sheet_rows.append((self._read, name))
            self._lines.append(keep + at + 2)  # Excel numbers rows from 1, the header's too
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
