"""The empty and loaded levels of one truck, learned from its own log.

Static strut pressure is load over cylinder area: the total strut force of a standing
truck is its sprung weight, empty or loaded. How heavy a truck is empty, how much a
load weighs on its struts and how its gas is charged differ from truck to truck and
from the profile's guesses, so the haul-cycle segmentation judges every second against
levels the log itself shows, not against profile constants:

- the load level (total strut force, a :data:`LEVEL_WINDOW`-second running median that
  the road's fluctuation and the bucket's spikes do not move) of a log that holds haul
  cycles has two modes, the empty truck and the loaded truck; Otsu's threshold (the
  split of the levels' histogram with the largest variance between the two sides) parts
  them, and the median of each side is its level;
- the two are accepted as levels when each side holds at least :data:`MIN_SIDE_S`
  seconds and they lie further apart than :data:`SEPARATION` times the spread (median
  absolute deviation) within the sides: a log of a truck that only stood, or only
  carried one load, has one mode and teaches nothing;
- every threshold of :mod:`~haulcli.pipeline.cycles.states` is then a fraction of the
  step between the levels (the *span*): multiplying every pressure by a factor, or
  adding an offset to every pressure, moves the levels and the span with the data and
  changes no cycle, state or pass.

What a log cannot show comes from the profile (:func:`prior`): a log that never holds
both an empty and a loaded truck gets the profile's empty strut forces and the weight
of its nominal payload as the span.

The levels are learned once, from the first :data:`LEARN_S` seconds kept (or, if those
hold one mode, the first 2, 4 … times as many, up to :data:`LEARN_MAX_S`; a shorter log
from all of it), so where the chunks are cut never changes them.

References
----------
N. Otsu, "A threshold selection method from gray-level histograms", IEEE Trans. Systems,
Man, and Cybernetics 9 (1979) 62–66.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from haulcli.contract import POSITIONS
from haulcli.models import suspension
from haulcli.pipeline.cycles.states import fluctuation, rolling_median

#: Running-median window of the load level the levels are learned from. [s]
LEVEL_WINDOW = 31
#: Seconds kept that the first attempt to learn the levels reads. [s]
LEARN_S = 4 * 3600
#: Longest stretch the levels are sought in before the profile's are taken. [s]
LEARN_MAX_S = 32 * 3600
#: Seconds each of the empty and the loaded side needs. [s]
MIN_SIDE_S = 60
#: The levels lie at least this many within-side spreads apart. [-]
SEPARATION = 6.0
#: Bins of the level histogram Otsu's threshold is sought in.
BINS = 256
#: Percentile of the road-fluctuation measure that is the truck at rest: a truck stands
#: for a larger share of its time than this (loading, queueing, dumping).
QUIET_PERCENTILE = 10.0
#: Share of the span above the empty level below which a second counts as empty for
#: the per-strut empty forces and pressures. [-]
EMPTY_SIDE = 0.1


@dataclass(frozen=True)
class Levels:
    """The levels one truck's haul cycles are judged against.

    Attributes
    ----------
    empty_kn : float
        Total strut force of the empty truck. [kN]
    span_kn : float
        Total strut force a typical load adds (loaded level − empty level). [kN]
    empty_forces_kn : ndarray
        Strut forces LF, RF, LR, RR of the empty truck: the payload's last-resort empty
        reference. [kN]
    standing_empty_kpa : ndarray
        Strut pressures LF, RF, LR, RR of the empty truck standing (NaN where the log
        shows no standing empty second, or from the profile). [kPa]
    source : str
        ``log`` (learned from the log's first ``seconds`` kept seconds) or ``profile``.
    seconds : int
        Seconds the levels were learned from (0 from the profile).
    quiet_kpa : float
        The strut pressures' fluctuation of the truck at rest: the
        :data:`QUIET_PERCENTILE` th percentile of the mean second-to-second change of the
        four pressures under a 21 s running median (NaN from the profile). [kPa]
    """

    empty_kn: float
    span_kn: float
    empty_forces_kn: np.ndarray
    standing_empty_kpa: np.ndarray
    source: str
    seconds: int = 0
    quiet_kpa: float = float("nan")

    @property
    def loaded_kn(self) -> float:
        """Total strut force of the typically loaded truck. [kN]"""
        return self.empty_kn + self.span_kn

    def record(self, area_m2: np.ndarray) -> dict:
        """The levels as the summary records them (``area_m2``: the struts' cylinder areas
        LF, RF, LR, RR, for the pressures)."""

        def each(values):
            return {p: _rounded(v, 1) for p, v in zip(POSITIONS, values, strict=True)}

        # Rounded to what the levels can tell (0.01 kN, 0.1 kPa, 1 kg): no float noise.
        return {
            "source": self.source,
            "seconds": int(self.seconds),
            "empty_kn": _rounded(self.empty_kn, 2),
            "loaded_kn": _rounded(self.loaded_kn, 2),
            "span_t": _rounded(self.span_kn / suspension.G, 3),
            "quiet_kpa": _rounded(self.quiet_kpa, 1),
            "empty_pressure_kpa": each(self.empty_forces_kn / area_m2),
            # Exactly the P_u --reference log takes (the parameters' reference pressures).
            "standing_empty_pressure_kpa": {
                p: None if v != v else float(v)
                for p, v in zip(POSITIONS, self.standing_empty_kpa, strict=True)
            },
        }


def _rounded(value, digits: int) -> float | None:
    """A float rounded to ``digits`` decimals (numpy's, which leaves no float noise);
    None for NaN."""
    value = float(value)
    return None if value != value else float(np.round(value, digits)) + 0.0


def prior(empty_forces_kn: np.ndarray, payload_t: float) -> Levels:
    """The levels a profile gives: its empty strut forces, its nominal payload's weight.

    Parameters
    ----------
    empty_forces_kn : ndarray
        The profile's empty strut forces LF, RF, LR, RR. [kN]
    payload_t : float
        The profile's nominal payload. [t]
    """
    forces = np.asarray(empty_forces_kn, dtype=float)
    return Levels(
        float(forces.sum()),
        float(payload_t * suspension.G),
        forces.copy(),
        np.full(4, np.nan),
        "profile",
    )


def otsu(values: np.ndarray, bins: int = BINS) -> float | None:
    """Otsu's threshold of ``values``: the split of their histogram (``bins`` bins over
    the 0.5th to 99.5th percentile) with the largest variance between the two sides;
    None when the values do not spread."""
    low, high = np.percentile(values, [0.5, 99.5])
    if not high > low:
        return None
    counts, edges = np.histogram(values, bins=bins, range=(low, high))
    centres = (edges[:-1] + edges[1:]) / 2
    weight = np.cumsum(counts)[:-1].astype(float)
    total = float(counts.sum())
    moment = np.cumsum(counts * centres)[:-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        below = moment / weight
        above = (moment[-1] + counts[-1] * centres[-1] - moment) / (total - weight)
        between = weight * (total - weight) * (below - above) ** 2
    between = np.where(np.isfinite(between), between, -1.0)
    return float(edges[int(np.argmax(between)) + 1])


def learn(forces: np.ndarray, area_m2: np.ndarray) -> Levels | None:
    """The levels of the seconds given, or None when they show one mode only.

    Parameters
    ----------
    forces : ndarray
        Strut forces (4 × seconds: LF, RF, LR, RR), gaps filled. [kN]
    area_m2 : ndarray
        Cylinder areas LF, RF, LR, RR. [m²]

    Returns
    -------
    Levels or None
        The levels (``source`` ``log``; the standing pressures NaN until
        :func:`with_standing` adds them).
    """
    n = forces.shape[1]
    if n < 2 * MIN_SIDE_S:
        return None
    level = rolling_median(forces.sum(axis=0), LEVEL_WINDOW)
    cut = otsu(level)
    if cut is None:
        return None
    low, high = level[level < cut], level[level >= cut]
    if min(len(low), len(high)) < MIN_SIDE_S:
        return None
    empty, loaded = float(np.median(low)), float(np.median(high))
    within = np.median(np.abs(low - empty)) + np.median(np.abs(high - loaded))
    span = loaded - empty
    if not span > SEPARATION * within:
        return None
    side = level < empty + EMPTY_SIDE * span
    quiet = float(np.percentile(fluctuation(forces.T / area_m2), QUIET_PERCENTILE))
    empty_forces = np.median(forces[:, side], axis=1)
    return Levels(empty, span, empty_forces, np.full(4, np.nan), "log", n, quiet)


def with_standing(
    levels: Levels, forces: np.ndarray, moving: np.ndarray, area_m2: np.ndarray
) -> Levels:
    """``levels`` with the strut pressures of the empty truck standing: the medians over
    the seconds (of ``forces``, 4 × seconds [kN]) that are empty and not ``moving``, when
    there are at least :data:`MIN_SIDE_S` of them (``area_m2``: cylinder areas)."""
    level = rolling_median(forces.sum(axis=0), LEVEL_WINDOW)
    standing = (level < levels.empty_kn + EMPTY_SIDE * levels.span_kn) & ~moving
    if standing.sum() < MIN_SIDE_S:
        return levels
    pressure = np.median(forces[:, standing], axis=1) / area_m2
    return dataclasses.replace(levels, standing_empty_kpa=pressure)
