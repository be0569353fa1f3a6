"""The summary's statistics, accumulated chunk by chunk: per position and per cycle.

:class:`Extremes` keeps each position's extremes (and when they happened) and its
bottoming and topping-out seconds; :class:`CycleStats` groups seconds by the log's cycle
counter. Both merge chunks exactly, so where a log is cut never changes its summary, and
their memory does not grow with the number of seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from haulcli.contract import PositionSummary, format_time
from haulcli.profiles import POSITIONS

#: Summary extremes: (name in summary, per-second column, largest?).
EXTREMES = (
    ("min_stroke_m", "stroke_m", False),
    ("max_pressure_kpa", "pressure_kpa", True),
    ("max_g_level", "g_level", True),
    ("max_suspension_strain", "suspension_strain", True),
    ("max_tire_strain", "tire_strain", True),
    ("max_total_strain", "total_strain", True),
)
OILSAND_EXTREMES = (
    ("max_sinkage_m", "sinkage_m", True),
    ("max_ground_stress_kpa", "ground_stress_kpa", True),
    ("max_ground_strain_permanent", "ground_strain_permanent", True),
    ("max_rut_depth_m", "rut_depth_m", True),
)


@dataclass
class Extremes:
    """One position's extremes and counts over a log."""

    oilsand: bool = False
    samples: int = 0
    values: dict = field(default_factory=dict)
    at: dict = field(default_factory=dict)
    bottoming_seconds: int = 0
    topping_seconds: int = 0

    @property
    def table(self):
        return EXTREMES + (OILSAND_EXTREMES if self.oilsand else ())

    def update(self, values: dict, valid, seconds, bottoming, topping) -> None:
        """Add one chunk: the position's columns, valid rows, bottoming and topping flags."""
        self.samples += int(valid.sum())
        for name, column, largest in self.table:
            self._extreme(name, np.asarray(values[column], dtype=float), seconds, largest)
        self.bottoming_seconds += int(bottoming.sum())
        if topping is not None:
            self.topping_seconds += int(topping.sum())

    def _extreme(self, name: str, values: np.ndarray, seconds: np.ndarray, largest: bool):
        finite = np.isfinite(values)
        if not finite.any():
            return
        pick = np.nanargmax if largest else np.nanargmin
        i = int(pick(np.where(finite, values, np.nan)))
        old = self.values.get(name)
        if old is None or (values[i] > old if largest else values[i] < old):
            self.values[name], self.at[name] = float(values[i]), float(seconds[i])

    def summary(self, time_kind: str, events: int, topping: bool) -> PositionSummary:
        """The position's entry of the summary."""
        entry: PositionSummary = {"samples": self.samples}
        for name, _, _ in self.table:
            entry[name] = self.values.get(name)
            entry[f"{name}_at"] = format_time(self.at.get(name, np.nan), time_kind)
        entry["bottoming_events"] = events
        entry["bottoming_seconds"] = self.bottoming_seconds
        if topping:
            entry["topping_out_seconds"] = self.topping_seconds
        return entry


#: How each statistic is combined, within a chunk and across chunks.
_RULES = {
    "start": "min",
    "end": "max",
    "seconds": "sum",
    "max_payload_t": "max",
    "max_speed_kmh": "max",
}
for _p in POSITIONS:
    _RULES |= {
        f"{_p}_min_stroke_m": "min",
        f"{_p}_max_pressure_kpa": "max",
        f"{_p}_bottoming_s": "sum",
    }


class CycleStats:
    """Per-cycle statistics from the log's cycle counter (VIMS ``Cycle``), over a log.

    A cycle is every second carrying the same counter value. For each: when it started
    and ended, its seconds, the largest payload and speed, and per position the smallest
    stroke, the largest pressure and the bottoming seconds. A cycle cut by a chunk
    boundary is merged; memory grows with the number of cycles, not of seconds.
    """

    def __init__(self):
        self._table = None

    def update(self, chunk, kept: np.ndarray, per_position: dict, valid: dict) -> None:
        """Add one chunk: its cycle channel, kept rows and per-position values."""
        cycle = chunk.optional.get("cycle")
        if cycle is None:
            return
        import pandas as pd  # only logs with a cycle counter need it

        columns = {
            "cycle": cycle[kept],
            "start": chunk.seconds[kept],
            "end": chunk.seconds[kept],
            "seconds": np.ones(int(kept.sum())),
            "max_payload_t": chunk.optional.get("payload", np.full(len(chunk), np.nan))[kept],
            "max_speed_kmh": chunk.optional.get("speed", np.full(len(chunk), np.nan))[kept],
        }
        for p in POSITIONS:
            values, ok = per_position[p], valid[p][kept]
            columns[f"{p}_min_stroke_m"] = np.where(ok, values["stroke_m"][kept], np.nan)
            columns[f"{p}_max_pressure_kpa"] = np.where(ok, values["pressure_kpa"][kept], np.nan)
            columns[f"{p}_bottoming_s"] = (np.asarray(values["bottoming_out"])[kept] & ok).astype(
                float
            )
        part = pd.DataFrame(columns).groupby("cycle").agg(_RULES)
        if self._table is not None:
            part = pd.concat([self._table, part]).groupby(level=0).agg(_RULES)
        self._table = part

    def rows(self, time_kind: str) -> list[dict]:
        """One dict per cycle, in the order the cycles started."""
        if self._table is None:
            return []
        table = self._table.sort_values("start")
        out = []
        for cycle, row in zip(table.index, table.to_dict("records"), strict=True):
            entry = {"cycle": int(cycle) if float(cycle).is_integer() else float(cycle)}
            for key, value in row.items():
                if key in ("start", "end"):
                    entry[key] = format_time(value, time_kind)
                elif key == "seconds" or key.endswith("_bottoming_s"):
                    entry[key] = int(value)
                else:
                    entry[key] = None if value != value else float(value)
            out.append(entry)
        return out

    @property
    def columns(self) -> list[str]:
        return ["cycle", *_RULES]
