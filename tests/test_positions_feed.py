"""Positions from a mine's dispatch feed (issue 31): fixes every 5-60 s in workbooks,
GeoJSON and GPX, several trucks and days in one export, two clocks; every second placed
between the fixes by the log's own ground speed."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Transformer

from haulcli.io import positions as P
from haulcli.synth import route as synth_route

CRS = synth_route.DISPATCH_CRS


@pytest.fixture(scope="module")
def feeds(tmp_path_factory, route_logs):
    """The same route twice (two trucks, two days of 1.5 h): with 1 Hz GPS in the logs,
    and with the GPS as a dispatch workbook (fixes about every 25 s, a duplicate sheet,
    shuffled rows, cm/s, a clock 3 minutes ahead); each batched with --road."""
    from typer.testing import CliRunner

    from haulcli.cli import app

    base = tmp_path_factory.mktemp("feeds")
    one_hz, bare = route_logs, base / "bare"
    export = base / "export" / "dispatch.xlsx"
    dispatch = synth_route.Dispatch(export, every_s=25.0, clock_s=180.0)
    synth_route.write_route(bare, trucks=2, days=2, hours=1.5, seed=3, dispatch=dispatch)
    runner = CliRunner()
    outs = {}
    for name, folder, extra in (
        ("gps", one_hz, []),
        ("dispatch", bare, ["--positions", str(export)]),
    ):
        out = base / f"out_{name}"
        args = ["batch", str(folder), "--out", str(out), "--road", "--crs", CRS, "-q", "-j", "1"]
        args += extra
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
        outs[name] = out
    return {"export": export, "bare": bare, **outs}


def _places(out):
    return pd.read_csv(out / "fleet" / "road.csv")


def _segments(out):
    """Every 25 m segment of the fleet's road table with its roughness index (road.csv
    lists places: a stretch of segments is one row)."""
    rows = pd.read_parquet(out / "fleet" / "road.parquet")
    by = rows.groupby("segment")
    segments = by[[c for c in ("x_m", "y_m", "road") if c in rows]].first()
    sums = by[["roughness_sq_sum", "roughness_n"]].sum()
    segments["roughness_index"] = np.sqrt(sums["roughness_sq_sum"] / sums["roughness_n"])
    return segments.reset_index()


def _feature_xy(name):
    lo, hi = synth_route.FEATURES[name]
    s = np.linspace(lo, hi, max(2, int((hi - lo) / 5) + 1))
    lat, lon = synth_route.to_latlon(*synth_route.loop_xy(s))
    x, y = Transformer.from_crs("EPSG:4326", CRS, always_xy=True).transform(lon, lat)
    return np.asarray(x), np.asarray(y)


def _distance(rows, name):
    x, y = _feature_xy(name)
    px, py = rows["x_m"].to_numpy()[:, None], rows["y_m"].to_numpy()[:, None]
    return np.hypot(px - x[None, :], py - y[None, :]).min(axis=1)


def test_the_dispatch_feed_ranks_the_places_the_1hz_gps_ranks(feeds):
    gps, dispatch = _places(feeds["gps"]), _places(feeds["dispatch"])
    # The pothole: the first place of both, within 30 m (a cell's centre is within 18 m).
    assert dispatch["segment"].iloc[0] == gps["segment"].iloc[0]
    assert _distance(dispatch.head(3), "pothole").min() <= 30.0
    # The same top places (the rough stretch's cells), seven of ten at least.
    assert len(set(dispatch["segment"].head(10)) & set(gps["segment"].head(10))) >= 7
    segments = _segments(feeds["dispatch"])
    by_rough = segments.sort_values("roughness_index", ascending=False).head(10)
    assert (_distance(by_rough, "rough") <= 25.0).sum() >= 7


def test_every_log_takes_its_truck_s_fixes_and_places_nearly_every_second(feeds):
    summaries = sorted(feeds["dispatch"].rglob("T*.summary.json"))
    assert len(summaries) == 4
    for path in summaries:
        summary = json.loads(path.read_text())
        feed = summary["input"]["positions"]
        assert feed["truck"] == f"CAM-{path.name[1:3]}"  # T01's log: the export's CAM-01
        assert feed["trucks"] == 2
        assert feed["duplicate_rows"] == synth_route.DISPATCH_DUPLICATES  # the second sheet
        assert feed["speed_unit"] == "cm/s"  # told from the values: the header says none
        assert feed["offset"]["source"] == "auto" and feed["offset"]["clear"]
        assert feed["offset_s"] == -180.0  # the dispatch clock runs 3 minutes ahead
        counts = feed["seconds"]
        placed = counts["fix"] + counts["interpolated"]
        assert placed >= 0.95 * summary["quality"]["seconds"]
        assert counts["interpolated"] > 20 * counts["fix"]


def test_the_per_second_table_says_how_each_second_was_placed(feeds, run, tmp_path):
    log = sorted(feeds["bare"].rglob("T01.csv"))[0]
    result = run("analyze", log, "--out", tmp_path, "--positions", feeds["export"], "--crs", CRS)
    assert result.exit_code == 0, result.output
    assert "fixes of CAM-01, every 25 s; clock offset -180 s (matched, r 1.00);" in result.output
    table = pd.read_parquet(tmp_path / "T01.seconds.parquet")
    lf = table[table["position"] == "LF"]
    kinds = lf["placed"].astype("string").fillna("").value_counts()
    assert set(kinds.index) <= {"fix", "interpolated", ""}
    assert kinds["interpolated"] > 20 * kinds["fix"]
    assert lf.loc[lf["placed"].isna(), "x_m"].isna().all()
    assert lf.loc[lf["placed"].notna(), "segment"].notna().all()


# -- reading the file ----------------------------------------------------------------------


def _fixes(n=400, every=10, seed=0):
    """Fixes of a truck along a straight road at a varying speed, with the log's
    seconds and speed."""
    rng = np.random.default_rng(seed)
    speed = np.clip(8 + np.cumsum(rng.normal(0, 0.3, n * every)), 0, 15)  # m/s
    t = 1.7e9 + np.arange(n * every, dtype=float)
    s = np.r_[0, np.cumsum(0.5 * (speed[1:] + speed[:-1]))]
    return t, speed * 3.6, s


def _frame(every=10, n=300, truck="T7", offset=0.0):
    t, kmh, s = _fixes(n, every)
    at = slice(None, None, every)
    return pd.DataFrame(
        {
            "Timestamp": pd.to_datetime(t[at] + offset, unit="s").strftime("%Y-%m-%d %H:%M:%S"),
            "EquipmentId": truck,
            "PositionX": 500_000 + s[at] * 0.6,
            "PositionY": 6_000_000 + s[at] * 0.8,
            "Speed": kmh[at] / 3.6 * 100,
        }
    )


def test_a_workbook_s_sheets_are_joined_and_exact_duplicates_dropped(tmp_path):
    import xlsxwriter

    frame = _frame()
    path = tmp_path / "feed.xlsx"
    book = xlsxwriter.Workbook(str(path))
    for name, part in (("Data", frame), ("Copy", frame.iloc[:40]), ("Notes", None)):
        sheet = book.add_worksheet(name)
        if part is None:
            sheet.write_row(0, 0, ["exported by", "dispatch"])
            continue
        sheet.write_row(0, 0, list(part.columns))
        for i, row in enumerate(part.itertuples(index=False)):
            sheet.write_row(i + 1, 0, list(row))
    book.close()
    feed = P.read_feed(path)
    assert len(feed.seconds) == len(frame) and feed.duplicates == 40
    assert np.all(np.diff(feed.seconds) > 0)
    assert feed.sheets == ["Data", "Copy", "Notes"]
    only = P.read_feed(path, sheet="Copy")
    assert len(only.seconds) == 40 and only.duplicates == 0


def test_rows_out_of_order_are_sorted_and_a_repeated_time_keeps_its_first_place(tmp_path):
    frame = _frame()
    moved = frame.iloc[[5]].assign(PositionX=frame["PositionX"].iloc[5] + 40.0)
    shuffled = pd.concat([frame.sample(frac=1, random_state=2), moved])
    path = tmp_path / "feed.csv"
    shuffled.to_csv(path, index=False)
    feed = P.read_feed(path)
    assert np.all(np.diff(feed.seconds) > 0)
    assert feed.repeated == 1  # at another place; the same place again is not counted
    np.testing.assert_allclose(feed.a, np.sort(frame["PositionX"].to_numpy()))


@pytest.mark.parametrize(
    ("unit", "factor", "header"),
    [
        ("cm/s", 100.0, "Speed"),
        ("m/s", 1.0, "Speed"),
        ("km/h", 3.6, "Speed"),
        ("mph", 2.2369363, "Speed"),
        ("km/h", 3.6, "Speed (km/h)"),
        ("cm/s", 100.0, "Speed (cm/s)"),
    ],
)
def test_the_speed_column_s_unit_is_told_from_its_header_or_values(tmp_path, unit, factor, header):
    frame = _frame()
    frame[header] = frame.pop("Speed") / 100 * factor
    path = tmp_path / "feed.parquet"
    frame.to_parquet(path)
    feed = P.read_feed(path)
    assert feed.speed_unit == unit
    assert feed.speed_unit_source == ("header" if "(" in header else "values")
    assert feed.speed_ms is not None
    np.testing.assert_allclose(feed.speed_ms, frame[header] / factor, rtol=1e-6)


def test_geojson_points_and_gpx_tracks_give_the_fixes_a_csv_gives(tmp_path):
    t = pd.date_range("2024-03-04 06:00", periods=30, freq="20s", tz="UTC")
    lat = 57.0 + np.arange(30) * 1e-4
    lon = -111.5 + np.arange(30) * 2e-4
    csv = tmp_path / "fixes.csv"
    pd.DataFrame({"time": t.strftime("%Y-%m-%dT%H:%M:%SZ"), "lat": lat, "lon": lon}).to_csv(
        csv, index=False
    )
    features = [
        {
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [float(b), float(a)]},
            "properties": {"time": s, "truck": "T1"},
        }
        for a, b, s in zip(lat, lon, t.strftime("%Y-%m-%dT%H:%M:%SZ"), strict=True)
    ]
    geojson = tmp_path / "fixes.geojson"
    geojson.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    points = "".join(
        f'<trkpt lat="{a}" lon="{b}"><ele>300</ele><time>{s}</time></trkpt>'
        for a, b, s in zip(lat, lon, t.strftime("%Y-%m-%dT%H:%M:%SZ"), strict=True)
    )
    gpx = tmp_path / "fixes.gpx"
    gpx.write_text(
        '<?xml version="1.0"?><gpx version="1.1" xmlns="http://www.topografix.com/GPX/1/1">'
        f"<trk><name>T1</name><trkseg>{points}</trkseg></trk></gpx>"
    )
    want = P.read_feed(csv)
    for path in (geojson, gpx):
        got = P.read_feed(path)
        assert got.kind == "geo"
        np.testing.assert_array_equal(got.seconds, want.seconds)
        np.testing.assert_allclose(got.a, want.a)
        np.testing.assert_allclose(got.b, want.b)


# -- bad files: the message names the file and what was expected ------------------------


def test_a_workbook_named_csv_is_refused_without_its_bytes(tmp_path, run):
    import xlsxwriter

    path = tmp_path / "export.csv"
    book = xlsxwriter.Workbook(str(tmp_path / "real.xlsx"))
    book.add_worksheet("Data").write_row(0, 0, ["a", "b"])
    book.close()
    path.write_bytes((tmp_path / "real.xlsx").read_bytes())
    log = tmp_path / "log.csv"
    result = run("sample", "--out", log, "--cycles", "1")
    assert result.exit_code == 0
    result = run("analyze", log, "--out", tmp_path / "out", "--positions", path)
    assert result.exit_code == 2
    assert f"positions {path}: a workbook (zip or OLE) named as a table" in result.output
    assert "PK" not in result.output


def test_a_workbook_without_fixes_names_its_sheets(tmp_path, run):
    import xlsxwriter

    path = tmp_path / "export.xlsx"
    book = xlsxwriter.Workbook(str(path))
    book.add_worksheet("Resumen").write_row(0, 0, ["Equipo", "Horas"])
    book.add_worksheet("Datos").write_row(0, 0, ["ID", "Fecha", "Valor"])
    book.close()
    log = tmp_path / "log.csv"
    assert run("sample", "--out", log, "--cycles", "1").exit_code == 0
    result = run("analyze", log, "--out", tmp_path / "out", "--positions", path)
    assert result.exit_code == 2
    assert (
        f"positions {path}: no sheet has a time column and x/y or latitude/longitude columns "
        "(sheets: Resumen: Equipo, Horas; Datos: ID, Fecha, Valor)"
    ) in result.output


def test_a_csv_that_is_not_one_is_refused_without_its_bytes(tmp_path):
    path = tmp_path / "export.csv"
    path.write_bytes(b"time,lat,lon\n" + bytes(range(1, 9)) * 40 + b"\n1,2\n")
    with pytest.raises(Exception) as caught:
        P.read_feed(path)
    assert str(path) in str(caught.value)
    assert "\x01" not in str(caught.value)


def test_an_export_of_several_trucks_needs_the_log_s_truck(tmp_path, run):
    frame = pd.concat([_frame(truck="CAM-07"), _frame(truck="CAM-09")])
    path = tmp_path / "fleet.csv"
    frame.to_csv(path, index=False)
    log = tmp_path / "log.csv"
    assert run("sample", "--out", log, "--cycles", "1").exit_code == 0
    result = run("analyze", log, "--out", tmp_path / "out", "--positions", path)
    assert result.exit_code == 1  # an option that does not fit this log: the others go on
    assert "fixes of 2 trucks (CAM-07, CAM-09), none of them 'log'" in result.output
    assert "--positions-truck" in result.output
    # A truck named that has no fix: the log is analyzed, not placed, and it is said.
    result = run(
        "analyze", log, "--out", tmp_path / "out", "--positions", path, "--positions-truck", "T3"
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "log.summary.json").read_text())
    kinds = {p["kind"]: p["message"] for p in summary["problems"]}
    assert (
        f"{path} has no fix of truck 'T3' (its trucks: CAM-07, CAM-09)" in kinds["positions-truck"]
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--positions-offset", "soon"],
            "Error: --positions-offset 'soon': expected auto or seconds",
        ),
        (["--positions-max-gap", "0"], "Error: --positions-max-gap 0: seconds, > 0"),
    ],
)
def test_wrong_positions_options_are_usage_errors(tmp_path, run, args, message):
    log = tmp_path / "log.csv"
    assert run("sample", "--out", log, "--cycles", "1").exit_code == 0
    result = run("analyze", log, "--out", tmp_path / "out", *args)
    assert result.exit_code == 2
    assert message in result.output


# -- the clocks ----------------------------------------------------------------------------


def test_clocks_that_do_not_match_refuse_the_log(feeds, run, tmp_path):
    # Day 1's log against day 0's fixes shifted onto day 1: another drive, the same road.
    log = sorted(feeds["bare"].rglob("T01.csv"))[1]
    day0 = synth_route.route_frame(2, 0, 1.5, 99, 1)
    t = pd.to_datetime(day0["ReadTime"]) + pd.Timedelta(days=1)
    fixes = pd.DataFrame(
        {
            "time": t.dt.strftime("%Y-%m-%dT%H:%M:%SZ"),
            "lat": day0["Latitude"],
            "lon": day0["Longitude"],
        }  # fmt: skip
    ).iloc[::20]
    path = tmp_path / "other.csv"
    fixes.to_csv(path, index=False)
    result = run("analyze", log, "--out", tmp_path / "out", "--positions", path)
    assert result.exit_code == 1, result.output
    summary = json.loads((tmp_path / "out" / "T01.summary.json").read_text())
    problem = next(p for p in summary["problems"] if p["kind"] == "positions-clock")
    assert problem["severity"] == "error"
    assert "the clocks cannot be matched" in problem["message"]
    assert "--positions-offset SECONDS" in problem["message"]
    # Told the offset, the log is placed as told.
    result = run(
        "analyze", log, "--out", tmp_path / "out", "--positions", path,
        "--positions-offset", "0", "--seconds", "none",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "T01.summary.json").read_text())
    assert summary["input"]["positions"]["offset"] == {"source": "given", "offset_s": 0.0}


@settings(max_examples=20, deadline=None)
@given(
    every=st.integers(1, 60),
    offset=st.integers(-900, 900),
    seed=st.integers(0, 2**16),
)
def test_any_fix_interval_places_the_seconds_on_the_road_and_finds_the_clock(every, offset, seed):
    """A truck on a straight road at a varying speed with stops, its fixes every 1-60 s on
    a clock ``offset`` s off: the offset found to the second (±2 s at 40 s and more), and
    every second between fixes placed within a metre of where it was."""
    rng = np.random.default_rng(seed)
    n = 4 * 3600
    cruise = np.clip(9 + np.cumsum(rng.normal(0, 0.15, n)), 0, 14)
    # Queues and crossings at irregular times, each a while: a drive of its own.
    edges = np.cumsum(rng.exponential(240, 200)).astype(int)
    stops = (np.searchsorted(edges, np.arange(n), side="right") % 2).astype(bool)
    speed = np.where(stops, 0.0, cruise)  # m/s
    t = 1.7e9 + np.arange(n, dtype=float)
    s = np.r_[0, np.cumsum(0.5 * (speed[1:] + speed[:-1]))]
    at = np.arange(0, n, every)
    fix_t, x, y = t[at] - offset, 400_000 + 0.6 * s[at], 6_000_000 + 0.8 * s[at]
    log_t, log_d, unknown = P.driven(t, speed * 3.6)
    found = P.find_offset(fix_t, x, y, "grid", log_t, log_d, unknown)
    assert found["clear"]
    assert abs(found["offset_s"] - offset) <= (1 if every < 40 else 2)
    a, b, code = P.place(t, fix_t + offset, x, y, 120.0, 2.0, log_t, log_d, unknown)
    assert (code > 0).mean() >= 0.99
    inside = (code > 0) & (t >= fix_t[0] + offset) & (t <= fix_t[-1] + offset)  # not held
    err = np.hypot(a - (400_000 + 0.6 * s), b - (6_000_000 + 0.8 * s))[inside]
    assert err.max() < 1.0
    assert np.all(code[at[at < n]] == 1)


def test_seconds_across_a_longer_gap_stay_unplaced():
    t = np.arange(0.0, 600.0)
    fix_t = np.array([0.0, 20.0, 40.0, 400.0, 420.0])
    x = fix_t * 10.0
    a, b, code = P.place(t, fix_t, x, x * 0, 120.0, 2.0)
    assert np.all(code[(t > 42) & (t < 398)] == 0) and np.isnan(a[(t > 42) & (t < 398)]).all()
    assert np.all(code[(t > 0) & (t < 40) & (t % 20 != 0)] == 2)
    np.testing.assert_allclose(a[t <= 40], t[t <= 40] * 10.0)  # a time share without speed
    assert np.all(code[(t > 422)] == 0)
    assert np.all(code[(t >= 420) & (t <= 422)] == 1)  # the last fix, within the tolerance


# -- named roads, and where to go ------------------------------------------------------------


def _loop_roads(path, crs=None):
    """The route's loop as two named roads, GeoJSON on WGS 84 (or on ``crs``)."""
    length = synth_route.LOOP_M

    def line(a, b):
        s = np.linspace(a, b, 400)
        lat, lon = synth_route.to_latlon(*synth_route.loop_xy(s))
        if crs is not None:
            x, y = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
            return [[float(u), float(v)] for u, v in zip(x, y, strict=True)]
        return [[float(o), float(a)] for a, o in zip(lat, lon, strict=True)]

    data = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {"name": "Main haul", "highway": "service"},
             "geometry": {"type": "LineString", "coordinates": line(0, length / 2)}},
            {"type": "Feature", "properties": {"name": "Return road"},
             "geometry": {"type": "LineString", "coordinates": line(length / 2, length - 0.1)}},
            {"type": "Feature", "properties": {"highway": "track"},  # no name: not a road here
             "geometry": {"type": "LineString", "coordinates": line(0, 50)}},
        ],
    }  # fmt: skip
    if crs is not None:
        data["crs"] = {"type": "name", "properties": {"name": crs}}
    path.write_text(json.dumps(data))
    return path


def _geopackage(path, crs_code=3400):
    """The loop's two roads as a GeoPackage (its tables written with sqlite3)."""
    import sqlite3
    import struct

    import shapely

    length = synth_route.LOOP_M
    to_grid = Transformer.from_crs("EPSG:4326", f"EPSG:{crs_code}", always_xy=True)
    db = sqlite3.connect(path)
    db.executescript(
        "CREATE TABLE gpkg_spatial_ref_sys (srs_name TEXT, srs_id INTEGER PRIMARY KEY, "
        "organization TEXT, organization_coordsys_id INTEGER, definition TEXT);"
        "CREATE TABLE gpkg_contents (table_name TEXT PRIMARY KEY, data_type TEXT);"
        "CREATE TABLE gpkg_geometry_columns (table_name TEXT, column_name TEXT, "
        "geometry_type_name TEXT, srs_id INTEGER);"
        "CREATE TABLE haul_roads (fid INTEGER PRIMARY KEY, geom BLOB, name TEXT);"
    )
    db.execute("INSERT INTO gpkg_spatial_ref_sys VALUES ('grid', ?, 'EPSG', ?, '')",
               (crs_code, crs_code))  # fmt: skip
    db.execute("INSERT INTO gpkg_contents VALUES ('haul_roads', 'features')")
    db.execute("INSERT INTO gpkg_geometry_columns VALUES ('haul_roads', 'geom', 'LINESTRING', ?)",
               (crs_code,))  # fmt: skip
    for name, (a, b) in (("Main haul", (0, length / 2)), ("Return road", (length / 2, length))):
        lat, lon = synth_route.to_latlon(*synth_route.loop_xy(np.linspace(a, b - 0.1, 400)))
        x, y = to_grid.transform(lon, lat)
        wkb = shapely.to_wkb(shapely.linestrings(np.column_stack([x, y])))
        blob = b"GP" + bytes([0, 1]) + struct.pack("<i", crs_code) + wkb  # no envelope
        db.execute("INSERT INTO haul_roads (geom, name) VALUES (?, ?)", (blob, name))
    db.commit()
    db.close()
    return path


@pytest.mark.parametrize("kind", ["geojson", "geojson-grid", "gpkg"])
def test_a_road_network_names_the_places_by_road_and_chainage(feeds, run, tmp_path, kind):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(feeds["dispatch"], out)
    if kind == "gpkg":
        roads = _geopackage(tmp_path / "roads.gpkg")
    else:
        roads = _loop_roads(tmp_path / "roads.geojson", CRS if kind == "geojson-grid" else None)
    result = run("road", out, "--roads", roads)
    assert result.exit_code == 0, result.output
    places = _places(out)
    first = places.iloc[0]
    pothole = synth_route.FEATURES["pothole"][0]  # 600 m along the loaded leg
    lo = np.floor(pothole / 25.0) * 25.0
    assert first["road"] in (
        f"Main haul {lo - 25:.0f}–{lo:.0f} m",
        f"Main haul {lo:.0f}–{lo + 25:.0f} m",
    )
    rough = _segments(out).sort_values("roughness_index", ascending=False).head(10)
    assert rough["road"].str.startswith("Return road ").sum() >= 7
    # ... and road.csv lists the rough stretch once, as a place of several segments.
    stretch = places[places["road"].str.startswith("Return road ")].iloc[0]
    assert stretch["stretch_segments"] > 1
    assert f"1  │ {first['road']}" in result.output  # where to go, in the terminal
    lines = json.loads((out / "fleet" / "roads.geojson").read_text())
    assert [f["properties"]["name"] for f in lines["features"]] == ["Main haul", "Return road"]
    parquet = pd.read_parquet(out / "fleet" / "road.parquet")
    assert (parquet.loc[parquet["segment"] == first["segment"], "road"] == first["road"]).all()


def test_without_roads_the_terminal_gives_places_as_latitude_and_longitude(feeds, run, tmp_path):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(feeds["dispatch"], out)
    result = run("road", out)
    assert result.exit_code == 0, result.output
    first = _places(out).iloc[0]
    assert f"1  │ {first['lat']:.5f}, {first['lon']:.5f}" in result.output
    assert first["segment"] not in result.output  # no grid cell ``ix:iy`` to look up


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("roads.kml", "<kml/>", "expected GeoJSON (.geojson, .json) or a GeoPackage (.gpkg)"),
        ("roads.geojson", "\x00\x01PK", "not a GeoJSON file (not JSON text)"),
        (
            "roads.geojson",
            '{"type": "FeatureCollection", "features": []}',
            "no LineString with a name",
        ),
        ("roads.gpkg", "not sqlite at all, a text file", "not a GeoPackage"),
    ],
)
def test_a_bad_road_network_is_refused_by_name(feeds, run, tmp_path, name, text, message):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(feeds["dispatch"], out)
    path = tmp_path / name
    path.write_text(text)
    result = run("road", out, "--roads", path)
    assert result.exit_code == 2, result.output
    assert f"roads {path}: {message}" in result.output
    assert "\x00" not in result.output and "Traceback" not in result.output


def test_the_road_map_s_colour_bars_hold_the_top_segment(feeds):
    from matplotlib.collections import PolyCollection

    from haulcli.fleet.road import places_of, read_fleet_road
    from haulcli.reports import figures

    rows, grid = read_fleet_road(feeds["dispatch"] / "fleet")
    places = places_of(rows, grid)
    roads = [("Main haul", np.array([-111.51, -111.49]), np.array([56.997, 56.997]))]
    fig = figures.road_map(places, grid, {}, roads=roads)
    panels = {ax.get_title(): ax for ax in fig.axes}
    for column, title, _ in figures.ROAD_PANELS:
        coloured = [c for c in panels[title].collections
                    if isinstance(c, PolyCollection) and c.get_array() is not None]  # fmt: skip
        assert coloured, title
        top = float(np.nanmax(places[column]))
        assert coloured[0].norm.vmax == pytest.approx(top), title  # the bar reaches it
    # The priority of the pothole stands far above the rest: a square-root scale.
    priority = [c for c in panels["priority (where to grade first)"].collections
                if isinstance(c, PolyCollection) and c.get_array() is not None][0]  # fmt: skip
    assert type(priority.norm).__name__ == "PowerNorm"
    import matplotlib.pyplot as plt

    plt.close(fig)


def _drive(hours: float, seed: int):
    """A truck's speed each second (m/s): driving at a wandering speed, standing at
    irregular times; its seconds and distance along a straight road."""
    rng = np.random.default_rng(seed)
    n = int(hours * 3600)
    edges = np.cumsum(rng.exponential(240, n // 100 + 2)).astype(int)
    stops = (np.searchsorted(edges, np.arange(n), side="right") % 2).astype(bool)
    speed = np.where(stops, 0.0, np.clip(9 + np.cumsum(rng.normal(0, 0.15, n)), 0, 14))
    t = 1.7e9 + np.arange(n, dtype=float)
    return t, speed, np.r_[0, np.cumsum(0.5 * (speed[1:] + speed[:-1]))]


def test_a_clock_a_time_zone_off_is_found_in_a_long_log():
    t, speed, s = _drive(16.0, 5)
    at = np.arange(0, len(t), 25)
    offset = -5 * 3600  # a dispatch clock on local time (UTC-5) beside a log on UTC
    log_t, log_d, unknown = P.driven(t, speed * 3.6)
    found = P.find_offset(t[at] - offset, 0.6 * s[at], 0.8 * s[at], "grid", log_t, log_d, unknown)
    assert found["clear"] and found["offset_s"] == offset


def test_a_truck_standing_between_fixes_far_apart_in_time_is_placed_where_it_stood():
    t = np.arange(0.0, 1200.0)
    speed = np.where((t > 100) & (t < 1000), 0.0, 10.0)  # m/s: a long wait at the face
    log_t, log_d, unknown = P.driven(t, speed * 3.6)
    fix_t = np.array([0.0, 20.0, 90.0, 110.0, 990.0, 1010.0])  # none while it stood
    x = np.interp(fix_t, log_t, log_d) + np.array([0, 0, 0, 3.0, 1.0, 0])  # GPS noise
    steps = np.abs(np.diff(x))
    a, _, code = P.place(t, fix_t, x, x * 0, 120.0, 2.0, log_t, log_d, unknown, steps)
    between = (t > 110) & (t < 990)
    assert np.all(code[between] == 2) and np.allclose(a[between], x[3])
    # Fixes far apart where the truck drove: not placed (the road between is not known).
    moving = np.where((t > 100) & (t < 1000), 5.0, 10.0)
    log_t, log_d, unknown = P.driven(t, moving * 3.6)
    a, _, code = P.place(t, fix_t, x, x * 0, 120.0, 2.0, log_t, log_d, unknown, steps)
    assert np.all(code[(t > 112) & (t < 988)] == 0)  # but those held at a fix (2 s)


def test_zero_fixes_and_lone_gps_jumps_are_dropped(tmp_path):
    frame = _frame()
    frame.loc[7, ["PositionX", "PositionY"]] = 0.0  # a receiver without a fix
    frame.loc[20, "PositionX"] += 5000.0  # a jump of 5 km and back, in 10 s each way
    path = tmp_path / "feed.csv"
    frame.to_csv(path, index=False)
    feed = P.read_feed(path)
    assert feed.bad_rows == 1 and feed.jumps == 1
    assert len(feed.seconds) == len(frame) - 2
    assert np.all(np.diff(feed.a) < 200)  # what is left drives at the truck's speed


def test_a_batch_analyzes_its_logs_again_when_the_position_file_changes(feeds, run, tmp_path):
    import shutil

    feed = P.read_feed(feeds["export"])
    export = tmp_path / "dispatch.csv"

    def write(every: int) -> None:
        pd.DataFrame(
            {
                "time": pd.to_datetime(feed.seconds[::every], unit="s").strftime(
                    "%Y-%m-%dT%H:%M:%S"
                ),
                "EquipmentId": np.array(feed.trucks)[feed.truck[::every]],
                "x": feed.a[::every],
                "y": feed.b[::every],
            }  # fmt: skip
        ).to_csv(export, index=False)

    write(1)
    logs = tmp_path / "logs"
    shutil.copytree(feeds["bare"] / "day0", logs)
    out = tmp_path / "out"
    args = ["batch", logs, "--out", out, "--positions", export, "--crs", CRS, "--jobs", "1"]
    assert run(*args).exit_code == 0
    assert "0 analyzed, 2 up to date" in run(*args).output
    write(2)  # the same file, other fixes: its logs' places are not the same
    result = run(*args)
    assert result.exit_code == 0, result.output
    assert "2 analyzed, 0 up to date" in result.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--out", "{tmp}/log.csv", "--dispatch", "{tmp}/d.xlsx"], "--dispatch is --route's"),
        (["--route", "--out", "{tmp}/r", "--dispatch", "{tmp}/d.kml"],
         "--dispatch {tmp}/d.kml: a .xlsx, .csv or .parquet file"),
        (["--route", "--out", "{tmp}/r", "--dispatch", "{tmp}/d.csv", "--fix-interval", "0"],
         "--fix-interval 0: seconds from 1 to 600"),
    ],
)  # fmt: skip
def test_sample_s_dispatch_options_are_checked(run, tmp_path, args, message):
    result = run("sample", *(a.replace("{tmp}", str(tmp_path)) for a in args))
    assert result.exit_code == 2
    assert message.replace("{tmp}", str(tmp_path)) in result.output
    assert not (tmp_path / "r").exists()  # nothing written
