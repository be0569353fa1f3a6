"""The shortcuts the per-second pipeline takes on the usual data give what the general
path gives, to the bit: the summary's extremes where every sample is finite, the haul
cycles' next loading start found by a search, the fatigue count's samples where every
series is finite."""

from __future__ import annotations

import numpy as np
from helpers import cases
from hypothesis import given, settings
from hypothesis import strategies as st

from haulcli.pipeline.cycles.states import STEP_LAG, Segments
from haulcli.pipeline.cycles.tracker import Flags, next_start
from haulcli.pipeline.fatigue import _counted
from haulcli.pipeline.summary import Extremes


def _first_extreme(chunks, largest):
    """The reference: the first finite sample of the largest (smallest) value over the
    chunks, and its time; None where no sample is finite."""
    best = at = None
    for values, seconds in chunks:
        for v, s in zip(values.tolist(), seconds.tolist(), strict=True):
            if not np.isfinite(v):
                continue
            if best is None or (v > best if largest else v < best):
                best, at = v, s
    return best, at


@st.composite
def chunk_values(draw):
    """Chunks of values of a few kinds: all finite (with repeats, so the first of equal
    extremes matters), some NaN, some infinite, all NaN."""
    chunks = []
    start = 0.0
    for _ in range(draw(st.integers(1, 4))):
        size = draw(st.integers(1, 30))
        rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
        values = np.round(rng.normal(0, draw(st.sampled_from([0.5, 3.0, 1e4])), size), 1)
        kind = draw(st.sampled_from(["finite", "nan", "inf", "all-nan"]))
        if kind == "nan":
            values[rng.random(size) < 0.3] = np.nan
        elif kind == "inf":
            values[rng.integers(0, size)] = draw(st.sampled_from([np.inf, -np.inf]))
        elif kind == "all-nan":
            values[:] = np.nan
        chunks.append((values, start + np.arange(size, dtype=float)))
        start += size
    return chunks


@settings(max_examples=cases(20), deadline=None)
@given(chunk_values())
def test_the_extremes_are_the_first_finite_extreme_of_the_log(chunks):
    extremes = Extremes()
    for values, seconds in chunks:
        for name, _, largest in extremes.table:
            extremes._extreme(name, values, seconds, largest)
    for name, _, largest in extremes.table:
        best, at = _first_extreme(chunks, largest)
        assert extremes.values.get(name) == best
        assert extremes.at.get(name) == at


def _scanned_start(seg, a, reliable, leading):
    """The next loading start as the tracker found it before, scanning the rest of the
    buffer (the reference for :func:`next_start`)."""
    if leading and a < len(seg.empty) and seg.empty[a]:
        emptied = a
    else:
        k = int(np.searchsorted(seg.dump_ends, a, side="right"))
        if k == len(seg.dump_ends):
            return None
        emptied = int(seg.dump_ends[k])
    loaded = np.flatnonzero(seg.loaded[emptied:reliable])
    if not len(loaded):
        return None
    full = emptied + int(loaded[0])
    empty = np.flatnonzero(seg.empty[emptied:full])
    left = emptied + (int(empty[-1]) + 1 if len(empty) else 0)
    j = int(np.searchsorted(seg.passes, emptied, side="left"))
    if j < len(seg.passes) and seg.passes[j] <= left + STEP_LAG:
        return int(seg.passes[j])
    return left


@settings(max_examples=cases(20), deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 400), st.booleans())
def test_the_next_loading_start_is_the_one_a_scan_finds(seed, size, leading):
    rng = np.random.default_rng(seed)
    level = rng.integers(0, 3, size)  # 0 empty, 1 between, 2 loaded, in runs
    level = np.repeat(level, rng.integers(1, 30, size))[:size]
    empty, loaded = level == 0, level == 2
    passes = np.flatnonzero(rng.random(size) < 0.05)
    dump_ends = np.flatnonzero(np.diff(np.r_[False, empty].astype(np.int8)) > 0)
    nothing = np.zeros(size, bool)
    seg = Segments(level, nothing, nothing, empty, loaded, nothing, passes, dump_ends)
    flags = Flags(seg)
    for a in range(0, size, 7):
        for reliable in (size, max(size - 50, 0), a + 1):
            expected = _scanned_start(seg, a, reliable, leading)
            assert next_start(seg, a, reliable, leading, flags) == expected
            assert next_start(seg, a, reliable, leading) == expected


@settings(max_examples=cases(20), deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.integers(1, 3))
def test_every_series_finite_counts_as_the_general_path(seed, seconds, rate):
    """The fatigue count's samples where every series is finite are those of the general
    path (a sample of each second, or a faster log's several, or a second without one)."""
    rng = np.random.default_rng(seed)
    own = np.sort(rng.integers(0, seconds, seconds * rate))
    if rate == 1:
        own = np.arange(seconds)
    groups = np.sort(rng.integers(0, 4, seconds)) * 6 + rng.integers(0, 6, seconds)
    sample_groups = groups[own]
    run = np.cumsum(np.r_[True, sample_groups[1:] != sample_groups[:-1]]) - 1
    values = rng.normal(1000.0, 300.0, (6, len(own)))
    k = 4 * 6
    fast = _counted(values, own, groups, run, int(run[-1]) + 1, k)
    general = _counted(values, own, groups, run, int(run[-1]) + 1, k, every=False)
    for a, b in zip(fast, general, strict=True):
        assert a.shape == b.shape and a.dtype == b.dtype
        assert np.array_equal(a, b)


def test_a_finished_command_leaves_its_objects_to_the_process_exit():
    """Once the command has finished, the collector does not go over the loaded modules'
    objects once more as the process ends (they are frozen); a thread other than the
    main one changes nothing."""
    import gc
    import threading

    from haulcli.cli import _guard

    assert gc.get_freeze_count() == 0
    worker = threading.Thread(target=_guard.finished, args=(0,))
    worker.start()
    worker.join()
    assert gc.get_freeze_count() == 0
    try:
        _guard.finished(0)
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
