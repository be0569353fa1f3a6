"""The compiled rainflow count (haulcli.models.rainflow_kernel) against fatpack, the
reference: the same full cycles in the same order and the same residue, on series of
many kinds cut into segments; the rainflow matrices it adds to equal numpy's to the
bit; its disk cache where numba is told to keep it, and a function numba cannot cache
still compiled."""

from __future__ import annotations

import os
import subprocess
import sys

import fatpack
import numpy as np
import pytest
from helpers import cases
from hypothesis import given, settings
from hypothesis import strategies as st

from haulcli.models import fatigue, rainflow_kernel
from haulcli.pipeline import fatigue as tally
from haulcli.profiles import load_truck

pytestmark = pytest.mark.skipif(not rainflow_kernel.available(), reason="numba not installed")


def _fatpack(part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """fatpack's full cycles (from, to) and residue of one series, on its reversals."""
    rev = fatigue.reversals(part)
    if len(rev) < 2:
        return np.empty((0, 2)), rev
    full, residue = fatpack.find_rainflow_cycles(rev)
    return np.asarray(full, float).reshape(-1, 2), np.asarray(residue, float)


@st.composite
def series(draw) -> np.ndarray:
    """A load series of one of several kinds and scales: whole steps (plateaus and equal
    ranges), a random walk to 0.1 kN, white noise, a ramp, a constant."""
    size = draw(st.integers(1, 300))
    seed = draw(st.integers(0, 2**32 - 1))
    kind = draw(st.sampled_from(["steps", "walk", "noise", "ramp", "constant"]))
    scale = draw(st.sampled_from([1e-3, 1.0, 250.0, 4e4]))
    rng = np.random.default_rng(seed)
    if kind == "steps":
        y = rng.integers(-6, 7, size).astype(float)
    elif kind == "walk":
        y = np.round(np.cumsum(rng.normal(0, 3, size)), 1)
    elif kind == "noise":
        y = rng.normal(0, 1, size)
    elif kind == "ramp":
        y = np.arange(size, dtype=float) * (1 if seed % 2 else -1)
    else:
        y = np.full(size, 7.0)
    return 1000.0 + y * scale


@settings(max_examples=cases(20), deadline=None)
@given(st.lists(series(), min_size=1, max_size=6), st.integers(1, 5))
def test_each_segment_is_fatpacks_count_exactly(parts, spacing):
    values = np.concatenate(parts)
    segments = np.repeat(np.arange(len(parts)) * spacing, [len(p) for p in parts])
    pairs, pair_seg, residue, residue_seg = rainflow_kernel.segment_cycles(values, segments)
    assert pair_seg.dtype == segments.dtype and residue_seg.dtype == segments.dtype
    for i, part in enumerate(parts):
        full, rest = _fatpack(part)
        assert np.array_equal(pairs[pair_seg == i * spacing], full)  # in fatpack's order
        assert np.array_equal(residue[residue_seg == i * spacing], rest)
    # One segment after another, each with its own residue.
    assert np.all(np.diff(pair_seg) >= 0) and np.all(np.diff(residue_seg) >= 0)


def test_a_long_noisy_series_is_fatpacks_count():
    rng = np.random.default_rng(34)
    y = 2000 + np.cumsum(rng.normal(0, 30, 200_000)) * 0.2 + rng.normal(0, 50, 200_000)
    pairs, _, residue, _ = rainflow_kernel.segment_cycles(y, np.zeros(len(y), np.int64))
    full, rest = _fatpack(y)
    assert len(full) > 50_000
    assert np.array_equal(pairs, full)
    assert np.array_equal(residue, rest)


def test_the_astm_example_and_the_empty_series():
    pairs, _, residue, _ = rainflow_kernel.segment_cycles(
        np.array([-2, 1, -3, 5, -1, 3, -4, 4, -2], float), np.zeros(9, int)
    )
    # ASTM E1049-85 §5.4.4: one full cycle of 4, the rest half cycles of the residue.
    assert pairs.tolist() == [[-1.0, 3.0]]
    assert residue.tolist() == [-2.0, 1.0, -3.0, 5.0, -4.0, 4.0, -2.0]
    empty = rainflow_kernel.segment_cycles(np.empty(0), np.empty(0, int))
    assert [len(a) for a in empty] == [0, 0, 0, 0]


def test_the_vectorised_count_is_the_compileds(monkeypatch):
    """Without numba the segments are counted by the vectorised rule: the same cycles."""
    rng = np.random.default_rng(5)
    y = np.round(rng.normal(0, 40, 30_000), 0)
    seg = np.repeat(np.arange(300), 100)
    compiled = tally.segment_cycles(y, seg)
    monkeypatch.setattr(rainflow_kernel, "available", lambda: False)
    vectorised = tally.segment_cycles(y, seg)

    def rows(pairs, segs):
        lo, hi = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
        return sorted(zip(segs.tolist(), lo.tolist(), hi.tolist(), strict=True))

    assert rows(compiled[0], compiled[1]) == rows(vectorised[0], vectorised[1])
    assert np.array_equal(compiled[2], vectorised[2])
    assert np.array_equal(compiled[3], vectorised[3])


def test_the_rainflow_matrix_cells_are_numpys_to_the_bit(monkeypatch):
    rng = np.random.default_rng(9)
    n = 20_000
    series_ = rng.integers(0, 6, n)
    cycle = np.sort(rng.integers(0, 40, n))
    ranges = rng.gamma(2.0, 300.0, n)
    means = rng.normal(1500.0, 900.0, n)
    weight = rng.choice([0.5, 1.0], n)
    made = []
    for compiled in (True, False):
        monkeypatch.setattr(rainflow_kernel, "available", lambda c=compiled: c)
        t = tally.RainflowMatrix(load_truck().fatigue)
        half = n // 2  # two calls: the second adds to cells the first grew
        t.bin(series_[:half], ranges[:half], means[:half], weight[:half], cycle[:half])
        t.bin(series_[half:], ranges[half:], means[half:], weight[half:], cycle[half:])
        made.append((t._cells.copy(), t._mean_low))
    (a, low_a), (b, low_b) = made
    assert low_a == low_b and a.shape == b.shape
    assert a.tobytes() == b.tobytes()
    assert a[..., 0].sum() == pytest.approx(weight.sum())


def test_the_compiled_code_is_cached_where_numba_is_told(tmp_path):
    code = (
        "import numpy as np\n"
        "from haulcli.models import rainflow_kernel\n"
        "print(len(rainflow_kernel.segment_cycles(np.array([0., 2., 1., 3., 0.]),"
        " np.zeros(5, int))[0]))"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "1"
    assert list(tmp_path.rglob("*.nbi")), "no cache index written"


def test_a_function_numba_cannot_cache_is_compiled_all_the_same():
    space: dict = {}
    exec("def twice(x):\n    return 2 * x\n", space)  # no source file: no cache place
    compiled = rainflow_kernel._compile(space["twice"])
    assert compiled(21) == 42


def test_a_numba_that_cannot_compile_leaves_the_count_to_numpy(monkeypatch):
    def broken(function, cache=True):
        def call(*args):
            raise RuntimeError("no LLVM here")

        return call

    rainflow_kernel._kernels.cache_clear()
    monkeypatch.setattr(rainflow_kernel, "_compile", broken)
    try:
        assert not rainflow_kernel.available()
        y = np.array([0.0, 5.0, 1.0, 4.0, 2.0, 6.0])
        pairs, _, residue, _ = tally.segment_cycles(y, np.zeros(len(y), np.int64))
        full, rest = _fatpack(y)
        assert sorted(map(tuple, pairs.tolist())) == sorted(map(tuple, full.tolist()))
        assert np.array_equal(residue, rest)
    finally:
        monkeypatch.undo()
        rainflow_kernel._kernels.cache_clear()
    assert rainflow_kernel.available()
