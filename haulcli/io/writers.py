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
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pyarrow loads with the first table written, not for a JSON file
    import queue
    import threading
    from collections import deque
    from concurrent.futures import Future, ThreadPoolExecutor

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


#: The files a :class:`TableWriter` wrote and hashed as it wrote them, by path: their
#: size, modification time and sha256, so :meth:`OutputSet.records` need not read a
#: large table back (taken there, and only while the file is unchanged since).
_HASHED: dict[str, tuple[int, int, str]] = {}


class _HashingFile:
    """A file opened for writing that keeps the sha256 of the bytes written to it (a
    Parquet writer's sink: the digest made on the writer's thread, as the bytes go out)."""

    def __init__(self, path):
        import hashlib

        self._file = open(path, "wb")  # noqa: SIM115 (closed by close)
        self._hash = hashlib.sha256()
        self.closed = False

    def write(self, data) -> int:
        self._hash.update(data)
        return self._file.write(data)

    def tell(self) -> int:
        return self._file.tell()

    def flush(self) -> None:
        self._file.flush()

    def writable(self) -> bool:
        return True

    def close(self) -> None:
        self._file.close()
        self.closed = True

    def hexdigest(self) -> str:
        return self._hash.hexdigest()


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


def number_cell(value, name: str):
    """A number or boolean of the column ``name`` as its CSV cell: rounded by the
    precision rule (:func:`haulcli.contract.number_text`), ``true``/``false``, blank for
    None and NaN; any other value as it is."""
    from haulcli.contract import number_text

    if value is None or isinstance(value, bool | int | float):
        return number_text(value, name)
    return value


def rows_csv(rows: list[dict], columns) -> str:
    """CSV text of dict rows in the given column order; numbers and booleans as
    :func:`number_cell` writes them, None as an empty cell; text a spreadsheet would run
    as a formula quoted (:func:`haulcli.contract.spreadsheet_text`)."""
    from haulcli.contract import spreadsheet_text

    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: spreadsheet_text(number_cell(v, k)) for k, v in row.items()})
    return buffer.getvalue()


def spreadsheet_cells(text: pa.Array) -> pa.Array:
    """:func:`haulcli.contract.spreadsheet_text` of every cell of a text column, vectorised
    (the same patterns)."""
    import pyarrow.compute as pc

    from haulcli.contract import FORMULA_START, PLAIN_NUMBER

    risky = pc.match_substring_regex(text, FORMULA_START).fill_null(False)
    if not pc.any(risky).as_py():
        return text
    risky = pc.and_(risky, pc.invert(pc.match_substring_regex(text, PLAIN_NUMBER)))
    return pc.if_else(risky, pc.binary_join_element_wise("'", text, ""), text)


# -- Arrow tables as CSV text, byte for byte as rows_csv writes the same values ----------

#: Python writes a float in positional form from this magnitude up to (not including)
#: :data:`_REPR_HIGH`, in exponent form outside; Arrow's formatter switches elsewhere.
_REPR_LOW, _REPR_HIGH = 1e-4, 1e16
#: What makes the csv module quote a cell (QUOTE_MINIMAL with ``,`` and ``"``).
_NEEDS_QUOTES = r'[,"\r\n]'


def float_strings(values, name: str = "") -> pa.Array:
    """Floats as text, each as ``str(float)`` writes it (``2.0``, ``0.30000000000000004``,
    ``1e-05``), null for NaN and None; vectorised. With the column's ``name``, a value
    Python writes in exponent form is written as the precision rule writes it
    (:func:`haulcli.contract.number_text`: ``0.00005``) where that rule gives the column
    decimals.

    Arrow's cast gives the same shortest round-trip digits as Python, in another layout
    for whole numbers (``2``) and for very small or large ones; whole numbers get
    ``.0``, and the few very small or large numbers are written by Python itself.

    Parameters
    ----------
    values : numpy.ndarray or pyarrow.Array
        Float64 values.

    Returns
    -------
    pyarrow.StringArray
    """
    import numpy as np
    import pyarrow as pa
    import pyarrow.compute as pc

    if isinstance(values, pa.ChunkedArray):
        values = values.combine_chunks()
    if isinstance(values, pa.Array):
        values = values.to_numpy(zero_copy_only=False)  # null becomes NaN
    values = np.asarray(values, dtype=float)
    text = pc.cast(pa.array(values, from_pandas=True), pa.string())
    size = np.abs(values)
    exponent = pc.match_substring(text, "e").fill_null(False)
    with np.errstate(invalid="ignore"):
        odd = np.isinf(values) | ((size < _REPR_LOW) & (size > 0)) | (size >= _REPR_HIGH)
    odd |= exponent.to_numpy(zero_copy_only=False)
    whole = pc.and_(pc.invert(exponent), pc.invert(pc.match_substring(text, ".")))
    text = pc.if_else(whole, pc.binary_join_element_wise(text, ".0", ""), text)
    if odd.any():
        at = np.flatnonzero(odd)
        fixed = text.to_pylist()
        from haulcli.contract import csv_digits, csv_significant, number_text

        positional = bool(name) and csv_digits(name) is not None and not csv_significant(name)
        for i, v in zip(at.tolist(), values[at].tolist(), strict=True):
            fixed[i] = number_text(v, name) if positional and v == v else repr(v)
        text = pa.array(fixed, pa.string())
    return text


def csv_cells(column, name: str = "") -> pa.Array:
    """One column of an Arrow table as the cells :func:`rows_csv` writes for its values
    as Python objects: whole numbers as ``str``, floats as :func:`float_strings`, bools
    ``true``/``false``, ``timestamp[ms]`` times as
    :func:`haulcli.contract.format_times` writes them, text as it is (but
    :func:`spreadsheet_cells`), quoted where the csv module quotes it; null (and NaN)
    as an empty cell. Vectorised.

    Raises
    ------
    TypeError
        A column of a type without a CSV form here (lists, structs, binary).
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    if isinstance(column, pa.ChunkedArray):
        column = column.combine_chunks()
    kind = column.type
    if pa.types.is_floating(kind):
        text = float_strings(column, name)
    elif pa.types.is_integer(kind):
        text = pc.cast(column, pa.string())
    elif pa.types.is_boolean(kind):
        from haulcli.contract import FALSE_TEXT, TRUE_TEXT

        text = pc.if_else(column, TRUE_TEXT, FALSE_TEXT)
    elif pa.types.is_timestamp(kind):
        from haulcli.contract import format_times

        text = format_times(column, "timestamp")
    elif pa.types.is_string(kind) or pa.types.is_large_string(kind):
        text = spreadsheet_cells(pc.cast(column, pa.string()))
        quote = pc.match_substring_regex(text, _NEEDS_QUOTES).fill_null(False)
        if pc.any(quote).as_py():
            escaped = pc.replace_substring(text, '"', '""')
            quoted = pc.binary_join_element_wise('"', escaped, '"', "")
            text = pc.if_else(quote, quoted, text)
    else:
        raise TypeError(f"no CSV form for a column of type {kind}")
    return text.fill_null("")


def table_csv(table: pa.Table, exact: bool = False) -> bytes:
    """A table's CSV, UTF-8, byte for byte what :func:`rows_csv` writes for its rows as
    Python values (header of its column names, ``\\n`` line ends, numbers rounded by the
    precision rule, :func:`rounded`, cells as :func:`csv_cells` writes them); made with
    Arrow's kernels, not row by row. ``exact``: every digit, as an earlier haulcli
    wrote them."""
    import pyarrow as pa
    import pyarrow.compute as pc

    header = rows_csv([], table.column_names).encode("utf-8")
    if table.num_rows == 0:
        return header
    table = table if exact else rounded(table)
    cells = [csv_cells(c, n) for c, n in zip(table.columns, table.column_names, strict=True)]
    if len(cells) == 1:  # the csv module quotes an empty cell that is a whole row
        cells = [pc.if_else(pc.equal(cells[0], ""), '""', cells[0])]
    lines = pc.binary_join_element_wise(*cells, ",") if len(cells) > 1 else cells[0]
    text = pc.binary_join(pa.ListArray.from_arrays([0, len(lines)], lines), "\n")[0]
    return header + text.as_py().encode("utf-8") + b"\n"


def rounded(table: pa.Table, digits=None, significant=None) -> pa.Table:
    """``table`` with each float column rounded to ``digits(name)`` decimals (None: left
    as it is), or to ``significant(name)`` significant digits where that is not None, a
    negative zero made zero, so its CSV shows no float noise; by default as the precision
    rule says (:func:`haulcli.contract.csv_digits`, :func:`~haulcli.contract.
    csv_significant`)."""
    import numpy as np
    import pyarrow as pa

    if digits is None:
        from haulcli.contract import csv_digits, csv_significant

        digits, significant = csv_digits, csv_significant

    columns = []
    for field, column in zip(table.schema, table.columns, strict=True):
        floating = pa.types.is_floating(field.type)
        places = digits(field.name) if floating else None
        figures = significant(field.name) if floating and significant is not None else None
        if figures is not None:
            values = column.to_numpy(zero_copy_only=False).astype(float)
            text = np.char.mod(f"%.{figures - 1}e", values)  # the nearest double, printed short
            column = pa.array(text.astype(float) + 0.0, pa.float64(), from_pandas=True)
        elif places is not None:
            # numpy divides by 10**places where Arrow multiplies by its inverse, which
            # leaves float noise (335.9 as 335.90000000000003); -0.0 + 0.0 is 0.0.
            values = column.to_numpy(zero_copy_only=False).astype(float)
            column = pa.array(np.round(values, places) + 0.0, pa.float64(), from_pandas=True)
        columns.append(column)
    return pa.Table.from_arrays(columns, schema=table.schema)


def write_cycles(table: pa.Table, csv_target, parquet_target, metadata=None) -> None:
    """One log's cycles (an Arrow table of :func:`haulcli.contract.cycles_schema`) into
    ``csv_target`` (:func:`table_csv` of the numbers rounded as
    :func:`haulcli.contract.csv_digits` says) and ``parquet_target`` (every digit; snappy,
    one row group, ``metadata`` str to str in its key-value metadata). The targets are
    written where they are told: :class:`OutputSet` gives temporaries."""
    import pyarrow.parquet as pq

    Path(csv_target).write_bytes(table_csv(rounded(table)))
    if metadata:
        table = table.replace_schema_metadata(metadata)
    pq.write_table(table, parquet_target, compression="snappy", row_group_size=1 << 20)


def write_road(frame, target, metadata=None) -> None:
    """One log's road table (a pandas DataFrame of :meth:`~haulcli.pipeline.road.
    RoadTally.table`) into a Parquet file at ``target`` (``metadata`` str to str in its
    key-value metadata: the grid, the segment size)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata(metadata or None)
    pq.write_table(table, target, compression="snappy")


def text_times_schema(schema: pa.Schema) -> pa.Schema:
    """``schema`` with its ``timestamp`` fields as text: the schema of :func:`text_times`."""
    import pyarrow as pa

    return pa.schema(
        [f.with_type(pa.string()) if pa.types.is_timestamp(f.type) else f for f in schema],
        metadata=schema.metadata,
    )


def text_times(table: pa.Table) -> pa.Table:
    """``table`` with its ``timestamp`` columns as text, as
    :func:`haulcli.contract.format_times` writes times (``2024-03-04T06:00:00Z``, the one
    form of every time haulcli writes as text), each distinct time formatted once."""
    import pyarrow as pa

    from haulcli.contract import format_times

    if not any(pa.types.is_timestamp(f.type) for f in table.schema):
        return table
    columns = []
    for field, column in zip(table.schema, table.columns, strict=True):
        if pa.types.is_timestamp(field.type):
            coded = column.combine_chunks().dictionary_encode()  # four rows a second
            column = format_times(coded.dictionary, "timestamp").take(coded.indices)
        columns.append(column)
    return pa.Table.from_arrays(columns, schema=text_times_schema(table.schema))


#: Threads that make a CSV table's text together (Arrow's CSV writer formats on one core,
#: and the formatting, not the disk, is what a CSV table waits for).
CSV_THREADS = max(1, min(4, os.cpu_count() or 1))


class _ParallelCsv:
    """Arrow's CSV of a stream of tables, byte for byte what ``pyarrow.csv.CSVWriter``
    writes of them with their times as text (:func:`text_times`: its header, then each
    table's rows), the text made by ``threads`` threads at
    once (``pyarrow.csv.write_csv`` releases the GIL), a slice of :attr:`SLICE_ROWS` rows
    each, and written in order; the file is Arrow's own (errors read as the writer's).
    """

    #: Rows of one slice: small enough that its text is made without regrowing buffers,
    #: large enough that each is a worthwhile task.
    SLICE_ROWS = 8192

    def __init__(self, path, schema: pa.Schema, threads: int):
        import pyarrow as pa
        import pyarrow.csv as pacsv

        self._sink = pa.OSFile(str(path), "wb")
        try:
            header = pa.BufferOutputStream()
            pacsv.write_csv(schema.empty_table(), header)
            self._sink.write(header.getvalue())
        except BaseException:
            self._sink.close()
            raise
        self._pool: ThreadPoolExecutor | None = None
        self._pending: deque[Future[pa.Buffer]] | None = None
        self._window = 2 * threads  # slices made or being made, not yet written
        self._failed = False
        if threads > 1:
            from collections import deque
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(threads, thread_name_prefix="haulcli-csv")
            self._pending = deque()

    @staticmethod
    def _text(table: pa.Table) -> pa.Buffer:
        import pyarrow as pa
        import pyarrow.csv as pacsv

        text = pa.BufferOutputStream()
        pacsv.write_csv(text_times(rounded(table)), text, pacsv.WriteOptions(include_header=False))
        return text.getvalue()

    def write_table(self, table: pa.Table) -> None:
        """Append the rows of ``table``: its slices handed to the threads, the text of the
        earliest written as they come (at most ``2 × threads`` slices wait)."""
        try:
            for start in range(0, table.num_rows, self.SLICE_ROWS):
                piece = table.slice(start, self.SLICE_ROWS)
                if self._pool is None:
                    self._sink.write(self._text(piece))
                    continue
                assert self._pending is not None  # made with the pool
                self._pending.append(self._pool.submit(self._text, piece))
                while len(self._pending) >= self._window:
                    self._sink.write(self._pending.popleft().result())
        except BaseException:
            self._failed = True
            raise

    def close(self) -> None:
        """Write the slices still being made (unless a write failed), close the file."""
        try:
            while self._pending and not self._failed:
                self._sink.write(self._pending.popleft().result())
        finally:
            try:
                self._sink.close()
            finally:
                if self._pool is not None:
                    self._pool.shutdown(cancel_futures=True)


class TableWriter:
    """Stream ``pa.Table`` pieces of one schema to a Parquet or CSV file at ``path``.

    ``metadata`` (str to str) goes into the Parquet file's key-value metadata. The file
    is written where it is told: :class:`OutputSet` gives it a temporary path.

    The pieces are written by a thread of the writer's own (pyarrow releases the GIL
    while it encodes and writes), so the caller computes the next piece meanwhile: at
    most :attr:`QUEUE` pieces wait beside the one being written, and :meth:`write`
    waits for room. The file is opened in the caller's thread, so an error opening it
    is raised by ``with`` as it comes. An error writing it (a full disk) is raised in the
    caller's thread, the writer's own exception: by the next :meth:`write`, else when the
    block ends. Leaving the block on an exception (an error, Ctrl-C, a signal) drops the
    pieces still waiting, and the thread has closed the file by the time ``__exit__``
    returns, so the temporary can go. A CSV piece's text is made by :data:`CSV_THREADS`
    threads at once (:class:`_ParallelCsv`), the bytes those of Arrow's CSV writer; in a
    CSV the times are text, as every haulcli file writes them (:func:`text_times`).
    ``background=False`` writes in the caller's thread, with Arrow's writers alone.
    """

    #: Pieces waiting for the writer thread at most (the one it writes not counted).
    QUEUE = 1
    _END = object()  # tells the thread that no more pieces come

    def __init__(
        self, path, schema: pa.Schema, fmt: str = "parquet", metadata=None, background=True
    ):
        self.path, self.format = Path(path), fmt
        self.schema = schema.with_metadata(metadata) if metadata else schema
        self.rows = 0
        self.background = background
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._raised = self._dropping = self._closing = False
        self._sink: _HashingFile | None = None

    def __enter__(self):
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq

        if self.format == "parquet":
            # Hashed as it is written, so the set's record of it needs no second read.
            self._sink = _HashingFile(self.path)
            try:
                self._writer = pq.ParquetWriter(self._sink, self.schema, **PARQUET_OPTIONS)
            except BaseException:
                self._sink.close()
                raise
        elif self.background:
            self._writer = _ParallelCsv(self.path, self.schema, CSV_THREADS)
        else:
            self._writer = pacsv.CSVWriter(self.path, text_times_schema(self.schema))
        if self.background:
            import queue
            import threading

            self._queue: queue.Queue[object] = queue.Queue(maxsize=self.QUEUE)
            self._thread = threading.Thread(
                target=self._drain, name=f"haulcli-write-{self.path.name}", daemon=True
            )
            self._thread.start()
        return self

    def write(self, table: pa.Table) -> None:
        """Write one piece (in the writer thread: queued, once there is room).

        Raises
        ------
        BaseException
            The writer thread's error on an earlier piece (``OSError`` for a full disk).
        """
        table = table.replace_schema_metadata(self.schema.metadata)
        if self._thread is None:
            self._writer.write_table(text_times(rounded(table)) if self.format == "csv" else table)
        else:
            self._raise_error()
            self._queue.put(table)  # blocks while the queue is full; a signal interrupts
        self.rows += table.num_rows

    def _drain(self) -> None:
        """The writer thread: write each piece as it comes until the end, then close the
        file. After an error, or when the caller left on one, the pieces are taken and
        dropped, so the caller never waits on a full queue."""
        import queue

        try:
            while True:
                try:
                    table = self._queue.get(timeout=0.1)
                except queue.Empty:  # the caller was interrupted before it could say end
                    if self._closing:
                        break
                    continue
                if table is self._END:
                    break
                if self._error is None and not self._dropping:
                    try:
                        self._writer.write_table(table)
                    except BaseException as exc:  # raised in the caller's thread
                        self._error = exc
                table = None  # not held while the next piece is awaited
        finally:
            try:
                self._close(complete=self._error is None and not self._dropping)
            except BaseException as exc:
                if self._error is None:
                    self._error = exc

    def _close(self, complete: bool) -> None:
        """Close the file; a complete Parquet file's size and digest kept for
        :meth:`OutputSet.records`."""
        try:
            self._writer.close()
        finally:
            if self._sink is not None:
                self._sink.close()
        if complete and self._sink is not None:
            status = os.stat(self.path)
            key = (status.st_size, status.st_mtime_ns, self._sink.hexdigest())
            _HASHED[os.fspath(self.path)] = key

    def _raise_error(self) -> None:
        """Raise the writer thread's error in the caller's thread (once: the thread keeps
        it, so it writes nothing more)."""
        if self._error is not None and not self._raised:
            self._raised = True
            raise self._error

    def __exit__(self, exc_type, exc, tb):
        if self._thread is None:
            self._close(complete=exc_type is None)
            return False
        self._dropping = exc_type is not None
        try:
            self._queue.put(self._END)
            self._thread.join()
        except BaseException:  # interrupted waiting (Ctrl-C twice): the thread ends alone
            self._dropping = self._closing = True
            raise
        if exc_type is None:
            self._raise_error()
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

    def detach(self) -> list[tuple[Path, Path]]:
        """Hand this set's temporaries (and their targets) over to another set
        (:meth:`adopt`, in another process, say): this one no longer removes them."""
        pending, self._pending = self._pending, []
        return pending

    def adopt(self, pending: list[tuple[Path, Path]]) -> None:
        """Take temporaries another set wrote (:meth:`detach`) into this one: renamed in
        with its commit, removed if it is left without one."""
        self._pending += [(Path(tmp), Path(target)) for tmp, target in pending]

    @property
    def targets(self) -> list[Path]:
        return [target for _, target in self._pending]

    def records(self) -> dict[str, dict]:
        """Every file of the set so far, by its target's name: its size and
        ``sha256:<hex>`` (:class:`haulcli.contract.OutputRecord`), for the summary
        written last to record what the others are."""
        import hashlib

        found = {}
        for tmp, target in self._pending:
            hashed, status = _HASHED.pop(os.fspath(tmp), None), os.stat(tmp)
            if hashed is not None and hashed[:2] == (status.st_size, status.st_mtime_ns):
                found[target.name] = {"bytes": hashed[0], "sha256": "sha256:" + hashed[2]}
                continue
            with open(tmp, "rb") as fh:
                digest = hashlib.file_digest(fh, "sha256").hexdigest()
                size = os.fstat(fh.fileno()).st_size
            found[target.name] = {"bytes": size, "sha256": "sha256:" + digest}
        return found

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


def failed_set(outputs: OutputSet, paths, summary) -> Path | None:
    """Put a failed run's summary (``status`` ``failed``) into ``outputs`` in place of
    whatever it had begun: beside a last good set (a summary there with ``status``
    ``ok``) as ``<stem>.failed.json``, that set left exactly as it was; else as
    ``<stem>.summary.json``, every earlier table of the log removed with the commit.

    ``paths`` is the log's :class:`~haulcli.contract.LogOutputs`. Returns the good
    summary kept, or None where there was none.
    """
    outputs.discard()
    try:
        good = json.loads(paths.summary.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        good = None
    if isinstance(good, dict) and (good.get("quality") or {}).get("status") == "ok":
        outputs.json(paths.failed, summary)
        return paths.summary
    for stale in paths.data_files():
        outputs.remove(stale)
    outputs.json(paths.summary, summary)
    return None


def sweep(folder, names=None) -> int:
    """Remove the temporaries of outputs in ``folder`` (of the targets named ``names``,
    every one without) that a process killed outright (SIGKILL, out of memory) left; an
    old file a commit had moved aside (:func:`aside_name`) goes back where its target is
    missing (the commit never ended). Only for a folder no running process writes into
    (a batch holds its folder's lock). Return how many were removed or put back."""
    folder = Path(folder)
    try:
        entries = os.listdir(folder)
    except OSError:
        return 0
    removed = 0
    for entry in entries:
        if not (entry.startswith(".") and entry.endswith(".tmp")):
            continue
        target, _, token = entry[1 : -len(".tmp")].rpartition(".")
        if not target or (names is not None and target not in names):
            continue
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            if token.startswith("old-") and not os.path.lexists(folder / target):
                os.replace(folder / entry, folder / target)  # the commit never ended
            else:
                os.unlink(folder / entry)
            removed += 1
    return removed


def aside_name(target: Path) -> Path:
    """Where :meth:`OutputSet.commit` keeps a target's old file while it renames the new
    set in: a temporary name a sweep of the folder recognises (and puts back if a killed
    process left the target missing)."""
    return target.with_name(f".{target.name}.old-{os.getpid()}.tmp")


def write_workbook(target, sheets) -> None:
    """An Excel workbook (``.xlsx``, through xlsxwriter) at ``target``, atomically: one
    sheet a ``(name, columns, rows)`` of ``sheets`` (rows dicts by column), its header
    row the columns with their units (``payload_t [t]``, :func:`haulcli.contract.
    unit_of`), frozen; numbers rounded by the precision rule and shown to its decimals
    (:func:`haulcli.contract.csv_digits`), booleans as the workbook's own, text always
    as text (never a formula), blank where a value cannot be had."""
    import xlsxwriter

    from haulcli.contract import csv_digits, csv_significant, round_number, unit_of

    with atomic_path(target) as tmp:
        book = xlsxwriter.Workbook(str(tmp), {"nan_inf_to_errors": True})
        bold = book.add_format({"bold": True, "text_wrap": True, "valign": "top"})
        formats: dict[str, Any] = {}

        def number_format(name: str):
            digits, figures = csv_digits(name), csv_significant(name)
            code = (
                f"0.{'0' * (figures - 1)}E+00"
                if figures
                else ("0" if not digits else f"0.{'0' * digits}")
                if digits is not None
                else "General"
            )
            if code not in formats:
                formats[code] = book.add_format({"num_format": code})
            return formats[code]

        for title, columns, rows in sheets:
            sheet = book.add_worksheet(title[:31])
            if not columns:
                sheet.write_string(0, 0, f"no {title} in these results")
                continue
            for j, column in enumerate(columns):
                unit = unit_of(column)
                sheet.write_string(0, j, f"{column} [{unit}]" if unit else column, bold)
                sheet.set_column(j, j, max(10, min(28, len(column) + len(unit) + 4)))
            sheet.freeze_panes(1, 0)
            for i, row in enumerate(rows, start=1):
                for j, column in enumerate(columns):
                    value = row.get(column)
                    if value is None or (isinstance(value, float) and value != value):
                        continue
                    if isinstance(value, bool):
                        sheet.write_boolean(i, j, value)
                    elif isinstance(value, int):
                        sheet.write_number(i, j, value)
                    elif isinstance(value, float):
                        value = round_number(value, column)
                        sheet.write_number(i, j, value, number_format(column))
                    else:
                        sheet.write_string(i, j, str(value))
        book.close()


def check_out_folder(out) -> Path:
    """Make sure ``--out`` is a folder haulcli can write, before any work is done.

    Raises
    ------
    UsageError
        It is a file, below a file, cannot be created, or cannot be written (read-only
        mount, permissions); the message gives the operating system's reason.
    """
    from haulcli.errors import UsageError

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"out {out}: is a file, not a folder", field="out")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".haulcli-write-test.", dir=out)
        try:
            os.close(fd)
        finally:
            os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise UsageError(f"out {out}: cannot write there ({reason})", field="out") from None
    return out
