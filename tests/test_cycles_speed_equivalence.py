"""The cycles' statistics, computed for all the cycles a scan closes at once, equal those
of each cycle computed alone, bit for bit: the same sums in the same order, the same
medians, modes and extremes; and where chunks are cut changes no byte of the rows."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from haulcli.io import readers
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.pipeline import Options
from haulcli.pipeline.cycles import grouped, states
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

RNG = np.random.default_rng(20240304)


def _grouped(lengths, width=4, nan=0.05, decimals=None):
    """Values (width × seconds) of back-to-back cycles of ``lengths`` seconds, some NaN."""
    values = RNG.normal(1500.0, 400.0, (width, int(np.sum(lengths))))
    if decimals is not None:
        values = values.round(decimals)  # ties, as a logged channel has
    values[RNG.random(values.shape) < nan] = np.nan
    return values, grouped.CycleSpans.spans(np.asarray(lengths))


def _each(values, cycles):
    """Each cycle's seconds × rows, as the cycle alone holds them (one second after
    another in memory, so a sum down the seconds adds them in order)."""
    for first, size in zip(cycles.first, cycles.sizes, strict=True):
        yield np.ascontiguousarray(values[..., first : first + size].T)


LENGTHS = [
    [1],
    [7, 1, 300, 2, 90],
    list(RNG.integers(1, 900, 60)),
    [3, 5, 4000, 2, 6, 12000],  # lengths far apart: medians in more than one block
]


@pytest.mark.parametrize("lengths", LENGTHS)
def test_means_add_each_cycle_second_by_second(lengths):
    values, cycles = _grouped(lengths)
    expected = []
    for part in _each(values, cycles):
        finite = np.isfinite(part)
        with np.errstate(invalid="ignore", divide="ignore"):
            expected.append(np.where(finite, part, 0.0).sum(axis=0) / finite.sum(axis=0))
    assert_array_equal(cycles.mean(values), np.array(expected))


@pytest.mark.parametrize("lengths", LENGTHS)
def test_one_channel_means_add_as_numpy_adds_one_cycle(lengths):
    values, cycles = _grouped(lengths, width=1)
    expected = []
    for part in _each(values[0], cycles):
        finite = np.isfinite(part)
        with np.errstate(invalid="ignore", divide="ignore"):
            expected.append(np.where(finite, part, 0.0).sum() / finite.sum())
    assert_array_equal(cycles.pairwise_mean(values[0]), np.array(expected))


@pytest.mark.parametrize("lengths", LENGTHS)
def test_medians_and_their_deviations(lengths):
    values, cycles = _grouped(lengths, nan=0.0, decimals=0)
    median, deviation = grouped._medians(values, cycles)
    for k, part in enumerate(_each(values, cycles)):
        middle = np.median(part, axis=0)
        assert_array_equal(median[k], middle)
        assert_array_equal(deviation[k], np.median(np.abs(part - middle), axis=0))


def test_medians_of_cycles_without_seconds_are_blank():
    values = RNG.normal(size=(4, 9))
    cycles = grouped.CycleSpans(np.array([1, 1, 1, 3, 3, 3, 3, 3, 3]), 5)
    median, deviation = grouped._medians(values, cycles)
    assert np.isnan(median[[0, 2, 4]]).all() and np.isnan(deviation[[0, 2, 4]]).all()
    assert_array_equal(median[1], np.median(values[:, :3], axis=1))
    assert_array_equal(median[3], np.median(values[:, 3:], axis=1))


@pytest.mark.parametrize("lengths", LENGTHS)
def test_modes_extremes_and_first_largest(lengths):
    values, cycles = _grouped(lengths, width=1, nan=0.2)
    counter = np.floor(values[0] / 500.0)
    expected_mode, expected_top, expected_low = [], [], []
    for part, row in zip(_each(counter, cycles), _each(values[0], cycles), strict=True):
        finite = part[np.isfinite(part)]
        unique, counts = np.unique(finite, return_counts=True)
        expected_mode.append(unique[np.argmax(counts)] if len(finite) else np.nan)
        expected_top.append(np.fmax.reduce(row))
        expected_low.append(np.fmin.reduce(row))
    assert_array_equal(cycles.mode(counter), expected_mode)
    assert_array_equal(cycles.reduce(np.fmax, values[0]), expected_top)
    assert_array_equal(cycles.reduce(np.fmin, values)[:, 0], expected_low)
    size = np.abs(np.nan_to_num(values[0]).round(-2))  # ties: the first one counts
    at = cycles.first_largest(size)
    for k, part in enumerate(_each(size, cycles)):
        assert at[k] == cycles.first[k] + np.argmax(part)


@pytest.mark.parametrize("n", [1, 2, 4, 5, 6, 40, 1001])
def testrolling_median_and_maximum(n):
    values = RNG.integers(0, 7, n).astype(float)  # many ties
    for window in (5, 21):
        half = window // 2
        padded = np.pad(values, (half, window - 1 - half), mode="edge")
        windows = np.lib.stride_tricks.sliding_window_view(padded, window)
        assert_array_equal(states.rolling_median(values, window), np.median(windows, axis=1))
    for window in (1, 2, 3, 16, 17):
        half = window // 2
        padded = np.pad(values, (half, window - 1 - half), mode="edge")
        windows = np.lib.stride_tricks.sliding_window_view(padded, window)
        assert_array_equal(states._rolling_max(values, window), np.max(windows, axis=1))


def test_states_of_cycles_together_are_those_of_each_cycle():
    # Two loads, with travel and stops between; cycles cut anywhere, with and without a
    # loading at their start.
    truck = load_truck()
    n = 3000
    level = np.r_[np.full(600, 1250.0), np.linspace(1250, 5000, 300), np.full(600, 5000.0)]
    total = np.tile(level, 2) + RNG.normal(0, 5, n)
    speed = np.where(np.arange(n) % 1500 > 1000, 30.0, 0.0)
    empty = float(sum(truck.strut(p).empty_force_kn for p in ("LF", "RF", "LR", "RR")))
    weight = truck.target_payload_t * 9.81
    seg = states.segment(total, total / 3, None, speed, empty, weight, 100.0)
    starts = np.array([0, 400, 1100, 1500, 2600])
    ends = np.r_[starts[1:], n]
    loading = np.array([False, True, True, False, True])
    codes, length = states.labels(seg, starts, ends, loading)
    assert set(codes.tolist()) > {states.LOADING, states.TRAVEL_LOADED}
    for i, (a, b) in enumerate(zip(starts, ends, strict=True)):
        alone, own = states.labels(seg, starts[i : i + 1], ends[i : i + 1], loading[i : i + 1])
        assert_array_equal(codes[a:b], alone)
        assert length[i] == own[0]


@pytest.mark.parametrize("speed", [True, False], ids=["speed", "no-speed"])
def test_where_chunks_are_cut_changes_no_byte(tmp_path, monkeypatch, speed):
    # Small chunks close about one cycle a scan, large ones many; a log with gaps and
    # missing samples exercises the blank values.
    log = tmp_path / "mixed.csv"
    faults = ["gap", "missing-sample", "non-positive"]
    synth.write(log, 6, 17, scenario="mixed", speed=speed, faults=faults)
    truck, texts = load_truck(), set()
    for rows in (41, 977, 1 << 16):
        monkeypatch.setattr(readers, "BATCH_ROWS", rows)
        out = tmp_path / f"out{rows}"
        result = analyze_log(str(log), out, truck, Options(), ReadOptions(), "none")
        assert not result.failed
        texts.add((out / "mixed.cycles.csv").read_text())
    assert len(texts) == 1
