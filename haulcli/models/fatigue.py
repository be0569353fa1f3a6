"""Fatigue from loads: rainflow cycles, a Basquin S-N curve and Miner's sum (issue 22).

A load series (a strut force, the frame's rack or pitch, in kN) is cut into cycles by
rainflow counting as ASTM E1049-85 defines it; each cycle's range ``S`` costs
``1 / N(S)`` of the life on a Basquin S-N curve ``N(S) = N_ref (S_ref / S)^m``, and the
costs add up (Miner's rule) to the damage ``D = Σ n_i / N(S_i)``. The equivalent
constant-amplitude range ``S_eq`` is the single range that, repeated ``N_eq`` times, does
the same damage.

The counting is fatpack's (:func:`fatpack.find_reversals`,
:func:`fatpack.find_rainflow_cycles`, :func:`fatpack.concatenate_reversals`): its
four-point algorithm takes out the closed (full) cycles and leaves a residue of
reversals, whose successive ranges are counted here as half cycles, as ASTM E1049-85
§5.4.4 counts the ranges left at the end of the history. fatpack's own
:func:`fatpack.find_rainflow_ranges` instead closes the residue on itself (a repeating
history); that is not what a single log is, so it is not used.

:class:`RainflowCounter` counts a series fed chunk by chunk, carrying the residue from
one chunk to the next, so that its cycles do not depend on where the chunks are cut.

Units: loads and ranges in kN (any unit works, if the S-N curve's range is in the same).
fatpack is imported where a count is made, so loading a truck profile does not load it.

References
----------
.. [1] ASTM E1049-85 (reapproved 2017), "Standard practices for cycle counting in
   fatigue analysis", §5.4.4 rainflow counting and its worked example.
.. [2] G. T. Frøseth, fatpack: fatigue analysis in Python (rainflow counting after
   ISO 12110-2 and Amzallag et al., Int. J. Fatigue 16 (1994) 287-293).
.. [3] O. H. Basquin, "The exponential law of endurance tests", Proc. ASTM 10 (1910);
   M. A. Miner, "Cumulative damage in fatigue", J. Appl. Mech. 12 (1945).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from haulcli.contract import FATIGUE_SERIES
from haulcli.models.frame import frame_loads

#: Names of the load series :func:`load_series` makes: the strut forces, then the frame's.
SERIES = FATIGUE_SERIES


@dataclass(frozen=True)
class SNCurve:
    """A Basquin S-N curve ``N(S) = N_ref (S_ref / S)^m`` with an optional endurance limit.

    Attributes
    ----------
    exponent : float
        Slope ``m`` of the curve in log-log (3 for welded steel details). [-]
    reference_range_kn : float
        Reference range ``S_ref``: the range that is good for ``N_ref`` cycles. For a force
        it is a choice of scale, not a material property (docs/model.md, Fatigue). [kN]
    reference_cycles : float
        Cycles ``N_ref`` the reference range is good for. [-]
    endurance_limit_kn : float or None
        Ranges below it do no damage; None: every range does. [kN]
    calibrated : bool
        Whether the curve was fitted to the truck's own details (a stress per kN and a
        detail's S-N curve, or failures). When not, a damage is a *relative damage
        index*: it ranks logs, places and struts, it does not tell a life.
    description : str
        Where the numbers come from.
    """

    exponent: float = 3.0
    reference_range_kn: float = 1000.0
    reference_cycles: float = 2.0e6
    endurance_limit_kn: float | None = None
    calibrated: bool = False
    description: str = ""

    @property
    def label(self) -> str:
        """What a damage on this curve is: ``Miner damage`` or ``relative damage index``."""
        return "Miner damage" if self.calibrated else "relative damage index"

    def cycles_to_failure(self, ranges):
        """:func:`cycles_to_failure` on this curve. [-]"""
        return cycles_to_failure(
            ranges,
            self.exponent,
            self.reference_range_kn,
            self.reference_cycles,
            self.endurance_limit_kn,
        )

    def damage(self, cycles: Cycles) -> float:
        """:func:`miner_damage` of counted ``cycles`` on this curve. [-]"""
        return miner_damage(
            cycles.ranges,
            cycles.counts,
            self.exponent,
            self.reference_range_kn,
            self.reference_cycles,
            self.endurance_limit_kn,
        )

    def equivalent_range(self, cycles: Cycles, equivalent_cycles: float) -> float:
        """:func:`equivalent_range` of counted ``cycles`` with this curve's exponent. [kN]"""
        return equivalent_range(cycles.ranges, cycles.counts, self.exponent, equivalent_cycles)


@dataclass(frozen=True)
class Cycles:
    """Rainflow cycles of one load series, full and half alike.

    Attributes
    ----------
    ranges : ndarray
        Range of each cycle, from its peak to its valley (≥ 0). [kN]
    means : ndarray
        Mean of each cycle, halfway between its peak and its valley. [kN]
    counts : ndarray
        1.0 for a full cycle, 0.5 for a half cycle (a range of the residue). [-]
    """

    ranges: np.ndarray
    means: np.ndarray
    counts: np.ndarray

    @property
    def total(self) -> float:
        """Cycles counted, a half cycle as 0.5. [-]"""
        return float(self.counts.sum())

    @classmethod
    def of_pairs(cls, full, half) -> Cycles:
        """Cycles from fatpack's (start, end) pairs: ``full`` ones counted 1, ``half`` 0.5."""
        full = np.asarray(full, dtype=float).reshape(-1, 2)
        half = np.asarray(half, dtype=float).reshape(-1, 2)
        pairs = np.concatenate([full, half])
        counts = np.concatenate([np.ones(len(full)), np.full(len(half), 0.5)])
        return cls(np.abs(pairs[:, 1] - pairs[:, 0]), 0.5 * (pairs[:, 0] + pairs[:, 1]), counts)


def reversals(values) -> np.ndarray:
    """The reversals (peaks and valleys) of a load series, with its first and last sample.

    Parameters
    ----------
    values : array_like
        The load series; NaN and infinite samples are skipped. [kN]

    Returns
    -------
    ndarray
        The series' own values at its reversals, in order: the first sample, every peak
        and valley (a flat top or bottom once), the last sample. One value for a
        constant series, none for an empty one.

    Notes
    -----
    :func:`fatpack.find_reversals` sorts the samples into load classes spread evenly
    between the series' minimum and maximum and filters the classes' peaks and valleys.
    It is given the samples' ranks (0 for the smallest distinct value, 1 for the next,
    ...) with one class per rank: the classes are then exact, so the reversals are the
    samples' own values and do not depend on the series' extremes, which differ from
    chunk to chunk.

    Examples
    --------
    >>> reversals([0.0, 1.0, 3.0, 3.0, 2.0, np.nan, -1.0, 0.5]).tolist()
    [0.0, 3.0, -1.0, 0.5]
    """
    import fatpack

    y = np.asarray(values, dtype=float).ravel()
    y = y[np.isfinite(y)]
    levels, ranks = np.unique(y, return_inverse=True)
    if levels.size < 2:
        return y[:1].copy()
    steps = np.diff(ranks)
    steps = steps[steps != 0]
    if (steps > 0).all() or (steps < 0).all():  # monotone: fatpack needs a turn
        return y[[0, -1]]
    _, index = fatpack.find_reversals(ranks.astype(float), k=levels.size - 1)
    return y[index]


class RainflowCounter:
    """Rainflow counting (ASTM E1049-85) of one load series fed chunk by chunk.

    Each chunk's reversals are joined to the residue the chunks before left
    (:func:`fatpack.concatenate_reversals`) and counted with
    :func:`fatpack.find_rainflow_cycles`; the full cycles are kept, the new residue is
    carried on. The full cycles and the residue therefore do not depend on the chunk
    sizes: any cut gives what the whole series gives at once. :meth:`finish` adds the
    residue's ranges as half cycles.

    NaN (and infinite) samples are skipped; a gap in time restarts nothing: the samples
    either side of it are adjacent in the load sequence, as rainflow counting takes a
    sequence of loads, not a signal in time.

    Examples
    --------
    ASTM E1049-85's rainflow example, in two chunks:

    >>> counter = RainflowCounter().update([-2, 1, -3, 5]).update([-1, 3, -4, 4, -2])
    >>> cycles = counter.finish()
    >>> sorted(zip(cycles.ranges.tolist(), cycles.counts.tolist(), strict=True))
    [(3.0, 0.5), (4.0, 0.5), (4.0, 1.0), (6.0, 0.5), (8.0, 0.5), (8.0, 0.5), (9.0, 0.5)]
    """

    def __init__(self) -> None:
        self._residue = np.empty(0)
        self._full: list[np.ndarray] = []
        #: Finite samples counted so far. [-]
        self.samples = 0

    @property
    def residue(self) -> np.ndarray:
        """The reversals not yet closed into a full cycle (a copy). [kN]"""
        return self._residue.copy()

    def update(self, values) -> RainflowCounter:
        """Count the next chunk of the series (a 1-d array; NaN samples are skipped).

        Returns the counter itself, so updates can be chained.
        """
        y = np.asarray(values, dtype=float).ravel()
        y = y[np.isfinite(y)]
        if not y.size:
            return self
        self.samples += y.size
        if self._residue.size:
            # The last residue point is the last sample seen: the join is at one value,
            # where concatenate_reversals drops that point once if it is no reversal.
            # (fatpack 0.7.8 joins two different values wrongly where the step across
            # the join runs on into the second part: it drops the reversal before the
            # join and keeps the point after it, which is none. A join at one value
            # never takes that path.)
            y = np.concatenate([self._residue[-1:], y])
        new = reversals(y)
        if new.size < 2:  # nothing but the last sample again
            if not self._residue.size:
                self._residue = new
            return self
        import fatpack

        joined = (
            fatpack.concatenate_reversals(self._residue, new) if self._residue.size >= 2 else new
        )
        full, self._residue = fatpack.find_rainflow_cycles(joined)
        if full.size:
            self._full.append(full.reshape(-1, 2))
        return self

    def finish(self) -> Cycles:
        """The full cycles counted so far and the residue's ranges as half cycles.

        The counter is left as it is: more chunks may follow, and a later ``finish``
        counts them too.
        """
        full = np.concatenate(self._full) if self._full else np.empty((0, 2))
        res = self._residue
        half = np.column_stack([res[:-1], res[1:]]) if res.size >= 2 else np.empty((0, 2))
        return Cycles.of_pairs(full, half)


def count_cycles(values) -> Cycles:
    """Rainflow cycles (ASTM E1049-85) of a whole load series: :class:`RainflowCounter` fed
    it in one chunk. NaN samples are skipped. [kN]"""
    return RainflowCounter().update(values).finish()


def cycles_to_failure(ranges, exponent, reference_range, reference_cycles, endurance_limit=None):
    """Cycles to failure at each range on a Basquin S-N curve.

    Parameters
    ----------
    ranges : float or ndarray
        Load ranges ``S``. [kN]
    exponent : float
        Slope ``m``. [-]
    reference_range : float
        ``S_ref``, good for ``reference_cycles``. [kN]
    reference_cycles : float
        ``N_ref``. [-]
    endurance_limit : float, optional
        Ranges below it never fail (infinite cycles). [kN]

    Returns
    -------
    ``N(S) = N_ref (S_ref / S)^m``; infinite for a zero range and below the endurance
    limit. [-]

    Examples
    --------
    Half the reference range lasts 2^3 = 8 times as long on a curve of slope 3:

    >>> print(f"{cycles_to_failure(500.0, 3, 1000.0, 2e6):.3g}")
    1.6e+07
    """
    s = np.asarray(ranges, dtype=float)
    with np.errstate(divide="ignore"):
        n = reference_cycles * (reference_range / s) ** exponent
    if endurance_limit is not None:
        n = np.where(s < endurance_limit, np.inf, n)
    return n if n.ndim else float(n)


def miner_damage(
    ranges, counts, exponent, reference_range, reference_cycles, endurance_limit=None
) -> float:
    """Miner's sum of cycles on a Basquin S-N curve.

    Parameters
    ----------
    ranges, counts : ndarray
        Each cycle's range [kN] and count (1 full, 0.5 half) [-].
    exponent, reference_range, reference_cycles, endurance_limit :
        The curve, as :func:`cycles_to_failure`.

    Returns
    -------
    ``D = Σ n_i / N(S_i) = Σ n_i (S_i / S_ref)^m / N_ref`` over the ranges at or above
    the endurance limit. [-]

    Examples
    --------
    A million cycles at the reference range use half of its two million:

    >>> miner_damage([1000.0], [1e6], 3, 1000.0, 2e6)
    0.5
    """
    s = np.asarray(ranges, dtype=float)
    n = np.asarray(counts, dtype=float)
    if endurance_limit is not None:
        keep = s >= endurance_limit
        s, n = s[keep], n[keep]
    return float(np.sum(n * (s / reference_range) ** exponent) / reference_cycles)


def equivalent_range(ranges, counts, exponent, equivalent_cycles) -> float:
    """The constant-amplitude range that does the cycles' damage in ``equivalent_cycles``.

    Parameters
    ----------
    ranges, counts : ndarray
        Each cycle's range [kN] and count [-].
    exponent : float
        Slope ``m`` of the S-N curve. [-]
    equivalent_cycles : float
        ``N_eq``: how many cycles of the equivalent range. [-]

    Returns
    -------
    ``S_eq = (Σ n_i S_i^m / N_eq)^(1/m)``: it depends on the curve's slope only, not on
    its reference range or cycles (every range counts: no endurance limit). [kN]

    Examples
    --------
    One cycle of 2000 kN does the damage of eight of 1000 kN at slope 3:

    >>> print(f"{equivalent_range([2000.0], [1.0], 3, 8):.6g}")
    1000
    """
    s = np.asarray(ranges, dtype=float)
    n = np.asarray(counts, dtype=float)
    return float((np.sum(n * s**exponent) / equivalent_cycles) ** (1.0 / exponent))


def rainflow_matrix(cycles: Cycles, range_width: float, mean_width: float) -> dict:
    """Counts of cycles by range and mean, as a long table (one row a non-empty cell).

    The bins are multiples of ``range_width`` and ``mean_width`` (from 0 for the range),
    so the tables of any logs line up and add: sum ``count`` grouped by the four edges.
    A bin holds the values from its low edge up to, not including, its high edge. The
    counts are binned by :func:`fatpack.find_rainflow_matrix`.

    Parameters
    ----------
    cycles : Cycles
        Counted cycles.
    range_width, mean_width : float
        Bin widths of the range and of the mean. [kN]

    Returns
    -------
    dict of ndarray
        Columns ``range_lo``, ``range_hi``, ``mean_lo``, ``mean_hi`` [kN] and ``count``
        [-], by range then mean (ready for ``pandas.DataFrame`` or a Parquet table).

    Examples
    --------
    >>> table = rainflow_matrix(count_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2]), 5.0, 5.0)
    >>> [(float(a), float(b), float(c)) for a, b, c in
    ...  zip(table["range_lo"], table["mean_lo"], table["count"])]
    [(0.0, -5.0, 1.0), (0.0, 0.0, 1.0), (5.0, 0.0, 2.0)]
    """
    import fatpack

    if not range_width > 0 or not mean_width > 0:
        raise ValueError("rainflow_matrix: the bin widths must be > 0")
    names = ("range_lo", "range_hi", "mean_lo", "mean_hi", "count")
    if not cycles.counts.size:
        return {name: np.empty(0) for name in names}
    r_top = int(np.floor(cycles.ranges.max() / range_width)) + 1
    m_low = int(np.floor(cycles.means.min() / mean_width))
    m_top = int(np.floor(cycles.means.max() / mean_width)) + 1
    if r_top * (m_top - m_low) > 10_000_000:
        raise ValueError("rainflow_matrix: over ten million cells; use wider bins")
    range_edges = np.arange(r_top + 1) * range_width
    mean_edges = np.arange(m_low, m_top + 1) * mean_width
    data = np.column_stack([cycles.ranges, cycles.means])
    matrix = fatpack.find_rainflow_matrix(data, range_edges, mean_edges, counts=cycles.counts)
    row, col = np.nonzero(matrix)
    return {
        "range_lo": range_edges[row],
        "range_hi": range_edges[row + 1],
        "mean_lo": mean_edges[col],
        "mean_hi": mean_edges[col + 1],
        "count": matrix[row, col],
    }


def load_series(forces) -> dict:
    """The load series fatigue is counted on: each strut's force and the frame's rack and
    pitch (:func:`frame_loads`), named as :data:`SERIES`.

    Parameters
    ----------
    forces : ndarray
        Strut forces, shape (seconds, 4), columns LF, RF, LR, RR. [kN]

    Returns
    -------
    dict of ndarray
        ``LF``, ``RF``, ``LR``, ``RR``, ``rack``, ``pitch``. [kN]
    """
    forces = np.asarray(forces, dtype=float)
    struts = dict(zip(SERIES[:4], np.moveaxis(forces, -1, 0), strict=True))
    return {**struts, **frame_loads(forces)}


def count_all(loads: Mapping) -> dict:
    """:func:`count_cycles` of every series of ``loads`` (name to series), by name."""
    return {name: count_cycles(values) for name, values in loads.items()}


def damage_table(cycles: Mapping, curve: SNCurve, equivalent_cycles: float) -> dict:
    """Fatigue of each named series' cycles on one S-N curve, a row a series.

    Parameters
    ----------
    cycles : mapping of str to Cycles
        Counted cycles by series name (:func:`count_all`, or each
        :meth:`RainflowCounter.finish`).
    curve : SNCurve
        The S-N curve (the truck profile's ``fatigue``).
    equivalent_cycles : float
        ``N_eq`` of the equivalent ranges (e.g. the log's seconds: a 1 Hz equivalent). [-]

    Returns
    -------
    dict of list
        Columns ``series``; ``cycles`` counted (a half as 0.5) [-]; ``largest_range_kn``
        [kN]; ``damage`` (Miner's sum; a *relative damage index* where ``calibrated`` is
        false) [-]; ``equivalent_range_kn`` [kN]; ``calibrated`` (the curve's flag).
    """
    rows: dict[str, list[Any]] = {
        "series": [],
        "cycles": [],
        "largest_range_kn": [],
        "damage": [],
        "equivalent_range_kn": [],
        "calibrated": [],
    }
    for name, each in cycles.items():
        rows["series"].append(str(name))
        rows["cycles"].append(each.total)
        rows["largest_range_kn"].append(float(each.ranges.max()) if each.ranges.size else 0.0)
        rows["damage"].append(curve.damage(each))
        rows["equivalent_range_kn"].append(curve.equivalent_range(each, equivalent_cycles))
        rows["calibrated"].append(bool(curve.calibrated))
    return rows
