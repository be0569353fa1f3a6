"""Haul cycles found in the log itself, chunk by chunk: states, passes, payload, balance.

Every second of a log is put in one of the states a payload system uses (stopped empty,
loading, travelling loaded, stopped loaded, dumping, travelling empty) from the ground
speed and the strut forces, or from the forces alone when the log has no speed channel:
loading shows as steps up while standing, dumping as a fast fall, travel as the road's
fluctuation. A cycle runs from the first pass of one loading to the first pass of the
next; the seconds before the first loading and after the last are partial cycles.

For each cycle :class:`CycleTracker` reports the seconds in each state, the loader
passes, the payload from the struts ``Σ(F − F_empty)/g`` read over the loaded travel, the
load's placement (front and left shares, rack, pitch, bias), per position the smallest
and the empty-truck stroke, bottoming seconds, largest g-level and the tire's TKPH, and
the evidence the strut-health judgement uses (:mod:`haulcli.pipeline.policy`).

The tracker keeps only the seconds since the current cycle began (and a margin before
it), so its memory does not grow with the log; every quantity it computes from a second
depends on at most :data:`MARGIN` seconds around it, so where chunks are cut never
changes a cycle. The cycles a chunk closes are measured together, each quantity for all
of them in one pass over their seconds, and each cycle's numbers are those it would have
alone, to the last bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haulcli.contract import CYCLE_COLUMNS, CYCLE_STATES, format_time
from haulcli.models import suspension
from haulcli.pipeline import policy
from haulcli.pipeline.ground import STANDING_SPEED
from haulcli.profiles import POSITIONS, Truck

#: The states, in the order of their codes.
STATES = CYCLE_STATES
STOPPED_EMPTY, LOADING, TRAVEL_LOADED, STOPPED_LOADED, DUMPING, TRAVEL_EMPTY = range(6)

#: Moving runs shorter than this count as standing (repositioning under the loader). [s]
MIN_MOVE_S = 8
#: Median window of the load level (total strut force). [s]
LEVEL_WINDOW = 5
#: Median window of the road-induced fluctuation, without a speed channel. [s]
FLUCTUATION_WINDOW = 21
#: Mean second-to-second strut-pressure change above which the truck travels. [kPa]
TRAVEL_FLUCTUATION_KPA = 120.0
#: Half the span over which a pass's step up is measured. [s]
STEP_LAG = 3
#: Smallest pass, as a fraction of the target payload's weight. [-]
PASS_STEP = 0.08
#: Two passes are at least this far apart. [s]
PASS_GAP_S = 8
#: Level below the empty truck plus this fraction of the target payload: empty. [-]
EMPTY_FRACTION = 0.1
#: Level above the empty truck plus this fraction of the target payload: loaded. [-]
LOADED_FRACTION = 0.5
#: A fall faster than this fraction of the target payload's weight a second: dumping. [1/s]
DUMP_RATE = 0.02
#: Seconds around a second that any quantity of it depends on.
MARGIN = 64
#: A cycle longer than this is cut (a truck parked for hours, a log without loading). [s]
MAX_CYCLE_S = 6 * 3600
#: Empty travel needed for a cycle's own empty reference. [s]
MIN_EMPTY_TRAVEL_S = 20
#: A counter step this close to a loading start agrees with it. [s]
COUNTER_TOLERANCE_S = 10
#: Each position's axle partner.
PARTNER = policy.PARTNER

#: Columns of ``<stem>.cycles.csv``, in order.
COLUMNS = CYCLE_COLUMNS
_CHANNELS = ("force", "stroke", "bottoming", "g_level", "tire")
# The buffer holds the per-position channels one row per position (4 × seconds), the
# others one value a second.
_WIDE = (*_CHANNELS, "filled")
# A cycle is kept as one array of its numbers and a tuple of its words, not a dict, so a
# long log's thousands of cycles take little memory.
_TEXT = ("pass_times", "policy", "empty_reference", "placement", "tkph_over_rated")
_NUMBERS = tuple(c for c in COLUMNS if c not in _TEXT)
_INTEGERS = {
    "cycle",
    "passes",
    "log_cycle",
    *(f"{s}_s" for s in STATES),
    *(f"bottoming_s_{p}" for p in POSITIONS),
}
_HEALTH = tuple(
    f"{q}_{p}"
    for q in ("charge_ratio", "partner_ratio", "payload_ratio", "empty_stroke_m")
    for p in POSITIONS
)


@dataclass
class _Segments:
    """What the segmentation finds over the buffer (indices into it)."""

    level: np.ndarray
    moving: np.ndarray
    empty: np.ndarray
    loaded: np.ndarray
    falling: np.ndarray
    passes: np.ndarray
    dump_ends: np.ndarray


def balance(forces) -> dict:
    """Load balance of strut forces LF, RF, LR, RR (arrays of the last axis 4).

    Parameters
    ----------
    forces : ndarray
        Strut forces, last axis LF, RF, LR, RR. [kN]

    Returns
    -------
    dict
        ``front_share`` and ``left_share`` of the total [-]; ``rack_kn`` (LF+RR)−(RF+LR),
        ``pitch_kn`` (LF+RF)−(LR+RR), ``bias_kn`` (LF+LR)−(RF+RR). [kN]
    """
    lf, rf, lr, rr = np.moveaxis(np.asarray(forces, dtype=float), -1, 0)
    total = lf + rf + lr + rr
    with np.errstate(invalid="ignore", divide="ignore"):
        return {
            "front_share": (lf + rf) / total,
            "left_share": (lf + lr) / total,
            **_imbalance(lf, rf, lr, rr),
        }


def _imbalance(lf, rf, lr, rr) -> dict:
    """``rack_kn``, ``pitch_kn`` and ``bias_kn`` of :func:`balance`."""
    return {
        "rack_kn": (lf + rr) - (rf + lr),
        "pitch_kn": (lf + rf) - (lr + rr),
        "bias_kn": (lf + lr) - (rf + rr),
    }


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


def _fill(values: np.ndarray, last: np.ndarray) -> np.ndarray:
    """Forward-fill NaN along each row (rows × seconds), starting from ``last`` (one
    value per row)."""
    if not np.isnan(values).any():
        return values
    stacked = np.concatenate([last[:, None], values], axis=1)
    index = np.where(np.isnan(stacked), 0, np.arange(stacked.shape[1]))
    np.maximum.accumulate(index, axis=1, out=index)
    return np.take_along_axis(stacked, index, axis=1)[:, 1:]


def segment(total, pressure, speed, empty_kn: float, weight_kn: float) -> _Segments:
    """Load level, moving seconds, passes and dump ends over a stretch of a log.

    Parameters
    ----------
    total : ndarray
        Total strut force, gaps filled. [kN]
    pressure : ndarray or None
        Strut pressures (n, 4), gaps filled; used for travel without speed. [kPa]
    speed : ndarray or None
        Ground speed, gaps filled; None: travel from the road's fluctuation. [km/h]
    empty_kn : float
        Total strut force of the empty truck. [kN]
    weight_kn : float
        Weight of the truck's nominal payload. [kN]

    Returns
    -------
    _Segments
        The load level [kN], moving, empty and loaded seconds, fast falls, the passes and
        the seconds where the truck became empty after carrying a load (indices).
    """
    n = len(total)
    level = _rolling_median(total, LEVEL_WINDOW)
    if speed is not None:
        moving = speed >= STANDING_SPEED
    else:
        change = np.abs(np.diff(pressure, axis=0, prepend=pressure[:1])).mean(axis=1)
        moving = _rolling_median(change, FLUCTUATION_WINDOW) > TRAVEL_FLUCTUATION_KPA
    moving = _drop_short(moving, MIN_MOVE_S)
    empty = level < empty_kn + EMPTY_FRACTION * weight_kn
    loaded = level > empty_kn + LOADED_FRACTION * weight_kn
    passes = np.array([], dtype=int)
    if n > 2 * STEP_LAG + 1:
        padded = np.pad(level, STEP_LAG, mode="edge")
        step = padded[2 * STEP_LAG :] - padded[: -2 * STEP_LAG]
        peak = _rolling_max(step, 2 * PASS_GAP_S + 1)
        found = np.flatnonzero((step >= PASS_STEP * weight_kn) & (step == peak))
        found = found[np.r_[True, np.diff(found) > PASS_GAP_S]] if len(found) else found
        passes = _pass_seconds(total, found)
        passes = passes[~moving[passes]]
    padded = np.pad(level, 1, mode="edge")
    falling = ~moving & ((padded[2:] - padded[:-2]) / 2 < -DUMP_RATE * weight_kn)
    starts, _ = _runs(empty)
    had_load = np.add.reduceat(loaded.astype(np.int64), starts) > 0 if n else np.array([])
    became = np.flatnonzero(empty[starts][1:] & had_load[:-1]) + 1
    return _Segments(level, moving, empty, loaded, falling, passes, starts[became])


def _padded(values: np.ndarray, window: int) -> np.ndarray:
    """``values`` with the ends repeated outward for a centred window."""
    half = window // 2
    return np.pad(values, (half, window - 1 - half), mode="edge")


def _rolling_median(values: np.ndarray, window: int) -> np.ndarray:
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
    seg: _Segments, starts: np.ndarray, ends: np.ndarray, loading: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """State codes of the buffer seconds of cycles that follow one another, and the length
    of each one's loading.

    Cycle ``i`` runs over buffer seconds ``starts[i]``..``ends[i]`` (``ends[i]`` is
    ``starts[i + 1]``); the codes cover ``starts[0]``..``ends[-1]``. ``loading[i]``: the
    cycle begins with a loading (its first pass at its start), which lasts until the
    truck moves off carrying load. Dumping runs, within one stop of a cycle after its
    loading, from the first to the last second of fast fall.
    """
    a, b = int(starts[0]), int(ends[-1])
    first, last = starts - a, ends - a
    moving, carrying = seg.moving[a:b], ~seg.empty[a:b]
    kinds = np.array([STOPPED_EMPTY, STOPPED_LOADED, TRAVEL_EMPTY, TRAVEL_LOADED], np.int8)
    codes = kinds[2 * moving.view(np.int8) + carrying.view(np.int8)]
    away = np.append(np.flatnonzero(moving & carrying), b - a)
    moved = away[np.searchsorted(away, first)]
    length = np.where(loading, np.minimum(moved, last) - first, 0)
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


class CycleTracker:
    """The haul cycles of one log, fed chunk by chunk (see the module's description).

    Parameters
    ----------
    truck : Truck
        The truck profile: areas, empty-truck forces, target payload, ideal shares.
    has_speed : bool
        Whether the log has a ground-speed channel.
    target_payload_t : float, optional
        Target payload of the 10/10/20 policy instead of the profile's. [t]
    """

    def __init__(self, truck: Truck, has_speed: bool, target_payload_t: float | None = None):
        self.truck, self.has_speed = truck, has_speed
        self.target_t = float(target_payload_t or truck.target_payload_t)
        self._area = np.array([truck.strut(p).cylinder_area_m2 for p in POSITIONS])
        self._profile_empty = np.array([truck.strut(p).empty_force_kn for p in POSITIONS])
        # The states are judged against the truck's nominal payload, whatever the policy's
        # target, so --target-payload never moves a cycle.
        self._weight_kn = truck.target_payload_t * suspension.G
        f, l_ = truck.ideal_front_share, truck.ideal_left_share
        self._ideal = np.array([f * l_, f * (1 - l_), (1 - f) * l_, (1 - f) * (1 - l_)])
        self._buffer: dict[str, np.ndarray] | None = None
        self._last_force, self._last_speed = self._profile_empty.copy(), np.array([0.0])
        self._offset = self._anchor = self._number = 0
        self._leading = True
        self._previous_empty: np.ndarray | None = None
        # The cycles' numbers, one array (cycles × _NUMBERS) per scan, stacked when read.
        self._blocks: list[np.ndarray] = []
        self._stacked = np.empty((0, len(_NUMBERS)))
        self._texts: list[tuple] = []
        # The rows as last written: time kind, cycles, values.
        self._written: tuple = (None, 0, [])
        self._counter_steps: list[np.ndarray] = []
        self._last_counter = np.nan

    # -- feeding -----------------------------------------------------------------------

    def update(
        self,
        seconds,
        speed,
        force,
        stroke,
        bottoming,
        g_level,
        tire_force,
        payload=None,
        counter=None,
        kept=None,
    ) -> None:
        """Add one chunk.

        Parameters
        ----------
        seconds : ndarray
            Time of each row. [s]
        speed : ndarray or None
            Ground speed. [km/h]
        force, stroke, bottoming, g_level, tire_force : dict
            Per position: strut force [kN], available stroke [m], bottoming flags, g-level
            [-], tire force [kN]; NaN (False) where the sample is not valid.
        payload : ndarray or None
            The on-board payload channel. [t]
        counter : ndarray or None
            The log's cycle counter. [-]
        kept : ndarray of bool, optional
            The rows the screen kept (default all).
        """
        keep = np.ones(len(seconds), bool) if kept is None else np.asarray(kept, bool)
        if not keep.any():
            return
        every = keep.all()

        def kept_rows(values):
            return np.nan if values is None else values if every else np.asarray(values)[keep]

        # The buffer grows by the chunk's kept rows: the seconds still held, then the new.
        names = ["seconds", *_WIDE, "payload", "counter"]
        names += ["speed", "speed_filled"] if self.has_speed else []
        old = self._buffer
        held = 0 if old is None else len(old["seconds"])
        size = held + int(keep.sum())
        buf, new = {}, {}
        for name in names:
            buf[name] = np.empty((len(POSITIONS), size) if name in _WIDE else size)
            if old is not None:
                buf[name][..., :held] = old[name]
            new[name] = buf[name][..., held:]
        new["seconds"][:] = kept_rows(seconds)
        for name, values in zip(
            _CHANNELS, (force, stroke, bottoming, g_level, tire_force), strict=True
        ):
            for i, p in enumerate(POSITIONS):
                new[name][i] = kept_rows(values[p])
        new["filled"][:] = _fill(new["force"], self._last_force)
        self._last_force = new["filled"][:, -1].copy()
        if self.has_speed:
            new["speed"][:] = kept_rows(speed)
            new["speed_filled"][:] = _fill(new["speed"][None], self._last_speed)[0]
            self._last_speed = new["speed_filled"][-1:].copy()
        new["payload"][:] = kept_rows(payload)
        new["counter"][:] = kept_rows(counter)
        if counter is not None:
            self._counter(new["seconds"], new["counter"])
        self._buffer = buf
        self._scan(final=False)

    def _counter(self, seconds: np.ndarray, counter: np.ndarray) -> None:
        """Record when the log's cycle counter steps."""
        previous = np.r_[self._last_counter, counter[:-1]]
        filled = _fill(previous[None], np.array([np.nan]))[0]
        steps = np.isfinite(counter) & np.isfinite(filled) & (counter != filled)
        self._counter_steps.append(seconds[steps])
        finite = counter[np.isfinite(counter)]
        if len(finite):
            self._last_counter = finite[-1]

    def finish(self) -> None:
        """The log has ended: close the cycles still open."""
        if self._buffer is not None:
            self._scan(final=True)
            self._buffer = None

    # -- finding cycles ----------------------------------------------------------------

    def _scan(self, final: bool) -> None:
        """Emit every cycle whose end is now certain; drop the seconds before the current."""
        buf = self._buffer
        n = len(buf["seconds"])
        speed = buf.get("speed_filled")
        seg = segment(
            buf["filled"].sum(axis=0),
            None if speed is not None else (buf["filled"] / self._area[:, None]).T,
            speed,
            float(self._profile_empty.sum()),
            self._weight_kn,
        )
        reliable = n if final else n - MARGIN
        a = self._anchor - self._offset
        spans = []  # (start, end, partial, loading, number) of each cycle now certain
        while True:
            b, cut = self._next_start(seg, a, reliable), False
            if b is None:
                if reliable - a <= MAX_CYCLE_S:
                    break
                b, cut = a + MAX_CYCLE_S, True
            if b > a:
                spans.append((a, b, self._leading or cut, not self._leading, self._number))
            self._number += 0 if cut else 1
            a, self._leading = b, cut
        if final and a < n:
            spans.append((a, n, True, not self._leading, self._number))
            a = n
        if spans:
            self._keep(*self._rows(seg, spans))
        self._anchor = self._offset + a
        drop = max(a - MARGIN, 0)
        self._buffer = {k: v[..., drop:] for k, v in buf.items()}
        self._offset += drop

    def _next_start(self, seg: _Segments, a: int, reliable: int) -> int | None:
        """The next loading start after buffer second ``a``: the first pass after the
        truck was last emptied; None while it is not certain."""
        if self._leading and a < len(seg.empty) and seg.empty[a]:
            emptied = a
        else:
            k = int(np.searchsorted(seg.dump_ends, a, side="right"))
            if k == len(seg.dump_ends):
                return None
            emptied = int(seg.dump_ends[k])
        j = int(np.searchsorted(seg.passes, emptied, side="left"))
        if j == len(seg.passes) or seg.passes[j] >= reliable:
            return None
        return int(seg.passes[j])

    # -- the cycles of one scan ---------------------------------------------------------
    #
    # The cycles a scan closes follow one another in the buffer; each quantity is computed
    # for all of them at once, over the seconds from the first one's start to the last
    # one's end, with per-cycle sums, extremes, medians and counts (:class:`_Cycles`).
    # A cycle's sums add its seconds in the order a sum over that cycle alone adds them,
    # so its numbers do not depend on the cycles computed with it, nor on the chunks.

    def _rows(self, seg: _Segments, spans: list[tuple]) -> tuple[np.ndarray, list[tuple]]:
        """The numbers (cycles × :data:`_NUMBERS`) and the words of back-to-back cycles
        (``spans``: buffer start, end, partial, loading, number of each)."""
        starts, ends, partial, loading, number = (np.array(c) for c in zip(*spans, strict=True))
        at, to = int(starts[0]), int(ends[-1])
        part = {k: v[..., at:to] for k, v in self._buffer.items()}
        cyc = _Cycles.spans(ends - starts)
        codes, length = labels(seg, starts, ends, loading)
        counts = cyc.count(codes, len(STATES))
        first = np.searchsorted(seg.passes, starts)
        last = np.searchsorted(seg.passes, starts + length)
        seconds = part["seconds"]
        out = {
            "cycle": number,
            "partial": partial,
            "start": seconds[cyc.first],
            "end": seconds[cyc.last],
            "duration_s": seconds[cyc.last] - seconds[cyc.first] + 1,
            **{f"{s}_s": counts[:, i] for i, s in enumerate(STATES)},
            "passes": last - first,
        }
        passes = self._buffer["seconds"][seg.passes]
        words = {"pass_times": [passes[i:j].tolist() for i, j in zip(first, last, strict=True)]}
        loaded = np.flatnonzero(codes == TRAVEL_LOADED)
        travel = cyc.subset(loaded)
        force = _pick(part["force"], loaded)
        mean = travel.mean(force)
        self._payload(cyc, travel, part, codes, loaded, mean, out, words)
        self._balance(travel, force, mean, out, words)
        speed = part.get("speed")
        if speed is None:
            out["max_speed_kmh"] = out["mean_speed_kmh"] = cyc.none(np.nan)
        else:
            moving, finite = cyc, np.isfinite(speed)
            if not finite.all():
                finite = np.flatnonzero(finite)
                moving, speed = cyc.subset(finite), _pick(speed, finite)
            out["max_speed_kmh"] = moving.reduce(np.maximum, speed)
            out["mean_speed_kmh"] = moving.pairwise_mean(speed)
        out["log_cycle"] = cyc.mode(part["counter"])
        self._positions(cyc, part, codes, out["mean_speed_kmh"], out)
        self._health(travel, force, mean, out)
        rated = self.truck.tire.rated_tkph
        over = np.stack([out[f"tkph_{p}"] > rated if rated else cyc.none() for p in POSITIONS], 1)
        words["tkph_over_rated"] = [
            "+".join(p for p, o in zip(POSITIONS, row, strict=True) if o) for row in over.tolist()
        ]
        numbers = np.column_stack([np.asarray(out[c], float) for c in _NUMBERS])
        return numbers, list(zip(*(words[c] for c in _TEXT), strict=True))

    def _payload(self, cyc, travel, part, codes, loaded, mean, out: dict, words: dict) -> None:
        """Payload from the struts over the loaded travel (the seconds in ``loaded``,
        grouped as ``travel``, their ``mean`` forces), the empty reference and the
        on-board channel's reading; the policy's verdict."""
        empty_travel = np.flatnonzero(codes == TRAVEL_EMPTY)
        alone = cyc.subset(empty_travel)
        own = alone.mean(_pick(part["force"], empty_travel))
        enough = alone.sizes >= MIN_EMPTY_TRAVEL_S
        mine = enough & np.isfinite(own).all(axis=1)
        # Without enough empty travel, the latest cycle with its own reference (of this
        # scan or an earlier one) lends it.
        latest = np.maximum.accumulate(np.where(mine, np.arange(cyc.k), -1))
        latest = np.r_[-1, latest[:-1]]
        reference = np.where(mine[:, None], own, self._profile_empty)
        source = np.where(mine, "cycle", "profile").astype(object)
        lent = ~enough & (latest >= 0)
        reference[lent] = own[latest[lent]]
        source[lent] = "previous"
        if self._previous_empty is not None:
            lent = ~enough & (latest < 0)
            reference[lent] = self._previous_empty
            source[lent] = "previous"
        if mine.any():
            self._previous_empty = own[np.flatnonzero(mine)[-1]].copy()
        ok = (travel.sizes > 0) & np.isfinite(mean).all(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            payload = self.truck.payload_calibration * (mean - reference).sum(axis=1)
            payload = np.where(ok, payload / suspension.G, np.nan)
            onboard = _finite(travel.pairwise_mean(_pick(part["payload"], loaded)))
            onboard = np.where(ok, onboard, np.nan)
            out["payload_diff_pct"] = np.where(
                onboard != 0, 100 * (payload - onboard) / onboard, np.nan
            )
        out["payload_t"], out["onboard_payload_t"] = payload, onboard
        words["policy"] = [
            policy.verdict(p, self.target_t) if p == p else None for p in payload.tolist()
        ]
        words["empty_reference"] = np.where(ok, source, None).tolist()

    def _balance(self, travel, force, mean, out: dict, words: dict) -> None:
        """Shares of the mean loaded-travel forces (``force``, seconds grouped as
        ``travel``, their ``mean``) over the seconds with all four, placement, and the
        signed peaks."""
        rows = _all_finite(force)
        if not rows.all():
            rows = np.flatnonzero(rows)
            travel, force = travel.subset(rows), _pick(force, rows)
            mean = travel.mean(force)
        some = travel.sizes > 0
        mean = balance(mean)
        for key in ("front_share", "left_share"):
            out[key] = np.where(some, mean[key], np.nan)
        t = self.truck
        words["placement"] = [
            policy.placement(
                f,
                l_,
                t.ideal_front_share,
                t.ideal_left_share,
                t.front_share_tolerance,
                t.left_share_tolerance,
            )
            if s
            else None
            for f, l_, s in zip(
                out["front_share"].tolist(), out["left_share"].tolist(), some, strict=True
            )
        ]
        each = _imbalance(*force)
        for key in ("rack", "pitch", "bias"):
            values = each[f"{key}_kn"]
            out[f"peak_{key}_kn"] = travel.at(values, travel.first_largest(np.abs(values)))

    def _positions(self, cyc, part, codes, mean_speed, out: dict) -> None:
        """Per position: smallest and empty-truck stroke, bottoming, g-level, TKPH."""
        empty = codes == TRAVEL_EMPTY
        empty = np.where(cyc.expand(cyc.count(empty) > 0), empty, codes == STOPPED_EMPTY)
        empty = np.flatnonzero(empty)
        columns = {
            "min_stroke_m": cyc.reduce(np.fmin, part["stroke"]),
            "empty_stroke_m": cyc.subset(empty).mean(_pick(part["stroke"], empty)),
            "max_g_level": cyc.reduce(np.fmax, part["g_level"]),
            "tkph": cyc.mean(part["tire"]) / suspension.G * mean_speed[:, None],
        }
        bottoming = cyc.count_flags(part["bottoming"])
        for i, p in enumerate(POSITIONS):
            for name, values in columns.items():
                out[f"{name}_{p}"] = _finite(values[:, i])
            out[f"bottoming_s_{p}"] = bottoming[:, i]

    def _health(self, travel, force, mean_force, out: dict) -> None:
        """Per strut over the loaded travel (``force``, seconds grouped as ``travel``,
        their ``mean_force``): mean pressure, its ratio to the axle partner and to the
        payload's ideal share, and its gas column relative to the partner's (from the
        road-induced fluctuation, ``S ∝ P/σ_P``, against the profile's gas law)."""
        pressure = force / self._area[:, None]
        mean = travel.mean(pressure)
        total = mean_force.sum(axis=1)
        spread = _spreads(pressure, travel, travel.sizes > MIN_EMPTY_TRAVEL_S)
        column = np.full((travel.k, 4), np.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            for i, p in enumerate(POSITIONS):
                s = self.truck.strut(p)
                gas = suspension.available_stroke(
                    mean[:, i], s.reference_pressure_kpa, s.reference_stroke_m, s.gamma
                )
                column[:, i] = np.where(spread[:, i] > 0, mean[:, i] / spread[:, i] / gas, np.nan)
            for i, p in enumerate(POSITIONS):
                j = POSITIONS.index(PARTNER[p])
                out[f"travel_pressure_kpa_{p}"] = _finite(mean[:, i])
                out[f"partner_ratio_{p}"] = _finite(mean[:, i] / mean[:, j])
                share = mean[:, i] * self._area[i] / (total * self._ideal[i])
                out[f"payload_ratio_{p}"] = _finite(share)
                out[f"charge_ratio_{p}"] = _finite(column[:, i] / column[:, j])

    # -- results -------------------------------------------------------------------------

    def _keep(self, numbers: np.ndarray, texts: list[tuple]) -> None:
        """Keep a scan's cycles compactly."""
        self._blocks.append(numbers)
        self._texts.extend(texts)

    def _table(self) -> np.ndarray:
        """The numbers of every cycle so far (cycles × :data:`_NUMBERS`, NaN where blank)."""
        if len(self._stacked) != len(self._texts):
            self._stacked = np.vstack([self._stacked, *self._blocks])
            self._blocks = []
        return self._stacked

    def _values(self, first: int, last: int, time_kind: str) -> list[list]:
        """The values of cycles ``first``..``last`` in the order of :data:`COLUMNS`, one
        list per cycle: blank as None, counts as int, times written as ``time_kind``."""
        if first >= last:
            return []
        numbers = self._table()[first:last]
        columns = {}
        for j, name in enumerate(_NUMBERS):
            values = numbers[:, j].tolist()
            if name in _INTEGERS:
                columns[name] = [None if v != v else int(v) for v in values]
            else:
                columns[name] = [None if v != v else v for v in values]
        columns["partial"] = [bool(v) for v in columns["partial"]]
        for name in ("start", "end"):
            columns[name] = [format_time(v, time_kind) for v in columns[name]]
        columns |= dict(zip(_TEXT, zip(*self._texts[first:last], strict=True), strict=True))
        columns["pass_times"] = [
            ";".join(str(format_time(t, time_kind)) for t in times)
            for times in columns["pass_times"]
        ]
        return [list(row) for row in zip(*(columns[c] for c in COLUMNS), strict=True)]

    def _all_values(self, time_kind: str) -> list[list]:
        """Every cycle's values (see :meth:`_values`), kept for the rows asked next."""
        kind, count, values = self._written
        if kind != time_kind or count != self.count:
            values = self._values(0, self.count, time_kind)
            self._written = (time_kind, self.count, values)
        return values

    def iter_rows(self, time_kind: str):
        """One dict per cycle (the columns :data:`COLUMNS`), times written as ``time_kind``,
        made a few at a time (or taken from the summary's table)."""
        kind, count, values = self._written
        if kind == time_kind and count == self.count:
            for row in values:
                yield dict(zip(COLUMNS, row, strict=True))
            return
        for first in range(0, self.count, 256):
            for row in self._values(first, min(first + 256, self.count), time_kind):
                yield dict(zip(COLUMNS, row, strict=True))

    def rows(self, time_kind: str) -> list[dict]:
        """Every cycle as a dict (see :meth:`iter_rows`)."""
        return list(self.iter_rows(time_kind))

    @property
    def count(self) -> int:
        """Cycles found so far."""
        return len(self._texts)

    def _column(self, name: str) -> np.ndarray:
        """One number column over the cycles (NaN where blank)."""
        return self._table()[:, _NUMBERS.index(name)].copy()

    def summary(self, time_kind: str) -> dict:
        """The cycles section of the summary: counts, payload, policy, placement, struts,
        TKPH, the log's counter against the loading starts, and the cycles as a table."""
        col = self._column
        cycle = col("cycle").astype(int)
        payload, onboard = col("payload_t"), col("onboard_payload_t")
        light = [
            {"loading_s": s, "payload_t": None if p != p else p}
            for s, p in zip(col("loading_s"), payload, strict=True)
        ]
        loads = policy.counted_loads(light)
        both = np.isfinite(payload) & np.isfinite(onboard) & (onboard != 0)
        diff = None
        if both.any():
            diff = float(100 * (payload[both].sum() - onboard[both].sum()) / onboard[both].sum())
        texts = dict(zip(_TEXT, zip(*self._texts, strict=True), strict=True)) if self._texts else {}
        partial = col("partial").astype(bool)
        return {
            "count": self.count,
            "whole": int((~partial).sum()),
            "partial": int(partial.sum()),
            "seconds": {s: int(col(f"{s}_s").sum()) for s in STATES},
            "payload": {
                "loads": len(loads),
                "mean_t": float(np.mean(loads)) if loads else None,
                "min_t": float(np.min(loads)) if loads else None,
                "max_t": float(np.max(loads)) if loads else None,
                "onboard_cycles": int(both.sum()),
                "onboard_diff_pct": diff,
            },
            "policy": policy.payload_policy(loads, self.target_t),
            "badly_placed": [
                int(c)
                for c, t in zip(cycle, texts.get("placement", ()), strict=True)
                if t not in (None, "ok")
            ],
            "struts": policy.strut_health(self._health_rows(), self.truck.strut_band),
            "tkph": {
                "rated": self.truck.tire.rated_tkph,
                "max": {p: _stat(np.max, col(f"tkph_{p}")) for p in POSITIONS},
                "over_rated": [
                    int(c)
                    for c, t in zip(cycle, texts.get("tkph_over_rated", ()), strict=True)
                    if t
                ],
            },
            "log_counter": self._counter_agreement(),
            "columns": list(COLUMNS),
            "rows": list(self._all_values(time_kind)),
        }

    def _health_rows(self) -> list[dict]:
        """The columns strut health reads, one dict per cycle."""
        index = [_NUMBERS.index(c) for c in ("cycle", *_HEALTH)]
        out = []
        for picked in self._table()[:, index].tolist():
            row = {
                k: None if v != v else v for k, v in zip(("cycle", *_HEALTH), picked, strict=True)
            }
            row["cycle"] = int(row["cycle"])
            out.append(row)
        return out

    def _counter_agreement(self) -> dict | None:
        """How many loading starts the log's counter steps at (within the tolerance)."""
        if not self._counter_steps:
            return None
        steps = np.sort(np.concatenate(self._counter_steps))
        starts = self._column("start")[self._column("loading_s") > 0]
        agree = 0
        if len(steps) and len(starts):
            k = np.clip(np.searchsorted(steps, starts), 1, len(steps))
            near = np.minimum(
                np.abs(steps[k - 1] - starts), np.abs(steps[np.minimum(k, len(steps) - 1)] - starts)
            )
            agree = int((near <= COUNTER_TOLERANCE_S).sum())
        return {
            "steps": len(steps),
            "loading_starts": len(starts),
            "agreeing": agree,
            "tolerance_s": COUNTER_TOLERANCE_S,
        }


class _Cycles:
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
    def spans(cls, lengths: np.ndarray) -> _Cycles:
        """Cycles of ``lengths`` seconds each, one after another."""
        return cls(np.repeat(np.arange(len(lengths)), lengths), len(lengths), lengths)

    def subset(self, at: np.ndarray) -> _Cycles:
        """The seconds ``at`` (indices, ascending)."""
        return _Cycles(_pick(self.ids, at), self.k)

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
        merged = _Cycles(ids[first], self.k)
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


def _medians(values: np.ndarray, cycles: _Cycles) -> tuple[np.ndarray, np.ndarray]:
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
            ids, where, picked = _pick(ids, mine), _pick(where, mine), _pick(values, mine)
        group = np.flatnonzero(chosen)
        length = int(sizes[group].max())
        slot = (np.cumsum(chosen) - 1)[ids] * length + where
        block = np.full((width, len(group) * length), np.inf)
        for i in range(width):
            block[i][slot] = picked[i]
        block = block.reshape(width, len(group), length)
        block.sort(axis=-1)
        middle = _middle(block, sizes[group])
        block = np.abs(block - middle[..., None])  # +inf stays last
        block.sort(axis=-1)
        median[group], spread[group] = middle.T, _middle(block, sizes[group]).T
    return median, spread


def _spreads(pressure: np.ndarray, cycles: _Cycles, eligible: np.ndarray) -> np.ndarray:
    """Per cycle that is ``eligible``, the standard deviation of each row of the
    second-to-second changes of ``pressure`` (rows × seconds, grouped as ``cycles``),
    leaving out the changes further than six median deviations from the median
    (potholes); NaN for the other cycles (cycles × rows)."""
    ids = cycles.ids
    change = np.diff(pressure, axis=1)
    keep = (ids[1:] == ids[:-1]) & eligible[ids[1:]] & _all_finite(change)
    keep = np.flatnonzero(keep)
    change, cycles = _pick(change, keep), _Cycles(_pick(ids[1:], keep), cycles.k)
    median, deviation = _medians(change, cycles)
    kept = np.abs(change - cycles.expand(median)) <= 6 * cycles.expand(deviation)
    count = np.stack([cycles.count(row) for row in kept], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = cycles.sum(change, kept) / count
        square = (change - cycles.expand(mean)) ** 2
        if not np.isfinite(square[kept]).all():
            return np.sqrt(cycles.mean(square, kept))
        return np.sqrt(cycles.sum(square, kept) / count)


def _pick(values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The seconds ``at`` (indices) of ``values`` (seconds, or rows × seconds)."""
    return np.take(values, at, axis=-1)


def _all_finite(values: np.ndarray) -> np.ndarray:
    """The seconds where every row of ``values`` (rows × seconds) is finite."""
    out = np.isfinite(values[0])
    for row in values[1:]:
        out &= np.isfinite(row)
    return out


def _stat(function, values) -> float | None:
    """``function`` over the finite values, or None without any."""
    if values is None:
        return None
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(function(values)) if len(values) else None


def _finite(values: np.ndarray) -> np.ndarray:
    """``values`` with NaN where they are not finite (blank in the cycle rows)."""
    return np.where(np.isfinite(values), values, np.nan)
