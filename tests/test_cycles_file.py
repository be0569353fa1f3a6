"""The cycles files: ``<stem>.cycles.csv`` made from an Arrow table with Arrow's kernels,
byte for byte what the csv module wrote from the rows, and ``<stem>.cycles.parquet``
beside it with the same rows, typed."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, wide_log

from haulcli import contract
from haulcli.contract import CYCLE_COLUMNS, LogOutputs, csv_digits, cycles_schema
from haulcli.io import cycle_file
from haulcli.io.cycle_file import cycle_rows
from haulcli.io.writers import csv_cells, float_strings, rows_csv, table_csv
from haulcli.jobs import ReadOptions, analyze_log, find_logs
from haulcli.pipeline import Options
from haulcli.profiles import load_truck

TRUCK = load_truck("cat-797b")
GOLDEN = SAMPLES.parent / "tests" / "golden"


def _analyze(log, out, fmt="none"):
    result = analyze_log(str(log), out, TRUCK, Options(), ReadOptions(), fmt)
    assert not result.failed, result.summary["problems"]
    return result


# -- floats, cells and whole tables as the csv module writes them ---------------------------


def test_floats_are_written_as_python_writes_them():
    rng = np.random.default_rng(18)
    values = np.concatenate(
        [
            rng.standard_normal(50_000) * 10.0 ** rng.integers(-12, 20, 50_000),
            rng.integers(-(10**9), 10**9, 2_000).astype(float),
            np.round(rng.standard_normal(2_000), 3),
            [0.0, -0.0, 1e-4, 9.99e-5, 1e16, 9999999999999998.0, 1e15, 5e-324, 1.5e308],
            [np.inf, -np.inf, np.nan],
        ]
    )
    expected = [None if math.isnan(v) else repr(v) for v in values.tolist()]
    assert float_strings(values).to_pylist() == expected


def test_cells_are_the_csv_module_s():
    table = pa.table(
        {
            "n": pa.array([1, None, -3]),
            "x": pa.array([1.5, None, 2.0]),
            "flag": pa.array([True, False, None]),
            "word": pa.array(["a,b", 'say "hi"', "line\nbreak"]),
            "blank": pa.array(["", None, "ok"]),
            "time": pa.array([0, 1_500, 61_000], pa.timestamp("ms", tz="UTC")),
        }
    )
    rows = table.to_pylist()
    for row in rows:
        row["time"] = contract.format_time(row["time"].timestamp(), "timestamp")
    assert table_csv(table).decode() == rows_csv(rows, table.column_names)
    assert csv_cells(table.column("flag")).to_pylist() == ["true", "false", ""]


def test_a_table_of_one_column_and_of_no_rows():
    one = pa.table({"word": pa.array(["", "x"])})
    assert table_csv(one).decode() == rows_csv(one.to_pylist(), ["word"]) == 'word\n""\nx\n'
    empty = cycles_schema("timestamp").empty_table()
    assert table_csv(empty).decode() == ",".join(CYCLE_COLUMNS) + "\n"


def test_a_column_without_a_csv_form_is_refused():
    with pytest.raises(TypeError, match="no CSV form for a column of type list"):
        csv_cells(pa.array([[1, 2]]))


# -- the cycles files of a log ----------------------------------------------------------------


@pytest.mark.parametrize("sample", ["cycle.csv", "cycle_parquet.parquet"])
def test_the_csv_has_the_bytes_the_csv_module_wrote(tmp_path, sample):
    """The golden cycles file: the same bytes from a CSV log and from a Parquet one."""
    result = _analyze(SAMPLES / sample, tmp_path)
    paths = LogOutputs.of(str(SAMPLES / sample), tmp_path)
    assert result.summary["cycles"]["count"] == 3
    written = paths.cycles.read_bytes()
    assert written == (GOLDEN / "rigid" / "cycle.cycles.csv").read_bytes()
    rows = list(csv.DictReader(io.StringIO(written.decode())))
    assert list(rows[0]) == list(CYCLE_COLUMNS)


def test_the_arrow_table_writes_the_rows_bytes(tmp_path):
    """The CSV from :meth:`CycleTable.arrow` equals the csv module's CSV of
    :meth:`CycleTable.iter_rows`, for timestamped logs and logs timed in seconds."""

    for log in (SAMPLES / "cycle.csv", _seconds_log(tmp_path)):
        analysis = analyze_log(str(log), None, TRUCK, Options(), ReadOptions()).analysis
        table = analysis.cycles.table
        for kind in ("timestamp", "seconds"):
            rows = list(table.iter_rows(kind))
            assert table_csv(table.arrow(kind)).decode() == rows_csv(rows, CYCLE_COLUMNS)


def _seconds_log(folder):
    """The sample cycle with its times as seconds from the start."""
    import pandas as pd

    frame = pd.read_csv(SAMPLES / "cycle.csv")
    frame[frame.columns[0]] = np.arange(len(frame), dtype=float) + 0.5
    path = folder / "seconds.csv"
    frame.to_csv(path, index=False)
    return path


def test_the_parquet_file_holds_the_csv_s_rows_typed(tmp_path):

    _analyze(SAMPLES / "cycle.csv", tmp_path)
    paths = LogOutputs.of(str(SAMPLES / "cycle.csv"), tmp_path)
    table = pq.read_table(paths.cycles_parquet)
    assert table.schema.remove_metadata() == cycles_schema("timestamp")
    meta = pq.read_schema(paths.cycles_parquet).metadata
    assert meta[b"haulcli.schema_version"] == str(contract.SCHEMA_VERSION).encode()
    # The values the summary's rows held up to schema 6, the tracker's rows.
    analysis = analyze_log(
        str(SAMPLES / "cycle.csv"), None, TRUCK, Options(), ReadOptions()
    ).analysis
    rows = list(analysis.cycles.table.iter_rows("timestamp"))
    assert cycle_file.cycle_dicts(table) == cycle_rows({"cycles": {"count": 3}}, paths) == rows
    assert cycle_rows({"cycles": {"count": 3}}, paths, limit=2) == rows[:2]
    # The CSV reads the same but for empty words, which a CSV cannot tell from blanks, and
    # its numbers rounded to their precision (contract.csv_digits).
    with open(paths.cycles, newline="", encoding="utf-8") as fh:
        from_csv = [{k: contract.csv_cell(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    blank = [{k: None if v == "" else v for k, v in r.items()} for r in rows]
    for row in blank:
        for k, v in row.items():
            if isinstance(v, float) and csv_digits(k) is not None:
                row[k] = pytest.approx(v, abs=0.5 * 10.0 ** -csv_digits(k) + 1e-12)
            elif isinstance(v, float) and contract.csv_significant(k) is not None:
                row[k] = pytest.approx(v, rel=0.5 * 10.0 ** (1 - contract.csv_significant(k)))
    assert from_csv == blank


def test_an_earlier_run_s_csv_alone_is_still_read(tmp_path):
    _analyze(SAMPLES / "cycle.csv", tmp_path)
    paths = LogOutputs.of(str(SAMPLES / "cycle.csv"), tmp_path)
    rows = cycle_rows({"cycles": {"count": 3}}, paths)
    # The CSV alone, as an earlier haulcli wrote it: every digit.
    paths.cycles.write_bytes(table_csv(pq.read_table(paths.cycles_parquet), exact=True))
    paths.cycles_parquet.unlink()
    blank = [{k: None if v == "" else v for k, v in r.items()} for r in rows]
    assert cycle_rows({"cycles": {"count": 3}}, paths) == blank
    assert cycle_rows({"cycles": {"count": 0}}, paths) == []  # a stale file is never read


def test_seconds_none_writes_the_full_run_s_cycles(tmp_path):
    _analyze(SAMPLES / "cycle.csv", tmp_path / "none", "none")
    _analyze(SAMPLES / "cycle.csv", tmp_path / "full", "parquet")
    for name in ("cycle.cycles.csv", "cycle.events.csv"):
        assert (tmp_path / "none" / name).read_bytes() == (tmp_path / "full" / name).read_bytes()
    a, b = (pq.read_table(tmp_path / f / "cycle.cycles.parquet") for f in ("none", "full"))
    assert a.equals(b)


def test_a_run_the_data_stop_keeps_both_files_of_the_good_run(tmp_path):
    log, out = tmp_path / "cycle.csv", tmp_path / "out"
    log.write_bytes((SAMPLES / "cycle.csv").read_bytes())
    _analyze(log, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "cycle.cycles.parquet" in before and "cycle.cycles.csv" in before
    wide_log(log, n=0)  # now only a header: the data stop it
    result = analyze_log(str(log), out, TRUCK, Options(), ReadOptions(), "none")
    assert result.failed and result.kept == out / "cycle.summary.json"
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after.pop("cycle.failed.json") and after == before


def test_a_cycles_file_in_a_folder_is_not_a_log(tmp_path):
    _analyze(SAMPLES / "cycle_parquet.parquet", tmp_path)
    (tmp_path / "T01.parquet").write_bytes((SAMPLES / "cycle_parquet.parquet").read_bytes())
    assert [p.rsplit("/", 1)[-1] for p in find_logs([str(tmp_path)])] == ["T01.parquet"]
