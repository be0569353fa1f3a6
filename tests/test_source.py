"""The file itself: found, sniffed, its header read, skipped lines located."""

from types import SimpleNamespace

import pytest

from haulcli.errors import HaulError
from haulcli.io.source import SkippedLines, Source, is_parquet
from haulcli.io.validation import Problems, ReadError


def test_csv_header_and_batches(tmp_path):
    path = tmp_path / "log.txt"
    path.write_text("time,LF,RF,LR,RR\n0,1,2,3,4\n1,1,2\n2,,2,3,4\n")
    source = Source(path)
    assert source.format == "csv" and source.headers == ["time", "LF", "RF", "LR", "RR"]
    batches = list(source.batches(["time", "LF"], 100, 1 << 20))
    assert [b.to_pydict() for b in batches] == [{"time": ["0", "2"], "LF": ["1", ""]}]
    problems = Problems("f")
    source.finish(problems)
    [p] = problems.listed
    assert (p.row, p.message, p.value) == (3, "3 fields where the header has 5", "1,1,2")
    assert [source.line(r) for r in range(2)] == [2, 4]


def test_parquet_is_known_by_its_magic_bytes(tmp_path):
    (tmp_path / "a.log").write_bytes(b"PAR1....")
    (tmp_path / "b.pq").write_bytes(b"")
    (tmp_path / "c.csv").write_text("time,LF\n")
    assert is_parquet(tmp_path / "a.log") and is_parquet(tmp_path / "b.pq")
    assert not is_parquet(tmp_path / "c.csv")


@pytest.mark.parametrize(
    ("name", "content", "kind"),
    [
        ("a.xlsx", b"PK", "unreadable"),
        ("a.csv", b"  \n", "empty"),
        ("a.csv", b"time\n0\n", "unreadable"),
        ("a.parquet", b"PAR1 not really", "unreadable"),
    ],
)
def test_what_is_not_a_log(tmp_path, name, content, kind):
    (tmp_path / name).write_bytes(content)
    with pytest.raises(ReadError) as info:
        Source(tmp_path / name)
    assert info.value.kind == kind


def test_missing_file_is_not_a_read_error(tmp_path):
    with pytest.raises(HaulError, match="no such file") as info:
        Source(tmp_path / "nope.csv")
    assert not isinstance(info.value, ReadError)


def test_skipped_lines_are_counted_beyond_those_kept(tmp_path, monkeypatch):
    monkeypatch.setattr("haulcli.io.formats.csv.INVALID_LINES_KEPT", 2)
    skipped = SkippedLines()
    for text in ("1,2", "3", "4,5,6,7"):
        row = SimpleNamespace(text=text, actual_columns=text.count(",") + 1, expected_columns=3)
        assert skipped(row) == "skip"
    path = tmp_path / "f.csv"
    path.write_text("a,b,c\n1,2\n0,0,0\n3\n4,5,6,7\n")
    skipped.locate(path, "utf8")
    assert skipped.lines == [2, 4] and skipped.count == 3
    assert [skipped.line(r) for r in range(2)] == [3, 5]
    problems = Problems("f")
    skipped.report(problems)
    assert [(p.row, p.message) for p in problems.listed] == [
        (None, "1 more lines with the wrong number of fields"),
        (2, "2 fields where the header has 3"),
        (4, "1 fields where the header has 3"),
    ]
    assert problems.counts["truncated-line"] == 3


@pytest.mark.parametrize("block", [1, 2, 3, 7, 1 << 20])
def test_the_transcoder_notes_blank_lines_and_bytes_that_are_not_text(tmp_path, block):
    from haulcli.io.formats.csv import Transcoder

    data = "h,x\r\n1,a\r\n\r\n2,b\n\n\n3,\xe9\n4,d".encode("latin-1")
    (tmp_path / "f.csv").write_bytes(data)
    stream = Transcoder(tmp_path / "f.csv", "utf-8", header_line=1, block=block)
    text = stream.read().decode("utf-8")
    assert text == data.decode("utf-8", errors="replace")
    assert stream.blank == [3, 5, 6]
    assert stream.replaced == [(7, "3,\ufffd")] and stream.replaced_count == 1
    problems = Problems("f")
    stream.report(problems, "utf-8")
    [p] = problems.listed
    assert (p.kind, p.row, p.value, p.severity) == ("encoding", 7, "3,\ufffd", "warning")
    stream.close()


def test_utf16_is_read_as_text(tmp_path):
    path = tmp_path / "u.txt"
    path.write_bytes("time\tLF\tRF\tLR\tRR\n0\t1\t2\t3\t4\n".encode("utf-16"))
    source = Source(path)
    assert (source.encoding, source.delimiter) == ("utf-16", "\t")
    [batch] = list(source.batches(["time", "LR"], 100, 1 << 20))
    assert batch.to_pydict() == {"time": ["0"], "LR": ["3"]}
    source.close()


def test_a_forced_delimiter_or_decimal_that_is_not_one(tmp_path):
    path = tmp_path / "a.csv"
    path.write_text("time,LF\n0,1\n")
    with pytest.raises(HaulError, match="^delimiter ':'"):
        Source(path, delimiter=":")
    with pytest.raises(HaulError, match="^decimal ';'"):
        Source(path, decimal=";")
