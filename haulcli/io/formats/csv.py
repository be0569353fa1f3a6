"""A CSV log: its encoding, dialect and header sniffed, its rows streamed as text.

:class:`CsvFile` sniffs the encoding (UTF-8, UTF-16 with a byte-order mark, else
Windows-1252), the delimiter (comma, semicolon, tab or bar) and the decimal mark from the
header and the first lines, and streams the file as UTF-8 through :class:`Transcoder`
(every column read as a string), so that a byte that is not text costs only the cell it
is in. It keeps the lines the parser skipped for a wrong field count
(:class:`SkippedLines`) and the blank lines, so that rows map back to line numbers.
"""

from __future__ import annotations

import codecs
import csv
import io
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

from haulcli.errors import UsageError
from haulcli.io.formats.base import PREAMBLE_LINES
from haulcli.io.validation import Problems, ReadError

#: Bytes of a CSV file's start read to check it, find its header and sniff its dialect.
HEAD_BYTES = 1 << 16
#: Lines after the header the dialect is sniffed from.
SNIFF_LINES = 50
#: Lines with a wrong field count whose line numbers are looked up; the rest are counted.
INVALID_LINES_KEPT = 10_000
#: The longest line of a CSV log read (bytes, as UTF-8): a log's line is a few hundred;
#: one longer is not a log's, and is refused before it is parsed.
MAX_LINE_BYTES = 1 << 20
#: Characters of a skipped line quoted in its problem.
QUOTED_CHARS = 80
#: Lines with bytes that are not text, listed one by one (the rest are counted).
ENCODING_LINES_KEPT = 50
#: Delimiters sniffed, in order of preference on a tie; names ``--delimiter`` takes.
DELIMITERS = (",", ";", "\t", "|")
DELIMITER_NAMES = {"comma": ",", "semicolon": ";", "tab": "\t", "\\t": "\t", "bar": "|"}
DECIMALS = (".", ",")
_BOMS = ((codecs.BOM_UTF8, "utf-8-sig"), (codecs.BOM_UTF16_LE, "utf-16"),
         (codecs.BOM_UTF16_BE, "utf-16"))  # fmt: skip
_COMMA_NUMBER = re.compile(r"^[-+]?(\d{1,3}(\.\d{3})+|\d+),\d+$")
_POINT_NUMBER = re.compile(r"^[-+]?\d+\.\d+$")
_THOUSANDS_ONLY = re.compile(r"^[-+]?\d{1,3}(\.\d{3})+$")


def delimiter_option(value: str | None) -> str | None:
    """``--delimiter`` as the character (``tab`` and ``\\t`` for a tab); UsageError else."""
    if value is None:
        return None
    found = DELIMITER_NAMES.get(value.lower(), value)
    if found not in DELIMITERS:
        raise UsageError(
            f"delimiter {value!r}: expected one of ',', ';', '|' or tab (also: comma, "
            "semicolon, bar)",
            field="delimiter",
        )
    return found


def decimal_option(value: str | None) -> str | None:
    """``--decimal``: ``.`` or ``,`` (also ``point`` and ``comma``); UsageError else."""
    if value is None:
        return None
    found = {"point": ".", "dot": ".", "comma": ","}.get(value.lower(), value)
    if found not in DECIMALS:
        raise UsageError(f"decimal {value!r}: expected '.' or ','", field="decimal")
    return found


def sniff_encoding(head: bytes) -> str:
    """The encoding of a CSV file from its first bytes; ReadError for a binary file."""
    for bom, encoding in _BOMS:
        if head.startswith(bom):
            return encoding
    if b"\x00" in head:
        raise ReadError("unreadable", "not a text CSV file (binary content)")
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        if exc.reason != "unexpected end of data":  # not a character cut by the head's end
            return "cp1252"  # an export from an older Windows tool
    return "utf-8"


def sniff_dialect(lines: list[str], delimiter=None, decimal=None) -> tuple[str, str]:
    """(delimiter, decimal mark) of a CSV from its header and first data lines.

    The delimiter is the one that splits the header into the most fields and the data
    lines into as many; the decimal mark is a comma where numbers are written with one
    and never with a point (a comma-delimited file has a point).
    """
    if delimiter is None:
        best = (0.0, 0)
        delimiter = ","
        for candidate in DELIMITERS:
            counts = [len(row) for row in csv.reader(lines, delimiter=candidate)]
            if not counts or counts[0] < 2:
                continue
            data = counts[1:] or counts
            agree = sum(c in (counts[0], counts[0] + 1) for c in data) / len(data)
            if (agree, counts[0]) > best:
                best, delimiter = (agree, counts[0]), candidate
    if decimal is None:
        decimal = "."
        if delimiter != ",":
            cells = [c.strip() for row in csv.reader(lines[1:], delimiter=delimiter) for c in row]
            comma = sum(bool(_COMMA_NUMBER.match(c)) for c in cells)
            point = sum(bool(_POINT_NUMBER.match(c)) and not _THOUSANDS_ONLY.match(c)
                        for c in cells)  # fmt: skip
            decimal = "," if comma and not point else "."
    return delimiter, decimal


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
        self.blank: list[int] = []
        """Line numbers of blank lines after the header (the parser passes over them)."""
        self.header_line = 1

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
                if number > self.header_line and line.rstrip("\r\n") in wanted:
                    self.lines.append(number)

    def line(self, row: int) -> int:
        """The CSV line of a 0-based data row (the header is line 1)."""
        passed = np.unique(np.array([*(self.lines or []), *self.blank], dtype=np.int64))
        base = row + self.header_line + 1
        return int(base + np.searchsorted(passed - np.arange(len(passed)), base, side="right"))

    def report(self, problems: Problems) -> None:
        """Add a problem per kept line, and one for the lines beyond those."""
        lines: list[int | None] = list(self.lines or [])
        lines += [None] * (len(self.kept) - len(lines))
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


class Transcoder(io.RawIOBase):
    """A text file's bytes as UTF-8 whatever its encoding, for the CSV parser.

    Bytes that are not text in the encoding become U+FFFD (so the cell holding one reads
    as text and is dropped, not the file); the lines they are on are noted, and so are
    the blank lines after the header.
    """

    def __init__(self, path: Path, encoding: str, header_line: int, block: int = 1 << 20):
        super().__init__()
        self._file = open(path, "rb")
        self._decoder = codecs.getincrementaldecoder(encoding)(errors="replace")
        self._block = block
        self._buffer = b""
        self._done = False
        self._line = 1  # the line the next byte is on
        self._open = 0  # bytes of that line so far
        self._last = 0  # the byte before the next one
        self.header_line = header_line
        self.replaced: list[tuple[int, str]] = []
        self.replaced_count = 0
        self._tail = ""  # the end of the line the next byte is on, for a noted line's text
        self._open_entry: int | None = None  # a noted line still going on
        self.blank: list[int] = []

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        while len(self._buffer) < len(buffer) and not self._done:
            raw = self._file.read(self._block)
            self._done = not raw
            text = self._decoder.decode(raw, final=self._done)
            data = text.encode("utf-8")
            self._note(text, data)
            self._buffer += data
        n = min(len(buffer), len(self._buffer))
        buffer[:n] = self._buffer[:n]
        self._buffer = self._buffer[n:]
        return n

    def _note(self, text: str, data: bytes) -> None:
        """Record the blank lines and the lines with replaced bytes of a decoded block."""
        if not data:
            return
        bytes_ = np.frombuffer(data, np.uint8)
        newlines = np.flatnonzero(bytes_ == 10)
        if newlines.size:
            length = np.diff(newlines, prepend=-1) - 1
            length[0] += self._open
            if int(length.max()) > MAX_LINE_BYTES:
                self._too_long(self._line + int(np.argmax(length)))
            before = np.where(newlines > 0, bytes_[np.maximum(newlines - 1, 0)], self._last)
            blank = (length == 0) | ((length == 1) & (before == 13))
            lines = self._line + np.arange(newlines.size)
            self.blank += lines[blank & (lines > self.header_line)].tolist()
            self._open = len(data) - 1 - int(newlines[-1])
        else:
            self._open += len(data)
        if self._open > MAX_LINE_BYTES:
            self._too_long(self._line + int(newlines.size))
        if "\ufffd" in text or self._open_entry is not None:
            self._replaced(text)
        cut = text.rfind("\n")
        self._tail = (self._tail + text if cut < 0 else text[cut + 1 :])[-QUOTED_CHARS:]
        self._line += newlines.size
        self._last = int(bytes_[-1])

    def _too_long(self, line: int) -> None:
        raise ReadError(
            "unreadable",
            f"line {line} is longer than {MAX_LINE_BYTES >> 20} MiB: not a log's line "
            "(a file of another kind, or its line ends lost?)",
        )

    def _replaced(self, text: str) -> None:
        """Note the lines of a block's replaced bytes, each with its text (whole, also when
        it began in the block before or goes on in the next)."""
        first_end = text.find("\n")
        start = 0
        if self._open_entry is not None:  # a noted line that went on into this block
            line, head = self.replaced[self._open_entry]
            rest = text[: first_end if first_end >= 0 else None]
            self.replaced[self._open_entry] = (line, (head + rest)[: 2 * QUOTED_CHARS])
            if first_end < 0:
                self.replaced_count += text.count("\ufffd")
                return
            self._open_entry, start = None, first_end + 1
        self.replaced_count += text.count("\ufffd", start)
        while len(self.replaced) < ENCODING_LINES_KEPT:
            at = text.find("\ufffd", start)
            if at < 0:
                break
            begin = text.rfind("\n", 0, at) + 1
            end = text.find("\n", at)
            prefix = self._tail if begin == 0 else ""
            body = text[begin:end] if end >= 0 else text[begin:]
            line = self._line + text.count("\n", 0, at)
            self.replaced.append((line, (prefix + body)[: 2 * QUOTED_CHARS]))
            if end < 0:
                self._open_entry = len(self.replaced) - 1
                break
            start = end + 1

    def report(self, problems: Problems, encoding: str) -> None:
        for line, text in self.replaced:
            problems.add(
                "encoding",
                f"bytes that are not {encoding} text (replaced; a number holding one is dropped)",
                row=line,
                value=text.rstrip("\r")[:QUOTED_CHARS],
            )
        more = self.replaced_count - len(self.replaced)
        if more > 0 and len(self.replaced) >= ENCODING_LINES_KEPT:
            problems.add("encoding", f"{more} more bytes that are not text", count=more)

    def close(self) -> None:
        self._file.close()
        super().close()


class CsvFile:
    """A CSV log opened (:class:`~haulcli.io.formats.base.LogFile`): its encoding,
    dialect and header sniffed, its rows streamed as text through :class:`Transcoder`.

    Parameters
    ----------
    path : Path
        The file (standard input spooled to one first).
    delimiter, decimal : str, optional
        The CSV delimiter and decimal mark as ``--delimiter`` and ``--decimal`` give them
        (checked: :func:`delimiter_option`, :func:`decimal_option`); else sniffed.
    skip_rows : int, optional
        Lines above the header (``--skip-rows``); else the header is the first line that
        looks like one (:func:`~haulcli.io.plan.looks_like_header`) within
        :data:`~haulcli.io.formats.base.PREAMBLE_LINES`, or the first line.
    mapped : collection of str, optional
        The columns ``--map`` names, which make a line a header too.
    """

    def __init__(self, path: Path, delimiter=None, decimal=None, skip_rows=None, mapped=()):
        self.path = path
        self.encoding = "utf-8"
        self.delimiter = delimiter or ","
        self.decimal = decimal or "."
        self.skipped = SkippedLines()
        self.skip_rows = skip_rows
        self.mapped = tuple(mapped)
        self.header_units: dict[str, str] = {}
        self._names: list[str] = []
        self._stream: Transcoder | None = None
        self.headers = self._headers(delimiter, decimal)

    def _headers(self, delimiter, decimal) -> list[str]:
        forced = delimiter  # the option as given (Excel's sep= line may set it below)
        with open(self.path, "rb") as fh:
            head = fh.read(HEAD_BYTES)
        if not head.strip():
            raise ReadError("empty", "the file is empty")
        self.encoding = sniff_encoding(head)
        text = codecs.getincrementaldecoder(self.encoding)(errors="replace").decode(head)
        lines = text.splitlines()
        if len(head) == HEAD_BYTES and len(lines) > 1:
            lines = lines[:-1]  # cut by the head's end
        at = 0
        while at < len(lines) and not lines[at].strip():
            at += 1
        match = re.fullmatch(r"\s*sep=(.)\s*", lines[at]) if at < len(lines) else None
        if match and delimiter is None:  # Excel's hint line: sep=;
            delimiter = match.group(1)
        if match:
            at += 1
        if self.skip_rows is not None:
            at = self.skip_rows
        if at >= len(lines):
            if self.skip_rows:
                raise ReadError(
                    "empty", f"--skip-rows {self.skip_rows}: the file has no line below those"
                )
            raise ReadError("empty", "the file holds no header line")
        if self.skip_rows is None:
            at = self._header_line(lines, at, delimiter, decimal)
        self.skipped.header_line = at + 1
        sample = [ln for ln in lines[at : at + SNIFF_LINES + 1] if ln.strip()]
        self.delimiter, self.decimal = sniff_dialect(sample, delimiter, decimal)
        headers = [h.strip() for h in next(csv.reader([lines[at]], delimiter=self.delimiter))]
        self._units_row(lines, at, headers)
        if len(headers) < 2:
            split = f" split at --delimiter {forced!r}" if forced else ""
            if match and not forced:
                split = f" split at {delimiter!r} (its sep= line)"
            hint = ": another delimiter? (leave --delimiter out to sniff it)" if forced else ""
            raise ReadError(
                "unreadable",
                f"not a CSV log: the first line{split} has one field ({lines[at][:60]!r}){hint}",
            )
        self._names = _unique(headers, self._extra_field(sample, len(headers)))
        return headers

    def _header_line(self, lines: list[str], at: int, delimiter, decimal) -> int:
        """The line of the log's header: the first from ``at`` on (within
        :data:`PREAMBLE_LINES`) that looks like one, each split as its own dialect
        sniffs; ``at`` where none does (its problems are then reported as they are)."""
        from haulcli.io.plan import looks_like_header

        for i in range(at, min(at + PREAMBLE_LINES, len(lines))):
            if not lines[i].strip():
                continue
            sample = [ln for ln in lines[i : i + SNIFF_LINES + 1] if ln.strip()]
            split, _ = sniff_dialect(sample, delimiter, decimal)
            cells = next(csv.reader([lines[i]], delimiter=split), [])
            if looks_like_header(cells, self.mapped):
                return i
        return at

    def _units_row(self, lines: list[str], at: int, headers: list[str]) -> None:
        """A units row right under the header (``s;kPa;kPa;...``): its units noted for
        the headers (:attr:`header_units`) and the row passed over as part of the header."""
        from haulcli.io.plan import units_row

        if at + 1 >= len(lines):
            return
        cells = next(csv.reader([lines[at + 1]], delimiter=self.delimiter), [])
        units = units_row(cells)
        if units is None:
            return
        self.header_units = {h: u for h, u in zip(headers, units, strict=False) if u}
        self.skipped.header_line = at + 2

    def _extra_field(self, sample: list[str], fields: int) -> bool:
        """Data lines that end with one delimiter more than the header (a trailing one)."""
        rows = list(csv.reader(sample[1:], delimiter=self.delimiter))
        return bool(rows) and all(len(r) == fields + 1 and not r[-1].strip() for r in rows)

    def batches(
        self, columns: list[str], batch_rows: int, block_bytes: int
    ) -> Iterator[pa.RecordBatch]:
        """The named columns as text (blanks as ``""``), in blocks of ``block_bytes``."""
        names = self._names
        wanted = [names[self.headers.index(c)] for c in columns]
        self._stream = Transcoder(self.path, self.encoding, self.skipped.header_line)
        try:
            reader = pacsv.open_csv(
                io.BufferedReader(self._stream, buffer_size=block_bytes),
                read_options=pacsv.ReadOptions(
                    block_size=block_bytes,
                    skip_rows=self.skipped.header_line,
                    column_names=names,
                ),
                parse_options=pacsv.ParseOptions(
                    delimiter=self.delimiter, invalid_row_handler=self.skipped
                ),
                convert_options=pacsv.ConvertOptions(
                    column_types={n: pa.string() for n in names},
                    include_columns=wanted,
                    strings_can_be_null=False,
                ),
            )
            for batch in reader:
                yield batch.rename_columns(columns)
        except (pa.ArrowException, OSError, UnicodeError) as exc:
            raise ReadError("unreadable", f"the CSV file cannot be parsed: {exc}") from exc
        finally:
            self.skipped.blank = self._stream.blank

    def finish(self, problems: Problems) -> None:
        """After the last batch: rows renumbered as lines, skipped lines reported."""
        self.skipped.locate(self.path, self.encoding)
        problems.shift_rows(self.line)
        self.skipped.report(problems)
        if self._stream is not None:
            self._stream.report(problems, self.encoding)

    def line(self, row: int) -> int:
        """The file's line of a 0-based data row."""
        return self.skipped.line(row)

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()


def _unique(headers: list[str], extra: bool) -> list[str]:
    """Column names for the parser: the headers, repeats made unique, and an empty last
    one where the data lines end with a trailing delimiter."""
    names, seen = [], set()
    tried: dict[str, int] = {}  # the last number each header was given
    for header in [*headers, ""] if extra else headers:
        name, n = header, tried.get(header, 1)
        if n > 1:
            name = f"{header}\x00{n}"
        while name in seen:  # linear in the headers: each number is tried once per header
            n += 1
            name = f"{header}\x00{n}"
        tried[header] = n
        seen.add(name)
        names.append(name)
    return names
