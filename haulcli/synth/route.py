"""Synthetic haul route: trucks driving a loop with GPS at 1 Hz, over planted road features
at known places (``haulcli sample --route``).

The route is a stadium-shaped loop (:data:`STRAIGHT_M` straights joined by half circles
of :data:`RADIUS_M`, about 3.9 km) centred near :data:`ORIGIN` in the oil sands. Each
haul cycle loads at the start of the bottom straight, drives loaded east and round the
east bend to the dump at the far end of the top straight's start, and returns empty
west and round the west bend. Placed on the way, at the arc lengths of
:data:`FEATURES`:

- a ramp on the loaded leg, climbed at :data:`RAMP_KMH`;
- a pothole every loaded pass hits: one second's jolt, the rear struts to 1.7 times
  their load and the front to 1.35;
- a rough stretch on the empty leg, its road fluctuation :data:`ROUGH_FACTOR` times the
  rest of the road's, until the grader fixes it (from the day ``grading_day`` on);
- a soft oil-sand patch on the east bend, where loaded trucks bog down and stand for
  :data:`BOG_S` seconds before they pull out.

The strut pressures are built as :mod:`haulcli.synth.cycles`'s payload-true cycles are (the
profile's empty truck plus the payload's weight, road fluctuation following each gas
spring's stiffness); the positions come from the loop's geometry, projected to latitude
and longitude with pyproj (an azimuthal equidistant grid about :data:`ORIGIN`), with
GPS noise. Every truck and day is one seeded generator: the same seed gives the same
logs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from haulcli.models import suspension
from haulcli.synth import cycles as synth

#: The loop's centre: latitude, longitude (the Athabasca oil sands). [°]
ORIGIN = (57.0, -111.5)
#: Length of each straight of the loop. [m]
STRAIGHT_M = 1000.0
#: Radius of the loop's bends. [m]
RADIUS_M = 300.0
#: The loop's length. [m]
LOOP_M = 2 * STRAIGHT_M + 2 * np.pi * RADIUS_M
#: Where the features lie, as arc length from the loading point (start, end). [m]
FEATURES = {
    "ramp": (200.0, 450.0),
    "pothole": (600.0, 600.0),
    "soft": (
        STRAIGHT_M + 0.5 * np.pi * RADIUS_M - 10.0,
        STRAIGHT_M + 0.5 * np.pi * RADIUS_M + 10.0,
    ),
    "rough": (LOOP_M / 2 + 300.0, LOOP_M / 2 + 700.0),
}
#: Loaded and empty cruising speeds; the ramp's loaded speed. [km/h]
LOADED_KMH, EMPTY_KMH, RAMP_KMH = 26.0, 40.0, 12.0
#: The rough stretch's road fluctuation against the rest of the road's, before grading.
ROUGH_FACTOR = 4.0
#: Seconds a loaded truck stands bogged in the soft patch.
BOG_S = 25
#: GPS noise, each axis. [m]
GPS_NOISE_M = 1.5


def loop_xy(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points of the loop at arc lengths ``s`` from the loading point, on a local grid
    (metres east and north of the loop's south-west straight end, centred later)."""
    s = np.mod(np.asarray(s, dtype=float), LOOP_M)
    a, r = STRAIGHT_M, RADIUS_M
    half = np.pi * r
    x, y = np.empty_like(s), np.empty_like(s)
    bottom = s < a
    east = (s >= a) & (s < a + half)
    top = (s >= a + half) & (s < 2 * a + half)
    west = s >= 2 * a + half
    x[bottom], y[bottom] = s[bottom], 0.0
    angle = (s[east] - a) / r - np.pi / 2
    x[east], y[east] = a + r * np.cos(angle), r + r * np.sin(angle)
    x[top], y[top] = a - (s[top] - a - half), 2 * r
    angle = (s[west] - 2 * a - half) / r + np.pi / 2
    x[west], y[west] = r * np.cos(angle), r + r * np.sin(angle)
    return x - a / 2, y - r


def to_latlon(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local metres about :data:`ORIGIN` to latitude and longitude (pyproj, azimuthal
    equidistant)."""
    from pyproj import Transformer

    lat0, lon0 = ORIGIN
    local = f"+proj=aeqd +lat_0={lat0} +lon_0={lon0} +datum=WGS84 +units=m"
    lon, lat = Transformer.from_crs(local, "EPSG:4326", always_xy=True).transform(x, y)
    return np.asarray(lat), np.asarray(lon)


def feature_centre(name: str) -> tuple[float, float]:
    """A feature's centre as latitude and longitude."""
    lo, hi = FEATURES[name]
    x, y = loop_xy(np.array([(lo + hi) / 2]))
    lat, lon = to_latlon(x, y)
    return float(lat[0]), float(lon[0])


def _leg(start: float, end: float, cruise: float, loaded: bool, rng) -> np.ndarray:
    """Arc length at each second of a drive from ``start`` to ``end``: accelerating from
    the stop, cruising (the ramp slower), braking to the stop; loaded, the bog."""
    grid = np.arange(start, end, 1.0)
    along = grid - start
    length = end - start
    v = np.full(len(grid), cruise * rng.uniform(0.92, 1.08))
    if loaded:
        lo, hi = FEATURES["ramp"]
        v[(grid >= lo) & (grid < hi)] = RAMP_KMH
    v = np.minimum(v, np.maximum(4.0, cruise * np.minimum(along, length - along) / 80.0))
    t = np.r_[0.0, np.cumsum(1.0 / (v[:-1] / 3.6))]
    if loaded:
        t = t + BOG_S * (grid >= np.mean(FEATURES["soft"]))
    seconds = np.arange(0.0, t[-1])
    return np.interp(seconds, t, grid)


def _cycle(rng, k: int, rough_factor: float) -> dict:
    """One haul cycle on the loop: arrays per second of arc length, pressures, speed,
    payload and the cycle counter's step."""
    spec = synth._spec(rng, synth.SCENARIOS["haul"], k)
    area, charge = synth._area(), spec["charge"]
    empty_f = synth._empty() * area
    total = empty_f.sum() + spec["payload"] * suspension.G
    loaded_f = synth.split(total, spec["front"], spec["left"])
    empty, loaded = empty_f / area, loaded_f / area
    onboard = spec["payload"] * (1 + rng.normal(0, 0.015))
    parts: list[tuple] = []
    wait = int(rng.integers(40, 90))
    parts.append((empty + synth._road(rng, wait, 60.0), np.zeros(wait), np.zeros(wait)))
    synth._passes(rng, empty, loaded, onboard, parts)
    standing = sum(len(p[1]) for p in parts)
    half = LOOP_M / 2
    loaded_s = _leg(0.0, half, LOADED_KMH, True, rng)
    dump = synth._dump(rng, int(rng.integers(30, 50)), empty, loaded, onboard)
    empty_s = _leg(half, LOOP_M, EMPTY_KMH, False, rng)
    where = np.r_[np.zeros(standing), loaded_s, np.full(len(dump[1]), half), empty_s]
    haul_v, back_v = _speed(rng, loaded_s), _speed(rng, empty_s)
    haul = _travel_block(rng, loaded_s, haul_v, loaded, charge, "loaded", 1.0)
    back = _travel_block(rng, empty_s, back_v, empty, charge, "empty", rough_factor)
    parts.append((haul, haul_v, np.full(len(loaded_s), onboard)))
    parts.append(dump)
    parts.append((back, back_v, np.zeros(len(empty_s))))
    pressure, speed, payload = (np.concatenate(x) for x in zip(*parts, strict=True))
    return {"s": where, "pressure": pressure, "speed": speed, "payload": payload,
            "loading_at": wait}  # fmt: skip


def _speed(rng, s: np.ndarray) -> np.ndarray:
    """The speed channel of a drive: the arc length's rate, with a little noise. [km/h]"""
    rate = np.gradient(s) * 3.6 if len(s) > 1 else np.zeros(len(s))
    return np.clip(rate + rng.normal(0, 0.3, len(s)), 0.0, None)


def _travel_block(rng, s, speed, level, charge, state: str, rough_factor: float) -> np.ndarray:
    """Strut pressures of a drive over arc lengths ``s`` at ``speed`` (km/h): the level
    plus road fluctuation, stronger on the rough stretch, and the pothole's jolt on the
    loaded leg. The fluctuation grows as the square root of the speed (a road whose
    unevenness falls as the wavenumber squared, ISO 8608's waviness 2), 1 at 20 km/h."""
    n = len(s)
    amplitude = synth._road_amplitude(level, charge, state)
    scale = np.sqrt(np.clip(speed, 1.0, None) / 20.0)
    lo, hi = FEATURES["rough"]
    scale[(s >= lo) & (s < hi)] *= rough_factor
    block = level + synth._rough_road(rng, n, amplitude) * scale[:, None]
    if state == "loaded" and n:
        at = int(np.argmin(np.abs(s - FEATURES["pothole"][0])))
        block[at] *= np.array([1.35, 1.35, 1.7, 1.7])
    return block


def route_frame(truck: int, day: int, hours: float, seed: int, grading_day: int | None):
    """One truck's day on the route as a wide frame: ReadTime, Cycle, the four pressures,
    Payload, Ground Speed, Latitude, Longitude."""
    import pandas as pd

    rng = np.random.default_rng([seed, truck, day])
    rough = 1.0 if grading_day is not None and day >= grading_day else ROUGH_FACTOR
    seconds = int(hours * 3600)
    cycles, total, k = [], 0, 0
    while total < seconds:
        cycles.append(_cycle(rng, k, rough))
        total += len(cycles[-1]["s"])
        k += 1
    cat = {
        key: np.concatenate([c[key] for c in cycles])[:seconds] for key in ("s", "speed", "payload")
    }
    pressure = np.vstack([c["pressure"] for c in cycles])[:seconds]
    counter = np.concatenate(
        [
            np.where(np.arange(len(c["s"])) >= c["loading_at"], i + 1, i)
            for i, c in enumerate(cycles)
        ]
    )[:seconds]
    x, y = loop_xy(cat["s"])
    x = x + rng.normal(0, GPS_NOISE_M, seconds)
    y = y + rng.normal(0, GPS_NOISE_M, seconds)
    lat, lon = to_latlon(x, y)
    start = pd.Timestamp(synth.START) + pd.Timedelta(days=day) + pd.Timedelta(minutes=7 * truck)
    frame = pd.DataFrame({"ReadTime": start + pd.to_timedelta(np.arange(seconds), unit="s"),
                          "Cycle": counter})  # fmt: skip
    for i, p in enumerate(synth.POSITIONS):
        frame[synth.VIMS_HEADERS[p]] = np.round(pressure[:, i], 1)
    frame["Payload"] = np.round(cat["payload"], 1)
    frame["Ground Speed"] = np.round(cat["speed"], 1)
    frame["Latitude"] = np.round(lat, 7)
    frame["Longitude"] = np.round(lon, 7)
    return frame


def write_route(
    folder: Path,
    trucks: int = 3,
    days: int = 4,
    hours: float = 2.0,
    seed: int = 0,
    grading_day: int | None = None,
    suffix: str = ".csv",
    dispatch: Dispatch | None = None,
) -> list[Path]:
    """Write ``trucks`` × ``days`` logs of the route into ``folder`` as
    ``day<d>/T<nn><suffix>`` (CSV or Parquet; a folder a day, so each log's name is its
    truck's); the grader fixes the rough stretch from ``grading_day`` on (0-based;
    default: half-way, ``days // 2``). With ``dispatch`` the logs have no GPS columns and
    their positions go to one dispatch export of every truck and day instead
    (:func:`write_dispatch`). Returns the paths of the logs."""
    folder = Path(folder)
    grading = days // 2 if grading_day is None else grading_day
    written, frames = [], []
    for day in range(days):
        (folder / f"day{day}").mkdir(parents=True, exist_ok=True)
        for truck in range(1, trucks + 1):
            path = folder / f"day{day}" / f"T{truck:02d}{suffix}"
            frame = route_frame(truck, day, hours, seed, grading)
            if dispatch is not None:
                frames.append((truck, frame))
                frame = frame.drop(columns=["Latitude", "Longitude"])
            synth._write_log(path, "wide", (), iter([frame]))
            written.append(path)
    if dispatch is not None:
        write_dispatch(dispatch, frames, seed)
    return written


#: The grid a dispatch export's x/y are on: a national (provincial) transverse Mercator
#: grid in metres, not UTM (NAD83 / Alberta 10-TM (Forest)).
DISPATCH_CRS = "EPSG:3400"
#: Rows a dispatch workbook's second sheet repeats from its first.
DISPATCH_DUPLICATES = 115


@dataclass(frozen=True)
class Dispatch:
    """A dispatch system's position export, as ``sample --route --dispatch`` writes it.

    ``path`` ends in ``.xlsx`` (a data sheet and a sheet of :data:`DISPATCH_DUPLICATES`
    duplicate rows), ``.csv`` or ``.parquet``; a fix every ``every_s`` seconds (give or
    take a few), on a clock ``clock_s`` seconds ahead of the logs' (the offset a user finds
    is ``-clock_s``), x/y on :data:`DISPATCH_CRS`, speed in cm/s under a bare ``Speed``
    header, every truck and day in one file, the rows shuffled."""

    path: Path
    every_s: float = 25.0
    clock_s: float = 180.0


def dispatch_frame(frames, dispatch: Dispatch, seed: int):
    """The export's rows (columns as a real dispatch export's: ``ID, Fecha, EquipmentId,
    Timestamp, PositionX, PositionY, PositionZ, Speed, Heading, Direction,
    FieldStatTypeCode``), shuffled, from each truck's route frames ``(truck, frame)``."""
    import pandas as pd
    from pyproj import Transformer

    rng = np.random.default_rng([seed, 31])
    to_grid = Transformer.from_crs("EPSG:4326", DISPATCH_CRS, always_xy=True)
    parts = []
    every = max(float(dispatch.every_s), 1.0)
    for truck, frame in frames:
        n = len(frame)
        jitter = max(int(round(every * 0.12)), 0)
        steps = every + rng.integers(-jitter, jitter + 1, n) if jitter else np.full(n, every)
        at = np.cumsum(np.r_[0, steps]).astype(np.int64)
        at = at[at < n]
        rows = frame.iloc[at]
        x, y = to_grid.transform(rows["Longitude"].to_numpy(), rows["Latitude"].to_numpy())
        time = pd.to_datetime(rows["ReadTime"]) + pd.Timedelta(seconds=dispatch.clock_s)
        time = time.dt.tz_localize(None)  # a dispatch clock: no zone written
        speed = rows["Ground Speed"].to_numpy() / 3.6 * 100.0
        heading = np.degrees(np.arctan2(np.gradient(x), np.gradient(y))) % 360
        parts.append(
            pd.DataFrame(
                {
                    "Fecha": time.dt.strftime("%Y-%m-%d").to_numpy(),
                    "EquipmentId": f"CAM-{truck:02d}",
                    "Timestamp": time.to_numpy(),
                    "PositionX": np.round(x, 2),
                    "PositionY": np.round(y, 2),
                    "PositionZ": np.round(350.0 + rng.normal(0, 0.5, len(rows)), 2),
                    "Speed": np.round(speed).astype(np.int64),
                    "Heading": np.round(heading, 1),
                    "Direction": np.where(rows["Payload"].to_numpy() > 50, "Loaded", "Empty"),
                    "FieldStatTypeCode": 1,
                }
            )
        )
    out = pd.concat(parts, ignore_index=True)
    out.insert(0, "ID", np.arange(1, len(out) + 1))
    return out.iloc[rng.permutation(len(out))].reset_index(drop=True)


def write_dispatch(dispatch: Dispatch, frames, seed: int = 0) -> Path:
    """Write the dispatch export of the route frames ``(truck, frame)`` (see
    :class:`Dispatch`); a workbook with xlsxwriter (its times typed date cells)."""
    from haulcli.io.writers import atomic_path

    path = Path(dispatch.path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = dispatch_frame(frames, dispatch, seed)
    suffix = path.suffix.lower()
    with atomic_path(path) as tmp:
        if suffix in (".parquet", ".pq"):
            rows.to_parquet(tmp, index=False)
        elif suffix == ".csv":
            rows.to_csv(tmp, index=False, date_format="%Y-%m-%d %H:%M:%S")
        else:
            _write_workbook(Path(tmp), rows, seed)
    return path


def _write_workbook(path: Path, rows, seed: int) -> None:
    import xlsxwriter

    rng = np.random.default_rng([seed, 115])
    repeated = rows.iloc[np.sort(rng.choice(len(rows), min(DISPATCH_DUPLICATES, len(rows)),
                                            replace=False))]  # fmt: skip
    book = xlsxwriter.Workbook(str(path), {"constant_memory": True})
    stamp = book.add_format({"num_format": "yyyy-mm-dd hh:mm:ss"})
    try:
        for name, frame in (("Data", rows), ("Duplicados", repeated)):
            sheet = book.add_worksheet(name)
            sheet.write_row(0, 0, list(frame.columns))
            columns = [frame[c].tolist() for c in frame.columns]
            times = frame.columns.get_loc("Timestamp")
            for i, values in enumerate(zip(*columns, strict=True)):
                for j, value in enumerate(values):
                    if j == times:
                        sheet.write_datetime(i + 1, j, value.to_pydatetime(), stamp)
                    else:
                        sheet.write(i + 1, j, value)
    finally:
        book.close()
