"""Synthetic CAT 797B haul cycles as 1 Hz strut-pressure logs (docs/model.md, haul cycles).

A cycle: the empty truck spotting and waiting at the shovel; 3–5 shovel passes, each a
step up in all four pressures with a spike as the bucket lands; loaded travel with
road-induced fluctuations of 0.5–3 Hz folded into the 1 Hz samples and the odd pothole
spike; the dump, a fast fall back to near empty; the empty return. Everything is drawn
from one seeded generator, so the same seed gives the same log.

Every scenario (:data:`SCENARIOS`) builds each cycle from a payload and a load placement
through the profile's strut areas: the empty truck stands at the profile's empty strut
pressures (its published empty weight less the unsprung masses), a load adds its weight
split by where it sits, so the struts carry exactly the payload that the log's Payload
channel reports (within that channel's noise), and the road's fluctuation follows each
gas spring's stiffness. What each cycle held (its truth) can be written beside the log.
``field`` is the thesis's field truck, its loads a little to the left (the field truck
was loaded to the left, its left rear strut the highest); the others: well-placed loads
about the nominal payload, off-centre loads, overloads for the 10/10/20 policy, a strut
losing gas charge cycle by cycle. Any scenario can leave out the ground-speed channel.
"""

from __future__ import annotations

import csv
import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from haulcli.contract import POSITIONS
from haulcli.io.writers import atomic_path
from haulcli.models import suspension
from haulcli.profiles import load_truck
from haulcli.synth.scenarios import FAULTS as FAULTS
from haulcli.synth.scenarios import SCENARIOS as SCENARIOS
from haulcli.synth.scenarios import Scenario as Scenario

if TYPE_CHECKING:  # pandas and pyarrow load when a log is written, not with the CLI
    import pandas as pd

#: When every sample log begins (UTC).
START = "2024-03-04T06:00:00Z"
VIMS_HEADERS = {
    "LF": "Left Front Suspension Cylinder",
    "RF": "Right Front Suspension Cylinder",
    "LR": "Left Rear Suspension Cylinder",
    "RR": "Right Rear Suspension Cylinder",
}

# The empty truck's strut pressures against the profile's, LF, RF, LR, RR: a little
# heavier on the left (the fuel tank's side).
_EMPTY_LEAN = np.array([1.01, 0.99, 1.01, 0.99])


@dataclass
class Cycle:
    """One haul cycle: per-second pressures, speed and payload."""

    pressure: np.ndarray  # (n, 4) kPa
    speed: np.ndarray  # km/h
    payload: np.ndarray  # t
    loading_at: int  # first pass, where the cycle counter steps
    truth: dict[str, Any]  # what the cycle held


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


# -- payload-true scenarios -------------------------------------------------------------


#: Columns of the truth file, one row per loading.
TRUTH_COLUMNS = (
    "cycle",
    "loading_start",
    "passes",
    "pass_seconds",
    "payload_t",
    "onboard_payload_t",
    "front_share",
    "left_share",
    "placement",
    "loading_s",
    "travel_loaded_s",
    *(f"charge_{p}" for p in POSITIONS),
)


@functools.cache
def _truck():
    """The CAT 797B profile the payload-true scenarios are built on (read on first use)."""
    return load_truck("cat-797b")


def _area() -> np.ndarray:
    """Cylinder areas LF, RF, LR, RR of the profile. [m²]"""
    return _truck().areas()


def _empty() -> np.ndarray:
    """Strut pressures LF, RF, LR, RR of the empty truck at rest. [kPa]"""
    return _EMPTY_LEAN * np.array([_truck().strut(p).empty_pressure_kpa for p in POSITIONS])


# Road-induced fluctuation, kPa, of a fully charged strut at an anchor pressure, kPa:
# the fluctuation follows the gas spring's stiffness γPA/S, S the gas column (below).
_ROAD_ANCHOR = {
    "loaded": (np.array([600.0, 600, 900, 900]), np.array([7500.0, 7500, 15000, 15000])),
    "empty": (np.array([300.0, 300, 300, 300]), np.array([5600.0, 5600, 5700, 5700])),
}
# Share of the rear strut force that a strut with no gas left moves across the diagonals.
_WARP = 0.1
_DIAGONAL = {"LF": "RR", "RR": "LF", "RF": "LR", "LR": "RF"}


def _rough_road(rng, n, amplitude):
    """Broadband road-induced fluctuation: many 0.5–3 Hz components seen at 1 Hz, each
    strut's own phases (its own wheel track), plus noise. [kPa] per unit ``amplitude``."""
    t = np.arange(n)
    freq = rng.uniform(0.5, 3.0, 32)
    phase = rng.uniform(0, 2 * np.pi, (32, 4))
    signal = np.sin(2 * np.pi * freq[None, :, None] * t[:, None, None] + phase[None]).sum(axis=1)
    signal = signal * 0.15 + rng.normal(0, 0.25, (n, 4))
    return amplitude * signal


def gas_column(pressure, charge) -> np.ndarray:
    """Gas column (available stroke) of each strut at ``pressure`` with a charge fraction.

    Parameters
    ----------
    pressure : ndarray
        Strut pressures LF, RF, LR, RR. [kPa]
    charge : ndarray
        Gas charge as a fraction of the profile's (1: as charged). [-]

    Returns
    -------
    ndarray
        ``c S_u (P_u/P)^(1/γ)``. [m]
    """
    out = []
    for i, p in enumerate(POSITIONS):
        s = _truck().strut(p)
        out.append(s.reference_stroke_m * (s.reference_pressure_kpa / pressure[i]) ** (1 / s.gamma))
    return np.asarray(charge) * np.array(out)


def _road_amplitude(pressure, charge, state: str) -> np.ndarray:
    """Per-strut road fluctuation scale: the anchor scaled by the stiffness ``P/S``. [kPa]"""
    amplitude, anchor = _ROAD_ANCHOR[state]
    stiff = pressure / gas_column(pressure, charge)
    return amplitude * stiff / (anchor / gas_column(anchor, np.ones(4)))


def _warp(forces, charge) -> np.ndarray:
    """The frame's warp from struts short of gas: each one's diagonal pair carries less. [kN]"""
    out = np.array(forces, dtype=float)
    rear = forces[2:].mean()
    for i, p in enumerate(POSITIONS):
        d = _WARP * (1 - charge[i]) * rear
        low = {i, POSITIONS.index(_DIAGONAL[p])}
        out += np.array([-d if j in low else d for j in range(4)])
    return out


def split(total, front, left) -> np.ndarray:
    """Strut forces LF, RF, LR, RR of a total with front and left shares. [kN]"""
    return total * np.array(
        [front * left, front * (1 - left), (1 - front) * left, (1 - front) * (1 - left)]
    )


def _spec(rng, scenario: Scenario, k: int) -> dict:
    """The k-th (0-based) cycle's payload, placement and charge."""
    target = _truck().target_payload_t
    payload = target * float(np.clip(rng.normal(0.97, 0.025), 0.88, 1.06))
    front = _truck().ideal_front_share + rng.normal(0, 0.006)
    left = _truck().ideal_left_share + scenario.lean_left + rng.normal(0, 0.006)
    placement = "ok"
    if scenario.overload and k % 5 in (2, 4):
        payload = target * rng.uniform(*((1.12, 1.17) if k % 5 == 2 else (1.21, 1.25)))
    if scenario.off_centre and k % 3 == 1:
        side = rng.choice((-1, 1))
        left += side * rng.uniform(0.07, 0.1)
        placement = "left" if side > 0 else "right"
    elif scenario.off_centre and k % 3 == 2:
        side = rng.choice((-1, 1))
        front += side * rng.uniform(0.07, 0.09)
        placement = "front" if side > 0 else "rear"
    charge = np.ones(4)
    if scenario.leak:
        charge[POSITIONS.index(scenario.leak)] = max(0.35, 1 - 0.07 * k)
    return {
        "payload": payload,
        "front": front,
        "left": left,
        "placement": placement,
        "charge": charge,
    }


def haul_cycle(rng: np.random.Generator, scenario: Scenario, k: int) -> Cycle:
    """The k-th payload-true haul cycle: wait, spot, passes, haul, dump, return.

    The loaded strut forces are the empty ones plus the payload's weight, split by the
    load's placement and moved across the diagonals by a strut short of gas; pressures
    are those forces over the profile's cylinder areas.
    """
    spec = _spec(rng, scenario, k)
    charge = spec["charge"]
    area = _area()
    empty_f = _warp(scenario.empty_factor * _empty() * area, charge)
    total = (scenario.empty_factor * _empty() * area).sum() + spec["payload"] * suspension.G
    loaded_f = _warp(split(total, spec["front"], spec["left"]), charge)
    empty, loaded = empty_f / area, loaded_f / area
    onboard = spec["payload"] * (1 + rng.normal(0, 0.015))
    wait, spot = int(rng.integers(40, 90)), int(rng.integers(10, 20))
    parts: list[tuple] = []
    n = wait + spot
    parts.append(
        (empty + _road(rng, n, 60.0), np.r_[np.zeros(wait), np.full(spot, 3.0)], np.zeros(n))
    )
    passes, seconds = _passes(rng, empty, loaded, onboard, parts)
    haul = int(rng.integers(240, 420))
    block = loaded + _rough_road(rng, haul, _road_amplitude(loaded, charge, "loaded"))
    for _ in range(int(rng.integers(1, 3))):
        at, side = int(rng.integers(5, haul - 5)), int(rng.integers(0, 2))
        block[at, 2 + side] *= rng.uniform(1.4, 1.6)
        block[at, side] *= rng.uniform(1.15, 1.3)
    parts.append((block, _travel(rng, haul, rng.uniform(18, 30)), np.full(haul, onboard)))
    parts.append(_dump(rng, int(rng.integers(30, 50)), empty, loaded, onboard))
    back = int(rng.integers(200, 360))
    parts.append(
        (
            empty + _rough_road(rng, back, _road_amplitude(empty, charge, "empty")),
            _travel(rng, back, rng.uniform(35, 48)),
            np.zeros(back),
        )
    )
    truth = {
        "passes": len(passes),
        "pass_offsets": [n + p for p in passes],
        "payload_t": round(float(spec["payload"]), 3),
        "onboard_payload_t": round(float(onboard), 3),
        "front_share": round(float(loaded_f[:2].sum() / loaded_f.sum()), 5),
        "left_share": round(float(loaded_f[[0, 2]].sum() / loaded_f.sum()), 5),
        "placement": spec["placement"],
        "loading_s": seconds,
        "travel_loaded_s": haul,
        **{f"charge_{p}": round(float(c), 3) for p, c in zip(POSITIONS, charge, strict=True)},
    }
    pressure, speed, payload = (np.concatenate(x) for x in zip(*parts, strict=True))
    return Cycle(pressure, speed, payload, loading_at=n, truth=truth)


def _passes(rng, empty, loaded, onboard, parts) -> tuple[list[int], int]:
    """Shovel passes into ``parts``: each a step up with a spike as the bucket lands.

    Returns the passes' offsets from the first and the seconds of loading.
    """
    count = int(rng.integers(3, 6))
    sizes = rng.uniform(0.8, 1.2, count)
    done = np.cumsum(sizes) / sizes.sum()
    level, offsets, elapsed = empty.copy(), [], 0
    for k in range(count):
        n = int(rng.integers(22, 32))
        target = empty + (loaded - empty) * done[k]
        block = np.repeat(target[None, :], n, axis=0) + _road(rng, n, 80.0)
        block[0] = level + (target - level) * 1.6
        block[1] = target + (target - level) * 0.3
        parts.append((block, np.zeros(n), np.full(n, onboard * done[k])))
        offsets.append(elapsed)
        level, elapsed = target, elapsed + n
    return offsets, elapsed


def _dump(rng, n, empty, loaded, onboard) -> tuple:
    """Standing at the dump: 8 s loaded, a 6 s fall to empty, the rest empty."""
    fall = np.linspace(1, 0, 6)[:, None]
    block = np.r_[
        np.repeat(loaded[None, :], 8, axis=0),
        empty + (loaded - empty) * fall,
        np.repeat(empty[None, :], n - 14, axis=0),
    ]
    block = block + _road(rng, n, 60.0)
    pay = np.r_[np.full(8, onboard), onboard * np.linspace(1, 0, 6), np.zeros(n - 14)]
    return block, np.zeros(n), pay


def _maker(scenario: str | Scenario):
    """The function making the k-th cycle of a scenario (a name of :data:`SCENARIOS`, or
    a :class:`Scenario`)."""
    if isinstance(scenario, Scenario):
        return lambda rng, k: haul_cycle(rng, scenario, k)
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}: expected {', '.join(SCENARIOS)}")
    spec = SCENARIOS[scenario]
    return lambda rng, k: haul_cycle(rng, spec, k)


def frames(
    cycles: int,
    seed: int,
    seconds: int | None = None,
    scenario: str | Scenario = "field",
    speed: bool = True,
    truth: list | None = None,
) -> Iterator[pd.DataFrame]:
    """Cycles as wide frames (time, cycle, LF..RR kPa, payload t, speed km/h).

    With ``seconds``, as many cycles as it takes to fill that many seconds, in frames of
    about a day each, so a log of any length is generated in bounded memory. ``scenario``
    is a name of :data:`SCENARIOS` or a :class:`Scenario`; without ``speed`` the
    ground-speed column is left out. ``truth``, a list, receives one dict per loading
    (columns :data:`TRUTH_COLUMNS`).
    The cycle counter steps at each cycle's first pass.
    """
    import pandas as pd

    rng = np.random.default_rng(seed)
    make = _maker(scenario)
    done, number, elapsed = 0, 0, 0
    while (seconds is None and done < cycles) or (seconds is not None and elapsed < seconds):
        block: list[Cycle] = []
        while len(block) < 100 and (
            (seconds is None and done < cycles) or (seconds is not None and elapsed < seconds)
        ):
            block.append(make(rng, done))
            done += 1
            elapsed += len(block[-1].speed)
        pressure = np.vstack([c.pressure for c in block])
        t = np.arange(len(pressure)) + (elapsed - len(pressure))
        frame = pd.DataFrame(
            {
                "ReadTime": pd.Timestamp(START) + pd.to_timedelta(t, unit="s"),
                "Cycle": _counter(block, number),
            }
        )
        for i, p in enumerate(POSITIONS):
            frame[VIMS_HEADERS[p]] = np.round(pressure[:, i], 1)
        frame["Payload"] = np.round(np.concatenate([c.payload for c in block]), 1)
        if speed:
            frame["Ground Speed"] = np.round(np.concatenate([c.speed for c in block]), 1)
        if truth is not None:
            truth += _truth_rows(block, number, int(t[0]), seconds)
        number += len(block)
        if seconds is not None and elapsed > seconds:
            frame = frame.iloc[: len(frame) - (elapsed - seconds)]
        yield frame


def _counter(block: list[Cycle], number: int) -> np.ndarray:
    """The cycle counter of a block of cycles, the first numbered ``number + 1``."""
    steps = [(np.arange(len(c.speed)) >= c.loading_at).astype(int) for c in block]
    return np.concatenate([number + k + s for k, s in enumerate(steps)])


def _truth_rows(block: list[Cycle], number: int, first: int, seconds: int | None) -> list[dict]:
    """One truth row per loading of a block of cycles starting at second ``first``."""
    rows, at = [], first
    for k, c in enumerate(block):
        info = dict(c.truth)
        begin, at = at, at + len(c.speed)
        start = begin + info["pass_offsets"][0]
        if seconds is not None and start >= seconds:
            break
        row = {"cycle": number + k + 1, "loading_start": _iso(start)}
        row |= {key: info[key] for key in TRUTH_COLUMNS if key in info}
        row["pass_seconds"] = ";".join(_iso(begin + o) for o in info["pass_offsets"])
        rows.append(row)
    return rows


def _iso(second: int) -> str:
    import pandas as pd

    return (pd.Timestamp(START) + pd.Timedelta(seconds=second)).strftime("%Y-%m-%dT%H:%M:%SZ")


def write_truth(path: Path, rows: list[dict]) -> None:
    """The truth rows as a CSV file (columns :data:`TRUTH_COLUMNS`), written atomically."""
    with atomic_path(Path(path)) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, TRUTH_COLUMNS, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(v) if v is not None else "" for k, v in row.items()})


def to_long(frame: pd.DataFrame) -> pd.DataFrame:
    """A wide frame as a VIMSpc-style long export: Timestamp, Name, Field, Value."""
    fields = {
        **{VIMS_HEADERS[p]: f"{VIMS_HEADERS[p]} Value kPa" for p in POSITIONS},
        "Payload": "Payload Value t",
        "Cycle": "Cycle Value",
        "Ground Speed": "Ground Speed Value km/h",
    }
    present = [f for f in fields if f in frame.columns]
    long = frame.melt(
        id_vars=["ReadTime"], value_vars=present, var_name="Field", value_name="Value"
    )
    long["Field"] = long["Field"].map(fields)
    long = long.sort_values(["ReadTime", "Field"], kind="stable")
    long.insert(1, "Name", "797B-0412")
    return long.rename(columns={"ReadTime": "Timestamp"})


#: The parameters a trend export (:func:`to_trend`) names, to the wide frame's columns.
TREND_PARAMETERS = {
    **{VIMS_HEADERS[p]: VIMS_HEADERS[p] for p in POSITIONS},
    "Payload": "Payload",
    "Ground Speed": "Ground Speed",
}
#: Columns of a trend export, in order.
TREND_COLUMNS = ("ReadTime", "Parameter", "Samples", "Min", "Max", "Mean", "Median")


def trend_time_format(interval: int) -> str:
    """How a trend export of ``interval`` seconds writes its times: day first, two-digit
    year, to the minute (``22/03/23 06:00``) where the interval is whole minutes."""
    return "%d/%m/%y %H:%M" if interval % 60 == 0 else "%d/%m/%y %H:%M:%S"


def to_trend(made: Iterator[pd.DataFrame], interval: int = 60) -> Iterator[pd.DataFrame]:
    """Wide frames as a VIMS trend export: per ``interval`` seconds and parameter, the
    row ``ReadTime, Parameter, Samples, Min, Max, Mean, Median`` of the samples in it.

    ``ReadTime`` is the interval's start, as text (:func:`trend_time_format`); intervals
    cut by a frame's end are completed with the next frame's seconds, and the log's last
    interval holds what is left (fewer samples).
    """
    import pandas as pd

    if interval < 1:
        raise ValueError("the interval is a whole number of seconds, >= 1")
    fmt = trend_time_format(interval)
    start = pd.Timestamp(START)
    carry = None
    for frame, last in _with_last(made):
        if carry is not None:
            frame = pd.concat([carry, frame], ignore_index=True)
        seconds = ((frame["ReadTime"] - start) / pd.Timedelta(seconds=1)).to_numpy()
        slot = (seconds // interval).astype(np.int64)
        if not last and len(slot):  # the last interval may go on in the next frame
            carry = frame[slot == slot[-1]]
            frame, slot = frame[slot != slot[-1]], slot[slot != slot[-1]]
        present = [c for c in TREND_PARAMETERS.values() if c in frame.columns]
        long = (
            frame[present]
            .assign(slot=slot)
            .melt(id_vars="slot", var_name="Parameter", value_name="value")
        )
        stats = long.groupby(["slot", "Parameter"], sort=False)["value"].agg(
            ["count", "min", "max", "mean", "median"]
        )
        stats = stats.reset_index()
        order = {c: i for i, c in enumerate(present)}
        stats = stats.sort_values(
            ["slot", "Parameter"], key=lambda c: c.map(order) if c.name == "Parameter" else c
        )
        times = start + pd.to_timedelta(stats["slot"].to_numpy() * interval, unit="s")
        yield pd.DataFrame(
            {
                "ReadTime": times.strftime(fmt),
                "Parameter": stats["Parameter"].map({v: k for k, v in TREND_PARAMETERS.items()}),
                "Samples": stats["count"].to_numpy(),
                "Min": stats["min"].round(1).to_numpy(),
                "Max": stats["max"].round(1).to_numpy(),
                "Mean": stats["mean"].round(3).to_numpy(),
                "Median": stats["median"].round(2).to_numpy(),
            }
        )


def _with_last(made):
    """Each item of ``made`` with whether it is the last."""
    previous = sentinel = object()
    for item in made:
        if previous is not sentinel:
            yield previous, False
        previous = item
    if previous is not sentinel:
        yield previous, True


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
    path: Path,
    cycles: int,
    seed: int,
    layout: str = "wide",
    faults=(),
    seconds: int | None = None,
    scenario: str | Scenario = "field",
    speed: bool = True,
    truth: Path | None = None,
    interval: int = 60,
) -> int:
    """Write a sample log (CSV, Parquet or an Excel workbook by suffix, see
    :func:`log_format`); return its number of rows.

    Parquet and workbooks are written frame by frame, so ``seconds`` may ask for a log
    of any length (a workbook's sheet up to Excel's :data:`XLSX_MAX_ROWS`). Faults are
    injected into CSV logs only (they are text-level faults). ``scenario`` and ``speed``
    are as in :func:`frames`; ``truth``, a path, receives what each cycle held. The
    ``trend`` layout summarises the seconds per ``interval`` (:func:`to_trend`).

    Raises
    ------
    UsageError
        A suffix it does not write (:data:`LOG_FORMATS`).
    HaulError
        A workbook with more rows than a sheet holds.
    """
    path = Path(path)
    log_format(path)
    rows_of_truth: list[dict] | None = [] if truth is not None else None
    made = frames(cycles, seed, seconds, scenario, speed, rows_of_truth)
    if layout == "trend":
        made = to_trend(made, interval)
    count = _write_log(path, layout, faults, made)
    if truth is not None:
        assert rows_of_truth is not None  # filled by frames() when truth is asked for
        write_truth(truth, rows_of_truth)
    return count


def _write_log(path: Path, layout: str, faults, made) -> int:
    """Write the frames ``made`` as a log at ``path``; return its number of rows."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    fmt = log_format(path)
    if fmt != "csv" and faults:
        raise ValueError("faults are injected into CSV logs only")
    if faults and layout != "wide":
        raise ValueError("faults are injected into wide logs only")
    shape = to_long if layout == "long" else (lambda f: f)
    if fmt == "xlsx":
        return _write_xlsx(path, (shape(frame) for frame in made))
    if fmt == "parquet":
        count = 0
        with atomic_path(path) as tmp:
            writer = None
            for frame in made:
                table = pa.Table.from_pandas(shape(frame), preserve_index=False)
                writer = writer or pq.ParquetWriter(tmp, table.schema)
                writer.write_table(table)
                count += table.num_rows
            if writer is None:  # no frame: a Parquet file needs a schema
                raise ValueError("no cycles to write")
            writer.close()
        return count
    frame = shape(pd.concat(list(made), ignore_index=True))
    with atomic_path(path) as tmp:
        header = list(frame.columns)
        text = frame.astype(object).where(frame.notna(), "")
        times = frame.iloc[:, 0]
        if pd.api.types.is_datetime64_any_dtype(times):
            times = times.dt.strftime("%Y-%m-%dT%H:%M:%SZ")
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


#: The log formats :func:`write` makes, by the file's suffix (any other is refused).
LOG_FORMATS = {
    ".csv": "csv",
    ".txt": "csv",
    "": "csv",
    ".parquet": "parquet",
    ".pq": "parquet",
    ".parq": "parquet",
    ".xlsx": "xlsx",
}
#: Rows an Excel sheet holds, its header included.
XLSX_MAX_ROWS = 1_048_576


def log_format(path) -> str:
    """``csv``, ``parquet`` or ``xlsx``: the format :func:`write` makes of ``path``.

    Raises
    ------
    UsageError
        A suffix it does not write: the message names those it does.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in LOG_FORMATS:
        from haulcli.errors import UsageError

        raise UsageError(
            f"out {path}: sample writes .csv, .parquet (.pq) or .xlsx logs, not {suffix}",
            field="out",
        )
    return LOG_FORMATS[suffix]


_XML = '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
_MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
_RELS = "http://schemas.openxmlformats.org/package/2006/relationships"
_DOC = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
_TYPE = "application/vnd.openxmlformats-officedocument.spreadsheetml"
#: The parts of a one-sheet workbook other than the sheet (Office Open XML, ECMA-376).
_XLSX_PARTS = {
    "[Content_Types].xml": _XML
    + '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.'
    'relationships+xml"/><Default Extension="xml" ContentType="application/xml"/>'
    f'<Override PartName="/xl/workbook.xml" ContentType="{_TYPE}.sheet.main+xml"/>'
    f'<Override PartName="/xl/worksheets/sheet1.xml" ContentType="{_TYPE}.worksheet+xml"/>'
    f'<Override PartName="/xl/styles.xml" ContentType="{_TYPE}.styles+xml"/></Types>',
    "_rels/.rels": _XML + f'<Relationships xmlns="{_RELS}"><Relationship Id="rId1" '
    f'Type="{_DOC}/officeDocument" Target="xl/workbook.xml"/></Relationships>',
    "xl/workbook.xml": _XML + f'<workbook xmlns="{_MAIN}" xmlns:r="{_DOC}"><sheets>'
    '<sheet name="log" sheetId="1" r:id="rId1"/></sheets></workbook>',
    "xl/_rels/workbook.xml.rels": _XML + f'<Relationships xmlns="{_RELS}">'
    f'<Relationship Id="rId1" Type="{_DOC}/worksheet" Target="worksheets/sheet1.xml"/>'
    f'<Relationship Id="rId2" Type="{_DOC}/styles" Target="styles.xml"/></Relationships>',
    "xl/styles.xml": _XML + f'<styleSheet xmlns="{_MAIN}">'
    '<fonts count="1"><font><sz val="11"/><name val="Calibri"/></font></fonts>'
    '<fills count="2"><fill><patternFill patternType="none"/></fill>'
    '<fill><patternFill patternType="gray125"/></fill></fills>'
    '<borders count="1"><border><left/><right/><top/><bottom/><diagonal/></border></borders>'
    '<cellStyleXfs count="1"><xf numFmtId="0" fontId="0" fillId="0" borderId="0"/>'
    '</cellStyleXfs><cellXfs count="1"><xf numFmtId="0" fontId="0" fillId="0" '
    'borderId="0" xfId="0"/></cellXfs><cellStyles count="1"><cellStyle name="Normal" '
    'xfId="0" builtinId="0"/></cellStyles></styleSheet>',
}


def _write_xlsx(path: Path, made) -> int:
    """Write the frames ``made`` as the one sheet ``log`` of an Excel workbook at
    ``path``, frame by frame; return its number of rows.

    Written with the standard library (a zip of Office Open XML parts, no spreadsheet
    library): times as the CSV writes them (ISO 8601 text, UTC), numbers as numbers,
    words as text, a missing value as an empty cell. The same frames give the same
    bytes (every part dated 1980-01-01).

    Raises
    ------
    HaulError
        More rows than an Excel sheet holds (:data:`XLSX_MAX_ROWS`).
    """
    import zipfile

    def part(name: str) -> zipfile.ZipInfo:
        info = zipfile.ZipInfo(name)  # dated 1980-01-01: the same bytes every run
        info.compress_type = zipfile.ZIP_DEFLATED
        return info

    rows = 0
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w") as book:
        for name, text in _XLSX_PARTS.items():
            book.writestr(part(name), text)
        with book.open(part("xl/worksheets/sheet1.xml"), "w", force_zip64=True) as sheet:
            sheet.write(f'{_XML}<worksheet xmlns="{_MAIN}"><sheetData>'.encode())
            letters = None
            for frame in made:
                if letters is None:
                    letters = [_column_letters(k) for k in range(frame.shape[1])]
                    sheet.write(_xlsx_row(1, letters, list(frame.columns)).encode())
                if rows + len(frame) + 1 > XLSX_MAX_ROWS:
                    from haulcli.errors import HaulError

                    raise HaulError(
                        f"{path}: an Excel sheet holds {XLSX_MAX_ROWS - 1:,} rows under its "
                        "header and this log has more: write it as .parquet or .csv, or "
                        "ask for fewer seconds (duration='SECONDS')",
                        field="duration",
                    )
                times = frame.iloc[:, 0]
                if str(times.dtype).startswith("datetime64"):
                    times = times.dt.strftime("%Y-%m-%dT%H:%M:%SZ")
                values = frame.astype(object).where(frame.notna(), None)
                lines = [
                    _xlsx_row(rows + k + 2, letters, [t, *r[1:]])
                    for k, (t, r) in enumerate(
                        zip(times, values.itertuples(index=False), strict=True)
                    )
                ]
                sheet.write("".join(lines).encode())
                rows += len(frame)
            sheet.write(b"</sheetData></worksheet>")
    return rows


def _column_letters(index: int) -> str:
    """Excel's name of the column at ``index`` (0: A, 25: Z, 26: AA)."""
    name = ""
    index += 1
    while index:
        index, rest = divmod(index - 1, 26)
        name = chr(65 + rest) + name
    return name


def _xlsx_row(number: int, letters: list[str], values) -> str:
    """One sheet row of cells: text inline, numbers as numbers, None left out."""
    from xml.sax.saxutils import escape

    cells = []
    for letter, value in zip(letters, values, strict=True):
        ref = f"{letter}{number}"
        if value is None or (isinstance(value, float) and math.isnan(value)):
            continue
        if isinstance(value, str):
            cells.append(f'<c r="{ref}" t="inlineStr"><is><t>{escape(value)}</t></is></c>')
        elif isinstance(value, bool | np.bool_):
            cells.append(f'<c r="{ref}" t="b"><v>{int(value)}</v></c>')
        else:
            cells.append(f'<c r="{ref}"><v>{_cell(float(value))}</v></c>')
    return f'<row r="{number}">{"".join(cells)}</row>'


def _cell(value) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:g}" if value.is_integer() else repr(value)
    return str(value)
