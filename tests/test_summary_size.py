"""A summary that stays a summary: no cycle's row in it, the same size whatever the log's
length; the worst few cycles it names are the cycles file's; a folder of an earlier
schema is analyzed again by batch, never misread."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from haulcli import contract
from haulcli.contract import WORST_CYCLES, LogOutputs
from haulcli.io import cycle_file
from haulcli.profiles import POSITIONS

#: The summary's bound, whatever the log's length. [bytes]
LIMIT = 200_000


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Two samples of the same truck, 20,000 and 200,000 seconds, analyzed."""
    from typer.testing import CliRunner

    from haulcli.cli import app

    folder = tmp_path_factory.mktemp("lengths")
    runner = CliRunner()
    for seconds in (20_000, 200_000):
        log = folder / f"s{seconds}.parquet"
        args = ["sample", "--duration", str(seconds), "--seed", "1", "--out", str(log)]
        assert runner.invoke(app, args).exit_code == 0
        done = runner.invoke(app, ["analyze", str(log), "--out", str(folder / "out"), "-q"])
        assert done.exit_code == 0, done.output
    return folder / "out"


def _summary(out, stem):
    return json.loads((out / f"{stem}.summary.json").read_text(encoding="utf-8"))


def test_the_summary_does_not_grow_with_the_log(logs):
    short, long = (logs / f"s{n}.summary.json" for n in (20_000, 200_000))
    cycles = [_summary(logs, s)["cycles"]["count"] for s in ("s20000", "s200000")]
    assert cycles[1] > 8 * cycles[0]  # ten times the log, ten times the cycles
    sizes = [short.stat().st_size, long.stat().st_size]
    assert max(sizes) < LIMIT
    assert abs(sizes[1] - sizes[0]) < 0.05 * sizes[0], sizes  # "about the same size"


def test_no_cycle_row_is_in_the_summary(logs):
    section = _summary(logs, "s200000")["cycles"]
    assert "rows" not in section and "columns" not in section
    for value in section.values():  # every list in it is bounded
        assert not isinstance(value, list) or len(value) <= WORST_CYCLES
    assert isinstance(section["badly_placed_cycles"], int)
    assert isinstance(section["tkph"]["over_rated_cycles"], int)


def test_the_worst_cycles_are_the_cycles_file_s(logs):
    summary = _summary(logs, "s200000")
    section, paths = summary["cycles"], LogOutputs(logs, "s200000")
    table = pq.read_table(paths.cycles_parquet)
    rows = cycle_file.cycle_rows(summary, paths)
    assert len(rows) == table.num_rows == section["count"]
    worst = section["worst"]
    # The heaviest loads the policy counts, heaviest first.
    counted = [r for r in rows if r["loading_s"] and r["payload_t"] is not None]
    heaviest = sorted(counted, key=lambda r: -r["payload_t"])[:WORST_CYCLES]
    assert [w["cycle"] for w in worst["heaviest"]] == [r["cycle"] for r in heaviest]
    assert worst["heaviest"][0]["payload_t"] == section["payload"]["max_t"]
    for w, r in zip(worst["heaviest"], heaviest, strict=True):
        assert (w["start"], w["policy"], w["partial"]) == (r["start"], r["policy"], r["partial"])
        # The on-board channel's mean, to 10 kg in the summary.
        assert w["onboard_payload_t"] == pytest.approx(r["onboard_payload_t"], abs=0.005)
    # The smallest strokes of any position, smallest first.
    strokes = np.array([[r[f"min_stroke_m_{p}"] for p in POSITIONS] for r in rows], float)
    order = np.argsort(np.nanmin(strokes, axis=1), kind="stable")[:WORST_CYCLES]
    assert [w["cycle"] for w in worst["smallest_stroke"]] == [rows[i]["cycle"] for i in order]
    for w in worst["smallest_stroke"]:
        row = next(r for r in rows if r["cycle"] == w["cycle"])
        # the summary's to the precision rule's step (1e-5 m), the cycles file's exact
        exact = row[f"min_stroke_m_{w['position']}"]
        assert w["min_stroke_m"] == contract.round_number(exact, "min_stroke_m")
        assert w["bottoming_s"] == row[f"bottoming_s_{w['position']}"]
    smallest = min(p["min_stroke_m"] for p in summary["positions"].values())
    assert worst["smallest_stroke"][0]["min_stroke_m"] >= smallest


def test_the_counts_are_the_cycles_file_s(logs):
    summary = _summary(logs, "s200000")
    section = summary["cycles"]
    rows = cycle_file.cycle_rows(summary, LogOutputs(logs, "s200000"))
    placed = sum(r["placement"] not in (None, "ok") for r in rows)
    assert section["badly_placed_cycles"] == placed
    assert section["tkph"]["over_rated_cycles"] == sum(bool(r["tkph_over_rated"]) for r in rows)


# -- an earlier schema in a batch folder -----------------------------------------------------


def test_batch_analyzes_again_a_log_of_an_earlier_schema(run, tmp_path):
    from helpers import SAMPLES

    logs, out = tmp_path / "logs", tmp_path / "out"
    logs.mkdir()
    (logs / "T01.csv").write_bytes((SAMPLES / "cycle.csv").read_bytes())
    assert run("batch", logs, "--out", out, "--jobs", "1", "-q").exit_code == 0
    paths = LogOutputs(out, "T01")
    again = run("batch", logs, "--out", out, "--jobs", "1")
    assert "skipped 1 log" in again.stdout  # up to date as it is
    # As the previous haulcli left it: schema 6, the rows in the summary, no Parquet file.
    old = json.loads(paths.summary.read_text(encoding="utf-8"))
    rows = cycle_file.cycle_rows(old, paths)
    old["schema_version"] = 6
    old["cycles"]["rows"] = [list(r.values()) for r in rows]
    paths.summary.write_text(json.dumps(old), encoding="utf-8")
    paths.cycles_parquet.unlink()
    redo = run("batch", logs, "--out", out, "--jobs", "1")
    assert redo.exit_code == 0, redo.output
    assert "skipped" not in redo.stdout
    new = json.loads(paths.summary.read_text(encoding="utf-8"))
    assert new["schema_version"] == contract.SCHEMA_VERSION and "rows" not in new["cycles"]
    assert cycle_file.cycle_rows(new, paths) == rows
    assert pq.read_table(out / "fleet" / "cycles.parquet", partitioning=None).num_rows == len(rows)
