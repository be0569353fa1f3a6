"""Fuzz tests: malformed logs made from the sample logs, run through the CLI in-process.

Hypothesis edits the sample logs (bytes, lines, columns, cells, times, delimiters and
encodings of the CSV logs; types, nulls, values and bytes of the Parquet log) and runs
``analyze --seconds csv`` and ``check`` on each through typer's ``CliRunner``. Every case
must end with exit 0, 1 or 2, a message on stderr when not 0, no traceback and no
"internal error" line, no numeric warning (overflow, invalid value) from haulcli's code,
no temporary file in ``--out``, and the outputs the exit code promises
(docs/outputs.md). Edits that only remove samples (a blank or NaN cell, a
deleted data line or Parquet row) must leave every other second's rows exactly as in
the clean log's table.

An edit is a small tuple, so a failing case prints as a short reproducer: the base log
and the edits applied to it. How many cases run comes from the loaded hypothesis
profile (tests/conftest.py): each fuzz test runs its share of the profile's
``max_examples`` (the suite's profile: 20 each), so ``make fuzz`` runs thousands in all.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import random
import shutil
import warnings
from datetime import UTC, datetime, timedelta, timezone
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, SUITE_EXAMPLES
from hypothesis import given, note, reject, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from haulcli.cli import app

RUNNER = CliRunner()


def examples(share: float) -> settings:
    """Settings for one fuzz test: the suite's :data:`SUITE_EXAMPLES`, or ``share`` of a
    larger loaded profile's ``max_examples`` (make fuzz)."""
    total = settings.default.max_examples
    return settings(max_examples=max(1, round(total * share)) if total > SUITE_EXAMPLES else total)


# -- the sample logs ---------------------------------------------------------------------


def _head(data: bytes, lines: int) -> bytes:
    return b"".join(data.splitlines(keepends=True)[:lines])


CYCLE = (SAMPLES / "cycle.csv").read_bytes()
LONG = (SAMPLES / "cycle_long.csv").read_bytes()
PARQUET = pq.read_table(SAMPLES / "cycle_parquet.parquet")
#: Fields per second in the long sample.
LONG_FIELDS = 7

#: CSV logs to edit, the quick ones first (hypothesis shrinks towards them). The whole
#: wide cycle is over 64 KiB, past the head the readers sniff.
CSV_BASES = {
    "cycle[:120s]": _head(CYCLE, 121),
    "long[:60s]": _head(LONG, 1 + LONG_FIELDS * 60),
    "cycle": CYCLE,
    "long[:300s]": _head(LONG, 1 + LONG_FIELDS * 300),
}
#: Clean logs for the sample-removal cases.
REMOVAL_BASES = ("cycle[:120s]", "long[:60s]", "parquet", "cycle", "long[:300s]")

POSITION_OF_FIELD = {
    "Left Front": "LF",
    "Right Front": "RF",
    "Left Rear": "LR",
    "Right Rear": "RR",
}
POSITIONS = ("LF", "RF", "LR", "RR")


# -- running a case ----------------------------------------------------------------------


class Scratch:
    """A folder per case under one module-wide folder, removed when the case ends."""

    def __init__(self, root: Path):
        self.root = root
        self.counter = itertools.count()
        self.clean: dict[str, tuple[str, list[str]]] = {}

    @contextlib.contextmanager
    def case(self):
        folder = self.root / f"case{next(self.counter)}"
        folder.mkdir()
        try:
            yield folder
        finally:
            shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return Scratch(tmp_path_factory.mktemp("fuzz"))


def invoke(args, data: bytes | None = None):
    """One haulcli command in-process (``data`` is standard input)."""
    return RUNNER.invoke(app, [str(a) for a in args], input=data)


def _numeric_warnings(caught) -> list[str]:
    """Numeric RuntimeWarnings (overflow, invalid value) raised in haulcli's own code:
    outside the tests each would print a line with a source path on the user's stderr,
    and most mean a number computed from values that should have been dropped."""
    return sorted(
        {
            f"{Path(w.filename).name}:{w.lineno}: {w.message}"
            for w in caught
            if issubclass(w.category, RuntimeWarning) and f"{os.sep}haulcli{os.sep}" in w.filename
        }
    )


def _raise_with_traceback(args, data) -> None:
    """Run the command again with --debug and raise what it raised, so the failure
    shows the traceback (and hypothesis tells different bugs apart by where they are)."""
    again = invoke(["--debug", *args], data)
    exc = again.exception
    if exc is not None and not isinstance(exc, SystemExit):
        exc.add_note(f"command: haulcli {' '.join(map(str, args))}")
        raise exc


def _strict_json(text: str):
    def refuse(constant):
        raise ValueError(f"{constant} in JSON")

    return json.loads(text, parse_constant=refuse)


def _temporaries(folder: Path) -> list[str]:
    if not folder.exists():
        return []
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def ends_cleanly(args, data=None, out: Path | None = None):
    """Run one command and assert it ended as every command must; return the result."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        result = invoke(args, data)
    said = (
        f"haulcli {' '.join(map(str, args))}\n"
        f"stdout: {result.stdout[-1500:]}\nstderr: {result.stderr[-3000:]}"
    )
    if (
        result.exception is not None and not isinstance(result.exception, SystemExit)
    ) or "internal error" in result.stderr:
        _raise_with_traceback(args, data)
    assert result.exception is None or isinstance(result.exception, SystemExit), said
    assert "internal error" not in result.stderr, said
    assert "Traceback" not in result.output, said
    assert result.exit_code in (0, 1, 2), said
    if result.exit_code:
        assert result.stderr.strip(), said
    if out is not None:
        assert _temporaries(out) == [], said
    assert _numeric_warnings(caught) == [], said
    return result


def _check_outputs(out: Path, stem: str, code: int) -> None:
    """The outputs an analyze exit code promises: all of them, or the summary alone."""
    names = sorted(p.name for p in out.iterdir()) if out.exists() else []
    data_files = [f"{stem}.seconds.csv", f"{stem}.events.csv", f"{stem}.cycles.csv"]
    if code == 2:
        return
    assert f"{stem}.summary.json" in names, names
    summary = _strict_json((out / f"{stem}.summary.json").read_text(encoding="utf-8"))
    status = summary["quality"]["status"]
    if code == 0:
        assert status == "ok", summary["quality"]
        assert set(data_files[:2]) <= set(names), names
    else:
        assert status == "failed", summary["quality"]
        assert not set(data_files) & set(names), names


def run_log(folder: Path, name: str, content: bytes, analyze_flags=(), check_flags=(), stdin=False):
    """``analyze --seconds csv`` and ``check`` on one log; both must end cleanly.

    Returns the analyze result and its --out folder.
    """
    log = folder / name
    log.write_bytes(content)
    out = folder / "out"
    source, data = ("-", content) if stdin else (log, None)
    stem = "stdin" if stdin else Path(name).stem
    args = ["analyze", source, "--out", out, "--seconds", "csv", *analyze_flags]
    note(f"haulcli {' '.join(map(str, args))}")
    analyzed = ends_cleanly(args, data, out)
    _check_outputs(out, stem, analyzed.exit_code)
    checked = ends_cleanly(["check", source, *check_flags], data)
    if "--json" in check_flags and checked.exit_code != 2:
        _strict_json(checked.stdout)
    if analyzed.exit_code != 2 and checked.exit_code != 2:
        # check says exactly whether the data would stop the analysis
        assert checked.exit_code == analyzed.exit_code, (analyzed.stderr, checked.stderr)
    return analyzed, out


#: analyze's options, with the check options that read the log the same way.
FLAGS = st.sampled_from(
    [
        ((), ()),
        ((), ("--json",)),
        (("--strict",), ("--strict",)),
        (("--quiet",), ("--quiet",)),
        (("--ground", "oilsand", "--ground-mode", "moving"), ()),
        (("--balance",), ()),
        (("--units", "psi"), ("--units", "psi")),
        (("--max-gap", "1"), ("--max-gap", "1")),
    ]
)


# -- CSV edits ---------------------------------------------------------------------------

WHERE = st.integers(min_value=0, max_value=1 << 19)
SPECIAL_BYTES = [0x00, 0xFF, 0xC3, 0x80, 0xEF, ord('"'), ord(","), ord("\n"), ord("\r"), 0x1A]
BYTE = st.one_of(st.sampled_from(SPECIAL_BYTES), st.integers(0, 255))


def byte_edits():
    return st.one_of(
        st.tuples(st.just("flip"), WHERE, BYTE),
        st.tuples(st.just("insert"), WHERE, st.binary(min_size=1, max_size=8)),
        st.tuples(st.just("delete"), WHERE, st.integers(1, 200)),
        st.tuples(st.just("cut"), WHERE, st.just(0)),
    )


def apply_byte_edit(data: bytes, edit) -> bytes:
    kind, where, arg = edit
    at = where % (len(data) + 1)
    if kind == "flip" and data:
        at = where % len(data)
        return data[:at] + bytes([arg]) + data[at + 1 :]
    if kind == "insert":
        return data[:at] + arg + data[at:]
    if kind == "delete":
        return data[:at] + data[at + arg :]
    if kind == "cut":
        return data[:at]
    return data


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def line_edits():
    kinds = st.sampled_from(
        ["shuffle", "duplicate", "delete", "reverse", "blank", "move", "split", "join"]
    )
    return st.tuples(kinds, WHERE, st.integers(1, 40), st.integers(0, 1 << 16))


def apply_line_edit(data: bytes, edit) -> bytes:
    kind, where, size, seed = edit
    lines = _lines(data)
    i = where % len(lines)
    window = lines[i : i + size]
    if kind == "shuffle":
        random.Random(seed).shuffle(window)
        lines[i : i + size] = window
    elif kind == "duplicate":
        lines[i:i] = [lines[i]] * size
    elif kind == "delete":
        del lines[i : i + size]
    elif kind == "reverse":
        lines[i : i + size] = window[::-1]
    elif kind == "blank":
        lines[i:i] = [b""] * size
    elif kind == "move":
        line = lines.pop(i)
        lines.insert(seed % (len(lines) + 1), line)
    elif kind == "split":
        line = lines[i]
        cut = seed % (len(line) + 1)
        lines[i : i + 1] = [line[:cut], line[cut:]]
    elif kind == "join" and i + 1 < len(lines):
        lines[i : i + 2] = [lines[i] + lines[i + 1]]
    return b"\n".join(lines)


def _rows(data: bytes) -> tuple[list[list[bytes]], bool]:
    """CSV cells (the samples have no quoted fields) and whether the text ended in a newline."""
    lines = _lines(data)
    ends = lines[-1] == b""
    if ends:
        lines = lines[:-1]
    return [line.split(b",") for line in lines], ends


def _join(rows: list[list[bytes]], ends: bool) -> bytes:
    return b"\n".join(b",".join(r) for r in rows) + (b"\n" if ends else b"")


HEADERS = [
    "LF",
    "RF",
    "LR",
    "RR",
    "lr_kpa",
    "LR (psi)",
    "LR (bar)",
    "LR (MPa)",
    "LR (furlongs)",
    "LF (kPa)",
    "Left Rear Suspension Cylinder",
    "time",
    "Timestamp",
    "ReadTime",
    "Date",
    "Time",
    "Field",
    "Value",
    "Name",
    "Cycle",
    "Payload (tons)",
    "Speed (mph)",
    "Ground Speed (m/s)",
    "",
    " ",
    '"',
    "[/x]",
    "Druck LF (kPa) °",
    "LF\tRF",
]
HEADER = st.one_of(st.sampled_from(HEADERS), st.text(max_size=12))


def column_edits():
    col = st.integers(0, 50)
    return st.one_of(
        st.tuples(st.just("rename"), col, HEADER),
        st.tuples(st.just("drop"), col, st.just("")),
        st.tuples(st.just("duplicate"), col, st.just("")),
        st.tuples(st.just("swap"), col, st.integers(0, 50).map(str)),
        st.tuples(st.just("add"), col, HEADER),
        st.tuples(st.just("swap-header"), col, st.integers(0, 50).map(str)),
    )


def apply_column_edit(data: bytes, edit) -> bytes:
    kind, col, arg = edit
    rows, ends = _rows(data)
    if not rows:
        return data
    width = len(rows[0])
    c = col % width
    if kind == "rename":
        rows[0][c] = arg.encode("utf-8", "surrogatepass")
    elif kind == "drop":
        for row in rows:
            if len(row) > c:
                del row[c]
    elif kind == "duplicate":
        for row in rows:
            if len(row) > c:
                row.insert(c, row[c])
    elif kind in ("swap", "swap-header"):
        d = int(arg) % width
        for row in rows[:1] if kind == "swap-header" else rows:
            if len(row) > max(c, d):
                row[c], row[d] = row[d], row[c]
    elif kind == "add":
        rows[0].insert(c, arg.encode("utf-8", "surrogatepass"))
        for i, row in enumerate(rows[1:]):
            row.insert(min(c, len(row)), str(i).encode())
    return _join(rows, ends)


NUMBER_CELLS = [
    "",
    "NaN",
    "nan",
    "N/A",
    "-",
    "null",
    "ERR",
    "#N/A",
    "---",
    "#VALUE!",
    "12 kPa",
    "1,234.5",
    "3321,4",
    "0x1F",
    "1e308",
    "1e309",
    "-1e309",
    "inf",
    "-inf",
    "Infinity",
    "9" * 400,
    "1e-320",
    "-0",
    "0",
    "-3321.4",
    "+3321.4",
    ".5",
    "5.",
    "1_000",
    "３３２１",
    "٣٣٢١",
    '"3321.4"',
    " 3321.4 ",
    "\t",
    "TRUE",
    "[/x]",
    "[bold]x",
    "9223372036854775808",
    "-9223372036854775809",
]
CELL = st.one_of(
    st.sampled_from(NUMBER_CELLS),
    st.floats().map(repr),
    st.integers(-(2**70), 2**70).map(str),
    st.text(max_size=12),
)


def cell_edits():
    where = st.tuples(st.integers(1, 1 << 14), st.integers(0, 50))
    return st.one_of(
        st.tuples(st.just("cell"), where, st.integers(1, 1), CELL),
        st.tuples(st.just("stride"), where, st.integers(1, 60), CELL),
        st.tuples(st.just("column"), where, st.integers(1, 1), CELL),
    )


def _data_rows(rows):
    return range(1, len(rows))


def apply_cell_edit(data: bytes, edit) -> bytes:
    kind, (row, col), stride, value = edit
    rows, ends = _rows(data)
    if len(rows) < 2:
        return data
    value = value.encode("utf-8", "surrogatepass")
    every = list(_data_rows(rows))
    if kind == "cell":
        targets = [every[row % len(every)]]
    elif kind == "stride":
        targets = every[row % len(every) :: stride]
    else:
        targets = every
    for r in targets:
        cells = rows[r]
        cells[col % len(cells)] = value
    return _join(rows, ends)


EPOCH = datetime(1970, 1, 1, tzinfo=UTC)


def _iso(t: datetime) -> str:
    return f"{t.year:04d}-{t.month:02d}-{t.day:02d}T{t:%H:%M:%S}Z"


def _epoch(t: datetime) -> float:
    return (t - EPOCH).total_seconds()


#: Whole-column rewrites of the time: each a function of the time and the first time.
TIME_FORMS = {
    "epoch-s": lambda t, t0: f"{_epoch(t):.0f}",
    "epoch-s-float": lambda t, t0: f"{_epoch(t) + 0.25:.3f}",
    "epoch-ms": lambda t, t0: f"{_epoch(t) * 1e3:.0f}",
    "epoch-us": lambda t, t0: f"{_epoch(t) * 1e6:.0f}",
    "epoch-ns": lambda t, t0: f"{_epoch(t) * 1e9:.0f}",
    "epoch-negative": lambda t, t0: f"{-_epoch(t):.0f}",
    "seconds": lambda t, t0: f"{(t - t0).total_seconds():g}",
    "seconds-negative": lambda t, t0: f"{(t - t0).total_seconds() - 1e6:g}",
    "seconds-huge": lambda t, t0: f"{1e20 + (t - t0).total_seconds() * 1e5:.0f}",
    "seconds-tiny": lambda t, t0: f"{(t - t0).total_seconds() * 1e-9:g}",
    "excel": lambda t, t0: f"{25569 + _epoch(t) / 86400:.8f}",
    "day-first": lambda t, t0: f"{t:%d.%m.%Y %H:%M:%S}",
    "us-12h": lambda t, t0: f"{t:%m/%d/%Y %I:%M:%S %p}",
    "slashes": lambda t, t0: f"{t:%Y/%m/%d %H:%M:%S}",
    "naive": lambda t, t0: f"{t:%Y-%m-%d %H:%M:%S}",
    "fraction": lambda t, t0: f"{t:%Y-%m-%dT%H:%M:%S.%f}Z",
    "offset": lambda t, t0: t.astimezone(timezone(timedelta(hours=5, minutes=30))).isoformat(),
    "zone-name": lambda t, t0: f"{t:%Y-%m-%d %H:%M:%S} MST",
    "year-9999": lambda t, t0: _iso(t.replace(year=9999)),
    "year-2300": lambda t, t0: _iso(t.replace(year=2300)),
    "year-1": lambda t, t0: _iso(t.replace(year=1)),
    "year-99999": lambda t, t0: "+99999" + _iso(t)[4:],
    "constant": lambda t, t0: _iso(t0),
    "backwards": lambda t, t0: _iso(t0 - (t - t0)),
    "half-hz": lambda t, t0: _iso(t0 + 2 * (t - t0)),
    "ten-hz": lambda t, t0: (t0 + (t - t0) / 10).isoformat(),
    "jitter": lambda t, t0: (
        (t + timedelta(milliseconds=(int(_epoch(t)) * 37) % 600 - 300))
        .isoformat()
        .replace("+00:00", "Z")
    ),
    "blank": lambda t, t0: "",
}
TIME_CELLS = [
    "",
    " ",
    "NaN",
    "0",
    "-1",
    "1e20",
    "-1e20",
    "1e308",
    "inf",
    "9999-12-31T23:59:59Z",
    "2024-02-30T06:00:00Z",
    "2024-03-04T25:00:00Z",
    "2024-03-04",
    "06:00:00",
    "1709532000000",
    "1709532000",
    "+275760-09-13T00:00:00Z",
    "0001-01-01T00:00:00Z",
    "2024-03-04T06:00:00+99:00",
    "yesterday",
    "[/x]",
]


def time_edits():
    window = st.tuples(st.integers(0, 1 << 14), st.integers(1, 1 << 14))
    return st.one_of(
        st.tuples(st.just("form"), window, st.sampled_from(sorted(TIME_FORMS))),
        st.tuples(
            st.just("cell"),
            window,
            st.one_of(st.sampled_from(TIME_CELLS), st.text(max_size=24)),
        ),
        st.tuples(st.just("split-date"), window, st.just("")),
    )


def _parse(cell: bytes) -> datetime | None:
    try:
        return datetime.strptime(cell.decode(), "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=UTC)
    except (ValueError, UnicodeDecodeError):
        return None


def apply_time_edit(data: bytes, edit) -> bytes:
    kind, (start, length), arg = edit
    rows, ends = _rows(data)
    if len(rows) < 2:
        return data
    every = list(_data_rows(rows))
    first = start % len(every)
    targets = every[first : first + length]
    t0 = _parse(rows[1][0]) or datetime(2024, 3, 4, 6, tzinfo=UTC)
    if kind == "split-date":  # separate Date and Time columns, as some exports have
        rows[0][0:1] = [b"Date", b"Time"]
        for r in every:
            t = _parse(rows[r][0])
            rows[r][0:1] = [f"{t:%Y-%m-%d}".encode(), f"{t:%H:%M:%S}".encode()] if t else [b"", b""]
        return _join(rows, ends)
    for r in targets:
        if kind == "cell":
            rows[r][0] = arg.encode("utf-8", "surrogatepass")
            break
        t = _parse(rows[r][0])
        with contextlib.suppress(OverflowError, ValueError):  # past year 9999: as it was
            rows[r][0] = TIME_FORMS[arg](t, t0).encode() if t is not None else rows[r][0]
    return _join(rows, ends)


DELIMITERS = [b";", b"\t", b"|", b" ", b";decimal-comma", b"header-only;", b"data-only;"]


def apply_delimiter(data: bytes, delimiter: bytes) -> bytes:
    if delimiter == b";decimal-comma":  # a European Excel export
        return data.replace(b",", b";").replace(b".", b",")
    if delimiter.startswith(b"header-only"):
        head, _, rest = data.partition(b"\n")
        return head.replace(b",", b";") + b"\n" + rest
    if delimiter.startswith(b"data-only"):
        head, _, rest = data.partition(b"\n")
        return head + b"\n" + rest.replace(b",", b";")
    return data.replace(b",", delimiter)


ENCODINGS = [
    "utf-8-sig",
    "utf-16",
    "utf-16-le",
    "utf-16-be",
    "utf-32",
    "latin-1",
    "cp1252",
    "latin-1 with a non-ASCII header",
    "double BOM",
    "BOM mid-file",
    "CRLF",
    "CR",
    "mixed line ends",
]


def apply_encoding(data: bytes, encoding: str) -> bytes:
    text = data.decode("utf-8", "surrogateescape")
    if encoding == "latin-1 with a non-ASCII header":
        return text.replace("Payload", "Zuladung (t) ° µ", 1).encode("latin-1", "replace")
    if encoding == "double BOM":
        return b"\xef\xbb\xbf\xef\xbb\xbf" + data
    if encoding == "BOM mid-file":
        middle = len(data) // 2
        return data[:middle] + b"\xef\xbb\xbf" + data[middle:]
    if encoding == "CRLF":
        return data.replace(b"\n", b"\r\n")
    if encoding == "CR":
        return data.replace(b"\n", b"\r")
    if encoding == "mixed line ends":
        lines = data.split(b"\n")
        return b"".join(line + (b"\r\n" if i % 3 else b"\n") for i, line in enumerate(lines))
    return text.encode(encoding, "surrogateescape" if encoding.startswith("utf-8") else "replace")


def apply_edits(data: bytes, edits) -> bytes:
    appliers = {
        "byte": apply_byte_edit,
        "line": apply_line_edit,
        "column": apply_column_edit,
        "cell": apply_cell_edit,
        "time": apply_time_edit,
    }
    for family, edit in edits:
        if family == "delimiter":
            data = apply_delimiter(data, edit)
        elif family == "encoding":
            data = apply_encoding(data, edit)
        else:
            data = appliers[family](data, edit)
    return data


def tagged(family: str, strategy):
    """Edits of one family, as ``(family, edit)``."""
    return st.tuples(st.just(family), strategy)


ANY_CSV_EDIT = st.one_of(
    tagged("byte", byte_edits()),
    tagged("line", line_edits()),
    tagged("column", column_edits()),
    tagged("cell", cell_edits()),
    tagged("time", time_edits()),
    tagged("delimiter", st.sampled_from(DELIMITERS)),
    tagged("encoding", st.sampled_from(ENCODINGS)),
)

CSV_BASE = st.sampled_from(list(CSV_BASES))
LOG_NAMES = st.sampled_from(
    ["log.csv", "log.CSV", "log", "log.txt", "[red] log.csv", "Zuladung µ.csv", "log.parquet"]
)


def _edited(base, edits) -> bytes:
    data = apply_edits(CSV_BASES[base], edits)
    note(f"log: {len(data)} bytes, starting {data[:160]!r}")
    return data


# -- the CSV fuzz tests ------------------------------------------------------------------


def given_csv(edits, **more):
    """``@given`` over a base CSV log, its edits and the analyze/check flags."""
    return given(base=CSV_BASE, edits=edits, flags=FLAGS, **more)


@examples(0.4)
@given_csv(st.lists(tagged("byte", byte_edits()), min_size=1, max_size=4))
def test_bytes(scratch, base, edits, flags):
    with scratch.case() as folder:
        run_log(folder, "log.csv", _edited(base, edits), *flags)


@examples(0.3)
@given_csv(st.lists(tagged("line", line_edits()), min_size=1, max_size=4))
def test_lines(scratch, base, edits, flags):
    with scratch.case() as folder:
        run_log(folder, "log.csv", _edited(base, edits), *flags)


@examples(0.3)
@given_csv(st.lists(tagged("column", column_edits()), min_size=1, max_size=3))
def test_columns(scratch, base, edits, flags):
    with scratch.case() as folder:
        run_log(folder, "log.csv", _edited(base, edits), *flags)


@examples(0.4)
@given_csv(st.lists(tagged("cell", cell_edits()), min_size=1, max_size=4), stdin=st.booleans())
def test_cells(scratch, base, edits, flags, stdin):
    with scratch.case() as folder:
        run_log(folder, "log.csv", _edited(base, edits), *flags, stdin=stdin)


@examples(0.4)
@given_csv(st.lists(tagged("time", time_edits()), min_size=1, max_size=3))
def test_times(scratch, base, edits, flags):
    with scratch.case() as folder:
        run_log(folder, "log.csv", _edited(base, edits), *flags)


@examples(0.25)
@given_csv(
    st.lists(
        st.one_of(
            tagged("delimiter", st.sampled_from(DELIMITERS)),
            tagged("encoding", st.sampled_from(ENCODINGS)),
        ),
        min_size=1,
        max_size=2,
    )
)
def test_delimiters_and_encodings(scratch, base, edits, flags):
    with scratch.case() as folder:
        run_log(folder, "log.csv", _edited(base, edits), *flags)


@examples(0.4)
@given_csv(st.lists(ANY_CSV_EDIT, min_size=1, max_size=5), name=LOG_NAMES)
def test_any_csv_edits(scratch, base, edits, flags, name):
    with scratch.case() as folder:
        run_log(folder, name, _edited(base, edits), *flags)


# -- Parquet -----------------------------------------------------------------------------

PARQUET_TYPES = {
    "string": pa.string(),
    "large_string": pa.large_string(),
    "int8": pa.int8(),
    "int32": pa.int32(),
    "int64": pa.int64(),
    "uint64": pa.uint64(),
    "float32": pa.float32(),
    "float16": pa.float16(),
    "bool": pa.bool_(),
    "binary": pa.binary(),
    "date32": pa.date32(),
    "timestamp[s]": pa.timestamp("s"),
    "timestamp[ns]": pa.timestamp("ns"),
    "timestamp[ms, Edmonton]": pa.timestamp("ms", tz="America/Edmonton"),
    "timestamp[us] naive": pa.timestamp("us"),
    "time32": pa.time32("s"),
    "duration": pa.duration("s"),
    "decimal": pa.decimal128(20, 3),
    "null": pa.null(),
    "dictionary": "dictionary",
    "list": "list",
    "struct": "struct",
}
PARQUET_VALUES = [
    None,
    float("nan"),
    float("inf"),
    -float("inf"),
    1e308,
    -1.0,
    0.0,
    1e-320,
    2**62,
    -(2**62),
    "ERR",
    "",
    "[/x]",
]


def _cast(array: pa.Array, name: str) -> pa.Array:
    """``array`` as type ``name``, however it takes to get there."""
    if name == "dictionary":
        return pc.cast(array, pa.string()).dictionary_encode()
    if name == "list":
        offsets = pa.array(range(len(array) + 1), pa.int32())
        return pa.ListArray.from_arrays(offsets, array)
    if name == "struct":
        return pa.StructArray.from_arrays([array], ["value"])
    target = PARQUET_TYPES[name]
    if target == pa.null():
        return pa.nulls(len(array))
    for via in (None, pa.int64(), pa.float64(), pa.string()):
        try:
            step = array if via is None else pc.cast(array, via, safe=False)
            return pc.cast(step, target, safe=False)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError):
            continue
    reject()


def parquet_edits():
    col = st.integers(0, 20)
    window = st.tuples(st.integers(0, 2000), st.integers(1, 2000))
    return st.one_of(
        st.tuples(st.just("cast"), col, st.sampled_from(sorted(PARQUET_TYPES))),
        st.tuples(st.just("nulls"), col, window),
        st.tuples(st.just("value"), col, st.tuples(window, st.sampled_from(PARQUET_VALUES))),
        st.tuples(st.just("rename"), col, HEADER),
        st.tuples(st.just("drop"), col, st.just(None)),
        st.tuples(st.just("duplicate"), col, st.just(None)),
        st.tuples(st.just("rows"), col, window),
        st.tuples(st.just("shuffle"), col, st.integers(0, 1 << 16)),
        st.tuples(st.just("time"), col, st.sampled_from(sorted(TIME_FORMS))),
    )


def _set(array: pa.Array, start: int, length: int, value) -> pa.Array:
    """``array`` with ``value`` in rows ``start`` to ``start + length``; as text where the
    value does not fit the column's type."""
    mask = pa.array([start <= i < start + length for i in range(len(array))])
    for column in (array, None):
        try:
            if column is None:
                column = pc.cast(array, pa.string())
                value = None if value is None else str(value)
            return pc.if_else(mask, pa.scalar(value, column.type), column)
        except (pa.ArrowException, ValueError, TypeError, OverflowError):
            continue
    reject()


def _time_form(array: pa.Array, form: str) -> pa.Array:
    """A timestamp column rewritten as text in one of the CSV time forms."""
    if not pa.types.is_timestamp(array.type):
        return array
    try:
        micros = pc.cast(array, pa.timestamp("us"), safe=False).cast(pa.int64()).to_pylist()
        stamps = [None if m is None else EPOCH + timedelta(microseconds=m) for m in micros]
        t0 = next((t for t in stamps if t is not None), None)
        if t0 is None:
            return array
        return pa.array([None if t is None else TIME_FORMS[form](t, t0) for t in stamps])
    except (pa.ArrowException, ValueError, OverflowError):
        reject()


def apply_parquet_edit(table: pa.Table, edit) -> pa.Table:
    kind, col, arg = edit
    if table.num_columns == 0:
        return table
    c = col % table.num_columns
    name = table.column_names[c]
    array = table.column(c).combine_chunks()
    n = len(array)
    if kind == "cast":
        return table.set_column(c, name, _cast(array, arg))
    if kind == "nulls":
        start, length = arg
        return table.set_column(c, name, _set(array, start % max(n, 1), length, None))
    if kind == "value":
        (start, length), value = arg
        return table.set_column(c, name, _set(array, start % max(n, 1), length, value))
    if kind == "rename":
        return table.rename_columns(
            [arg if i == c else old for i, old in enumerate(table.column_names)]
        )
    if kind == "drop":
        return table.remove_column(c)
    if kind == "duplicate":
        return table.add_column(c, name, array)
    if kind == "rows":
        start, length = arg
        start %= max(n, 1)
        return pa.concat_tables([table.slice(0, start), table.slice(start + length)])
    if kind == "shuffle":
        order = list(range(n))
        random.Random(arg).shuffle(order[: col * 50 + 2])
        return table.take(pa.array(order, pa.int64()))
    if kind == "time":
        return table.set_column(c, name, _time_form(array, arg))
    return table


WRITE_OPTIONS = st.sampled_from(
    [
        {},
        {"row_group_size": 7},
        {"row_group_size": 100, "compression": "zstd"},
        {"compression": "none", "use_dictionary": False},
        {"version": "1.0"},
    ]
)


@examples(0.5)
@given(
    edits=st.lists(tagged("parquet", parquet_edits()), min_size=1, max_size=4),
    flags=FLAGS,
    options=WRITE_OPTIONS,
    after=st.lists(byte_edits(), max_size=2),
    name=st.sampled_from(["log.parquet", "log.pq", "log.csv", "log"]),
)
def test_parquet(scratch, edits, flags, options, after, name):
    table = PARQUET
    for _, edit in edits:
        table = apply_parquet_edit(table, edit)
    note(f"schema: {table.schema}")
    with scratch.case() as folder:
        written = folder / "written.parquet"
        try:
            pq.write_table(table, written, **options)
        except (pa.ArrowException, ValueError, TypeError):
            reject()  # a table pyarrow cannot store is no log
        data = written.read_bytes()
        for edit in after:
            data = apply_byte_edit(data, edit)
        run_log(folder, name, data, *flags)


# -- removing samples costs only those samples -------------------------------------------

BLANK_CELLS = ["", "NaN", "nan", "N/A", "NA", "null", "-", "  "]
#: At most this share of a log's samples is removed, far from a log "mostly bad".
REMOVAL_SHARE = 0.2


def _clean_log(base: str) -> tuple[bytes, str]:
    if base == "parquet":
        return (SAMPLES / "cycle_parquet.parquet").read_bytes(), "log.parquet"
    return CSV_BASES[base], "log.csv"


def clean_table(scratch: Scratch, base: str) -> tuple[str, list[str]]:
    """The clean log's per-second CSV table: its header and its rows (computed once)."""
    if base not in scratch.clean:
        folder = scratch.root / f"clean-{base}"
        folder.mkdir()
        data, name = _clean_log(base)
        (folder / name).write_bytes(data)
        args = ["analyze", folder / name, "--out", folder, "--seconds", "csv", "--quiet"]
        result = invoke(args)
        assert result.exit_code == 0, result.output
        header, *rows = (folder / "log.seconds.csv").read_text(encoding="utf-8").splitlines()
        scratch.clean[base] = (header, rows)
    return scratch.clean[base]


def _seconds_of(rows) -> list[str]:
    """The clean table's seconds in order (their time cells)."""
    return list(dict.fromkeys(row.split(",", 1)[0] for row in rows))


def removal_edits():
    where = st.integers(0, 1 << 14)
    return st.one_of(
        st.tuples(st.just("blank"), where, st.integers(0, 3), st.sampled_from(BLANK_CELLS)),
        st.tuples(st.just("delete"), where, st.integers(1, 8), st.just("")),
    )


def remove_csv(base: str, data: bytes, edits) -> tuple[bytes, set]:
    """Apply removal edits to a clean CSV log; return it and the (second, position)
    samples removed, seconds counted from 0 in the clean log."""
    rows, ends = _rows(data)
    long = base.startswith("long")
    # each data row's second and, in the long layout, position (None: not a pressure)
    keys = []
    for i in range(1, len(rows)):
        if long:
            field = rows[i][2].decode()
            position = next((p for k, p in POSITION_OF_FIELD.items() if k in field), None)
            keys.append(((i - 1) // LONG_FIELDS, position))
        else:
            keys.append((i - 1, None))
    removed = set()
    data_rows = rows[1:]
    budget = REMOVAL_SHARE * len(POSITIONS) * (keys[-1][0] + 1)
    for kind, where, width, token in edits:
        if not data_rows or len(removed) >= budget:
            break
        i = where % len(data_rows)
        if kind == "blank":
            second, position = keys[i]
            if long:
                if position is None:
                    continue
                data_rows[i][3] = token.encode()
                removed.add((second, position))
            else:
                column = 2 + width  # the four pressure columns follow ReadTime, Cycle
                data_rows[i][column] = token.encode()
                removed.add((second, POSITIONS[width]))
        else:
            count = min(width, len(data_rows) - i)
            for second, position in keys[i : i + count]:
                if long and position is None:
                    continue
                removed |= {(second, p) for p in ([position] if long else POSITIONS)}
            del data_rows[i : i + count]
            del keys[i : i + count]
    return _join([rows[0], *data_rows], ends), removed


def remove_parquet(edits) -> tuple[bytes, set]:
    table = PARQUET
    keep = list(range(table.num_rows))
    removed = set()
    columns = {p: table.column_names[2 + i] for i, p in enumerate(POSITIONS)}
    budget = REMOVAL_SHARE * len(POSITIONS) * table.num_rows
    for kind, where, width, token in edits:
        if not keep or len(removed) >= budget:
            break
        i = where % len(keep)
        if kind == "blank":
            position = POSITIONS[width]
            name = columns[position]
            values = table.column(name).to_pylist()
            values[keep[i]] = None if token == "" else float("nan")
            c = table.column_names.index(name)
            table = table.set_column(c, name, pa.array(values, pa.float64()))
            removed.add((keep[i], position))
        else:
            gone = keep[i : i + width]
            removed |= {(second, p) for second in gone for p in POSITIONS}
            del keep[i : i + width]
    table = table.take(pa.array(keep, pa.int64()))
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes(), removed


@examples(0.5)
@given(
    base=st.sampled_from(REMOVAL_BASES),
    edits=st.lists(removal_edits(), min_size=1, max_size=12),
)
def test_removing_samples_keeps_every_other_second(scratch, base, edits):
    header, clean = clean_table(scratch, base)
    seconds = {t: i for i, t in enumerate(_seconds_of(clean))}
    data, name = _clean_log(base)
    if base == "parquet":
        data, removed = remove_parquet(edits)
    else:
        data, removed = remove_csv(base, data, edits)
    with scratch.case() as folder:
        analyzed, out = run_log(folder, name, data)
        assert analyzed.exit_code == 0, analyzed.stderr
        got_header, *rows = (out / "log.seconds.csv").read_text(encoding="utf-8").splitlines()
    assert got_header == header
    expected = [
        row
        for row in clean
        if (seconds[row.split(",", 1)[0]], row.split(",")[1].strip('"')) not in removed
    ]
    assert len(rows) == len(expected), (len(rows), len(expected), sorted(removed)[:20])
    assert rows == expected


# -- regressions found by the fuzz tests -------------------------------------------------


def _cycle_with(folder: Path, name: str, line: int, old: bytes, new: bytes) -> Path:
    """The sample cycle with ``old`` replaced by ``new`` on one line (header = 0)."""
    lines = CYCLE.split(b"\n")
    assert old in lines[line]
    lines[line] = lines[line].replace(old, new, 1)
    path = folder / name
    path.write_bytes(b"\n".join(lines))
    return path


@pytest.mark.parametrize("command", ["analyze", "check"])
def test_markup_in_a_cell_an_option_or_a_file_name_is_shown_as_written(tmp_path, command):
    # Found by the fuzz tests: "[/x]" in a cell crashed the problems table (rich
    # MarkupError, an internal error); "[bold]x" in a column name and "[red]" in a
    # log's name vanished from the messages.
    lines = CYCLE.split(b"\n")
    lines[5] = lines[5].replace(b",0,0", b",[/x],0")
    log = tmp_path / "[red]log.csv"
    log.write_bytes(b"\n".join(lines))
    out = ["--out", tmp_path / "out"] if command == "analyze" else []
    result = ends_cleanly([command, log, *out])
    assert "[/x]" in result.stderr  # in its problem, whatever the severity
    assert "[red]log.csv" in result.output
    result = ends_cleanly([command, log, "--map", "LF=Front [bold]x", *out])
    assert result.exit_code in (1, 2) and "Front [bold]x" in result.stderr


def test_a_log_whose_every_line_is_skipped_stops_with_its_problems(tmp_path):
    # Found by the fuzz tests: a comma header over semicolon data (every line one field)
    # left no usable time; analyze stopped without a problem, exited 0 with a summary
    # of an analysis that never ran, and the terminal report crashed on it.
    head, _, rest = _head(CYCLE, 121).partition(b"\n")
    log = tmp_path / "log.csv"
    log.write_bytes(head + b"\n" + rest.replace(b",", b";"))
    out = tmp_path / "out"
    analyzed = ends_cleanly(["analyze", log, "--out", out, "--seconds", "csv"], out=out)
    checked = ends_cleanly(["check", log])
    assert analyzed.exit_code == checked.exit_code == 1
    assert "truncated-line" in analyzed.stderr
    _check_outputs(out, "log", 1)


def test_check_json_still_says_why_it_failed_on_stderr(tmp_path):
    # Found by the fuzz tests: check --json exited 1 with nothing on stderr.
    log = tmp_path / "log.csv"
    log.write_bytes(b"a,b\n1,2\n")
    result = ends_cleanly(["check", log, "--json"])
    assert result.exit_code == 1
    assert _strict_json(result.stdout)["quality"]["status"] == "failed"
    assert "1 error would stop the analysis (listed in the JSON)" in result.stderr


def test_an_unexpected_error_in_check_names_the_log(tmp_path, monkeypatch):
    # Found by the fuzz tests: the guard's line for an error check did not expect said
    # "internal error:" without the log it was reading.
    import haulcli.jobs

    def broken(path, *args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(haulcli.jobs, "check_log", broken)
    log = tmp_path / "log.csv"
    log.write_bytes(CYCLE)
    result = invoke(["check", log])
    assert result.exit_code == 1
    assert f"internal error on {log}: RuntimeError: boom" in " ".join(result.stderr.split())
