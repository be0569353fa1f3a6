"""The fleet's road: every log's ``<stem>.road.parquet`` added up by segment, ranked, and
written as ``road.parquet``, ``road.geojson`` and ``road.csv`` in ``<out>/fleet/``.

``road.parquet`` keeps a row per segment, direction, leg and day (so a segment's trend
before and after grading shows), over every pass of every truck: the logs' sums added,
their maxima taken, ``trucks`` and ``logs`` counted. The segments' *places* add those
rows up over direction, leg and day; each place gets a priority (:func:`priority`) and a
rank. ``road.csv`` holds the :data:`TOP_SEGMENTS` first places with their centre's
coordinates; ``road.geojson`` every place as a square polygon (RFC 7946: longitude and
latitude, WGS 84) with every figure, for QGIS and web maps. A grid that is not a known
CRS (local x/y without ``--crs``) has no GeoJSON.

The logs must share one grid and one segment size for their cells to be the same
places: the tables of another grid are left out and named (``skipped``).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from haulcli.contract import FLEET_FOLDER, FleetOutputs, LogOutputs, spreadsheet_value
from haulcli.io.writers import OutputSet
from haulcli.pipeline.road import ROAD_MAXIMA, ROAD_SUMS, derive

#: Places ``road.csv`` lists.
TOP_SEGMENTS = 50
#: Fewer passes than this and a place is not ranked (a GPS stray, a one-off detour).
MIN_PASSES = 3
#: Rut depth accumulated per day that weighs as much in the priority as a segment twice
#: as rough as the median one. [m/day]
RUT_SCALE_M_PER_DAY = 0.05
#: Bottoming seconds per pass that weigh as much as one jolt per pass.
BOTTOMING_WEIGHT = 5.0
#: A ranked segment whose centre lies within this many segment lengths of a higher-ranked
#: one (a neighbouring cell or the one past it: a road crosses cells diagonally) ... [-]
STRETCH_REACH = 2.5
#: ... and whose priority is at least this share of the first of that one's stretch, is
#: part of the same stretch of road: one place for the grader, not one per segment. [-]
STRETCH_SHARE = 0.5
#: Columns of a place (``road.csv``, the GeoJSON's properties), in order.
PLACE_COLUMNS = (
    "rank",
    "stretch_segments",
    "segment",
    "road",
    "x_m",
    "y_m",
    "lon",
    "lat",
    "distance_m",
    "priority",
    "trucks",
    "logs",
    "days",
    "passes",
    "moving_s",
    "mean_speed_kmh",
    "roughness_index",
    "jolts_per_pass",
    "bottoming_per_pass",
    "peak_rack_kn",
    "peak_pitch_kn",
    "max_g_level",
    "rut_depth_m",
    "ground_strain_permanent",
    "strut_damage_per_km",
    "frame_damage_per_km",
)


def priority(places):
    """Where to send the grader first: the documented priority of each place.

    ``traffic × (max(R / R̃ − 1, 0) + J + w_b B + D / D₀)``, with ``R`` the place's
    roughness index and ``R̃`` the median over the ranked places (a place twice as rough
    as the typical one scores 1), ``J`` jolts per pass (a pothole every truck hits scores
    about 1 or 2), ``B`` bottoming seconds per pass weighted by :data:`BOTTOMING_WEIGHT`
    (a strut on its stops is what costs the truck most), ``D`` the rut depth accumulated
    per day over :data:`RUT_SCALE_M_PER_DAY` (oil sand), and ``traffic`` the square root
    of the place's passes over the median place's (a defect many trucks cross costs more,
    but a busy smooth road is no priority). Places with fewer than :data:`MIN_PASSES`
    passes get no priority (NaN).
    """
    ranked = places["passes"] >= MIN_PASSES
    rough = places["roughness_index"].where(ranked)
    typical = float(np.nanmedian(rough)) if rough.notna().any() else np.nan
    passes = places["passes"].where(ranked)
    busy = float(np.nanmedian(passes)) if passes.notna().any() else np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        excess = (rough / typical - 1.0).clip(lower=0).fillna(0.0)
        jolts = places["jolts_per_pass"].fillna(0.0)
        bottoming = BOTTOMING_WEIGHT * places["bottoming_per_pass"].fillna(0.0)
        days = places["days"].where(places["days"] > 0)
        rut = (places["rut_depth_m"] / days / RUT_SCALE_M_PER_DAY).fillna(0.0)
        traffic = np.sqrt(passes / busy)
    return (traffic * (excess + jolts + bottoming + rut)).where(ranked)


def read_tables(tables: list[tuple[Path, str]]):
    """The logs' road tables (path, truck id) as one DataFrame with ``truck_id`` and
    ``log``, those of the most common grid and segment size; and what was left out.

    Returns
    -------
    (rows, grid, skipped)
        ``grid`` has ``crs`` (None: local), ``segment_m`` and ``location``; ``skipped``
        lists ``(path, reason)``.
    """
    import pandas as pd
    import pyarrow.parquet as pq

    read, grids, skipped = [], [], []
    for path, truck_id in tables:
        try:
            table = pq.read_table(path)
        except (OSError, ValueError) as exc:
            skipped.append((path, f"unreadable ({exc})"))
            continue
        meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
        grid = (
            meta.get("haulcli.crs") or None,
            float(meta.get("haulcli.segment_m", "nan")),
            meta.get("haulcli.location", "geo"),
        )
        frame = table.to_pandas()
        for column in ROAD_SUMS:  # an earlier haulcli's table: without the fatigue sums
            if column not in frame:
                frame[column] = np.nan
        frame["truck_id"] = truck_id
        frame["log"] = LogOutputs.beside(path, LogOutputs.ROAD).stem
        read.append((grid, frame, path))
        grids.append(grid)
    if not read:
        return pd.DataFrame(), None, skipped
    common = Counter(grids).most_common(1)[0][0]
    frames = []
    for grid, frame, path in read:
        if grid != common:
            crs, size, kind = grid
            skipped.append((path, f"another grid ({crs or 'local'}, {size:g} m, {kind})"))
        else:
            frames.append(frame)
    rows = pd.concat(frames, ignore_index=True)
    crs, size, kind = common
    return rows, {"crs": crs, "segment_m": size, "location": kind}, skipped


def fleet_rows(rows):
    """The logs' rows added up by segment, direction, leg and day: ``road.parquet``."""
    keys = ["segment", "heading", "leg", "day"]
    place = [c for c in ("x_m", "y_m", "distance_m") if c in rows]
    frame = rows.copy()
    frame["day"] = frame["day"].fillna("")
    grouped = frame.groupby(keys, sort=True, dropna=False)
    out = grouped[place].first()
    out[list(ROAD_SUMS)] = grouped[list(ROAD_SUMS)].sum(min_count=1)
    out[list(ROAD_MAXIMA)] = grouped[list(ROAD_MAXIMA)].max()
    out["trucks"] = grouped["truck_id"].nunique()
    out["logs"] = grouped["log"].nunique()
    out = out.reset_index()
    out["day"] = out["day"].replace("", None)
    return derive(out)


def stretches(places, segment_m: float) -> np.ndarray:
    """Each ranked place's stretch: the index of the first (highest-priority) place of the
    stretch of road it belongs to, -1 for a place without a priority. ``places`` sorted by
    priority, highest first (NaN last). A place joins the stretch of a higher-ranked
    neighbour (centres within :data:`STRETCH_REACH` segment lengths) whose first place's
    priority is at most 1 / :data:`STRETCH_SHARE` times its own; else it starts one. A
    300 m rough stretch is then one place of twelve segments, and the pothole beside it
    the next place, not the thirteenth. One step per ranked place, not per second."""
    from scipy.spatial import cKDTree

    priority = places["priority"].to_numpy(dtype=float)
    ranked = int(np.isfinite(priority).sum())
    head = np.full(len(places), -1, dtype=np.int64)
    if ranked == 0:
        return head
    if "x_m" in places and places["x_m"].iloc[:ranked].notna().all():
        xy = places[["x_m", "y_m"]].to_numpy(dtype=float)[:ranked]
    else:  # the road as distance along the cycle
        distance = places["distance_m"].to_numpy(dtype=float)[:ranked]
        xy = np.column_stack([np.nan_to_num(distance, nan=-1e12), np.zeros(ranked)])
    neighbours = cKDTree(xy).query_ball_point(xy, r=STRETCH_REACH * segment_m)
    for i in range(ranked):
        joined = [head[j] for j in neighbours[i] if j < i]
        joined = [h for h in joined if priority[i] >= STRETCH_SHARE * priority[h]]
        head[i] = min(joined) if joined else i
    return head


def places_of(rows, grid: dict, roads=None):
    """Each place (segment) over every direction, leg and day, its priority and rank;
    ``rows`` the logs' rows (:func:`read_tables`) or the fleet's (``road.parquet``, its
    ``road`` names kept); with ``roads`` (:class:`haulcli.io.roads.Roads`) each place's
    ``road``: the road and chainage its centre is on (blank off every road). A stretch of
    neighbouring segments is one place (:func:`stretches`): its first segment has the
    place's ``rank`` and ``stretch_segments``, the others neither."""
    import pandas as pd

    keys = ["segment"]
    place = [c for c in ("x_m", "y_m", "distance_m", "road") if c in rows]
    grouped = rows.groupby(keys, sort=True)
    out = grouped[place].first()
    out[list(ROAD_SUMS)] = grouped[list(ROAD_SUMS)].sum(min_count=1)
    out[list(ROAD_MAXIMA)] = grouped[list(ROAD_MAXIMA)].max()
    if "truck_id" in rows:
        out["trucks"] = grouped["truck_id"].nunique()
        out["logs"] = grouped["log"].nunique()
    else:  # the fleet's rows by day: at least the most of any day
        out["trucks"] = grouped["trucks"].max()
        out["logs"] = grouped["logs"].max()
    out["days"] = grouped["day"].nunique()
    out.loc[out["days"] == 0, "days"] = 1  # logs in seconds: one stretch of time
    out = derive(out.reset_index())
    out["priority"] = priority(out)
    order = out.sort_values(["priority", "segment"], ascending=[False, True], na_position="last")
    out = order.reset_index(drop=True)
    head = stretches(out, float(grid.get("segment_m") or 25.0))
    first = head == np.arange(len(out))
    out["rank"] = np.where(first, np.cumsum(first), np.nan)
    out["rank"] = out["rank"].astype("Int64")
    members = np.bincount(head[head >= 0], minlength=len(out)) if len(out) else np.zeros(0)
    out["stretch_segments"] = pd.array(np.where(first, members, 0), dtype="Int64")
    out.loc[~first, "stretch_segments"] = pd.NA
    lon = lat = np.full(len(out), np.nan)
    if grid.get("crs") and "x_m" in out:
        from pyproj import Transformer

        back = Transformer.from_crs(grid["crs"], "EPSG:4326", always_xy=True)
        lon, lat = back.transform(out["x_m"].to_numpy(), out["y_m"].to_numpy())
    out["lon"], out["lat"] = np.round(lon, 7), np.round(lat, 7)
    if roads is not None and "x_m" in out and len(out):
        out["road"] = roads.labels(out["x_m"].to_numpy(), out["y_m"].to_numpy(), grid["segment_m"])
    out["road"] = out["road"].astype(object).where(out["road"].notna(), "") if "road" in out else ""
    for column in PLACE_COLUMNS:
        if column not in out:
            out[column] = np.nan
    return out[list(PLACE_COLUMNS)]


def geojson(places, grid: dict) -> dict:
    """The places as a GeoJSON FeatureCollection of their cells' squares (longitude,
    latitude on WGS 84, RFC 7946), every figure in its properties."""
    from pyproj import Transformer

    back = Transformer.from_crs(grid["crs"], "EPSG:4326", always_xy=True)
    half = grid["segment_m"] / 2
    x, y = places["x_m"].to_numpy(), places["y_m"].to_numpy()
    corners = [(-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)]
    ring_x = np.stack([x + dx * half for dx, _ in corners], axis=1)
    ring_y = np.stack([y + dy * half for _, dy in corners], axis=1)
    lon, lat = back.transform(ring_x.ravel(), ring_y.ravel())
    lon, lat = np.round(lon, 7).reshape(ring_x.shape), np.round(lat, 7).reshape(ring_x.shape)
    records = json.loads(places.to_json(orient="records"))
    features = []
    for i, properties in enumerate(records):
        ring = [[float(a), float(b)] for a, b in zip(lon[i], lat[i], strict=True)]
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Polygon", "coordinates": [ring]},
                "properties": properties,
            }
        )
    return {"type": "FeatureCollection", "features": features}


def roads_geojson(roads) -> dict:
    """The road network as the places were named by: its lines (longitude, latitude,
    WGS 84) with their names, for the report's map."""
    features = [
        {
            "type": "Feature",
            "geometry": {
                "type": "LineString",
                "coordinates": [
                    [round(float(a), 7), round(float(b), 7)] for a, b in zip(lon, lat, strict=True)
                ],
            },
            "properties": {"name": name},
        }
        for name, lon, lat in roads.geometries_lonlat()
    ]
    return {"type": "FeatureCollection", "features": features}


def read_roads(fleet: Path) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """A fleet folder's road network (``roads.geojson``) as (name, longitude, latitude)
    lines; none without one (or an unreadable one)."""
    path = FleetOutputs(Path(fleet)).roads_geojson
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    out = []
    for feature in data.get("features") or []:
        coords = np.asarray((feature.get("geometry") or {}).get("coordinates") or [], float)
        if coords.ndim == 2 and len(coords) >= 2:
            name = str((feature.get("properties") or {}).get("name") or "")
            out.append((name, coords[:, 0], coords[:, 1]))
    return out


def read_fleet_road(fleet: Path):
    """A fleet folder's ``road.parquet``: (rows, grid), or (None, None) without one."""
    import pyarrow.parquet as pq

    path = FleetOutputs(Path(fleet)).road
    if not path.is_file():
        return None, None
    table = pq.read_table(path)
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    grid = {
        "crs": meta.get("haulcli.crs") or None,
        "segment_m": float(meta.get("haulcli.segment_m", "nan")),
        "location": meta.get("haulcli.location", "geo"),
    }
    return table.to_pandas(), grid


def write_road(folder: Path, tables: list[tuple[Path, str]], roads_file=None) -> dict:
    """The fleet's road files from the logs' road tables (path, truck id), written into
    ``folder`` together (atomically; an earlier run's GeoJSON goes where none is made).
    With ``roads_file`` (``--roads``: GeoJSON or GeoPackage lines with a name) every place
    on a road within :data:`haulcli.io.roads.WITHIN_M` is named by the road and chainage
    (the ``road`` column of every file).

    Returns
    -------
    dict
        ``places`` (DataFrame, ranked), ``grid``, ``skipped`` and ``written`` (paths);
        with no road table, ``places`` is None and nothing is written.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows, grid, skipped = read_tables(tables)
    if grid is None:
        return {"places": None, "grid": None, "skipped": skipped, "written": []}
    roads = None
    if roads_file is not None:
        from haulcli.errors import UsageError
        from haulcli.io.roads import Roads

        if not grid.get("crs") or grid.get("location") == "distance":
            where = (
                "distance along the cycle" if grid.get("location") == "distance" else "a local grid"
            )
            raise UsageError(
                f"roads {roads_file}: the road table is on {where}, not on a known CRS: "
                "give the logs' grid with crs='EPSG:CODE'",
                field="roads",
            )
        roads = Roads(roads_file, grid["crs"])
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = FleetOutputs(folder)
    by_day = fleet_rows(rows)
    places = places_of(rows, grid, roads)
    if roads is not None:  # the names kept with the rows, for the report
        named = dict(zip(places["segment"], places["road"], strict=True))
        by_day.insert(1, "road", by_day["segment"].map(named).fillna(""))
    meta = {
        "haulcli.crs": grid["crs"] or "",
        "haulcli.segment_m": repr(grid["segment_m"]),
        "haulcli.location": grid["location"],
    }
    with OutputSet() as outputs:
        table = pa.Table.from_pandas(by_day, preserve_index=False).replace_schema_metadata(meta)
        pq.write_table(table, outputs.path(files.road), compression="snappy")
        top = places[places["rank"].notna()].head(TOP_SEGMENTS)
        outputs.text(files.road_csv, _csv(top))
        if grid["crs"] and grid["location"] != "distance":
            outputs.json(files.road_geojson, geojson(places, grid))
        else:
            outputs.remove(files.road_geojson)
        if roads is not None:
            outputs.json(files.roads_geojson, roads_geojson(roads))
        else:
            outputs.remove(files.roads_geojson)
        written = outputs.targets
        outputs.commit()
    return {"places": places, "grid": grid, "skipped": skipped, "written": written}


#: Decimals of the coordinates in ``road.csv`` (0.1 m; 1e-7° is about 1 cm).
_DECIMALS = {"x_m": 1, "y_m": 1, "distance_m": 1, "lon": 7, "lat": 7}


def _csv(frame) -> str:
    """A table as CSV text: coordinates to :data:`_DECIMALS`, other numbers by the
    precision rule (:func:`haulcli.io.writers.rows_csv`), blanks for missing values."""
    from haulcli.io.writers import rows_csv

    frame = frame.copy()
    for column, digits in _DECIMALS.items():
        if column in frame:
            values = frame[column]
            frame[column] = values.map(lambda v, d=digits: "" if v != v else f"{v:.{d}f}")
    rows = frame.astype(object).where(frame.notna(), None).to_dict("records")
    return rows_csv(rows, list(frame.columns))


def road_tables(folder: Path, truck_id_from: str | None = None) -> list[tuple[Path, str]]:
    """The logs' road tables below an output folder (not the fleet's) and each one's
    truck: from ``fleet/logs.csv`` where a batch wrote it, else from the file's name
    (``truck_id_from``, as batch's ``--truck-id-from``)."""
    import csv

    from haulcli.io.truck_id import file_truck_id

    folder = Path(folder)
    known = {}
    logs = FleetOutputs.below(folder).logs
    if logs.is_file():
        with open(logs, newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                log, tid = (spreadsheet_value(row[k] or "") for k in ("log", "truck_id"))
                known[Path(log).stem] = tid
    found = []
    for path in sorted(folder.rglob(f"*{LogOutputs.ROAD}")):
        if FLEET_FOLDER in path.relative_to(folder).parts[:1]:
            continue
        stem = LogOutputs.beside(path, LogOutputs.ROAD).stem
        found.append((path, known.get(stem) or file_truck_id(stem + ".log", truck_id_from)))
    return found


def summary(result: dict) -> dict:
    """What the fleet summary records of the road: the grid, places, top ten, skips."""
    places = result["places"]
    if places is None:
        return {}
    top = places[places["rank"].notna()].head(10)
    return {
        "grid": result["grid"],
        "places": int(len(places)),
        "ranked": int(places["rank"].notna().sum()),
        "top": json.loads(
            top[["rank", "segment", "road", "priority", "lon", "lat"]].to_json(orient="records")
        ),
        "skipped": [{"file": str(p), "reason": r} for p, r in result["skipped"]],
    }
