"""A trend export analysed as what it is: intervals, each a summary of its seconds.

A trend row gives a strut pressure's minimum, maximum, mean and median over an interval
(:mod:`haulcli.io.trend`), not its seconds. What follows from that, and only that:

- **Monotone quantities.** Strut force [5.9], available stroke [3.3], strut travel and
  suspension strain [5.1], tire force, g-level, deflection, footprint and strain
  [3.1]–[3.10] are each a monotone function of the pressure alone (stroke falls as the
  pressure rises; it is capped at full extension, still monotone). So each one's
  minimum and maximum over the interval follow *exactly* from the pressure's Min and
  Max: ``q_min = min(q(P_min), q(P_max))`` and ``q_max = max(...)`` (the stroke's minimum
  from the pressure's maximum). The composite strain of rigid ground, suspension plus
  tire strain, is a sum of two increasing functions: monotone too.
- **Means.** The interval's mean of a quantity is *not* known (a mean of a nonlinear
  function is not the function of the mean); the ``_mean`` columns hold the quantity
  *at the interval's mean pressure*, and are labelled so in the table's metadata.
- **Bottoming** is *reached in the interval* when the stroke at the interval's Max
  pressure is under the threshold: the number of intervals is counted, never seconds.
- **Not said at all**: the damping characteristics (secant stiffness and damping
  ratio need the second-to-second state), the frame's rack and pitch (the four
  positions' extremes need not fall on the same second), fatigue (a rainflow count needs
  the load's reversals, which a trend row hides), road segments.
- **Oil sand** (an approximation): sinkage, deflection on sand, contact area and ground
  stress [4.1]–[4.12] are monotone in the tire force at a given loading cycle n, so their
  extremes follow from the force's as above. The Burgers ground strain [6.14]–[6.15]
  has memory below the interval, which the export does not keep: an interval whose mean
  ground speed is under the standing speed stands, and a run of standing intervals is
  one stop whose Burgers recursion runs *at the interval step on the interval's mean
  stress*; a moving interval loads fresh ground for one second, as a moving second does
  (thesis §6.3.2), at its min, mean and max stress. Its error against the 1 Hz model is
  measured in the tests (docs/model.md, "Trend exports").
- **Haul cycles** from the intervals' total strut force (its two levels learned as for
  a 1 Hz log, :func:`~haulcli.pipeline.cycles.levels.otsu`): a cycle runs from one
  loaded run of intervals to the next (missing intervals, or an interval missing a
  strut, never split a run; a cycle holding them is partial and its load not counted).
  Its payload is weighed only on intervals loaded throughout against intervals empty
  throughout, so no interval holding part of a loading or a dump weighs; a cycle with
  none has no payload. Only where the intervals are short enough to see a loading and a
  dump apart (:data:`MAX_CYCLE_INTERVAL_S`); else none, and the summary says why.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from haulcli import contract
from haulcli.models import oilsand, suspension
from haulcli.pipeline import chain
from haulcli.pipeline.ground import STANDING_SPEED
from haulcli.profiles import POSITIONS, Truck

#: Rigid-ground quantities of the interval table, each monotone in the pressure alone.
MONOTONE = (
    "pressure_kpa",
    "strut_force_kn",
    "stroke_m",
    "strut_travel_m",
    "suspension_strain",
    "tire_force_kn",
    "g_level",
    "tire_deflection_m",
    "footprint_m2",
    "tire_strain",
    "total_strain",
)
#: Oil-sand quantities monotone in the tire force at a given loading cycle n.
OILSAND_MONOTONE = (
    "sinkage_m",
    "tire_deflection_oilsand_m",
    "contact_area_m2",
    "ground_stress_kpa",
)
#: The Burgers ground strain's columns: with memory on standing intervals (only the
#: value at the interval's end, in ``_mean``), fresh ground on moving ones.
BURGERS = (
    "ground_strain_elastic",
    "ground_strain_delayed",
    "ground_strain_permanent",
    "ground_strain_total",
    "rut_depth_m",
)
#: Longest interval at which haul cycles are looked for: loading and dumping take a few
#: minutes, so a longer interval holds both, or a whole cycle. [s]
MAX_CYCLE_INTERVAL_S = 300.0
#: Ground speed of haul travel, for the intervals a payload is taken over. [km/h]
HAUL_SPEED = 5.0
#: An interval step this much longer than the export's is a gap: a stop ends there. [-]
GAP_FACTOR = 1.5
#: Fewest intervals on each side of the load threshold for the levels to be learned.
MIN_SIDE_INTERVALS = 3
#: What can and cannot be said at an interval's resolution (the summary's ``resolution``).
CANNOT = (
    "per-second values (a trend row summarises its interval)",
    "the interval mean of any quantity but the pressure (the _mean columns are at the "
    "mean pressure)",
    "damping (secant stiffness, damping ratio)",
    "bottoming seconds and events of more than one interval (bottoming is counted in intervals)",
    "load balance, rack and pitch (the positions' extremes need not share a second)",
    "fatigue (a rainflow count needs the load's reversals)",
    "road segments",
)


@dataclass
class IntervalResult:
    """Everything the intervals of one trend export gave."""

    table: object
    """The interval table (a pyarrow Table: :func:`interval_schema`)."""
    events: list[dict]
    positions: dict
    cycles: object | None
    """A :class:`~haulcli.pipeline.cycles.table.CycleTable`, or None where cycles were
    not looked for."""
    cycles_note: str | None
    levels: dict | None
    standing_intervals: int = 0
    resolution: dict = field(default_factory=dict)


def _pair(low, high):
    """Elementwise (min, max) of a monotone function's values at the two ends."""
    with np.errstate(invalid="ignore"):
        return np.fmin(low, high), np.fmax(low, high)


def rigid(channel, strut, truck: Truck) -> dict:
    """Each :data:`MONOTONE` quantity's ``_min``, ``_mean`` (at the mean pressure) and
    ``_max`` over one position's intervals (``channel``: a
    :class:`~haulcli.io.trend.Channel`, kPa), and ``bottoming_reached``."""
    at = {s: chain.rigid_ground(getattr(channel, s), strut, truck) for s in ("min", "mean", "max")}
    for values in at.values():
        values["total_strain"] = chain.total_strain(values, truck)
    out = {}
    for q in MONOTONE:
        low, high = _pair(at["min"][q], at["max"][q])
        out[f"{q}_min"], out[f"{q}_mean"], out[f"{q}_max"] = low, at["mean"][q], high
    stroke = out["stroke_m_min"]
    with np.errstate(invalid="ignore"):
        out["bottoming_reached"] = np.where(
            np.isnan(stroke), np.nan, stroke < truck.bottoming_threshold_m
        )
    return out


def standing_of(log, ground_mode: str | None) -> np.ndarray:
    """Which intervals stand: mean ground speed under :data:`STANDING_SPEED` (where it is
    missing, or without a speed parameter, ``ground_mode`` says)."""
    fallback = ground_mode == "standing"
    if "speed" not in log.channels:
        return np.full(len(log), fallback)
    speed = log.channels["speed"].mean
    with np.errstate(invalid="ignore"):
        return np.where(np.isnan(speed), fallback, speed < STANDING_SPEED)


def _stops(log, standing: np.ndarray) -> np.ndarray:
    """Each interval's stop number (runs of standing intervals; a gap ends a run), -1
    where moving."""
    gap = np.r_[True, np.diff(log.start) > GAP_FACTOR * log.interval_s]
    begins = standing & (gap | ~np.r_[False, standing[:-1]])
    stop = np.cumsum(begins) - 1
    return np.where(standing, stop, -1)


def oilsand_ground(forces: dict, log, stops: np.ndarray, truck: Truck, ground, passes: int):
    """The oil-sand columns of one position from its tire forces (``min``, ``mean``,
    ``max`` per interval [kN]): the monotone quantities' ranges, and the Burgers strain
    (:mod:`the module docstring <haulcli.pipeline.intervals>`)."""
    standing = stops >= 0
    # Loading cycle n: the pass when moving; the stop's seconds at the interval's end.
    ends = log.start + log.length_s
    first = np.full(len(stops), np.nan)
    if standing.any():
        # Each stop's first interval (in time order) starts it.
        still = np.flatnonzero(standing)
        _, lead, which = np.unique(stops[still], return_index=True, return_inverse=True)
        first[still] = np.asarray(log.start, float)[still[lead]][which.reshape(-1)]
    cycle = np.where(standing, ends - first, float(passes))
    at = {s: chain.oilsand_ground(forces[s], cycle, truck, ground) for s in forces}
    out = {}
    for q in OILSAND_MONOTONE:
        low, high = _pair(at["min"][q], at["max"][q])
        out[f"{q}_min"], out[f"{q}_mean"], out[f"{q}_max"] = low, at["mean"][q], high
    burgers = ground.burgers(None)
    moving = {
        s: oilsand.burgers_creep(at[s]["ground_stress_kpa"], 1.0, **burgers)
        for s in ("min", "mean", "max")
    }
    parts = {}
    for s, strain in moving.items():
        area = at[s]["contact_area_m2"]
        elastic, delayed, permanent = (np.asarray(x, float).copy() for x in strain)
        parts[s] = [elastic, delayed, permanent, area]
    mean = parts["mean"]
    stress = at["mean"]["ground_stress_kpa"]
    for stop in np.unique(stops[standing]):
        rows = np.flatnonzero(stops == stop)
        good = rows[np.isfinite(stress[rows])]
        if not good.size:
            continue
        strain = oilsand.burgers_strain(stress[good], log.length_s[good], 0.0, 0.0, **burgers)
        mean[1][good], mean[2][good] = strain.delayed, strain.permanent
    for s, (elastic, delayed, permanent, area) in parts.items():
        values = chain.ground_strain(elastic, delayed, permanent, area)
        if s != "mean":  # no memory below the interval: a standing one's range is unknown
            for q in BURGERS[1:]:
                values[q] = np.where(standing, np.nan, values[q])
        for q in BURGERS:
            out[f"{q}_{s}"] = values[q]
    lo, hi = _pair(out["ground_strain_elastic_min"], out["ground_strain_elastic_max"])
    out["ground_strain_elastic_min"], out["ground_strain_elastic_max"] = lo, hi
    for q in BURGERS[1:]:
        lo, hi = _pair(out[f"{q}_min"], out[f"{q}_max"])
        out[f"{q}_min"], out[f"{q}_max"] = lo, hi
    return out


def columns(oil_sand: bool) -> list[str]:
    """The interval table's columns, in order."""
    names = ["time", "interval_s", "position", "samples"]
    quantities = list(MONOTONE)
    if oil_sand:
        quantities += [*OILSAND_MONOTONE, *BURGERS]
    names += [f"{q}_{s}" for q in quantities for s in ("min", "mean", "max")]
    names.append("bottoming_reached")
    if oil_sand:
        names.append("standing")
    return names


def interval_schema(time_kind: str, oil_sand: bool):
    """The Arrow schema of ``<stem>.intervals.parquet``: ``time`` as the per-second
    table's (``timestamp[ms, UTC]`` or float seconds), ``position`` text, ``samples``
    int64 (the pressure rows' Samples; null where the export has none), the booleans
    bool, the rest float64; null where the interval has no value."""
    import pyarrow as pa

    time = contract.time_type(time_kind)
    kinds = {"time": time, "position": pa.string(), "samples": pa.int64()}
    kinds |= {"bottoming_reached": pa.bool_(), "standing": pa.bool_()}
    return pa.schema([(c, kinds.get(c, pa.float64())) for c in columns(oil_sand)])


def analyze(log, truck: Truck, options, reference: dict | None = None) -> IntervalResult:
    """Analyse the intervals of a :class:`~haulcli.io.trend.TrendLog` (``options`` an
    :class:`~haulcli.pipeline.Options`)."""

    from haulcli.profiles import load_ground

    oil_sand = options.ground == "oilsand"
    ground = options.ground_profile or (load_ground() if oil_sand else None)
    standing = standing_of(log, options.ground_mode) if oil_sand else np.zeros(len(log), bool)
    stops = _stops(log, standing)
    per: dict[str, dict] = {}
    for p in log.positions:
        strut = truck.strut(p)
        values = rigid(log.channels[p], strut, truck)
        if oil_sand:
            forces = {s: values[f"tire_force_kn_{s}"] for s in ("min", "mean", "max")}
            values |= oilsand_ground(forces, log, stops, truck, ground, options.passes)
        values["samples"] = log.channels[p].samples
        if oil_sand:
            values["standing"] = np.where(np.isnan(values["pressure_kpa_mean"]), np.nan, standing)
        per[p] = values
    events = _events(log, per)
    positions = {p: _position_summary(log, per.get(p), oil_sand) for p in POSITIONS}
    cycles, note, levels = _cycles(log, per, truck, options)
    table = _table(log, per, oil_sand)  # the last: it takes the values out of per
    return IntervalResult(
        table,
        events,
        positions,
        cycles,
        note,
        levels,
        int(standing.sum()),
        _resolution(log, oil_sand, note, cycles),
    )


def _table(log, per: dict, oil_sand: bool):
    """The interval table: one row per interval and position with a pressure, ordered by
    time then LF, RF, LR, RR. Each quantity's values are taken out of ``per`` as its
    column is made, so the table and the values it is made of are not held at once (a
    year of one-minute intervals: 2 million rows)."""
    import pyarrow as pa

    names = columns(oil_sand)
    schema = interval_schema(log.time_kind, oil_sand)
    n, positions = len(log), list(per)
    k = len(positions)
    has = np.column_stack([np.isfinite(per[p]["pressure_kpa_mean"]) for p in positions])
    keep = has.reshape(-1)  # interval-major: time then position
    arrays = []
    for name in names:
        if name == "time":
            values = np.repeat(log.start, k)[keep]
            if log.time_kind == "timestamp":
                ms = np.round(values * 1000).astype(np.int64)
                array = pa.array(ms, pa.int64()).cast(schema.field("time").type)
            else:
                array = pa.array(values, pa.float64())
        elif name == "interval_s":
            array = pa.array(np.repeat(log.length_s, k)[keep], pa.float64())
        elif name == "position":
            array = pa.array(np.tile(np.array(positions, dtype=object), n)[keep], pa.string())
        else:
            stacked = np.column_stack([np.asarray(per[p].pop(name), float) for p in positions])
            values = stacked.reshape(-1)[keep]
            blank = np.isnan(values)
            kind = schema.field(name).type
            if pa.types.is_boolean(kind):
                array = pa.array(np.where(blank, 0, values) != 0, mask=blank)
            elif pa.types.is_integer(kind):
                array = pa.array(np.where(blank, 0, values).astype(np.int64), mask=blank)
            else:
                array = pa.array(values, pa.float64(), from_pandas=True)
        arrays.append(array)
    return pa.Table.from_arrays(arrays, schema=schema)


def _events(log, per: dict) -> list[dict]:
    """One bottoming row per interval and position in which bottoming was reached."""
    payload = log.channels.get("payload")
    speed = log.channels.get("speed")
    rows = []
    for p, values in per.items():
        for i in np.flatnonzero(values["bottoming_reached"] == 1):
            start = float(log.start[i])
            length = float(log.length_s[i])
            rows.append(
                {
                    "position": p,
                    "start": contract.format_time(start, log.time_kind),
                    "end": contract.format_time(start + length - 1.0, log.time_kind),
                    "duration_s": length,
                    "seconds": None,
                    "min_stroke_m": float(values["stroke_m_min"][i]),
                    "peak_pressure_kpa": float(values["pressure_kpa_max"][i]),
                    "cycle": None,
                    "onboard_payload_t": _finite(payload.mean[i]) if payload is not None else None,
                    "speed_kmh": _finite(speed.mean[i]) if speed is not None else None,
                }
            )
    rows.sort(key=lambda r: (r["start"], POSITIONS.index(r["position"])))
    return rows


def _finite(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _extreme(log, values, pick) -> tuple[float | None, object]:
    """(value, when) of the extreme ``pick`` (np.nanargmin/argmax) of ``values``."""
    if values is None or not np.isfinite(values).any():
        return None, None
    i = int(pick(values))
    return float(values[i]), contract.format_time(float(log.start[i]), log.time_kind)


def _position_summary(log, values: dict | None, oil_sand: bool) -> dict:
    """One position's extremes over the intervals (each with ``<name>_at``, the start of
    its interval) and its bottoming intervals."""
    out: dict = {
        "intervals": 0 if values is None else int(np.isfinite(values["pressure_kpa_mean"]).sum())
    }
    wanted: list[tuple[str, str, Callable]] = [
        ("min_stroke_m", "stroke_m_min", np.nanargmin),
        ("max_pressure_kpa", "pressure_kpa_max", np.nanargmax),
        ("max_g_level", "g_level_max", np.nanargmax),
        ("max_suspension_strain", "suspension_strain_max", np.nanargmax),
        ("max_tire_strain", "tire_strain_max", np.nanargmax),
        ("max_total_strain", "total_strain_max", np.nanargmax),
    ]
    if oil_sand:
        wanted += [
            ("max_sinkage_m", "sinkage_m_max", np.nanargmax),
            ("max_ground_stress_kpa", "ground_stress_kpa_max", np.nanargmax),
            ("max_ground_strain_permanent", "ground_strain_permanent_mean", np.nanargmax),
            ("max_rut_depth_m", "rut_depth_m_mean", np.nanargmax),
        ]
    for key, column, pick in wanted:
        value, when = _extreme(log, None if values is None else values[column], pick)
        out[key], out[f"{key}_at"] = value, when
    reached = 0 if values is None else int((values["bottoming_reached"] == 1).sum())
    out["bottoming_intervals"] = reached
    return out


def _resolution(log, oil_sand: bool, note: str | None, cycles=None) -> dict:
    """What the summary can and cannot say at this resolution."""
    can = [
        "each monotone quantity's minimum and maximum per interval, exactly (from the "
        "pressure's Min and Max)",
        "bottoming reached in an interval (the stroke at its Max pressure)",
    ]
    if note is None:
        can.append("haul cycles and their payload, from the intervals' mean strut forces")
    cannot = list(CANNOT)
    if note is not None:
        cannot.append(f"haul cycles: {note}")
    if cycles is not None and cycles.count:
        untold = int(np.isnan(cycles.column("payload_t")).sum())
        if untold:
            cannot.append(
                f"the payload of {untold} of {cycles.count} cycles: none of their intervals "
                f"is loaded throughout (their loaded haul is shorter than "
                f"{log.interval_s:g} s intervals can show)"
            )
    if oil_sand:
        can.append(
            "sinkage, contact area and ground stress ranges per interval; the Burgers "
            "strain as an approximation (standing stops at the interval step on the mean "
            "stress)"
        )
        cannot.append("the Burgers memory below an interval")
    return {
        "kind": "intervals",
        "interval_s": float(log.interval_s),
        "intervals": len(log),
        "can": can,
        "cannot": cannot,
    }


# -- haul cycles from the intervals ---------------------------------------------------------


def _cycles(log, per: dict, truck: Truck, options):
    """The haul cycles of the intervals, or (None, why not, None)."""
    from haulcli.pipeline.cycles.table import NUMBERS, CycleTable

    if log.interval_s > MAX_CYCLE_INTERVAL_S:
        return (
            None,
            f"intervals of {log.interval_s:g} s are too long to tell a loading from a dump "
            f"(at most {MAX_CYCLE_INTERVAL_S:g} s)",
            None,
        )
    if set(POSITIONS) - set(per):
        missing = ", ".join(p for p in POSITIONS if p not in per)
        return None, f"the payload needs all four struts ({missing} missing)", None
    load = _load_of(log, per, truck)
    # An interval without all four struts, or missing intervals, tell nothing: the truck
    # is as it was before them (a run goes on across them), and a cycle holding them is
    # partial: its payload is not counted.
    known = np.where(load.good, np.arange(len(log)), -1)
    np.maximum.accumulate(known, out=known)
    state = np.where(known >= 0, load.loaded[np.maximum(known, 0)], False)
    gap = np.r_[False, np.diff(log.start) > GAP_FACTOR * log.interval_s]
    begins = state & ~np.r_[False, state[:-1]]
    first = np.flatnonzero(begins)
    if not first.size:
        return None, "no loaded interval", None
    table = CycleTable(truck, float(options.target_payload or truck.target_payload_t))
    spans = _Spans(first, len(log))
    numbers = np.full((spans.k, len(NUMBERS)), np.nan)
    col = {n: j for j, n in enumerate(NUMBERS)}
    empty = load.good & ~load.loaded
    # The loading seen: the interval before it empty, with nothing missing between.
    before = (first == 0) | gap[first] | ~empty[np.maximum(first - 1, 0)]
    # A cycle with missing intervals or struts inside it (after its first interval).
    inside = np.r_[False, np.ones(len(log) - 1, bool)] & ~begins
    holed = spans.total((gap & inside) | ~load.good) > 0
    partial = holed.copy()
    partial[-1] |= not (spans.total(empty) > 0)[-1]
    counted = ~before & ~holed  # a load seen whole: counted against the policy
    ends = log.start + log.length_s
    numbers[:, col["cycle"]] = np.arange(1, spans.k + 1)
    numbers[:, col["partial"]] = partial | before
    numbers[:, col["start"]] = log.start[first]
    numbers[:, col["end"]] = ends[spans.last]
    numbers[:, col["duration_s"]] = ends[spans.last] - log.start[first]
    numbers[:, col["loading_s"]] = np.where(counted, log.length_s[first], np.nan)
    payload, kind = _payloads(log, load, spans, truck, numbers, col)
    _channels(log, per, spans, numbers, col)
    table.add(numbers, _texts(payload, counted, kind, table.target_t))
    if options.payload_calibration == "onboard":  # fitted to the log's own on-board loads
        table.calibrate_onboard()
    levels = {
        "source": load.source,
        "intervals": int(load.good.sum()),
        "empty_kn": _rounded(load.empty_level, 2),
        "loaded_kn": _rounded(load.loaded_level, 2),
        "threshold_kn": _rounded(load.cut, 2),
    }
    return table, None, levels


@dataclass
class _Load:
    """Each interval's strut forces and its load against the log's two load levels."""

    forces: np.ndarray
    """The struts' forces at the intervals' mean pressures, LF, RF, LR, RR. [kN]"""
    good: np.ndarray
    """The intervals with all four struts."""
    loaded: np.ndarray
    """The intervals whose total strut force is at or above the threshold."""
    wholly_loaded: np.ndarray
    """Loaded throughout: the four struts' minima at or above the threshold."""
    wholly_empty: np.ndarray
    """Empty throughout: the four struts' maxima below the threshold."""
    steady: np.ndarray
    """Moving at haul speed throughout (all, without a speed channel)."""
    cut: float
    """The threshold between the empty and the loaded truck. [kN]"""
    source: str
    """Where the levels come from: ``log`` (learned) or ``profile``."""
    empty_level: float
    loaded_level: float


def _load_of(log, per: dict, truck: Truck) -> _Load:
    """The intervals' strut forces and load states, the two levels learned from the
    intervals' total force (else the profile's empty and loaded truck)."""
    from haulcli.pipeline.cycles import levels as levels_of

    forces = truck.forces(np.column_stack([per[p]["pressure_kpa_mean"] for p in POSITIONS]))
    total = forces.sum(axis=1)
    good = np.isfinite(total)
    cut = levels_of.otsu(total[good]) if good.sum() >= 2 * MIN_SIDE_INTERVALS else None
    source = "log"
    if cut is not None:
        low, high = total[good & (total < cut)], total[good & (total >= cut)]
        if min(len(low), len(high)) < MIN_SIDE_INTERVALS:
            cut = None
    if cut is None:  # one level only: the profile's empty and loaded truck
        prior = levels_of.prior(_profile_empty(truck), truck.target_payload_t)
        cut, source = prior.empty_kn + prior.span_kn / 2, "profile"
        low, high = total[good & (total < cut)], total[good & (total >= cut)]
    loaded = good & (total >= cut)
    speed = log.channels.get("speed")
    ones = np.ones(len(log), bool)
    steady = np.nan_to_num(speed.min, nan=0.0) >= HAUL_SPEED if speed is not None else ones
    # Loaded or empty throughout (the four struts' minima above the threshold, or their
    # maxima below it): the intervals with no loading or dumping in them.
    lows = truck.forces(np.column_stack([per[p]["pressure_kpa_min"] for p in POSITIONS]))
    highs = truck.forces(np.column_stack([per[p]["pressure_kpa_max"] for p in POSITIONS]))
    with np.errstate(invalid="ignore"):
        wholly_loaded = loaded & (lows.sum(axis=1) >= cut)
        wholly_empty = good & ~loaded & (highs.sum(axis=1) < cut)
    return _Load(
        forces=forces,
        good=good,
        loaded=loaded,
        wholly_loaded=wholly_loaded,
        wholly_empty=wholly_empty,
        steady=steady,
        cut=cut,
        source=source,
        empty_level=float(np.median(low)) if len(low) else float("nan"),
        loaded_level=float(np.median(high)) if len(high) else float("nan"),
    )


class _Spans:
    """Reductions over each cycle's intervals: cycle k is the intervals first[k] ..
    first[k+1]-1, so every per-cycle figure is a reduction over those contiguous ranges
    (np.*.reduceat), none a loop over cycles."""

    def __init__(self, first: np.ndarray, n: int):
        self.first, self.n, self.k = first, n, len(first)
        self.last = np.r_[first[1:], n] - 1
        self.cycle_of = np.clip(_cycle_of(first, n), 0, self.k - 1)
        self._span = slice(first[0], n)
        self._at = first - first[0]

    def total(self, values):
        """Per cycle, the sum of ``values`` over its intervals."""
        return np.add.reduceat(np.asarray(values, float)[self._span], self._at, axis=0)

    def median(self, values, mask):
        """Per cycle, the median of ``values`` (rows; columns apart) over the intervals in
        ``mask`` where they are finite; NaN where none is. One sort, no loop over cycles."""
        values = np.asarray(values, float)
        columns = values.reshape(len(values), -1)
        out = np.full((self.k, columns.shape[1]), np.nan)
        for j in range(columns.shape[1]):
            use = np.flatnonzero(
                mask & np.isfinite(columns[:, j]) & (np.arange(self.n) >= self.first[0])
            )
            owner, value = self.cycle_of[use], columns[use, j]
            order = np.lexsort((value, owner))
            owner, value = owner[order], value[order]
            count = np.bincount(owner, minlength=self.k)
            begin = np.r_[0, np.cumsum(count)[:-1]]
            has = count > 0
            lo = begin + (count - 1) // 2
            hi = begin + count // 2
            out[has, j] = (value[lo[has]] + value[hi[has]]) / 2.0
        return out if values.ndim > 1 else out[:, 0]

    def extreme(self, values, ufunc, blank):
        """Per cycle, ``ufunc``'s reduction of ``values`` ignoring NaN (NaN where all are)."""
        out = ufunc.reduceat(np.where(np.isnan(values), blank, values)[self._span], self._at)
        return np.where(out == blank, np.nan, out)

    def prefer(self, *masks):
        """Per cycle, the first of ``masks`` holding any of its intervals."""
        chosen = masks[-1]
        for mask in reversed(masks[:-1]):
            chosen = np.where((self.total(mask) > 0)[self.cycle_of], mask, chosen)
        return chosen


def _payloads(log, load: _Load, spans: _Spans, truck: Truck, numbers, col):
    """Each cycle's payload (and its front and rear, and the on-board payload's
    difference) into ``numbers``; the payloads [t] and each one's empty reference."""
    # The payload's intervals: loaded throughout and moving throughout, else loaded
    # throughout (standing loaded: a static weighing). An interval that holds part of the
    # loading or the dump is never one: where a cycle has none, its payload is not told
    # at this resolution. The empty reference likewise, else the log's empty level.
    nothing = np.zeros(len(log), bool)
    haul = spans.prefer(load.wholly_loaded & load.steady, load.wholly_loaded, nothing)
    own = spans.prefer(load.wholly_empty & load.steady, load.wholly_empty, nothing)
    # The log's empty level: its intervals empty throughout (moving, else any).
    steady_empty = load.wholly_empty & load.steady
    pick = steady_empty if steady_empty.any() else load.wholly_empty
    empty_forces = np.median(load.forces[pick], axis=0) if pick.any() else None
    reference = spans.median(load.forces, own)
    kind = np.where(np.isfinite(reference).all(axis=1), "cycle", "log").astype(object)
    fallback = empty_forces if empty_forces is not None else _profile_empty(truck)
    if empty_forces is None:
        kind[kind == "log"] = "profile"
    reference = np.where(np.isfinite(reference).all(axis=1)[:, None], reference, fallback)
    carried = (
        truck.payload_calibration * (spans.median(load.forces, haul) - reference) / suspension.G
    )
    payload = carried.sum(axis=1)
    numbers[:, col["payload_t"]] = payload
    numbers[:, col["payload_front_t"]] = carried[:, :2].sum(axis=1)
    numbers[:, col["payload_rear_t"]] = carried[:, 2:].sum(axis=1)
    onboard = log.channels.get("payload")
    if onboard is not None:
        board = spans.median(onboard.mean, haul)
        numbers[:, col["onboard_payload_t"]] = board
        with np.errstate(invalid="ignore", divide="ignore"):
            numbers[:, col["payload_diff_pct"]] = np.where(
                board != 0, 100 * (payload - board) / board, np.nan
            )
    return payload, kind


def _channels(log, per: dict, spans: _Spans, numbers, col) -> None:
    """Each cycle's speeds and each strut's least stroke and greatest g-level into
    ``numbers``."""
    speed = log.channels.get("speed")
    if speed is not None:
        numbers[:, col["max_speed_kmh"]] = spans.extreme(speed.max, np.maximum, -np.inf)
        weight = np.where(np.isfinite(speed.mean), log.length_s, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            numbers[:, col["mean_speed_kmh"]] = spans.total(
                np.nan_to_num(speed.mean) * weight
            ) / spans.total(weight)
    for p in POSITIONS:
        numbers[:, col[f"min_stroke_m_{p}"]] = spans.extreme(
            per[p]["stroke_m_min"], np.minimum, np.inf
        )
        numbers[:, col[f"max_g_level_{p}"]] = spans.extreme(
            per[p]["g_level_max"], np.maximum, -np.inf
        )


def _texts(payload, counted, kind, target: float) -> list[tuple]:
    """Each cycle's text fields: its policy verdict (a load seen whole) and its empty
    reference; the rest not told at an interval's resolution."""
    from haulcli.pipeline import policy
    from haulcli.pipeline.cycles.table import TEXT

    return [
        tuple(
            {
                "pass_times": (),
                "load_flags": None,
                "policy": None if not c or p != p else policy.verdict(p, target),
                "empty_reference": r,
                "placement": None,
                "tkph_over_rated": None,
            }[t]
            for t in TEXT
        )
        for p, c, r in zip(payload.tolist(), counted.tolist(), kind.tolist(), strict=True)
    ]


def _cycle_of(first: np.ndarray, n: int) -> np.ndarray:
    """Each interval's cycle (-1 before the first), the cycles beginning at ``first``."""
    marks = np.zeros(n, np.int64)
    marks[first] = 1
    return np.cumsum(marks) - 1


def _profile_empty(truck: Truck) -> np.ndarray:
    """The profile's empty strut forces LF, RF, LR, RR. [kN]"""
    return np.array([truck.strut(p).empty_force_kn for p in POSITIONS])


def _rounded(value: float, digits: int) -> float | None:
    value = float(value)
    return None if value != value else float(np.round(value, digits)) + 0.0
