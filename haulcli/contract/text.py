"""The output contract's text: the precision rule every text output rounds by
(:func:`csv_digits`, :func:`number_text`, :func:`display_value`), the units of the
columns' names, and the cells a spreadsheet can open safely (and their reading back)."""

from __future__ import annotations

import functools
import re
from collections.abc import Mapping

import numpy as np

from haulcli.contract.columns import POSITIONS

#: The precision rule (docs/outputs.md, "Numbers"): the decimals a number is written to
#: in every text a person or a spreadsheet reads (the CSV files, the terminal's tables,
#: the reports), by the unit its name ends in (a position's ``_LF`` .. ``_RR``, a
#: series' ``_rack``/``_pitch`` and a band's ``_low``/``_high`` aside), longest first:
#: each quantity to the step its sensors and its model can tell apart, never float noise
#: such as ``329.90000000000003``. 0.1 kPa is below any strut transducer's step (1 kPa,
#: 0.1 psi = 0.7 kPa); through the 797B's 0.1 m² struts that is 0.01 kN, and it moves a
#: stroke by about 1e-5 m; a rut or a sinkage, a fraction of a millimetre a pass that
#: adds up over many, to 1e-6 m; strains to 1e-7 (a pass's permanent ground strain is
#: tens of microstrain); tonnes to 10 kg, below any scale's. Parquet files keep every
#: digit; whole numbers, words and times are written as they are.
UNIT_DECIMALS = (
    ("_kn_s_per_m", 1),
    ("_kn_per_m", 1),
    ("_m_per_cycle", 6),
    ("_m_per_day", 6),
    ("rut_depth_m", 6),
    ("sinkage_m", 6),
    ("strain", 7),
    ("_kpa", 1),
    ("_psi", 2),
    ("_bar", 3),
    ("_mpa", 4),
    ("tkph", 1),
    ("_kn", 2),
    ("_t", 2),
    ("_pct", 2),
    ("_percent", 2),
    ("_kmh", 2),
    ("_km", 3),
    ("_m2", 4),
    ("_hz", 3),
    ("_s", 3),
    ("_m", 5),
    ("lat", 7),
    ("lon", 7),
)
#: Decimals of the numbers without a unit: shares, ratios, g-levels, damping ratios.
DIMENSIONLESS_DECIMALS = 4
#: Significant digits of a fatigue damage or moment (a damage of one cycle is small:
#: decimals would round it away).
DAMAGE_SIGNIFICANT = 6
#: Names that are times or counts written as read, never rounded.
UNROUNDED = ("time", "start", "end", "seconds")
#: How every text file and screen spells a boolean: the per-second CSV's (Arrow's) form.
TRUE_TEXT, FALSE_TEXT = "true", "false"
# The names the cycles CSV's rule had before it was everyone's (tests and tools use them).
CSV_DIGITS = dict(UNIT_DECIMALS)
CSV_DIGITS_DIMENSIONLESS = DIMENSIONLESS_DECIMALS
CSV_DAMAGE_SIGNIFICANT = DAMAGE_SIGNIFICANT

_QUALIFIERS = (*(f"_{p}" for p in POSITIONS), "_rack", "_pitch", "_low", "_high")


def _base_name(name: str) -> str:
    """``name`` without its position, series or band (``min_stroke_m_LF`` is
    ``min_stroke_m``; ``rut_depth_m_low`` is ``rut_depth_m``)."""
    for qualifier in _QUALIFIERS:
        if name.endswith(qualifier) and len(name) > len(qualifier):
            return name[: -len(qualifier)]
    return name


@functools.lru_cache(maxsize=4096)  # a column's name: asked for every value of a log's rows
def csv_significant(name: str) -> int | None:
    """The significant digits the float column ``name`` is written to
    (:data:`DAMAGE_SIGNIFICANT` for a damage or a moment), None where :func:`csv_digits`
    says."""
    base = _base_name(name)
    damage = name.startswith("damage") or "_damage" in name or base in ("damage", "moment")
    return DAMAGE_SIGNIFICANT if damage else None


@functools.lru_cache(maxsize=4096)
def csv_digits(name: str) -> int | None:
    """The decimals the precision rule (:data:`UNIT_DECIMALS`) gives the number named
    ``name`` (None for :data:`UNROUNDED` names, times and counts written as read, and
    for a damage, written to :data:`DAMAGE_SIGNIFICANT` significant digits:
    :func:`csv_significant`)."""
    if name in UNROUNDED or csv_significant(name) is not None:
        return None
    base = _base_name(name)
    for suffix, digits in UNIT_DECIMALS:
        if base.endswith(suffix) or (suffix == "strain" and "strain" in base):
            return digits
    return DIMENSIONLESS_DECIMALS


def round_number(value: float, name: str) -> float:
    """``value`` rounded as the precision rule says for ``name`` (a negative zero made
    zero; NaN and infinities as they are)."""
    if value != value or value in (float("inf"), float("-inf")):
        return value
    figures = csv_significant(name)
    if figures is not None:
        return float(f"{value:.{figures - 1}e}") + 0.0
    digits = csv_digits(name)
    return value if digits is None else float(np.round(value, digits)) + 0.0


def rounded(value, name: str = ""):
    """``value`` with every float in it rounded by the precision rule
    (:func:`round_number`) for the key it sits under: a mapping's values by their keys
    (those keyed by position, ``LF`` ..., by the mapping's own name), a list's items by
    the list's; integers, booleans and text as they are."""
    if isinstance(value, bool | np.bool_):
        return value
    if isinstance(value, float | np.floating):
        return round_number(float(value), name)
    if isinstance(value, Mapping):
        return {
            k: rounded(v, name if k in POSITIONS or not isinstance(k, str) else k)
            for k, v in value.items()
        }
    if isinstance(value, list | tuple):
        return [rounded(v, name) for v in value]
    return value


def number_text(value, name: str = "") -> str:
    """One number as every text of haulcli writes it: rounded by the precision rule for
    ``name`` (:func:`csv_digits`), in positional form (``0.0000503``, never ``5.03e-05``;
    a damage in exponent form, ``7.60776e-12``), a whole float with ``.0``, never
    ``-0.0``; booleans :data:`TRUE_TEXT`/:data:`FALSE_TEXT`; None and NaN blank."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return TRUE_TEXT if value else FALSE_TEXT
    if isinstance(value, int | np.integer):
        return str(int(value))
    value = float(value)
    if value != value:
        return ""
    if value in (float("inf"), float("-inf")):
        return "inf" if value > 0 else "-inf"
    value = round_number(value, name)
    if csv_significant(name) is not None:
        return repr(value)
    digits = csv_digits(name)
    if digits is None:
        return repr(value)
    return np.format_float_positional(value, precision=digits, unique=True, trim="0")


#: The unit a column's name ends in, as a header shows it (``payload_t [t]``), longest
#: first (the suffixes of :data:`UNIT_DECIMALS`); a name without one has no unit.
UNIT_LABELS = (
    ("_kn_s_per_m", "kN·s/m"),
    ("_kn_per_m", "kN/m"),
    ("_m_per_cycle", "m/cycle"),
    ("_m_per_day", "m/day"),
    ("_kpa", "kPa"),
    ("_psi", "psi"),
    ("_bar", "bar"),
    ("_mpa", "MPa"),
    ("tkph", "t·km/h"),
    ("_kn", "kN"),
    ("_t", "t"),
    ("_pct", "%"),
    ("_percent", "%"),
    ("_kmh", "km/h"),
    ("_km", "km"),
    ("_m2", "m²"),
    ("_hz", "Hz"),
    ("_s", "s"),
    ("_m", "m"),
    ("lat", "°"),
    ("lon", "°"),
)
#: kPa in one of each unit a user may read pressures in (``--display-units``).
PRESSURE_UNITS = {"kpa": 1.0, "psi": 6.894757293168361, "bar": 100.0}


def unit_of(name: str) -> str:
    """The unit of the number named ``name`` (``kPa`` for ``travel_pressure_kpa_LF``),
    blank for a number without one."""
    base = _base_name(name)
    for suffix, label in UNIT_LABELS:
        if base.endswith(suffix) or base == suffix.lstrip("_"):
            return label
    return ""


def display_pressure(name: str, value, unit: str = "kpa"):
    """A pressure column's name and value in the user's ``unit`` (``psi``, ``bar`` or
    ``kpa``: :data:`PRESSURE_UNITS`): ``peak_pressure_kpa`` 26965.5 is
    ``peak_pressure_psi`` 3911.0 in psi; any other column as it is."""
    if unit == "kpa" or "_kpa" not in name:
        return name, value
    renamed = name.replace("_kpa", f"_{unit}")
    if isinstance(value, int | float) and not isinstance(value, bool):
        value = value / PRESSURE_UNITS[unit]
    return renamed, value


def formatted(value, fmt: str) -> str:
    """``value`` by the format ``fmt`` (``{:+.4f}``), with no sign on a value it rounds to
    zero (``0.0000``, never ``-0.0000``, nor ``+0.0000``)."""
    text = fmt.format(value)
    if text[:1] in "+-" and not any(c in "123456789" for c in text):
        text = text[1:]
    return text


def percent_against(value, limit: float = 100.0, digits: int = 1) -> str:
    """A percentage shown beside the limit it is judged by (10/10/20: a mean load at
    most 100 % of the target) at ``digits`` decimals, more where those would read as the
    limit itself for a value on either side of it: 100.03 % is ``100.03``, not the
    ``100.0`` a pass reads as; ``-`` for none."""
    if value is None:
        return "-"
    value = float(value)
    for shown in range(digits, digits + 4):
        text = f"{value:,.{shown}f}"
        if value == limit or float(text.replace(",", "")) != limit:
            return text
    return f"{limit:,.{digits}f}{'+' if value > limit else '-'}"


def display_value(value, name: str = "") -> str:
    """A value as a person reads it on a screen or in a report: a number as
    :func:`number_text` rounds it for ``name``, with thousands separators
    (``26,965.5``); ``yes``/``no`` for a boolean; ``–`` for None and NaN; a mapping as
    ``LF 2,020, RF 2,020`` (each value by its key's unit: ``name`` with the key), a list
    ``;``-joined; text as it is. Never a Python repr (``True``, ``{'LF': 2020.0}``,
    ``-0.0000``)."""
    if value is None or (isinstance(value, float) and value != value):
        return "–"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, Mapping):
        return ", ".join(f"{k} {display_value(v, name)}" for k, v in value.items())
    if isinstance(value, list | tuple):
        return "; ".join(display_value(v, name) for v in value)
    if isinstance(value, int | np.integer):
        return f"{int(value):,}"
    if isinstance(value, float | np.floating):
        text = number_text(value, name)
        if "e" in text or "n" in text:  # a damage's exponent form, inf
            return text
        sign, digits = ("-", text[1:]) if text.startswith("-") else ("", text)
        whole, _, decimals = digits.partition(".")
        whole = f"{sign}{int(whole or 0):,}"
        return whole if decimals in ("", "0") else f"{whole}.{decimals}"
    return str(value)


#: Text a spreadsheet would take for a formula (OWASP's CSV injection): a cell beginning
#: with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return ...
FORMULA_START = r"^[=+\-@\t\r]"
#: ... unless it is a plain number (``-12.5``, ``+3``, ``1e-05``), which a spreadsheet
#: reads as the number it is.
PLAIN_NUMBER = r"^[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?$"
_FORMULA_START, _PLAIN_NUMBER = re.compile(FORMULA_START), re.compile(PLAIN_NUMBER)


def spreadsheet_text(value):
    """A cell of a CSV haulcli writes for people, safe to open in a spreadsheet: text a
    spreadsheet would run as a formula (:data:`FORMULA_START`, not a plain number)
    gets a single quote in front (``'=HYPERLINK(...)``), which a spreadsheet shows as
    text; anything else (numbers, plain text) is returned as it is. Every CSV writer
    calls it (:func:`haulcli.io.writers.rows_csv`, :func:`haulcli.io.writers.csv_cells`
    with the same patterns); :func:`csv_cell` reads such a cell back."""
    if isinstance(value, str) and _FORMULA_START.match(value) and not _PLAIN_NUMBER.match(value):
        return "'" + value
    return value


def spreadsheet_value(text: str) -> str:
    """A text cell of a haulcli CSV as it was before :func:`spreadsheet_text`."""
    if text.startswith("'") and _FORMULA_START.match(text[1:]):
        if not _PLAIN_NUMBER.match(text[1:]):
            return text[1:]
    return text


def csv_cell(text: str | None):
    """A cell of an output CSV as the summary holds it: None (blank), bool, int, float
    or text (as it was before :func:`spreadsheet_text`)."""
    if text is None or text == "":
        return None
    text = spreadsheet_value(text)
    if text in (TRUE_TEXT, FALSE_TEXT, "True", "False"):  # and an earlier haulcli's
        return text in (TRUE_TEXT, "True")
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
