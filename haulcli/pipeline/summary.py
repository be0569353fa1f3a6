"""The summary's per-position statistics, accumulated chunk by chunk.

:class:`Extremes` keeps each position's extremes (and when they happened) and its
bottoming and topping-out seconds. It merges chunks exactly, so where a log is cut never
changes its summary, and its memory does not grow with the number of seconds. The
per-cycle statistics are the haul cycles' (:mod:`haulcli.pipeline.cycles.tracker`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from haulcli.contract import PositionSummary, format_time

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
    ("max_ground_strain_total", "ground_strain_total", True),
    ("max_ground_strain_permanent", "ground_strain_permanent", True),
    ("max_rut_depth_m", "rut_depth_m", True),
)
#: With bands: the largest value of each band end (``<name>_low``, ``<name>_high``).
BAND_EXTREMES = tuple(
    (f"{name}_{end}", f"{column}_{end}", True)
    for name, column in (
        ("max_ground_strain_total", "ground_strain_total"),
        ("max_ground_strain_permanent", "ground_strain_permanent"),
        ("max_rut_depth_m", "rut_depth_m"),
    )
    for end in ("low", "high")
)


@dataclass
class Extremes:
    """One position's extremes and counts over a log."""

    oilsand: bool = False
    bands: bool = False
    samples: int = 0
    values: dict = field(default_factory=dict)
    at: dict = field(default_factory=dict)
    bottoming_seconds: int = 0
    topping_seconds: int = 0

    @property
    def table(self):
        return EXTREMES + (OILSAND_EXTREMES if self.oilsand else ())

    @property
    def band_table(self):
        return BAND_EXTREMES if self.oilsand and self.bands else ()

    def update(self, values: dict, valid, seconds, bottoming, topping) -> None:
        """Add one chunk: the position's columns, valid rows, bottoming and topping flags."""
        self.samples += int(valid.sum())
        for name, column, largest in self.table + self.band_table:
            self._extreme(name, np.asarray(values[column], dtype=float), seconds, largest)
        self.bottoming_seconds += int(bottoming.sum())
        if topping is not None:
            self.topping_seconds += int(topping.sum())

    def _extreme(self, name: str, values: np.ndarray, seconds: np.ndarray, largest: bool):
        if not len(values):
            return
        old = self.values.get(name)
        # Every sample finite (the extreme is): the extreme is looked for only where it
        # beats the one kept; argmax (argmin) takes its first sample.
        top = values.max() if largest else values.min()
        if np.isfinite(top):
            if old is None or (top > old if largest else top < old):
                i = int(np.argmax(values) if largest else np.argmin(values))
                self.values[name], self.at[name] = float(values[i]), float(seconds[i])
            return
        # The first finite sample of the largest (smallest) value: the others stand in as
        # -inf (+inf), which no finite value is, and argmax (argmin) takes the first.
        filled = np.where(np.isfinite(values), values, -np.inf if largest else np.inf)
        i = int(np.argmax(filled) if largest else np.argmin(filled))
        if not np.isfinite(filled[i]):  # no finite sample
            return
        if old is None or (values[i] > old if largest else values[i] < old):
            self.values[name], self.at[name] = float(values[i]), float(seconds[i])

    def summary(self, time_kind: str, events: int, topping: bool) -> PositionSummary:
        """The position's entry of the summary."""
        # Keyed by the extremes' names (EXTREMES ...), each a key of PositionSummary.
        entry: dict[str, Any] = {"samples": self.samples}
        for name, _, _ in self.table:
            entry[name] = self.values.get(name)
            entry[f"{name}_at"] = format_time(self.at.get(name, np.nan), time_kind)
        for name, _, _ in self.band_table:
            entry[name] = self.values.get(name)
        entry["bottoming_events"] = events
        entry["bottoming_seconds"] = self.bottoming_seconds
        if topping:
            entry["topping_out_seconds"] = self.topping_seconds
        return cast(PositionSummary, entry)
