"""Where on the road: positions in, segments out, the fleet's ranking of the planted
features of ``sample --route``, and the ways a position can be missing or given."""

from __future__ import annotations

import importlib.util
import json

import heldout
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from pyproj import Transformer

from haulcli.io import readers
from haulcli.pipeline.road import roughness
from haulcli.synth import route as synth_route

HAVE_DASK = importlib.util.find_spec("distributed") is not None
SEGMENT = 25.0


@pytest.fixture(scope="module")
def route(route_logs):
    """Two trucks, two days of 1.5 h on the route; graded from day 1."""
    return route_logs


@pytest.fixture(scope="module")
def rigid(route, tmp_path_factory):
    from typer.testing import CliRunner

    from haulcli.cli import app

    out = tmp_path_factory.mktemp("rigid")
    result = CliRunner().invoke(app, ["batch", str(route), "--out", str(out), "--road", "-q"])
    assert result.exit_code == 0, result.output
    return out


def _places(out):
    return pd.read_csv(out / "fleet" / "road.csv")


def _grid(lat, lon, crs="EPSG:32612"):
    x, y = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
    return float(x), float(y)


def _near(row, feature, cells=1.5):
    """Whether a place's centre is within ``cells`` segments of a feature (both ends of
    a stretch's extent)."""
    lo, hi = synth_route.FEATURES[feature]
    s = np.linspace(lo, hi, max(2, int((hi - lo) / 5) + 1))
    lat, lon = synth_route.to_latlon(*synth_route.loop_xy(s))
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32612", always_xy=True).transform(lon, lat)
    dist = np.hypot(np.asarray(x) - row["x_m"], np.asarray(y) - row["y_m"])
    return float(dist.min()) <= cells * SEGMENT


def _top(places, column, n=1):
    ranked = places[places["passes"] >= 3].sort_values(column, ascending=False)
    return [row for _, row in ranked.head(n).iterrows()]


# -- the planted features -------------------------------------------------------------------


def test_the_pothole_tops_jolts_bottoming_and_g(rigid):
    places = _places(rigid)
    for column in ("jolts_per_pass", "bottoming_per_pass", "max_g_level"):
        (top,) = _top(places, column)
        assert _near(top, "pothole"), (column, top["segment"])
    first = places.sort_values("rank").iloc[0]
    assert _near(first, "pothole")  # and it is the first place to grade


def test_the_rough_stretch_tops_roughness_before_it_is_graded(rigid):
    rows = pq.read_table(rigid / "fleet" / "road.parquet").to_pandas()
    day0 = rows[rows["day"] == "2024-03-04"].groupby("segment")
    sums = day0[["roughness_sq_sum", "roughness_n", "passes"]].sum()
    centres = day0[["x_m", "y_m"]].first()
    sums = sums[sums["passes"] >= 3]
    index = np.sqrt(sums["roughness_sq_sum"] / sums["roughness_n"])
    top = index.sort_values(ascending=False).index[:5]
    for segment in top:
        assert _near(centres.loc[segment], "rough"), segment


def test_grading_shows_as_the_rough_stretch_falling_the_day_after(rigid):
    rows = pq.read_table(rigid / "fleet" / "road.parquet").to_pandas()
    places = _places(rigid)
    rough = [r["segment"] for r in _top(places, "roughness_index", 5)]
    by_day = rows[rows["segment"].isin(rough)].groupby("day")
    sums = by_day[["roughness_sq_sum", "roughness_n"]].sum()
    index = np.sqrt(sums["roughness_sq_sum"] / sums["roughness_n"])
    before, after = index.loc["2024-03-04"], index.loc["2024-03-05"]
    assert after < 0.5 * before
    # The rest of the road did not change.
    rest = rows[~rows["segment"].isin(rough)].groupby("day")
    sums = rest[["roughness_sq_sum", "roughness_n"]].sum()
    other = np.sqrt(sums["roughness_sq_sum"] / sums["roughness_n"])
    assert other.loc["2024-03-05"] == pytest.approx(other.loc["2024-03-04"], rel=0.25)


def test_the_soft_patch_tops_the_rut_on_oil_sand(route, run, tmp_path):
    out = tmp_path / "oil"
    result = run("batch", route, "--out", out, "--road", "--ground", "oilsand", "-q", "-j", "1")
    assert result.exit_code == 0, result.output
    places = _places(out)
    (top,) = _top(places, "rut_depth_m")
    assert _near(top, "soft"), top["segment"]
    # The loading face, where the truck stands longest, is not road.
    lat, lon = synth_route.to_latlon(*synth_route.loop_xy(np.array([0.0])))
    x, y = _grid(lat[0], lon[0])
    near_face = np.hypot(places["x_m"] - x, places["y_m"] - y) <= 2 * SEGMENT
    assert places.loc[near_face, "rut_depth_m"].max() < 0.5 * top["rut_depth_m"]


# -- the files --------------------------------------------------------------------------------


def test_the_geojson_loads_with_shapely_and_every_feature_has_every_figure(rigid):
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import shape

    from haulcli.fleet.road import PLACE_COLUMNS

    data = json.loads((rigid / "fleet" / "road.geojson").read_text())
    assert data["type"] == "FeatureCollection"
    places = _places(rigid)
    assert len(data["features"]) >= len(places)
    for feature in data["features"]:
        polygon = shape(feature["geometry"])
        assert polygon.is_valid and polygon.geom_type == "Polygon"
        assert set(feature["properties"]) == set(PLACE_COLUMNS)
        lon, lat = polygon.centroid.x, polygon.centroid.y
        assert 56.9 < lat < 57.1 and -111.6 < lon < -111.4
    del shapely


def test_the_per_second_table_has_the_place_of_every_second(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    assert run("analyze", log, "--out", tmp_path).exit_code == 0
    seconds = pd.read_parquet(tmp_path / f"{log.stem}.seconds.parquet")
    assert list(seconds.columns[-4:]) == ["x_m", "y_m", "segment", "placed"]
    assert set(seconds["placed"].astype(str)) == {"fix"}  # the log's own GPS: every one a fix
    frame = pd.read_csv(log)
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32612", always_xy=True).transform(
        frame["Longitude"].to_numpy(), frame["Latitude"].to_numpy()
    )
    lf = seconds[seconds["position"] == "LF"]
    np.testing.assert_allclose(lf["x_m"].to_numpy(), x, atol=1e-6)
    np.testing.assert_allclose(lf["y_m"].to_numpy(), y, atol=1e-6)
    cells = [f"{int(a // SEGMENT)}:{int(b // SEGMENT)}" for a, b in zip(x, y, strict=True)]
    assert lf["segment"].astype(str).tolist() == cells
    summary = json.loads((tmp_path / f"{log.stem}.summary.json").read_text())
    assert summary["parameters"]["crs"] == "EPSG:32612"
    assert summary["parameters"]["location"] == "geo"
    assert summary["quality"]["unplaced_seconds"] == 0


def test_the_road_table_does_not_depend_on_the_chunk_size(route, monkeypatch, tmp_path):
    from haulcli import jobs, profiles
    from haulcli.pipeline import Options

    log = sorted(route.rglob("*.csv"))[0]
    truck = profiles.load_truck("cat-797b")
    tables = []
    for rows in (997, 50_000):
        monkeypatch.setattr(readers, "BATCH_ROWS", rows)
        out = tmp_path / str(rows)
        jobs.analyze_log(str(log), out, truck, Options(), jobs.ReadOptions(), "none")
        tables.append(pd.read_parquet(out / f"{log.stem}.road.parquet"))
    pd.testing.assert_frame_equal(tables[0], tables[1])


# -- positions given other ways ----------------------------------------------------------------


def test_a_position_file_gives_what_the_gps_columns_give(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    frame = pd.read_csv(log)
    bare = tmp_path / "bare.csv"
    frame.drop(columns=["Latitude", "Longitude"]).to_csv(bare, index=False)
    fixes = tmp_path / "fixes.csv"
    # A GPS logger of its own: other headers, every other second, half a second off.
    pd.DataFrame(
        {
            "GPS Time": pd.to_datetime(frame["ReadTime"]).iloc[::2] + pd.Timedelta("500ms"),
            "GPS Lat": frame["Latitude"].iloc[::2],
            "GPS Lon": frame["Longitude"].iloc[::2],
        }
    ).to_csv(fixes, index=False)
    a, b = tmp_path / "gps", tmp_path / "file"
    assert run("analyze", log, "--out", a, "--seconds", "none").exit_code == 0
    result = run("analyze", bare, "--out", b, "--seconds", "none", "--positions", fixes)
    assert result.exit_code == 0, result.output
    gps = pd.read_parquet(a / f"{log.stem}.road.parquet")
    joined = pd.read_parquet(b / "bare.road.parquet")
    # Each second takes the fix nearest in time (a pair of seconds shares one), so every
    # second is placed and the cells agree but for seconds on a cell's edge. Passes are
    # fewer: the GPS noise of a track along a cell's edge (the bottom straight here)
    # makes one-second visits of the next cell, and half the fixes make half of those.
    assert joined["seconds"].sum() == gps["seconds"].sum()
    assert 0.7 * gps["passes"].sum() < joined["passes"].sum() <= gps["passes"].sum()
    same = gps.merge(joined, on=["segment", "heading", "leg", "day"], suffixes=("", "_f"))
    assert same["seconds"].sum() > 0.9 * gps["seconds"].sum()


def test_the_position_file_join_is_exact_where_the_fixes_are_the_log_s(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    frame = pd.read_csv(log)
    bare = tmp_path / "bare.csv"
    frame.drop(columns=["Latitude", "Longitude"]).to_csv(bare, index=False)
    fixes = tmp_path / "fixes.parquet"
    frame[["ReadTime", "Latitude", "Longitude"]].to_parquet(fixes)
    a, b = tmp_path / "gps", tmp_path / "file"
    assert run("analyze", log, "--out", a, "--seconds", "none").exit_code == 0
    assert (
        run("analyze", bare, "--out", b, "--seconds", "none", "--positions", fixes).exit_code == 0
    )
    gps = pd.read_parquet(a / f"{log.stem}.road.parquet")
    joined = pd.read_parquet(b / "bare.road.parquet")
    pd.testing.assert_frame_equal(gps, joined)


def test_unplaced_seconds_are_counted_and_never_placed(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    frame = pd.read_csv(log)
    blank = np.zeros(len(frame), bool)
    blank[1000:1300] = True  # five minutes without a fix: a tunnel, a receiver reset
    frame.loc[blank, ["Latitude", "Longitude"]] = np.nan
    holed = tmp_path / "holed.csv"
    frame.to_csv(holed, index=False)
    result = run("analyze", holed, "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "holed.summary.json").read_text())
    assert summary["quality"]["unplaced_seconds"] == 300
    kinds = {p["kind"]: p for p in summary["problems"]}
    assert "300 seconds without a position" in kinds["unplaced"]["message"]
    # Counted as the warnings are (seen: printed, but "0 warnings" in the summary).
    assert summary["quality"]["problems"]["unplaced"] == 300
    assert summary["quality"]["warnings"] >= 300
    assert " 300 warnings" in result.output
    seconds = pd.read_parquet(tmp_path / "out" / "holed.seconds.parquet")
    lf = seconds[seconds["position"] == "LF"].reset_index(drop=True)
    assert lf.loc[blank, "x_m"].isna().all() and lf.loc[blank, "segment"].isna().all()
    assert lf.loc[~blank, "segment"].notna().all()
    road = pd.read_parquet(tmp_path / "out" / "holed.road.parquet")
    full = tmp_path / "full"
    assert run("analyze", log, "--out", full, "--seconds", "none").exit_code == 0
    whole = pd.read_parquet(full / f"{log.stem}.road.parquet")
    on_road_blank = whole["seconds"].sum() - road["seconds"].sum()
    assert 0 < on_road_blank <= 300


def test_x_y_on_a_named_grid_give_the_same_segments_as_gps(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    frame = pd.read_csv(log)
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32612", always_xy=True).transform(
        frame.pop("Longitude").to_numpy(), frame.pop("Latitude").to_numpy()
    )
    frame["Easting (m)"], frame["Northing (m)"] = x, y
    grid = tmp_path / "grid.csv"
    frame.to_csv(grid, index=False)
    a, b = tmp_path / "gps", tmp_path / "grid"
    assert run("analyze", log, "--out", a, "--seconds", "none").exit_code == 0
    result = run("analyze", grid, "--out", b, "--seconds", "none", "--crs", "EPSG:32612")
    assert result.exit_code == 0, result.output
    gps = pd.read_parquet(a / f"{log.stem}.road.parquet")
    on_grid = pd.read_parquet(b / "grid.road.parquet")
    pd.testing.assert_frame_equal(gps, on_grid)


def test_without_positions_the_road_is_the_distance_along_the_cycle(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    bare = tmp_path / "bare.csv"
    pd.read_csv(log).drop(columns=["Latitude", "Longitude"]).to_csv(bare, index=False)
    assert run("analyze", bare, "--out", tmp_path / "none", "--seconds", "none").exit_code == 0
    assert not (tmp_path / "none" / "bare.road.parquet").exists()
    result = run("analyze", bare, "--out", tmp_path / "d", "--seconds", "none", "--road")
    assert result.exit_code == 0, result.output
    road = pd.read_parquet(tmp_path / "d" / "bare.road.parquet")
    assert {"distance_m", "segment", "leg"} <= set(road.columns)
    loaded = road[road["leg"] == "loaded"]
    # The loaded leg runs from the loading point to the dump, half the loop.
    assert loaded["distance_m"].max() == pytest.approx(synth_route.LOOP_M / 2, abs=150)
    # The pothole lies 600 m from the loading point.
    top = loaded[loaded["passes"] >= 3].sort_values("jolts", ascending=False).iloc[0]
    assert top["distance_m"] == pytest.approx(600, abs=3 * SEGMENT)


def test_a_log_nobody_here_made_is_placed_second_by_second(tmp_path, run):
    """Held-out data: the independent generator's log, given a GPS track in another
    hemisphere and a local grid's zone."""
    log = tmp_path / "held.csv"
    frame, _ = heldout.make_log(11, cycles=3, empty_kpa=4200, payload_t=240)
    n = len(frame)
    t = np.arange(n)
    frame["Lat"] = -23.36 + 0.004 * np.sin(2 * np.pi * t / 900)  # the Pilbara
    frame["Lng"] = 119.73 + 0.006 * np.cos(2 * np.pi * t / 900)
    heldout.write_csv(frame, log)
    result = run("analyze", log, "--out", tmp_path / "out", "--seconds", "csv")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "held.summary.json").read_text())
    assert summary["parameters"]["crs"] == "EPSG:32750"  # UTM 50 south
    seconds = pd.read_csv(tmp_path / "out" / "held.seconds.csv")
    assert seconds["segment"].notna().all()
    assert (tmp_path / "out" / "held.road.parquet").exists()


# -- the index and the errors ---------------------------------------------------------------


def test_the_roughness_index_does_not_grow_with_the_load_and_falls_with_speed():
    rng = np.random.default_rng(0)
    base = 6000 + 300 * rng.normal(size=(500, 4))
    heavy = 2.5 * base
    speed = np.full(499, 20.0)
    light_r = roughness(base[1:], base[:-1], speed)
    heavy_r = roughness(heavy[1:], heavy[:-1], speed)
    np.testing.assert_allclose(light_r, heavy_r, rtol=1e-12)
    fast = roughness(base[1:], base[:-1], 4 * speed)
    np.testing.assert_allclose(fast, light_r / 2, rtol=1e-12)
    assert np.all(np.isnan(roughness(base[1:], base[:-1], np.zeros(499))))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--crs", "EPSG:4326"], "is not projected"),
        (["--crs", "EPSG:99999999"], "not a coordinate reference system"),
        (["--segment", "0"], "--segment 0"),
        (["--positions", "nowhere.csv"], "no such file"),
        (["--positions-tolerance", "0"], "--positions-tolerance 0"),
    ],
)
def test_wrong_road_options_are_usage_errors(route, run, tmp_path, args, message):
    log = sorted(route.rglob("*.csv"))[0]
    result = run("analyze", log, "--out", tmp_path / "out", *args)
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert not (tmp_path / "out" / f"{log.stem}.summary.json").exists()


def test_a_position_file_without_positions_is_refused(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    fixes = tmp_path / "fixes.csv"
    fixes.write_text("time,speed\n2024-03-04T06:00:00Z,3\n")
    result = run("analyze", log, "--out", tmp_path / "out", "--positions", fixes)
    assert result.exit_code == 2
    assert "expected a time column and latitude/longitude or x/y columns" in result.output
    assert "(columns: time, speed)" in result.output


def test_road_on_a_folder_without_road_tables_says_how_to_make_them(run, tmp_path):
    result = run("road", tmp_path)
    assert result.exit_code == 1
    assert "no <stem>.road.parquet" in result.output
    assert "--road" in result.output


def test_road_ranks_an_analyze_folder_too(route, run, tmp_path):
    for log in sorted(route.rglob("*.csv")):
        assert (
            run("analyze", log, "--out", tmp_path / log.parent.name, "--seconds", "none").exit_code
            == 0
        )
    result = run("road", tmp_path, "--top", "3")
    assert result.exit_code == 0, result.output
    assert "Road segments to grade first" in result.output
    places = _places(tmp_path)
    assert _near(places.sort_values("rank").iloc[0], "pothole")
    assert places["trucks"].max() == 2  # no fleet/logs.csv: the logs' names, T01 and T02
    result = run("road", tmp_path, "--json")
    assert json.loads(result.stdout)["top"][0]["rank"] == 1


@pytest.mark.skipif(not HAVE_DASK, reason="dask.distributed is not installed")
def test_the_pool_and_dask_give_identical_road_tables(route, rigid, run, tmp_path, dask_scheduler):
    out = tmp_path / "dask"
    dask = ("--executor", "dask", "--scheduler", dask_scheduler)
    result = run("batch", route, "--out", out, "--road", *dask, "-q")
    assert result.exit_code == 0, result.output
    for name in ("road.parquet", "road.csv", "road.geojson"):
        assert (out / "fleet" / name).read_bytes() == (rigid / "fleet" / name).read_bytes(), name


@pytest.fixture(scope="module")
def rigid_report(rigid, tmp_path_factory):
    """The fleet's report of the rigid batch, drawn once with ``report -q``: the result
    and the warnings raised while drawing it (read by the tests below, never changed).
    The report is of a copy of the batch's ``fleet/`` alone: the road's page and figures
    are the subject, not the logs' reports (drawn and tested in test_reports.py)."""
    import shutil
    import warnings

    from typer.testing import CliRunner

    from haulcli.cli import app

    batch = tmp_path_factory.mktemp("rigid_fleet")
    shutil.copytree(rigid / "fleet", batch / "fleet")
    out = tmp_path_factory.mktemp("rigid_report")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = CliRunner().invoke(app, ["report", str(batch), "--out", str(out), "-q"])
    return out, result, caught


def test_the_fleet_report_has_the_map_and_the_ranked_table(rigid_report):
    tmp_path, result, _ = rigid_report
    assert result.exit_code == 0, result.output
    html = (tmp_path / "fleet.report.html").read_text()
    assert 'id="road"' in html and "Where to send the grader" in html
    assert (tmp_path / "fleet.road-map.png").stat().st_size > 20_000
    assert (tmp_path / "fleet.road-trend.png").exists()


def test_report_quiet_is_silent(rigid_report):
    """Seen: ``report -q`` printed matplotlib's "Ignoring fixed y limits to fulfill fixed
    data aspect" four times, drawing the road map."""
    _, result, caught = rigid_report
    assert result.exit_code == 0 and result.output == ""
    assert [str(w.message) for w in caught if "matplotlib" in w.filename] == []


def test_the_api_gives_the_road_table(route):
    import haulcli

    log = sorted(route.rglob("*.csv"))[0]
    result = haulcli.analyze(log, seconds=False, segment_m=50.0)
    road = result.road.to_pandas()
    assert result.summary["parameters"]["segment_m"] == 50.0
    assert (road["x_m"] % 50 == 25).all()
    assert haulcli.analyze(log, seconds=False, road=False).road is not None  # GPS: always


def test_without_a_speed_channel_the_speed_comes_from_the_fixes(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    bare = tmp_path / "nospeed.csv"
    pd.read_csv(log).drop(columns=["Ground Speed"]).to_csv(bare, index=False)
    a, b = tmp_path / "speed", tmp_path / "fixes"
    assert run("analyze", log, "--out", a, "--seconds", "none").exit_code == 0
    assert run("analyze", bare, "--out", b, "--seconds", "none").exit_code == 0
    with_speed = pd.read_parquet(a / f"{log.stem}.road.parquet")
    from_fixes = pd.read_parquet(b / "nospeed.road.parquet")
    # GPS noise of 1.5 m a fix: over the 5-fix window the speed is within a km/h or two.
    for column in ("moving_s", "passes"):
        assert from_fixes[column].sum() == pytest.approx(with_speed[column].sum(), rel=0.1)
    mean = from_fixes["speed_sum_kmh"].sum() / from_fixes["moving_s"].sum()
    assert mean == pytest.approx(
        with_speed["speed_sum_kmh"].sum() / with_speed["moving_s"].sum(), rel=0.1
    )


def test_the_road_table_says_what_its_segments_are(route, run, tmp_path):
    log = sorted(route.rglob("*.csv"))[0]
    bare = tmp_path / "bare.csv"
    pd.read_csv(log).drop(columns=["Latitude", "Longitude"]).to_csv(bare, index=False)
    assert (
        run("analyze", bare, "--out", tmp_path / "d", "--seconds", "none", "--road").exit_code == 0
    )
    result = run("road", tmp_path / "d")
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())  # the title wraps to the table's width
    assert "distance along the cycle" in text and "local grid" not in text
    assert "rut" not in text  # rigid ground: no rut column, none in the caption


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_a_truck_twice_or_half_as_heavy_reads_the_same_road(route, run, tmp_path, scale):
    # Not only the sample's truck: every pressure scaled (another truck, another charge)
    # gives the same passes, roughness and jolts, segment by segment; only what the
    # profile's stroke makes of the pressures (bottoming) may differ.
    log = sorted(route.rglob("*.csv"))[0]
    frame = pd.read_csv(log)
    struts = [c for c in frame.columns if "Suspension Cylinder" in c]
    frame[struts] = frame[struts] * scale
    scaled = tmp_path / "scaled.csv"
    frame.to_csv(scaled, index=False)
    a, b = tmp_path / "a", tmp_path / "b"
    assert run("analyze", log, "--out", a, "--seconds", "none").exit_code == 0
    assert run("analyze", scaled, "--out", b, "--seconds", "none").exit_code == 0
    one = pd.read_parquet(a / f"{log.stem}.road.parquet")
    two = pd.read_parquet(b / "scaled.road.parquet")
    keys = ["segment", "heading", "leg", "day", "passes", "seconds", "moving_s", "jolts"]
    pd.testing.assert_frame_equal(one[keys], two[keys])
    np.testing.assert_allclose(two["roughness_sq_sum"], one["roughness_sq_sum"], rtol=1e-9)


def test_a_rough_stretch_is_one_place_and_the_pothole_beside_it_the_next():
    """Twelve neighbouring 25 m cells of a rough stretch along a diagonal road (priority
    about 3.4) and a pothole 1.5 km away (3.1): the grader list's second place is the
    pothole, not the stretch's thirteenth segment; a lone segment is a place of its own."""
    import pandas as pd

    from haulcli.fleet.road import stretches

    steps = np.arange(12)
    rough = pd.DataFrame(
        {
            "x_m": 1000.0 + 25.0 * steps,
            "y_m": 2000.0 + 25.0 * (steps // 2),  # one cell up every second cell
            "priority": 3.44 - 0.01 * steps,
        }
    )
    pothole = pd.DataFrame({"x_m": [2500.0], "y_m": [2000.0], "priority": [3.07]})
    faint = pd.DataFrame({"x_m": [1312.0], "y_m": [2150.0], "priority": [1.2]})  # on its own
    low = pd.DataFrame({"x_m": [1025.0], "y_m": [2025.0], "priority": [1.0]})  # beside, faint
    unranked = pd.DataFrame({"x_m": [0.0], "y_m": [0.0], "priority": [np.nan]})
    places = pd.concat([rough, pothole, faint, low, unranked]).sort_values(
        "priority", ascending=False, na_position="last"
    )
    places = places.reset_index(drop=True)
    head = stretches(places, 25.0)
    first = head == np.arange(len(places))
    assert list(places["priority"][first]) == [3.44, 3.07, 1.2, 1.0]
    assert (head[:13][places["priority"][:13] > 3.1] == 0).all()  # the stretch: one place
    assert head[-1] == -1  # no priority, no place


def test_road_csv_writes_numbers_by_the_precision_rule(rigid):
    """Seen: road.csv wrote 6 significant digits (``%.6g``), not the rule every other
    CSV follows. Each number cell has at most the decimals contract.csv_digits gives
    its column (coordinates to 0.1 m and 1e-7 degree), and no exponent form."""
    import csv

    from haulcli.contract import csv_digits

    coordinates = {"x_m": 1, "y_m": 1, "distance_m": 1, "lon": 7, "lat": 7}
    with open(rigid / "fleet" / "road.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    checked = 0
    for row in rows:
        for column, cell in row.items():
            try:
                float(cell)
            except ValueError:
                continue
            digits = coordinates.get(column, csv_digits(column))
            if digits is None:
                continue
            assert "e" not in cell.lower(), (column, cell)
            decimals = len(cell.partition(".")[2])
            assert decimals <= digits, (column, cell, digits)
            checked += 1
    assert checked > len(rows)


def _road_figures(out):
    from haulcli.reports import build, figures

    road = build.read_fleet(out / "fleet")["road"]
    meta = {"log": "fleet"}
    made = figures.road_map(road["places"], road["grid"], meta, roads=road.get("roads"))
    return road, made, figures.road_trend(road["rows"], road["places"], meta)


def test_the_road_map_numbers_the_pothole_first_and_the_trend_shows_the_grading(rigid):
    """The map's priority panel puts its "1" on the planted pothole (the first place to
    grade); the day-by-day figure's lines, which its caption says fall where a grader
    worked, fall on the rough stretch graded from day 1 (to under half)."""
    road, road_map, trend = _road_figures(rigid)
    places = road["places"]
    cx, cy = np.nanmean(places["x_m"].to_numpy(float)), np.nanmean(places["y_m"].to_numpy(float))
    priority = next(ax for ax in road_map.axes if ax.get_title().startswith("priority"))
    (first,) = [t for t in priority.texts if t.get_text() == "1"]
    assert _near({"x_m": first.xy[0] + cx, "y_m": first.xy[1] + cy}, "pothole")
    assert "a grader's work shows as a fall" in " ".join(t.get_text() for t in trend.texts)
    lines = [line for line in trend.axes[0].get_lines() if len(line.get_ydata()) == 2]
    assert lines
    fell = [float(y[1]) < 0.5 * float(y[0]) for y in (line.get_ydata() for line in lines)]
    assert sum(fell) >= len(lines) - 1  # the roughest segments: the graded stretch
