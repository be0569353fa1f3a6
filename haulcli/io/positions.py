"""A position file beside a log (``--positions FILE``): GPS fixes, as a GPS logger or a
mine's dispatch system exports them, placed on the log's seconds.

The file. A CSV or Parquet table, an Excel workbook (every sheet holding a time column and
a pair of position columns is read and the sheets joined; ``--positions-sheet`` picks
one), GeoJSON points or a GPX track. Its columns are recognised by the log's header
aliases (:func:`haulcli.io.columns.fold`: ``Latitude``, ``GPS Lat``, ``PositionX``,
``Easting`` ...; a time column's header need only hold the word: ``GPS Time``), a truck
column by :data:`TRUCK_HEADERS` (``EquipmentId``, ``Truck``, ``Unit`` ...), and a speed
column's unit from its header (``Speed (cm/s)``) or, without one, from its values against
the speed the fixes imply (:data:`SPEED_UNITS`). Its times are read as a log's are (the
same ``--timezone``, ``--time-format`` and ``--dayfirst``). Exact duplicate rows (a
workbook's second sheet of the same rows) are dropped, rows sorted by time; a truck's
time met twice at one place is kept once, at two places the first is kept and the rest
counted (a warning). An export of several trucks gives each log its own truck's fixes
(``--positions-truck``, else the truck id ``batch`` gives the log); a whole export is
read once per process (:func:`read_feed` keeps the last one read), however many logs it
serves.

The placing (:meth:`Positions.join`), vectorised over a chunk's seconds. A second between
two fixes no more than ``--positions-max-gap`` apart is placed on the straight line
between them, at the share of the distance the log's own ground speed has driven since
the first fix (so a truck standing between two fixes stands still), or at the share of
the time where the log has no speed there; a second within ``--positions-tolerance`` of
a fix beyond that (before the first, after the last, beside a longer gap) takes the fix;
any other second is unplaced. Each second's ``placed`` says which (:data:`PLACED`).

The two clocks (:func:`find_offset`). A dispatch clock and a strut log's clock are often
minutes apart. With ``--positions-offset auto`` (the default) the offset is found by
matching the log's ground speed against the speed the fixes imply: a normalised cross
correlation over every lag within :data:`OFFSET_SEARCH_S` (FFT), refined on the fix
intervals' distances (the log's speed integrated against the fixes' straight-line
steps); it is applied where the match is clear (:data:`CLEAR_MATCH`, :data:`CLEAR_MARGIN`)
and the log is refused (``positions-clock``) where it is not.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from haulcli.contract import DEFAULT_POSITIONS_MAX_GAP
from haulcli.errors import UsageError
from haulcli.io.columns import POSITION_CHANNELS, fold, words

#: Default largest time between a second and a fix it takes beyond the fixes' span. [s]
TOLERANCE_S = 2.0
#: Default longest time between two fixes the seconds between are placed across. [s]
MAX_GAP_S = DEFAULT_POSITIONS_MAX_GAP
#: A fix reached and left faster than this from its neighbours is a GPS jump (a haul
#: truck tops out near 18 m/s, 65 km/h). [m/s]
JUMP_MS = 40.0
#: How each second was placed, by code (0: unplaced, blank in the tables).
PLACED = ("", "fix", "interpolated")
#: Within this of a fix a second is the fix's (``placed`` ``fix``). [s]
AT_FIX_S = 0.5
#: Two fixes farther apart in time than the longest gap still place the seconds between
#: where the truck stood: the log drove under a metre and the fixes are this close. [m]
STANDING_M = 20.0
#: The clock offsets the match searches, either way: at least this, and as far as the
#: log is long up to :data:`OFFSET_SEARCH_MAX_S` (a time zone set wrong). [s]
OFFSET_SEARCH_S = 7200.0
OFFSET_SEARCH_MAX_S = 14 * 3600.0
#: A clear match: the fix intervals' distances correlate with the log's at least this
#: well at the offset found (Pearson's r) ...
CLEAR_MATCH = 0.6
#: ... and by at least this more than at any offset :data:`OFFSET_APART_S` or more away.
CLEAR_MARGIN = 0.05
#: Offsets this far from the best are another match (a haul cycle later, earlier). [s]
OFFSET_APART_S = 300.0
#: The coarse match's step: the speeds' means over blocks of this many seconds. [s]
COARSE_S = 5
#: Fix steps the fine match takes at most (evenly through the log). [-]
FINE_STEPS = 20_000
#: Fewer fix intervals with the truck moving than this inside the log: no match. [-]
MIN_MATCH_INTERVALS = 20
#: Speed units of a position file's speed column, to m/s.
SPEED_UNITS = {"cm/s": 0.01, "m/s": 1.0, "km/h": 1 / 3.6, "mph": 0.44704}
#: A speed column header's unit words (joined), to :data:`SPEED_UNITS`.
_SPEED_WORDS = {
    "cms": "cm/s", "cmps": "cm/s", "cmsec": "cm/s",
    "ms": "m/s", "mps": "m/s", "msec": "m/s",
    "kmh": "km/h", "kph": "km/h", "kmhr": "km/h", "kmph": "km/h",
    "mph": "mph", "mih": "mph",
}  # fmt: skip
#: Headers of a truck (equipment) column, as lower-case letters and digits.
TRUCK_HEADERS = frozenset(
    {"equipment", "equipmentid", "equipmentname", "eqmt", "eqmtid", "truck", "truckid",
     "truckname", "truckno", "trucknumber", "unit", "unitid", "vehicle", "vehicleid",
     "machine", "machineid", "machinename", "asset", "assetid", "name"}
)  # fmt: skip
#: Suffixes read as workbooks, GeoJSON and GPX.
WORKBOOK_SUFFIXES = (".xlsx", ".xlsm", ".xlsb", ".xls", ".ods")
GEOJSON_SUFFIXES = (".geojson", ".json")
GPX_SUFFIXES = (".gpx",)


def _refuse(path: Path, what: str) -> UsageError:
    return UsageError(f"positions {path}: {what}", field="positions")


# -- the file ------------------------------------------------------------------------------


@dataclass
class Feed:
    """Every fix of a position file, sorted by truck then time (one truck ``""``
    where the file names none)."""

    path: Path
    kind: str
    """``geo`` or ``grid``: what ``a, b`` are (latitude, longitude; or x, y)."""
    seconds: np.ndarray
    a: np.ndarray
    b: np.ndarray
    speed_ms: np.ndarray | None
    """The file's own speed column in m/s (None: it has none)."""
    truck: np.ndarray
    """Each fix's truck code, an index into :attr:`trucks`."""
    trucks: list[str]
    time_kind: str | None
    rows: int
    bad_rows: int
    duplicates: int
    """Exact duplicate rows dropped."""
    repeated: int
    """A truck's time met again at another place: the later rows dropped."""
    jumps: int = 0
    """Lone fixes far off both neighbours (faster than :data:`JUMP_MS` in and out): dropped."""
    speed_unit: str | None = None
    speed_unit_source: str | None = None
    """``header`` or ``values``: how the speed unit was known."""
    sheets: list[str] = field(default_factory=list)

    def of(self, code: int) -> slice:
        """The fixes of truck ``code`` (they are together)."""
        start, stop = np.searchsorted(self.truck, [code, code + 1])
        return slice(int(start), int(stop))


def feed_hash(path) -> str | None:
    """The position file's ``sha256:<hex>`` (:func:`haulcli.contract.file_hash`), kept
    while the file stands as it was (a batch's logs share one hashing)."""
    from haulcli.contract import file_hash

    try:
        stat = os.stat(path)
    except OSError:
        return None
    key = (str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size)
    if _HASHED.get("key") != key:
        _HASHED.update(key=key, hash=file_hash(path))
    return _HASHED["hash"]


_HASHED: dict = {}


def read_feed(path, time_options=None, sheet: str | None = None) -> Feed:
    """The fixes of a position file, read once while the file stands as it was (the last
    file read is kept, so a batch's logs share one reading of a many-day export).

    Raises
    ------
    UsageError
        A file that cannot be read, without a time column or a pair of position columns,
        or without a usable fix; the message names the file and what it holds (never the
        file's bytes).
    """
    from haulcli.io.time_forms import TimeOptions

    path = Path(path)
    if not path.is_file():
        raise _refuse(path, "no such file")
    options = time_options or TimeOptions()
    stat = os.stat(path)
    key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size, repr(options), sheet)
    if _LAST.get("key") == key:
        return _LAST["feed"]
    feed = _read_feed(path, options, sheet)
    _LAST.clear()
    _LAST.update(key=key, feed=feed)
    return feed


_LAST: dict = {}


def _read_feed(path: Path, options, sheet: str | None) -> Feed:
    tables = _feed_tables(path, sheet)
    parts, kinds, time_kinds, rows, units = _feed_parts(path, tables, options)
    if not parts:
        described = "; ".join(f"{n}: {_names(t.column_names, 6)}" for n, t in tables)
        raise _refuse(
            path,
            "no sheet has a time column and x/y or latitude/longitude columns "
            f"(sheets: {described or 'none'})",
        )
    if len(kinds) > 1:
        raise _refuse(path, "its sheets give positions both as latitude/longitude and as x/y")
    if len(time_kinds - {None}) > 1:
        raise _refuse(path, "its sheets give times both as clock times and as seconds")
    kind = kinds.pop()
    time_kind = next(iter(time_kinds - {None}), None)
    seconds = np.concatenate([p[1].seconds for p in parts])
    good = np.concatenate([p[1].good for p in parts])
    a = np.concatenate([p[2] for p in parts])
    b = np.concatenate([p[3] for p in parts])
    has_speed = all(p[4] is not None for p in parts)
    speed = np.concatenate([p[4] for p in parts]) if has_speed else None
    names = np.concatenate(
        [p[5] if p[5] is not None else np.full(len(p[2]), "", object) for p in parts]
    )
    good &= np.isfinite(a) & np.isfinite(b)
    good &= ~((a == 0) & (b == 0))  # a receiver without a fix writes zeros
    if kind == "geo":
        good &= (np.abs(a) <= 90) & (np.abs(b) <= 180)
    if not good.any():
        raise _refuse(path, f"no row with a usable time and position ({rows} rows)")
    bad_rows = int(np.count_nonzero(~good))
    seconds, a, b, names = seconds[good], a[good], b[good], names[good]
    speed = speed[good] if speed is not None else None
    trucks, code = np.unique(names.astype(str), return_inverse=True)
    code = code.reshape(-1).astype(np.int64)
    (code, seconds, a, b, speed), duplicates, repeated, jumps = _cleaned(
        kind, code, seconds, a, b, speed
    )
    feed = Feed(path, kind, seconds, a, b, None, code, [str(t) for t in trucks], time_kind,
                rows, bad_rows, duplicates, repeated, jumps=jumps,
                sheets=[n for n, _ in tables if n])  # fmt: skip
    if speed is not None:
        _feed_speed(feed, speed, units)
    return feed


def _feed_tables(path: Path, sheet: str | None) -> list:
    """The fixes' tables, by the file's name: a workbook's sheets (named), or one table of
    a GeoJSON, GPX, CSV or Parquet file."""
    suffix = path.suffix.lower()
    if sheet is not None and suffix not in WORKBOOK_SUFFIXES:
        raise UsageError(
            f"positions_sheet {sheet!r}: {path} is not a workbook", field="positions_sheet"
        )
    if suffix in WORKBOOK_SUFFIXES:
        return _workbook_tables(path, sheet)
    if suffix in GEOJSON_SUFFIXES:
        return [("", _geojson_table(path))]
    if suffix in GPX_SUFFIXES:
        return [("", _gpx_table(path))]
    return [("", _table(path))]


def _feed_parts(path: Path, tables: list, options):
    """Each table's fixes read: (kind, times, a, b, speed, truck) of those with a time and
    a position, the kinds of position and of time met, the rows read and the speed
    columns' units."""
    from haulcli.io.times import TimeReader
    from haulcli.io.validation import Problems

    parts, kinds, time_kinds, rows, units = [], set(), set(), 0, []
    for name, table in tables:
        channels = _channels(table.column_names)
        kind = _kind(channels)
        if "time" not in channels or kind is None:
            if len(tables) == 1 and not name:
                raise _refuse(
                    path,
                    "expected a time column and latitude/longitude or x/y columns "
                    f"(columns: {_names(table.column_names)})",
                )
            continue
        kinds.add(kind)
        problems = Problems(str(path))
        reader = TimeReader(channels["time"], options, problems)
        column = table.column(channels["time"]).combine_chunks()
        times = reader(column, np.arange(len(column)))
        time_kinds.add(times.kind)
        a, b = (_floats(table.column(channels[c])) for c in POSITION_CHANNELS[kind])
        speed = None
        if "speed" in channels:
            speed = _floats(table.column(channels["speed"]))
            units.append(_speed_unit_of(channels["speed"]))
        truck = None
        if "truck" in channels:
            truck = _texts(table.column(channels["truck"]))
        parts.append((kind, times, a, b, speed, truck))
        rows += len(table)
    return parts, kinds, time_kinds, rows, units


def _cleaned(kind: str, code, seconds, a, b, speed):
    """The fixes without exact duplicates (a sheet of repeated rows), a truck's repeated
    times (the first kept) and lone GPS jumps, sorted by truck, then time: the arrays, the
    duplicates, the repeats at another place and the jumps dropped."""
    # Exact duplicates (a sheet of repeated rows), then a truck's repeated times.
    cols = [code.astype(float), seconds, a, b] + ([speed] if speed is not None else [])
    stack = np.stack([np.nan_to_num(c, nan=np.inf) for c in cols], axis=1)
    _, first = np.unique(stack, axis=0, return_index=True)
    keep = np.zeros(len(seconds), bool)
    keep[first] = True
    duplicates = int(np.count_nonzero(~keep))
    at = np.flatnonzero(keep)
    order = at[np.lexsort((seconds[at], code[at]))]  # by truck, then time (file order kept)
    code, seconds, a, b = code[order], seconds[order], a[order], b[order]
    speed = speed[order] if speed is not None else None
    again = np.r_[False, (code[1:] == code[:-1]) & (seconds[1:] == seconds[:-1])]
    # A repeat at another place than the first row of its time: counted (the first kept).
    first_of = np.maximum.accumulate(np.where(~again, np.arange(len(again)), 0))
    repeated = int(np.count_nonzero(again & ((a != a[first_of]) | (b != b[first_of]))))
    if again.any():
        keep = ~again
        code, seconds, a, b = code[keep], seconds[keep], a[keep], b[keep]
        speed = speed[keep] if speed is not None else None
    # A lone fix far off its neighbours (a GPS jump): faster than JUMP_MS in and out.
    jumps = np.zeros(len(seconds), bool)
    if len(seconds) > 2:
        with np.errstate(invalid="ignore", divide="ignore"):
            step = _distance(kind, a, b) / np.diff(seconds)
        same = code[1:] == code[:-1]
        fast = same & (step > JUMP_MS)
        jumps[1:-1] = fast[:-1] & fast[1:]
    if jumps.any():
        keep = ~jumps
        code, seconds, a, b = code[keep], seconds[keep], a[keep], b[keep]
        speed = speed[keep] if speed is not None else None
    return (code, seconds, a, b, speed), duplicates, repeated, int(jumps.sum())


def _feed_speed(feed: Feed, speed, units: list) -> None:
    """The fixes' speed in m/s, its unit from the headers, else from the values."""
    stated = {u for u in units if u is not None}
    unit = stated.pop() if len(stated) == 1 else None
    source = "header" if unit is not None else None
    if unit is None:
        unit = _speed_unit_from_values(feed, speed)
        source = "values" if unit is not None else None
    if unit is not None:
        feed.speed_ms = speed * SPEED_UNITS[unit]
        feed.speed_unit, feed.speed_unit_source = unit, source


def _channels(names: list[str]) -> dict[str, str]:
    channels: dict[str, str] = {}
    for name in names:
        channel, _ = fold(name)
        if channel == "name":  # a machine's name: the truck
            channel = "truck"
        if channel is None and "".join(words(name)) in TRUCK_HEADERS:
            channel = "truck"
        if channel is not None and channel not in channels:
            channels[channel] = name
    if "time" not in channels:  # a GPS logger's own: ``GPS Time``, ``UTC time``
        named = [n for n in names if {"time", "timestamp"} & set(words(n))]
        if named:
            channels["time"] = named[0]
    return channels


def _kind(channels: dict) -> str | None:
    return next(
        (k for k, pair in POSITION_CHANNELS.items() if all(c in channels for c in pair)), None
    )


def _names(names, most: int = 12) -> str:
    shown = [str(n)[:40] for n in names[:most]]
    more = f" and {len(names) - most} more" if len(names) > most else ""
    return (", ".join(shown) or "none") + more


def _speed_unit_of(header: str) -> str | None:
    """The unit a speed column's header states (``Speed (cm/s)``, ``speed_kmh``)."""
    text = header.lower()
    if "(" in text or "[" in text:
        inner = text.split("(" if "(" in text else "[", 1)[1]
        unit = _SPEED_WORDS.get("".join(words(inner)))
        if unit is not None:
            return unit
    tokens = words(text)
    for n in (2, 1):
        for i in range(len(tokens) - n + 1):
            unit = _SPEED_WORDS.get("".join(tokens[i : i + n]))
            if unit is not None and tokens[i : i + n] != ["speed"]:
                return unit
    return None


def _speed_unit_from_values(feed: Feed, speed: np.ndarray) -> str | None:
    """The speed unit whose factor brings the moving fixes' speed column nearest the
    speed their steps imply (by the median ratio, on a log scale); None where too few
    fixes move to tell."""
    steps = _steps(feed, slice(None))
    if steps is None:
        return None
    dt, distance, same = steps
    implied = np.where(
        same & (dt > 0) & (dt <= MAX_GAP_S), distance / np.where(dt > 0, dt, 1), np.nan
    )
    given = 0.5 * (speed[1:] + speed[:-1])
    moving = np.isfinite(implied) & (implied > 2.0) & np.isfinite(given) & (given > 0)
    if np.count_nonzero(moving) < 10:
        return None
    ratio = float(np.median(given[moving] / implied[moving]))  # the unit's 1/factor
    return min(SPEED_UNITS, key=lambda u: abs(np.log(ratio * SPEED_UNITS[u])))


def _steps(feed: Feed, part: slice):
    """Between consecutive fixes: the time, the straight-line distance (m) and whether
    both are of one truck."""
    s, a, b, t = feed.seconds[part], feed.a[part], feed.b[part], feed.truck[part]
    if len(s) < 2:
        return None
    return np.diff(s), _distance(feed.kind, a, b), t[1:] == t[:-1]


def _distance(kind: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The distance between consecutive points (m): on the grid, or on the sphere's
    local plane for latitude and longitude (an error below 0.1 % over a fix step)."""
    if kind == "grid":
        return np.hypot(np.diff(a), np.diff(b))
    lat = np.radians(a)
    dlat = np.diff(lat)
    dlon = np.radians(np.diff(b)) * np.cos(0.5 * (lat[1:] + lat[:-1]))
    return 6_371_008.8 * np.hypot(dlat, dlon)


def _table(path: Path):
    import pyarrow as pa
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    try:
        if path.suffix.lower() in (".parquet", ".pq"):
            return pq.read_table(path)
        with open(path, "rb") as fh:
            head = fh.read(4096)
        if head.startswith(b"PK\x03\x04") or head.startswith(b"\xd0\xcf\x11\xe0"):
            raise _refuse(path, "a workbook (zip or OLE) named as a table: name it .xlsx or .xls")
        if head.startswith(b"PAR1"):
            raise _refuse(path, "a Parquet file named as a CSV: name it .parquet")
        if b"\x00" in head:
            raise _refuse(path, "not a CSV, Parquet, workbook, GeoJSON or GPX file (binary)")
        text = pcsv.ConvertOptions(strings_can_be_null=True)
        return pcsv.read_csv(path, convert_options=text)
    except UsageError:
        raise
    except (pa.ArrowInvalid, OSError, UnicodeDecodeError) as exc:
        return _unreadable(path, exc)


def _unreadable(path: Path, exc: Exception):
    """A reader's complaint without the file's bytes: its kind, and a CSV's row count."""
    first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if "got" in first and "columns" in first:  # Arrow quotes the offending line's bytes
        first = first.split(":", 1)[0]
    first = first[:120]
    raise _refuse(
        path,
        f"not a CSV, Parquet, workbook (.xlsx ...), GeoJSON or GPX file of fixes ({first})",
    ) from None


def _workbook_tables(path: Path, sheet: str | None):
    """Every sheet of a workbook as a table from its header row (the first row of two
    filled cells holding a time and a position pair, within the first rows)."""
    import pyarrow as pa
    import python_calamine

    from haulcli.io.formats.base import PREAMBLE_LINES
    from haulcli.io.formats.workbook import _cells, _column

    try:
        book = python_calamine.CalamineWorkbook.from_path(str(path))
        names = list(book.sheet_names)
    except Exception:  # calamine raises its own errors for zip, XML and format faults
        raise _refuse(path, "not a readable workbook (corrupt, or password protected?)") from None
    if sheet is not None and sheet not in names:
        raise UsageError(
            f"positions {path}: no sheet {sheet!r} (sheets: {_names(names)})",
            field="positions_sheet",
        )
    tables = []
    for name in [sheet] if sheet is not None else names:
        try:
            rows = book.get_sheet_by_name(name).to_python(skip_empty_area=True)
        except Exception:
            raise _refuse(path, f"sheet {name!r} cannot be read") from None
        header = None
        for i, row in enumerate(rows[:PREAMBLE_LINES]):
            cells = _cells(row)
            channels = _channels([c for c in cells if c])
            if "time" in channels and _kind(channels) is not None:
                header = i
                break
        if header is None:
            first = next((r for r in rows if sum(c not in ("", None) for c in r) >= 2), [])
            tables.append(
                (name, pa.table({c: pa.nulls(0) for c in dict.fromkeys(_cells(first)) if c}))
            )
            continue
        import pandas as pd

        names_row = _cells(rows[header])
        body = [r for r in rows[header + 1 :] if any(c not in ("", None) for c in r)]
        frame = pd.DataFrame(body, columns=range(len(names_row))) if body else None
        columns = {}
        for k, column in enumerate(names_row):
            if not column or column in columns:
                continue
            values = frame[k] if frame is not None else pd.Series([], dtype=object)
            columns[column] = _column(values)
        tables.append((name, pa.table(columns)))
    return tables


def _geojson_table(path: Path):
    """GeoJSON Point features (longitude, latitude, WGS 84; RFC 7946), their properties
    as columns (a time among them)."""
    import pyarrow as pa

    from haulcli.io.geojson import feature_collection

    _, features = feature_collection(
        path,
        _refuse,
        "not a GeoJSON file (not JSON text)",
        "not a GeoJSON FeatureCollection of points",
    )
    lon, lat, props = [], [], []
    for f in features:
        geometry = f.get("geometry") if isinstance(f, dict) else None
        if not isinstance(geometry, dict) or geometry.get("type") != "Point":
            continue
        xy = geometry.get("coordinates") or []
        if len(xy) < 2:
            continue
        lon.append(xy[0])
        lat.append(xy[1])
        props.append(f.get("properties") or {})
    if not lon:
        raise _refuse(path, "a GeoJSON file without Point features")
    keys = list(dict.fromkeys(k for p in props for k in p if str(k).lower() not in ("lat", "lon")))
    columns = {k: pa.array([_plain(p.get(k)) for p in props], pa.string()) for k in keys}
    columns["Latitude"] = pa.array(lat, pa.float64())
    columns["Longitude"] = pa.array(lon, pa.float64())
    return pa.table(columns)


def _plain(value):
    return None if value is None else str(value)


def _gpx_table(path: Path):
    """A GPX file's track points (``trkpt``, also ``rtept`` and ``wpt``): latitude,
    longitude, time, elevation and speed, each track's name its truck."""
    import xml.etree.ElementTree as ET

    import pyarrow as pa

    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        raise _refuse(path, "not a GPX file (not well-formed XML)") from None
    lat, lon, time, speed, truck = [], [], [], [], []

    def local(tag: str) -> str:
        return tag.rsplit("}", 1)[-1]

    def points(node, name):
        for child in node:
            tag = local(child.tag)
            if tag in ("trkpt", "rtept", "wpt"):
                yield child, name
            elif tag in ("trk", "rte", "trkseg"):
                title = next((c.text for c in child if local(c.tag) == "name"), None)
                yield from points(child, title or name)

    for point, name in points(root, None):
        try:
            lat.append(float(point.get("lat", "nan")))
            lon.append(float(point.get("lon", "nan")))
        except ValueError:
            lat.append(np.nan)
            lon.append(np.nan)
        found = {local(c.tag): c.text for c in point.iter()}
        time.append(found.get("time"))
        speed.append(found.get("speed"))
        truck.append(name)
    if not lat:
        raise _refuse(path, "a GPX file without track points")
    columns = {"time": pa.array(time, pa.string()), "Latitude": pa.array(lat, pa.float64()),
               "Longitude": pa.array(lon, pa.float64())}  # fmt: skip
    if any(s is not None for s in speed):
        columns["Speed (m/s)"] = pa.array(speed, pa.string())  # GPX 1.1's <speed>: m/s
    if len({t for t in truck if t}) > 1:
        columns["Truck"] = pa.array(truck, pa.string())
    return pa.table(columns)


def _floats(column) -> np.ndarray:
    import pyarrow as pa
    import pyarrow.compute as pc

    column = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    if pa.types.is_null(column.type):
        return np.full(len(column), np.nan)
    if pa.types.is_floating(column.type) or pa.types.is_integer(column.type):
        return np.asarray(column.cast(pa.float64()).to_numpy(zero_copy_only=False), dtype=float)
    import pandas as pd

    text = pc.utf8_trim_whitespace(column.cast(pa.string())).to_pandas()
    return pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)


def _texts(column) -> np.ndarray:
    """A truck column as text (whole numbers without ``.0``), blank for a missing cell."""
    import pyarrow as pa

    column = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    values = column.to_pylist()
    out = []
    for v in values:
        if v is None:
            out.append("")
        elif isinstance(v, float) and v.is_integer():
            out.append(str(int(v)))
        else:
            out.append(str(v).strip())
    return np.array(out, dtype=object)


# -- one truck's fixes ---------------------------------------------------------------------


def match_truck(trucks: list[str], wanted: str) -> int | None:
    """The index of ``wanted`` among the feed's trucks: the same text, else the same
    letters and digits whatever the case (``T-07`` is ``t07``), else the same number
    (``CAM 105`` is ``105``) where only one truck has it; None where none is."""
    import re

    def plain(text: str) -> str:
        return re.sub(r"[^0-9a-z]", "", text.lower())

    def number(text: str) -> str | None:
        found = re.findall(r"\d+", text)
        return str(int(found[-1])) if found else None

    for key in (str, plain, number):
        target = key(wanted)
        if target is None or target == "":
            continue
        hits = [i for i, t in enumerate(trucks) if key(t) == target]
        if len(hits) == 1:
            return hits[0]
    return None


class Positions:
    """The fixes of one log's truck, placed on the log's seconds.

    Parameters
    ----------
    path : str or Path
        The position file.
    tolerance_s : float
        Beyond the fixes' span or beside a longer gap, a second takes a fix within this
        time. [s]
    time_options : TimeOptions, optional
        How its times are read (zone, format, date order), as the log's are.
    sheet : str, optional
        The workbook sheet to read (default: every one holding fixes).
    truck : str, optional
        The truck whose fixes are taken from an export of several (see :func:`match_truck`).
    max_gap_s : float
        Seconds between two fixes this far apart or less are placed between them. [s]
    offset : str or float
        ``auto`` (found, :func:`find_offset`), or the seconds to add to the file's times
        to put them on the log's clock (``0``: the same clock).
    guessed : bool
        ``truck`` is only the log's file name: an export without it is refused, not a
        log without fixes.

    Raises
    ------
    UsageError
        A file that cannot be read, or an export of several trucks without a truck.
    """

    def __init__(self, path, tolerance_s: float = TOLERANCE_S, time_options=None,
                 sheet: str | None = None, truck: str | None = None,
                 max_gap_s: float = MAX_GAP_S, offset="auto", guessed: bool = False):  # fmt: skip
        self.path = Path(path)
        if not tolerance_s > 0:
            raise UsageError(
                f"positions_tolerance {tolerance_s:g}: seconds, > 0", field="positions_tolerance"
            )
        self.tolerance_s, self.max_gap_s = float(tolerance_s), float(max_gap_s)
        self.offset_option = offset_option(offset)
        feed = read_feed(self.path, time_options, sheet)
        self.feed = feed
        self.kind, self.time_kind = feed.kind, feed.time_kind
        self.truck: str | None = None
        self.missing_truck: str | None = None
        if len(feed.trucks) == 1:
            part = feed.of(0)
            self.truck = feed.trucks[0] or None
        elif truck is None:
            raise _refuse(
                self.path,
                f"fixes of {len(feed.trucks)} trucks ({_names(feed.trucks)}): pick the log's "
                "with --positions-truck (batch takes each log's truck id)",
            )
        else:
            code = match_truck(feed.trucks, truck)
            if code is None and guessed:
                raise _refuse(
                    self.path,
                    f"fixes of {len(feed.trucks)} trucks ({_names(feed.trucks)}), none of them "
                    f"{truck!r}: pick the log's with --positions-truck",
                )
            if code is None:
                self.missing_truck = truck
                part = slice(0, 0)
            else:
                part = feed.of(code)
                self.truck = feed.trucks[code]
        self.seconds = feed.seconds[part]
        self.a, self.b = feed.a[part], feed.b[part]
        self.rows, self.bad_rows = feed.rows, feed.bad_rows
        self.offset_s = 0.0 if self.offset_option == "auto" else float(self.offset_option)
        self.match: dict | None = None
        # The log's distance driven, as a function of time (prepare): None: time shares.
        self._t: np.ndarray | None = None
        self._d: np.ndarray | None = None
        self._unknown: np.ndarray | None = None
        self.counts = np.zeros(len(PLACED), np.int64)
        self._steps: np.ndarray | None = None

    @property
    def channels(self) -> tuple[str, str]:
        """The two channels the join gives: ``lat, lon`` or ``x, y``."""
        return POSITION_CHANNELS[self.kind]

    # -- the log's clock and speed ---------------------------------------------------------

    def prepare(self, seconds: np.ndarray | None, speed_kmh: np.ndarray | None,
                why_not: str | None = None) -> None:  # fmt: skip
        """Take the log's seconds and ground speed (km/h, NaN where unknown): the
        distance it drove, for the shares, and with ``auto`` the clocks' offset.
        ``why_not`` says why there are none (a log on stdin, a log without speed)."""
        if seconds is not None and speed_kmh is not None and len(seconds):
            t, d, unknown = driven(seconds, speed_kmh, self.max_gap_s)
            self._t, self._d, self._unknown = t, d, unknown
        if self.offset_option != "auto":
            self.match = {"source": "given", "offset_s": self.offset_s}
            return
        if self._t is None:
            self.match = {"source": "none", "offset_s": 0.0, "clear": None,
                          "reason": why_not or "the log has no ground speed"}  # fmt: skip
            return
        assert self._d is not None and self._unknown is not None
        found = find_offset(self.seconds, self.a, self.b, self.kind, self._t, self._d,
                            self._unknown, self.max_gap_s)  # fmt: skip
        self.match = {"source": "auto", **found}
        if found.get("clear"):
            self.offset_s = float(found["offset_s"])

    @property
    def refused(self) -> str | None:
        """Why the log is not placed (``auto`` found no clear match), else None."""
        m = self.match
        if m is None or m.get("source") != "auto" or m.get("clear"):
            return None
        return m.get("reason") or "no clear match"

    def record(self) -> dict:
        """What the summary records of the positions: the file, the truck, the fixes,
        the offset applied and how it was found, the speed column's unit."""
        feed = self.feed
        out = {
            "file": str(self.path),
            "content_hash": feed_hash(self.path),
            "kind": self.kind,
            "truck": self.truck,
            "trucks": len(feed.trucks),
            "fixes": int(len(self.seconds)),
            "rows": feed.rows,
            "bad_rows": feed.bad_rows,
            "duplicate_rows": feed.duplicates,
            "repeated_times": feed.repeated,
            "jumps": feed.jumps,
            "speed_unit": feed.speed_unit,
            "offset_s": self.offset_s,
            "offset": self.match,
            "max_gap_s": self.max_gap_s,
            "tolerance_s": self.tolerance_s,
        }
        if len(self.seconds) > 1:
            out["median_fix_interval_s"] = float(np.median(np.diff(self.seconds)))
        out["seconds"] = {
            name or "unplaced": int(n) for name, n in zip(PLACED, self.counts, strict=True)
        }
        return out

    # -- placing ----------------------------------------------------------------------------

    def join(self, seconds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each of ``seconds`` placed: the two position columns (latitude and longitude,
        or x and y; NaN where unplaced) and how (codes of :data:`PLACED`)."""
        seconds = np.asarray(seconds, dtype=float)
        if self.refused is not None:
            a, b, code = (
                np.full(len(seconds), np.nan),
                np.full(len(seconds), np.nan),
                np.zeros(len(seconds), np.int8),
            )
        else:
            if self._steps is None:
                self._steps = _distance(self.kind, self.a, self.b)
            a, b, code = place(seconds, self.seconds + self.offset_s, self.a, self.b,
                               self.max_gap_s, self.tolerance_s, self._t, self._d,
                               self._unknown, self._steps)  # fmt: skip
        self.counts += np.bincount(code, minlength=len(PLACED))
        return a, b, code


def offset_option(value) -> str | float:
    """A ``--positions-offset``: ``auto`` or seconds (a number)."""
    if value is None or (isinstance(value, str) and value.strip().lower() == "auto"):
        return "auto"
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        raise UsageError(
            f"positions_offset {value!r}: expected auto or seconds (the log's clock minus "
            "the position file's, e.g. 180 or -3600)",
            field="positions_offset",
        ) from None
    if not np.isfinite(seconds) or abs(seconds) > 14 * 86400:
        raise UsageError(
            f"positions_offset {value!r}: seconds within two weeks either way",
            field="positions_offset",
        )
    return seconds


def driven(seconds, speed_kmh, max_gap_s: float = MAX_GAP_S):
    """The log's seconds sorted, the distance driven by each (its speed integrated by
    the trapezoid rule; nothing over a step longer than ``max_gap_s``) and how many steps
    before it had no speed (so a share across one is a time share). [s], [m], [-]"""
    t = np.asarray(seconds, dtype=float)
    v = np.asarray(speed_kmh, dtype=float) / 3.6
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    new = np.r_[True, np.diff(t) > 0]
    t, v = t[new], v[new]
    v = np.where((v >= 0) & (v < 150 / 3.6), v, np.nan)
    dt = np.diff(t)
    mean = 0.5 * (v[1:] + v[:-1])
    step_ok = np.isfinite(mean) & (dt <= max_gap_s)
    d = np.r_[0.0, np.cumsum(np.where(step_ok, mean * dt, 0.0))]
    unknown = np.r_[0, np.cumsum(~step_ok)].astype(float)
    return t, d, unknown


def place(seconds, fix_t, fa, fb, max_gap_s, tolerance_s, log_t=None, log_d=None,
          log_unknown=None, step_m=None):  # fmt: skip
    """Seconds placed between fixes (the module's rule); vectorised: a binary search of
    each second among the fixes, the shares from the log's distance at the second and
    at both fixes (interpolated in its cumulative distance).

    A second between two fixes farther apart than ``max_gap_s`` is placed too where the
    truck stood: the log drove less than a metre between them and the fixes (their
    distances ``step_m``, from each fix to the next) are within :data:`STANDING_M`; it
    takes the first fix's place.

    Returns the two coordinates (NaN where unplaced) and the codes of :data:`PLACED`.
    """
    n, m = len(seconds), len(fix_t)
    a, b = np.full(n, np.nan), np.full(n, np.nan)
    code = np.zeros(n, np.int8)
    if not m or not n:
        return a, b, code
    k = np.searchsorted(fix_t, seconds, side="right") - 1  # the fix at or before
    k0 = np.clip(k, 0, m - 1)
    k1 = np.clip(k + 1, 0, m - 1)
    gap = fix_t[k1] - fix_t[k0]
    inside = (k >= 0) & (k < m - 1) & (gap <= max_gap_s)
    # The share of the step driven by each second: distance, else time.
    with np.errstate(invalid="ignore", divide="ignore"):
        share = (seconds - fix_t[k0]) / np.where(gap > 0, gap, 1.0)
        if log_t is not None and log_d is not None and log_unknown is not None and len(log_t) > 1:
            first, last = log_t[0], log_t[-1]
            # The log's stretch these seconds and their fixes span (np.interp walks all of
            # the arrays it is given: a chunk's work stays the chunk's).
            low = min(float(np.min(seconds)), float(np.min(fix_t[k0])))
            high = max(float(np.max(seconds)), float(np.max(fix_t[k1])))
            i0 = max(int(np.searchsorted(log_t, low)) - 1, 0)
            i1 = min(int(np.searchsorted(log_t, high, side="right")) + 1, len(log_t))
            log_t, log_d, log_unknown = log_t[i0:i1], log_d[i0:i1], log_unknown[i0:i1]
            d_at = np.interp(seconds, log_t, log_d)
            d0, d1 = np.interp(fix_t[k0], log_t, log_d), np.interp(fix_t[k1], log_t, log_d)
            u0, u1 = (
                np.interp(fix_t[k0], log_t, log_unknown),
                np.interp(fix_t[k1], log_t, log_unknown),
            )
            covered = (fix_t[k0] >= first) & (fix_t[k1] <= last) & (u1 - u0 < 0.5)
            moved = d1 - d0
            by_distance = covered & (moved > 1.0)
            share = np.where(by_distance, (d_at - d0) / np.where(moved > 0, moved, 1.0), share)
            if step_m is not None and len(step_m) == m - 1 and m > 1:
                apart = step_m[np.clip(k0, 0, m - 2)]
                stood = (k >= 0) & (k < m - 1) & ~inside & covered & (moved < 1.0)
                stood &= apart <= STANDING_M
                share = np.where(stood, 0.0, share)
                inside = inside | stood
    share = np.clip(share, 0.0, 1.0)
    a = np.where(inside, fa[k0] + share * (fa[k1] - fa[k0]), np.nan)
    b = np.where(inside, fb[k0] + share * (fb[k1] - fb[k0]), np.nan)
    near = np.where(np.abs(fix_t[k1] - seconds) < np.abs(seconds - fix_t[k0]), k1, k0)
    dt_near = np.abs(fix_t[near] - seconds)
    held = ~inside & (dt_near <= tolerance_s)
    a = np.where(held, fa[near], a)
    b = np.where(held, fb[near], b)
    code[inside] = 2
    code[(inside & (dt_near <= AT_FIX_S)) | held] = 1
    return a, b, code


def find_offset(fix_s, fa, fb, kind, log_t, log_d, log_unknown, max_gap_s=MAX_GAP_S,
                search_s: float | None = None) -> dict:  # fmt: skip
    """The offset (s) to add to the fixes' times to put them on the log's clock, by the
    log's ground speed against the speed the fixes imply.

    Coarse: the normalised cross-correlation (Pearson's r at each lag, over the seconds
    both have) of the log's speed with the fixes' step speed (each second of a step its
    mean speed), every lag within ``search_s`` (default: the log's length, from
    :data:`OFFSET_SEARCH_S` to :data:`OFFSET_SEARCH_MAX_S`), by FFT. Fine: within 10 s of
    it, the correlation of each fix step's straight-line distance with the distance the
    log drove over the step's seconds (the log's speed integrated), to the second.

    Returns
    -------
    dict
        ``offset_s``, ``match`` (the fine r), ``next_best`` (the fine r about the best
        coarse lag :data:`OFFSET_APART_S` or more away) and ``next_best_offset_s``,
        ``intervals`` (fix steps matched), ``clear`` and, where not clear, ``reason``.
    """
    out: dict = {"offset_s": 0.0, "match": None, "next_best": None, "next_best_offset_s": None,
                 "intervals": 0, "clear": False}  # fmt: skip
    if len(fix_s) < 3 or len(log_t) < 60:
        out["reason"] = "too few fixes or seconds to match the clocks"
        return out
    t0, t1 = float(log_t[0]), float(log_t[-1])
    if search_s is None:
        search_s = float(np.clip(t1 - t0, OFFSET_SEARCH_S, OFFSET_SEARCH_MAX_S))
    lo = np.searchsorted(fix_s, t0 - search_s - max_gap_s)
    hi = np.searchsorted(fix_s, t1 + search_s + max_gap_s, side="right")
    fs, a, b = fix_s[lo:hi], fa[lo:hi], fb[lo:hi]
    if len(fs) < 3:
        out["reason"] = "no fixes within the log's time (and the offsets searched)"
        return out
    step_t = np.diff(fs)
    step_d = _distance(kind, a, b)
    ok_step = (step_t > 0) & (step_t <= max_gap_s)
    step_v = np.where(ok_step, step_d / np.where(step_t > 0, step_t, 1), np.nan)
    # The log's speed on its whole seconds; the fixes' on whole seconds of their clock.
    g0 = int(np.floor(t0))
    n_log = int(np.floor(t1)) - g0 + 1
    speed = np.full(n_log, np.nan)
    v = np.diff(log_d) / np.where(np.diff(log_t) > 0, np.diff(log_t), 1)
    known = np.diff(log_unknown) < 0.5
    idx = np.floor(log_t[1:]).astype(np.int64) - g0
    speed[idx[known]] = v[known]
    w = int(search_s) // COARSE_S * COARSE_S
    h0 = g0 - w
    n_fix = n_log + 2 * w
    grid = h0 + np.arange(n_fix) + 0.5
    k = np.searchsorted(fs, grid, side="right") - 1
    valid = (k >= 0) & (k < len(fs) - 1)
    fspeed = np.where(valid, step_v[np.clip(k, 0, len(step_v) - 1)], np.nan)
    # On blocks of COARSE_S seconds (the fine step finds the second), lags of whole blocks.
    c = COARSE_S
    r, n = _lagged_r(_blocks(speed, c), _blocks(fspeed, c), 2 * (w // c) + 1)
    lags = c * (w // c - np.arange(2 * (w // c) + 1))  # fix time + lag = log time
    # Lags where the two overlap for at least half the most they do at any (a short
    # overlap matches well by chance).
    enough = n >= max(600 / c, 0.5 * float(n.max()))
    r = np.where(enough, r, -np.inf)
    if not np.isfinite(r).any():
        out["reason"] = "the fixes and the log's seconds overlap too little at any offset searched"
        return out
    best = int(np.argmax(r))
    coarse = int(lags[best])
    apart = np.abs(lags - coarse) >= OFFSET_APART_S
    second = int(np.argmax(np.where(apart, r, -np.inf))) if apart.any() else None
    if second is not None and not np.isfinite(r[second]):
        second = None
    # Fine: each fix step's distance against the log's over the step, to the second.
    fine = _fine_match(fs, step_d, ok_step, log_t, log_d, log_unknown)
    best_r, best_fine, count = fine(coarse)
    if not np.isfinite(best_r):
        out["reason"] = "too few fix steps inside the log to match the clocks"
        return out
    out.update(offset_s=float(best_fine), match=round(float(best_r), 3), intervals=count)
    runner_up = -1.0
    if second is not None:
        other_r, other_o, _ = fine(int(lags[second]))
        if np.isfinite(other_r):
            runner_up = float(other_r)
            out["next_best"] = round(runner_up, 3)
            out["next_best_offset_s"] = float(other_o)
    clear = best_r >= CLEAR_MATCH and best_r - runner_up >= CLEAR_MARGIN
    out["clear"] = bool(clear)
    if not clear:
        out["reason"] = _unclear(best_r, best_fine, runner_up, out["next_best_offset_s"])
    return out


def _unclear(best_r: float, best_fine: float, runner_up: float, other) -> str:
    """Why a clock match is not clear: too weak, or about as good at another offset."""
    return f"the log's ground speed matches the fixes' only {best_r:.2f} at " + (
        f"{best_fine:+.0f} s, about as well as at {other:+.0f} s ({runner_up:.2f})"
        if best_r - runner_up < CLEAR_MARGIN
        else f"{best_fine:+.0f} s"
    )


def _fine_match(fs, step_d, ok_step, log_t, log_d, log_unknown):
    """The fine match about a lag: ``fine(around)`` gives the best r of each fix step's
    straight-line distance against the distance the log drove over the step's seconds,
    within 10 s of ``around``, with its offset and the steps matched."""
    t0, t1 = float(log_t[0]), float(log_t[-1])
    g0 = int(np.floor(t0))
    n_log = int(np.floor(t1)) - g0 + 1
    starts, ends = fs[:-1][ok_step], fs[1:][ok_step]
    dist = step_d[ok_step]
    stride = max(len(starts) // FINE_STEPS, 1)  # a long log: every stride-th step
    starts, ends, dist = starts[::stride], ends[::stride], dist[::stride]

    # The log's distance and unknown steps on its whole seconds: looked up by index.
    on_grid = g0 + np.arange(n_log, dtype=float)
    grid_d, grid_u = np.interp(on_grid, log_t, log_d), np.interp(on_grid, log_t, log_unknown)

    def at(q: np.ndarray, values: np.ndarray) -> np.ndarray:
        pos = np.clip(q - g0, 0.0, n_log - 1.0)
        i = np.minimum(pos.astype(np.int64), n_log - 2) if n_log > 1 else np.zeros(len(q), int)
        frac = pos - i
        return values[i] + frac * (values[np.minimum(i + 1, n_log - 1)] - values[i])

    def fine(around: int) -> tuple[float, int, int]:
        best_o, best_r, count = around, -np.inf, 0
        for o in around + np.arange(-10, 11):
            s0, s1 = starts + o, ends + o
            use = (s0 >= t0) & (s1 <= t1)
            use &= at(s1, grid_u) - at(s0, grid_u) < 0.5
            if np.count_nonzero(use) < MIN_MATCH_INTERVALS:
                continue
            drove = at(s1[use], grid_d) - at(s0[use], grid_d)
            rr = _pearson(drove, dist[use])
            if rr > best_r:
                best_o, best_r, count = int(o), rr, int(np.count_nonzero(use))
        return best_r, best_o, count

    return fine


def _blocks(values: np.ndarray, size: int) -> np.ndarray:
    """Means of consecutive blocks of ``size`` values over their finite ones (NaN for a
    block of fewer than half finite)."""
    n = -(-len(values) // size) * size
    padded = np.full(n, np.nan)
    padded[: len(values)] = values
    blocks = padded.reshape(-1, size)
    finite = np.isfinite(blocks)
    count = finite.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(finite, blocks, 0.0).sum(axis=1) / count
    return np.where(count * 2 >= size, mean, np.nan)


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    if len(x) < 3:
        return -np.inf
    sx, sy = x.std(), y.std()
    if sx == 0 or sy == 0:
        return -np.inf
    return float(np.mean((x - x.mean()) * (y - y.mean())) / (sx * sy))


def _lagged_r(s: np.ndarray, f: np.ndarray, lags: int) -> tuple[np.ndarray, np.ndarray]:
    """Pearson's r of ``s[i]`` against ``f[i + j]`` for ``j`` in ``[0, lags)`` over the
    pairs where both are finite, and how many pairs: sums by FFT (numpy's real FFT)."""
    ms, mf = np.isfinite(s), np.isfinite(f)
    s0, f0 = np.where(ms, s, 0.0), np.where(mf, f, 0.0)
    size = 1 << int(np.ceil(np.log2(len(s) + len(f))))
    fx = [np.conj(np.fft.rfft(x, size)) for x in (ms.astype(float), s0, s0 * s0)]
    fy = [np.fft.rfft(y, size) for y in (mf.astype(float), f0, f0 * f0)]

    def corr(i, j):  # sum_k x_i[k] y_j[k + lag]
        return np.fft.irfft(fy[j] * fx[i], size)[:lags]

    n = np.rint(corr(0, 0))
    sum_s, sum_f = corr(1, 0), corr(0, 1)
    sum_ss, sum_ff = corr(2, 0), corr(0, 2)
    sum_sf = corr(1, 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = n * sum_sf - sum_s * sum_f
        var = (n * sum_ss - sum_s**2) * (n * sum_ff - sum_f**2)
        r = cov / np.sqrt(np.where(var > 0, var, np.nan))
    return np.nan_to_num(r, nan=-np.inf), n
