"""``<stem>.envelopes.parquet``: the envelopes of a log kept beside its other outputs, so
its figures and reports can be drawn again without the log.

One long table, a row per time bin, window second or histogram cell and position, with
the description (bin width, grids, windows, channels) as JSON in the schema's key-value
metadata under :data:`METADATA_KEY`; see docs/outputs.md.
"""

from __future__ import annotations

import json

import numpy as np

from haulcli.contract import time_type
from haulcli.errors import HaulError
from haulcli.pipeline.envelopes import WINDOW_HALF_S, EnvelopeData, Grid, Window
from haulcli.profiles import POSITIONS

#: Version of the envelopes file's layout.
FORMAT_VERSION = 1
#: Parquet key-value metadata key holding the description of the file.
METADATA_KEY = b"haulcli.envelopes"
#: The statistics of each channel in a bin.
KINDS = ("min", "mean", "max")


def _stats(channels, values: dict, i, k) -> dict:
    """The stat columns of rows ``i`` and positions ``k`` of per-channel ``values``."""
    return {f"{c}_{kind}": values[c][kind][i, k] for c in channels for kind in KINDS}


def _parts(data: EnvelopeData) -> list[tuple]:
    """The sections of the table, each (section, window, position index, seconds, width,
    samples, bottoming, stat columns)."""
    i, k = np.nonzero(data.samples)
    width = np.full(len(i), float(data.width_s))
    parts = [
        (
            "envelope",
            None,
            k,
            data.start[i],
            width,
            data.samples[i, k],
            data.bottoming[i, k],
            _stats(data.channels, data.stats, i, k),
        )
    ]
    for w in data.windows.values():
        i, k = np.nonzero(np.isfinite(w.values["pressure_kpa"]))
        bottoming = (w.values["stroke_m"][i, k] < data.threshold_m).astype(np.int64)
        same = {c: dict.fromkeys(KINDS, w.values[c]) for c in data.channels}
        ones = np.ones(len(i), dtype=np.int64)
        parts.append(
            ("window", w.name, k, w.seconds[i], ones.astype(float), ones, bottoming,
             _stats(data.channels, same, i, k))
        )  # fmt: skip
    for index, p in enumerate(POSITIONS):
        grid, counts = data.grids[p], data.histograms[p]
        se, de = grid.stroke_edges, grid.deflection_edges
        i, j = np.nonzero(counts)
        bounds = {
            "stroke_m_min": se[i],
            "stroke_m_max": se[i + 1],
            "tire_deflection_m_min": de[j],
            "tire_deflection_m_max": de[j + 1],
        }
        n, nan = len(i), np.full(len(i), np.nan)
        parts.append(
            ("histogram", None, np.full(n, index), nan, nan, counts[i, j],
             np.zeros(n, dtype=np.int64), bounds)
        )  # fmt: skip
    return parts


def _description(data: EnvelopeData) -> dict:
    """What the schema metadata says of the envelopes."""
    return {
        "format_version": FORMAT_VERSION,
        "time_kind": data.time_kind,
        "width_s": data.width_s,
        "first": data.first,
        "last": data.last,
        "oilsand": data.oilsand,
        "channels": list(data.channels),
        "bottoming_threshold_m": data.threshold_m,
        "grids": {
            p: {
                "stroke_max_m": g.stroke_max_m,
                "deflection_max_m": g.deflection_max_m,
                "cells": g.cells,
            }
            for p, g in data.grids.items()
        },
        "windows": {
            name: {
                "channel": w.channel,
                "position": w.position,
                "at": w.at,
                "value": w.value,
                "half_s": WINDOW_HALF_S,
            }
            for name, w in data.windows.items()
        },
        "meta": data.meta,
    }


def table(data: EnvelopeData):
    """The envelopes as one Arrow table (long: a row per bin, window second or histogram
    cell and position) with a description in its schema metadata; see docs/outputs.md."""
    import pyarrow as pa

    parts = _parts(data)
    sizes = [len(part[2]) for part in parts]

    def joined(column):
        return np.concatenate([np.asarray(part[column]) for part in parts])

    seconds = joined(3).astype(float)
    missing = np.isnan(seconds)
    if data.time_kind == "timestamp":
        ms = np.rint(np.where(missing, 0.0, seconds) * 1000).astype(np.int64)
        time = pa.array(ms, time_type(), mask=missing)
    else:
        time = pa.array(seconds, pa.float64(), mask=missing)
    stats = {
        key: np.concatenate(
            [
                np.asarray(part[7].get(key, np.full(n, np.nan)), dtype=float)
                for part, n in zip(parts, sizes, strict=True)
            ]
        )
        for key in (f"{c}_{kind}" for c in data.channels for kind in KINDS)
    }
    columns = {
        "section": pa.array(np.repeat([part[0] for part in parts], sizes), pa.string()),
        "window": pa.array(
            [part[1] for part, n in zip(parts, sizes, strict=True) for _ in range(n)], pa.string()
        ),
        "position": pa.array(np.array(POSITIONS)[joined(2).astype(np.int64)], pa.string()),
        "time": time,
        "seconds": pa.array(seconds, pa.float64(), mask=missing),
        "width_s": pa.array(joined(4).astype(float), pa.float64()),
        "samples": pa.array(joined(5).astype(np.int64), pa.int64()),
        "bottoming_s": pa.array(joined(6).astype(np.int64), pa.int64()),
        **{key: pa.array(values, pa.float64()) for key, values in stats.items()},
    }
    schema = pa.schema([(key, array.type) for key, array in columns.items()]).with_metadata(
        {METADATA_KEY: json.dumps(_description(data), sort_keys=True)}
    )
    return pa.Table.from_arrays(list(columns.values()), schema=schema)


def write(data: EnvelopeData, path) -> None:
    """Write the envelopes as Parquet at ``path`` (a temporary of the output set)."""
    import pyarrow.parquet as pq

    pq.write_table(table(data), path, compression="zstd")


def read(path) -> EnvelopeData:
    """Read envelopes written by :func:`write`."""
    import pyarrow.parquet as pq

    try:
        arrow = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise HaulError(f"{path}: not an envelopes file ({exc})") from None
    raw = (arrow.schema.metadata or {}).get(METADATA_KEY)
    if raw is None:
        raise HaulError(f"{path}: not an envelopes file (no haulcli.envelopes metadata)")
    info = json.loads(raw)
    if info.get("format_version") != FORMAT_VERSION:
        raise HaulError(
            f"{path}: envelopes format {info.get('format_version')}, this haulcli reads "
            f"{FORMAT_VERSION}: run analyze again"
        )
    channels = tuple(info["channels"])
    columns = {
        name: arrow.column(name).to_numpy(zero_copy_only=False)
        for name in arrow.column_names
        if name != "time"
    }
    columns["position"] = np.array([POSITIONS.index(p) for p in columns["position"]], np.int64)
    start, samples, bottoming, stats = _read_bins(columns, channels)
    grids = {
        p: Grid(g["stroke_max_m"], g["deflection_max_m"], g["cells"])
        for p, g in info["grids"].items()
    }
    return EnvelopeData(
        time_kind=info["time_kind"],
        width_s=int(info["width_s"]),
        first=float(info["first"]),
        last=float(info["last"]),
        oilsand=bool(info["oilsand"]),
        channels=channels,
        threshold_m=float(info["bottoming_threshold_m"]),
        start=start,
        stats=stats,
        samples=samples,
        bottoming=bottoming,
        grids=grids,
        histograms=_read_histograms(columns, grids),
        windows=_read_windows(columns, channels, info["windows"]),
        meta=info.get("meta", {}),
    )


def _read_bins(columns: dict, channels: tuple) -> tuple:
    """The bins' start times, samples, bottoming seconds and stats (bins × positions)."""
    rows = np.flatnonzero(columns["section"] == "envelope")
    position = columns["position"][rows]
    start = np.unique(columns["seconds"][rows])
    at = np.searchsorted(start, columns["seconds"][rows])
    shape = (len(start), len(POSITIONS))
    samples, bottoming = np.zeros(shape, np.int64), np.zeros(shape, np.int64)
    samples[at, position] = columns["samples"][rows]
    bottoming[at, position] = columns["bottoming_s"][rows]
    stats: dict[str, dict[str, np.ndarray]] = {}
    for c in channels:
        stats[c] = {}
        for kind in KINDS:
            grid = np.full(shape, np.nan)
            grid[at, position] = columns[f"{c}_{kind}"][rows]
            stats[c][kind] = grid
    return start, samples, bottoming, stats


def _read_windows(columns: dict, channels: tuple, described: dict) -> dict:
    """The windows around the worst seconds, as the description names them."""
    windows = {}
    for name, w in described.items():
        rows = np.flatnonzero((columns["section"] == "window") & (columns["window"] == name))
        seconds = np.unique(columns["seconds"][rows])
        at = np.searchsorted(seconds, columns["seconds"][rows])
        values = {}
        for c in channels:
            grid = np.full((len(seconds), len(POSITIONS)), np.nan)
            grid[at, columns["position"][rows]] = columns[f"{c}_mean"][rows]
            values[c] = grid
        windows[name] = Window(
            name, w["channel"], w["position"], w["at"], w["value"], seconds, values
        )
    return windows


def _read_histograms(columns: dict, grids: dict) -> dict:
    """Each position's stroke × deflection counts."""
    histograms = {}
    for k, p in enumerate(POSITIONS):
        grid = grids[p]
        rows = np.flatnonzero((columns["section"] == "histogram") & (columns["position"] == k))
        counts = np.zeros((grid.cells, grid.cells), dtype=np.int64)
        i = np.rint(columns["stroke_m_min"][rows] / grid.stroke_max_m * grid.cells).astype(int)
        j = np.rint(
            columns["tire_deflection_m_min"][rows] / grid.deflection_max_m * grid.cells
        ).astype(int)
        counts[i, j] = columns["samples"][rows]
        histograms[p] = counts
    return histograms
