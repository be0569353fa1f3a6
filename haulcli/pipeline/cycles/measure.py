"""What each haul cycle measured: the seconds in each state, the passes, the payload from
the struts and the on-board channel, the load's placement, per position the stroke,
bottoming, g-level and TKPH, and the strut-health evidence.

:class:`CycleMeasure` measures the cycles a scan of :class:`~haulcli.pipeline.cycles.
tracker.CycleTracker` closes, all of them at once (see :mod:`haulcli.pipeline.cycles.grouped`).
"""

from __future__ import annotations

import numpy as np

from haulcli.contract import FATIGUE_CYCLE_COLUMNS
from haulcli.models import suspension
from haulcli.models.frame import balance, imbalance
from haulcli.pipeline import policy
from haulcli.pipeline.cycles import levels as learned
from haulcli.pipeline.cycles.grouped import CycleSpans, all_finite, finite, pick, spreads
from haulcli.pipeline.cycles.states import (
    STATES,
    STOPPED_EMPTY,
    TRAVEL_EMPTY,
    TRAVEL_LOADED,
    Segments,
    labels,
)
from haulcli.pipeline.cycles.table import NUMBERS, TEXT
from haulcli.profiles import POSITIONS, Truck

#: Empty travel needed for a cycle's own empty reference. [s]
MIN_EMPTY_TRAVEL_S = 20
#: A whole cycle whose load travelled less than this was lifted and dropped again at
#: the face (``load_flags`` ``face_dump``): no haul, not counted. [m]
FACE_DUMP_M = 300.0
#: ... and without a speed channel, less loaded travel than this. [s]
FACE_DUMP_S = 120
#: Each position's axle partner.
PARTNER = policy.PARTNER


class CycleMeasure:
    """Measures the cycles of one log, scan by scan; remembers the latest cycle's own
    empty reference, which a later cycle without enough empty travel borrows.

    Parameters
    ----------
    truck : Truck
        The truck profile: areas, empty-truck forces, payload calibration, ideal shares.
    target_t : float
        Target payload of the 10/10/20 policy. [t]
    """

    def __init__(self, truck: Truck, target_t: float):
        self.truck, self.target_t = truck, target_t
        self._profile_empty = np.array([truck.strut(p).empty_force_kn for p in POSITIONS])
        self._health = StrutHealth(truck)
        self._previous_empty: np.ndarray | None = None
        #: The truck's levels (set by the tracker before the first cycle is measured):
        #: their empty strut forces are the last-resort empty reference.
        self.levels: learned.Levels | None = None

    # The cycles a scan closes follow one another in the buffer; each quantity is computed
    # for all of them at once, over the seconds from the first one's start to the last
    # one's end, with per-cycle sums, extremes, medians and counts (:class:`CycleSpans`).
    # A cycle's sums add its seconds in the order a sum over that cycle alone adds them,
    # so its numbers do not depend on the cycles computed with it, nor on the chunks.

    def measure(
        self, buffer: dict, seg: Segments, spans: list[tuple]
    ) -> tuple[np.ndarray, list[tuple], np.ndarray]:
        """The numbers (cycles × :data:`~haulcli.pipeline.cycles.table.NUMBERS`) and the
        words of back-to-back cycles of the tracker's ``buffer`` (``spans``: buffer start,
        end, partial, loading, number of each; ``seg`` its segmentation), and the state
        code of each of their seconds (:func:`~haulcli.pipeline.cycles.states.labels`,
        from the first one's start to the last one's end)."""
        starts, ends, partial, loading, number = (np.array(c) for c in zip(*spans, strict=True))
        at, to = int(starts[0]), int(ends[-1])
        part = {k: v[..., at:to] for k, v in buffer.items()}
        cyc = CycleSpans.spans(ends - starts)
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
        passes = buffer["seconds"][seg.passes]
        words = {"pass_times": [passes[i:j].tolist() for i, j in zip(first, last, strict=True)]}
        loaded = np.flatnonzero(codes == TRAVEL_LOADED)
        travel = cyc.subset(loaded)
        words["load_flags"] = self._flags(
            seg, starts, first, loading, partial, travel, part, loaded
        )
        force = pick(part["force"], loaded)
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
                moving, speed = cyc.subset(finite), pick(speed, finite)
            out["max_speed_kmh"] = moving.reduce(np.maximum, speed)
            out["mean_speed_kmh"] = moving.pairwise_mean(speed)
        out["log_cycle"] = cyc.mode(part["counter"])
        self._positions(cyc, part, codes, out["mean_speed_kmh"], out)
        self._health.measure(travel, force, mean, out)
        rated = self.truck.tire.rated_tkph
        over = np.stack([out[f"tkph_{p}"] > rated if rated else cyc.none() for p in POSITIONS], 1)
        words["tkph_over_rated"] = [
            "+".join(p for p, o in zip(POSITIONS, row, strict=True) if o) for row in over.tolist()
        ]
        for name in FATIGUE_CYCLE_COLUMNS:  # the fatigue tally's, once the cycle is counted
            out[name] = cyc.none(np.nan)
        numbers = np.column_stack([np.asarray(out[c], float) for c in NUMBERS])
        return numbers, list(zip(*(words[c] for c in TEXT), strict=True)), codes

    @staticmethod
    def _flags(seg, starts, first, loading, partial, travel, part, loaded) -> list:
        """Each cycle's ``load_flags``: its loading's start where no pass was seen
        (``loading_estimated``); a whole cycle whose load travelled under
        :data:`FACE_DUMP_M` (without speed, :data:`FACE_DUMP_S`) before it was emptied
        again, a load dropped at the face (``face_dump``)."""
        passes = seg.passes
        at_pass = np.zeros(len(starts), bool)
        some = first < len(passes)
        at_pass[some] = passes[first[some]] == starts[some]
        estimated = loading & ~at_pass
        speed = part.get("speed")
        if speed is None:
            short = travel.sizes < FACE_DUMP_S
        else:
            metres = np.nan_to_num(pick(speed, loaded))
            metres = np.bincount(travel.ids, metres / 3.6, minlength=travel.k)
            short = metres < FACE_DUMP_M
        face = loading & ~partial.astype(bool) & short
        return [
            "+".join(f for f, on in (("loading_estimated", e), ("face_dump", d)) if on) or None
            for e, d in zip(estimated.tolist(), face.tolist(), strict=True)
        ]

    def _payload(self, cyc, travel, part, codes, loaded, mean, out: dict, words: dict) -> None:
        """Payload from the struts over the loaded travel (the seconds in ``loaded``,
        grouped as ``travel``, their ``mean`` forces), the empty reference and the
        on-board channel's reading; the policy's verdict."""
        empty_travel = np.flatnonzero(codes == TRAVEL_EMPTY)
        alone = cyc.subset(empty_travel)
        own = alone.mean(pick(part["force"], empty_travel))
        enough = alone.sizes >= MIN_EMPTY_TRAVEL_S
        mine = enough & np.isfinite(own).all(axis=1)
        # Without enough empty travel, the latest cycle with its own reference (of this
        # scan or an earlier one) lends it.
        latest = np.maximum.accumulate(np.where(mine, np.arange(cyc.k), -1))
        latest = np.r_[-1, latest[:-1]]
        levels = self.levels
        last_resort = self._profile_empty if levels is None else levels.empty_forces_kn
        kind = "profile" if levels is None else levels.source
        reference = np.where(mine[:, None], own, last_resort)
        source = np.where(mine, "cycle", kind).astype(object)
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
            carried = self.truck.payload_calibration * (mean - reference) / suspension.G
            carried = np.where(ok[:, None], carried, np.nan)
            payload = carried.sum(axis=1)
            onboard = finite(travel.pairwise_mean(pick(part["payload"], loaded)))
            onboard = np.where(ok, onboard, np.nan)
            out["payload_diff_pct"] = np.where(
                onboard != 0, 100 * (payload - onboard) / onboard, np.nan
            )
        out["payload_t"], out["onboard_payload_t"] = payload, onboard
        out["payload_front_t"] = carried[:, :2].sum(axis=1)
        out["payload_rear_t"] = carried[:, 2:].sum(axis=1)
        words["policy"] = [
            policy.verdict(p, self.target_t) if p == p else None for p in payload.tolist()
        ]
        source[~ok] = None
        words["empty_reference"] = source.tolist()

    def _balance(self, travel, force, mean, out: dict, words: dict) -> None:
        """Shares of the mean loaded-travel forces (``force``, seconds grouped as
        ``travel``, their ``mean``) over the seconds with all four, placement, and the
        signed peaks."""
        rows = all_finite(force)
        if not rows.all():
            rows = np.flatnonzero(rows)
            travel, force = travel.subset(rows), pick(force, rows)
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
        each = imbalance(*force)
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
            "empty_stroke_m": cyc.subset(empty).mean(pick(part["stroke"], empty)),
            "max_g_level": cyc.reduce(np.fmax, part["g_level"]),
            "tkph": cyc.mean(part["tire"]) / suspension.G * mean_speed[:, None],
        }
        bottoming = cyc.count_flags(part["bottoming"])
        for i, p in enumerate(POSITIONS):
            for name, values in columns.items():
                out[f"{name}_{p}"] = finite(values[:, i])
            out[f"bottoming_s_{p}"] = bottoming[:, i]


class StrutHealth:
    """The strut-health evidence of each cycle: per strut over the loaded travel, its
    mean pressure, its ratio to the axle partner's and to the payload's ideal share, and
    its gas column relative to the partner's.

    Parameters
    ----------
    truck : Truck
        The truck profile: areas, gas law, ideal shares.
    """

    def __init__(self, truck: Truck):
        self.truck = truck
        self._area = truck.areas()
        f, l_ = truck.ideal_front_share, truck.ideal_left_share
        self._ideal = np.array([f * l_, f * (1 - l_), (1 - f) * l_, (1 - f) * (1 - l_)])

    def measure(self, travel, force, mean_force, out: dict) -> None:
        """Per strut over the loaded travel (``force``, seconds grouped as ``travel``,
        their ``mean_force``): mean pressure, its ratio to the axle partner and to the
        payload's ideal share, and its gas column relative to the partner's (from the
        road-induced fluctuation, ``S ∝ P/σ_P``, against the profile's gas law)."""
        pressure = force / self._area[:, None]
        mean = travel.mean(pressure)
        total = mean_force.sum(axis=1)
        spread = spreads(pressure, travel, travel.sizes > MIN_EMPTY_TRAVEL_S)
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
                out[f"travel_pressure_kpa_{p}"] = finite(mean[:, i])
                out[f"partner_ratio_{p}"] = finite(mean[:, i] / mean[:, j])
                share = mean[:, i] * self._area[i] / (total * self._ideal[i])
                out[f"payload_ratio_{p}"] = finite(share)
                out[f"charge_ratio_{p}"] = finite(column[:, i] / column[:, j])
