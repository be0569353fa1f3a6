"""The per-position summary fields that reports show, one list for every renderer, and how
a number is shown in them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

from haulcli.contract import PRESSURE_UNITS, display_value, formatted

#: A pressure as a table shows it in each ``--display-units``: its unit's label and
#: format (whole psi are 7 kPa, a tenth of a bar 10 kPa: the tables' step in kPa).
PRESSURE_SHOWN = {"kpa": ("kPa", "{:,.0f}"), "psi": ("psi", "{:,.0f}"), "bar": ("bar", "{:,.1f}")}


class Field(NamedTuple):
    """A summary key shown in a table: its two-part label and number format."""

    key: str
    label: str
    detail: str
    fmt: str
    scale: float = 1.0
    """What the summary's number is multiplied by to be shown (a pressure in psi or bar)."""

    def show(self, value) -> str:
        if value is None:
            return "-"
        if self.scale != 1.0 and isinstance(value, int | float) and not isinstance(value, bool):
            value = value * self.scale
        return number(value, self.fmt)

    def cell(self, entry: dict) -> str:
        """The value of this field in a position's summary entry, with its uncertainty
        band ``[low–high]`` where the summary has one (``--bands``)."""
        text = self.show(entry.get(self.key))
        low, high = entry.get(f"{self.key}_low"), entry.get(f"{self.key}_high")
        if low is None or high is None:
            return text
        return f"{text} [{self.show(low)}–{self.show(high)}]"


#: Struts and tires, on any ground.
POSITION_FIELDS = (
    Field("min_stroke_m", "min stroke", "m", "{:.4f}"),
    Field("max_pressure_kpa", "max press.", "kPa", "{:,.0f}"),
    Field("max_g_level", "max", "g", "{:.2f}"),
    Field("bottoming_events", "bottoming", "events", "{:,}"),
    Field("bottoming_seconds", "bottoming", "seconds", "{:,}"),
    Field("max_suspension_strain", "max strain", "strut", "{:.3f}"),
    Field("max_tire_strain", "max strain", "tire", "{:.3f}"),
    Field("max_total_strain", "max strain", "total", "{:.3f}"),
)
#: The ground under the tires, on oil sand.
OILSAND_FIELDS = (
    Field("max_sinkage_m", "max sinkage", "m", "{:.3f}"),
    Field("max_ground_stress_kpa", "max ground stress", "kPa", "{:,.0f}"),
    Field("max_ground_strain_total", "max ground strain", "total", "{:.4f}"),
    Field("max_ground_strain_permanent", "max ground strain", "permanent", "{:.5f}"),
    Field("max_rut_depth_m", "max rut depth", "m", "{:.4f}"),
)


#: A trend export's bottoming: intervals that reached it, not events and seconds.
INTERVAL_POSITION_FIELDS = tuple(
    f for f in POSITION_FIELDS if f.key not in ("bottoming_events", "bottoming_seconds")
) + (Field("bottoming_intervals", "bottoming", "intervals", "{:,}"),)
#: A trend export's ground: the Burgers total strain is not kept per interval.
INTERVAL_OILSAND_FIELDS = tuple(f for f in OILSAND_FIELDS if f.key != "max_ground_strain_total")


def field_groups(
    summary: Mapping[str, Any], unit: str = "kpa"
) -> list[tuple[str, tuple[Field, ...]]]:
    """(title, fields) groups for a summary: struts and tires, and oil sand if analysed
    (a trend export's intervals have fields of their own); pressures shown in ``unit``
    (``--display-units``: kpa, psi or bar)."""
    intervals = "resolution" in summary
    groups = [("struts and tires", INTERVAL_POSITION_FIELDS if intervals else POSITION_FIELDS)]
    if summary["parameters"]["ground"] == "oilsand":
        groups.append(("oil sand", INTERVAL_OILSAND_FIELDS if intervals else OILSAND_FIELDS))
    if unit == "kpa":
        return groups
    return [(title, tuple(in_unit(f, unit) for f in fields)) for title, fields in groups]


def in_unit(field: Field, unit: str) -> Field:
    """``field`` shown in the pressure ``unit`` where it is a pressure (kPa), else as it is."""
    if field.detail != "kPa":
        return field
    label, fmt = PRESSURE_SHOWN[unit]
    return field._replace(detail=label, fmt=fmt, scale=1.0 / PRESSURE_UNITS[unit])


def pressure(value_kpa, unit: str = "kpa") -> str:
    """A pressure in kPa as a table cell in ``unit`` (:data:`PRESSURE_SHOWN`)."""
    if isinstance(value_kpa, int | float) and not isinstance(value_kpa, bool):
        value_kpa = value_kpa / PRESSURE_UNITS[unit]
    return number(value_kpa, PRESSURE_SHOWN[unit][1])


def number(value, fmt: str | None = None) -> str:
    """A value for a table cell: ``–`` for None or NaN, else formatted with ``fmt``; by
    default as :func:`haulcli.contract.display_value` shows it (whole numbers with
    thousands separators, ``2,000,000``, never ``2e+06``; others to six significant
    digits; ``yes``/``no``; a mapping as ``LF 2,020, RF 2,020``, never a Python repr)."""
    if value is None or (isinstance(value, float) and value != value):
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if fmt is None:
        if isinstance(value, int) or (isinstance(value, float) and value.is_integer()):
            return f"{int(value):,}" if abs(value) < 1e15 else f"{value:g}"
        if isinstance(value, float):
            text = f"{value:,.0f}" if 1e5 <= abs(value) < 1e15 else f"{value:,.6g}"
            return "0" if text.lstrip("-") == "0" else text
        return display_value(value)
    try:
        return formatted(value, fmt)
    except (ValueError, TypeError):
        return display_value(value)
