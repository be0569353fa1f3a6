"""Recognising a log's columns: header aliases folded, units read from the header.

``Left Rear Suspension Cylinder``, ``Suspension Cylinder Left Rear``, ``LR``, ``lr_kpa``,
``LR (psi)``, ``L/R Susp Cyl Press (psi)`` and ``Left Rear Suspension Cylinder Value
kPa`` all fold to the channel ``LR``, with the unit where the header gives one. Folding:
lower case, punctuation and underscores to spaces, words as a set (so word order does not
matter), filler words and their abbreviations (suspension, susp, cylinder, cyl, strut,
pressure, press, value) and unit words removed; two single letters, side then end
(``L/F``, ``R-R``), name a position too. A unit in brackets
(``Speed (mph)``, ``Payload [tons]``) is the column's unit whatever it says, so that an
unknown one is refused rather than the column ignored (:func:`stated_unit`).
"""

from __future__ import annotations

import re

from haulcli.contract import POSITIONS

#: Channels a log may have besides time and the four strut pressures (``POSITIONS``).
OPTIONAL_CHANNELS = ("speed", "payload", "cycle", "lat", "lon", "x", "y")
#: The position channels: latitude and longitude in degrees, or x and y in metres on a
#: grid (``--crs``); :mod:`haulcli.pipeline.road` places the seconds with them.
POSITION_CHANNELS = {"geo": ("lat", "lon"), "grid": ("x", "y")}
#: How ``--resample`` makes one sample of each second of a log faster than 1 Hz.
RESAMPLE_METHODS = ("mean", "max", "last")

#: Pressure units the readers convert, as kPa per unit.
PRESSURE_UNITS = {"kpa": 1.0, "psi": 6.894757293168361, "bar": 100.0, "mpa": 1000.0}
#: Ground-speed units, as km/h per unit.
SPEED_UNITS = {"km/h": 1.0, "mph": 1.609344, "m/s": 3.6}
#: Payload units, as tonnes per unit (short ton 2000 lb, long ton 2240 lb).
PAYLOAD_UNITS = {"t": 1.0, "short-tons": 0.90718474, "long-tons": 1.0160469088, "kg": 0.001}
#: Per channel kind, the units converted and the factor to the canonical one.
UNITS = {"pressure": PRESSURE_UNITS, "speed": SPEED_UNITS, "payload": PAYLOAD_UNITS}

#: Unit spellings (lower case, letters and digits only) to the unit, per channel kind.
UNIT_ALIASES = {
    "pressure": {
        **{u: u for u in PRESSURE_UNITS},
        "kpag": "kpa",
        "psig": "psi",
        "barg": "bar",
        "kilopascal": "kpa",
        "kilopascals": "kpa",
    },
    "speed": {
        "kmh": "km/h",
        "kph": "km/h",
        "kmhr": "km/h",
        "kmph": "km/h",
        "mph": "mph",
        "mih": "mph",
        "ms": "m/s",
        "mps": "m/s",
    },
    "payload": {
        "t": "t",
        "tonne": "t",
        "tonnes": "t",
        "mt": "t",
        "metrictons": "t",
        "ton": "short-tons",
        "tons": "short-tons",
        "tn": "short-tons",
        "st": "short-tons",
        "shortton": "short-tons",
        "shorttons": "short-tons",
        "uston": "short-tons",
        "ustons": "short-tons",
        "longton": "long-tons",
        "longtons": "long-tons",
        "lt": "long-tons",
        "kg": "kg",
    },
    "time": {
        "s": "s",
        "sec": "s",
        "secs": "s",
        "second": "s",
        "seconds": "s",
        "ms": "ms",
        "msec": "ms",
        "millis": "ms",
        "milliseconds": "ms",
        "utc": "utc",
        "gmt": "utc",
        "z": "utc",
    },
}
#: The kind of unit each channel takes (channels not listed take none).
CHANNEL_KIND = {**dict.fromkeys(POSITIONS, "pressure"), "speed": "speed", "payload": "payload"}
CHANNEL_KIND["time"] = "time"

_FILLER = {"suspension", "susp", "cylinder", "cyl", "strut", "pressure", "press", "value", "pres"}
_SIDE = {"l": "L", "left": "L", "r": "R", "right": "R"}
_END = {"f": "F", "front": "F", "r": "R", "rear": "R"}
_SHORT = {p.lower(): p for p in POSITIONS}
#: Words that are (parts of) units, never part of a channel's name.
_UNIT_WORDS = {
    "km", "h", "hr", "kmh", "kph", "kmph", "mph", "m", "mps", "s", "sec", "secs", "seconds",
    "t", "tonnes", "tons", "tonne", "ton", "tn", "long", "short", "lt", "kg", "mt", "ms",
    "utc", "gmt", "kpag", "psig", "barg",
}  # fmt: skip
#: A bracketed part of a header: ``(psi)``, ``[km/h]``.
_BRACKET = re.compile(r"[(\[]([^)\]]*)[)\]]")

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
    **dict.fromkeys(
        map(frozenset, ({"latitude"}, {"lat"}, {"gps", "latitude"}, {"gps", "lat"})), "lat"
    ),
    **dict.fromkeys(
        map(
            frozenset,
            ({"longitude"}, {"lon"}, {"lng"}, {"gps", "longitude"}, {"gps", "lon"}),
        ),
        "lon",
    ),
    **dict.fromkeys(
        map(frozenset, ({"x"}, {"positionx"}, {"position", "x"}, {"easting"}, {"east"})), "x"
    ),
    **dict.fromkeys(
        map(frozenset, ({"y"}, {"positiony"}, {"position", "y"}, {"northing"}, {"north"})), "y"
    ),
    frozenset({"name"}): "name",
    frozenset({"machine"}): "name",
    frozenset({"field"}): "field",
    frozenset({"channel"}): "field",
    frozenset({"parameter"}): "field",
}


def words(header: str) -> list[str]:
    """A header as lower-case words, punctuation and underscores removed."""
    return [w for w in re.split(r"[^0-9a-z]+", header.lower()) if w]


def spelling(text: str) -> str:
    """A unit's text as letters and digits only, lower case: ``[km/h]`` -> ``kmh``."""
    return "".join(words(text))


#: Unit spellings of channels haulcli does not read, met in a units row (``°C``, ``%``,
#: ``rpm`` ...), as :func:`spelling` gives them; ``""`` is a cell of symbols (``%``, ``°``).
_OTHER_UNITS = {
    "", "c", "degc", "f", "degf", "deg", "degrees", "rpm", "pct", "percent", "v", "a", "kw",
    "hp", "nm", "l", "lh", "lhr", "gal", "h", "hr", "hrs", "min", "m", "km", "mm", "ft",
    "in", "kpa", "kg", "lb", "lbs", "g", "gear", "bool", "count", "n", "kn", "date",
}  # fmt: skip


def is_unit_text(text: str) -> bool:
    """Whether a cell's text is a unit's spelling (of any channel), not a value: ``kPa``,
    ``(psi)``, ``km/h``, ``°C``, ``%``, ``s``."""
    text = text.strip()
    if not text or len(text) > 16 or any(ch.isdigit() for ch in text):
        return False
    name = spelling(text)
    return name in _OTHER_UNITS or any(name in aliases for aliases in UNIT_ALIASES.values())


def _unit_bracket(header: str) -> tuple[str, str | None]:
    """The header without a bracketed unit, and that unit's text (None: no bracket).

    A bracket holding a word or two of letters is a unit; one with digits or channel
    words in it (``(Strut 1)``, ``(Left Rear)``) is part of the name.
    """
    for match in _BRACKET.finditer(header):
        inside = words(match.group(1))
        if not inside or len(inside) > 2 or any(not w.isalpha() for w in inside):
            continue
        if set(inside) & (_FILLER | set(_SIDE) | set(_END) | {"time", "speed", "payload"}):
            continue
        return header[: match.start()] + " " + header[match.end() :], match.group(1).strip()
    return header, None


def stated_unit(header: str) -> str | None:
    """The unit a header states, as letters and digits only (``km/h`` -> ``kmh``).

    A bracketed unit is taken whatever it says; otherwise the header's unit words
    (``lf_kpa``, ``Ground Speed Value km/h``). None when the header states no unit.
    """
    _, bracket = _unit_bracket(header)
    if bracket is not None:
        return "".join(words(bracket)) or None
    units = [w for w in words(header) if w in _UNIT_WORDS or w in PRESSURE_UNITS]
    return "".join(units) or None


def unit_of(channel: str, stated: str | None) -> tuple[str | None, bool]:
    """A channel's unit from what its header states: (unit, known).

    ``known`` is False for a stated unit the channel's kind does not convert; a channel
    that takes no unit (date, cycle ...) ignores what its header says.
    """
    kind = CHANNEL_KIND.get(channel)
    if kind is None or stated is None:
        return None, True
    unit = UNIT_ALIASES[kind].get(stated)
    if kind == "time":
        return unit, True  # a time's unit only helps; seconds and epochs are told by size
    return unit, unit is not None


def fold(header: str) -> tuple[str | None, str | None]:
    """The channel a header names and the pressure unit it states.

    Returns
    -------
    (channel, unit)
        ``channel`` is LF, RF, LR, RR, time, date (a date column beside a time-of-day
        column), speed, payload, cycle, name, field, value or None (not recognised);
        ``unit`` is kpa, psi, bar, mpa or None.
    """
    if header is None:
        return None, None
    rest_of_header, bracket = _unit_bracket(header)
    tokens = words(rest_of_header)
    stated: list[str | None] = [t for t in tokens if t in PRESSURE_UNITS]
    if bracket is not None:
        stated = [UNIT_ALIASES["pressure"].get("".join(words(bracket)))] + stated
    unit = next((u for u in stated if u), None)
    rest = [t for t in tokens if t not in PRESSURE_UNITS and t not in _FILLER]
    if rest == [] and "value" in tokens:
        return "value", unit
    kept = frozenset(t for t in rest if t not in _UNIT_WORDS)
    if kept in _NAMED:
        return _NAMED[kept], unit
    if len(kept) == 1 and next(iter(kept)) in _SHORT:
        return _SHORT[next(iter(kept))], unit
    sides = {_SIDE[t] for t in kept if t in {"left", "right"}}
    ends = {_END[t] for t in kept if t in {"front", "rear"}}
    if len(sides) == 1 and len(ends) == 1 and len(kept) == 2:
        return sides.pop() + ends.pop(), unit
    letters = [t for t in rest if t not in _UNIT_WORDS or t in _SIDE or t in _END]
    if len(letters) == 2 and letters[0] in _SIDE and letters[1] in _END:
        return _SIDE[letters[0]] + _END[letters[1]], unit  # L/F, R-R, L.R.: side, then end
    return None, unit
