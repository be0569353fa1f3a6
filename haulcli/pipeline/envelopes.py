"""What the figures are drawn from: min/mean/max envelopes kept while the pipeline streams.

A log of any length is drawn from a few thousand time bins per position, never from its
millions of seconds. :class:`Envelopes` is fed every chunk (:meth:`Envelopes.update`)
and keeps, in memory that does not grow with the log:

- per time bin and position the minimum, mean and maximum of pressure, available stroke,
  tire deflection and g-level (on oil sand also sinkage, the ground strain's parts and
  the rut depth), the seconds in the bin and its bottoming seconds. Bins start at one
  second and widen (2 s, 10 s, 20 s, 1 min, 2 min, 10 min, 20 min, 1 h, ...) as the log
  grows, so there are never more than :data:`MAX_BINS`; bins are aligned to multiples of
  their width, so a wider bin is exactly the merge of the narrower ones in it;
- per position a 2-D histogram of the seconds over available stroke and tire
  deflection (the model curve's plane, thesis Fig. 3.14);
- the full 1 Hz seconds around the worst seconds of the log: the smallest available
  stroke (the deepest bottoming) and the highest g-level, :data:`WINDOW_HALF_S` either
  side.

Means are sums of fixed-point integers, minima and maxima are exact, and the worst second
is the first one of the log to reach the extreme, so where the log is cut into chunks
never changes a bin, a cell or a window. :mod:`haulcli.pipeline.envelope_file` keeps the
result beside the other outputs (``<stem>.envelopes.parquet``) so reports can be redrawn
later.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from haulcli.pipeline import chain
from haulcli.profiles import POSITIONS, Truck

#: Channels kept on any ground: (per-second column, fixed-point scale of its sums).
RIGID_CHANNELS = (
    ("pressure_kpa", 1e4),
    ("stroke_m", 1e9),
    ("tire_deflection_m", 1e9),
    ("g_level", 1e9),
)
#: Channels added on oil sand.
OILSAND_CHANNELS = (
    ("sinkage_m", 1e9),
    ("ground_strain_elastic", 1e12),
    ("ground_strain_delayed", 1e12),
    ("ground_strain_permanent", 1e12),
    ("ground_strain_total", 1e12),
    ("rut_depth_m", 1e9),
)
#: Most time bins kept; the bin width grows to stay within it.
MAX_BINS = 2000
#: Bin widths, each a multiple of the one before. [s]
WIDTHS = (1, 2, 10, 20, 60, 120, 600, 1200, 3600, 7200, 21600, 43200, 86400, 604800)
#: Seconds kept either side of each worst second. [s]
WINDOW_HALF_S = 90
#: The worst seconds kept in full: name, channel, whether the largest value is worst.
WINDOWS = (("min_stroke", "stroke_m", False), ("max_g_level", "g_level", True))
#: Cells of each position's stroke × deflection histogram, per axis.
HISTOGRAM_CELLS = 80
#: Highest pressure of the model curve and of the histogram's range. [kPa]
CURVE_MAX_KPA = 35000.0


def width_for(first: float, last: float) -> int:
    """The narrowest bin width (:data:`WIDTHS`, then doubling) that spans ``first`` to
    ``last`` in at most :data:`MAX_BINS` bins. [s]"""
    width = WIDTHS[0]
    for width in WIDTHS:
        if _span(first, last, width) <= MAX_BINS:
            return width
    while _span(first, last, width) > MAX_BINS:
        width *= 2
    return width


def _span(first: float, last: float, width: int) -> int:
    return int(np.floor(last / width) - np.floor(first / width)) + 1


@dataclass(frozen=True)
class Grid:
    """One position's stroke × deflection histogram cells: ``cells`` equal steps from 0
    to ``stroke_max_m`` and from 0 to ``deflection_max_m``."""

    stroke_max_m: float
    deflection_max_m: float
    cells: int = HISTOGRAM_CELLS

    @property
    def stroke_edges(self) -> np.ndarray:
        return np.linspace(0.0, self.stroke_max_m, self.cells + 1)

    @property
    def deflection_edges(self) -> np.ndarray:
        return np.linspace(0.0, self.deflection_max_m, self.cells + 1)

    def cell(self, stroke: np.ndarray, deflection: np.ndarray) -> np.ndarray:
        """Flat cell index (stroke row, deflection column) of each second; values outside
        the range count in the edge cells."""
        n = self.cells
        i = np.clip(stroke * (n / self.stroke_max_m), 0, n - 1).astype(np.int64)
        j = np.clip(deflection * (n / self.deflection_max_m), 0, n - 1).astype(np.int64)
        return i * n + j


def model_curve(truck: Truck, position: str, points: int = 200) -> dict:
    """Available stroke against tire deflection on rigid ground over a pressure sweep
    from the strut's reference pressure to :data:`CURVE_MAX_KPA` (thesis Fig. 3.14).

    Returns the chain's columns (``pressure_kpa``, ``stroke_m``, ``tire_deflection_m``,
    ...) as arrays."""
    strut = truck.strut(position)
    pressure = np.geomspace(strut.reference_pressure_kpa, CURVE_MAX_KPA, points)
    return chain.rigid_ground(pressure, strut, truck)


def grid_for(truck: Truck, position: str) -> Grid:
    """The histogram cells of a position: the model curve's whole range and a margin."""
    curve = model_curve(truck, position, 2)
    return Grid(
        float(np.max(curve["stroke_m"]) * 1.05),
        float(np.max(curve["tire_deflection_m"]) * 1.05),
    )


@dataclass
class Window:
    """The 1 Hz seconds around one worst second of the log.

    ``values`` maps each channel to an array (seconds × LF, RF, LR, RR), NaN where a
    position's sample was not usable."""

    name: str
    channel: str
    position: str
    at: float
    value: float
    seconds: np.ndarray
    values: dict


@dataclass
class EnvelopeData:
    """Envelopes of one log, as accumulated or as read back from its file.

    ``start`` holds the bins' start times (seconds, as the log's times); the arrays of
    ``stats[channel][kind]`` (kind ``min``, ``mean``, ``max``), ``samples`` and
    ``bottoming`` are bins × positions (LF, RF, LR, RR), NaN (0) where a position had no
    usable second in a bin. Only bins with a second of any position are kept.
    """

    time_kind: str
    width_s: int
    first: float
    last: float
    oilsand: bool
    channels: tuple
    threshold_m: float
    start: np.ndarray
    stats: dict
    samples: np.ndarray
    bottoming: np.ndarray
    grids: dict
    histograms: dict
    windows: dict
    meta: dict = field(default_factory=dict)

    @property
    def empty(self) -> bool:
        return not len(self.start)

    def with_meta(self, **meta) -> EnvelopeData:
        """A copy with more descriptive fields (``truck``, ``log``, ``haulcli_version``)."""
        return replace(self, meta={**self.meta, **meta})


class Envelopes:
    """The envelope accumulator of one log, fed chunk by chunk.

    Parameters
    ----------
    truck : Truck
        The truck profile (the histograms' ranges, the bottoming threshold).
    time_kind : str
        ``timestamp`` or ``seconds``.
    oilsand : bool
        Keep the oil-sand channels too.
    """

    def __init__(self, truck: Truck, time_kind: str, oilsand: bool = False):
        self.truck, self.time_kind, self.oilsand = truck, time_kind, oilsand
        table = RIGID_CHANNELS + (OILSAND_CHANNELS if oilsand else ())
        self.channels = tuple(name for name, _ in table)
        self._scale = np.array([scale for _, scale in table])
        n, c = len(POSITIONS), len(self.channels)
        self._min = np.full((MAX_BINS, n, c), np.inf)
        self._max = np.full((MAX_BINS, n, c), -np.inf)
        self._sum = np.zeros((MAX_BINS, n, c), dtype=np.int64)
        self._count = np.zeros((MAX_BINS, n, c), dtype=np.int64)
        self._samples = np.zeros((MAX_BINS, n), dtype=np.int64)
        self._bottoming = np.zeros((MAX_BINS, n), dtype=np.int64)
        self.width = WIDTHS[0]
        self.first = self.last = np.nan
        self._base = 0
        self.grids = {p: grid_for(truck, p) for p in POSITIONS}
        cells = HISTOGRAM_CELLS * HISTOGRAM_CELLS
        self._histograms = {p: np.zeros(cells, dtype=np.int64) for p in POSITIONS}
        self._windows = _Windows(self.channels)

    # -- feeding -----------------------------------------------------------------------

    def update(self, seconds, kept, valid: dict, values: dict) -> None:
        """Add one chunk.

        Parameters
        ----------
        seconds : ndarray
            The chunk's times. [s]
        kept : ndarray of bool
            Rows the screen kept.
        valid : dict
            Per position, the rows whose sample is usable.
        values : dict
            Per position, the chain's columns over the chunk's rows.
        """
        ok = {p: np.asarray(valid[p], dtype=bool) & kept for p in POSITIONS}
        usable = np.logical_or.reduce([ok[p] for p in POSITIONS])
        if not usable.any():
            return
        times = seconds[usable]
        if np.isnan(self.first):
            self.first = float(times[0])
            self._base = int(np.floor(self.first / self.width))
            self.last = self.first
        self.last = max(self.last, float(times[-1]))
        self._widen(width_for(self.first, self.last))
        extremes = {}
        for k, p in enumerate(POSITIONS):
            rows = ok[p]
            if not rows.any():
                continue
            every = bool(rows.all())
            at = seconds if every else seconds[rows]
            column = {
                name: _floats(values[p][name]) if every else _floats(values[p][name])[rows]
                for name in self.channels
            }
            extremes[p] = self._bins(k, at, column)
            flags = np.asarray(values[p]["bottoming_out"])
            self._bottoming_seconds(k, at, flags if every else flags[rows])
            stroke, deflection = column["stroke_m"], column["tire_deflection_m"]
            if not np.isfinite(extremes[p]["stroke_m"] + extremes[p]["tire_deflection_m"]).all():
                finite = np.isfinite(stroke) & np.isfinite(deflection)
                stroke, deflection = stroke[finite], deflection[finite]
            self._histogram(p, stroke, deflection)
        self._windows.update(seconds, usable, ok, values, extremes)

    def _index(self, times: np.ndarray) -> np.ndarray:
        return np.floor(times / self.width).astype(np.int64) - self._base

    def _bins(self, k: int, times: np.ndarray, columns: dict) -> dict:
        """Add one position's seconds to the bins; return each channel's smallest and
        largest value among them (NaN where it has none)."""
        extremes = {}
        index = self._index(times)
        order = None
        if len(index) > 1 and (index[1:] < index[:-1]).any():  # never for a screened log
            order = np.argsort(index, kind="stable")
            index = index[order]
        starts, where = _groups(index)
        lengths = np.diff(np.r_[starts, len(index)])
        self._samples[where, k] += lengths
        for c, name in enumerate(self.channels):
            values = columns[name] if order is None else columns[name][order]
            low = np.minimum.reduceat(values, starts)
            if np.isnan(low).any():  # some usable seconds without a value (oil sand)
                finite = np.isfinite(values)
                self._count[where, k, c] += np.add.reduceat(finite.astype(np.int64), starts)
                low = np.minimum.reduceat(np.where(finite, values, np.inf), starts)
                high = np.maximum.reduceat(np.where(finite, values, -np.inf), starts)
                values = np.where(finite, values, 0.0)
            else:
                self._count[where, k, c] += lengths
                high = np.maximum.reduceat(values, starts)
            # Fixed-point sums (truncated to the channel's quantum) add up exactly in any
            # order, so a bin's mean does not depend on where the chunks were cut.
            fixed = (values * self._scale[c]).astype(np.int64)
            self._sum[where, k, c] += np.add.reduceat(fixed, starts)
            self._min[where, k, c] = np.minimum(self._min[where, k, c], low)
            self._max[where, k, c] = np.maximum(self._max[where, k, c], high)
            extremes[name] = (low.min(), high.max())
        return extremes

    def _bottoming_seconds(self, k: int, times: np.ndarray, flags: np.ndarray) -> None:
        if flags.any():
            np.add.at(self._bottoming[:, k], self._index(times[flags]), 1)

    def _histogram(self, p: str, stroke: np.ndarray, deflection: np.ndarray) -> None:
        cells = self.grids[p].cell(stroke, deflection)
        self._histograms[p] += np.bincount(cells, minlength=self._histograms[p].size)

    def _widen(self, width: int) -> None:
        """Merge the bins into wider ones (each old bin lies within one new bin)."""
        if width == self.width:
            return
        base = int(np.floor(self.first / width))
        old = np.arange(MAX_BINS, dtype=np.int64) + self._base
        target = (old * self.width) // width - base
        keep = target < MAX_BINS  # bins past the data so far are empty
        target = target[keep]
        starts, where = _groups(target)
        for name, empty, merge in (
            ("_min", np.inf, np.minimum),
            ("_max", -np.inf, np.maximum),
            ("_sum", 0, np.add),
            ("_count", 0, np.add),
            ("_samples", 0, np.add),
            ("_bottoming", 0, np.add),
        ):
            array = getattr(self, name)
            merged = np.full_like(array, empty)
            merged[where] = merge.reduceat(array[keep], starts, axis=0)
            setattr(self, name, merged)
        self.width, self._base = width, base

    # -- the result --------------------------------------------------------------------

    def result(self) -> EnvelopeData:
        """The envelopes so far (the accumulator can go on being fed)."""
        n = len(POSITIONS)
        if np.isnan(self.first):
            used = np.zeros(0, dtype=np.int64)
        else:
            span = min(int(np.floor(self.last / self.width)) - self._base + 1, MAX_BINS)
            used = np.flatnonzero(self._samples[:span].sum(axis=1) > 0)
        count = self._count[used]
        have = count > 0
        stats = {}
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = self._sum[used] / np.where(have, count, 1) / self._scale
        for c, name in enumerate(self.channels):
            stats[name] = {
                "min": np.where(have[..., c], self._min[used][..., c], np.nan),
                "mean": np.where(have[..., c], mean[..., c], np.nan),
                "max": np.where(have[..., c], self._max[used][..., c], np.nan),
            }
        cells = HISTOGRAM_CELLS
        return EnvelopeData(
            time_kind=self.time_kind,
            width_s=int(self.width),
            first=float(self.first),
            last=float(self.last),
            oilsand=self.oilsand,
            channels=self.channels,
            threshold_m=float(self.truck.bottoming_threshold_m),
            start=((used + self._base) * self.width).astype(float),
            stats=stats,
            samples=self._samples[used].reshape(-1, n).copy(),
            bottoming=self._bottoming[used].reshape(-1, n).copy(),
            grids=dict(self.grids),
            histograms={p: h.reshape(cells, cells).copy() for p, h in self._histograms.items()},
            windows=self._windows.result(),
            meta={"truck": self.truck.name},
        )


def _floats(values) -> np.ndarray:
    return np.asarray(values, dtype=float)


def _groups(index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start of each run of equal bin indices (times only go forward) and its bin."""
    starts = np.flatnonzero(np.r_[True, index[1:] != index[:-1]])
    return starts, index[starts]


def _join(first: tuple | None, second: tuple) -> tuple:
    if first is None:
        return second
    return np.r_[first[0], second[0]], {
        n: np.vstack([v, second[1][n]]) for n, v in first[1].items()
    }


def _since(frame: tuple, cut: float) -> tuple:
    keep = frame[0] >= cut
    return frame[0][keep], {n: v[keep] for n, v in frame[1].items()}


class _Worst:
    """The worst second of one channel so far and the seconds around it."""

    def __init__(self, name: str, channel: str, largest: bool):
        self.name, self.channel, self.largest = name, channel, largest
        self.value = np.nan
        self.at = np.nan
        self.position: str | None = None
        self.frame: tuple = (np.zeros(0), {})

    def candidate(self, seconds, ok, values, extremes):
        """The chunk's worst second if it is worse than any before (the first of equals:
        earliest, then in position order), else None. ``extremes``: each position's
        smallest and largest value of each channel in the chunk."""
        side = 1 if self.largest else 0
        found = [
            (k, p, float(extremes[p][self.channel][side]))
            for k, p in enumerate(POSITIONS)
            if p in extremes and np.isfinite(extremes[p][self.channel][side])
        ]
        if not found:
            return None
        pick = max if self.largest else min
        value = pick(v for _, _, v in found)
        worse = value > self.value if self.largest else value < self.value
        if not (np.isnan(self.value) or worse):
            return None
        best: tuple[int, int] | None = None
        for k, p, v in found:
            if v != value:
                continue
            column = _floats(values[p][self.channel])
            i = int(np.flatnonzero(ok[p] & (column == value))[0])
            if best is None or (i, k) < best:
                best = (i, k)
        assert best is not None  # ``value`` is one of ``found``
        self.value, self.at, self.position = value, float(seconds[best[0]]), POSITIONS[best[1]]
        return best

    def start(self, frame: tuple) -> None:
        self.frame = _since(frame, self.at - WINDOW_HALF_S)

    def open_until(self, first: float) -> bool:
        """Whether seconds from ``first`` on still belong in the window."""
        return self.position is not None and first <= self.at + WINDOW_HALF_S

    def extend(self, frame: tuple) -> None:
        self.frame = _join(self.frame, frame)

    def window(self) -> Window:
        assert self.position is not None  # a worst second was found
        seconds, values = self.frame
        return Window(
            self.name,
            self.channel,
            self.position,
            self.at,
            self.value,
            seconds.copy(),
            {n: v.copy() for n, v in values.items()},
        )


class _Windows:
    """The full 1 Hz seconds around the worst seconds of the log (:data:`WINDOWS`)."""

    def __init__(self, channels: tuple):
        self.channels = channels
        self._worst = {name: _Worst(name, ch, largest) for name, ch, largest in WINDOWS}
        self._tail: tuple | None = None

    def _frame(self, seconds, rows, ok, values) -> tuple:
        """Seconds and channels (seconds × positions, NaN where unusable) of some rows."""
        index = np.flatnonzero(rows)
        frame = {}
        for name in self.channels:
            frame[name] = np.stack(
                [
                    np.where(ok[p][index], _floats(values[p][name])[index], np.nan)
                    for p in POSITIONS
                ],
                axis=1,
            )
        return seconds[index], frame

    def update(self, seconds, usable, ok, values, extremes) -> None:
        """Follow a chunk (``usable`` rows, ``ok`` per position, the chain's ``values``,
        each position's ``extremes``): open a window at a new worst second, extend an open
        one, keep the seconds a later window may reach back to."""
        previous = self._tail
        for worst in self._worst.values():
            found = worst.candidate(seconds, ok, values, extremes)
            if found is not None:
                near = usable & (np.abs(seconds - worst.at) <= WINDOW_HALF_S)
                worst.start(_join(previous, self._frame(seconds, near, ok, values)))
            elif worst.open_until(seconds[usable][0]):
                near = usable & (seconds <= worst.at + WINDOW_HALF_S)
                worst.extend(self._frame(seconds, near, ok, values))
        # The seconds a window opening in a later chunk may reach back to.
        cut = seconds[usable][-1] - WINDOW_HALF_S
        recent = self._frame(seconds, usable & (seconds >= cut), ok, values)
        self._tail = _since(_join(previous, recent), cut)

    def result(self) -> dict:
        """The windows opened so far, by name."""
        return {name: w.window() for name, w in self._worst.items() if w.position is not None}
