"""Writers: every output goes to a temporary file beside its target, then is renamed.

An interrupted or failed run leaves no half-written file behind: either the complete
new file is there or the old one (or none) is.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq


def _file_mode() -> int:
    """Permissions a new file gets under the process umask (mkstemp would give 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


_MODE = _file_mode()


@contextlib.contextmanager
def atomic_path(target):
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    On any exception (or interruption) the temporary file is removed and ``target`` is
    left as it was.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _MODE)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(target, text: str) -> None:
    """Write a text file atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")


def dumps_json(data) -> str:
    """JSON in the given key order, NaN as null, with a final newline (byte-stable)."""
    return json.dumps(_finite(data), indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def _finite(value):
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def write_json(target, data) -> None:
    """Write JSON atomically (see :func:`dumps_json`)."""
    write_text(target, dumps_json(data))


class TableWriter:
    """Stream record batches to one Parquet or CSV file, atomically.

    Use as a context manager; :meth:`write` takes ``pa.Table`` pieces of one schema.
    The file appears under its name only when the block exits without an error.
    """

    def __init__(self, target, schema: pa.Schema, fmt: str = "parquet"):
        self.target, self.schema, self.format = Path(target), schema, fmt
        self.rows = 0

    def __enter__(self):
        self._atomic = atomic_path(self.target)
        tmp = self._atomic.__enter__()
        if self.format == "parquet":
            self._writer = pq.ParquetWriter(tmp, self.schema, compression="snappy")
        else:
            self._writer = pacsv.CSVWriter(tmp, self.schema)
        return self

    def write(self, table: pa.Table) -> None:
        self._writer.write_table(table)
        self.rows += table.num_rows

    def __exit__(self, *exc):
        self._writer.close()
        return self._atomic.__exit__(*exc)
