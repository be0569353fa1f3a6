"""A trend export told from a log of seconds by its header: one row per parameter and
interval (ReadTime, Parameter, Min, Max, Mean ...), in any of the formats a log comes in.
Told here, once: the reader hands such a file to :mod:`haulcli.io.trend`, and the header
search takes its header line for a header."""

from __future__ import annotations

from collections.abc import Sequence

from haulcli.io.columns import fold, words
from haulcli.profiles import POSITIONS

#: The statistics a trend row holds, to the header words that name each.
STATS = {
    "samples": {"samples", "count", "n", "sample"},
    "min": {"min", "minimum"},
    "max": {"max", "maximum"},
    "mean": {"mean", "average", "avg"},
    "median": {"median"},
}
#: Statistics a trend export must have (samples and median are used when present).
NEEDED_STATS = ("min", "max", "mean")


def stat_of(header: str) -> str | None:
    """Which statistic a header names (``Min``, ``Maximum``, ``Samples``), or None."""
    tokens = words(header)
    if len(tokens) != 1:
        return None
    return next((s for s, names in STATS.items() if tokens[0] in names), None)


def trend_columns(headers: Sequence[str]) -> dict[str, str] | None:
    """The columns of a trend export (``time``, ``field`` and each statistic, to their
    headers), or None when the headers are not those of one: a time and a parameter
    column, the statistics of :data:`NEEDED_STATS`, and no pressure column of its own."""
    columns: dict[str, str] = {}
    for header in headers:
        name = str(header).strip()
        channel, _ = fold(name)
        if channel in POSITIONS:
            return None
        key = channel if channel in ("time", "field") else stat_of(name)
        if key is not None and key not in columns:
            columns[key] = name
    if not {"time", "field", *NEEDED_STATS} <= set(columns):
        return None
    return columns


def looks_trend(headers: Sequence[str]) -> bool:
    """Whether the headers are a trend export's (:func:`trend_columns`)."""
    return trend_columns(headers) is not None
