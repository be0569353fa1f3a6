"""Readers: every layout real exports use, and every bad input real exports carry."""

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES, wide_log
from numpy.testing import assert_allclose

from haulcli.errors import HaulError
from haulcli.io import readers
from haulcli.io.columns import PRESSURE_UNITS
from haulcli.io.readers import LogReader, parse_column_map
from haulcli.io.validation import Problems, Screen
from haulcli.profiles import POSITIONS


def read(path, problems=None, **kwargs):
    """All chunks of a log joined, its reader and its problems (after the screen)."""
    problems = problems if problems is not None else Problems(str(path))
    reader = LogReader(str(path), problems, **kwargs)
    screen = Screen(problems, columns=reader.columns)
    chunks = []
    for chunk in reader.chunks():
        screen(chunk)
        chunks.append(chunk)
    screen.finish(reader.units)
    pressure = {p: np.concatenate([c.pressure[p] for c in chunks]) for p in POSITIONS}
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
    first = pd.read_csv(SAMPLES / "cycle.csv", nrows=1)
    assert pressure["LR"][0] == first["Left Rear Suspension Cylinder"][0]
    assert reader.rows_read == 1000 and reader.line(0) == 2


def test_time_kind_and_channels_are_known_at_open():
    for sample in ("cycle.csv", "cycle_parquet.parquet", "cycle_long.csv"):
        problems = Problems(sample)
        reader = LogReader(str(SAMPLES / sample), problems)
        try:
            assert reader.time_kind == "timestamp", sample
            assert reader.channels == ["speed", "payload", "cycle"], sample
            assert reader.has_speed
            chunk = next(reader.chunks())
            assert set(chunk.optional) == set(reader.channels)
        finally:
            reader.close()


def test_time_kind_at_open_in_seconds(tmp_path):
    path = wide_log(tmp_path / "s.csv", n=5, extra={"Payload (t)": np.full(5, 250.0)})
    reader = LogReader(str(path), Problems(str(path)))
    assert reader.time_kind == "seconds" and reader.channels == ["payload"]
    assert not reader.has_speed and reader.rows_read == 5
    reader.close()


def test_opening_reads_on_until_a_time_is_usable(tmp_path, monkeypatch):
    monkeypatch.setattr(readers, "BATCH_ROWS", 8)
    time = np.arange(40.0)
    time[:20] = np.nan
    table = pa.table({"time": time, **{p: np.full(40, 9000.0) for p in POSITIONS}})
    pq.write_table(table, tmp_path / "t.parquet")
    problems = Problems("t")
    reader = LogReader(str(tmp_path / "t.parquet"), problems)
    assert reader.time_kind == "seconds" and reader.rows_read == 24
    assert problems.counts == {"unreadable-time": 8}  # the first batch converted so far
    chunks = list(reader.chunks())
    assert problems.counts == {"unreadable-time": 20}
    assert {p.message for p in problems.listed} == {"a blank time"}
    assert_allclose(np.concatenate([c.seconds for c in chunks]), np.arange(20.0, 40.0))
    assert_allclose(chunks[0].row, [20, 21, 22, 23])


def test_closing_part_way_through(tmp_path, monkeypatch):
    monkeypatch.setattr(readers, "BATCH_ROWS", 100)
    reader = LogReader(str(SAMPLES / "cycle_parquet.parquet"), Problems("p"))
    chunk = next(reader.chunks())
    reader.close()
    # one chunk read ahead (the first's following, for the glitch check), no more
    assert len(chunk) == 100 and reader.rows_read == 200
    assert chunk.following is not None and chunk.following.row[0] == 100


def test_a_stop_in_the_first_batch_is_raised_by_chunks(tmp_path):
    table = pa.table({"time": [True, False], **{p: [9000.0, 9000.0] for p in POSITIONS}})
    pq.write_table(table, tmp_path / "b.parquet")
    problems = Problems("b")
    reader = LogReader(str(tmp_path / "b.parquet"), problems)
    assert reader.time_kind is None and problems.counts == {"bad-time": 1}
    with pytest.raises(HaulError, match="time column 'time' has type bool, not a time"):
        list(reader.chunks())
    assert problems.counts == {"bad-time": 1}


def test_parquet_and_long_layout_read_the_same_cycle():
    _, _, wide, t_wide, wide_chunks = read(SAMPLES / "cycle.csv")
    for sample in ("cycle_parquet.parquet", "cycle_long.csv"):
        reader, problems, pressure, seconds, chunks = read(SAMPLES / sample)
        assert not problems.counts, problems.listed
        assert_allclose(seconds, t_wide)
        for p in wide:
            assert_allclose(pressure[p], wide[p])
        for channel in ("speed", "payload", "cycle"):
            joined = np.concatenate([c.optional[channel] for c in chunks])
            assert_allclose(joined, wide_chunks[0].optional[channel])
    assert reader.layout == "long" and reader.rows_read == 7000
    assert reader.units == dict.fromkeys(POSITIONS, "kpa")


def test_parquet_is_read_in_record_batches(monkeypatch):
    monkeypatch.setattr(readers, "BATCH_ROWS", 64)
    *_, chunks = read(SAMPLES / "cycle_parquet.parquet")
    assert len(chunks) == 16 and max(len(c) for c in chunks) == 64
    assert_allclose(np.concatenate([c.row for c in chunks]), np.arange(1000))


def test_long_layout_in_small_blocks_keeps_each_second_whole(monkeypatch):
    _, _, whole, t_whole, _ = read(SAMPLES / "cycle_long.csv")
    monkeypatch.setattr(readers, "CSV_BLOCK_BYTES", 1000)
    _, problems, pressure, seconds, chunks = read(SAMPLES / "cycle_long.csv")
    assert len(chunks) > 100 and not problems.counts, problems.listed
    assert_allclose(seconds, t_whole)
    for p in POSITIONS:
        assert_allclose(pressure[p], whole[p])


def test_short_headers_seconds_and_units_from_header(tmp_path):
    path = wide_log(
        tmp_path / "a.csv",
        [1000.0, 1000.0, 2000.0, 2000.0],
        headers=("time_s", "LF (psi)", "rf_psi", "LR psi", "RR (psi)"),
    )
    reader, problems, pressure, seconds, chunks = read(path)
    assert reader.time_kind == "seconds" and reader.units["LR"] == "psi"
    assert_allclose(pressure["LR"], 2000 * PRESSURE_UNITS["psi"])
    assert_allclose(seconds, np.arange(20.0))
    assert chunks[0].time.type == pa.float64()


def test_units_option_and_column_map(tmp_path):
    path = wide_log(
        tmp_path / "a.csv",
        [90.0, 91.0, 150.0, 148.0],
        headers=("t", "Press 1", "Press 2", "Press 3", "Press 4"),
    )
    mapping = parse_column_map(["time=t", "LF=Press 1", "RF=Press 2", "LR=Press 3", "rr=Press 4"])
    assert mapping["RR"] == "Press 4"
    reader, problems, pressure, *_ = read(path, units="bar", column_map=mapping)
    assert_allclose(pressure["LR"], 15000.0)
    assert_allclose(pressure["LF"], 9000.0)
    assert not problems.counts, problems.listed
    assert reader.units == dict.fromkeys(POSITIONS, "bar") and reader.ignored == []


def test_bad_column_map():
    with pytest.raises(HaulError, match="expected CHANNEL=COLUMN") as info:
        parse_column_map(["XX=foo"])
    assert "LF, RF, LR, RR, time, date, speed, payload, cycle" in str(info.value)


def test_epoch_seconds_and_iso_offsets(tmp_path):
    epoch = 1709532000 + np.arange(5.0)
    reader, problems, _, seconds, chunks = read(wide_log(tmp_path / "e.csv", n=5, time=epoch))
    assert reader.time_kind == "timestamp" and str(chunks[0].time[0]) == "2024-03-04 06:00:00+00:00"
    assert_allclose(seconds, epoch)
    assert not problems.counts
    iso = [f"2024-03-04T08:00:0{i}+02:00" for i in range(5)]
    reader, problems, _, seconds2, chunks2 = read(wide_log(tmp_path / "i.csv", n=5, time=iso))
    assert_allclose(seconds2, epoch)
    assert reader.time_kind == "timestamp" and chunks2[0].time.type == readers.TIME_TYPE
    assert not problems.counts


def test_long_layout_with_several_machines(tmp_path):
    long = pd.read_csv(SAMPLES / "cycle_long.csv")
    other = long.copy()
    other["Name"] = "797B-0999"
    other["Value"] = other["Value"] * 2
    pd.concat([long, other]).to_csv(tmp_path / "fleet.csv", index=False)
    with pytest.raises(HaulError, match="several machines .*pick one with --machine"):
        read(tmp_path / "fleet.csv")
    _, _, one, _, _ = read(SAMPLES / "cycle_long.csv")
    reader, problems, pressure, seconds, _ = read(tmp_path / "fleet.csv", machine="797B-0999")
    assert len(seconds) == 1000 and not problems.counts, problems.listed
    for p in POSITIONS:
        assert_allclose(pressure[p], 2 * one[p])


def _message(path, **kwargs):
    """The message a log that cannot be read stops with, and the problems recorded."""
    problems = Problems(str(path))
    with pytest.raises(HaulError) as info:
        read(path, problems, **kwargs)
    return str(info.value), problems


def test_missing_columns(tmp_path):
    path = tmp_path / "m.csv"
    pd.DataFrame({"time": [0, 1], "Engine Speed": [1, 2]}).to_csv(path, index=False)
    message, problems = _message(path)
    assert "no LF, RF, LR, RR column (columns: time, Engine Speed)" in message
    assert "--map" in message
    assert problems.counts == {"missing-column": 1} and problems.errors == 1
    pd.DataFrame({"LF": [1, 2], "RF": [1, 2]}).to_csv(path, index=False)
    message, _ = _message(path)
    assert "no time column (columns: LF, RF)" in message


def test_two_columns_for_one_channel(tmp_path):
    path = wide_log(tmp_path / "d.csv", headers=("time", "LF", "RF", "LR", "Left Rear"))
    message, problems = _message(path)
    assert "2 columns read as LR: LR, Left Rear" in message
    [p] = problems.listed
    assert (p.kind, p.row, p.severity) == ("missing-column", None, "error")


@pytest.mark.parametrize(
    ("content", "phrase", "kind"),
    [
        (b"", "the file is empty", "empty"),
        (b"time,LF,RF,LR,RR\n", "a header but no data rows", "empty"),
        (b"Dear shift supervisor\nplease find attached\n", "not a CSV log", "unreadable"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00", "binary", "unreadable"),
    ],
)
def test_empty_header_only_and_not_a_log(tmp_path, content, phrase, kind):
    (tmp_path / "log.csv").write_bytes(content)
    message, problems = _message(tmp_path / "log.csv")
    assert phrase in message and message.startswith(str(tmp_path / "log.csv"))
    assert problems.counts == {kind: 1}


def test_truncated_parquet(tmp_path):
    data = (SAMPLES / "cycle_parquet.parquet").read_bytes()
    (tmp_path / "cut.parquet").write_bytes(data[: len(data) // 2])
    message, problems = _message(tmp_path / "cut.parquet")
    assert "not a readable Parquet file: its end (the footer every Parquet file closes" in message
    assert "magic bytes" not in message  # pyarrow's own words are not the user's
    assert problems.counts == {"unreadable": 1}


def test_missing_file_and_folder_are_not_data_problems(tmp_path):
    for path, phrase in ((tmp_path / "nope.csv", "no such file"), (tmp_path, "is a folder")):
        message, problems = _message(path)
        assert phrase in message and not problems.counts


def test_wrong_unit_is_refused_with_a_hint(tmp_path):
    # A psi log read as kPa: empty-truck values near 300-450, loaded near 2500.
    values = np.r_[np.full(60, 420.0), np.full(40, 2500.0)]
    path = wide_log(tmp_path / "psi.csv", [values, values, values, values], n=100)
    _, problems, *_ = read(path)
    units = [p for p in problems.listed if p.kind == "unit"]
    assert len(units) == 4 and problems.errors >= 4
    assert "it looks like psi: pass --units psi" in units[0].message
    assert {p.column for p in units} == set(POSITIONS) and units[0].value == "420.0"
    _, problems, pressure, *_ = read(path, units="psi")
    assert problems.counts["unit"] == 0
    assert_allclose(pressure["LR"][:2], 420.0 * PRESSURE_UNITS["psi"])


def test_the_option_overrides_a_headers_pressure_unit(tmp_path):
    path = wide_log(tmp_path / "u.csv", headers=("time", "LF psi", "RF psi", "LR psi", "RR psi"))
    reader, problems, pressure, *_ = read(path, units="kpa")
    assert reader.units == dict.fromkeys(POSITIONS, "kpa") and not problems.counts
    assert reader.units.sources == dict.fromkeys(POSITIONS, "option")
    assert_allclose(pressure["LR"][:2], 15000.0)


def test_text_in_number_column_reports_every_cell(tmp_path):
    lr = np.full(10, "15000", dtype=object)
    lr[[3, 7]] = ["ERR", "#VALUE!"]
    path = wide_log(tmp_path / "t.csv", [9000.0, 9000.0, lr, 15000.0], n=10)
    _, problems, pressure, *_ = read(path)
    found = [(p.row, p.column, p.value) for p in problems.listed if p.kind == "text-in-number"]
    assert found == [(5, "LR", "ERR"), (9, "LR", "#VALUE!")]  # CSV lines, header is line 1
    assert np.isnan(pressure["LR"][[3, 7]]).all()
    assert problems.errors == 0 and problems.warnings == 2  # they cost their samples only
    assert_allclose(np.delete(pressure["LR"], [3, 7]), 15000.0)


def test_sample_rate_other_than_1hz(tmp_path):
    path = wide_log(tmp_path / "fast.csv", n=20, time=np.arange(20) * 0.2)
    _, problems, *_ = read(path)
    [p] = [p for p in problems.listed if p.kind == "sample-rate"]
    assert "samples are 0.2 s apart" in p.message and p.severity == "error"
    assert p.value == "0.2" and p.column == "time"


def test_truncated_last_line(tmp_path):
    path = wide_log(tmp_path / "cut.csv", n=10)
    path.write_text(path.read_text()[:-12])
    _, problems, pressure, seconds, _ = read(path)
    [p] = [p for p in problems.listed if p.kind == "truncated-line"]
    assert p.row == 11 and p.severity == "warning" and len(seconds) == 9
    assert p.message == "4 fields where the header has 5" and p.value == "9.0,9000.0,9100.0,1500"
    assert_allclose(pressure["LR"], 15000.0)


def test_wrong_field_counts_map_rows_to_lines(tmp_path):
    lines = ["time,LF,RF,LR,RR"] + [f"{i},9000,9100,1{i:04d},14800" for i in range(8)]
    lines[3] += ",1"  # data row 2: one field too many
    lines[6] = "5,9000"  # data row 5: too few
    lines[8] = "7,9000,9100,ERR,14800"
    (tmp_path / "f.csv").write_text("\n".join(lines) + "\n")
    reader, problems, pressure, seconds, _ = read(tmp_path / "f.csv")
    skipped = [(p.row, p.message) for p in problems.listed if p.kind == "truncated-line"]
    assert skipped == [
        (4, "6 fields where the header has 5"),
        (7, "2 fields where the header has 5"),
    ]
    assert_allclose(seconds, [0, 1, 3, 4, 6, 7])
    [text] = [p for p in problems.listed if p.kind == "text-in-number"]
    assert (text.row, text.value) == (9, "ERR")  # line 9: two skipped lines before it
    assert [reader.line(r) for r in range(6)] == [2, 3, 5, 6, 8, 9]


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
    _, problems, pressure, *_ = read(tmp_path / "s.parquet")
    column, text = problems.listed
    assert (column.kind, column.row, column.column) == ("text-column", None, "LF")
    assert column.message == "LF holds numbers stored as text; read as numbers"
    assert (text.kind, text.row, text.column, text.value) == ("text-in-number", 2, "LF", "x")
    assert_allclose(pressure["LF"], [9000.0, np.nan, 9000.0])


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
    assert problems.counts == {"timezone": 1} and reader.columns["date"] == "Date"
    assert_allclose(seconds, [1709532000.0, 1709532001.0])


# Faults once known, each kept as a test.


def test_epoch_seconds_csv_longer_than_one_block(tmp_path, monkeypatch):
    monkeypatch.setattr(readers, "CSV_BLOCK_BYTES", 300)
    epoch = 1709532000 + np.arange(50.0)
    _, problems, _, seconds, chunks = read(wide_log(tmp_path / "e.csv", n=50, time=epoch))
    assert len(chunks) > 1 and not problems.counts and len(seconds) == 50
    assert_allclose(seconds, epoch)


def test_one_blank_time_in_a_log_timed_in_seconds(tmp_path):
    path = wide_log(tmp_path / "b.csv", n=10)
    lines = path.read_text().splitlines()
    lines[4] = "," + lines[4].split(",", 1)[1]
    path.write_text("\n".join(lines) + "\n")
    reader, problems, *_, seconds, _ = read(path)
    assert reader.time_kind == "seconds" and problems.counts == {"unreadable-time": 1, "gap": 1}
    [blank] = [p for p in problems.listed if p.kind == "unreadable-time"]
    assert (blank.row, blank.value, blank.message) == (5, "", "a blank time")
    assert_allclose(seconds, np.delete(np.arange(10.0), 3))


def test_long_parquet_with_a_null_field_and_machine(tmp_path):
    table = pa.table(
        {
            "Time": [0.0, 0.0, 1.0, 1.0, 2.0],
            "Name": ["A", None, "A", "A", "A"],
            "Field": ["LF", "RF", None, "LF", "LF"],
            "Value": [9000.0, 2.0, 3.0, 9100.0, 9200.0],
        }
    )
    pq.write_table(table, tmp_path / "n.parquet")
    reader, problems, pressure, seconds, _ = read(tmp_path / "n.parquet", machine="A")
    assert_allclose(seconds, [0.0, 1.0, 2.0]) and reader.missing == ["RF", "LR", "RR"]
    assert_allclose(pressure["LF"], [9000.0, 9100.0, 9200.0])
    assert problems.counts == {"missing-strut": 3}


def test_an_empty_batch_after_the_machine_is_picked(tmp_path, monkeypatch):
    monkeypatch.setattr(readers, "CSV_BLOCK_BYTES", 200)
    lines = ["Time,Name,Field,Value"]
    lines += [f"{i},other,LF,1" for i in range(20)]  # the first blocks hold no row of B
    lines += [f"{i},B,{p},9000" for i in range(20) for p in POSITIONS]
    (tmp_path / "m.csv").write_text("\n".join(lines) + "\n")
    reader, problems, pressure, seconds, _ = read(tmp_path / "m.csv", machine="B")
    assert reader.time_kind == "seconds" and not problems.counts, problems.listed
    assert_allclose(seconds, np.arange(20.0))


def test_spaces_after_the_commas_of_the_header(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("time, LF, RF, LR, RR\n0,9000,9000,15000,15000\n1,9000,9000,15000,15000\n")
    reader, problems, pressure, *_ = read(path)
    assert_allclose(pressure["LR"], 15000.0) and not problems.counts
    assert reader.headers == ["time", "LF", "RF", "LR", "RR"]


def test_a_newest_first_log_is_read_sorted_with_a_warning(tmp_path, monkeypatch):
    """Seen: a newest-first export was refused ("100% of the lines have no usable
    time"). It is read whole and sorted, oldest first, in any number of batches, each
    sample beside its own time and line, with one warning saying how many rows."""
    monkeypatch.setattr(readers, "BATCH_ROWS", 7)  # several batches, as a long export has
    n = 30
    seconds = np.arange(n, dtype=float)[::-1] * 2.0  # a 0.5 Hz log, newest first
    lf = 9000.0 + 10 * seconds  # each pressure tells its own time
    path = wide_log(tmp_path / "newest.csv", [lf, 9100.0, 15000.0, 14800.0], n=n, time=seconds)
    reader, problems, pressure, got, chunks = read(path)
    assert_allclose(got, np.arange(n) * 2.0)
    assert_allclose(pressure["LF"], 9000.0 + 10 * got)
    assert reader.rate_hz == 0.5
    assert reader.line(int(chunks[0].row[0])) == n + 1  # the oldest: the file's last line
    assert problems.counts["newest-first"] == 1
    assert not problems.counts.get("time-backwards") and not problems.counts.get("mostly-bad")
    (said,) = [p for p in problems.listed if p.kind == "newest-first"]
    assert said.severity == "warning" and f"({n} rows" in said.message
    assert "read sorted by time, oldest first" in said.message


def test_a_clock_stepping_back_in_a_forward_log_is_not_sorted(tmp_path):
    """A forward log whose clock steps back 5 s once keeps today's handling: the lines
    that overlap seconds already read are dropped (time-backwards, the repeat
    duplicate-time), nothing sorted."""
    seconds = np.r_[np.arange(20.0), np.arange(15.0, 40.0)]
    path = wide_log(tmp_path / "step.csv", n=len(seconds), time=seconds)
    _, problems, _, got, _ = read(path)
    assert "newest-first" not in problems.counts
    assert problems.counts["time-backwards"] == 4  # 15..18 behind 19; 19 is a repeat
    assert problems.counts["duplicate-time"] == 1


def _long_csv(path, seconds, fields=("LF", "RF", "LR", "RR")):
    """A long log of 4 pressure fields a second, at ``seconds`` in file order; each
    pressure tells its own time and position (9000 + 10 t + k kPa)."""
    names = {"LF": "Left Front", "RF": "Right Front", "LR": "Left Rear", "RR": "Right Rear"}
    lines = ["Time,Field,Value"]
    for t in seconds:
        for k, p in enumerate(fields):
            lines.append(f"{t:g},{names[p]} Suspension Cylinder Value kPa,{9000 + 10 * t + k:g}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "order",
    [
        np.arange(40.0)[::-1],  # newest first throughout: each batch sorted alone
        np.r_[np.arange(37.0)[::-1], 39.0, 38.0, 37.0],  # a later time at the end: sorted whole
    ],
    ids=["batch-by-batch", "whole"],
)
def test_a_newest_first_long_log_is_read_as_the_same_log_oldest_first(tmp_path, monkeypatch, order):
    """Seen: a long export (a row a field a second) written newest first was refused
    ("100% of the lines have no usable time"). It is read sorted, oldest first, in any
    number of batches (a second split between two of them too), each sample beside its
    own time; the seconds and pressures are the oldest-first file's, with one warning
    naming the order and how many samples."""
    monkeypatch.setattr(readers, "BATCH_ROWS", 7)  # a second's 4 rows split between batches
    forward = read(_long_csv(tmp_path / "forward.csv", np.sort(order)))
    reader, problems, pressure, seconds, chunks = read(_long_csv(tmp_path / "newest.csv", order))
    assert reader.layout == "long" and len(chunks) > 1
    assert_allclose(seconds, forward[3])
    assert_allclose(seconds, np.arange(40.0))
    for p in POSITIONS:
        assert_allclose(pressure[p], forward[2][p])
    assert_allclose(pressure["RR"], 9003.0 + 10 * seconds)
    assert problems.counts["newest-first"] == 1 and not forward[1].counts
    assert not problems.counts.get("time-backwards") and not problems.counts.get("mostly-bad")
    (said,) = [p for p in problems.listed if p.kind == "newest-first"]
    assert said.severity == "warning"
    assert said.message == (
        "the long log runs newest first (160 samples, each before the one above it): read "
        "sorted by time, oldest first"
    )
    first = 4 * int(np.flatnonzero(order == 0.0)[0])  # second 0's first row, as read
    assert reader.line(int(chunks[0].row[0])) == first + 2  # its line (the header is 1)
