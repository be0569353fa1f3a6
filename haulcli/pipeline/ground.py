"""Oil-sand ground state: which seconds stand still, and the Burgers memory of each stop.

Where the truck moves, each second loads fresh ground for one second (thesis §6.3.2).
Where it stands, the patch under each tire carries the whole stop's stress history
through the Burgers recursion, and the loading cycle n counts the stop's seconds, so the
oil-sand constant C(n) falls as the stop goes on. Both the stop and its memory continue
across chunks; a gap longer than ``--max-gap`` (a screen restart) ends a stop.

With bands, the same recursion runs at the two ends of the ground profile's published
parameter ranges in the same pass: ``_low`` columns with the least strain (the most
viscous ground), ``_high`` with the most.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from haulcli.models import oilsand
from haulcli.pipeline import chain
from haulcli.profiles import Ground, Truck

#: Below this ground speed a second is standing (the same patch loaded again). [km/h]
STANDING_SPEED = 0.5


@dataclass(frozen=True)
class Stops:
    """Per row of a chunk: standing or not, the stop it belongs to, and its cycle n."""

    standing: np.ndarray
    stop: np.ndarray
    start: np.ndarray
    """First second of the row's stop (NaN before the first stop). [s]"""
    cycle: np.ndarray
    """Loading cycle n: the second of the stop when standing, the pass when moving."""


@dataclass(frozen=True)
class _Memory:
    """Burgers memory of one position's standing tire."""

    stop: int = -1
    delayed: float = 0.0
    permanent: float = 0.0
    last_seconds: float = np.nan


class GroundState:
    """Standing and moving seconds of one log on oil sand, and each position's memory.

    Parameters
    ----------
    truck : Truck
        The truck profile (tire).
    ground : Ground
        The ground profile (Burgers body, sinkage constants, ranges).
    has_speed : bool
        Whether the log has a ground-speed channel.
    ground_mode : str or None
        ``standing`` or ``moving``: every second, where there is no speed; the fallback
        for seconds whose speed is missing.
    passes : int
        Which pass over this road: the loading cycle n of moving seconds.
    bands : bool
        Also compute the ``_low`` and ``_high`` ends of the uncertainty band.
    """

    def __init__(
        self,
        truck: Truck,
        ground: Ground,
        has_speed: bool,
        ground_mode: str | None,
        passes: int,
        bands: bool = False,
    ):
        self.truck, self.ground, self.has_speed = truck, ground, has_speed
        self.ground_mode, self.passes = ground_mode, passes
        self.variants = (None, "low", "high") if bands else (None,)
        self._memory: dict[tuple, _Memory] = {}
        self._standing_before = False
        self._stop_start = np.nan
        self._stops = 0
        self.standing_seconds = 0

    def stops(self, seconds, speed, keep, restart) -> Stops:
        """Which rows of a chunk stand still, which stop they belong to, and their n."""
        n = len(seconds)
        fallback = self.ground_mode == "standing"
        if self.has_speed:
            standing = np.where(np.isnan(speed), fallback, speed < STANDING_SPEED)
        else:
            standing = np.full(n, fallback)
        standing &= keep
        kept = np.flatnonzero(keep)
        before = (
            np.r_[self._standing_before, standing[kept][:-1]] if kept.size else np.array([], bool)
        )
        starts = np.zeros(n, bool)
        starts[kept] = standing[kept] & (~before | restart[kept])
        stop = self._stops + np.cumsum(starts)
        start_seconds = _ffill(np.where(starts, seconds, np.nan), self._stop_start)
        if kept.size:
            self._standing_before = bool(standing[kept][-1])
        if n:
            self._stops, self._stop_start = int(stop[-1]), float(start_seconds[-1])
        cycle = np.where(standing, seconds - start_seconds + 1.0, float(self.passes))
        self.standing_seconds += int(standing.sum())
        return Stops(standing, stop, start_seconds, cycle)

    def values(self, position: str, tire_force, valid, seconds, stops: Stops) -> dict:
        """Every oil-sand column of one position for one chunk, memory carried on."""
        values = chain.oilsand_ground(tire_force, stops.cycle, self.truck, self.ground)
        stress = values["ground_stress_kpa"]
        rows = np.flatnonzero(stops.standing & valid)
        for band in self.variants:
            burgers = self.ground.burgers(band)
            # Moving: each second meets fresh ground for one second (thesis §6.3.2).
            elastic, delayed, permanent = (
                np.array(s, dtype=float) for s in oilsand.burgers_creep(stress, 1.0, **burgers)
            )
            if rows.size:
                key = (position, band)
                self._recursion(key, rows, seconds, stress, stops, delayed, permanent, burgers)
            suffix = f"_{band}" if band else ""
            area = values["contact_area_m2"]
            values.update(chain.ground_strain(elastic, delayed, permanent, area, suffix))
        return values

    def _recursion(self, key, rows, seconds, stress, stops, delayed, permanent, burgers):
        """Burgers recursion over each stop's samples, every stop of the chunk at once
        (:func:`~haulcli.models.oilsand.burgers_strain_runs`, each stop as on its own); a
        stop the chunk's first continues from the last chunk's memory."""
        memory = self._memory.get(key, _Memory())
        stop_of = stops.stop[rows]
        starts = np.r_[0, np.flatnonzero(np.diff(stop_of)) + 1]
        k = len(starts)
        # Each stop's strains and time before its first sample: fresh ground a second
        # before the stop began, or where the last chunk left the same stop.
        first_d, first_p = np.zeros(k), np.zeros(k)
        before = stops.start[rows[starts]] - 1.0
        if int(stop_of[0]) == memory.stop:
            first_d[0], first_p[0], before[0] = (
                memory.delayed,
                memory.permanent,
                memory.last_seconds,
            )
        times = seconds[rows]
        previous = np.r_[np.nan, times[:-1]]
        previous[starts] = before
        strain = oilsand.burgers_strain_runs(
            stress[rows], times - previous, starts, first_d, first_p, **burgers
        )
        delayed[rows], permanent[rows] = strain.delayed, strain.permanent
        self._memory[key] = _Memory(
            int(stop_of[-1]),
            float(strain.delayed[-1]),
            float(strain.permanent[-1]),
            float(times[-1]),
        )


def _ffill(values: np.ndarray, initial: float) -> np.ndarray:
    """Forward-fill NaNs, starting from ``initial``."""
    filled = np.r_[initial, values]
    index = np.where(np.isnan(filled), 0, np.arange(filled.size))
    np.maximum.accumulate(index, out=index)
    return filled[index][1:]
