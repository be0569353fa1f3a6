"""Delimiters, decimal commas and encodings: sniffed from the header and first lines, or
forced; every dialect gives the clean log's seconds and pressures."""

import json

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES
from numpy.testing import assert_allclose

from haulcli.io.readers import LogReader
from haulcli.io.source import Source, sniff_dialect, sniff_encoding
from haulcli.io.validation import Problems, ReadError
from haulcli.profiles import POSITIONS

CLEAN = pd.read_csv(SAMPLES / "cycle.csv")
COLUMNS = {
    "LF": "Left Front Suspension Cylinder",
    "RF": "Right Front Suspension Cylinder",
    "LR": "Left Rear Suspension Cylinder",
    "RR": "Right Rear Suspension Cylinder",
}


def read(path, **options):
    problems = Problems(str(path))
    reader = LogReader(str(path), problems, **options)
    chunks = list(reader.chunks())
    pressure = {p: np.concatenate([c.pressure[p] for c in chunks]) for p in POSITIONS}
    return reader, problems, pressure, np.concatenate([c.seconds for c in chunks])


def assert_clean(pressure, seconds):
    assert_allclose(seconds, 1709532000.0 + np.arange(1000))
    for position, column in COLUMNS.items():
        assert_allclose(pressure[position], CLEAN[column])


@pytest.mark.parametrize(
    ("sep", "decimal"),
    [(";", ","), (";", "."), ("\t", "."), ("\t", ","), ("|", "."), (",", ".")],
)
def test_delimiters_and_decimal_marks_are_sniffed(tmp_path, sep, decimal):
    CLEAN.to_csv(tmp_path / "d.csv", sep=sep, decimal=decimal, index=False)
    reader, problems, pressure, seconds = read(tmp_path / "d.csv")
    source = reader._source
    assert (source.delimiter, source.decimal) == (sep, decimal)
    assert not problems.counts, problems.listed
    assert_clean(pressure, seconds)


def test_the_dialect_can_be_forced(run, tmp_path):
    CLEAN.to_csv(tmp_path / "d.csv", sep=";", decimal=",", index=False)
    result = run("check", tmp_path / "d.csv", "--delimiter", ";", "--decimal", ",", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["quality"]["seconds"] == 1000
    result = run("check", tmp_path / "d.csv", "--delimiter", ",")
    assert result.exit_code == 1
    message = " ".join(result.stderr.split())  # the problems table wraps it
    assert "not a CSV log: the first line split at --delimiter ',' has one field" in message
    assert "another delimiter? (leave --delimiter out to sniff it)" in message
    # A sep= line that does not fit says so, and blames no option that was not given.
    (tmp_path / "sep.csv").write_text("sep=|\na;b;c\n1;2;3\n")
    result = run("check", tmp_path / "sep.csv", "--json")
    [problem] = json.loads(result.stdout)["problems"]
    assert result.exit_code == 1 and "--delimiter" not in problem["message"]
    assert problem["message"] == (
        "not a CSV log: the first line split at '|' (its sep= line) has one field ('a;b;c')"
    )
    result = run("check", tmp_path / "d.csv", "--decimal", ".", "--json")
    data = json.loads(result.stdout)
    assert result.exit_code == 1 and data["quality"]["problems"]["text-in-number"] > 1000
    result = run("check", tmp_path / "d.csv", "--delimiter", "x")
    assert result.exit_code == 2 and "--delimiter 'x': expected one of" in result.stderr
    result = run("check", tmp_path / "d.csv", "--decimal", ";")
    assert result.exit_code == 2 and "Invalid value for '--decimal'" in result.stderr
    result = run("check", tmp_path / "d.csv", "--delimiter", "tab")
    assert result.exit_code == 1


def test_an_excel_sep_line_and_thousands_separators(tmp_path):
    text = CLEAN.to_csv(sep=";", decimal=",", index=False)
    (tmp_path / "sep.csv").write_text("sep=;\n" + text)
    reader, problems, pressure, seconds = read(tmp_path / "sep.csv")
    assert not problems.counts and reader.line(0) == 3
    assert_clean(pressure, seconds)
    lines = ["time;LF;RF;LR;RR", "0;9.000,5;9100;15.000;14800", "1;9.001,5;9100;15.000;14800"]
    (tmp_path / "k.csv").write_text("\n".join(lines) + "\n")
    _, problems, pressure, _ = read(tmp_path / "k.csv")
    assert_allclose(pressure["LF"], [9000.5, 9001.5])
    assert_allclose(pressure["LR"], 15000.0)
    assert and_ok(problems)


def and_ok(problems):
    assert not problems.counts, problems.listed
    return True


@pytest.mark.parametrize("encoding", ["utf-16", "utf-8-sig", "cp1252"])
def test_encodings(tmp_path, encoding):
    log = CLEAN.rename(columns={"Payload": "Payload (t)", "Cycle": "Cycle n°"})
    log.to_csv(tmp_path / "e.csv", sep="\t", index=False, encoding=encoding)
    reader, problems, pressure, seconds = read(tmp_path / "e.csv")
    assert reader._source.encoding == {"utf-8-sig": "utf-8-sig", "utf-16": "utf-16"}.get(
        encoding, "cp1252"
    )
    assert reader.ignored == ["Cycle n°"] and and_ok(problems)
    assert_clean(pressure, seconds)


def test_sniffing():
    assert sniff_encoding(b"\xff\xfet\x00i\x00") == "utf-16"
    assert sniff_encoding("time,Temp°\n".encode()) == "utf-8"
    assert sniff_encoding("time,Temp°\n".encode("cp1252")) == "cp1252"
    with pytest.raises(ReadError, match="binary"):
        sniff_encoding(b"\x89PNG\x00\x00")
    assert sniff_dialect(["a;b;c", "1,5;2;3"]) == (";", ",")
    assert sniff_dialect(["a;b;c", "1.5;2;3"]) == (";", ".")
    assert sniff_dialect(["a;b;c", "1.500;2,5;3"]) == (";", ",")
    assert sniff_dialect(["a,b,c", "1,2,3"]) == (",", ".")
    assert sniff_dialect(["a\tb\tc", "1,5\t2\t3"]) == ("\t", ",")
    assert sniff_dialect(["a,b", "1,2"], delimiter=";", decimal=",") == (";", ",")


def test_a_trailing_delimiter_on_the_data_lines(tmp_path):
    lines = ["time,LF,RF,LR,RR"] + [f"{i},9000,9100,15000,14800," for i in range(5)]
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    _, problems, pressure, seconds = read(tmp_path / "t.csv")
    assert_allclose(seconds, np.arange(5.0))
    assert and_ok(problems)


def test_blank_lines_keep_the_line_numbers(tmp_path):
    lines = ["time,LF,RF,LR,RR", "0,9000,9100,15000,14800", "", "1,9000,9100,15000,14800"]
    lines += ["\r", "2,9000,9100,ERR,14800", "3,9000"]
    (tmp_path / "b.csv").write_text("\n".join(lines) + "\n")
    reader, problems, _, seconds = read(tmp_path / "b.csv")
    assert_allclose(seconds, [0, 1, 2])
    found = {(p.kind, p.row) for p in problems.listed}
    assert found == {("text-in-number", 6), ("truncated-line", 7)}
    assert [reader.line(r) for r in range(3)] == [2, 4, 6]


def test_headers_repeated_or_spaced(tmp_path):
    text = " time , LF ,RF, LR , RR ,Note,Note\n0,9000,9100,15000,14800,a,b\n"
    (tmp_path / "h.csv").write_text(text)
    reader, problems, pressure, _ = read(tmp_path / "h.csv")
    assert reader.headers == ["time", "LF", "RF", "LR", "RR", "Note", "Note"]
    assert reader.ignored == ["Note", "Note"] and pressure["LR"][0] == 15000 and and_ok(problems)


def test_source_options_for_other_callers(tmp_path):
    CLEAN.to_csv(tmp_path / "d.csv", sep=";", index=False)
    source = Source(tmp_path / "d.csv")
    [batch] = list(source.batches(["ReadTime"], 100, 1 << 20))
    assert batch.column(0)[0].as_py() == "2024-03-04T06:00:00Z"
    source.close()


def test_every_line_skipped_says_why(run, tmp_path):
    head, _, rest = (SAMPLES / "cycle.csv").read_bytes().partition(b"\n")
    (tmp_path / "s.csv").write_bytes(head + b"\n" + rest.replace(b",", b";"))
    result = run("check", tmp_path / "s.csv", "--json")
    assert result.exit_code == 1
    data = json.loads(result.stdout)
    [empty] = [p for p in data["problems"] if p["kind"] == "empty"]
    assert empty["message"] == (
        "every data line (1000) has another number of fields than the header's 8: another "
        "delimiter? (see --delimiter)"
    )
    assert data["quality"]["problems"]["truncated-line"] == 1000
