"""The benchmark's polars peer (benchmarks/peer_polars.py) writes haulcli's table.

The peer is what ``make bench`` times haulcli against, so it must compute the same
per-second table: the same columns in the same order, the same rows (time, then LF, RF,
LR, RR; a missing sample dropped) and the same values to float rounding.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from haulcli.synth import cycles as synth

pytest.importorskip(
    "polars", reason="polars is not installed (it is in the dev extra: pip install -e '.[dev]')"
)

PEER = Path(__file__).resolve().parents[1] / "benchmarks" / "peer_polars.py"


def _peer():
    spec = importlib.util.spec_from_file_location("peer_polars", PEER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A log of two haul cycles, and the same log with samples missing at every
    position and a few struts on their extension stop."""
    folder = tmp_path_factory.mktemp("peer")
    clean = folder / "clean.parquet"
    synth.write(clean, 2, 11)
    table = pq.read_table(clean)
    holes = folder / "holes.parquet"
    rng = np.random.default_rng(5)
    for name in table.column_names:
        if name.endswith("Suspension Cylinder"):
            column = table.column(name).to_numpy().copy()
            missing = rng.random(len(column)) < 0.01
            column[rng.random(len(column)) < 0.002] = 500.0  # on the extension stop
            at = table.column_names.index(name)
            table = table.set_column(at, name, pa.array(column, mask=missing))
    pq.write_table(table, holes)
    return clean, holes


@pytest.mark.parametrize("which", ["clean", "holes"])
def test_the_polars_peer_writes_haulclis_per_second_table(run, logs, tmp_path, which):
    log = logs[0] if which == "clean" else logs[1]
    # The peer does what a user's script would: no screen of lone one-second samples (the
    # holes' drops to 500 kPa are such glitches), so haulcli keeps them too here.
    result = run("analyze", log, "--out", tmp_path, "--quiet", "--keep-glitches")
    assert result.exit_code == 0, result.output
    ours = pq.read_table(tmp_path / f"{log.stem}.seconds.parquet")
    peer = tmp_path / "peer.parquet"
    _peer().write(str(log), str(peer))
    theirs = pq.read_table(peer)

    assert theirs.column_names == ours.column_names
    assert theirs.num_rows == ours.num_rows
    if which == "holes":
        assert ours.num_rows < 4 * pq.read_metadata(log).num_rows  # rows were dropped
    assert theirs.column("time").equals(ours.column("time"))
    assert theirs.column("position").to_pylist() == ours.column("position").to_pylist()
    assert theirs.column("bottoming_out").equals(ours.column("bottoming_out"))
    for name in ours.column_names[2:]:
        a, b = theirs.column(name).to_numpy(), ours.column(name).to_numpy()
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        assert np.allclose(a, b, rtol=1e-12, atol=0.0, equal_nan=True), name
    if which == "holes":  # on the stop: no stiffness or damping, the stroke at its limit
        assert np.isnan(ours.column("damping_ratio").to_numpy()).any()
        assert (ours.column("stroke_m").to_numpy() == 0.712).any()
