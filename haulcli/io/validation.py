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
import pyarrow.compute as pc

from haulcli.contract import DEFAULT_MAX_GAP, TIME_TYPE, format_times
from haulcli.errors import HaulError
from haulcli.io.unit_check import PLAUSIBLE_KPA, PressureTally, expected_pressures
from haulcli.profiles import POSITIONS

_PLAUSIBLE_TEXT = f"{PLAUSIBLE_KPA[0]:g}-{PLAUSIBLE_KPA[1]:g} kPa"
#: Accepted typical step between samples: a 1 Hz log, give or take. [s]
RATE_BAND_S = (0.9, 1.1)
#: Steps between samples from which the rate is judged.
RATE_MIN_STEPS = 3
#: A step longer than this leaves seconds missing (a gap). [s]
GAP_STEP_S = 1.5
#: Plausible values of the optional channels: ground speed [km/h], on-board payload [t]
#: (a little below zero where the empty scale drifts), cycle counter [-], latitude and
#: longitude [°], grid coordinates [m]. Outside, the
#: value is dropped (``implausible-channel``).
PLAUSIBLE_CHANNELS = {
    "speed": (0.0, 150.0),
    "payload": (-50.0, 2000.0),
    "cycle": (-1e9, 1e9),
    "lat": (-90.0, 90.0),
    "lon": (-180.0, 180.0),
    "x": (-1e8, 1e8),
    "y": (-1e8, 1e8),
}

#: A glitch: one sample at least this many times both its neighbours (or at most their
#: share 1/this), a second each side. The truck's own one-second jolts (a pothole, a
#: bucket landing) stay below 1.8 times their strut's level; a strut's pressure that
#: doubles and is back a second later, alone, is a sensor's, not the strut's. [-]
GLITCH_RATIO = 2.0
#: A strut whose own step into or out of that second is at least this share of the
#: glitch's excursion (as logarithms of the ratios) moved with it: the frame moved, a
#: real jolt, kept. [-]
GLITCH_OTHERS = 0.25

#: Default share of a position's samples (or of the lines' times) that may be unusable
#: before the log is taken as mostly bad and stopped (``--max-bad-fraction``).
MAX_BAD_FRACTION = 0.5
#: Every kind of problem, its severity and what it means, in report order.
KINDS = {
    "unreadable": ("error", "the file cannot be read as a log"),
    "empty": ("error", "the file holds no data rows"),
    "missing-column": ("error", "the time column or every pressure column is missing"),
    "unit": ("error", "the unit is unknown, contradictory or implausible"),
    "sample-rate": ("error", "the log is sampled faster than once a second (see --resample)"),
    "bad-time": ("error", "the time column cannot be read (format, range, all equal)"),
    "mostly-bad": ("error", "more of a position's samples unusable than --max-bad-fraction"),
    "no-reference": ("error", "no empty truck standing to take --reference log's P_u from"),
    "positions-clock": (
        "error",
        "the log's clock and the position file's cannot be matched (see --positions-offset)",
    ),
    "missing-strut": ("warning", "a strut pressure column is missing (analysed without it)"),
    "text-column": ("warning", "a numeric column stored as text (read as numbers)"),
    "timezone": ("warning", "times without a time zone, read as UTC (see --timezone)"),
    "implausible-unit": ("warning", "pressures far from what the truck profile implies"),
    "encoding": ("warning", "bytes that are not text in the file's encoding (replaced)"),
    "skipped-sheet": ("warning", "a workbook sheet without the log's columns (skipped)"),
    "text-in-number": ("warning", "text, an Excel error or a unit in a numeric cell (dropped)"),
    "unreadable-time": ("warning", "a line whose time cannot be read or is out of range (dropped)"),
    "truncated-line": ("warning", "a line with too few or too many fields (dropped)"),
    "missing-sample": ("warning", "a blank or NaN pressure sample (dropped)"),
    "non-positive": ("warning", "a zero or negative pressure (dropped)"),
    "implausible": ("warning", f"a pressure outside {_PLAUSIBLE_TEXT} (dropped)"),
    "glitch": (
        "warning",
        "a sensor glitch: one sample at twice (or half) both its neighbours on one strut "
        "alone, the others still (dropped; --keep-glitches keeps it)",
    ),
    "implausible-channel": (
        "warning",
        "a speed, payload, cycle or position value out of range (dropped)",
    ),
    "duplicate-time": ("warning", "a repeated timestamp (the repeat is dropped)"),
    "newest-first": (
        "warning",
        "a log that runs newest first, each line before the one above it (read sorted by time)",
    ),
    "time-backwards": (
        "warning",
        "a line whose time steps back (a clock correction): it overlaps seconds already "
        "read (dropped)",
    ),
    "gap": ("warning", "missing seconds between two samples"),
    "below-extension": (
        "warning",
        "pressures below the strut's full extension (the stroke capped there)",
    ),
    "unplaced": (
        "warning",
        "seconds without a position: left out of the road segments (a fix too far away)",
    ),
    "positions-truck": ("warning", "the position file has no fix of the log's truck"),
    "positions-repeated": (
        "warning",
        "a time the position file gives twice at two places (the first kept)",
    ),
    "trend-row": (
        "warning",
        "a trend row that cannot summarise its interval: Samples 0, Min above Max, a mean "
        "or median outside them (dropped)",
    ),
    "trend-missing": ("warning", "a trend parameter missing in some intervals"),
}

#: Pressure units as messages write them.
_UNIT_TEXT = {"kpa": "kPa", "psi": "psi", "bar": "bar", "mpa": "MPa"}

#: Problems listed one by one per kind; beyond this they are only counted.
LISTED_PER_KIND = 50


class ReadError(HaulError):
    """A problem that stops reading a log: its kind (a key of ``KINDS``), message, and
    the offending value and column where there is one.

    Raised by the pure parts of the readers; the reader records it in its
    :class:`Problems` and raises it on with the file name in front.
    """

    def __init__(self, kind: str, message: str, value=None, column: str | None = None):
        super().__init__(message)
        self.kind = kind
        self.message = message
        self.value = value
        self.column = column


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

    def room(self, kind: str) -> int:
        """How many more problems of ``kind`` are listed one by one."""
        return LISTED_PER_KIND - self.counts[kind]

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

    def shift_rows(self, mapping, sheet=None) -> None:
        """Renumber listed rows with ``mapping(row) -> row`` (used for CSV line numbers).

        ``sheet(row)``, where given, names the workbook sheet of a data row; the problem's
        column becomes ``SHEET!COLUMN``.
        """
        listed = []
        for p in self._listed:
            if p.row is not None:
                column = p.column
                if sheet is not None:
                    column = f"{sheet(p.row)}!{column or ''}"
                p = Problem(**{**p.as_dict(), "row": mapping(p.row), "column": column})
            listed.append(p)
        self._listed = listed


@dataclass
class Screened:
    """What the screen decided for one chunk (arrays over the chunk's rows)."""

    keep: np.ndarray
    """Rows kept (repeated or backward timestamps dropped)."""
    valid: dict[str, np.ndarray]
    """Per position: the sample is usable (kept row, positive, plausible)."""
    restart: np.ndarray
    """Models with memory restart at this row (first row, or after a long gap)."""


def time_values(time: pa.Array) -> list[str]:
    """Times as text for a problem's value, whatever their range: clock times as every
    output writes them (``2024-03-04T06:05:00Z``)."""
    if pa.types.is_timestamp(time.type):
        try:
            ms = pc.cast(time, TIME_TYPE)
            return [str(v) for v in format_times(ms, "timestamp").to_pylist()]
        except (pa.ArrowInvalid, OverflowError, ValueError):
            pass
    try:
        return [str(v) for v in time.to_pylist()]
    except (OverflowError, ValueError):  # beyond what Python's datetime holds
        return pc.cast(time, pa.string()).to_pylist()


class Screen:
    """Row-level checks of canonical chunks, carrying the previous time across chunks.

    Finds repeated timestamps, time going backwards, gaps (judged against the log's own
    sample step, so a 0.5 Hz log is not one long gap), a log sampled faster than 1 Hz,
    blank, zero, negative and implausible pressures, and (at :meth:`finish`) a log that is
    mostly bad, one whose times are all equal, and a pressure unit that does not fit the
    numbers. Positions the log has no column for (``chunk.absent``) are not screened.

    Parameters
    ----------
    problems : Problems
        Where problems are recorded.
    max_gap : float
        Models with memory restart after a step longer than this. [s]
    columns : dict, optional
        Channel to the log's column name, for the problems.
    max_bad_fraction : float
        Share of a position's samples, or of the lines' times, that may be unusable
        before the log stops (``mostly-bad``).
    keep_glitches : bool
        Sensor glitches (:func:`glitches`) are counted and named but kept in the
        analysis (default: dropped, so no event or fatigue cycle is made of them).
    """

    def __init__(
        self,
        problems: Problems,
        max_gap: float = DEFAULT_MAX_GAP,
        columns: dict | None = None,
        max_bad_fraction: float = MAX_BAD_FRACTION,
        keep_glitches: bool = False,
    ):
        self.problems = problems
        self.keep_glitches = keep_glitches
        self._last_row: tuple[float, dict[str, float]] | None = None
        """The last kept row of the chunks screened: its seconds and usable pressures."""
        self.glitches: Counter = Counter()
        """Per position, the samples taken for sensor glitches."""
        self.max_gap = max_gap
        self.max_bad_fraction = max_bad_fraction
        self.columns = {"time": "time", **{p: p for p in POSITIONS}, **(columns or {})}
        self.time_column = self.columns["time"]
        self.last_seconds: float | None = None
        self.first_time: str | None = None
        self.rate_checked = False
        self.step_s = 1.0
        """The log's typical step between samples (1 until it is known). [s]"""
        self.pressures = PressureTally()
        self.absent: set[str] = set()
        self.rows = 0
        self.repeats = 0
        self.backwards = 0
        self.gaps = 0
        self.missing_seconds = 0.0

    @property
    def dropped(self) -> dict:
        """Per position, the kept rows whose sample is not usable."""
        return self.pressures.dropped

    def __call__(self, chunk) -> Screened:
        """Screen one chunk; the first kept row of the chunk after it (``chunk.following``,
        set by the reader) is its last row's neighbour for the glitch check, so where the
        chunks end never changes what is found."""
        seconds = chunk.seconds
        self.absent.update(getattr(chunk, "absent", ()))
        last = np.nan if self.last_seconds is None else self.last_seconds
        # Each line against the latest time read before it: after a clock step back, the
        # lines until time passes that again overlap seconds already read.
        latest = np.fmax.accumulate(np.concatenate(([last], seconds)))[:-1]
        raw_step = seconds - latest
        repeat = raw_step == 0
        backwards = raw_step < 0
        rows = chunk.row
        if self.first_time is None and len(chunk):
            self.first_time = time_values(chunk.time[:1])[0]
        if repeat.any():
            self.repeats += int(repeat.sum())
            self.problems.add_rows(
                "duplicate-time",
                "a repeated timestamp (the repeat is dropped)",
                rows[repeat],
                self.time_column,
                time_values(chunk.time.filter(pa.array(repeat))[:LISTED_PER_KIND]),
            )
        if backwards.any():
            where = np.flatnonzero(backwards)
            self.backwards += len(where)
            self.problems.add_rows(
                "time-backwards",
                "the time steps back behind the latest time read (a clock correction?): "
                "the line overlaps seconds already read and is dropped",
                rows[where],
                self.time_column,
                [f"{s:g} s" for s in raw_step[where[:LISTED_PER_KIND]]],
            )
        keep = ~(repeat | backwards)
        kept_seconds = seconds[keep]
        step_kept = np.diff(np.concatenate(([last], kept_seconds)))
        self._rate(step_kept)
        self._gaps(step_kept, rows[keep])
        restart = np.zeros(len(seconds), bool)
        restart[keep] = ~(step_kept <= self.max_gap)  # NaN (first row) restarts too
        if kept_seconds.size:
            self.last_seconds = float(kept_seconds[-1])
        self.rows += int(keep.sum())
        screen_channels(chunk, keep, self.problems, self.columns)
        valid = {}
        for p in chunk.pressure:
            if p in self.absent:
                valid[p] = np.zeros(len(seconds), bool)
            else:
                valid[p] = _screen_pressures(
                    self.problems,
                    self.columns[p],
                    chunk.pressure[p],
                    chunk.text[p],
                    chunk.row,
                    keep,
                )
        self._glitches(chunk, keep, valid, getattr(chunk, "following", None))
        for p in chunk.pressure:
            if p not in self.absent:
                self.pressures.add(p, chunk.pressure[p], keep, valid[p])
        return Screened(keep, valid, restart)

    def _glitches(self, chunk, keep, valid, following) -> None:
        """Sensor glitches among the kept rows (:func:`glitches`), with the last kept row
        before the chunk and the first one after it as neighbours: named, counted and,
        unless kept, no longer valid."""
        where = np.flatnonzero(keep)
        if not where.size:
            return
        present = [p for p in chunk.pressure if p not in self.absent]
        before, after = self._last_row, _first_kept(following, float(chunk.seconds[where[-1]]))
        seconds = np.concatenate(
            (
                [before[0] if before else np.nan],
                chunk.seconds[where],
                [after[0] if after else np.nan],
            )
        )
        values = {}
        for p in present:
            v = np.where(valid[p][where], chunk.pressure[p][where], np.nan)
            first = before[1].get(p, np.nan) if before else np.nan
            last = after[1].get(p, np.nan) if after else np.nan
            values[p] = np.concatenate(([first], v, [last]))
        self._last_row = (float(seconds[-2]), {p: float(values[p][-2]) for p in present})
        found = glitches(values, seconds, self.step_s)
        for p, mask in found.items():
            rows = where[mask[1:-1]]
            if not rows.size:
                continue
            self.glitches[p] += int(rows.size)
            kept = " (kept: --keep-glitches)" if self.keep_glitches else ""
            self.problems.add_rows(
                "glitch",
                f"a {p} sample at twice or half both its neighbours a second away, the other "
                f"struts still: a sensor glitch, not the strut{kept}",
                chunk.row[rows],
                self.columns[p],
                chunk.pressure[p][rows],
            )
            if not self.keep_glitches:
                valid[p][rows] = False

    def _rate(self, step_kept: np.ndarray) -> None:
        """From the first steps: the log's own step; refused when faster than 1 Hz."""
        steps = step_kept[np.isfinite(step_kept) & (step_kept > 0)]
        if self.rate_checked or steps.size < RATE_MIN_STEPS:
            return
        self.rate_checked = True
        typical = float(np.median(steps))
        low, high = RATE_BAND_S
        if typical < low:
            self.problems.add(
                "sample-rate",
                f"samples are {typical:.3g} s apart ({1 / typical:.3g} Hz); haulcli reads one "
                "sample a second: pass --resample mean, max or last to reduce it to 1 Hz",
                column=self.time_column,
                value=f"{typical:.6g}",
            )
        elif typical > high:
            self.step_s = typical  # a slower log is analysed at its own times

    def _gaps(self, step_kept: np.ndarray, rows: np.ndarray) -> None:
        gap = step_kept > GAP_STEP_S * self.step_s
        if not gap.any():
            return
        where = np.flatnonzero(gap)
        missing = step_kept[where] - self.step_s
        self.problems.add_rows(
            "gap",
            "seconds missing before this row",
            rows[where],
            self.time_column,
            [f"{s:g} s missing" for s in missing[:LISTED_PER_KIND]],
        )
        self.gaps += int(gap.sum())
        self.missing_seconds += float(missing.sum())

    def finish(self, units: dict, expected: dict | None = None) -> None:
        """File-level checks once every chunk has been screened: is the log mostly bad,
        are its times all one, is the unit plausible?

        ``expected`` maps positions to the (empty, loaded) pressures the truck profile
        implies (:func:`~haulcli.io.unit_check.expected_pressures`); without it only the
        floor check is made.
        """
        self.pressures.check_units(self.problems, units, expected, self.columns, self.absent)
        _mostly_bad(self)


def _screen_pressures(problems: Problems, column: str, values, text, rows, keep):
    """One position's pressures of a chunk screened: blank, non-positive and implausible
    samples among the kept rows recorded; the kept rows whose sample is usable."""
    missing = np.isnan(values) & ~text & keep
    nonpositive = (values <= 0) & keep
    low, high = PLAUSIBLE_KPA
    implausible = ((values > 0) & ((values < low) | (values > high))) & keep
    problems.add_rows("missing-sample", "a blank or NaN pressure", rows[missing], column)
    where = np.flatnonzero(nonpositive)
    problems.add_rows(
        "non-positive", "a zero or negative pressure", rows[where], column, values[where]
    )
    where = np.flatnonzero(implausible)
    problems.add_rows(
        "implausible",
        f"a pressure outside {_PLAUSIBLE_TEXT}",
        rows[where],
        column,
        values[where],
    )
    return keep & (values >= low) & (values <= high)


def _mostly_bad(screen: Screen) -> None:
    """A log mostly bad, or whose times are all one (at :meth:`Screen.finish`)."""
    limit = screen.max_bad_fraction
    unreadable = screen.problems.counts.get("unreadable-time", 0)
    lines = screen.rows + screen.repeats + screen.backwards + unreadable
    if screen.rows == 1 and screen.repeats:
        screen.problems.add(
            "bad-time",
            f"all {lines - unreadable} usable times are the same ({screen.first_time}): "
            "no usable seconds",
            column=screen.time_column,
            value=screen.first_time,
        )
    elif lines and (lines - screen.rows) / lines > limit:
        share = (lines - screen.rows) / lines
        why = "(unreadable, repeated or backwards)"
        if screen.backwards > limit * lines:  # each line before the one above it
            why = (
                f"(their times step back: the log runs backwards, newest first, "
                f"{screen.backwards} of {lines} lines behind the one above them; haulcli "
                "reads a log oldest first: sort it by time, or export it oldest first)"
            )
        screen.problems.add(
            "mostly-bad",
            f"{share:.0%} of the lines have no usable time {why}, more than "
            f"--max-bad-fraction {limit:g} allows",
            column=screen.time_column,
            value=f"{share:.3g}",
        )
    for position in POSITIONS:
        if position in screen.absent or not screen.rows:
            continue
        share = screen.pressures.dropped[position] / screen.rows
        if share > limit:
            likely = screen.pressures.likely.get(position)
            cause = (
                f": the unit looks wrong (it looks like {_UNIT_TEXT.get(likely, likely)}: "
                f"pass --units {likely})"
                if likely
                else ""
            )
            screen.problems.add(
                "mostly-bad",
                f"{share:.0%} of the {position} samples are unusable (blank, text, zero "
                f"or implausible), more than --max-bad-fraction {limit:g} allows{cause}",
                column=screen.columns[position],
                value=f"{share:.3g}",
            )


def glitches(values: dict, seconds: np.ndarray, step_s: float = 1.0) -> dict:
    """Sensor glitches: per position, the samples that jump to at least
    :data:`GLITCH_RATIO` times both their neighbours (or fall to at most their
    1/:data:`GLITCH_RATIO`) and are back a sample later, with neighbours at most 1.5
    steps away, while no other strut's step into or out of that second is
    :data:`GLITCH_OTHERS` of it (ratios compared as their logarithms): a strut's
    pressure that doubles in a second and is back the next, alone, is no load the truck
    carried. A strut's real peak (a bump, a bottoming) lasts seconds or moves the frame
    and with it the other struts; a position whose others cannot be judged that second
    (blank) is not judged.

    Parameters
    ----------
    values : dict
        Per position, its pressures, NaN where not usable. [kPa]
    seconds : ndarray
        The samples' times. [s]
    step_s : float
        The log's step between samples. [s]

    Returns
    -------
    dict
        Per position, True where a sample is a glitch (never the first or last).

    Examples
    --------
    A 30 MPa spike on a rear strut standing at 5 MPa, the others still, is a glitch; the
    same spike with the front moving a quarter as much is a jolt the frame took:

    >>> t = np.arange(5.0)
    >>> flat = np.full(5, 5000.0)
    >>> spike = np.array([5000.0, 5000, 30000, 5000, 5000])
    >>> glitches({"LR": spike, "LF": flat}, t)["LR"].tolist()
    [False, False, True, False, False]
    >>> jolt = flat * np.array([1, 1, 2.3, 1, 1])
    >>> glitches({"LR": spike, "LF": jolt}, t)["LR"].tolist()
    [False, False, False, False, False]
    """
    n = len(seconds)
    with np.errstate(invalid="ignore"):
        step = np.diff(seconds)
        near = np.zeros(n, bool)
        near[1:-1] = (step[:-1] <= 1.5 * step_s) & (step[1:] <= 1.5 * step_s)
    excursion, steps, candidate = {}, {}, {}
    for position, v in values.items():
        left, right = np.full(n, np.nan), np.full(n, np.nan)
        left[1:], right[:-1] = v[:-1], v[1:]
        with np.errstate(invalid="ignore", divide="ignore"):
            excursion[position] = np.abs(np.log(v / (0.5 * (left + right))))
            # the larger of its steps into and out of the second (NaN where neither)
            steps[position] = np.fmax(np.abs(np.log(v / left)), np.abs(np.log(right / v)))
            jump = (v >= GLITCH_RATIO * np.fmax(left, right)) | (
                v * GLITCH_RATIO <= np.fmin(left, right)
            )
        candidate[position] = jump & near & np.isfinite(left) & np.isfinite(right)
    found = {}
    for position, jump in candidate.items():
        seen, moved = np.zeros(n, bool), np.zeros(n, bool)
        for other, size in steps.items():
            if other != position:
                seen |= np.isfinite(size)
                with np.errstate(invalid="ignore"):
                    moved |= size >= GLITCH_OTHERS * excursion[position]
        found[position] = jump & seen & ~moved
    return found


def _first_kept(chunk, latest: float):
    """The first row of ``chunk`` the screen keeps after ``latest`` (its time and its
    plausible pressures), or None."""
    if chunk is None or not len(chunk):
        return None
    later = np.flatnonzero(chunk.seconds > latest)
    if not later.size:
        return None
    i = int(later[0])
    low, high = PLAUSIBLE_KPA
    pressures = {}
    for p, values in chunk.pressure.items():
        value = float(values[i])
        pressures[p] = value if low <= value <= high else np.nan
    return float(chunk.seconds[i]), pressures


def screen_channels(chunk, keep: np.ndarray, problems: Problems, columns: dict) -> None:
    """Speed, payload and cycle values out of range (or infinite) in the ``keep`` rows of
    a chunk: reported and made NaN in the chunk, so nothing downstream counts them."""
    share = max(LISTED_PER_KIND // max(len(chunk.optional), 1), 1)  # each channel listed
    unlisted = 0
    for channel, values in chunk.optional.items():
        low, high = PLAUSIBLE_CHANNELS.get(channel, (-np.inf, np.inf))
        bad = ~np.isnan(values) & ~((values >= low) & (values <= high))
        if not bad.any():
            continue
        where = np.flatnonzero(bad & keep)
        problems.add_rows(
            "implausible-channel",
            f"a {channel} outside {low:g} to {high:g} (dropped)",
            chunk.row[where[:share]],
            columns.get(channel, channel),
            values[where[:share]],
        )
        unlisted += max(len(where) - share, 0)
        chunk.optional[channel] = np.where(bad, np.nan, values)
    if unlisted:
        problems.counts["implausible-channel"] += unlisted


def report_extension(problems: Problems, truck, positions: dict, columns: dict) -> None:
    """A ``below-extension`` warning per position with seconds below its strut's full
    extension, counting them (``positions``: the analysis's position summary, whose
    ``topping_out_seconds`` count them; ``truck``: the truck the strokes were computed
    with, so ``--reference log``'s pressures)."""
    seconds = {p: int((positions.get(p) or {}).get("topping_out_seconds") or 0) for p in POSITIONS}
    for position, count in seconds.items():
        if not count:
            continue
        strut = truck.strut(position)
        problems.add(
            "below-extension",
            f"{count} {'second' if count == 1 else 'seconds'} of {position} below "
            f"{strut.extension_pressure_kpa:.0f} kPa, where the strut rests on its extension "
            f"stop: their stroke is its full extension, {strut.full_extension_stroke_m:g} m "
            "(the gas law alone would make it longer than the strut)",
            column=columns.get(position, position),
            value=count,
        )
    listed = sum(1 for n in seconds.values() if n)
    problems.counts["below-extension"] += sum(seconds.values()) - listed


__all__ = [
    "MAX_BAD_FRACTION",
    "PLAUSIBLE_KPA",
    "Problems",
    "ReadError",
    "Screen",
    "expected_pressures",
    "glitches",
    "report_extension",
]
