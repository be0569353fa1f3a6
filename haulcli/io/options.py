"""How a log is read: the read options, declared once (every field a command-line option
and a keyword of the library's calls), checked where they are made."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields

from haulcli.contract import DEFAULT_POSITIONS_MAX_GAP
from haulcli.errors import UsageError
from haulcli.io.validation import MAX_BAD_FRACTION

#: The default of :attr:`ReadOptions.positions_tolerance` (s).
POSITIONS_TOLERANCE = 2.0


@dataclass(frozen=True)
class ReadOptions:
    """How to read a log: units, column map, machine, and how times, rates, delimiters,
    decimals and sheets are read (every field a command-line option; see docs/cli.md).

    Raises UsageError for a value that is wrong whatever the log.
    """

    units: str | tuple[str, ...] | None = None
    column_map: dict = field(default_factory=dict)
    machine: str | None = None
    strict: bool = False
    max_bad_fraction: float = MAX_BAD_FRACTION
    keep_glitches: bool = False
    timezone: str | None = None
    time_format: str | None = None
    dayfirst: bool | None = None
    resample: str | None = None
    delimiter: str | None = None
    decimal: str | None = None
    sheet: str | None = None
    skip_rows: int | None = None
    positions: str | None = None
    positions_tolerance: float = POSITIONS_TOLERANCE
    positions_sheet: str | None = None
    positions_truck: str | None = None
    positions_max_gap: float = DEFAULT_POSITIONS_MAX_GAP
    positions_offset: str = "auto"

    def __post_init__(self):
        from haulcli.io import plan, positions, readers, source, times

        plan.unit_options(self.units)
        times.zone(self.timezone)
        times.check_time_format(self.time_format)
        readers.check_resample(self.resample)
        source.delimiter_option(self.delimiter)
        source.decimal_option(self.decimal)
        source.skip_rows_option(self.skip_rows)
        if not self.positions_tolerance > 0:
            raise UsageError(
                f"positions_tolerance {self.positions_tolerance:g}: seconds, > 0",
                field="positions_tolerance",
            )
        if not self.positions_max_gap > 0:
            raise UsageError(
                f"positions_max_gap {self.positions_max_gap:g}: seconds, > 0",
                field="positions_max_gap",
            )
        positions.offset_option(self.positions_offset)
        if not 0.0 <= self.max_bad_fraction <= 1.0:
            raise UsageError(
                f"max_bad_fraction {self.max_bad_fraction:g}: a share between 0 and 1",
                field="max_bad_fraction",
            )

    def record(self) -> dict:
        """Every read option as a log's summary records it (``input.read``) and a batch
        compares it: JSON values, the units and the column map sorted, the delimiter as
        its character."""
        from haulcli.io.source import delimiter_option
        from haulcli.io.writers import dumps_json

        record = {f.name: getattr(self, f.name) for f in fields(self)}
        record["column_map"] = dict(sorted(self.column_map.items()))
        if isinstance(self.units, list | tuple):  # --units psi --units speed=mph, any order
            record["units"] = sorted(self.units)
        record["delimiter"] = delimiter_option(self.delimiter)
        return json.loads(dumps_json(record))

    def reader_options(self) -> dict:
        """The keyword options of :class:`~haulcli.io.readers.LogReader`."""
        return {
            "timezone": self.timezone,
            "time_format": self.time_format,
            "dayfirst": self.dayfirst,
            "resample": self.resample,
            "delimiter": self.delimiter,
            "decimal": self.decimal,
            "sheet": self.sheet,
            "skip_rows": self.skip_rows,
        }
