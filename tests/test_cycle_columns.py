"""``--cycle-columns``: each second's haul cycle and state in the per-second table."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import SAMPLES

from haulcli import contract
from haulcli.io import readers
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.pipeline import Options
from haulcli.pipeline.cycles import MARGIN, MAX_CYCLE_S
from haulcli.pipeline.cycles.levels import LEARN_S
from haulcli.pipeline.rows import SecondsRows
from haulcli.profiles import POSITIONS, load_truck
from haulcli.reports.comparison import compare
from haulcli.synth import cycles as synth

TRUCK = load_truck()
STATES = list(contract.CYCLE_STATES)


def _log(folder: Path, speed: bool = True, faults=()) -> Path:
    """A sample log of four cycles (CSV, with ``faults`` injected)."""
    log = folder / f"mixed-{'speed' if speed else 'nospeed'}{'-faults' if faults else ''}.csv"
    if not log.exists():
        synth.write(log, 4, 3, scenario="mixed", speed=speed, faults=faults)
    return log


def _analyze(log: Path, out: Path, fmt: str = "parquet", **options):
    result = analyze_log(str(log), out, TRUCK, Options(**options), ReadOptions(), fmt)
    assert not result.failed, result.problems.listed
    return result


def _seconds(out: Path, log: Path, fmt: str = "parquet") -> pd.DataFrame:
    path = out / f"{log.stem}.seconds.{fmt}"
    frame = pd.read_parquet(path) if fmt == "parquet" else pd.read_csv(path)
    frame["time"] = pd.to_datetime(frame["time"], utc=True)
    return frame


@pytest.fixture(scope="module", params=[True, False], ids=["speed", "no-speed"])
def analyzed(request, tmp_path_factory):
    """A log with missing samples, repeated seconds and gaps, analyzed with the columns:
    (log, per-second table, cycles table)."""
    folder = tmp_path_factory.mktemp("columns")
    log = _log(folder, request.param, faults=("missing-sample", "duplicate-time", "gap"))
    _analyze(log, folder / "out", cycle_columns=True)
    cycles = pd.read_csv(folder / "out" / f"{log.stem}.cycles.csv")
    for end in ("start", "end"):
        cycles[end] = pd.to_datetime(cycles[end], utc=True)
    return log, _seconds(folder / "out", log), cycles


def test_the_columns_come_last_with_their_types(analyzed):
    log, seconds, _ = analyzed
    assert seconds.columns.tolist() == contract.columns("rigid", cycle_columns=True)
    assert seconds.columns.tolist()[-2:] == list(contract.CYCLE_STATE_COLUMNS)
    schema = pq.read_schema(log.parent / "out" / f"{log.stem}.seconds.parquet")
    assert str(schema.field("cycle").type) == "int64"
    assert str(schema.field("state").type) == "dictionary<values=string, indices=int8, ordered=0>"
    assert set(seconds.state.unique()) <= set(STATES)
    every = contract.columns("oilsand", balance=True, bands=True, cycle_columns=True)
    assert every[-7:] == [*contract.BALANCE_COLUMNS, "cycle", "state"]


def test_every_second_of_a_cycle_carries_its_number(analyzed):
    _, seconds, cycles = analyzed
    assert (seconds.cycle.diff().dropna() >= 0).all()  # the table is in time order
    covered = np.zeros(len(seconds), bool)
    for row in cycles.itertuples():
        inside = (seconds.time >= row.start) & (seconds.time <= row.end)
        # Pieces of a cycle cut after MAX_CYCLE_S share its number, so a number may
        # hold more than one row's span; every second of the span carries it.
        assert (seconds.cycle[inside] == row.cycle).all(), row.cycle
        covered |= inside.to_numpy()
    assert covered.all()  # and no second is outside the cycles
    assert set(seconds.cycle) == set(cycles.cycle)


def test_the_state_counts_of_a_cycle_are_its_state_seconds(analyzed):
    _, seconds, cycles = analyzed
    # Seconds, not rows: a second with a sample missing has fewer than four rows.
    one = seconds.drop_duplicates("time")
    counts = one.groupby(["cycle", "state"], observed=False).size().unstack(fill_value=0)
    rows = cycles.groupby("cycle")[[f"{s}_s" for s in STATES]].sum()
    assert (counts.reindex(columns=STATES, fill_value=0).to_numpy() == rows.to_numpy()).all()


def test_positions_of_a_second_share_its_cycle_and_state(analyzed):
    _, seconds, _ = analyzed
    assert seconds.groupby("time").cycle.nunique().max() == 1
    assert seconds.groupby("time").state.nunique().max() == 1
    assert set(seconds.position) == set(POSITIONS)


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_chunks_of_37_rows_give_the_same_table(tmp_path, monkeypatch, fmt):
    log = _log(tmp_path, faults=("missing-sample", "duplicate-time"))
    _analyze(log, tmp_path / "one", fmt, cycle_columns=True)
    monkeypatch.setattr(readers, "BATCH_ROWS", 37)
    _analyze(log, tmp_path / "cut", fmt, cycle_columns=True)
    whole, cut = _seconds(tmp_path / "one", log, fmt), _seconds(tmp_path / "cut", log, fmt)
    pd.testing.assert_frame_equal(whole, cut, check_exact=False, rtol=1e-12)
    assert (whole.cycle.to_numpy() == cut.cycle.to_numpy()).all()
    assert (whole.state.astype(str).to_numpy() == cut.state.astype(str).to_numpy()).all()
    name = f"{log.stem}.cycles.csv"
    assert compare(tmp_path / "one" / name, tmp_path / "cut" / name, rtol=1e-9).same


def test_csv_and_parquet_hold_the_same_columns(tmp_path):
    log = _log(tmp_path)
    _analyze(log, tmp_path / "p", "parquet", cycle_columns=True)
    _analyze(log, tmp_path / "c", "csv", cycle_columns=True)
    parquet, csv = _seconds(tmp_path / "p", log), _seconds(tmp_path / "c", log, "csv")
    assert csv.cycle.dtype == np.int64
    assert (parquet.cycle.to_numpy() == csv.cycle.to_numpy()).all()
    assert (parquet.state.astype(str).to_numpy() == csv.state.to_numpy()).all()


def test_without_the_option_the_outputs_are_unchanged(tmp_path):
    log = SAMPLES / "cycle.csv"
    for name, options in (("off", {}), ("on", {"cycle_columns": True})):
        for fmt in ("csv", "parquet"):
            _analyze(log, tmp_path / name / fmt, fmt, **options)
    off, on = tmp_path / "off" / "csv", tmp_path / "on" / "csv"
    # The CSV with the columns is, line for line, the one without and two more fields.
    plain = (off / "cycle.seconds.csv").read_text().splitlines()
    more = (on / "cycle.seconds.csv").read_text().splitlines()
    assert [line.rsplit(",", 2)[0] for line in more] == plain
    assert more[0].endswith(',"cycle","state"') or more[0].endswith(",cycle,state")
    table = pq.read_table(tmp_path / "off" / "parquet" / "cycle.seconds.parquet")
    assert table.column_names == contract.columns("rigid")
    with_columns = pq.read_table(tmp_path / "on" / "parquet" / "cycle.seconds.parquet")
    assert with_columns.drop_columns(["cycle", "state"]).equals(table)
    for name in ("cycle.cycles.csv", "cycle.events.csv"):
        assert (off / name).read_bytes() == (on / name).read_bytes()
    # The summaries differ in the option alone.
    summary = json.loads((off / "cycle.summary.json").read_text())
    assert summary["parameters"].pop("cycle_columns") is False
    given = json.loads((on / "cycle.summary.json").read_text())
    assert given["parameters"].pop("cycle_columns") is True
    # ... and in the per-second table's size and hash the summary records of it.
    seconds = "cycle.seconds.csv"
    assert given["outputs"].pop(seconds) != summary["outputs"].pop(seconds)
    assert given == summary


def test_the_rows_are_held_back_no_longer_than_a_cycle_once_the_levels_are_known(
    tmp_path, monkeypatch
):
    # A log longer than the seconds the levels are learned from: the rows wait for them
    # (LEARN_S), then never longer than the longest cycle and the margin.
    log = tmp_path / "long.parquet"
    synth.write(log, 0, 5, seconds=LEARN_S + 3 * 3600, scenario="haul")
    held: list[int] = []
    release = SecondsRows.release

    def watched(self, *taken):
        out = release(self, *taken)
        held.append(self._kept - (self.held[0].start if self.held else self._kept))
        return out

    monkeypatch.setattr(SecondsRows, "release", watched)
    monkeypatch.setattr(readers, "BATCH_ROWS", 1000)
    _analyze(log, tmp_path / "out", cycle_columns=True)
    chunks = -(-LEARN_S // 1000) + 1
    assert max(held) <= LEARN_S + 2 * 1000 + MARGIN
    assert max(held[chunks:]) <= MAX_CYCLE_S + 1000 + MARGIN
    assert max(held[chunks:]) < 2 * 3600  # in practice: about a cycle
    assert held[-1] == 0


def test_without_a_per_second_table_nothing_is_held(tmp_path):
    log = _log(tmp_path)
    result = _analyze(log, tmp_path / "out", "none", cycle_columns=True)
    assert not (tmp_path / "out" / f"{log.stem}.seconds.parquet").exists()
    assert result.summary["parameters"]["cycle_columns"] is True


def test_analyze_and_batch_take_the_option(run, tmp_path):
    (tmp_path / "logs").mkdir()
    log = _log(tmp_path / "logs")
    result = run("analyze", log, "--out", tmp_path / "a", "--cycle-columns", "--quiet")
    assert result.exit_code == 0, result.output
    assert _seconds(tmp_path / "a", log).columns[-2:].tolist() == ["cycle", "state"]
    out = tmp_path / "b"
    args = ("batch", tmp_path / "logs", "--out", out, "--seconds", "parquet", "--jobs", "1")
    result = run(*args, "--cycle-columns", "--quiet")
    assert result.exit_code == 0, result.output
    frame = _seconds(out, log)
    assert frame.columns[-2:].tolist() == ["cycle", "state"]
    analyzed = pd.read_parquet(tmp_path / "a" / f"{log.stem}.seconds.parquet")
    assert (frame.state.astype(str) == analyzed.state.astype(str)).all()
    # Up to date with the option; analyzed again without it, the columns gone.
    assert "1 up to date" in run(*args, "--cycle-columns").stdout
    result = run(*args)
    assert result.exit_code == 0 and "1 analyzed" in result.stdout
    assert "cycle" not in _seconds(out, log).columns


def test_the_columns_are_documented():
    docs = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    assert "--cycle-columns" in docs
    for name in (*contract.CYCLE_STATE_COLUMNS, *contract.CYCLE_STATES):
        assert f"`{name}`" in docs, name
