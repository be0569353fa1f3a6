"""What is wrong with a log: every problem found, collected and reported together.

Readers and the pipeline add problems as they meet them (lazily, like pandera's
``SchemaErrors``); nothing raises on the first one. A problem is an *error* when the data
cannot be analysed honestly (the analysis stops, exit code 1) and a *warning* when the
bad sample is dropped, counted and the analysis goes on. ``--strict`` makes every
warning an error.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass

import numpy as np
import pyarrow as pa

from haulcli.errors import HaulError
from haulcli.io.columns import PRESSURE_UNITS
from haulcli.profiles import POSITIONS

#: Per-sample plausibility band for a strut pressure. [kPa]
PLAUSIBLE_KPA = (300.0, 80000.0)
_PLAUSIBLE_TEXT = f"{PLAUSIBLE_KPA[0]:g}-{PLAUSIBLE_KPA[1]:g} kPa"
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
#: Accepted typical step between samples: a 1 Hz log, give or take. [s]
RATE_BAND_S = (0.9, 1.1)
#: Steps between samples from which the rate is judged.
RATE_MIN_STEPS = 3
#: A step longer than this leaves seconds missing (a gap). [s]
GAP_STEP_S = 1.5

#: Every kind of problem, its severity and what it means, in report order.
KINDS = {
    "unreadable": ("error", "the file cannot be read as a log"),
    "empty": ("error", "the file holds no data rows"),
    "missing-column": ("error", "a pressure or time column is missing"),
    "unit": ("error", "the pressure unit is unknown, contradictory or implausible"),
    "sample-rate": ("error", "the log is not sampled once a second"),
    "text-in-number": ("error", "text in a numeric column"),
    "bad-time": ("error", "a time that cannot be read"),
    "time-backwards": ("error", "time goes backwards"),
    "truncated-line": ("warning", "a line with too few or too many fields (dropped)"),
    "missing-sample": ("warning", "a blank or NaN pressure sample (dropped)"),
    "non-positive": ("warning", "a zero or negative pressure (dropped)"),
    "implausible": ("warning", f"a pressure outside {_PLAUSIBLE_TEXT} (dropped)"),
    "duplicate-time": ("warning", "a repeated timestamp (the repeat is dropped)"),
    "gap": ("warning", "missing seconds between two samples"),
}

#: Problems listed one by one per kind; beyond this they are only counted.
LISTED_PER_KIND = 50


class ReadError(HaulError):
    """A problem that stops reading a log: its kind (a key of ``KINDS``) and message.

    Raised by the pure parts of the readers; the reader records it in its
    :class:`Problems` and raises it on with the file name in front.
    """

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind
        self.message = message


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a log.

    ``row`` is the line in a CSV file (the header is line 1) or the 1-based data row in
    a Parquet file; None where the problem is with the whole file.
    """

    file: str
    row: int | None
    column: str | None
    kind: str
    message: str
    value: str | None = None
    severity: str = "error"

    def as_dict(self) -> dict:
        return asdict(self)


class Problems:
    """The problems of one log: the first ``LISTED_PER_KIND`` of each kind and all counts."""

    def __init__(self, file: str, strict: bool = False):
        self.file = file
        self.strict = strict
        self.counts: Counter = Counter()
        self._listed: list[Problem] = []

    def add(self, kind: str, message: str, row=None, column=None, value=None, count: int = 1):
        """Record ``count`` problems of ``kind``; list the first few with their details."""
        severity = KINDS[kind][0]
        if self.strict:
            severity = "error"
        if self.counts[kind] < LISTED_PER_KIND:
            self._listed.append(
                Problem(
                    self.file,
                    None if row is None else int(row),
                    column,
                    kind,
                    message,
                    None if value is None else str(value),
                    severity,
                )
            )
        self.counts[kind] += count

    def add_rows(self, kind: str, message: str, rows, column=None, values=None):
        """Record one problem per row in ``rows`` (an array of row numbers)."""
        rows = list(rows)
        if not rows:
            return
        room = max(LISTED_PER_KIND - self.counts[kind], 0)
        for i, row in enumerate(rows[:room]):
            value = None if values is None else values[i]
            self.add(kind, message, row=row, column=column, value=value)
        self.counts[kind] += len(rows) - min(room, len(rows))

    @property
    def listed(self) -> list[Problem]:
        """The listed problems in report order: by kind, then row."""
        order = {k: i for i, k in enumerate(KINDS)}
        return sorted(self._listed, key=lambda p: (order[p.kind], p.row or 0, p.column or ""))

    def severity(self, kind: str) -> str:
        return "error" if self.strict else KINDS[kind][0]

    @property
    def errors(self) -> int:
        return sum(n for k, n in self.counts.items() if self.severity(k) == "error")

    @property
    def warnings(self) -> int:
        return sum(n for k, n in self.counts.items() if self.severity(k) == "warning")

    def count_dict(self) -> dict:
        """Counts for every kind, in report order (zeros included), for the summary."""
        return {kind: int(self.counts.get(kind, 0)) for kind in KINDS}

    def shift_rows(self, mapping) -> None:
        """Renumber listed rows with ``mapping(row) -> row`` (used for CSV line numbers)."""
        self._listed = [
            p if p.row is None else Problem(**{**p.as_dict(), "row": mapping(p.row)})
            for p in self._listed
        ]


@dataclass
class Screened:
    """What the screen decided for one chunk (arrays over the chunk's rows)."""

    keep: object
    """Rows kept (repeated or backward timestamps dropped)."""
    valid: dict
    """Per position: the sample is usable (kept row, positive, plausible)."""
    restart: object
    """Models with memory restart at this row (first row, or after a long gap)."""


class Screen:
    """Row-level checks of canonical chunks, carrying the previous time across chunks.

    Finds repeated timestamps, time going backwards, gaps, a sample rate other than
    1 Hz, blank, zero, negative and implausible pressures, and (at :meth:`finish`) a
    pressure unit that does not fit the numbers.
    """

    def __init__(self, problems: Problems, max_gap: float = 5.0, columns: dict | None = None):
        self.problems = problems
        self.max_gap = max_gap
        self.columns = {"time": "time", **{p: p for p in POSITIONS}, **(columns or {})}
        self.time_column = self.columns["time"]
        self.last_seconds: float | None = None
        self.rate_checked = False
        self.samples = dict.fromkeys(POSITIONS, 0)
        self.dropped = dict.fromkeys(POSITIONS, 0)
        self.below_floor = dict.fromkeys(POSITIONS, 0)
        self.positive_values = {p: [] for p in POSITIONS}
        self.rows = 0
        self.gaps = 0
        self.missing_seconds = 0.0

    def __call__(self, chunk) -> Screened:
        seconds = chunk.seconds
        last = np.nan if self.last_seconds is None else self.last_seconds
        raw_step = np.diff(np.concatenate(([last], seconds)))
        repeat = raw_step == 0
        backwards = raw_step < 0
        rows = chunk.row
        if repeat.any():
            self.problems.add_rows(
                "duplicate-time",
                "a repeated timestamp (the repeat is dropped)",
                rows[repeat],
                self.time_column,
                [str(v) for v in chunk.time.filter(pa.array(repeat)).to_pylist()],
            )
        if backwards.any():
            where = np.flatnonzero(backwards)
            self.problems.add_rows(
                "time-backwards",
                "time goes backwards from the row before",
                rows[where],
                self.time_column,
                raw_step[where],
            )
        keep = ~(repeat | backwards)
        kept_seconds = seconds[keep]
        step_kept = np.diff(np.concatenate(([last], kept_seconds)))
        if not self.rate_checked and np.isfinite(step_kept).sum() >= RATE_MIN_STEPS:
            self.rate_checked = True
            typical = float(np.median(step_kept[np.isfinite(step_kept)]))
            low, high = RATE_BAND_S
            if not low <= typical <= high:
                self.problems.add(
                    "sample-rate",
                    f"samples are {typical:g} s apart; haulcli reads "
                    "1 Hz logs: resample to one sample a second",
                    column=self.time_column,
                    value=typical,
                )
        gap = step_kept > GAP_STEP_S
        if gap.any():
            where = np.flatnonzero(gap)
            self.problems.add_rows(
                "gap",
                "seconds missing before this row",
                rows[keep][where],
                self.time_column,
                [f"{s - 1:g} s missing" for s in step_kept[where]],
            )
            self.gaps += int(gap.sum())
            self.missing_seconds += float((step_kept[gap] - 1).sum())
        restart = np.zeros(len(seconds), bool)
        restart[keep] = ~(step_kept <= self.max_gap)  # NaN (first row) restarts too
        if kept_seconds.size:
            self.last_seconds = float(kept_seconds[-1])
        self.rows += int(keep.sum())
        valid = {p: self._pressures(p, chunk, keep) for p in chunk.pressure}
        return Screened(keep, valid, restart)

    def _pressures(self, position, chunk, keep):
        values, rows = chunk.pressure[position], chunk.row
        column = self.columns[position]
        missing = np.isnan(values) & ~chunk.text[position] & keep
        nonpositive = (values <= 0) & keep
        low, high = PLAUSIBLE_KPA
        implausible = ((values > 0) & ((values < low) | (values > high))) & keep
        self.problems.add_rows("missing-sample", "a blank or NaN pressure", rows[missing], column)
        where = np.flatnonzero(nonpositive)
        self.problems.add_rows(
            "non-positive", "a zero or negative pressure", rows[where], column, values[where]
        )
        where = np.flatnonzero(implausible)
        self.problems.add_rows(
            "implausible",
            f"a pressure outside {_PLAUSIBLE_TEXT}",
            rows[where],
            column,
            values[where],
        )
        positive = keep & (values > 0)
        self.below_floor[position] += int((values[positive] < UNIT_FLOOR_KPA).sum())
        if len(self.positive_values[position]) < UNIT_SAMPLE_CHUNKS:
            self.positive_values[position].append(values[positive][:UNIT_SAMPLE_ROWS])
        valid = keep & (values >= low) & (values <= high)
        self.samples[position] += int(positive.sum())
        self.dropped[position] += int(keep.sum() - valid.sum())
        return valid

    def finish(self, units: dict) -> None:
        """File-level checks once every chunk has been screened: is the unit plausible?"""
        for position, count in self.samples.items():
            if not count or self.below_floor[position] / count <= UNIT_FLOOR_SHARE:
                continue
            values = np.concatenate(self.positive_values[position])
            median = float(np.median(values))
            unit = units.get(position, "kpa")
            hint = ""
            raw = median / PRESSURE_UNITS[unit]
            for name, factor in PRESSURE_UNITS.items():
                if name != unit and UNIT_HINT_KPA[0] <= raw * factor <= UNIT_HINT_KPA[1]:
                    hint = f"; it looks like {name}: pass --units {name}"
                    break
            share = self.below_floor[position] / count
            self.problems.add(
                "unit",
                f"{share:.0%} of the pressures are below {UNIT_FLOOR_KPA:g} kPa "
                f"as read in {unit} (median {median:g} kPa), too low for a loaded strut"
                f"{hint}",
                column=position,
                value=median,
            )
