"""One reader a format behind one protocol, and the one place that guesses a file's
format: a CSV, a Parquet file (by its name or its magic bytes), a workbook; a trend
export told by its header in any of them; and no circle among the modules of ``io/``
(function-level imports counted)."""

from __future__ import annotations

import ast
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from haulcli.io.formats import FORMATS, guess_format, open_format
from haulcli.io.formats.base import LogFile
from haulcli.io.formats.csv import CsvFile
from haulcli.io.formats.parquet import ParquetFile
from haulcli.io.formats.workbook import Workbook
from haulcli.io.readers import LogReader
from haulcli.io.source import Source
from haulcli.io.trend import TrendExport
from haulcli.io.validation import Problems

IO = Path(__file__).resolve().parents[1] / "haulcli" / "io"
ROWS = {"time": ["2024-03-04T06:00:00Z", "2024-03-04T06:00:01Z"], "LF": [5200.0, 5210.5]}
ROWS |= {"RF": [5100.0, 5105.0], "LR": [6100.0, 6101.0], "RR": [6000.0, 6002.5]}
TREND = "ReadTime,Parameter,Min,Max,Mean\n2024-03-04 06:00:00,LF Susp Cyl Press,1,2,1.5\n"


def _csv(path: Path) -> Path:
    header = ",".join(ROWS)
    lines = [",".join(str(ROWS[c][i]) for c in ROWS) for i in range(2)]
    path.write_text("\n".join([header, *lines]) + "\n", encoding="utf-8")
    return path


def _parquet(path: Path) -> Path:
    pq.write_table(pa.table(ROWS), path)
    return path


def _xlsx(path: Path) -> Path:
    import xlsxwriter

    book = xlsxwriter.Workbook(str(path))
    sheet = book.add_worksheet("Log")
    for j, (name, values) in enumerate(ROWS.items()):
        sheet.write(0, j, name)
        for i, v in enumerate(values):
            sheet.write(i + 1, j, v)
    book.close()
    return path


@pytest.mark.parametrize(
    ("make", "name", "kind", "cls"),
    [
        (_csv, "log.csv", "csv", CsvFile),
        (_csv, "log.txt", "csv", CsvFile),
        (_parquet, "log.parquet", "parquet", ParquetFile),
        (_parquet, "log.bin", "parquet", ParquetFile),  # by its magic bytes alone
        (_xlsx, "log.xlsx", "xlsx", Workbook),
    ],
)
def test_the_format_is_guessed_and_its_reader_reads_the_same_log(tmp_path, make, name, kind, cls):
    path = make(tmp_path / name)
    assert guess_format(path) == kind and kind in FORMATS
    reader = open_format(kind, path)
    try:
        assert isinstance(reader, cls)
        for member in ("headers", "header_units", "decimal", "batches", "finish", "line"):
            assert hasattr(reader, member), member  # the LogFile protocol
        assert reader.headers == list(ROWS)
        table = pa.Table.from_batches(list(reader.batches(["time", "LR"], 1 << 16, 1 << 22)))
        assert [float(v) for v in table["LR"].to_pylist()] == ROWS["LR"]
        assert reader.line(0) == (1 if kind == "parquet" else 2)  # the file's own row
    finally:
        reader.close()
    assert LogFile  # the protocol the readers follow


def test_every_format_reads_to_the_same_chunks(tmp_path):
    seen = []
    for make, name in ((_csv, "a.csv"), (_parquet, "a.parquet"), (_xlsx, "a.xlsx")):
        reader = LogReader(make(tmp_path / name), Problems(name))
        chunks = list(reader.chunks())
        reader.close()
        seen.append((reader.format, [list(c.pressure["LR"]) for c in chunks]))
    assert [f for f, _ in seen] == ["csv", "parquet", "xlsx"]
    assert all(p == seen[0][1] for _, p in seen) and seen[0][1] == [ROWS["LR"]]


@pytest.mark.parametrize("kind", ["csv", "parquet"])
def test_a_trend_export_is_told_by_its_header_whatever_its_format(tmp_path, kind):
    path = tmp_path / f"trend.{kind}"
    if kind == "csv":
        path.write_text(TREND, encoding="utf-8")
    else:
        rows = [line.split(",") for line in TREND.splitlines()]
        pq.write_table(pa.table({h: [rows[1][i]] for i, h in enumerate(rows[0])}), path)
    source = Source(path)
    assert source.trend and source.format == kind
    source.close()
    with pytest.raises(TrendExport) as found:
        LogReader(path, Problems(str(path)))
    found.value.source.close()
    assert not Source(_csv(tmp_path / "log.csv")).trend


def _imports(path: Path) -> set[str]:
    """The ``haulcli.io`` modules a module of ``io/`` imports, anywhere in it."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        found |= {n for n in names if n.startswith("haulcli.io.")}
    return found


def test_no_circle_among_the_modules_of_io():
    modules = {}
    for path in IO.rglob("*.py"):
        parts = path.relative_to(IO.parents[1]).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path

    def known(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    edges = {m: set() for m in modules}
    for module, path in modules.items():
        for name in _imports(path):
            target = known(name)
            if target and target != module and not module.startswith(target + "."):
                edges[module].add(target)

    def reaches(start: str, goal: str) -> bool:
        seen, todo = set(), [start]
        while todo:
            for nxt in edges[todo.pop()] - seen:
                if nxt == goal:
                    return True
                seen.add(nxt)
                todo.append(nxt)
        return False

    circled = sorted(m for m in modules if reaches(m, m))
    assert circled == [], circled


def test_a_long_parquet_log_is_read_without_holding_the_row_groups_read(tmp_path):
    """The Parquet reader holds a batch or two, not every row group read so far (a
    pre-buffering reader keeps each until it is closed: memory growing with the log)."""
    import numpy as np

    rng = np.random.default_rng(7)
    n, group = 200_000, 10_000  # 20 row groups, about 8 MB of doubles
    columns = {name: rng.uniform(4000.0, 9000.0, n) for name in ("LF", "RF", "LR", "RR")}
    stamps = pa.array(np.arange(n) * 1_000_000, pa.timestamp("us", tz="UTC"))
    path = tmp_path / "long.parquet"
    pq.write_table(pa.table({"time": stamps, **columns}), path, row_group_size=group)
    log = ParquetFile(path)
    start = pa.total_allocated_bytes()
    held = 0
    for batch in log.batches(["time", *columns], batch_rows=group):
        held = max(held, pa.total_allocated_bytes() - start)
        del batch
    log.close()
    whole = path.stat().st_size
    assert held < whole / 4, f"{held} bytes held reading a {whole}-byte file"
