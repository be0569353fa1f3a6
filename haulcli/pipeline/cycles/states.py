"""Which state of a haul cycle each second of a log is in, from the strut forces and the
ground speed (or, without a speed channel, the road's fluctuation of the strut pressures).

Pure functions over a stretch of seconds: :func:`segment` finds the load level, the moving
seconds, the loader passes and where the truck was emptied; :func:`labels` gives each
second of back-to-back cycles its state code (:data:`STATES`). Every quantity of a second
depends on at most a few dozen seconds around it (see ``MARGIN`` in
:mod:`haulcli.pipeline.cycles.tracker`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haulcli.contract import CYCLE_STATES
from haulcli.pipeline.ground import STANDING_SPEED

#: The states, in the order of their codes.
STATES = CYCLE_STATES
STOPPED_EMPTY, LOADING, TRAVEL_LOADED, STOPPED_LOADED, DUMPING, TRAVEL_EMPTY = range(6)

#: Moving runs shorter than this count as standing (repositioning under the loader). [s]
MIN_MOVE_S = 8
#: Median window of the load level (total strut force). [s]
LEVEL_WINDOW = 5
#: Median window of the road-induced fluctuation, without a speed channel. [s]
FLUCTUATION_WINDOW = 21
# Every threshold below is relative to the truck's levels (the step a typical load
# makes, the span; the pressures' fluctuation at rest: see
# :mod:`~haulcli.pipeline.cycles.levels`), never an absolute pressure: scaling or
# offsetting every pressure of a log changes no state.
#: Without a speed channel, the truck travels where the fluctuation (:func:`fluctuation`)
#: is above this many times its fluctuation at rest, ...
QUIET_FACTOR = 2.5
#: ... but at most this share of the span's mean strut pressure, [-]
TRAVEL_FLUCTUATION = 0.015
#: ... and at least this share of it. [-]
TRAVEL_FLOOR = 0.004
#: Half the span over which a pass's step up is measured. [s]
STEP_LAG = 3
#: Smallest pass, as a share of the span. [-]
PASS_STEP = 0.04
#: A pass raises the front and the rear struts each by at least this share of its step. [-]
AXLE_SHARE = 0.01
#: Share of a pass's step still there :data:`STEP_LAG` × 3 seconds after it, unless the
#: truck drives off before. [-]
LASTING = 0.5
#: Relative closeness to a threshold within which a value counts as on it. [-]
TIE = 1e-9
#: Two passes are at least this far apart. [s]
PASS_GAP_S = 8
#: Level below the empty level plus this share of the span: empty. [-]
EMPTY_FRACTION = 0.1
#: Level above the empty level plus this share of the span: loaded. [-]
LOADED_FRACTION = 0.5
#: A fall faster than this share of the span a second: dumping. [1/s]
DUMP_RATE = 0.02
#: A moving run covering at least this distance drives off (a truck creeping under the
#: shovel, or a speed channel jittering at standstill, covers a few metres), ... [m]
DRIVE_OFF_M = 100.0
#: ... or, without a speed channel, lasting at least this long. [s]
DRIVE_OFF_S = 30


@dataclass
class Segments:
    """What the segmentation finds over the buffer (indices into it)."""

    level: np.ndarray
    moving: np.ndarray
    driving: np.ndarray
    empty: np.ndarray
    loaded: np.ndarray
    falling: np.ndarray
    passes: np.ndarray
    dump_ends: np.ndarray


def _runs(flag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of equal values of ``flag``."""
    change = np.flatnonzero(np.diff(flag.astype(np.int8))) + 1
    return np.r_[0, change], np.r_[change, len(flag)]


def _drop_short(flag: np.ndarray, shortest: int) -> np.ndarray:
    """``flag`` with its runs of True shorter than ``shortest`` set False."""
    if not len(flag):
        return flag
    starts, ends = _runs(flag)
    short = flag[starts] & (ends - starts < shortest)
    return flag & ~np.repeat(short, ends - starts)


def fill(values: np.ndarray, last: np.ndarray) -> np.ndarray:
    """Forward-fill NaN along each row (rows × seconds), starting from ``last`` (one
    value per row)."""
    if not np.isnan(values).any():
        return values
    stacked = np.concatenate([last[:, None], values], axis=1)
    index = np.where(np.isnan(stacked), 0, np.arange(stacked.shape[1]))
    np.maximum.accumulate(index, axis=1, out=index)
    return np.take_along_axis(stacked, index, axis=1)[:, 1:]


def fluctuation(pressure: np.ndarray) -> np.ndarray:
    """The road-induced fluctuation of each second: the mean second-to-second change of
    the four strut pressures (n, 4) [kPa], under a :data:`FLUCTUATION_WINDOW` s running
    median. [kPa]"""
    change = np.abs(np.diff(pressure, axis=0, prepend=pressure[:1])).mean(axis=1)
    return rolling_median(change, FLUCTUATION_WINDOW)


def travel_threshold(span_kpa: float, quiet_kpa: float) -> float:
    """The fluctuation above which a truck without a speed channel travels:
    :data:`QUIET_FACTOR` × its fluctuation at rest, within :data:`TRAVEL_FLOOR` and
    :data:`TRAVEL_FLUCTUATION` × the span's mean strut pressure (the upper bound alone
    where the rest is unknown, NaN). [kPa]"""
    top = TRAVEL_FLUCTUATION * span_kpa
    if not quiet_kpa == quiet_kpa:
        return top
    return float(np.clip(QUIET_FACTOR * quiet_kpa, TRAVEL_FLOOR * span_kpa, top))


def moving_seconds(pressure, speed, travel_kpa: float) -> np.ndarray:
    """The seconds the truck travels: from the ground speed, or without it from the
    road's fluctuation of the strut pressures.

    Parameters
    ----------
    pressure : ndarray or None
        Strut pressures (n, 4), gaps filled; used without speed. [kPa]
    speed : ndarray or None
        Ground speed, gaps filled; None: travel from the road's fluctuation. [km/h]
    travel_kpa : float
        Without speed, the fluctuation above which the truck travels
        (:func:`travel_threshold`). [kPa]

    Returns
    -------
    ndarray of bool
        Moving seconds; moving runs shorter than :data:`MIN_MOVE_S` are standing.
    """
    if speed is not None:
        moving = speed >= STANDING_SPEED
    else:
        moving = _over(fluctuation(pressure), travel_kpa)
    return _drop_short(moving, MIN_MOVE_S)


def driving_seconds(moving: np.ndarray, speed) -> np.ndarray:
    """The moving seconds in runs that drive somewhere: at least :data:`DRIVE_OFF_M`
    metres (from ``speed`` [km/h]), or without speed at least :data:`DRIVE_OFF_S`
    seconds; creeping under the shovel and a jittering speed channel do not."""
    if not moving.any():
        return moving
    starts, ends = _runs(moving)
    if speed is not None:
        metres = np.add.reduceat(np.where(moving, np.nan_to_num(speed), 0.0) / 3.6, starts)
        far = ~_under(metres, DRIVE_OFF_M)
    else:
        far = ends - starts >= DRIVE_OFF_S
    return moving & np.repeat(far, ends - starts)


def segment(
    total, front, pressure, speed, empty_kn: float, span_kn: float, travel_kpa: float
) -> Segments:
    """Load level, moving seconds, passes and dump ends over a stretch of a log.

    Parameters
    ----------
    total : ndarray
        Total strut force, gaps filled. [kN]
    front : ndarray
        Strut force on the front axle (LF + RF), gaps filled. [kN]
    pressure : ndarray or None
        Strut pressures (n, 4), gaps filled; used for travel without speed. [kPa]
    speed : ndarray or None
        Ground speed, gaps filled; None: travel from the road's fluctuation. [km/h]
    empty_kn : float
        Total strut force of the empty truck (its empty level). [kN]
    span_kn : float
        Total strut force a typical load adds (the span of the levels). [kN]
    travel_kpa : float
        Without speed, the fluctuation above which the truck travels. [kPa]

    Returns
    -------
    Segments
        The load level [kN], moving, driving (:func:`driving_seconds`), empty and loaded
        seconds, fast falls, the passes and the seconds where the truck became empty
        after carrying a load (indices).
    """
    n = len(total)
    level = rolling_median(total, LEVEL_WINDOW)
    moving = moving_seconds(pressure, speed, travel_kpa)
    driving = driving_seconds(moving, speed)
    empty = _under(level, empty_kn + EMPTY_FRACTION * span_kn)
    loaded = _over(level, empty_kn + LOADED_FRACTION * span_kn)
    passes = np.array([], dtype=int)
    if n > 2 * STEP_LAG + 1:
        # With a speed channel a bucket may land while the truck creeps (not driving).
        standing = _may_stand(moving, True) if speed is None else ~driving
        # A pass is a step with the truck standing for the seconds after it (driving off
        # is none; the first bucket may land as the truck stops), that rises both axles
        # (driving off, braking and grades move load from one axle to the other).
        still = ~_any_ahead(~standing, STEP_LAG)
        step = _step(level)
        on_front = _step(rolling_median(front, LEVEL_WINDOW))
        both = ~_under(on_front, AXLE_SHARE * step) & ~_under(step - on_front, AXLE_SHARE * step)
        # ... and lasts while the truck stands: a bump on the road (with travel not yet
        # told, without speed) is gone seconds later, a bucket's load stays.
        padded = np.pad(level, (STEP_LAG, 3 * STEP_LAG), mode="edge")
        lasting = ~_under(padded[4 * STEP_LAG :] - padded[: -4 * STEP_LAG], LASTING * step)
        lasting |= _any_ahead(moving, 3 * STEP_LAG)
        step = np.where(still & both & lasting, step, -np.inf)
        peak = _rolling_max(step, 2 * PASS_GAP_S + 1)
        found = np.flatnonzero(~_under(step, PASS_STEP * span_kn) & (step == peak))
        found = found[np.r_[True, np.diff(found) > PASS_GAP_S]] if len(found) else found
        # A step's steepest second in travel is the truck driving off, not a bucket.
        passes = _pass_seconds(total, found)
        passes = passes[standing[passes]]
        if speed is None and len(passes):
            # A bucket landing means the truck stands: it does for ±STEP_LAG seconds.
            moving = moving.copy()
            for offset in range(-STEP_LAG, STEP_LAG + 1):
                moving[np.clip(passes + offset, 0, n - 1)] = False
    padded = np.pad(level, 1, mode="edge")
    falling = ~moving & _under((padded[2:] - padded[:-2]) / 2, -DUMP_RATE * span_kn)
    starts, _ = _runs(empty)
    had_load = np.add.reduceat(loaded.astype(np.int64), starts) > 0 if n else np.array([])
    became = np.flatnonzero(empty[starts][1:] & had_load[:-1]) + 1
    driving = driving & moving
    return Segments(level, moving, driving, empty, loaded, falling, passes, starts[became])


def _over(values, threshold) -> np.ndarray:
    """``values > threshold``, a value within :data:`TIE` (relative) of it not over: a
    log scaled or offset as a whole, its threshold with it, parts its seconds as the
    original does, whatever the rounding."""
    return values > threshold + TIE * np.abs(threshold)


def _under(values, threshold) -> np.ndarray:
    """``values < threshold``, a value within :data:`TIE` (relative) of it not under."""
    return values < threshold - TIE * np.abs(threshold)


def _any_ahead(flag: np.ndarray, seconds: int) -> np.ndarray:
    """For each second, whether ``flag`` holds at it or in the ``seconds`` after it."""
    flag = np.asarray(flag, dtype=bool)
    out = flag.copy()
    for k in range(1, seconds + 1):  # a few seconds: each a shifted copy, or-ed in
        out[: max(len(out) - k, 0)] |= flag[k:]
    return out


def _step(level: np.ndarray) -> np.ndarray:
    """The rise of ``level`` over each second's ±:data:`STEP_LAG` seconds."""
    padded = np.pad(level, STEP_LAG, mode="edge")
    return padded[2 * STEP_LAG :] - padded[: -2 * STEP_LAG]


def _may_stand(moving: np.ndarray, by_fluctuation: bool) -> np.ndarray:
    """The seconds a pass may land in: the standing ones.

    Travel told by the road's fluctuation (no speed channel) starts up to half its
    window early: a truck that drives off a few seconds after the last bucket (whose
    landing adds its own fluctuation) reads as moving at that pass. There a second may
    hold a pass when the truck stood at it or :data:`STEP_LAG` × 2 seconds before it.
    """
    if not by_fluctuation:
        return ~moving
    lag = min(2 * STEP_LAG, len(moving))
    before = np.r_[np.zeros(lag, bool), moving[: len(moving) - lag]]
    return ~moving | ~before


def _padded(values: np.ndarray, window: int) -> np.ndarray:
    """``values`` with the ends repeated outward for a centred window."""
    half = window // 2
    return np.pad(values, (half, window - 1 - half), mode="edge")


def rolling_median(values: np.ndarray, window: int) -> np.ndarray:
    """The median over a centred window (odd) of each value (the ends repeated outward)."""
    if not len(values):
        return values
    padded = _padded(values, window)
    if window != 5:
        return np.median(np.lib.stride_tricks.sliding_window_view(padded, window), axis=1)
    # The middle of five by a sorting network: the same value, without sorting windows.
    n = len(values)
    a, b, c, d, e = (padded[i : i + n] for i in range(5))
    a, b = np.minimum(a, b), np.maximum(a, b)
    d, e = np.minimum(d, e), np.maximum(d, e)
    d = np.maximum(a, d)
    b = np.minimum(b, e)
    b, c = np.minimum(b, c), np.maximum(b, c)
    return np.maximum(b, np.minimum(c, d))


def _rolling_max(values: np.ndarray, window: int) -> np.ndarray:
    """The largest value over a centred window of each value (the ends repeated
    outward), from maxima over spans doubling in length."""
    if not len(values):
        return values
    padded = _padded(values, window)
    n, span, top = len(values), 1, padded
    while 2 * span <= window:
        top = np.maximum(top[:-span], top[span:])
        span *= 2
    return np.maximum(top[:n], top[window - span : window - span + n])


def _pass_seconds(total: np.ndarray, found: np.ndarray) -> np.ndarray:
    """The steepest second of each step found: when the bucket landed."""
    if not len(found):
        return found
    rise = np.diff(total, prepend=total[:1])
    padded = np.pad(rise, STEP_LAG, mode="constant", constant_values=-np.inf)
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * STEP_LAG + 1)[found]
    return np.unique(found - STEP_LAG + np.argmax(windows, axis=1))


def labels(
    seg: Segments, starts: np.ndarray, ends: np.ndarray, loading: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """State codes of the buffer seconds of cycles that follow one another, and the length
    of each one's loading.

    Cycle ``i`` runs over buffer seconds ``starts[i]``..``ends[i]`` (``ends[i]`` is
    ``starts[i + 1]``); the codes cover ``starts[0]``..``ends[-1]``. ``loading[i]``: the
    cycle begins with a loading (at its first pass, or where the level left empty),
    which lasts until the truck drives off carrying load (:func:`driving_seconds`:
    creeping under the shovel is loading). Dumping runs, within one stop of a cycle after its
    loading, from the first to the last second of fast fall.
    """
    a, b = int(starts[0]), int(ends[-1])
    first, last = starts - a, ends - a
    moving, carrying = seg.moving[a:b], ~seg.empty[a:b]
    kinds = np.array([STOPPED_EMPTY, STOPPED_LOADED, TRAVEL_EMPTY, TRAVEL_LOADED], np.int8)
    codes = kinds[2 * moving.view(np.int8) + carrying.view(np.int8)]
    away = np.append(np.flatnonzero(seg.driving[a:b] & carrying), b - a)
    moved = away[np.searchsorted(away, first)]
    # A loading seen in no pass (a truck driving off as the log comes back from a gap
    # over the face) still holds its start.
    length = np.where(loading, np.maximum(np.minimum(moved, last) - first, 1), 0)
    in_loading = np.repeat(
        np.tile([True, False], len(first)), np.column_stack([length, last - first - length]).ravel()
    )
    codes[in_loading] = LOADING
    falling = seg.falling[a:b] & ~in_loading
    codes[_between(falling, ~moving, first)] = DUMPING
    return codes, length


def _between(marks: np.ndarray, within: np.ndarray, breaks: np.ndarray) -> np.ndarray:
    """In each run of ``within``, the seconds from its first to its last marked second; a
    run is also cut where a new cycle begins (at ``breaks``, which hold 0)."""
    out = np.zeros(len(marks) + 1, dtype=np.int64)
    index = np.flatnonzero(marks & within)
    if not len(index):
        return out[:-1] > 0
    starts = np.union1d(_runs(within)[0], breaks)
    run = np.searchsorted(starts, index, side="right") - 1
    new = np.r_[True, run[1:] != run[:-1]]
    np.add.at(out, index[new], 1)
    np.add.at(out, index[np.r_[new[1:], True]] + 1, -1)
    return np.cumsum(out)[:-1] > 0
