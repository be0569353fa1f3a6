"""The cycles found so far, kept compactly, and what is read from them: the table of
``<stem>.cycles.parquet`` and ``<stem>.cycles.csv`` (:meth:`CycleTable.arrow`) and the
cycles section of the summary (:meth:`CycleTable.summary`, which holds no cycle's row:
counts, verdicts and the worst few, whatever the log's length).

A cycle is kept as one row of numbers (:data:`NUMBERS`) and a tuple of words
(:data:`TEXT`), not a dict, so a long log's thousands of cycles take little memory.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from haulcli.contract import (
    CYCLE_COLUMNS,
    CYCLE_INT_COLUMNS,
    CYCLE_TEXT_COLUMNS,
    WORST_CYCLES,
    PayloadFactor,
    cycles_schema,
    format_time,
    format_times,
)
from haulcli.errors import HaulError
from haulcli.pipeline import payload_fit, policy
from haulcli.pipeline.cycles.grouped import stat
from haulcli.pipeline.cycles.states import STATES
from haulcli.profiles import POSITIONS, Truck

#: Columns of ``<stem>.cycles.csv``, in order.
COLUMNS = CYCLE_COLUMNS
#: The columns kept as words; the others are numbers (NaN where blank).
TEXT = CYCLE_TEXT_COLUMNS
NUMBERS = tuple(c for c in COLUMNS if c not in TEXT)
_INTEGERS = set(CYCLE_INT_COLUMNS)
#: A counter step this close to a loading start agrees with it. [s]
COUNTER_TOLERANCE_S = 10
#: The strut payload this far from the on-board channel's, on average over at least
#: :data:`PROFILE_MISMATCH_CYCLES` cycles, is more than an uncalibrated payload meter is
#: off (up to about 7 %, docs/model.md): the truck profile is in doubt. [%]
PROFILE_MISMATCH_PCT = 15.0
PROFILE_MISMATCH_CYCLES = 3
#: Counted loads a log needs for its usual split to judge placement against. [-]
USUAL_SPLIT_LOADS = 5
#: The payload columns, which the payload calibration factor multiplies.
PAYLOAD_COLUMNS = ("payload_t", "payload_front_t", "payload_rear_t")
#: Where a cycle's payload calibration factor may come from.
PAYLOAD_CALIBRATIONS = ("profile", "onboard")


class CycleTable:
    """Every cycle of one log so far, added a scan's cycles at a time.

    Parameters
    ----------
    truck : Truck
        The truck profile (rated TKPH, strut band).
    target_t : float
        Target payload of the 10/10/20 policy. [t]
    """

    def __init__(self, truck: Truck, target_t: float):
        self.truck, self.target_t = truck, target_t
        #: The payload calibration factor the payload columns carry, and where it came
        #: from (the summary's ``cycles.payload_calibration``).
        self.calibration: PayloadFactor = {
            "requested": "profile",
            "factor": truck.payload_calibration,
            "source": "profile",
            "standard_error": None,
            "cycles": None,
            "rejected": None,
            "note": None,
        }
        # The cycles' numbers, one array (cycles × NUMBERS) per scan, stacked when read.
        self._blocks: list[np.ndarray] = []
        self._stacked = np.empty((0, len(NUMBERS)))
        self._texts: list[tuple] = []

    def add(self, numbers: np.ndarray, texts: list[tuple]) -> None:
        """Keep a scan's cycles: their numbers (cycles × :data:`NUMBERS`) and words."""
        self._blocks.append(numbers)
        self._texts.extend(texts)

    @property
    def count(self) -> int:
        """Cycles kept so far."""
        return len(self._texts)

    def _table(self) -> np.ndarray:
        """The numbers of every cycle so far (cycles × :data:`NUMBERS`, NaN where blank)."""
        if len(self._stacked) != len(self._texts):
            self._stacked = np.vstack([self._stacked, *self._blocks])
            self._blocks = []
        return self._stacked

    def column(self, name: str) -> np.ndarray:
        """One number column over the cycles (NaN where blank)."""
        return self._table()[:, NUMBERS.index(name)].copy()

    def set_column(self, name: str, values) -> None:
        """Fill one number column of every cycle so far (the fatigue columns, counted
        once the cycles are closed: :mod:`haulcli.pipeline.fatigue`)."""
        table = self._table()
        values = np.asarray(values, dtype=float)
        if values.shape != (len(table),):
            raise ValueError(f"{name}: {values.shape[0]} values for {len(table)} cycles")
        table[:, NUMBERS.index(name)] = values

    # -- the payload calibration ---------------------------------------------------------

    def rescale_payload(self, factor: float, source: str, **fit) -> None:
        """Carry payload calibration ``factor`` instead of the one the cycles were
        measured with: the payload columns (:data:`PAYLOAD_COLUMNS`) rescaled, the
        difference to the on-board channel and the 10/10/20 verdicts redone (the
        summary's payload and policy follow, being read from these columns).

        Parameters
        ----------
        factor : float
            The new factor on the strut payload. [-]
        source : str
            Where it came from (:data:`PAYLOAD_CALIBRATIONS`).
        **fit
            ``standard_error``, ``cycles`` (loads fitted), ``rejected`` (outliers left
            out), ``note``: recorded with it.
        """
        if source not in PAYLOAD_CALIBRATIONS:
            raise ValueError(f"payload calibration source {source!r}")
        if not factor > 0:
            raise ValueError(f"payload calibration factor {factor!r}: must be > 0")
        table = self._table()
        scale = factor / self.calibration["factor"]
        for name in PAYLOAD_COLUMNS:
            table[:, NUMBERS.index(name)] *= scale
        payload, onboard = table[:, NUMBERS.index("payload_t")], self.column("onboard_payload_t")
        with np.errstate(invalid="ignore", divide="ignore"):
            table[:, NUMBERS.index("payload_diff_pct")] = np.where(
                onboard != 0, 100 * (payload - onboard) / onboard, np.nan
            )
        k = TEXT.index("policy")
        self._texts = [
            (*words[:k], policy.verdict(p, self.target_t) if p == p else None, *words[k + 1 :])
            for words, p in zip(self._texts, payload.tolist(), strict=True)
        ]
        self.calibration |= {
            "factor": float(factor),
            "source": source,
            "standard_error": fit.get("standard_error"),
            "cycles": fit.get("cycles"),
            "rejected": fit.get("rejected"),
            "note": fit.get("note"),
        }

    def place_against_usual_split(self) -> None:
        """Judge every cycle's placement against the truck's own usual split (the median
        front share of the counted loads, at least :data:`USUAL_SPLIT_LOADS` of them)
        instead of the profile's ideal front share (``placement_against`` ``log``); the
        left share against the profile's ideal as before."""
        front, left = self.column("front_share"), self.column("left_share")
        counted = self._counted() & np.isfinite(front)
        if counted.sum() < USUAL_SPLIT_LOADS:
            return
        usual = float(np.median(front[counted]))
        t, k = self.truck, TEXT.index("placement")
        self._texts = [
            (
                *words[:k],
                policy.placement(
                    f,
                    l_,
                    usual,
                    t.ideal_left_share,
                    t.front_share_tolerance,
                    t.left_share_tolerance,
                ),
                *words[k + 1 :],
            )
            for words, f, l_ in zip(self._texts, front.tolist(), left.tolist(), strict=True)
        ]

    def whole_loads(self) -> np.ndarray:
        """Which cycles are whole loads: not partial, and counted as
        :func:`~haulcli.pipeline.policy.counted_rows` counts them (the log holds their
        loading, and they have a strut payload); one flag per cycle."""
        return self._counted() & (self.column("partial") == 0)

    def calibrate_onboard(self) -> None:
        """Fit the payload calibration factor to this log's on-board payload channel
        (:func:`~haulcli.pipeline.payload_fit.fit_factor` over its whole cycles whose
        loading it holds, as :func:`~haulcli.pipeline.policy.counted_rows` counts them)
        and carry it (:meth:`rescale_payload`). Where it cannot be fitted (no on-board
        reading, fewer than three such cycles) the profile's factor stays, and the
        calibration's ``note`` says why."""
        self.calibration["requested"] = "onboard"
        onboard = self.column("onboard_payload_t")
        pick = self.whole_loads() & np.isfinite(onboard)
        strut = self.column("payload_t") / self.calibration["factor"]
        n = int(pick.sum())
        try:
            if n < payload_fit.MIN_CYCLES:
                raise HaulError(
                    f"{n} whole cycle{'' if n == 1 else 's'} with an on-board payload "
                    f"reading, {payload_fit.MIN_CYCLES} needed"
                )
            fit = payload_fit.fit_factor(strut[pick], onboard[pick])
        except HaulError as exc:
            self.calibration["note"] = (
                f"--payload-calibration onboard: {exc}; the profile's factor was kept"
            )
            return
        self.rescale_payload(
            fit.factor,
            "onboard",
            standard_error=fit.standard_error,
            cycles=fit.used,
            rejected=len(fit.rejected),
        )

    # -- what is read from them ---------------------------------------------------------

    def iter_rows(self, time_kind: str):
        """One dict per cycle (the columns :data:`COLUMNS`), times written as ``time_kind``,
        made a few at a time: the values of the cycles file as Python objects."""
        return CycleFile(self).iter_rows(time_kind)

    def arrow(self, time_kind: str):
        """Every cycle as an Arrow table of :func:`~haulcli.contract.cycles_schema`: the
        table ``<stem>.cycles.parquet`` holds (:meth:`CycleFile.arrow`)."""
        return CycleFile(self).arrow(time_kind)

    def summary(self, time_kind: str, counter_steps: np.ndarray | None) -> dict:
        """The cycles section of the summary (:meth:`CycleSummary.summary`)."""
        return CycleSummary(self).summary(time_kind, counter_steps)

    def worst(self, time_kind: str, n: int = WORST_CYCLES) -> dict:
        """The worst ``n`` cycles of each kind (:meth:`CycleSummary.worst`)."""
        return CycleSummary(self).worst(time_kind, n)

    def hauled_t(self) -> float | None:
        """The payload hauled: the counted loads (:meth:`_counted`) summed, in cycle
        order; None where there is none. [t]"""
        loads = self.column("payload_t")[self._counted()]
        return float(sum(loads.tolist())) if len(loads) else None

    def _counted(self) -> np.ndarray:
        """Which cycles are counted loads, as :func:`~haulcli.pipeline.policy.counted_rows`
        counts them: their loading in the log, a strut payload, not a face dump."""
        k = TEXT.index("load_flags")
        face = np.array([policy.is_face_dump(t[k]) for t in self._texts], bool)
        loaded = (self.column("loading_s") > 0) & np.isfinite(self.column("payload_t"))
        return loaded & ~face.reshape(loaded.shape)


class CycleFile:
    """The cycles file of a :class:`CycleTable`: its rows as Python values
    (:meth:`iter_rows`) and as the Arrow table ``<stem>.cycles.parquet`` holds and
    ``<stem>.cycles.csv`` is written from (:meth:`arrow`)."""

    def __init__(self, table: CycleTable):
        self.table = table

    def _values(self, first: int, last: int, time_kind: str) -> list[list]:
        """The values of cycles ``first``..``last`` in the order of :data:`COLUMNS`, one
        list per cycle: blank as None, counts as int, times written as ``time_kind``."""
        if first >= last:
            return []
        numbers = self.table._table()[first:last]
        columns: dict[str, Sequence[Any]] = {}
        for j, name in enumerate(NUMBERS):
            values = numbers[:, j].tolist()
            if name in _INTEGERS:
                columns[name] = [None if v != v else int(v) for v in values]
            else:
                columns[name] = [None if v != v else v for v in values]
        columns["partial"] = [bool(v) for v in columns["partial"]]
        for name in ("start", "end"):
            columns[name] = [format_time(v, time_kind) for v in columns[name]]
        columns |= dict(zip(TEXT, zip(*self.table._texts[first:last], strict=True), strict=True))
        columns["pass_times"] = [
            ";".join(str(format_time(t, time_kind)) for t in times)
            for times in columns["pass_times"]
        ]
        return [list(row) for row in zip(*(columns[c] for c in COLUMNS), strict=True)]

    def iter_rows(self, time_kind: str):
        """One dict per cycle (the columns :data:`COLUMNS`), times written as ``time_kind``,
        made a few at a time: the values of the cycles file as Python objects."""
        count = self.table.count
        for first in range(0, count, 256):
            for row in self._values(first, min(first + 256, count), time_kind):
                yield dict(zip(COLUMNS, row, strict=True))

    def arrow(self, time_kind: str):
        """Every cycle as an Arrow table of :func:`~haulcli.contract.cycles_schema`: the
        table ``<stem>.cycles.parquet`` holds and ``<stem>.cycles.csv`` is written from
        (its CSV the bytes :meth:`iter_rows` gives through the csv module), made column
        by column: a blank number (NaN) and a word that is None are null; an empty word
        stays empty text (no pass, no position over its TKPH rating)."""
        import pyarrow as pa

        schema = cycles_schema(time_kind)
        numbers, texts = self.table._table(), self.table._texts
        words = list(zip(*texts, strict=True)) if texts else [()] * len(TEXT)
        columns = []
        for field in schema:
            if field.name in TEXT:
                values = words[TEXT.index(field.name)]
                if field.name == "pass_times":
                    columns.append(self._pass_times(values, time_kind))
                else:
                    columns.append(pa.array(list(values), pa.string()))
                continue
            numeric = numbers[:, NUMBERS.index(field.name)]
            blank = np.isnan(numeric)
            if pa.types.is_timestamp(field.type):
                ms = np.round(np.where(blank, 0, numeric) * 1000).astype(np.int64)
                array = pa.array(ms, pa.int64(), mask=blank).cast(field.type)
            elif pa.types.is_integer(field.type):
                array = pa.array(np.where(blank, 0, numeric).astype(np.int64), mask=blank)
            elif pa.types.is_boolean(field.type):
                array = pa.array(numeric != 0)
            else:
                array = pa.array(numeric, pa.float64(), from_pandas=True)
            columns.append(array)
        return pa.Table.from_arrays(columns, schema=schema)

    @staticmethod
    def _pass_times(times: tuple, time_kind: str):
        """The ``pass_times`` column: each cycle's pass times (seconds) written as
        :func:`~haulcli.contract.format_time` writes them, ``;``-joined."""
        import pyarrow as pa
        import pyarrow.compute as pc

        from haulcli.io.writers import float_strings

        sizes = np.fromiter((len(t) for t in times), np.int64, len(times))
        flat = np.fromiter((v for t in times for v in t), float, int(sizes.sum()))
        # seconds as str() writes a float; None as str() writes it (never a pass's time)
        text = format_times(flat, time_kind) if time_kind == "timestamp" else float_strings(flat)
        offsets = pa.array(np.r_[0, np.cumsum(sizes)].astype(np.int32))
        return pc.binary_join(pa.ListArray.from_arrays(offsets, text.fill_null("None")), ";")


class CycleSummary:
    """The cycles section of a log's summary, read from a :class:`CycleTable`: counts,
    payload, policy, placement, struts, TKPH, the log's counter and the worst few
    cycles."""

    def __init__(self, table: CycleTable):
        self.table = table

    def summary(self, time_kind: str, counter_steps: np.ndarray | None) -> dict:
        """The cycles section of the summary: counts, payload, policy, placement, struts,
        TKPH, the log's counter (the seconds it stepped at; None without a counter)
        against the loading starts, and the worst few cycles (:meth:`worst`). No cycle's
        row: they are in the cycles file, so its size does not grow with the log."""
        col = self.table.column
        payload, onboard = col("payload_t"), col("onboard_payload_t")
        loads = payload[self.table._counted()].tolist()
        both = np.isfinite(payload) & np.isfinite(onboard) & (onboard != 0)
        diff = None
        if both.any():
            diff = float(100 * (payload[both].sum() - onboard[both].sum()) / onboard[both].sum())
        texts = (
            dict(zip(TEXT, zip(*self.table._texts, strict=True), strict=True))
            if self.table._texts
            else {}
        )
        partial = col("partial").astype(bool)
        return {
            "count": self.table.count,
            "whole": int((~partial).sum()),
            "partial": int(partial.sum()),
            "seconds": {s: int(np.nansum(col(f"{s}_s"))) for s in STATES},
            "payload": {
                "loads": len(loads),
                "mean_t": float(np.mean(loads)) if loads else None,
                "min_t": float(np.min(loads)) if loads else None,
                "max_t": float(np.max(loads)) if loads else None,
                "onboard_cycles": int(both.sum()),
                "onboard_diff_pct": diff,
                "profile_note": self._profile_note(diff, int(both.sum())),
            },
            "payload_calibration": dict(self.table.calibration),
            "policy": policy.payload_policy(loads, self.table.target_t),
            "badly_placed_cycles": sum(t not in (None, "ok") for t in texts.get("placement", ())),
            "struts": policy.strut_health_columns(
                {c: col(c) for c in policy.HEALTH_COLUMNS},
                col("cycle").astype(int).tolist(),
                self.table.truck.strut_band,
            ),
            "tkph": {
                "rated": self.table.truck.tire.rated_tkph,
                "max": {p: stat(np.max, col(f"tkph_{p}")) for p in POSITIONS},
                "over_rated_cycles": sum(bool(t) for t in texts.get("tkph_over_rated", ())),
            },
            "log_counter": self._counter_agreement(counter_steps),
            "worst": self.worst(time_kind),
        }

    def _profile_note(self, diff: float | None, cycles: int) -> str | None:
        """Whether the strut payload contradicts the on-board channel by more than a
        payload meter's own error (:data:`PROFILE_MISMATCH_PCT`): then the truck profile
        is likely not this truck's, and the payload, bottoming and policy with it."""
        if diff is None or cycles < PROFILE_MISMATCH_CYCLES or abs(diff) <= PROFILE_MISMATCH_PCT:
            return None
        if self.table.calibration.get("source") == "onboard":
            return None
        return (
            f"the strut payload reads {diff:+.0f} % against the on-board payload over "
            f"{cycles} cycles, more than a payload meter is off: the truck profile "
            f"({self.table.truck.name}) may not be this truck's, and the payload, bottoming and "
            "10/10/20 verdict with it; give this truck's profile (--truck FILE, from "
            "haulcli profiles export and calibrate-payload) or --payload-calibration onboard"
        )

    def worst(self, time_kind: str, n: int = WORST_CYCLES) -> dict:
        """The worst ``n`` cycles of each kind (``cycles.worst`` of the summary):
        ``heaviest``, the heaviest counted loads, heaviest first; ``smallest_stroke``, the
        cycles with the smallest ``min_stroke_m_<P>`` of any position, smallest first (the
        position that had it, the first in LF, RF, LR, RR on a tie); ties in cycle order.
        """
        col = self.table.column
        cycle, start, partial = col("cycle"), col("start"), col("partial") != 0
        payload, onboard = col("payload_t"), col("onboard_payload_t")
        k = TEXT.index("policy")

        def where(i: int) -> dict:
            return {
                "cycle": int(cycle[i]),
                "start": format_time(start[i], time_kind),
                "partial": bool(partial[i]),
            }

        counted = np.flatnonzero(self.table._counted())
        heavy = counted[np.argsort(-payload[counted], kind="stable")][:n]
        strokes = np.column_stack([col(f"min_stroke_m_{p}") for p in POSITIONS])
        have = np.flatnonzero(np.isfinite(strokes).any(axis=1))
        strokes = np.where(np.isfinite(strokes), strokes, np.inf)[have]
        at = np.argmin(strokes, axis=1)
        smallest = strokes[np.arange(len(have)), at]
        order = np.argsort(smallest, kind="stable")[:n]
        return {
            "heaviest": [
                where(i)
                | {
                    "payload_t": float(payload[i]),
                    # The on-board channel's mean, to 10 kg (it is read to 0.1 t).
                    "onboard_payload_t": None
                    if np.isnan(onboard[i])
                    else float(np.round(onboard[i], 2)),
                    "policy": self.table._texts[i][k],
                }
                for i in heavy.tolist()
            ],
            "smallest_stroke": [
                where(have[j])
                | {
                    "position": POSITIONS[at[j]],
                    "min_stroke_m": float(smallest[j]),
                    "bottoming_s": _whole(col(f"bottoming_s_{POSITIONS[at[j]]}")[have[j]]),
                }
                for j in order.tolist()
            ],
        }

    def _counter_agreement(self, steps: np.ndarray | None) -> dict | None:
        """How many loading starts the log's counter ``steps`` (seconds) are at, within
        the tolerance."""
        if steps is None:
            return None
        steps = np.sort(steps)
        starts = self.table.column("start")[self.table.column("loading_s") > 0]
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


def _whole(value: float) -> int | None:
    """A count kept as a float, as an int (None where blank)."""
    return None if np.isnan(value) else int(value)
