"""What every format's reader is (:class:`LogFile`) and the sizes they read in."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Protocol

import pyarrow as pa

if TYPE_CHECKING:
    from haulcli.io.validation import Problems

#: Lines (or sheet rows) a log's header is looked for in, below a preamble ("VIMS Data
#: Logger Export", an export's date ...); ``--skip-rows`` says where it is instead.
PREAMBLE_LINES = 30
#: Rows per chunk for Parquet; CSV blocks of this many bytes hold about as many rows.
BATCH_ROWS = 1 << 16
CSV_BLOCK_BYTES = 1 << 22

# pyarrow's own Ctrl-C handling (a signal handler swapped in for a long read) loses a
# SIGINT now and then; Python's handler alone raises KeyboardInterrupt once the read
# returns to Python, which is every batch.
pa.enable_signal_handlers(False)


class LogFile(Protocol):
    """One log file of one format, opened: its header, then its rows batch by batch.

    Opening reads the header (a refusal is a :class:`~haulcli.io.validation.ReadError`);
    :meth:`batches` yields the named columns as read (CSV cells as text, Parquet typed, a
    workbook's cells as pandas reads them); :meth:`finish`, after the last batch,
    renumbers the problems' rows as the file's own (a CSV line, a sheet row, a Parquet
    row) and reports what the reading passed over.
    """

    #: The header, as written.
    headers: list[str]
    #: Header to the unit a units row under the header gives it (empty: no units row).
    header_units: dict[str, str]
    #: The decimal mark of numbers written as text.
    decimal: str

    def batches(
        self, columns: list[str], batch_rows: int, block_bytes: int
    ) -> Iterator[pa.RecordBatch]: ...

    def finish(self, problems: Problems) -> None: ...

    def line(self, row: int) -> int: ...

    def close(self) -> None: ...
