"""What the road costs the truck: rainflow cycles and fatigue damage of each strut and of
the frame, per haul cycle, per state of a cycle and over the log (issue 22).

The load series are :func:`haulcli.models.fatigue.load_series`'s: the strut forces LF,
RF, LR, RR and the frame's rack and pitch, in kN, one value a kept second (NaN where a
sample is invalid; NaN samples are skipped, as :class:`~haulcli.models.fatigue.
RainflowCounter` skips them). Each is counted three ways, each on its own:

- over the whole log (the summary, ``<stem>.rainflow.parquet``);
- over each haul cycle (the cycles file's ``damage_<series>`` and
  ``eq_range_<series>_kn``, the cycle rows of ``<stem>.damage.parquet``);
- over each state of each haul cycle: the seconds of that state in that cycle, one after
  another (a stop between two stretches of travel does not cut the travel's series).

One pass counts them all. A *run* is a stretch of seconds of one cycle in one state.
Counting a sequence cut into parts gives every part's own full cycles, and the full
cycles of the parts' residues joined in order, counted again (the residues' own half
cycles are then the whole's): so each run is counted once, its residue kept, and the
state's, the cycle's and the log's counts are made from the runs' full cycles and their
residues (:func:`segment_cycles`, counted with the run ids as segments). Their cycles
are those of :class:`~haulcli.models.fatigue.RainflowCounter` fed each series at once
(tests/test_fatigue_outputs.py counts the per-second table's series directly).

The counting itself is done for all the runs at once (:func:`segment_cycles`): by the
compiled loop of :mod:`haulcli.models.rainflow_kernel` (fatpack's four-point stack,
fatpack's cycles in fatpack's order), or, where numba is not installed, vectorised in
numpy: the reversals of every run at once, then the four-point rule applied to the
whole sequence at once, pass after pass (a range no larger than either of its
neighbours is a full cycle, whenever it is taken out, and taking it out only widens its
neighbours' ranges), and :func:`fatpack.find_rainflow_cycles` for the few runs still
holding one after :data:`PASSES` passes. A run's cycles are fatpack's, in an order that
depends only on the run; a cycle is counted whole, when the state stream shows its
number has moved on, so nothing depends on where the chunks are cut, and the memory held
is one cycle's seconds (and the seconds whose state is not yet known).

Damage (Miner's sum on the truck profile's S-N curve, :class:`~haulcli.models.fatigue.
SNCurve`) and the moment ``Σ n S^m`` are summed per cycle, state and log; the
equivalent range is ``S_eq = (Σ n S^m / N_eq)^(1/m)`` with ``N_eq`` the seconds counted
(the seconds with a valid sample of the series): the range which, once a second, does
the same damage, whatever the curve's ``S_ref`` and ``N_ref``. Distance is the ground
speed integrated (``v / 3.6 · Δt``, nothing across a gap longer than ``max_gap``).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from haulcli.contract import (
    CYCLE_STATES,
    FatigueCurve,
    FatigueSeries,
    FatigueSummary,
    time_type,
)
from haulcli.models.fatigue import SERIES, SNCurve, load_series

#: Bin widths of ``<stem>.rainflow.parquet``: the range and the mean of a cycle. [kN]
RANGE_BIN_KN = 100.0
MEAN_BIN_KN = 500.0
#: Passes of the vectorised four-point rule before fatpack counts what is left.
PASSES = 48
#: What a per-cycle and per-state row is summed over: the states, then the whole cycle.
_STATES = len(CYCLE_STATES)
#: Fields of a count, in the order the tally keeps them.
_FIELDS = ("seconds", "cycles", "largest_range_kn", "damage", "moment")


# -- counting runs at once ------------------------------------------------------------------


def segment_reversals(values, segments) -> tuple[np.ndarray, np.ndarray]:
    """The reversals of every segment of a sequence at once.

    Parameters
    ----------
    values : ndarray
        Finite samples. [kN]
    segments : ndarray of int
        Each sample's segment, non-decreasing: a segment is a run of samples counted on
        its own.

    Returns
    -------
    (values, segments)
        Each segment's reversals as :func:`haulcli.models.fatigue.reversals` gives them
        (its first sample, every peak and valley, a flat top once, its last sample; one
        value for a constant segment), one segment after another, and their segments.
    """
    y = np.asarray(values, dtype=float)
    seg = np.asarray(segments)
    n = len(y)
    if not n:
        return y.copy(), seg.copy()
    new = np.ones(n, bool)
    new[1:] = seg[1:] != seg[:-1]
    keep = new.copy()
    keep[1:] |= y[1:] != y[:-1]  # a flat stretch as one value
    if not keep.all():
        y, seg, new = y[keep], seg[keep], new[keep]
        n = len(y)
    end = np.ones(n, bool)
    end[:-1] = new[1:]
    rising = np.diff(y) > 0
    turn = np.zeros(n, bool)
    # Inside a segment no step is zero: a turn is a change of direction (across a
    # segment's edge the first and last samples are taken anyway).
    turn[1:-1] = rising[:-1] != rising[1:]
    chosen = new | end | turn
    return y[chosen], seg[chosen]


def segment_cycles(values, segments, passes: int = PASSES):
    """Rainflow counting (ASTM E1049-85, fatpack's four-point rule) of every segment of a
    sequence on its own, at once.

    Each segment's full cycles and residue are those of
    ``RainflowCounter().update(segment)`` (:class:`~haulcli.models.fatigue.
    RainflowCounter`); the full cycles come in an order that depends only on the segment:
    fatpack's own, by :func:`haulcli.models.rainflow_kernel.segment_cycles`, where numba
    is installed; else as the vectorised passes below take them out (``passes`` is theirs).

    A pass takes out every full cycle the four-point rule finds. While that is much of
    the sequence, the pass is made on all of it; then the reversals left go on a linked
    list (:func:`_linked_passes`), where a pass looks only where a link changed, so it
    costs what it takes out, not the length of the sequence.

    Parameters
    ----------
    values : ndarray
        Finite samples (or reversals). [kN]
    segments : ndarray of int
        Each sample's segment, non-decreasing.
    passes : int
        Passes of the vectorised rule before fatpack counts the segments still holding a
        cycle.

    Returns
    -------
    (pairs, pair_segments, residue, residue_segments)
        The full cycles as (from, to) rows (``(k, 2)``) and their segments; every
        segment's residue (its reversals left, in order), one after another, and their
        segments.
    """
    from haulcli.models import rainflow_kernel

    if rainflow_kernel.available():
        return rainflow_kernel.segment_cycles(values, segments)
    r, seg = segment_reversals(values, segments)
    pairs, pair_seg = [], []
    done, look = 0, None
    # While a pass takes out much of the sequence, it is done on the whole of it, which
    # is then closed up; once a pass takes out little, the rest go on a linked list.
    while done < passes and len(r) >= 4:
        index = np.flatnonzero(_candidate_mask(r, seg))
        if not len(index):
            break
        pick = index[_every_other(index[1:] != index[:-1] + 1)]
        pairs.append(np.column_stack([r[pick], r[pick + 1]]))
        pair_seg.append(seg[pick])
        drop = np.zeros(len(r), bool)
        drop[pick] = drop[pick + 1] = True
        r, seg = r[~drop], seg[~drop]
        done += 1
        if 16 * len(pick) < len(r):
            # Where links changed: before each run of cycles taken out side by side
            # (in the closed-up sequence), and after it.
            opens = np.r_[True, pick[1:] != pick[:-1] + 2]
            joint = pick[opens] - 1 - 2 * np.flatnonzero(opens)
            look = np.concatenate([joint - 1, joint, joint + 1])
            break
    stuck = done == passes and len(r) >= 4
    if look is not None and done < passes:
        r, seg, stuck = _linked_passes(r, seg, look, passes - done, pairs, pair_seg)
    left = seg[np.flatnonzero(_candidate_mask(r, seg))] if stuck else seg[:0]
    if len(left):  # segments still holding a cycle after the passes: fatpack's loop
        import fatpack

        stuck_at = np.isin(seg, left)
        rest_r, rest_s = [r[~stuck_at]], [seg[~stuck_at]]
        for one in np.unique(left):
            full, residue = fatpack.find_rainflow_cycles(r[seg == one])
            full = np.asarray(full, dtype=float).reshape(-1, 2)
            pairs.append(full)
            pair_seg.append(np.full(len(full), one, dtype=seg.dtype))
            rest_r.append(np.asarray(residue, dtype=float))
            rest_s.append(np.full(len(residue), one, dtype=seg.dtype))
        r, seg = np.concatenate(rest_r), np.concatenate(rest_s)
        order = np.argsort(seg, kind="stable")  # each segment's residue in its order
        r, seg = r[order], seg[order]
    kind = np.asarray(segments).dtype
    all_pairs = np.concatenate(pairs) if pairs else np.empty((0, 2))
    all_seg = np.concatenate(pair_seg) if pair_seg else np.empty(0, kind)
    return all_pairs, all_seg, r, seg


def _every_other(apart: np.ndarray) -> np.ndarray:
    """Of candidates one after another (``apart``: whether each after the first is not
    next to the one before it), every other from the first of each run: side by side
    they are equal ranges, the same cycle taken either way."""
    first = np.r_[True, apart]
    place = np.arange(len(first))
    lead = place[first][np.cumsum(first) - 1]
    return (place - lead) % 2 == 0


def _linked_passes(r, seg, look, passes: int, pairs: list, pair_seg: list):
    """The four-point rule's passes on a linked list of the reversals ``r`` (each one's
    previous and next still standing), looking only at ``look`` (where a full cycle may
    begin) and then where a link changed: a range that met no new neighbour cannot have
    become a full cycle, so a pass costs what it takes out. Full cycles and their
    segments are appended to ``pairs`` and ``pair_seg``; returns the reversals left,
    their segments, and whether a cycle may be left after ``passes`` passes."""
    n = len(r)
    # Node i + 1 is reversal i; nodes 0 and n + 1 stand before and after, in segments of
    # their own, so no four points across them are ever one segment.
    y = np.r_[0.0, r, 0.0]
    s = np.r_[np.int64(-1), seg.astype(np.int64), np.int64(-2)]
    nxt = np.r_[np.arange(1, n + 2), n + 1]
    prv = np.r_[0, np.arange(n + 1)]
    standing = np.ones(n + 2, bool)
    look = np.asarray(look, np.int64) + 1
    stuck = True
    for _ in range(passes):
        look = np.sort(look)
        look = look[np.r_[True, look[1:] != look[:-1]] & (look >= 1) & (look <= n)]
        before, after = prv[look], nxt[look]
        beyond = nxt[after]
        width = np.abs(y[after] - y[look])
        found = (
            (s[before] == s[look])
            & (s[look] == s[after])
            & (s[after] == s[beyond])
            & (width <= np.abs(y[look] - y[before]))
            & (width <= np.abs(y[beyond] - y[after]))
        )
        begin = look[found]
        if not len(begin):
            stuck = False
            break
        pick = begin[_every_other(nxt[begin[:-1]] != begin[1:])]
        end = nxt[pick]
        pairs.append(np.column_stack([y[pick], y[end]]))
        pair_seg.append(seg[pick - 1])
        standing[pick] = standing[end] = False
        # Cycles taken out one after another close up at once: the node before the
        # first and the one after the last are linked.
        opens = np.r_[True, prv[pick[1:]] != end[:-1]]
        closes = np.r_[opens[1:], True]
        left_of, right_of = prv[pick[opens]], nxt[end[closes]]
        nxt[left_of], prv[right_of] = right_of, left_of
        look = np.concatenate([prv[left_of], left_of, right_of])
    keep = np.flatnonzero(standing[1 : n + 1])
    return r[keep], seg[keep], stuck


def _candidate_mask(r: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Where a full cycle begins by the four-point rule: the range from ``r[j]`` to
    ``r[j + 1]`` at most both its neighbours', all four points in one segment."""
    d = np.abs(np.diff(r))
    same = seg[1:] == seg[:-1]
    mask = np.zeros(len(r) - 1, bool)
    mask[1:-1] = same[:-2] & same[1:-1] & same[2:] & (d[1:-1] <= d[:-2]) & (d[1:-1] <= d[2:])
    return mask


def half_cycles(residue: np.ndarray, segments: np.ndarray):
    """The half cycles of residues (one after another, by segment): each pair of
    successive reversals of one segment, and its segment."""
    same = segments[1:] == segments[:-1]
    pairs = np.column_stack([residue[:-1][same], residue[1:][same]])
    return pairs, segments[:-1][same]


def _ranges(pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Range and mean of (from, to) rows, as :meth:`Cycles.of_pairs` makes them. [kN]"""
    return np.abs(pairs[:, 1] - pairs[:, 0]), 0.5 * (pairs[:, 0] + pairs[:, 1])


# -- the tally -------------------------------------------------------------------------------


class HeldSeconds:
    """The seconds added and the states taken, held until they meet (the states come as
    the haul cycles close): each second's strut forces (or a faster log's samples) and
    distance, matched in order to its state and cycle row; the seconds of the cycle
    still open are kept for the next states.

    Parameters
    ----------
    max_gap : float
        No distance is added across a longer step between seconds. [s]
    """

    def __init__(self, max_gap: float):
        self.max_gap = max_gap
        self._blocks: deque[list] = deque()  # [forces, distance, start] of seconds added
        self._codes = np.empty(0, np.int8)  # states taken, not yet matched to seconds
        self._rows = np.empty(0, np.int64)
        self._open: list[np.ndarray] | None = None  # seconds of the cycle still open
        self._last_s = np.nan
        #: Whether any second had a ground speed (else distances are unknown).
        self.has_speed = False
        #: The most samples a second seen (1: a 1 Hz log; more: counted at its rate).
        self.samples_per_second = 1.0

    def add(self, seconds, forces, speed=None, sample_second=None) -> None:
        """The kept seconds of a chunk: their time [s], strut forces ``(n, 4)`` LF, RF,
        LR, RR [kN] (NaN where invalid) and ground speed [km/h] (None or NaN: unknown).

        A log faster than 1 Hz is counted at its own rate: ``forces`` are then its
        samples ``(m, 4)``, in time order, and ``sample_second`` each sample's second
        (0 to n - 1, non-decreasing); a second takes its state from the haul cycles as
        every sample in it does."""
        seconds = np.asarray(seconds, dtype=float)
        n = len(seconds)
        if not n:
            return
        if sample_second is not None:
            self.samples_per_second = max(self.samples_per_second, len(sample_second) / max(n, 1))
        step = np.diff(np.r_[self._last_s, seconds])
        fresh = np.isfinite(step) & (step > 0) & (step <= self.max_gap)
        v = np.full(n, np.nan) if speed is None else np.asarray(speed, dtype=float)
        known = np.isfinite(v)
        self.has_speed |= bool(known.any())
        km = np.where(fresh & known, np.where(known, v, 0.0) / 3.6, 0.0) * np.where(fresh, step, 0)
        self._last_s = float(seconds[-1])
        at = None if sample_second is None else np.asarray(sample_second, np.int64)
        self._blocks.append([np.asarray(forces, dtype=float), km / 1000.0, 0, at])

    def take(self, codes, rows, final: bool = False):
        """The states and cycle rows of the next seconds added, in order: the seconds of
        the cycles now closed, ``(forces, km, codes, rows, own)`` (``own`` each sample's
        second among them), or None where none closed. ``final``: every cycle closes."""
        if codes is not None and len(codes):
            self._codes = np.concatenate([self._codes, np.asarray(codes, np.int8)])
            self._rows = np.concatenate([self._rows, np.asarray(rows, np.int64)])
        # (forces, km, codes, rows, each sample's second or None) of each stretch
        pieces: list[list[Any]] = [] if self._open is None else [self._open]
        taken = 0
        while self._blocks and taken < len(self._codes):
            block = self._blocks[0]
            forces, km, at, second = block
            k = min(len(km) - at, len(self._codes) - taken)
            codes_k = self._codes[taken : taken + k]
            rows_k = self._rows[taken : taken + k]
            piece: list[Any]
            if second is None:  # a sample a second
                piece = [forces[at : at + k], km[at : at + k], codes_k, rows_k, None]
            else:  # the seconds' samples, each with its second's state and cycle
                lo, hi = np.searchsorted(second, [at, at + k])
                own = second[lo:hi] - at
                piece = [forces[lo:hi], km[at : at + k], codes_k, rows_k, own]
            pieces.append(piece)
            taken += k
            block[2] += k
            if block[2] == len(km):
                self._blocks.popleft()
        self._codes, self._rows = self._codes[taken:], self._rows[taken:]
        if final and (self._blocks or len(self._codes)):
            raise RuntimeError("fatigue seconds left without their haul-cycle state")
        if not pieces:
            return None
        # Each piece's samples as indices of its seconds, made one sequence.
        offset, owns = 0, []
        for piece in pieces:
            own = piece[4]
            owns.append(np.arange(len(piece[1])) + offset if own is None else own + offset)
            offset += len(piece[1])
        forces = np.concatenate([p[0] for p in pieces])
        km, codes, rows = (np.concatenate([p[i] for p in pieces]) for i in (1, 2, 3))
        own = np.concatenate(owns)
        if not len(rows):
            self._open = None
            return None
        close = len(rows) if final else int(np.searchsorted(rows, rows[-1], side="left"))
        cut = int(np.searchsorted(own, close))  # the samples of those seconds
        closed = (forces[:cut], km[:close], codes[:close], rows[:close], own[:cut])
        self._open = [forces[cut:], km[close:], codes[close:], rows[close:], own[cut:] - close]
        if final:
            self._open = None
        return closed if close else None


class ClosedCycles:
    """The count of haul cycles just closed (whole, one after another) of every series:
    per state of each cycle, per cycle, and what the log's count and its rainflow
    matrices take from them.

    The six series are counted at once: series ``j``'s runs are segments
    ``j · runs + run`` of one sequence (and its groups ``j · k + group``), so each is
    counted as on its own, in the same order, and every sum adds the same terms in the
    same order as a series counted alone.

    Parameters
    ----------
    curve : SNCurve
        The S-N curve.
    forces : ndarray
        The strut forces one a second, or (``own``: each sample's second) the samples
        of a faster log. [kN]
    km, codes, local : ndarray
        Each second's distance [km], state and cycle (from 0, the first of these).
    own : ndarray, optional
        Each sample's second.
    """

    def __init__(self, curve: SNCurve, forces, km, codes, local, own=None):
        self.curve = curve
        if own is None:
            own = np.arange(len(local))
        second_local = np.asarray(local).astype(np.int64)
        self.count = count = int(second_local[-1]) + 1
        second_groups = second_local * _STATES + codes.astype(np.int64)  # (cycle, state)
        self._k = k = count * _STATES
        self.state_seconds = np.bincount(second_groups, minlength=k).reshape(count, _STATES)
        self.state_km = np.bincount(second_groups, km, minlength=k).reshape(count, _STATES)
        self.cycle_km = np.bincount(second_local, km, minlength=count)
        # The samples counted, each with its second's cycle and state.
        local_, groups = second_local[own], second_groups[own]
        change = np.r_[True, groups[1:] != groups[:-1]]
        run = np.cumsum(change) - 1
        self._run_group, self._run_row = groups[change], local_[change]
        n = len(SERIES)
        runs_n = len(self._run_group)
        values = np.stack(list(load_series(forces).values()))  # (series, samples)
        samples, y, segment = _counted(values, own, second_groups, run, runs_n, k)
        samples = samples.reshape(n, count, _STATES)
        self._pairs, pair_seg, residue, residue_seg = segment_cycles(y, segment)
        self._pair_j, self._pair_run = np.divmod(pair_seg, runs_n)
        residue_j, residue_run = np.divmod(residue_seg, runs_n)
        self._own = _Terms.of_pairs(curve, self._pairs, 1.0)  # the runs' own full cycles
        state = self._by_state(residue, residue_j, residue_run)
        full, half = self._by_cycle(residue, residue_j, residue_run)
        self.out = {f: np.zeros((count, _STATES + 1, n)) for f in _FIELDS}
        self.log_full = {f: np.zeros((count, n)) for f in _FIELDS}
        out, log_full = self.out, self.log_full
        out["seconds"][:, :_STATES, :] = np.moveaxis(samples, 0, -1)
        out["seconds"][:, _STATES, :] = samples.sum(axis=2).T
        log_full["seconds"][:] = samples.sum(axis=2).T
        for f in _FIELDS[1:]:
            out[f][:, :_STATES, :] = np.moveaxis(state[f].reshape(n, count, _STATES), 0, -1)
            cycle_full = full[f].reshape(n, count).T
            log_full[f][:] = cycle_full
            if f == "largest_range_kn":
                out[f][:, _STATES, :] = np.maximum(cycle_full, half[f].reshape(n, count).T)
            else:
                out[f][:, _STATES, :] = cycle_full + half[f].reshape(n, count).T

    def _by_state(self, residue, residue_j, residue_run) -> dict:
        """Each state of each cycle: its runs' full cycles, and its runs' residues joined
        (by state, then run) and counted again: their full and half cycles."""
        k, curve = self._k, self.curve
        by_group = residue_j * k + self._run_group[residue_run]
        order = np.argsort(by_group, kind="stable")
        g_pairs, g_seg, g_res, g_res_seg = segment_cycles(residue[order], by_group[order])
        g_half, g_half_seg = half_cycles(g_res, g_res_seg)
        return _sums(
            curve,
            len(SERIES) * k,
            (self._own, self._pair_j * k + self._run_group[self._pair_run]),
            (g_pairs, g_seg, 1.0),
            (g_half, g_half_seg, 0.5),
        )

    def _by_cycle(self, residue, residue_j, residue_run) -> tuple[dict, dict]:
        """Each cycle: every run's full cycles and its runs' residues joined, counted (its
        full cycles' sums and its residue's half cycles')."""
        count, curve, n = self.count, self.curve, len(SERIES)
        by_cycle = residue_j * count + self._run_row[residue_run]
        self._c_pairs, self._c_seg, self.c_res, self.c_res_seg = segment_cycles(residue, by_cycle)
        pair_cycle = self._pair_j * count + self._run_row[self._pair_run]
        self._joins = _Terms.of_pairs(curve, self._c_pairs, 1.0)
        full = _sums(curve, n * count, (self._own, pair_cycle), (self._joins, self._c_seg))
        c_half, c_half_seg = half_cycles(self.c_res, self.c_res_seg)
        half = _sums(curve, n * count, (c_half, c_half_seg, 0.5))
        return full, half

    def matrix_cycles(self) -> tuple:
        """The rainflow matrix's cycles of these: each series' cycles' own and the
        residues' full cycles, as :meth:`RainflowMatrix.bin`'s arguments."""
        c_j, c_cycle = np.divmod(self._c_seg, self.count)
        pair_j = self._pair_j
        by_series = np.argsort(np.r_[pair_j, c_j], kind="stable")
        means = _ranges(np.concatenate([self._pairs, self._c_pairs])[by_series])[1]
        return (
            np.r_[pair_j, c_j][by_series],
            np.r_[self._own.ranges, self._joins.ranges][by_series],
            means,
            1.0,
            np.r_[self._run_row[self._pair_run], c_cycle][by_series],
            np.r_[self._own.power, self._joins.power][by_series],
        )


def _counted(values, own, groups, run, runs, k: int, every: bool | None = None):
    """What :class:`ClosedCycles` counts of its series ``values`` (series × samples;
    ``own`` each sample's second, ``groups`` each second's cycle and state of ``k``,
    ``run`` each sample's run of ``runs``): per series the seconds of each group with a
    valid sample (``N_eq``, whatever the rate), and the finite samples, one series after
    another, with their segments (``series · runs + run``). ``every``: whether every
    sample is finite (None: looked at; False: counted as where one is not)."""
    n = len(values)
    finite = np.isfinite(values)
    if every is None:
        every = bool(finite.all())
    if every:  # the usual case: the same seconds of every series counted
        each = np.zeros(len(groups), bool)
        each[own] = True
        one = np.bincount(groups if each.all() else groups[each], minlength=k)
        segment = np.arange(n, dtype=np.int64)[:, None] * runs + run[None, :]
        return np.broadcast_to(one, (n, k)), values.reshape(-1), segment.reshape(-1)
    valid = np.zeros((n, len(groups)), bool)
    which_series, which_sample = np.nonzero(finite)
    valid[which_series, own[which_sample]] = True
    samples = np.stack([np.bincount(groups[v], minlength=k) for v in valid])
    segment = (which_series * runs + run[which_sample]).astype(np.int64)
    return samples, values[finite], segment


class LogCount:
    """The log's count per series: the closed cycles' own full cycles summed, cycle
    after cycle, and their residues joined one after another and counted on (its full
    cycles, its residue), whose last residue's half cycles are counted at the end.

    Parameters
    ----------
    curve : SNCurve
        The S-N curve.
    """

    def __init__(self, curve: SNCurve):
        self.curve = curve
        n = len(SERIES)
        self._total = {f: np.zeros(n) for f in _FIELDS}  # the log's full cycles so far
        # The log's count of the cycles' residues joined: its full cycles, its residue.
        self._full: list[list[np.ndarray]] = [[] for _ in SERIES]
        self._residue = [np.empty(0) for _ in SERIES]

    def add(self, closed: ClosedCycles) -> None:
        """Closed cycles: their full cycles' sums, and their residues joined on."""
        self._join(closed.c_res, closed.c_res_seg, closed.count)
        for i in range(closed.count):  # in cycle order: the sums do not depend on chunks
            for f in _FIELDS:
                if f == "largest_range_kn":
                    self._total[f] = np.maximum(self._total[f], closed.log_full[f][i])
                else:
                    self._total[f] = self._total[f] + closed.log_full[f][i]

    def _join(self, c_res, c_res_seg, count: int) -> None:
        """The cycles' residues (``c_res``, by series and cycle ``c_res_seg``) joined to
        the log's, counted on."""
        n = len(SERIES)
        c_res_j = c_res_seg // count
        joined = np.concatenate([np.r_[self._residue[j], c_res[c_res_j == j]] for j in range(n)])
        joined_j = np.repeat(
            np.arange(n), [len(self._residue[j]) + int((c_res_j == j).sum()) for j in range(n)]
        )
        l_full, l_seg, l_res, l_res_seg = segment_cycles(joined, joined_j)
        for j in range(n):
            self._full[j].append(l_full[l_seg == j])
            self._residue[j] = l_res[l_res_seg == j]

    def finish(self, matrix: RainflowMatrix) -> dict:
        """The log's count: the cycles' own full cycles (:attr:`_total`), and the full
        cycles of their residues joined and its residue's half cycles (binned into
        ``matrix`` too)."""
        curve = self.curve
        totals = {f: self._total[f].copy() for f in _FIELDS}
        for j in range(len(SERIES)):
            residue = self._residue[j]
            half = np.column_stack([residue[:-1], residue[1:]])
            full = np.concatenate([*self._full[j], np.empty((0, 2))])
            ranges, means = _ranges(np.concatenate([full, half]))
            counts = np.r_[np.ones(len(full)), np.full(len(half), 0.5)]
            # In one order whatever the chunks were (which block met which cycle).
            order = np.lexsort((counts, means, ranges))
            ranges, means, counts = ranges[order], means[order], counts[order]
            one = np.zeros(len(ranges), np.int64)
            matrix.bin(j, ranges, means, counts, one)
            sums = _sums(curve, 1, (_Terms(curve, ranges, counts), one))
            for f in _FIELDS[1:]:
                if f == "largest_range_kn":
                    totals[f][j] = max(totals[f][j], sums[f][0])
                else:
                    totals[f][j] += sums[f][0]
        return totals


class RainflowMatrix:
    """The log's rainflow matrices: per series, the cycles (and their damage) by range
    bin (:data:`RANGE_BIN_KN`) and mean bin (:data:`MEAN_BIN_KN`), dense, grown as
    cycles come.

    Parameters
    ----------
    curve : SNCurve
        The S-N curve the cells' damage is of.
    """

    def __init__(self, curve: SNCurve):
        self.curve = curve
        # The rainflow matrices: (series, range bin, mean bin from _mean_low): [n, D].
        self._cells = np.zeros((len(SERIES), 0, 0, 2))
        self._mean_low = 0

    def bin(self, series, ranges, means, weight, order: np.ndarray, power=None) -> None:
        """Add cycles of ``ranges`` and ``means`` counted ``weight`` each (a number, or
        one a cycle) to the rainflow matrices of ``series`` (a series' index, or one a
        cycle), cycle after cycle (``order``: each cycle's haul cycle, in the order they
        are to be added): each cell adds its haul cycles' sums in their order. ``power``:
        each cycle's damage numerator, if made already (:class:`_Terms`)."""
        if not len(ranges):
            return
        series = np.broadcast_to(np.asarray(series, np.int64), ranges.shape)
        weight = np.broadcast_to(np.asarray(weight, float), ranges.shape)
        ri, mi = _bin(ranges, RANGE_BIN_KN), _bin(means, MEAN_BIN_KN)
        if power is None:
            power = _Terms(self.curve, ranges, weight).power
        damage = power / self.curve.reference_cycles
        self._grow(int(ri.max()) + 1, int(mi.min()), int(mi.max()))
        cells, low = self._cells, self._mean_low
        ranges_n, means_n = cells.shape[1], cells.shape[2]
        from haulcli.models import rainflow_kernel

        if rainflow_kernel.available() and cells.flags.c_contiguous:
            rainflow_kernel.add_cells(cells, series, order, ri, mi - low, weight, damage)
            return
        # One int64 key a (series, cycle, range bin, mean bin), ordered as the four are.
        rows = int(np.max(order)) + 1
        key = ((series * rows + np.asarray(order, np.int64)) * ranges_n + ri) * means_n + (mi - low)
        unique, inverse = np.unique(key, return_inverse=True)
        inverse = inverse.reshape(-1)
        counts = np.bincount(inverse, weight, minlength=len(unique))
        damages = np.bincount(inverse, damage, minlength=len(unique))
        cell = unique % (ranges_n * means_n)
        at = (unique // (rows * ranges_n * means_n), cell // means_n, cell % means_n)
        # In key order: each cell's sums added one haul cycle after another.
        np.add.at(cells[..., 0], at, counts)
        np.add.at(cells[..., 1], at, damages)

    def _grow(self, ranges_n: int, mean_low: int, mean_high: int) -> None:
        """Room in the matrices for range bins below ``ranges_n`` and mean bins from
        ``mean_low`` to ``mean_high``. Dense: (largest range / 100 kN) × (span of means /
        500 kN) cells a series, about 4 MB at most for the CAT 797B's forces; a truck of
        far larger forces needs more, growing with the square of its scale."""
        cells, low = self._cells, self._mean_low
        high = low + cells.shape[2] - 1
        if ranges_n <= cells.shape[1] and mean_low >= low and mean_high <= high:
            return
        if not cells.shape[2]:
            low, high = mean_low, mean_high
        new_low, new_high = min(low, mean_low), max(high, mean_high)
        grown = np.zeros((len(SERIES), max(ranges_n, cells.shape[1]), new_high - new_low + 1, 2))
        grown[:, : cells.shape[1], low - new_low : low - new_low + cells.shape[2]] = cells
        self._cells, self._mean_low = grown, new_low

    def table(self):
        """The matrices' rows (:data:`RAINFLOW_COLUMNS`), a row a non-empty cell, by
        series, range, mean."""
        import pyarrow as pa

        # Every cell counted, by series, range, mean (its counts are 1 or 1/2 a cycle).
        j, a, b = np.nonzero(self._cells[..., 0] > 0)
        c, d = self._cells[j, a, b, 0], self._cells[j, a, b, 1]
        series = np.asarray(SERIES, dtype=object)[j].tolist()
        a, b = a.astype(float), (b + self._mean_low).astype(float)
        return pa.table(
            {
                "series": pa.array(series, pa.string()),
                "range_lo": a * RANGE_BIN_KN,
                "range_hi": (a + 1) * RANGE_BIN_KN,
                "mean_lo": b * MEAN_BIN_KN,
                "mean_hi": (b + 1) * MEAN_BIN_KN,
                "count": c,
                "damage": d,
            }
        )


class FatigueTally:
    """Rainflow cycles and damage of the load series, per haul cycle, per state of a
    cycle and over the log, fed as :class:`~haulcli.pipeline.road.RoadTally` is.

    :meth:`add` takes each chunk's kept seconds (their strut forces and ground speed);
    :meth:`take` the state and cycle row of the next seconds kept, as the haul cycles
    close (``CycleTracker.take_states(rows=True)``); the seconds of a cycle are counted
    when the stream has moved on to a later cycle (or the log ends: ``final``). The
    seconds wait for their states in a :class:`HeldSeconds`; each set of closed cycles
    is counted by a :class:`ClosedCycles`; the log's rainflow matrices are a
    :class:`RainflowMatrix`.

    Parameters
    ----------
    curve : SNCurve
        The truck profile's S-N curve (``truck.fatigue``).
    max_gap : float
        No distance is added across a longer step between seconds. [s]
    """

    def __init__(self, curve: SNCurve, max_gap: float):
        self.curve, self.max_gap = curve, max_gap
        self._held = HeldSeconds(max_gap)
        self._done: list[dict] = []  # per cycle closed: the counts, block by block
        self._next_row = 0
        self._log = LogCount(curve)
        self.distance_km = 0.0
        self.seconds = 0
        self.matrix = RainflowMatrix(curve)
        self._finished: dict | None = None

    @property
    def has_speed(self) -> bool:
        """Whether any second had a ground speed (else distances are unknown)."""
        return self._held.has_speed

    @property
    def samples_per_second(self) -> float:
        """The most samples a second seen (1: a 1 Hz log; more: counted at its rate)."""
        return self._held.samples_per_second

    # -- feeding -----------------------------------------------------------------------

    @staticmethod
    def prepare() -> None:
        """Load the compiled rainflow count (numba and its cached code, a few tenths of a
        second), so the first chunk's count does not wait for it."""
        from haulcli.models import rainflow_kernel

        rainflow_kernel.available()

    def add(self, seconds, forces, speed=None, sample_second=None) -> None:
        """The kept seconds of a chunk (see :meth:`HeldSeconds.add`)."""
        self._held.add(seconds, forces, speed, sample_second)

    def take(self, codes, rows, final: bool = False) -> None:
        """The states (codes of :data:`~haulcli.contract.CYCLE_STATES`) and cycle rows
        (each second's cycle, counted from 0 in the cycles table's order) of the next
        seconds added, in order; the cycles now closed are counted. ``final``: the
        log's last states, every cycle is closed."""
        closed = self._held.take(codes, rows, final)
        if closed is not None:
            self._count(*closed)
        if final:
            self._finish()

    # -- counting ----------------------------------------------------------------------

    def _count(self, forces, km, codes, rows, own=None) -> None:
        """Count cycles ``rows`` (whole, one after another) of every series; ``forces``
        one a second, or (``own``: each sample's second) the samples of a faster log."""
        row0 = int(rows[0])
        if row0 != self._next_row:
            raise RuntimeError(f"fatigue: cycle row {row0} after {self._next_row - 1}")
        closed = ClosedCycles(self.curve, forces, km, codes, rows - row0, own)
        count = closed.count
        self._next_row = row0 + count
        self._log.add(closed)
        self.matrix.bin(*closed.matrix_cycles())
        for i in range(count):  # in cycle order, so the sums do not depend on the chunks
            self.distance_km += float(closed.cycle_km[i])
        self.seconds += len(rows)
        self._done.append(
            {
                "out": closed.out,
                "state_seconds": closed.state_seconds,
                "state_km": closed.state_km,
                "cycle_km": closed.cycle_km,
            }
        )

    def _finish(self) -> None:
        """The log's count (:class:`LogCount`), its last residues' cycles binned."""
        self._finished = self._log.finish(self.matrix)

    # -- results -----------------------------------------------------------------------

    @property
    def count(self) -> int:
        """Haul cycles counted."""
        return self._next_row

    def _stacked(self, name: str) -> np.ndarray:
        parts = [d["out"][name] for d in self._done]
        n = len(SERIES)
        return np.concatenate(parts) if parts else np.zeros((0, _STATES + 1, n))

    def cycle_columns(self) -> dict:
        """The cycles file's columns: ``damage_<series>`` and ``eq_range_<series>_kn`` of
        each cycle (:data:`FATIGUE_CYCLE_COLUMNS`), arrays in the cycles' order."""
        damage = self._stacked("damage")[:, _STATES]
        moment = self._stacked("moment")[:, _STATES]
        seconds = self._stacked("seconds")[:, _STATES]
        eq = equivalent(moment, seconds, self.curve.exponent)
        nothing = seconds == 0
        out = {}
        for j, name in enumerate(SERIES):
            out[f"damage_{name}"] = np.where(nothing[:, j], np.nan, damage[:, j])
        for j, name in enumerate(SERIES):
            out[f"eq_range_{name}_kn"] = eq[:, j]
        return out

    def log_totals(self) -> dict:
        """The log's count per series: ``seconds``, ``cycles``, ``largest_range_kn``,
        ``damage``, ``moment``, ``equivalent_range_kn`` (arrays over :data:`SERIES`)."""
        if self._finished is None:
            raise RuntimeError("FatigueTally: the log's last states were not taken")
        out = dict(self._finished)
        out["equivalent_range_kn"] = equivalent(out["moment"], out["seconds"], self.curve.exponent)
        return out

    def damage_table(self, cycle: np.ndarray, start, time_kind: str):
        """``<stem>.damage.parquet``'s rows (an Arrow table of :func:`damage_schema`): the
        log's, a row per series (cycle and state null), then each cycle's (state null)
        and each of its states' (those it has seconds of), in the cycles' order;
        ``cycle`` and ``start`` the cycles table's columns of the same name (numbers,
        seconds)."""
        if len(cycle) != self.count:
            raise RuntimeError(f"fatigue: {self.count} cycles counted, the table has {len(cycle)}")
        n = len(SERIES)
        log = self.log_totals()
        stacked = {f: self._stacked(f) for f in _FIELDS}
        state_s = self._joined("state_seconds", (0, _STATES))
        km = np.concatenate(
            [self._joined("state_km", (0, _STATES)), self._joined("cycle_km", (0,))[:, None]],
            axis=1,
        )
        # Each cycle's rows: the whole cycle (its column _STATES), then its states.
        order = np.r_[_STATES, np.arange(_STATES)]
        present = np.concatenate([np.ones((self.count, 1), bool), state_s > 0], axis=1)
        which, slot = np.nonzero(present)
        where = order[slot]
        values = {f: np.concatenate([log[f][None, :], stacked[f][which, where]]) for f in _FIELDS}
        values = {f: v.reshape(-1) for f, v in values.items()}
        eq = equivalent(values["moment"], values["seconds"], self.curve.exponent)
        nothing = values["seconds"] == 0  # no valid sample: nothing known
        for f in ("damage", "largest_range_kn"):
            values[f] = np.where(nothing, np.nan, values[f])
        cycles = np.r_[np.nan, np.asarray(cycle, float)[which]]
        starts = np.r_[np.nan, np.asarray(start, float)[which]]
        states = [None] + [None if s == _STATES else CYCLE_STATES[s] for s in where.tolist()]
        distance = np.r_[self.distance_km, km[which, where]]
        if not self.has_speed:
            distance = np.full(len(distance), np.nan)
        columns = {
            "cycle": np.repeat(cycles, n),
            "start": np.repeat(starts, n),
            "state": [s for s in states for _ in range(n)],
            "series": list(SERIES) * len(states),
            **values,
            "equivalent_range_kn": eq,
            "distance_km": np.repeat(distance, n),
        }
        return _arrow(columns, damage_schema(time_kind))

    def _joined(self, name: str, empty: tuple) -> np.ndarray:
        parts = [d[name] for d in self._done]
        return np.concatenate(parts) if parts else np.zeros(empty)

    def matrix_table(self):
        """``<stem>.rainflow.parquet``'s rows: the log's rainflow matrix of each series, a
        row a non-empty cell (:data:`RAINFLOW_COLUMNS`), by series, range, mean."""
        if self._finished is None:
            raise RuntimeError("FatigueTally: the log's last states were not taken")
        return self.matrix.table()

    def summary(self, tonnes: float | None) -> FatigueSummary:
        """The summary's ``fatigue`` block: the curve and its label, the tonnes and km
        the damage is put against, and per series the log's count."""
        totals = self.log_totals()
        # To 0.1 m and 1 kg: what the speed and the payload tell, without float noise;
        # the per-km and per-t figures are of these.
        km = float(np.round(self.distance_km, 4)) if self.has_speed else None
        tonnes = None if tonnes is None else float(np.round(tonnes, 3))
        curve = self.curve
        series = {name: _series_block(totals, j, tonnes, km) for j, name in enumerate(SERIES)}
        return {
            "label": curve.label,
            "curve": curve_record(curve),
            "equivalent_cycles": "seconds",
            "tonnes": tonnes,
            "km": km,
            "series": series,
        }


def _series_block(totals: dict, j: int, tonnes: float | None, km: float | None) -> FatigueSeries:
    """The summary's count of series ``j`` of the log's ``totals``, its damage put
    against the ``tonnes`` hauled and the ``km`` driven."""
    damage = float(totals["damage"][j]) if totals["seconds"][j] else None
    return {
        "seconds": int(totals["seconds"][j]),
        "cycles": float(totals["cycles"][j]),
        # A difference of two forces: to 0.01 kN, without float noise.
        "largest_range_kn": float(np.round(totals["largest_range_kn"][j], 2))
        if damage is not None
        else None,
        "damage": damage,
        "moment": float(totals["moment"][j]),
        "equivalent_range_kn": _number(totals["equivalent_range_kn"][j]),
        "damage_per_t": damage / tonnes if damage is not None and tonnes else None,
        "damage_per_km": damage / km if damage is not None and km else None,
    }


def curve_record(curve: SNCurve) -> FatigueCurve:
    """An S-N curve as the summary and the files' metadata record it."""
    return {
        "exponent": float(curve.exponent),
        "reference_range_kn": float(curve.reference_range_kn),
        "reference_cycles": float(curve.reference_cycles),
        "endurance_limit_kn": (
            None if curve.endurance_limit_kn is None else float(curve.endurance_limit_kn)
        ),
        "calibrated": bool(curve.calibrated),
    }


def equivalent(moment, seconds, exponent: float) -> np.ndarray:
    """``S_eq = (Σ n S^m / N_eq)^(1/m)`` with ``N_eq`` the seconds counted; NaN where
    none was. [kN]"""
    moment = np.asarray(moment, dtype=float)
    seconds = np.asarray(seconds, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        eq = (moment / seconds) ** (1.0 / exponent)
    return np.where(seconds > 0, eq, np.nan)


def _number(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _bin(values: np.ndarray, width: float) -> np.ndarray:
    """Each value's bin ``i``, ``i · width ≤ value < (i + 1) · width``, the edges as
    :func:`~haulcli.models.fatigue.rainflow_matrix` makes them."""
    i = np.floor(values / width)
    i -= i * width > values
    i += (i + 1) * width <= values
    return i.astype(np.int64)


class _Terms:
    """Cycles of ``ranges`` counted ``counts`` each (an array, or one number for all),
    and each one's terms of the sums: ``n S^m`` and its damage numerator
    ``n (S / S_ref)^m`` (0 below the endurance limit), made once however many sums they
    go into. [kN]"""

    def __init__(self, curve: SNCurve, ranges: np.ndarray, counts):
        m = curve.exponent
        self.ranges = np.asarray(ranges, dtype=float)
        self.counts = np.broadcast_to(np.asarray(counts, dtype=float), self.ranges.shape)
        self.moment = self.counts * self.ranges**m
        power = self.counts * (self.ranges / curve.reference_range_kn) ** m
        if curve.endurance_limit_kn is not None:
            power = np.where(self.ranges >= curve.endurance_limit_kn, power, 0.0)
        self.power = power

    @classmethod
    def of_pairs(cls, curve: SNCurve, pairs: np.ndarray, count: float) -> _Terms:
        """The full or half cycles of (from, to) rows, counted ``count`` each."""
        return cls(curve, np.abs(pairs[:, 1] - pairs[:, 0]), count)


def _sums(curve: SNCurve, k: int, *parts) -> dict:
    """Counts, largest range, damage and moment per group of ``k``, over ``parts``
    ``(pairs, groups, count)`` or ``(terms, groups)`` (:class:`_Terms`)."""
    terms = [
        p[0] if isinstance(p[0], _Terms) else _Terms.of_pairs(curve, p[0], p[2]) for p in parts
    ]
    groups = np.concatenate([p[1] for p in parts]).astype(np.int64)

    def joined(name: str) -> np.ndarray:
        return np.concatenate([getattr(t, name) for t in terms])

    ranges = joined("ranges")
    cycles = np.bincount(groups, joined("counts"), minlength=k)
    moment = np.bincount(groups, joined("moment"), minlength=k)
    damage = np.bincount(groups, joined("power"), minlength=k) / curve.reference_cycles
    largest = np.zeros(k)
    np.maximum.at(largest, groups, ranges)
    return {"cycles": cycles, "largest_range_kn": largest, "damage": damage, "moment": moment}


#: Columns of ``<stem>.damage.parquet``, in order.
DAMAGE_COLUMNS = (
    "cycle",
    "start",
    "state",
    "series",
    "seconds",
    "cycles",
    "largest_range_kn",
    "damage",
    "moment",
    "equivalent_range_kn",
    "distance_km",
)
#: Columns of ``<stem>.rainflow.parquet``, in order.
RAINFLOW_COLUMNS = ("series", "range_lo", "range_hi", "mean_lo", "mean_hi", "count", "damage")


def _arrow(columns: dict, schema):
    """``columns`` (text, or numbers NaN where not known) as an Arrow table of
    ``schema``: times from seconds to milliseconds, integers and times null where NaN."""
    import pyarrow as pa

    arrays = []
    for field in schema:
        column = columns[field.name]
        if field.name in ("state", "series"):
            arrays.append(pa.array(column, pa.string()))
            continue
        column = np.asarray(column, float)
        blank = np.isnan(column)
        if pa.types.is_timestamp(field.type):
            ms = np.round(np.where(blank, 0, column) * 1000).astype(np.int64)
            arrays.append(pa.array(ms, pa.int64(), mask=blank).cast(field.type))
        elif pa.types.is_integer(field.type):
            arrays.append(pa.array(np.where(blank, 0, column).astype(np.int64), mask=blank))
        else:
            arrays.append(pa.array(column, pa.float64(), from_pandas=True))
    return pa.Table.from_arrays(arrays, schema=schema)


def damage_schema(time_kind: str):
    """The Arrow schema of ``<stem>.damage.parquet``: ``cycle`` and ``seconds`` int64,
    ``start`` a time as the cycles file's (``timestamp[ms, UTC]`` or float seconds),
    ``state`` and ``series`` text, the rest float64; null where not known."""
    import pyarrow as pa

    time = time_type(time_kind)
    kinds = {"cycle": pa.int64(), "seconds": pa.int64(), "start": time,
             "state": pa.string(), "series": pa.string()}  # fmt: skip
    return pa.schema([(c, kinds.get(c, pa.float64())) for c in DAMAGE_COLUMNS])


class PassDamage:
    """The damage of each pass over a road segment (:mod:`haulcli.pipeline.road`), each
    pass's seconds counted on their own (as open analyses count fatigue "per GPS
    place"): the road seconds' strut forces are held, a pass's until it is taken.

    Parameters
    ----------
    curve : SNCurve
        The truck profile's S-N curve.
    """

    #: Columns a road row gains: each load series' damage summed over its passes.
    COLUMNS = tuple(f"damage_{name}" for name in SERIES)

    def __init__(self, curve: SNCurve | None = None):
        self.curve = curve if curve is not None else SNCurve()
        self._numbers = np.empty(0, np.int64)
        self._forces = np.empty((0, 4))

    def add(self, numbers, forces) -> None:
        """Road seconds (in order): each one's pass number, and its strut forces
        ``(n, 4)`` LF, RF, LR, RR (NaN where invalid). [kN]"""
        if len(numbers):
            self._numbers = np.concatenate([self._numbers, np.asarray(numbers, np.int64)])
            self._forces = np.concatenate([self._forces, np.asarray(forces, float)])

    def take(self, passes) -> dict:
        """The damage of finished ``passes`` (their numbers) per load series, arrays in
        the order of ``passes``: their seconds counted, then let go."""
        passes = np.asarray(passes, np.int64)
        known = np.unique(passes)
        mine = np.isin(self._numbers, known)
        numbers, forces = self._numbers[mine], self._forces[mine]
        self._numbers, self._forces = self._numbers[~mine], self._forces[~mine]
        where = np.searchsorted(known, numbers)  # each second's pass, in time order
        back = np.searchsorted(known, passes)
        out = {}
        for column, values in zip(self.COLUMNS, load_series(forces).values(), strict=True):
            finite = np.isfinite(values)
            group = where[finite]
            pairs, pair_seg, residue, residue_seg = segment_cycles(values[finite], group)
            half, half_seg = half_cycles(residue, residue_seg)
            sums = _sums(self.curve, len(known), (pairs, pair_seg, 1.0), (half, half_seg, 0.5))
            out[column] = sums["damage"][back]  # 0 for a pass without a valid sample
        return out
