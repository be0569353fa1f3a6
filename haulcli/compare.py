"""Compare two analyze outputs (files or folders) within a tolerance, for golden tests.

Per-second tables (Parquet or CSV), event lists (CSV) and summaries (JSON) are compared
column by column: numbers within ``atol + rtol·|expected|`` (NaN equals NaN), everything
else exactly. The account says which columns differ, in how many rows, and the largest
difference and where it is.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from haulcli.contract import LogOutputs
from haulcli.errors import HaulError

#: The outputs compared: tables and summaries. The envelopes are what figures are drawn
#: from (binned copies of the per-second values), so they are not compared again.
OUTPUT_SUFFIXES = tuple(
    s
    for s in LogOutputs.SUFFIXES
    if s.endswith((".csv", ".parquet", ".json")) and s != ".envelopes.parquet"
)
#: Summary keys that say how an output was made, not what it holds; not compared.
PROVENANCE_KEYS = {"haulcli_version", "truck_source", "truck_hash", "file", "content_hash"}


@dataclass
class Difference:
    """One way two outputs differ."""

    file: str
    what: str
    detail: str


@dataclass
class Comparison:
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


def _as_numbers(series: pd.Series):
    """The column as floats if every value is a number or missing (blank or NaN), else
    None; NaN compares equal to NaN."""
    if pd.api.types.is_bool_dtype(series) or pd.api.types.is_datetime64_any_dtype(series):
        return None
    if pd.api.types.is_numeric_dtype(series):
        return series.to_numpy(dtype=float)
    text = series.astype(str).str.strip()
    missing = text.isin(_MISSING)
    values = pd.to_numeric(text.where(~missing), errors="coerce")
    if values.isna().sum() != missing.sum():
        return None
    return values.to_numpy(dtype=float)


def _where(frame: pd.DataFrame, row: int) -> str:
    keys = [c for c in ("time", "position", "start") if c in frame.columns]
    label = ", ".join(f"{k}={frame[k].iloc[row]}" for k in keys)
    return f"row {row + 1}" + (f" ({label})" if label else "")


def compare_tables(
    expected: Path, actual: Path, rtol: float, atol: float, name: str
) -> list[Difference]:
    """Differences between two tables, one per differing column (or shape)."""
    a, b = _read_table(expected), _read_table(actual)
    out = []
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
        x, y = _as_numbers(a[column]), _as_numbers(b[column])
        if x is not None and y is not None:
            both_nan = np.isnan(x) & np.isnan(y)
            with np.errstate(invalid="ignore"):
                diff = np.abs(x - y)
                bad = ~both_nan & ~(diff <= atol + rtol * np.abs(x))
            if bad.any():
                diff = np.where(both_nan, 0.0, np.nan_to_num(diff, nan=np.inf))
                worst = int(np.argmax(diff))
                out.append(
                    Difference(
                        name,
                        f"column {column}",
                        f"{int(bad.sum())} of {len(x)} rows differ; largest {diff[worst]:.6g} "
                        f"at {_where(a, worst)}: expected {float(x[worst])!r}, "
                        f"actual {float(y[worst])!r}",
                    )
                )
        else:
            left, right = a[column].astype(str).to_numpy(), b[column].astype(str).to_numpy()
            bad = left != right
            if bad.any():
                first = int(np.argmax(bad))
                out.append(
                    Difference(
                        name,
                        f"column {column}",
                        f"{int(bad.sum())} of {len(left)} rows differ; "
                        f"first at {_where(a, first)}: "
                        f"expected {left[first]!r}, actual {right[first]!r}",
                    )
                )
    return out


def _compare_json(a, b, rtol, atol, path, out, name):
    if isinstance(a, dict) and isinstance(b, dict):
        for key in a.keys() | b.keys():
            if key in PROVENANCE_KEYS:
                continue
            where = f"{path}.{key}" if path else key
            if key not in b:
                out.append(Difference(name, where, "missing in actual"))
            elif key not in a:
                out.append(Difference(name, where, "not in expected"))
            else:
                _compare_json(a[key], b[key], rtol, atol, where, out, name)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(Difference(name, path, f"{len(a)} items expected, {len(b)} actual"))
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _compare_json(x, y, rtol, atol, f"{path}[{i}]", out, name)
    elif isinstance(a, int | float) and isinstance(b, int | float) and not isinstance(a, bool):
        if not math.isclose(a, b, rel_tol=rtol, abs_tol=atol):
            out.append(Difference(name, path, f"expected {a!r}, actual {b!r}"))
    elif a != b:
        out.append(Difference(name, path, f"expected {a!r}, actual {b!r}"))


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


def compare(expected: Path, actual: Path, rtol: float = 1e-9, atol: float = 1e-12) -> Comparison:
    """Compare two outputs, or two folders of outputs file by file.

    Raises
    ------
    HaulError
        A path is missing, or a file and a folder are compared.
    """
    expected, actual = Path(expected), Path(actual)
    for p in (expected, actual):
        if not p.exists():
            raise HaulError(f"{p}: no such file or folder")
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
        pairs = [(expected, actual, actual.name)]
    for x, y, name in pairs:
        result.compared.append(name)
        if name.endswith(".json"):
            result.differences += compare_json(x, y, rtol, atol, name)
        else:
            result.differences += compare_tables(x, y, rtol, atol, name)
    return result
