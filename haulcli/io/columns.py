"""Recognising a log's columns: header aliases folded, units read from the header.

``Left Rear Suspension Cylinder``, ``Suspension Cylinder Left Rear``, ``LR``, ``lr_kpa``,
``LR (psi)`` and ``Left Rear Suspension Cylinder Value kPa`` all fold to the channel
``LR``, with the unit where the header gives one. Folding: lower case, punctuation and
underscores to spaces, words as a set (so word order does not matter), filler words
(suspension, cylinder, strut, pressure, value) and unit words removed.
"""

from __future__ import annotations

import re

from haulcli.profiles import POSITIONS

#: Channels a log may have besides time and the four strut pressures (``POSITIONS``).
OPTIONAL_CHANNELS = ("speed", "payload", "cycle")

#: Pressure units the readers convert, as kPa per unit.
PRESSURE_UNITS = {"kpa": 1.0, "psi": 6.894757293168361, "bar": 100.0, "mpa": 1000.0}

_FILLER = {"suspension", "susp", "cylinder", "cyl", "strut", "pressure", "press", "value", "pres"}
_SIDE = {"l": "L", "left": "L", "r": "R", "right": "R"}
_END = {"f": "F", "front": "F", "r": "R", "rear": "R"}
_SHORT = {p.lower(): p for p in POSITIONS}
_OTHER_UNITS = {"km", "h", "kmh", "kph", "t", "tonnes", "tons", "tonne", "s", "sec", "seconds"}

_NAMED = {
    frozenset({"time"}): "time",
    frozenset({"readtime"}): "time",
    frozenset({"read", "time"}): "time",
    frozenset({"timestamp"}): "time",
    frozenset({"datetime"}): "time",
    frozenset({"date"}): "date",
    frozenset({"read", "date"}): "date",
    frozenset({"date", "time"}): "time",
    frozenset({"elapsed"}): "time",
    frozenset({"elapsed", "time"}): "time",
    frozenset({"ground", "speed"}): "speed",
    frozenset({"speed"}): "speed",
    frozenset({"payload"}): "payload",
    frozenset({"on", "board", "payload"}): "payload",
    frozenset({"cycle"}): "cycle",
    frozenset({"cycle", "counter"}): "cycle",
    frozenset({"cycle", "number"}): "cycle",
    frozenset({"cycle", "id"}): "cycle",
    frozenset({"name"}): "name",
    frozenset({"machine"}): "name",
    frozenset({"field"}): "field",
    frozenset({"channel"}): "field",
    frozenset({"parameter"}): "field",
}


def words(header: str) -> list[str]:
    """A header as lower-case words, punctuation and underscores removed."""
    return [w for w in re.split(r"[^0-9a-z]+", header.lower()) if w]


def fold(header: str) -> tuple[str | None, str | None]:
    """The channel a header names and the pressure unit it states.

    Returns
    -------
    (channel, unit)
        ``channel`` is LF, RF, LR, RR, time, date (a date column beside a time-of-day
        column), speed, payload, cycle, name, field, value or None (not recognised);
        ``unit`` is kpa, psi, bar, mpa or None.
    """
    tokens = words(header)
    units = [t for t in tokens if t in PRESSURE_UNITS]
    unit = units[0] if units else None
    rest = [t for t in tokens if t not in PRESSURE_UNITS and t not in _FILLER]
    if rest == [] and "value" in tokens:
        return "value", unit
    kept = frozenset(t for t in rest if t not in _OTHER_UNITS)
    if kept in _NAMED:
        return _NAMED[kept], unit
    if len(kept) == 1 and next(iter(kept)) in _SHORT:
        return _SHORT[next(iter(kept))], unit
    sides = {_SIDE[t] for t in kept if t in {"left", "right"}}
    ends = {_END[t] for t in kept if t in {"front", "rear"}}
    if len(sides) == 1 and len(ends) == 1 and len(kept) == 2:
        return sides.pop() + ends.pop(), unit
    return None, unit
