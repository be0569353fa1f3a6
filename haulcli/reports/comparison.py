"""Compare two analyze outputs (files or folders) within a tolerance, for golden tests.

Per-second tables (Parquet or CSV), event lists (CSV), cycles, envelopes (Parquet, their
metadata too) and summaries (JSON) are compared column by column, cell by cell as typed
values: numbers within ``atol + rtol·|expected|`` (``1`` equals ``1.0``; blank, NaN and
null are all missing, and missing equals missing), true and false in any case (``True``
equals ``true``), times as instants (``2024-03-04 06:00:00.000Z`` equals
``2024-03-04T06:00:00Z``), any other text exactly. The account says which columns
differ, in how many rows, and the largest difference and where it is; a summary's
differences are named by their key path, a row of a table inside it by its column.
"""

from __future__ import annotations

import datetime as dt
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from haulcli.contract import LogOutputs
from haulcli.errors import HaulError, UsageError

#: The outputs compared: tables (the envelopes, what the figures are drawn from, too)
#: and summaries.
OUTPUT_SUFFIXES = tuple(s for s in LogOutputs.SUFFIXES if s.endswith((".csv", ".parquet", ".json")))
#: Summary keys that say how an output was made, not what it holds; not compared (the
#: ``outputs`` a summary records are the files compared themselves).
PROVENANCE_KEYS = {
    "haulcli_version",
    "truck_source",
    "truck_hash",
    "file",
    "content_hash",
    "outputs",
}


@dataclass
class Difference:
    """One way two outputs differ."""

    file: str
    what: str
    detail: str


@dataclass
class Comparison:
    """What :func:`compare` found: every difference (none when ``same``), and the
    files compared (by name)."""

    differences: list[Difference] = field(default_factory=list)
    compared: list[str] = field(default_factory=list)

    @property
    def same(self) -> bool:
        return not self.differences


def _read_table(path: Path) -> pd.DataFrame:
    try:
        if path.suffix == ".parquet":
            frame = pq.read_table(path).to_pandas()
        else:
            frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is one clear message
        raise HaulError(f"{path}: cannot be read: {exc}") from None
    return frame


#: How writers spell a missing number in CSV: blank, or NaN as pyarrow and pandas write it.
_MISSING = ("", "nan", "NaN", "NAN", "null", "None")


def _as_text(series: pd.Series) -> np.ndarray:
    """The column as text, a missing value (a Parquet null) as the blank CSV has."""
    return series.astype(object).where(series.notna(), "").astype(str).to_numpy()


def _cells(series: pd.Series) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A column as typed cells, however a writer spelled them: ``(numbers, words,
    missing)``. ``numbers`` holds each cell that is a number as a float (NaN for any
    other); ``words`` each other cell in one spelling (``true``/``false`` in lower case,
    a time as its instant in UTC, other text as written); ``missing`` marks blank, NaN
    and null cells."""
    n = len(series)
    missing = series.isna().to_numpy(dtype=bool).copy()
    numbers = np.full(n, np.nan)
    if pd.api.types.is_bool_dtype(series):
        flags = series.fillna(False).to_numpy(dtype=bool)
        return numbers, np.where(flags, "true", "false").astype(object), missing
    if pd.api.types.is_datetime64_any_dtype(series):
        return numbers, _instants(pd.Series(series.to_numpy())), missing
    if pd.api.types.is_numeric_dtype(series):
        numbers = series.to_numpy(dtype=float)
        return numbers, np.full(n, None, dtype=object), missing | np.isnan(numbers)
    text = pd.Series(_as_text(series)).str.strip()
    missing |= text.isin(_MISSING).to_numpy()
    numbers = pd.to_numeric(text.where(~missing), errors="coerce").to_numpy(dtype=float)
    words = text.to_numpy(dtype=object).copy()
    lower = text.str.lower()
    flags = lower.isin(("true", "false")).to_numpy()
    words[flags] = lower.to_numpy(dtype=object)[flags]
    rest = np.flatnonzero(~missing & np.isnan(numbers) & ~flags)
    if rest.size:
        times = pd.to_datetime(text.iloc[rest], utc=True, format="ISO8601", errors="coerce")
        found = times.notna().to_numpy()
        if found.any():
            words[rest[found]] = _instants(times[found])
    return numbers, words, missing


def _instants(times: pd.Series) -> np.ndarray:
    """Times (naive ones taken as UTC) in one spelling: ISO 8601 UTC to the nanosecond."""
    if getattr(times.dt, "tz", None) is not None:
        times = times.dt.tz_convert("UTC").dt.tz_localize(None)
    values = times.to_numpy(dtype="datetime64[ns]")
    return np.array([f"{v}Z" for v in np.datetime_as_string(values, unit="ns")], dtype=object)


def _compare_column(a: pd.Series, b: pd.Series, rtol: float, atol: float):
    """Rows where two columns differ as typed cells (:func:`_cells`), and whether every
    such row holds a number on both sides."""
    xa, wa, ma = _cells(a)
    xb, wb, mb = _cells(b)
    numbers = ~np.isnan(xa) & ~np.isnan(xb)
    with np.errstate(invalid="ignore"):
        close = (np.abs(xa - xb) <= atol + rtol * np.abs(xa)) | (xa == xb)
    words = ~ma & ~mb & np.isnan(xa) & np.isnan(xb) & (wa == wb)
    bad = ~((ma & mb) | (numbers & close) | words)
    return bad, bool(numbers[bad].all())


def _where(frame: pd.DataFrame, row: int) -> str:
    keys = [c for c in ("section", "time", "position", "start") if c in frame.columns]
    label = ", ".join(f"{k}={_instant(frame[k].iloc[row])}" for k in keys)
    return f"row {row + 1}" + (f" ({label})" if label else "")


def compare_tables(
    expected: Path, actual: Path, rtol: float, atol: float, name: str
) -> list[Difference]:
    """Differences between two tables, one per differing column (or shape), and of two
    Parquet files' haulcli metadata key by key (``metadata.envelopes.grids.LR.cells``)."""
    a, b = _read_table(expected), _read_table(actual)
    out: list[Difference] = []
    meta_a, meta_b = _metadata(expected), _metadata(actual)
    if meta_a or meta_b:
        _compare_json(meta_a, meta_b, rtol, atol, "metadata", out, name)
    missing = [c for c in a.columns if c not in b.columns]
    extra = [c for c in b.columns if c not in a.columns]
    if missing:
        out.append(Difference(name, "columns missing", ", ".join(missing)))
    if extra:
        out.append(Difference(name, "columns added", ", ".join(extra)))
    if list(a.columns) != list(b.columns) and not missing and not extra:
        out.append(Difference(name, "column order", f"{list(a.columns)} vs {list(b.columns)}"))
    if len(a) != len(b):
        out.append(Difference(name, "rows", f"{len(a)} expected, {len(b)} actual"))
        return out
    for column in [c for c in a.columns if c in b.columns]:
        bad, numeric = _compare_column(a[column], b[column], rtol, atol)
        if not bad.any():
            continue
        rows = f"{int(bad.sum())} of {len(a)} rows differ"
        if numeric:
            x = pd.to_numeric(a[column], errors="coerce").to_numpy(dtype=float)
            y = pd.to_numeric(b[column], errors="coerce").to_numpy(dtype=float)
            diff = np.where(bad, np.abs(x - y), -1.0)
            worst = int(np.argmax(diff))
            detail = (
                f"{rows}; largest {diff[worst]:.6g} at {_where(a, worst)}: "
                f"expected {float(x[worst])!r}, actual {float(y[worst])!r}"
            )
        else:
            first = int(np.argmax(bad))
            left, right = (_shown(_cell(t[column].iloc[first])) for t in (a, b))
            detail = f"{rows}; first at {_where(a, first)}: expected {left}, actual {right}"
        out.append(Difference(name, f"column {column}", detail))
    return out


def _metadata(path: Path) -> dict:
    """A Parquet file's ``haulcli.*`` metadata, each value as its JSON (the envelopes'
    grids and threshold, the per-second table's parameters); none for a CSV file."""
    if path.suffix != ".parquet":
        return {}
    try:
        raw = pq.read_schema(path).metadata or {}
    except Exception as exc:  # noqa: BLE001 - any unreadable file is one clear message
        raise HaulError(f"{path}: cannot be read: {exc}") from None
    found = {}
    for key, value in raw.items():
        name = key.decode("utf-8", "replace")
        if name.startswith("haulcli."):
            text = value.decode("utf-8", "replace")
            try:
                found[name.removeprefix("haulcli.")] = json.loads(text)
            except ValueError:
                found[name.removeprefix("haulcli.")] = text
    return found


#: Keys that name an item of a list in a summary (a cycle, a position, an event).
_ITEM_KEYS = ("cycle", "position", "start", "time")


def _item(value, columns: list | None) -> str:
    """What names one item of a list, for a difference inside it: ``cycle=2``."""
    if isinstance(value, list) and columns and len(value) == len(columns):
        value = dict(zip(columns, value, strict=True))
    if not isinstance(value, dict):
        return ""
    return ", ".join(f"{k}={value[k]}" for k in _ITEM_KEYS if value.get(k) is not None)


def _compare_json(a, b, rtol, atol, path, out, name, columns=None, item=""):
    """Differences of two JSON values into ``out``, each named by its key path. A list
    of rows beside a list of ``columns`` (a table in a summary) names each cell by its
    column, ``cycles.rows[1].payload_t``, and each difference inside a list's item says
    which item it is (``cycle=2``)."""
    note = f" ({item})" if item else ""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in a.keys() | b.keys():
            if key in PROVENANCE_KEYS:
                continue
            where = f"{path}.{key}" if path else key
            if key not in b:
                out.append(Difference(name, where, f"missing in actual{note}"))
            elif key not in a:
                out.append(Difference(name, where, f"not in expected{note}"))
            else:
                header = a.get("columns") if key == "rows" else None
                named = header if isinstance(header, list) and header == b.get("columns") else None
                _compare_json(a[key], b[key], rtol, atol, where, out, name, named, item)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(Difference(name, path, f"{len(a)} items expected, {len(b)} actual{note}"))
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            where, label = f"{path}[{i}]", _item(x, columns) or item
            if columns and isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
                cells = dict(zip(columns, x, strict=False)), dict(zip(columns, y, strict=False))
                if len(x) == len(columns):
                    _compare_json(*cells, rtol, atol, where, out, name, item=label)
                    continue
            _compare_json(x, y, rtol, atol, where, out, name, item=label)
    elif isinstance(a, int | float) and isinstance(b, int | float) and not isinstance(a, bool):
        if not math.isclose(a, b, rel_tol=rtol, abs_tol=atol):
            out.append(Difference(name, path, f"expected {_shown(a)}, actual {_shown(b)}{note}"))
    elif a != b:
        out.append(Difference(name, path, f"expected {_shown(a)}, actual {_shown(b)}{note}"))


def _cell(value):
    """A table's cell as :func:`_shown` takes it: a bool (numpy's too) as a bool, a
    missing one as None, text as text."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    return None if pd.isna(value) else str(_instant(value))


def _instant(value):
    """A time as the files write it (``2024-03-04T06:13:16Z``, not pandas's
    ``2024-03-04 06:13:16+00:00``); any other value as it is."""
    if isinstance(value, dt.datetime) and not pd.isna(value):
        return value.isoformat().replace("+00:00", "Z")
    return value


def _shown(value) -> str:
    """A value of a difference as the files write it: ``true``/``false``, ``null``, text
    in quotes, numbers with every digit (a difference may be in the last one)."""
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    return repr(value)


def compare_json(
    expected: Path, actual: Path, rtol: float, atol: float, name: str
) -> list[Difference]:
    """Differences between two summaries, key by key (provenance keys skipped)."""
    try:
        a, b = (json.loads(p.read_text(encoding="utf-8")) for p in (expected, actual))
    except (OSError, ValueError) as exc:
        raise HaulError(f"cannot read a summary: {exc}") from None
    out: list[Difference] = []
    _compare_json(a, b, rtol, atol, "", out, name)
    return sorted(out, key=lambda d: d.what)


def _outputs(folder: Path) -> dict[str, Path]:
    return {p.name: p for p in sorted(folder.iterdir()) if p.name.endswith(OUTPUT_SUFFIXES)}


def _cycles_beside(expected: Path, actual: Path) -> list[tuple[Path, Path, str]]:
    """Two summaries compared alone bring their logs' cycles (the summary holds no
    cycle's row): the ``<stem>.cycles.parquet`` beside both, else the ``.cycles.csv``;
    none where they are not both there."""
    suffix = LogOutputs.SUMMARY
    if not (expected.name.endswith(suffix) and actual.name.endswith(suffix)):
        return []
    for kind in (LogOutputs.CYCLES_PARQUET, LogOutputs.CYCLES):
        x, y = (p.with_name(p.name.removesuffix(suffix) + kind) for p in (expected, actual))
        if x.is_file() and y.is_file():
            return [(x, y, y.name)]
    return []


def compare(expected: Path, actual: Path, rtol: float = 1e-9, atol: float = 1e-12) -> Comparison:
    """Compare two outputs, or two folders of outputs file by file. Two summaries
    compared alone bring the cycles files beside them (:func:`_cycles_beside`), the
    cycles' rows being there and not in the summary.

    Raises
    ------
    UsageError
        A tolerance that is negative or not a number (``field`` names it).
    HaulError
        A path is missing (``field`` ``expected`` or ``actual``), or a file and a folder
        are compared.
    """
    for name, tolerance in (("rtol", rtol), ("atol", atol)):
        if not tolerance >= 0:  # NaN too
            raise UsageError(f"{name} {tolerance:g}: a tolerance, 0 or more", field=name)
    expected, actual = Path(expected), Path(actual)
    for name, p in (("expected", expected), ("actual", actual)):
        if not p.exists():
            raise HaulError(f"{p}: no such file or folder", field=name)
    result = Comparison()
    if expected.is_dir() != actual.is_dir():
        raise HaulError(f"{expected} and {actual}: compare two files or two folders")
    if expected.is_dir():
        a, b = _outputs(expected), _outputs(actual)
        if not a:
            raise HaulError(f"{expected}: no analyze outputs in this folder")
        pairs = [(a[n], b[n], n) for n in a if n in b]
        result.differences += [Difference(n, "file", "missing in actual") for n in a if n not in b]
        result.differences += [Difference(n, "file", "not in expected") for n in b if n not in a]
    else:
        pairs = [(expected, actual, actual.name), *_cycles_beside(expected, actual)]
    for x, y, name in pairs:
        result.compared.append(name)
        if name.endswith(".json"):
            result.differences += compare_json(x, y, rtol, atol, name)
        else:
            result.differences += compare_tables(x, y, rtol, atol, name)
    return result
