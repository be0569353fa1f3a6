"""Synthetic CAT 797B haul cycles as 1 Hz strut-pressure logs (MODEL.md §7).

A cycle: the empty truck spotting and waiting at the shovel; 3–5 shovel passes, each a
step up in all four pressures with a spike as the bucket lands; loaded travel with
road-induced fluctuations of 0.5–3 Hz folded into the 1 Hz samples and the odd pothole
spike; the dump, a fast fall back to near empty; the empty return. The rear struts load
to 16–18 MPa with the left rear highest (the field truck was loaded to the left), the
front to about 12–13 MPa. Everything is drawn from one seeded generator, so the same
seed gives the same log.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from haulcli.io.writers import atomic_path

START = pd.Timestamp("2024-03-04T06:00:00Z")
POSITIONS = ("LF", "RF", "LR", "RR")
VIMS_HEADERS = {
    "LF": "Left Front Suspension Cylinder",
    "RF": "Right Front Suspension Cylinder",
    "LR": "Left Rear Suspension Cylinder",
    "RR": "Right Rear Suspension Cylinder",
}
#: Faults ``haulcli sample --fault`` can inject, each a kind ``haulcli check`` finds.
FAULTS = (
    "missing-sample",
    "non-positive",
    "implausible",
    "text-in-number",
    "duplicate-time",
    "time-backwards",
    "gap",
    "truncated-line",
)

# Pressures of the empty and the loaded truck, kPa (MODEL.md §7).
_EMPTY = np.array([3300.0, 3200.0, 2900.0, 2800.0])
_LOADED = np.array([12300.0, 11800.0, 17400.0, 16500.0])


@dataclass
class Cycle:
    """One haul cycle: per-second pressures, speed and payload."""

    pressure: np.ndarray  # (n, 4) kPa
    speed: np.ndarray  # km/h
    payload: np.ndarray  # t


def _road(rng, n, amplitude):
    """Road-induced fluctuation: 0.5–3 Hz components seen at 1 Hz, plus noise."""
    t = np.arange(n)
    signal = np.zeros((n, 4))
    for _ in range(4):
        freq = rng.uniform(0.5, 3.0)
        phase = rng.uniform(0, 2 * np.pi, 4)
        share = rng.uniform(0.2, 0.5)
        signal += share * np.sin(2 * np.pi * freq * t[:, None] + phase)
    signal += rng.normal(0, 0.25, (n, 4))
    return amplitude * signal


def _travel(rng, n, top_speed):
    """A speed profile that accelerates, cruises with variation and brakes."""
    ramp = max(int(n * 0.15), 1)
    shape = np.ones(n)
    shape[:ramp] = np.linspace(0.1, 1, ramp)
    shape[-ramp:] = np.linspace(1, 0.1, ramp)
    return np.clip(top_speed * shape + rng.normal(0, 1.0, n), 0.6, None)


def cycle(rng: np.random.Generator) -> Cycle:
    """One haul cycle of about 12–16 minutes."""
    wait, spot = int(rng.integers(40, 90)), int(rng.integers(10, 20))
    passes = int(rng.integers(3, 6))
    haul, dump, back = (
        int(rng.integers(240, 420)),
        int(rng.integers(30, 50)),
        int(rng.integers(200, 360)),
    )
    payload_t = rng.uniform(330, 380)
    bias = np.array([1.0, 0.98, 1.0, 0.95]) * rng.uniform(0.97, 1.03)
    loaded = _LOADED * bias
    parts, speeds, payloads = [], [], []

    def add(pressure, speed, payload):
        parts.append(pressure)
        speeds.append(speed)
        payloads.append(payload)

    # Waiting and spotting at the shovel, empty.
    n = wait + spot
    add(_EMPTY + _road(rng, n, 60.0), np.r_[np.zeros(wait), np.full(spot, 3.0)], np.zeros(n))
    # Loading: each pass a step up, with a spike as the bucket lands.
    level = _EMPTY.copy()
    for k in range(passes):
        n = int(rng.integers(22, 32))
        target = _EMPTY + (loaded - _EMPTY) * (k + 1) / passes
        block = np.repeat(target[None, :], n, axis=0) + _road(rng, n, 80.0)
        block[0] = level + (target - level) * 1.6
        block[1] = target + (target - level) * 0.3
        add(block, np.zeros(n), np.full(n, payload_t * (k + 1) / passes))
        level = target
    # Loaded haul with road fluctuations and a pothole or two.
    block = loaded + _road(rng, haul, 900.0)
    for _ in range(int(rng.integers(1, 3))):
        at = int(rng.integers(5, haul - 5))
        side = rng.integers(0, 2)
        # A rear strut near or past bottoming (S_a < 0.025 m above about 24.9 MPa).
        block[at, 2 + side] = rng.uniform(24000.0, 27500.0)
        block[at + 1, 2 + side] = rng.uniform(21000.0, 26000.0)
        block[at, side] *= rng.uniform(1.15, 1.3)
    add(block, _travel(rng, haul, rng.uniform(18, 30)), np.full(haul, payload_t))
    # Dump: standing, fast fall back to near empty.
    fall = np.linspace(1, 0, 6)[:, None]
    block = np.r_[
        loaded * fall[:3] + _EMPTY * (1 - fall[:3]), _EMPTY + (loaded - _EMPTY) * fall[3:]
    ]
    block = np.r_[
        np.repeat(loaded[None, :], 8, axis=0), block, np.repeat(_EMPTY[None, :], dump - 14, axis=0)
    ]
    block += _road(rng, dump, 60.0)
    pay = np.r_[np.full(8, payload_t), payload_t * np.linspace(1, 0, 6), np.zeros(dump - 14)]
    add(block, np.zeros(dump), pay)
    # Empty return.
    add(_EMPTY + _road(rng, back, 350.0), _travel(rng, back, rng.uniform(35, 48)), np.zeros(back))
    return Cycle(np.vstack(parts), np.concatenate(speeds), np.concatenate(payloads))


def frames(cycles: int, seed: int, seconds: int | None = None) -> Iterator[pd.DataFrame]:
    """Cycles as wide frames (time, cycle, LF..RR kPa, payload t, speed km/h).

    With ``seconds``, as many cycles as it takes to fill that many seconds, in frames of
    about a day each, so a log of any length is generated in bounded memory.
    """
    rng = np.random.default_rng(seed)
    done, number, elapsed = 0, 0, 0
    while (seconds is None and done < cycles) or (seconds is not None and elapsed < seconds):
        block = []
        while len(block) < 100 and (
            (seconds is None and done < cycles) or (seconds is not None and elapsed < seconds)
        ):
            block.append(cycle(rng))
            done += 1
            elapsed += len(block[-1].speed)
        pressure = np.vstack([c.pressure for c in block])
        lengths = [len(c.speed) for c in block]
        t = np.arange(len(pressure)) + (elapsed - len(pressure))
        frame = pd.DataFrame(
            {
                "ReadTime": START + pd.to_timedelta(t, unit="s"),
                "Cycle": np.repeat(np.arange(number + 1, number + 1 + len(block)), lengths),
            }
        )
        for i, p in enumerate(POSITIONS):
            frame[VIMS_HEADERS[p]] = np.round(pressure[:, i], 1)
        frame["Payload"] = np.round(np.concatenate([c.payload for c in block]), 1)
        frame["Ground Speed"] = np.round(np.concatenate([c.speed for c in block]), 1)
        number += len(block)
        if seconds is not None and elapsed > seconds:
            frame = frame.iloc[: len(frame) - (elapsed - seconds)]
        yield frame


def to_long(frame: pd.DataFrame) -> pd.DataFrame:
    """A wide frame as a VIMSpc-style long export: Timestamp, Name, Field, Value."""
    fields = {
        **{VIMS_HEADERS[p]: f"{VIMS_HEADERS[p]} Value kPa" for p in POSITIONS},
        "Payload": "Payload Value t",
        "Cycle": "Cycle Value",
        "Ground Speed": "Ground Speed Value km/h",
    }
    long = frame.melt(
        id_vars=["ReadTime"], value_vars=list(fields), var_name="Field", value_name="Value"
    )
    long["Field"] = long["Field"].map(fields)
    long = long.sort_values(["ReadTime", "Field"], kind="stable")
    long.insert(1, "Name", "797B-0412")
    return long.rename(columns={"ReadTime": "Timestamp"})


def inject(rows: list[list[str]], header: list[str], faults) -> list[list[str]]:
    """Put one of each fault in ``faults`` into CSV rows (strings), well apart."""
    rows = [list(r) for r in rows]
    col = {h: i for i, h in enumerate(header)}
    spots = iter(np.linspace(0.1, 0.9, len(FAULTS)) * len(rows))
    for fault in FAULTS:
        at = int(next(spots))
        if fault not in faults:
            continue
        lr, rf = col[VIMS_HEADERS["LR"]], col[VIMS_HEADERS["RF"]]
        if fault == "missing-sample":
            rows[at][lr] = ""
            rows[at + 1][rf] = "NaN"
        elif fault == "non-positive":
            rows[at][lr] = "0"
            rows[at + 2][col[VIMS_HEADERS["LF"]]] = "-120.5"
        elif fault == "implausible":
            rows[at][col[VIMS_HEADERS["RR"]]] = "99999"
        elif fault == "text-in-number":
            rows[at][lr] = "ERR"
        elif fault == "duplicate-time":
            rows.insert(at + 1, list(rows[at]))
        elif fault == "time-backwards":
            rows.insert(at + 1, list(rows[at - 10]))  # a stray earlier row
        elif fault == "gap":
            del rows[at : at + 30]
    if "truncated-line" in faults:
        rows[-1] = rows[-1][:3]
    return rows


def write(
    path: Path, cycles: int, seed: int, layout: str = "wide", faults=(), seconds: int | None = None
) -> int:
    """Write a sample log (CSV or Parquet by suffix); return its number of rows.

    Parquet is written frame by frame, so ``seconds`` may ask for a log of any length.
    Faults are injected into CSV logs only (they are text-level faults).
    """
    path = Path(path)
    parquet = path.suffix.lower() in (".parquet", ".pq")
    if parquet and faults:
        raise ValueError("faults are injected into CSV logs only")
    shape = to_long if layout == "long" else (lambda f: f)
    if parquet:
        rows = 0
        with atomic_path(path) as tmp:
            writer = None
            for frame in frames(cycles, seed, seconds):
                table = pa.Table.from_pandas(shape(frame), preserve_index=False)
                writer = writer or pq.ParquetWriter(tmp, table.schema)
                writer.write_table(table)
                rows += table.num_rows
            writer.close()
        return rows
    frame = shape(pd.concat(list(frames(cycles, seed, seconds)), ignore_index=True))
    with atomic_path(path) as tmp:
        header = list(frame.columns)
        text = frame.astype(object).where(frame.notna(), "")
        times = frame.iloc[:, 0].dt.strftime("%Y-%m-%dT%H:%M:%SZ")
        rows = [
            [t, *map(_cell, r[1:])]
            for t, r in zip(times, text.itertuples(index=False), strict=True)
        ]
        if faults:
            rows = inject(rows, header, set(faults))
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow(header)
            writer.writerows(rows[:-1])
            last = rows[-1] if rows else []
            if len(last) < len(header):
                fh.write(",".join(last))  # an export cut off mid-line
            else:
                writer.writerow(last)
    return len(frame)


def _cell(value) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:g}" if value.is_integer() else repr(value)
    return str(value)
