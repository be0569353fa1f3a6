"""Writers: every output goes to a temporary file beside its target, then is renamed.

An interrupted or failed run leaves no half-written file behind: either the complete
new file is there or the old one (or none) is. :class:`OutputSet` does the same for all
the outputs of one log together: they appear only when every one of them is complete.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import os
import secrets
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pyarrow loads with the first table written, not for a JSON file
    import pyarrow as pa

#: Parquet settings: dictionary encoding only for the low-cardinality ``position``
#: column (measured: the floats never gain from a dictionary, and building one per
#: column chunk costs more than the rest of the write); statistics off for the same
#: reason; large row groups.
PARQUET_OPTIONS = {
    "compression": "snappy",
    "use_dictionary": ["position"],
    "write_statistics": ["time", "position"],
}


def _file_mode() -> int:
    """Permissions a new file gets under the process umask (mkstemp would give 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


_MODE = _file_mode()


def _temporary_name(target: Path) -> Path:
    """A new hidden name beside ``target`` for its temporary: ``.<name>.<random>.tmp``."""
    return target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")


def _create(tmp: Path) -> None:
    """Create the (new, empty) temporary. Called after its name is registered for
    removal, so a signal landing at any point leaves nothing behind."""
    tmp.parent.mkdir(parents=True, exist_ok=True)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))


def _remove(path) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


@contextlib.contextmanager
def atomic_path(target):
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    On any exception (or interruption) the temporary file is removed and ``target`` is
    left as it was.
    """
    target = Path(target)
    tmp = _temporary_name(target)
    try:
        _create(tmp)
        yield tmp
        os.chmod(tmp, _MODE)
        os.replace(tmp, target)
    except BaseException:
        _remove(tmp)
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


def rows_csv(rows: list[dict], columns) -> str:
    """CSV text of dict rows in the given column order; None as an empty cell."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return buffer.getvalue()


class TableWriter:
    """Stream ``pa.Table`` pieces of one schema to a Parquet or CSV file at ``path``.

    ``metadata`` (str to str) goes into the Parquet file's key-value metadata. The file
    is written where it is told: :class:`OutputSet` gives it a temporary path.
    """

    def __init__(self, path, schema: pa.Schema, fmt: str = "parquet", metadata=None):
        self.path, self.format = Path(path), fmt
        self.schema = schema.with_metadata(metadata) if metadata else schema
        self.rows = 0

    def __enter__(self):
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq

        if self.format == "parquet":
            self._writer = pq.ParquetWriter(self.path, self.schema, **PARQUET_OPTIONS)
        else:
            self._writer = pacsv.CSVWriter(self.path, self.schema)
        return self

    def write(self, table: pa.Table) -> None:
        self._writer.write_table(table.replace_schema_metadata(self.schema.metadata))
        self.rows += table.num_rows

    def __exit__(self, *exc):
        self._writer.close()
        return False


class OutputSet:
    """The outputs of one log, written to temporaries and renamed in together.

    Use as a context manager: :meth:`path` gives the temporary for a target,
    :meth:`text` and :meth:`json` fill one, :meth:`remove` names an earlier run's output
    that goes with this set; :meth:`commit` renames them all onto their targets (and
    removes those named), all or none. Leaving the block without a commit (an error, an
    interruption) removes every temporary and leaves the targets as they were.
    """

    def __init__(self):
        self._pending: list[tuple[Path, Path]] = []
        self._removed: list[Path] = []

    def __enter__(self):
        return self

    def path(self, target) -> Path:
        tmp = _temporary_name(Path(target))
        self._pending.append((tmp, Path(target)))  # first: discard() removes it whatever
        _create(tmp)
        return tmp

    def text(self, target, text: str) -> None:
        self.path(target).write_text(text, encoding="utf-8")

    def json(self, target, data) -> None:
        self.text(target, dumps_json(data))

    def remove(self, target) -> None:
        """Remove ``target`` (an earlier run's output this set does not write) with the
        commit, so the folder never mixes two runs; a folder by that name is left."""
        self._removed.append(Path(target))

    @property
    def targets(self) -> list[Path]:
        return [target for _, target in self._pending]

    def commit(self) -> None:
        """Rename every temporary onto its target and remove the targets named, all or
        none: the files there before are moved aside first (``.<name>.old-<pid>.tmp``)
        and put back if any rename fails (a target that became a folder, a mount gone
        read-only), so the folder holds either the whole new set or the old one."""
        for _, target in self._pending:  # a folder in the way: nothing is moved at all
            if target.is_dir() and not target.is_symlink():
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(target))
        replaced = [t for _, t in self._pending]
        gone = [t for t in self._removed if t not in replaced and not t.is_dir()]
        aside: list[tuple[Path, Path]] = []  # (target, where its old file waits)
        done: list[Path] = []
        try:
            for tmp, _ in self._pending:
                os.chmod(tmp, _MODE)
            for target in [*replaced, *gone]:
                if target.exists() or target.is_symlink():
                    old = aside_name(target)
                    os.replace(target, old)
                    aside.append((target, old))
            for tmp, target in self._pending:
                os.replace(tmp, target)
                done.append(target)
        except BaseException:
            for target in done:
                _remove(target)
            for target, old in aside:
                with contextlib.suppress(OSError):
                    os.replace(old, target)
            raise
        for _, old in aside:
            with contextlib.suppress(OSError):
                _remove(old)
        self._pending, self._removed = [], []

    def discard(self) -> None:
        for tmp, _ in self._pending:
            _remove(tmp)
        self._pending = []

    def __exit__(self, *exc):
        self.discard()
        return False


def aside_name(target: Path) -> Path:
    """Where :meth:`OutputSet.commit` keeps a target's old file while it renames the new
    set in: a temporary name a sweep of the folder recognises (and puts back if a killed
    process left the target missing)."""
    return target.with_name(f".{target.name}.old-{os.getpid()}.tmp")


def os_reason(exc: OSError) -> str:
    """The OS's reason for a failed write, with the file it names: ``Is a directory:
    log.cycles.csv``. Temporaries are named by their target."""
    reason = exc.strerror or str(exc)
    if exc.filename:
        name = Path(exc.filename).name
        if name.startswith(".") and name.endswith(".tmp"):  # .<target>.<random>.tmp
            name = name[1:].rsplit(".", 2)[0]
        reason += f": {name}"
    return reason
