"""Readers: every layout real exports use, and every bad input FORMATS.md lists."""

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, wide_log
from numpy.testing import assert_allclose

from haulcli.errors import HaulError
from haulcli.io import readers
from haulcli.io.readers import LogReader, parse_column_map
from haulcli.io.validation import Problems, Screen


def read(path, **kwargs):
    """All chunks of a log joined, its reader and its problems (after the screen)."""
    problems = Problems(str(path))
    reader = LogReader(str(path), problems, **kwargs)
    screen = Screen(problems, columns=reader.columns)
    chunks = []
    for chunk in reader.chunks():
        screen(chunk)
        chunks.append(chunk)
    screen.finish(reader.units)
    pressure = {
        p: np.concatenate([c.pressure[p] for c in chunks]) for p in ("LF", "RF", "LR", "RR")
    }
    seconds = np.concatenate([c.seconds for c in chunks])
    return reader, problems, pressure, seconds, chunks


def test_vims_wide_csv():
    reader, problems, pressure, seconds, chunks = read(SAMPLES / "cycle.csv")
    assert reader.layout == "wide" and reader.format == "csv" and reader.time_kind == "timestamp"
    assert reader.columns["LR"] == "Left Rear Suspension Cylinder"
    assert set(chunks[0].optional) == {"speed", "payload", "cycle"}
    assert len(seconds) == 1000 and not problems.counts
    assert_allclose(np.diff(seconds), 1.0)
    assert str(chunks[0].time[0]) == "2024-03-04 06:00:00+00:00"


def test_parquet_and_long_layout_read_the_same_cycle():
    _, _, wide, t_wide, _ = read(SAMPLES / "cycle.csv")
    for sample in ("cycle_parquet.parquet", "cycle_long.csv"):
        reader, problems, pressure, seconds, chunks = read(SAMPLES / sample)
        assert not problems.counts, problems.listed
        assert_allclose(seconds, t_wide)
        for p in wide:
            assert_allclose(pressure[p], wide[p])
        assert_allclose(chunks[0].optional["speed"][:3], [0, 0, 0])
    assert reader.layout == "long"


def test_parquet_is_read_in_record_batches(monkeypatch):
    monkeypatch.setattr(readers, "BATCH_ROWS", 64)
    *_, chunks = read(SAMPLES / "cycle_parquet.parquet")
    assert len(chunks) == 16 and max(len(c) for c in chunks) == 64


def test_short_headers_seconds_and_units_from_header(tmp_path):
    path = wide_log(
        tmp_path / "a.csv",
        [1000.0, 1000.0, 2000.0, 2000.0],
        headers=("time_s", "LF (psi)", "rf_psi", "LR psi", "RR (psi)"),
    )
    reader, problems, pressure, seconds, chunks = read(path)
    assert reader.time_kind == "seconds" and reader.units["LR"] == "psi"
    assert_allclose(pressure["LR"], 2000 * 6.894757293168361)
    assert chunks[0].time.type == pa.float64()


def test_units_option_and_column_map(tmp_path):
    path = wide_log(
        tmp_path / "a.csv",
        [90.0, 91.0, 150.0, 148.0],
        headers=("t", "Press 1", "Press 2", "Press 3", "Press 4"),
    )
    mapping = parse_column_map(["time=t", "LF=Press 1", "RF=Press 2", "LR=Press 3", "rr=Press 4"])
    reader, problems, pressure, *_ = read(path, units="bar", column_map=mapping)
    assert_allclose(pressure["LR"], 15000.0) and not problems.counts


def test_bad_column_map():
    with pytest.raises(HaulError, match="expected CHANNEL=COLUMN"):
        parse_column_map(["XX=foo"])


def test_epoch_seconds_and_iso_offsets(tmp_path):
    epoch = 1709532000 + np.arange(5.0)
    reader, _, _, seconds, chunks = read(wide_log(tmp_path / "e.csv", n=5, time=epoch))
    assert reader.time_kind == "timestamp" and str(chunks[0].time[0]) == "2024-03-04 06:00:00+00:00"
    iso = [f"2024-03-04T08:00:0{i}+02:00" for i in range(5)]
    _, _, _, seconds2, chunks2 = read(wide_log(tmp_path / "i.csv", n=5, time=iso))
    assert_allclose(seconds2, epoch)


def test_long_layout_with_several_machines(tmp_path):
    long = pd.read_csv(SAMPLES / "cycle_long.csv")
    other = long.copy()
    other["Name"] = "797B-0999"
    pd.concat([long, other]).to_csv(tmp_path / "fleet.csv", index=False)
    with pytest.raises(HaulError, match="several machines .*pick one with --machine"):
        read(tmp_path / "fleet.csv")
    reader, problems, pressure, seconds, _ = read(tmp_path / "fleet.csv", machine="797B-0999")
    assert len(seconds) == 1000


def _message(path, **kwargs):
    problems = Problems(str(path))
    with pytest.raises(HaulError) as info:
        read(path, **kwargs)
    return str(info.value), problems


def test_missing_column(tmp_path):
    path = tmp_path / "m.csv"
    pd.DataFrame({"time": [0, 1], "LF": [1, 2], "RF": [1, 2], "LR": [1, 2]}).to_csv(
        path, index=False
    )
    message, _ = _message(path)
    assert "no RR column (columns: time, LF, RF, LR)" in message and "--map" in message


def test_two_columns_for_one_channel(tmp_path):
    path = wide_log(tmp_path / "d.csv", headers=("time", "LF", "RF", "LR", "Left Rear"))
    message, _ = _message(path)
    assert "2 columns read as LR: LR, Left Rear" in message


def test_empty_header_only_and_not_a_log(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    assert "the file is empty" in _message(tmp_path / "empty.csv")[0]
    (tmp_path / "header.csv").write_text("time,LF,RF,LR,RR\n")
    assert "a header but no data rows" in _message(tmp_path / "header.csv")[0]
    (tmp_path / "notes.csv").write_text("Dear shift supervisor\nplease find attached\n")
    assert "not a CSV log" in _message(tmp_path / "notes.csv")[0]
    (tmp_path / "image.csv").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00")
    assert "binary" in _message(tmp_path / "image.csv")[0]


def test_truncated_parquet(tmp_path):
    data = (SAMPLES / "cycle_parquet.parquet").read_bytes()
    (tmp_path / "cut.parquet").write_bytes(data[: len(data) // 2])
    assert (
        "not a readable Parquet file (truncated or corrupt?)"
        in _message(tmp_path / "cut.parquet")[0]
    )


def test_wrong_unit_is_refused_with_a_hint(tmp_path):
    # A psi log read as kPa: empty-truck values near 300-450, loaded near 2500.
    values = np.r_[np.full(60, 420.0), np.full(40, 2500.0)]
    path = wide_log(tmp_path / "psi.csv", [values, values, values, values], n=100)
    _, problems, *_ = read(path)
    units = [p for p in problems.listed if p.kind == "unit"]
    assert len(units) == 4 and problems.errors >= 4
    assert "it looks like psi: pass --units psi" in units[0].message
    _, problems, *_ = read(path, units="psi")
    assert problems.counts["unit"] == 0


def test_header_unit_contradicting_the_option(tmp_path):
    path = wide_log(tmp_path / "u.csv", headers=("time", "LF psi", "RF psi", "LR psi", "RR psi"))
    assert "LF: the header says psi but --units says kpa" in _message(path, units="kpa")[0]


def test_text_in_number_column_reports_every_cell(tmp_path):
    lr = np.full(10, "15000", dtype=object)
    lr[[3, 7]] = ["ERR", "#VALUE!"]
    path = wide_log(tmp_path / "t.csv", [9000.0, 9000.0, lr, 15000.0], n=10)
    _, problems, pressure, *_ = read(path)
    found = [(p.row, p.column, p.value) for p in problems.listed if p.kind == "text-in-number"]
    assert found == [(5, "LR", "ERR"), (9, "LR", "#VALUE!")]  # CSV lines, header is line 1
    assert np.isnan(pressure["LR"][[3, 7]]).all() and problems.errors == 2


def test_sample_rate_other_than_1hz(tmp_path):
    path = wide_log(tmp_path / "fast.csv", n=20, time=np.arange(20) * 0.2)
    _, problems, *_ = read(path)
    [p] = [p for p in problems.listed if p.kind == "sample-rate"]
    assert "samples are 0.2 s apart" in p.message and p.severity == "error"


def test_truncated_last_line(tmp_path):
    path = wide_log(tmp_path / "cut.csv", n=10)
    path.write_text(path.read_text()[:-12])
    _, problems, _, seconds, _ = read(path)
    [p] = [p for p in problems.listed if p.kind == "truncated-line"]
    assert p.row == 11 and p.severity == "warning" and len(seconds) == 9


def test_parquet_with_string_pressures(tmp_path):
    table = pa.table(
        {
            "time": [0.0, 1.0, 2.0],
            "LF": ["9000", "x", "9000"],
            "RF": [9000.0] * 3,
            "LR": [15000.0] * 3,
            "RR": [15000.0] * 3,
        }
    )
    pq.write_table(table, tmp_path / "s.parquet")
    _, problems, *_ = read(tmp_path / "s.parquet")
    [p] = problems.listed
    assert (p.kind, p.row, p.column, p.value) == ("text-in-number", 2, "LF", "x")


def test_latin1_export(tmp_path):
    path = tmp_path / "latin.csv"
    path.write_bytes(
        "time,LF,RF,LR,RR,Température\n0,9000,9000,15000,15000,21\n1,9000,9000,15000,15000,22\n".encode(
            "latin-1"
        )
    )
    reader, problems, pressure, seconds, _ = read(path)
    assert not problems.counts and reader.ignored == ["Température"]
    assert_allclose(pressure["LR"], 15000.0)


def test_separate_date_and_time_columns(tmp_path):
    path = tmp_path / "vims.csv"
    path.write_text(
        "Date,Time,LF,RF,LR,RR\n"
        "2024-03-04,06:00:00,9000,9000,15000,15000\n"
        "2024-03-04,06:00:01,9000,9000,15000,15000\n"
    )
    reader, problems, _, seconds, _ = read(path)
    assert not problems.counts and reader.columns["date"] == "Date"
    assert_allclose(seconds, [1709532000.0, 1709532001.0])
