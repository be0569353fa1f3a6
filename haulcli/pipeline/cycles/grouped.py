"""Per-cycle reductions of values given second by second: counts, sums, means, extremes,
medians and modes of many back-to-back cycles at once, each cycle's result the same, to
the last bit, as it would be computed over that cycle alone.
"""

from __future__ import annotations

import numpy as np


class CycleSpans:
    """Seconds grouped by cycle: ``ids`` (ascending) gives each second's cycle, of ``k``;
    ``sizes`` the seconds of each, ``first`` and ``last`` where each begins and ends.
    Per cycle counts, sums, means, extremes and modes of values given second by second
    (one channel: seconds; several: rows × seconds, results cycles × rows)."""

    def __init__(self, ids: np.ndarray, k: int, sizes: np.ndarray | None = None):
        self.ids, self.k = ids, k
        self.sizes = np.bincount(ids, minlength=k) if sizes is None else sizes
        self.first = np.cumsum(self.sizes) - self.sizes
        self.last = self.first + self.sizes - 1

    @classmethod
    def spans(cls, lengths: np.ndarray) -> CycleSpans:
        """Cycles of ``lengths`` seconds each, one after another."""
        return cls(np.repeat(np.arange(len(lengths)), lengths), len(lengths), lengths)

    def subset(self, at: np.ndarray) -> CycleSpans:
        """The seconds ``at`` (indices, ascending)."""
        return CycleSpans(pick(self.ids, at), self.k)

    def none(self, fill=False) -> np.ndarray:
        return np.full(self.k, fill)

    def count(self, mask: np.ndarray, kinds: int | None = None) -> np.ndarray:
        """The seconds of each cycle where ``mask`` holds; or, for codes 0..``kinds``−1,
        the seconds of each code (cycles × kinds)."""
        if kinds is None:
            return self._count(mask)
        counts = np.bincount(self.ids * kinds + mask, minlength=self.k * kinds)
        return counts.reshape(self.k, kinds)

    def expand(self, values: np.ndarray) -> np.ndarray:
        """Per-cycle ``values`` (cycles, or cycles × rows) repeated over each cycle's
        seconds (seconds, or rows × seconds)."""
        return np.repeat(values.T, self.sizes, axis=-1)

    def _count(self, mask: np.ndarray) -> np.ndarray:
        """The seconds of each cycle where ``mask`` (one row) holds."""
        out = np.zeros(self.k, dtype=np.int64)
        some = self.sizes > 0
        if some.any():
            out[some] = np.add.reduceat(mask, self.first[some], dtype=np.int64)
        return out

    def _sums(self, values: np.ndarray, mask=None) -> tuple[np.ndarray, np.ndarray]:
        """Per cycle and row of ``values`` (rows × seconds), the sum and the count of the
        finite values (where ``mask``, of the same shape, holds). The seconds are added one
        after another, as a sum down the first axis of one cycle's (seconds × rows) values
        adds them, so a cycle's sum is the same whichever cycles are summed with it."""
        total = np.empty((self.k, len(values)))
        count = np.empty((self.k, len(values)), dtype=np.int64)
        finite = np.isfinite(values)
        if mask is not None:
            finite &= mask
        for i, row in enumerate(values):
            if finite[i].all():
                total[:, i] = np.bincount(self.ids, row, minlength=self.k)
                count[:, i] = self.sizes
            else:
                total[:, i] = np.bincount(self.ids, np.where(finite[i], row, 0.0), self.k)
                count[:, i] = self._count(finite[i])
        return total, count

    def sum(self, values: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """Per cycle, the sum of each row of ``values`` where ``mask`` (of the same shape)
        holds, the values there being finite (cycles × rows), added as in :meth:`_sums`."""
        total = np.empty((self.k, len(values)))
        for i, row in enumerate(values):
            total[:, i] = np.bincount(self.ids, np.where(mask[i], row, 0.0), self.k)
        return total

    def mean(self, values: np.ndarray, mask=None) -> np.ndarray:
        """Per cycle, the mean of each row's finite values (where ``mask`` holds):
        cycles × rows; NaN where there are none."""
        total, count = self._sums(values, mask)
        with np.errstate(invalid="ignore", divide="ignore"):
            return total / count

    def count_flags(self, flags: np.ndarray) -> np.ndarray:
        """Per cycle, the seconds each row of ``flags`` (rows × seconds, 0 or 1; NaN counts
        as 0) is set (cycles × rows)."""
        out = np.zeros((self.k, len(flags)), dtype=np.int64)
        some = self.sizes > 0
        if some.any():
            if np.isnan(flags).any():
                flags = np.where(np.isnan(flags), 0.0, flags)
            # Whole numbers: their sum is exact in any order.
            out[some] = np.add.reduceat(flags, self.first[some], axis=-1).T
        return out

    def pairwise_mean(self, values: np.ndarray) -> np.ndarray:
        """Per cycle, the mean of the finite values of one column, added as numpy adds a
        one-dimensional array (pairwise); NaN without any."""
        finite = np.isfinite(values)
        # A zero ahead of each cycle's values starts each cycle's sum afresh, so it is the
        # sum of the cycle's values alone.
        padded = np.insert(np.where(finite, values, 0.0), self.first, 0.0)
        total = np.add.reduceat(padded, self.first + np.arange(self.k))
        with np.errstate(invalid="ignore", divide="ignore"):
            return total / np.bincount(self.ids[finite], minlength=self.k)

    def reduce(self, function, values: np.ndarray) -> np.ndarray:
        """``function`` (a ufunc such as ``np.fmax``) over each cycle's values (of each
        row of ``values``: cycles × rows); NaN for a cycle without any."""
        out = np.full((self.k, *values.shape[:-1]), np.nan)
        some = self.sizes > 0
        if some.any():
            out[some] = function.reduceat(values, self.first[some], axis=-1).T
        return out

    def first_largest(self, values: np.ndarray) -> np.ndarray:
        """Per cycle, the row of its first largest value (finite values, one column); −1
        for a cycle without rows."""
        if not len(values):
            return self.none(-1)
        hits = np.flatnonzero(values == self.expand(self.reduce(np.maximum, values)))
        found = np.searchsorted(self.ids[hits], np.arange(self.k))
        return np.where(self.sizes > 0, hits[np.minimum(found, len(hits) - 1)], -1)

    def at(self, values: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``values`` at one row per cycle (NaN where the row is −1)."""
        return np.where(rows >= 0, values[rows], np.nan) if len(values) else self.none(np.nan)

    def mode(self, values: np.ndarray) -> np.ndarray:
        """Per cycle, the most frequent finite value (the smallest of those as frequent);
        NaN without any."""
        out = self.none(np.nan)
        finite = np.isfinite(values)
        values, ids = values[finite], self.ids[finite]
        if not len(values):
            return out
        # Runs of one value; each cycle's runs sorted by value and those of one value
        # merged; the first of the most frequent.
        first = np.flatnonzero(np.r_[True, (ids[1:] != ids[:-1]) | (values[1:] != values[:-1])])
        size = np.diff(np.r_[first, len(values)])
        order = np.lexsort((values[first], ids[first]))
        values, ids, size = values[first][order], ids[first][order], size[order]
        first = np.flatnonzero(np.r_[True, (ids[1:] != ids[:-1]) | (values[1:] != values[:-1])])
        merged = CycleSpans(ids[first], self.k)
        best = merged.first_largest(np.add.reduceat(size, first))
        some = best >= 0
        out[some] = values[first][best[some]]
        return out


def _middle(ordered: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """The medians of sorted values (.. × cycles × slots: a cycle's ``sizes`` values, then
    +inf), as numpy's median takes them: .. × cycles."""
    at = np.arange(len(sizes))
    low, high = ordered[..., at, (sizes - 1) // 2], ordered[..., at, sizes // 2]
    return np.where(sizes % 2 == 1, high, (low + high) / 2)


def _medians(values: np.ndarray, cycles: CycleSpans) -> tuple[np.ndarray, np.ndarray]:
    """Per cycle, the median of each row of ``values`` (rows × seconds) over the cycle's
    seconds and the median of the distances from it (cycles × rows each); NaN for a
    cycle without seconds."""
    width, sizes = len(values), cycles.sizes
    median = np.full((cycles.k, width), np.nan)
    spread = np.full((cycles.k, width), np.nan)
    some = sizes > 0
    if not some.any():
        return median, spread
    # Each cycle's values go in a row of a block, +inf after them, and the rows are
    # sorted. One block holds all cycles unless that would more than double the values;
    # then cycles of about the same size (within a factor of two) share one.
    scale = np.zeros(cycles.k, dtype=np.int64)
    if some.sum() * sizes.max() > 2 * sizes.sum():
        scale[some] = np.log2(sizes[some]).astype(np.int64)
    place = np.arange(len(cycles.ids)) - cycles.first[cycles.ids]
    for size in np.unique(scale[some]):
        chosen = some & (scale == size)
        ids, where, picked = cycles.ids, place, values
        if not chosen[some].all():
            mine = np.flatnonzero(chosen[ids])
            ids, where, picked = pick(ids, mine), pick(where, mine), pick(values, mine)
        group = np.flatnonzero(chosen)
        length = int(sizes[group].max())
        slot = (np.cumsum(chosen) - 1)[ids] * length + where
        block: np.ndarray = np.full((width, len(group) * length), np.inf)
        for i in range(width):
            block[i][slot] = picked[i]
        block = block.reshape(width, len(group), length)
        block.sort(axis=-1)
        middle = _middle(block, sizes[group])
        block = np.abs(block - middle[..., None])  # +inf stays last
        block.sort(axis=-1)
        median[group], spread[group] = middle.T, _middle(block, sizes[group]).T
    return median, spread


def spreads(pressure: np.ndarray, cycles: CycleSpans, eligible: np.ndarray) -> np.ndarray:
    """Per cycle that is ``eligible``, the standard deviation of each row of the
    second-to-second changes of ``pressure`` (rows × seconds, grouped as ``cycles``),
    leaving out the changes further than six median deviations from the median
    (potholes); NaN for the other cycles (cycles × rows)."""
    ids = cycles.ids
    change = np.diff(pressure, axis=1)
    keep = (ids[1:] == ids[:-1]) & eligible[ids[1:]] & all_finite(change)
    keep = np.flatnonzero(keep)
    change, cycles = pick(change, keep), CycleSpans(pick(ids[1:], keep), cycles.k)
    median, deviation = _medians(change, cycles)
    kept = np.abs(change - cycles.expand(median)) <= 6 * cycles.expand(deviation)
    count = np.stack([cycles.count(row) for row in kept], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = cycles.sum(change, kept) / count
        square = (change - cycles.expand(mean)) ** 2
        if not np.isfinite(square[kept]).all():
            return np.sqrt(cycles.mean(square, kept))
        return np.sqrt(cycles.sum(square, kept) / count)


def pick(values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The seconds ``at`` (indices) of ``values`` (seconds, or rows × seconds)."""
    return np.take(values, at, axis=-1)


def all_finite(values: np.ndarray) -> np.ndarray:
    """The seconds where every row of ``values`` (rows × seconds) is finite."""
    out = np.isfinite(values[0])
    for row in values[1:]:
        out &= np.isfinite(row)
    return out


def stat(function, values) -> float | None:
    """``function`` over the finite values, or None without any."""
    if values is None:
        return None
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(function(values)) if len(values) else None


def finite(values: np.ndarray) -> np.ndarray:
    """``values`` with NaN where they are not finite (blank in the cycle rows)."""
    return np.where(np.isfinite(values), values, np.nan)
