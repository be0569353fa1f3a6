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
changes a cycle.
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
    """Forward-fill NaN rows per column, starting from ``last`` (one row)."""
    stacked = np.vstack([last[None, :], values])
    ok = ~np.isnan(stacked)
    index = np.where(ok, np.arange(len(stacked))[:, None], 0)
    np.maximum.accumulate(index, axis=0, out=index)
    return np.take_along_axis(stacked, index, axis=0)[1:]


def segment(total, pressure, speed, empty_kn: float, weight_kn: float) -> _Segments:
    """Load level, moving seconds, passes and dump ends over a stretch of a log.

    Parameters
    ----------
    total : ndarray
        Total strut force, gaps filled. [kN]
    pressure : ndarray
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
    level = _rolling(total, LEVEL_WINDOW, np.median)
    if speed is not None:
        moving = speed >= STANDING_SPEED
    else:
        change = np.abs(np.diff(pressure, axis=0, prepend=pressure[:1])).mean(axis=1)
        moving = _rolling(change, FLUCTUATION_WINDOW, np.median) > TRAVEL_FLUCTUATION_KPA
    moving = _drop_short(moving, MIN_MOVE_S)
    empty = level < empty_kn + EMPTY_FRACTION * weight_kn
    loaded = level > empty_kn + LOADED_FRACTION * weight_kn
    passes = np.array([], dtype=int)
    if n > 2 * STEP_LAG + 1:
        padded = np.pad(level, STEP_LAG, mode="edge")
        step = padded[2 * STEP_LAG :] - padded[: -2 * STEP_LAG]
        peak = _rolling(step, 2 * PASS_GAP_S + 1, np.max)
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


def _rolling(values: np.ndarray, window: int, function) -> np.ndarray:
    """``function`` over a centred window of each value (the ends repeated outward)."""
    if not len(values):
        return values
    half = window // 2
    padded = np.pad(values, (half, window - 1 - half), mode="edge")
    return function(np.lib.stride_tricks.sliding_window_view(padded, window), axis=1)


def _pass_seconds(total: np.ndarray, found: np.ndarray) -> np.ndarray:
    """The steepest second of each step found: when the bucket landed."""
    if not len(found):
        return found
    rise = np.diff(total, prepend=total[:1])
    padded = np.pad(rise, STEP_LAG, mode="constant", constant_values=-np.inf)
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * STEP_LAG + 1)[found]
    return np.unique(found - STEP_LAG + np.argmax(windows, axis=1))


def labels(seg: _Segments, a: int, b: int, loading: bool) -> tuple[np.ndarray, int]:
    """State codes of buffer seconds ``a``..``b`` and the loading's length.

    ``loading``: the cycle begins with a loading (its first pass at ``a``), which lasts
    until the truck moves off carrying load. Dumping runs, within one stop after the
    loading, from the first to the last second of fast fall.
    """
    moving, carrying = seg.moving[a:b], ~seg.empty[a:b]
    codes = np.where(
        moving,
        np.where(carrying, TRAVEL_LOADED, TRAVEL_EMPTY),
        np.where(carrying, STOPPED_LOADED, STOPPED_EMPTY),
    ).astype(np.int8)
    length = 0
    if loading:
        away = np.flatnonzero(moving & carrying)
        length = int(away[0]) if len(away) else b - a
        codes[:length] = LOADING
    falling = seg.falling[a:b] & (np.arange(b - a) >= length)
    codes[_between(falling, ~moving)] = DUMPING
    return codes, length


def _between(marks: np.ndarray, within: np.ndarray) -> np.ndarray:
    """In each run of ``within``, the seconds from its first to its last marked second."""
    out = np.zeros(len(marks) + 1, dtype=np.int64)
    index = np.flatnonzero(marks & within)
    if not len(index):
        return out[:-1] > 0
    starts, _ = _runs(within)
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
        self._numbers: list[np.ndarray] = []
        self._texts: list[tuple] = []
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
        piece = {"seconds": np.asarray(seconds, float)[keep]}
        for name, values in zip(
            _CHANNELS, (force, stroke, bottoming, g_level, tire_force), strict=True
        ):
            piece[name] = np.stack([np.asarray(values[p], float)[keep] for p in POSITIONS], 1)
        piece["filled"] = _fill(piece["force"], self._last_force)
        self._last_force = piece["filled"][-1]
        nan = np.full(len(piece["seconds"]), np.nan)
        if self.has_speed:
            piece["speed"] = nan if speed is None else np.asarray(speed, float)[keep]
            piece["speed_filled"] = _fill(piece["speed"][:, None], self._last_speed)[:, 0]
            self._last_speed = piece["speed_filled"][-1:]
        piece["payload"] = nan if payload is None else np.asarray(payload, float)[keep]
        piece["counter"] = nan if counter is None else np.asarray(counter, float)[keep]
        if counter is not None:
            self._counter(piece["seconds"], piece["counter"])
        if self._buffer is None:
            self._buffer = piece
        else:
            self._buffer = {k: np.concatenate([self._buffer[k], piece[k]]) for k in piece}
        self._scan(final=False)

    def _counter(self, seconds: np.ndarray, counter: np.ndarray) -> None:
        """Record when the log's cycle counter steps."""
        previous = np.r_[self._last_counter, counter[:-1]]
        filled = _fill(previous[:, None], np.array([np.nan]))[:, 0]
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
        seg = segment(
            buf["filled"].sum(axis=1),
            buf["filled"] / self._area,
            buf.get("speed_filled"),
            float(self._profile_empty.sum()),
            self._weight_kn,
        )
        reliable = n if final else n - MARGIN
        a = self._anchor - self._offset
        while True:
            b, cut = self._next_start(seg, a, reliable), False
            if b is None:
                if reliable - a <= MAX_CYCLE_S:
                    break
                b, cut = a + MAX_CYCLE_S, True
            if b > a:
                self._keep(self._row(seg, a, b, self._leading or cut))
            self._number += 0 if cut else 1
            a, self._leading = b, cut
        if final and a < n:
            self._keep(self._row(seg, a, n, True))
            a = n
        self._anchor = self._offset + a
        drop = max(a - MARGIN, 0)
        self._buffer = {k: v[drop:] for k, v in buf.items()}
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

    # -- one cycle -----------------------------------------------------------------------

    def _row(self, seg: _Segments, a: int, b: int, partial: bool) -> dict:
        """The row of the cycle over buffer seconds ``a``..``b``."""
        buf = self._buffer
        codes, length = labels(seg, a, b, loading=not self._leading)
        seconds = buf["seconds"][a:b]
        counts = np.bincount(codes, minlength=len(STATES))
        passes = seg.passes[(seg.passes >= a) & (seg.passes < a + length)]
        row = {
            "cycle": self._number,
            "partial": bool(partial),
            "start": float(seconds[0]),
            "end": float(seconds[-1]),
            "duration_s": float(seconds[-1] - seconds[0] + 1),
            **{f"{s}_s": int(counts[i]) for i, s in enumerate(STATES)},
            "passes": len(passes) if length else 0,
            "pass_times": [float(t) for t in buf["seconds"][passes]],
        }
        part = {k: v[a:b] for k, v in buf.items()}
        loaded = codes == TRAVEL_LOADED
        row |= self._payload(part, codes, loaded)
        row |= self._balance(part["force"][loaded])
        speed = part.get("speed")
        row["max_speed_kmh"] = _stat(np.nanmax, speed)
        row["mean_speed_kmh"] = _stat(np.nanmean, speed)
        row["log_cycle"] = _mode(part["counter"])
        row |= self._positions(part, codes, row["mean_speed_kmh"])
        row |= self._health(part["force"][loaded])
        rated = self.truck.tire.rated_tkph
        over = [p for p in POSITIONS if rated and (row[f"tkph_{p}"] or 0) > rated]
        row["tkph_over_rated"] = "+".join(over)
        return row

    def _payload(self, part: dict, codes: np.ndarray, loaded: np.ndarray) -> dict:
        """Payload from the struts over the loaded travel, the empty reference and the
        on-board channel's reading; the policy's verdict."""
        empty_travel = codes == TRAVEL_EMPTY
        source = "profile"
        reference = self._profile_empty
        if empty_travel.sum() >= MIN_EMPTY_TRAVEL_S:
            own = _mean(part["force"][empty_travel])
            if np.isfinite(own).all():
                reference, source = own, "cycle"
        elif self._previous_empty is not None:
            reference, source = self._previous_empty, "previous"
        if source == "cycle":
            self._previous_empty = reference
        out = {"payload_t": None, "onboard_payload_t": None, "payload_diff_pct": None}
        out["policy"], out["empty_reference"] = None, None
        if not loaded.any():
            return out
        mean = _mean(part["force"][loaded])
        if not np.isfinite(mean).all():
            return out
        payload = self.truck.payload_calibration * float((mean - reference).sum()) / suspension.G
        onboard = _number(_mean(part["payload"][loaded]))
        out |= {"payload_t": payload, "onboard_payload_t": onboard, "empty_reference": source}
        if onboard:
            out["payload_diff_pct"] = 100 * (payload - onboard) / onboard
        out["policy"] = policy.verdict(payload, self.target_t)
        return out

    def _balance(self, force: np.ndarray) -> dict:
        """Shares of the mean loaded-travel forces, placement, and the signed peaks."""
        names = ("front_share", "left_share", "placement", "peak_rack_kn", "peak_pitch_kn")
        out = dict.fromkeys((*names, "peak_bias_kn"))
        rows = force[np.isfinite(force).all(axis=1)]
        if not len(rows):
            return out
        mean = balance(rows.mean(axis=0))
        each = balance(rows)
        t = self.truck
        out["front_share"] = float(mean["front_share"])
        out["left_share"] = float(mean["left_share"])
        out["placement"] = policy.placement(
            out["front_share"],
            out["left_share"],
            t.ideal_front_share,
            t.ideal_left_share,
            t.front_share_tolerance,
            t.left_share_tolerance,
        )
        for key in ("rack", "pitch", "bias"):
            values = each[f"{key}_kn"]
            out[f"peak_{key}_kn"] = float(values[np.argmax(np.abs(values))])
        return out

    def _positions(self, part: dict, codes: np.ndarray, mean_speed) -> dict:
        """Per position: smallest and empty-truck stroke, bottoming, g-level, TKPH."""
        empty = codes == TRAVEL_EMPTY
        if not empty.any():
            empty = codes == STOPPED_EMPTY
        stroke = part["stroke"]
        columns = {
            "min_stroke_m": np.fmin.reduce(stroke, axis=0),
            "empty_stroke_m": _mean(stroke[empty]),
            "max_g_level": np.fmax.reduce(part["g_level"], axis=0),
            "tkph": _mean(part["tire"])
            / suspension.G
            * (np.nan if mean_speed is None else mean_speed),
        }
        bottoming = np.nansum(part["bottoming"], axis=0)
        out = {}
        for i, p in enumerate(POSITIONS):
            out[f"min_stroke_m_{p}"] = _number(columns["min_stroke_m"][i])
            out[f"empty_stroke_m_{p}"] = _number(columns["empty_stroke_m"][i])
            out[f"bottoming_s_{p}"] = int(bottoming[i])
            out[f"max_g_level_{p}"] = _number(columns["max_g_level"][i])
            out[f"tkph_{p}"] = _number(columns["tkph"][i])
        return out

    def _health(self, force: np.ndarray) -> dict:
        """Per strut over the loaded travel: mean pressure, its ratio to the axle partner
        and to the payload's ideal share, and its gas column relative to the partner's
        (from the road-induced fluctuation, ``S ∝ P/σ_P``, against the profile's gas law)."""
        pressure = force / self._area
        mean = _mean(pressure)
        total = _mean(force).sum()
        column = np.full(4, np.nan)
        if len(force) > MIN_EMPTY_TRAVEL_S:
            spread = _spread(np.diff(pressure, axis=0))
            for i, p in enumerate(POSITIONS):
                s = self.truck.strut(p)
                gas = suspension.available_stroke(
                    mean[i], s.reference_pressure_kpa, s.reference_stroke_m, s.gamma
                )
                column[i] = mean[i] / spread[i] / gas if spread[i] > 0 else np.nan
        out = {}
        for i, p in enumerate(POSITIONS):
            j = POSITIONS.index(PARTNER[p])
            out[f"travel_pressure_kpa_{p}"] = _number(mean[i])
            out[f"partner_ratio_{p}"] = _number(mean[i] / mean[j])
            out[f"payload_ratio_{p}"] = _number(mean[i] * self._area[i] / (total * self._ideal[i]))
            out[f"charge_ratio_{p}"] = _number(column[i] / column[j])
        return out

    # -- results -------------------------------------------------------------------------

    def _keep(self, row: dict) -> None:
        """Keep a cycle's row compactly."""
        numbers = [row[c] for c in _NUMBERS]
        self._numbers.append(np.array([np.nan if v is None else v for v in numbers], float))
        self._texts.append(tuple(row[c] for c in _TEXT))

    def _values(self, k: int, time_kind: str) -> list:
        """Cycle ``k``'s values in the order of :data:`COLUMNS`."""
        out = {}
        for name, value in zip(_NUMBERS, self._numbers[k].tolist(), strict=True):
            if value != value:
                out[name] = None
            elif name in _INTEGERS:
                out[name] = int(value)
            else:
                out[name] = value
        out["partial"] = bool(out["partial"])
        out["start"] = format_time(out["start"], time_kind)
        out["end"] = format_time(out["end"], time_kind)
        out |= dict(zip(_TEXT, self._texts[k], strict=True))
        out["pass_times"] = ";".join(str(format_time(t, time_kind)) for t in out["pass_times"])
        return [out[c] for c in COLUMNS]

    def iter_rows(self, time_kind: str):
        """One dict per cycle (the columns :data:`COLUMNS`), times written as ``time_kind``,
        made one at a time."""
        for k in range(len(self._numbers)):
            yield dict(zip(COLUMNS, self._values(k, time_kind), strict=True))

    def rows(self, time_kind: str) -> list[dict]:
        """Every cycle as a dict (see :meth:`iter_rows`)."""
        return list(self.iter_rows(time_kind))

    @property
    def count(self) -> int:
        """Cycles found so far."""
        return len(self._numbers)

    def _column(self, name: str) -> np.ndarray:
        """One number column over the cycles (NaN where blank)."""
        if not self._numbers:
            return np.array([])
        return np.array([v[_NUMBERS.index(name)] for v in self._numbers])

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
            "rows": [self._values(k, time_kind) for k in range(self.count)],
        }

    def _health_rows(self) -> list[dict]:
        """The columns strut health reads, one dict per cycle."""
        index = [_NUMBERS.index(c) for c in ("cycle", *_HEALTH)]
        out = []
        for values in self._numbers:
            picked = values[index].tolist()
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


def _mean(values: np.ndarray) -> np.ndarray:
    """Mean over the first axis of the finite values (NaN where there are none)."""
    finite = np.isfinite(values)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(finite, values, 0.0).sum(axis=0) / finite.sum(axis=0)


def _stat(function, values) -> float | None:
    """``function`` over the finite values, or None without any."""
    if values is None:
        return None
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(function(values)) if len(values) else None


def _number(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _mode(values: np.ndarray):
    """The most frequent finite value (the log's counter over a cycle), or None."""
    values = values[np.isfinite(values)]
    if not len(values):
        return None
    unique, counts = np.unique(values, return_counts=True)
    value = float(unique[np.argmax(counts)])
    return int(value) if value.is_integer() else value


def _spread(change: np.ndarray) -> np.ndarray:
    """Standard deviation of each column of second-to-second changes, leaving out the
    changes further than six median deviations from the median (potholes)."""
    change = change[np.isfinite(change).all(axis=1)]
    if not len(change):
        return np.full(change.shape[1], np.nan)
    deviation = np.abs(change - np.median(change, axis=0))
    kept = deviation <= 6 * np.median(deviation, axis=0)
    mean = _mean(np.where(kept, change, np.nan))
    return np.sqrt(_mean(np.where(kept, (change - mean) ** 2, np.nan)))
