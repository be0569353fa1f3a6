"""The envelopes the figures are drawn from: bounded, exact, whatever the chunking."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import SAMPLES

from haulcli.contract import round_number
from haulcli.pipeline import chain, envelope_file, envelopes
from haulcli.profiles import POSITIONS, load_truck

TRUCK = load_truck()
START = 1.7095e9  # 2024-03-04 UTC, epoch seconds


def feed(seconds, pressure, chunk=4096, truck=TRUCK, kind="timestamp", valid=None):
    """Envelopes of pressures (seconds × LF..RR, kPa) fed in chunks as the pipeline does;
    ``valid`` (same shape, bool) marks usable samples (default: the finite ones)."""
    acc = envelopes.Envelopes(truck, kind)
    usable = np.isfinite(pressure) if valid is None else valid
    for a in range(0, len(seconds), chunk):
        part = slice(a, a + chunk)
        values = {
            p: chain.rigid_ground(pressure[part, k], truck.strut(p), truck)
            for k, p in enumerate(POSITIONS)
        }
        ok = {p: usable[part, k] for k, p in enumerate(POSITIONS)}
        acc.update(seconds[part], np.ones(len(seconds[part]), bool), ok, values)
    return acc.result()


def pressures(n, seed=3, potholes=(0.5,)):
    """Loaded-travel pressures with road noise and a rear pothole past bottoming."""
    rng = np.random.default_rng(seed)
    base = np.array([12000.0, 11500.0, 17000.0, 16000.0])
    pressure = base + rng.normal(0, 800, (n, 4))
    for at in potholes:
        pressure[int(at * n), 3] = 27000.0
    return pressure


def assert_same(a: envelopes.EnvelopeData, b: envelopes.EnvelopeData) -> None:
    assert a.width_s == b.width_s and a.first == b.first and a.last == b.last
    assert np.array_equal(a.start, b.start)
    assert np.array_equal(a.samples, b.samples) and np.array_equal(a.bottoming, b.bottoming)
    for c in a.channels:
        for kind in ("min", "mean", "max"):
            assert np.array_equal(a.stats[c][kind], b.stats[c][kind], equal_nan=True), (c, kind)
    for p in POSITIONS:
        assert np.array_equal(a.histograms[p], b.histograms[p]), p
    assert a.windows.keys() == b.windows.keys()
    for name, w in a.windows.items():
        v = b.windows[name]
        assert (w.position, w.at, w.value) == (v.position, v.at, v.value), name
        assert np.array_equal(w.seconds, v.seconds), name
        for c in w.values:
            assert np.array_equal(w.values[c], v.values[c], equal_nan=True), (name, c)


@pytest.mark.parametrize("chunk", [1, 7, 333, 4096])
def test_the_chunking_never_changes_a_bin_a_cell_or_a_window(chunk):
    n = 5000
    seconds = START + np.arange(n, dtype=float)
    seconds[3000:] += 400  # a gap
    pressure = pressures(n, potholes=(0.2, 0.61))
    pressure[100:140, 1] = np.nan  # RF samples dropped
    whole = feed(seconds, pressure, chunk=n)
    assert_same(whole, feed(seconds, pressure, chunk=chunk))


def test_bins_hold_exact_extremes_and_means():
    n = 3600
    seconds = START + np.arange(n, dtype=float)
    pressure = pressures(n)
    env = feed(seconds, pressure, chunk=1000)
    assert env.width_s == 2  # 3600 s in at most MAX_BINS bins
    values = chain.rigid_ground(pressure[:, 3], TRUCK.strut("RR"), TRUCK)
    stroke = values["stroke_m"].reshape(-1, 2)
    assert np.array_equal(env.stats["stroke_m"]["min"][:, 3], stroke.min(axis=1))
    assert np.array_equal(env.stats["stroke_m"]["max"][:, 3], stroke.max(axis=1))
    np.testing.assert_allclose(env.stats["stroke_m"]["mean"][:, 3], stroke.mean(axis=1), atol=2e-9)
    assert env.bottoming[:, 3].sum() == int((values["stroke_m"] < 0.025).sum()) == 1
    assert env.samples.sum() == 4 * n


def test_a_gap_leaves_no_bins_and_missing_samples_are_not_counted():
    n = 2000
    seconds = START + np.arange(n, dtype=float)
    seconds[1000:] += 3600
    pressure = pressures(n)
    pressure[:50, 0] = np.nan
    env = feed(seconds, pressure)
    assert env.width_s == 10
    inside = (env.start > seconds[999]) & (env.start + env.width_s <= seconds[1000])
    assert not inside.any()
    assert env.samples[:, 0].sum() == n - 50 and env.samples[:, 1].sum() == n


def test_two_million_seconds_stay_within_a_few_thousand_bins():
    n = 2_000_000
    seconds = START + np.arange(n, dtype=float)
    rng = np.random.default_rng(1)
    pressure = np.array([12000.0, 11500.0, 17000.0, 16000.0]) + rng.normal(0, 500, (n, 4))
    env = feed(seconds, pressure, chunk=1 << 16)
    assert env.width_s == 1200
    assert len(env.start) <= envelopes.MAX_BINS
    assert env.samples.sum() == 4 * n


def test_the_worst_windows_hold_every_second_around_the_worst_one():
    n = 3000
    seconds = START + np.arange(n, dtype=float)
    pressure = pressures(n, potholes=(0.4,))
    at = int(0.4 * n)
    # the worst second falls on a chunk boundary: the window spans three chunks
    env = feed(seconds, pressure, chunk=at)
    window = env.windows["min_stroke"]
    assert window.position == "RR" and window.at == seconds[at]
    half = envelopes.WINDOW_HALF_S
    assert np.array_equal(window.seconds, seconds[at - half : at + half + 1])
    assert window.values["stroke_m"].shape == (2 * half + 1, 4)
    assert window.value == env.stats["stroke_m"]["min"][:, 3].min()
    g = env.windows["max_g_level"]
    assert g.value == np.nanmax(env.stats["g_level"]["max"])


def test_ties_go_to_the_first_second():
    n = 1000
    seconds = START + np.arange(n, dtype=float)
    pressure = np.full((n, 4), 10000.0)
    pressure[[200, 700], 2] = 26000.0
    for chunk in (n, 500, 3):
        assert feed(seconds, pressure, chunk=chunk).windows["min_stroke"].at == seconds[200]


def test_written_and_read_back_unchanged(tmp_path):
    n = 4000
    seconds = START + np.arange(n, dtype=float)
    env = feed(seconds, pressures(n)).with_meta(log="x.csv")
    envelope_file.write(env, tmp_path / "x.envelopes.parquet")
    back = envelope_file.read(tmp_path / "x.envelopes.parquet")
    assert_same(env, back)
    assert back.meta == {"truck": "cat-797b", "log": "x.csv"}


def test_seconds_logs_and_an_empty_log(tmp_path):
    seconds = np.arange(100, dtype=float)
    env = feed(seconds, pressures(100), kind="seconds")
    assert env.time_kind == "seconds" and env.width_s == 1 and env.start[0] == 0.0
    empty = feed(seconds, np.full((100, 4), np.nan), kind="seconds")
    assert empty.empty and not empty.windows
    envelope_file.write(empty, tmp_path / "e.parquet")
    assert envelope_file.read(tmp_path / "e.parquet").empty


def test_analyze_writes_envelopes_with_or_without_the_seconds_table(run, tmp_path):
    for fmt in ("parquet", "none"):
        result = run(
            "analyze", SAMPLES / "cycle.csv", "--out", tmp_path / fmt, "--seconds", fmt, "-q"
        )
        assert result.exit_code == 0, result.output
    a = (tmp_path / "parquet" / "cycle.envelopes.parquet").read_bytes()
    assert a == (tmp_path / "none" / "cycle.envelopes.parquet").read_bytes()
    env = envelope_file.read(tmp_path / "none" / "cycle.envelopes.parquet")
    summary = json.loads((tmp_path / "none" / "cycle.summary.json").read_text())
    for k, p in enumerate(POSITIONS):
        entry = summary["positions"][p]
        least = float(np.nanmin(env.stats["stroke_m"]["min"][:, k]))
        assert round_number(least, "min_stroke_m") == entry["min_stroke_m"]  # as the rule writes it
        assert int(env.bottoming[:, k].sum()) == entry["bottoming_seconds"]
        assert int(env.samples[:, k].sum()) == entry["samples"]
    assert env.windows["min_stroke"].at == 1709532190.0  # 2024-03-04T06:03:10Z
    assert env.meta["log"] == "cycle.csv"
