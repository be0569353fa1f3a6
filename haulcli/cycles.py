"""Per-haul-cycle statistics from the log's cycle counter, accumulated chunk by chunk.

A cycle is every second carrying the same value of the log's cycle channel (VIMS
``Cycle``). For each: when it started and ended, its seconds, the largest payload and
speed, and per position the smallest stroke, the largest pressure and the bottoming
seconds. A cycle cut by a chunk boundary is merged; memory grows with the number of
cycles, not of seconds.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from haulcli.profiles import POSITIONS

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
    """Accumulates per-cycle statistics over the chunks of one log."""

    def __init__(self):
        self._table: pd.DataFrame | None = None

    def update(self, chunk, kept: np.ndarray, per_position: dict, valid: dict) -> None:
        """Add one chunk: its cycle channel, kept rows and per-position values."""
        cycle = chunk.optional.get("cycle")
        if cycle is None:
            return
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

    def rows(self, format_time) -> list[dict]:
        """One dict per cycle, in the order the cycles started."""
        if self._table is None:
            return []
        table = self._table.sort_values("start")
        out = []
        for cycle, row in zip(table.index, table.to_dict("records"), strict=True):
            entry = {"cycle": int(cycle) if float(cycle).is_integer() else float(cycle)}
            for key, value in row.items():
                if key in ("start", "end"):
                    entry[key] = format_time(value)
                elif key == "seconds" or key.endswith("_bottoming_s"):
                    entry[key] = int(value)
                else:
                    entry[key] = None if value != value else float(value)
            out.append(entry)
        return out

    @property
    def columns(self) -> list[str]:
        return ["cycle", *_RULES]
