"""Is a log's pressure unit right? The strut pressures a screen has seen, tallied per
position, held against what any loaded strut has and against the truck profile.

Two checks, made once the whole log is screened (:meth:`PressureTally.check_units`):

- many pressures below :data:`UNIT_FLOOR_KPA` as read is an error (``unit``) naming the
  unit that would bring the median into :data:`UNIT_HINT_KPA`;
- a unit physics contradicts is a warning (``implausible-unit``, an error under
  ``--strict``) naming the likely unit and the ``--units`` to pass, whether the unit came
  from the header or from ``--units``. A unit is called wrong only when all of this holds:
  most seconds sit below the profile's empty-truck pressure (or above its loaded one);
  the log as read is implausible for any truck of the kind (its loaded struts below
  :data:`KIND_LOADED_SHARE` of the profile's loaded pressure where the log shows a
  load, or its lightest seconds above :data:`KIND_EMPTY_CEILING` times it); and a
  conversion (psi, bar, MPa, kPa) puts the log in the profile's range
  (:data:`PROFILE_BAND`). A truck that is genuinely lighter or charged otherwise (empty
  struts at 2-3 MPa where the profile has 5.6) is never called the wrong unit.

Without a truck profile (``haulcli check``) the physics check holds the log against the
default truck profile, the kind haulcli is built for.
"""

from __future__ import annotations

import numpy as np

from haulcli.io.columns import PRESSURE_UNITS
from haulcli.profiles import POSITIONS

#: Per-sample plausibility band for a strut pressure. [kPa]
PLAUSIBLE_KPA = (300.0, 80000.0)
#: A truck on its wheels never has this little in a strut; a log with many samples below
#: it is in another unit. [kPa]
UNIT_FLOOR_KPA = 1000.0
#: Share of samples below ``UNIT_FLOOR_KPA`` above which the unit is refused.
UNIT_FLOOR_SHARE = 0.2
#: A typical loaded-strut pressure falls in this band; a unit that brings the median into
#: it is the one suggested. [kPa]
UNIT_HINT_KPA = (1500.0, 40000.0)
#: Positive pressures kept per position for the unit check: chunks, and rows per chunk.
UNIT_SAMPLE_CHUNKS = 20
UNIT_SAMPLE_ROWS = 5000
#: The truck profile's empty and loaded strut pressures, widened by these factors, are
#: the range a log's low and high pressures (10th and 90th percentile) fall in when its
#: unit is right: the range a conversion must bring a suspect log into.
PROFILE_BAND = (0.3, 2.0)
#: Any truck of the profile's kind, however light or charged, holds at least this share
#: of the profile's loaded (1 g) pressure in a loaded strut: a log whose loaded struts
#: (its 90th percentile, where it shows a load) stay below it is not a truck's as read
#: (about 3 MPa on the CAT 797B's front struts).
KIND_LOADED_SHARE = 0.3
#: ... and its lightest seconds (10th percentile) never sit above this many times the
#: profile's loaded pressure.
KIND_EMPTY_CEILING = 1.5
#: A log shows a load when a position's 90th percentile is this many times its 10th (empty
#: and loaded seconds), or the rear struts' median this many times the front's (a truck
#: loaded throughout: the load sits on the rear axle).
LOAD_RATIO = 1.5


class ProfileBand(dict):
    """Position to the (empty, loaded) strut pressures of a truck profile at rest [kPa],
    with the profile's name (:attr:`truck`) for messages."""

    truck: str = ""


def expected_pressures(truck) -> ProfileBand:
    """Per position, the strut pressures of the truck profile's empty and loaded truck at
    rest: the band a log's typical pressure falls in when its unit is right. [kPa]"""
    band = ProfileBand()
    band.truck = truck.name
    for position in POSITIONS:
        strut = truck.strut(position)
        empty = strut.empty_pressure_kpa or strut.reference_pressure_kpa
        band[position] = (float(empty), float(strut.force_1g_kn / strut.cylinder_area_m2))
    return band


def default_pressures() -> ProfileBand:
    """:func:`expected_pressures` of the default truck profile (for ``haulcli check``,
    which is given no truck)."""
    from haulcli.profiles import load_truck

    return expected_pressures(load_truck())


class PressureTally:
    """Per position: positive samples, unusable samples, samples below the floor, and a
    bounded sample of the positive pressures (memory does not grow with the log)."""

    def __init__(self):
        self.samples = dict.fromkeys(POSITIONS, 0)
        self.dropped = dict.fromkeys(POSITIONS, 0)
        self.below_floor = dict.fromkeys(POSITIONS, 0)
        self.positive_values: dict[str, list[np.ndarray]] = {p: [] for p in POSITIONS}
        #: Position to the unit the unit checks found likely (:meth:`check_units`).
        self.likely: dict[str, str] = {}

    def add(self, position: str, values: np.ndarray, keep: np.ndarray, valid: np.ndarray):
        """Count a chunk's pressures of one position (``keep``: rows kept, ``valid``:
        samples usable)."""
        positive = keep & (values > 0)
        self.below_floor[position] += int((values[positive] < UNIT_FLOOR_KPA).sum())
        if len(self.positive_values[position]) < UNIT_SAMPLE_CHUNKS:
            # A copy: a view would hold the chunk's whole array.
            self.positive_values[position].append(values[positive][:UNIT_SAMPLE_ROWS].copy())
        self.samples[position] += int(positive.sum())
        self.dropped[position] += int(keep.sum() - valid.sum())

    def check_units(
        self, problems, units: dict, expected: dict | None, columns: dict, absent, sources=None
    ) -> None:
        """Both unit checks, their problems added to ``problems`` (a
        :class:`~haulcli.io.validation.Problems`). ``units``: each position's unit as
        read; ``expected``: the profile's bands (:func:`expected_pressures`), None for the
        default profile's; ``columns``: the log's column names; ``absent``: positions
        without a column; ``sources``: where each position's unit came from (``header``,
        ``option`` or ``default``), for the hint."""
        flagged = self._unit_floor(problems, units)
        sources = sources if sources is not None else getattr(units, "sources", None)
        if expected is None:
            expected = default_pressures()
        found = {
            p: self._percentiles(p)
            for p in POSITIONS
            if p not in flagged and p not in absent and p in expected
        }
        stats = {p: s for p, s in found.items() if s is not None}
        loaded = _shows_load(stats)
        for position, (low, median, high) in stats.items():
            unit = units.get(position) or "kpa"
            source = (sources or {}).get(position, "default")
            self._physics(
                problems, position, unit, source, (low, median, high), expected, loaded, columns
            )

    def _percentiles(self, position: str) -> tuple[float, float, float] | None:
        """The 10th, 50th and 90th percentile of a position's sampled pressures as read
        (plausible ones only, unless most are implausible: a unit far off). [kPa]"""
        sampled = [v for v in self.positive_values[position] if v.size]
        values = np.concatenate(sampled or [np.empty(0)])
        values = values[np.isfinite(values)]
        plausible = values[(values >= PLAUSIBLE_KPA[0]) & (values <= PLAUSIBLE_KPA[1])]
        if plausible.size >= values.size / 2:  # stray samples do not decide; a wrong unit does
            values = plausible
        if not values.size:
            return None
        low, median, high = np.percentile(values, [10, 50, 90])
        return float(low), float(median), float(high)

    def _unit_floor(self, problems, units: dict) -> set[str]:
        """A unit that leaves many pressures below any loaded strut's: refused."""
        flagged = set()
        sources = getattr(units, "sources", None) or {}
        for position, count in self.samples.items():
            if not count or self.below_floor[position] / count <= UNIT_FLOOR_SHARE:
                continue
            flagged.add(position)
            values = np.concatenate(self.positive_values[position])
            median = float(np.percentile(values, 50, method="lower"))
            unit = units.get(position) or "kpa"
            hint = ""
            raw = median / PRESSURE_UNITS[unit]
            source = sources.get(position, "default")
            for name, factor in PRESSURE_UNITS.items():
                if name != unit and UNIT_HINT_KPA[0] <= raw * factor <= UNIT_HINT_KPA[1]:
                    self.likely[position] = name
                    hint = (
                        f"; it looks like {_UNIT_NAMES[name]}: pass --units {name}"
                        f"{_override(source)}"
                    )
                    break
            share = self.below_floor[position] / count
            problems.add(
                "unit",
                f"{share:.0%} of the pressures are below {UNIT_FLOOR_KPA:g} kPa "
                f"read in {_read_as(unit, source)} (median {median:g} kPa), too low for a "
                f"loaded strut{hint}",
                column=position,
                value=median,
            )
        return flagged

    def _physics(
        self, problems, position, unit, source, stats, expected, loaded: bool, columns
    ) -> None:
        """The unit physics contradicts: a warning naming the likely unit (see the module
        docstring for when a unit is called wrong)."""
        low, median, high = stats
        empty, full = expected[position]
        floor, ceiling = empty * PROFILE_BAND[0], full * PROFILE_BAND[1]
        if median < empty and loaded and high < KIND_LOADED_SHARE * full:
            why = (
                f"its loaded struts stay below {KIND_LOADED_SHARE * full:.0f} kPa, less than "
                "any truck of the kind holds loaded"
            )
        elif median > full and low > KIND_EMPTY_CEILING * full:
            why = (
                f"even its lightest seconds are above {KIND_EMPTY_CEILING * full:.0f} kPa, "
                "more than any truck of the kind holds loaded at rest"
            )
        else:
            return
        likely = None
        for name, factor in PRESSURE_UNITS.items():
            f = factor / PRESSURE_UNITS[unit]
            if name != unit and low * f >= floor and high * f <= ceiling:
                likely, low_as, high_as = name, low * f, high * f
                break
        if likely is None:
            return  # no unit fits either: not a unit the check can name
        self.likely[position] = likely
        problems.add(
            "implausible-unit",
            f"{position}: {low:.0f}-{high:.0f} kPa read in {_read_as(unit, source)} (10th to "
            f"90th percentile): {why}; in {_UNIT_NAMES[likely]} they would be "
            f"{low_as:.0f}-{high_as:.0f} kPa, in the range of the "
            f"{getattr(expected, 'truck', '') or 'truck'} profile ({empty:.0f} kPa empty, "
            f"{full:.0f} kPa loaded): it looks like {_UNIT_NAMES[likely]}, pass --units "
            f"{likely}{_override(source)}",
            column=columns.get(position, position),
            value=f"{low:.6g}-{high:.6g}",
        )


def _read_as(unit: str, source: str) -> str:
    """A unit and where it came from, for a message: ``kPa (the header's unit)``."""
    where = {"header": "the header's unit", "option": f"--units {unit}"}.get(
        source, "no unit given"
    )
    return f"{_UNIT_NAMES.get(unit, unit)} ({where})"


def _override(source: str) -> str:
    return " (it overrides the header)" if source == "header" else ""


#: Units as messages write them.
_UNIT_NAMES = {"kpa": "kPa", "psi": "psi", "bar": "bar", "mpa": "MPa"}


def _shows_load(stats: dict) -> bool:
    """Whether the log shows a loaded truck: a position's high pressures well above its
    low ones (empty and loaded seconds), or the rear struts' well above the front's."""
    if any(high >= LOAD_RATIO * low for low, _, high in stats.values()):
        return True
    front = [stats[p][1] for p in ("LF", "RF") if p in stats]
    rear = [stats[p][1] for p in ("LR", "RR") if p in stats]
    return bool(front and rear) and np.mean(rear) >= LOAD_RATIO * np.mean(front)
