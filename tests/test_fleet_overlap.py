"""Two exports of one truck that overlap in time: noticed, the overlap counted once."""

from __future__ import annotations

import csv
import json

import pandas as pd
import pytest

from haulcli.synth import cycles as synth


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """One truck's 4000 s as one export, and as two exports overlapping by 900 s."""
    folder = tmp_path_factory.mktemp("overlap")
    whole = folder / "whole"
    split = folder / "split"
    whole.mkdir()
    split.mkdir()
    synth.write(whole / "T07_all.csv", 0, 3, seconds=4000)
    frame = pd.read_csv(whole / "T07_all.csv")
    frame.iloc[:2500].to_csv(split / "T07_a.csv", index=False)
    frame.iloc[1600:].to_csv(split / "T07_b.csv", index=False)
    return whole, split


def _batch(run, folder, out):
    result = run("batch", folder, "--out", out, "--truck-id-from", r"^(T\d+)_", "-q", "-j", "1")
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader(open(out / "fleet" / "logs.csv", encoding="utf-8")))
    summary = json.loads((out / "fleet" / "summary.json").read_text())
    struts = list(csv.DictReader(open(out / "fleet" / "struts.csv", encoding="utf-8")))
    return rows, summary, struts


def test_overlapping_exports_are_named_and_their_loads_counted_once(run, exports, tmp_path):
    whole, split = exports
    _, one, one_struts = _batch(run, whole, tmp_path / "whole")
    rows, two, two_struts = _batch(run, split, tmp_path / "split")
    a, b = rows
    assert a["overlap_s"] == "" and a["overlaps"] == ""
    assert float(b["overlap_s"]) == 900 and b["overlaps"] == "T07_a.csv"
    assert two["overlaps"] == [
        {"log": "T07_b.csv", "truck_id": "T07", "overlaps": "T07_a.csv", "overlap_s": 900.0}
    ]
    assert one["overlaps"] == []
    # The loads of the overlap count once: as many as the one export holds.
    assert two["loads"] == one["loads"] > 0
    assert two["total_payload_t"] == pytest.approx(one["total_payload_t"], rel=0.02)
    # The struts' trends are made of each cycle once.
    for x, y in zip(one_struts, two_struts, strict=True):
        assert int(y["cycles"]) <= int(x["cycles"]) + 1


def test_exports_that_follow_each_other_do_not_overlap(run, exports, tmp_path):
    whole, _ = exports
    frame = pd.read_csv(whole / "T07_all.csv")
    folder = tmp_path / "in"
    folder.mkdir()
    frame.iloc[:2000].to_csv(folder / "T07_a.csv", index=False)
    frame.iloc[2000:].to_csv(folder / "T07_b.csv", index=False)
    rows, summary, _ = _batch(run, folder, tmp_path / "out")
    assert [r["overlap_s"] for r in rows] == ["", ""]
    assert summary["overlaps"] == []
