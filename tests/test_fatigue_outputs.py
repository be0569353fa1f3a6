"""Fatigue in the outputs (issue 22): rainflow cycles and damage per strut and frame, per
haul cycle, per state, per log and per truck, against fatpack-based counting of the
per-second table's own series; independent of the chunks; scaling as k^m; labelled."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import cases
from hypothesis import given, settings
from hypothesis import strategies as st

from haulcli import contract
from haulcli.io import readers
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.models import fatigue
from haulcli.models.fatigue import RainflowCounter, count_cycles, load_series
from haulcli.pipeline import Options
from haulcli.pipeline.fatigue import FatigueTally, segment_cycles, segment_reversals
from haulcli.profiles import POSITIONS, load_truck
from haulcli.synth import cycles as synth

TRUCK = load_truck()
CURVE = TRUCK.fatigue
HAVE_DASK = importlib.util.find_spec("distributed") is not None
LABEL = "relative damage index"


def _analyze(log: Path, out: Path, fmt: str = "parquet", **options):
    result = analyze_log(str(log), out, TRUCK, Options(**options), ReadOptions(), fmt)
    assert not result.failed, result.problems.listed
    return result


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    """Four cycles with a missing sample, a repeated second and a gap."""
    path = tmp_path_factory.mktemp("fatigue") / "mixed.csv"
    synth.write(path, 4, 3, scenario="mixed", faults=("missing-sample", "duplicate-time", "gap"))
    return path


@pytest.fixture(scope="module")
def analyzed(log, tmp_path_factory):
    """The log analyzed with the cycle columns: (out folder, per-second forces by
    second (LF..RR, NaN where a sample is invalid), each second's cycle and state)."""
    out = tmp_path_factory.mktemp("fatigue-out")
    _analyze(log, out, cycle_columns=True)
    seconds = pd.read_parquet(out / f"{log.stem}.seconds.parquet")
    forces = seconds.pivot(index="time", columns="position", values="strut_force_kn")
    forces = forces[list(POSITIONS)]
    states = seconds.groupby("time")[["cycle", "state"]].first().loc[forces.index]
    return out, forces, states.reset_index(drop=True)


def _damage(out: Path, stem: str) -> pd.DataFrame:
    return pq.read_table(out / f"{stem}.damage.parquet").to_pandas()


def _close(a, b, rel=1e-9):
    return a == pytest.approx(b, rel=rel, abs=1e-300)


#: A damage or moment of the summary: to 6 significant digits (the precision rule), so
#: within 5e-6 of it, and a ratio of two such within 1e-5.
SUMMARY_REL = 1e-5


# -- the counting primitive --------------------------------------------------------------


def _rows(ranges, means):
    return sorted(zip(np.round(ranges, 9).tolist(), np.round(means, 9).tolist(), strict=True))


@settings(max_examples=cases(60))
@given(
    st.lists(
        st.lists(st.integers(-20, 20), min_size=1, max_size=40).map(
            lambda v: np.cumsum(v) if len(v) % 2 else np.asarray(v)
        ),
        min_size=1,
        max_size=6,
    ),
    st.integers(0, 5),
)
def test_segments_counted_at_once_are_each_counted_on_its_own(parts, passes):
    """Each segment's full cycles and residue are RainflowCounter's on that segment,
    however few passes the vectorised rule gets before fatpack takes over."""
    values = np.concatenate([np.asarray(p, float) for p in parts])
    segments = np.repeat(np.arange(len(parts)) * 2, [len(p) for p in parts])
    pairs, pair_seg, residue, residue_seg = segment_cycles(values, segments, passes=passes)
    rev, rev_seg = segment_reversals(values, segments)
    for i, part in enumerate(parts):
        counter = RainflowCounter().update(np.asarray(part, float))
        cycles = counter.finish()
        full = cycles.counts == 1.0
        mine = pairs[pair_seg == 2 * i]
        got = _rows(np.abs(mine[:, 1] - mine[:, 0]), 0.5 * (mine[:, 0] + mine[:, 1]))
        assert got == _rows(cycles.ranges[full], cycles.means[full])
        assert np.array_equal(residue[residue_seg == 2 * i], counter.residue)
        assert np.array_equal(rev[rev_seg == 2 * i], fatigue.reversals(part))


def test_a_long_series_counted_at_once_is_fatpacks_count():
    rng = np.random.default_rng(22)
    y = np.round(1000 + np.cumsum(rng.normal(0, 30, 50_000)) * 0.2 + rng.normal(0, 50, 50_000), 1)
    pairs, _, residue, _ = segment_cycles(y, np.zeros(len(y), int))
    import fatpack

    full, rest = fatpack.find_rainflow_cycles(fatigue.reversals(y))
    assert _rows(np.abs(pairs[:, 1] - pairs[:, 0]), pairs.mean(axis=1)) == _rows(
        np.abs(full[:, 1] - full[:, 0]), full.mean(axis=1)
    )
    assert np.array_equal(residue, rest)


def test_the_contract_names_the_models_series():
    assert contract.FATIGUE_SERIES == fatigue.SERIES


# -- the log's outputs against the per-second table -----------------------------------------


def test_the_log_counts_are_the_per_second_series_counted_directly(analyzed, log):
    out, forces, _ = analyzed
    loads = load_series(forces.to_numpy())
    summary = json.loads((out / f"{log.stem}.summary.json").read_text())["fatigue"]
    damage = _damage(out, log.stem)
    whole = damage[damage["cycle"].isna()].set_index("series")
    for name, values in loads.items():
        cycles = count_cycles(values)
        assert cycles.total > 100
        assert whole.loc[name, "cycles"] == cycles.total
        assert whole.loc[name, "seconds"] == np.isfinite(values).sum()
        assert _close(whole.loc[name, "damage"], CURVE.damage(cycles))
        seconds = int(np.isfinite(values).sum())
        eq = CURVE.equivalent_range(cycles, seconds)
        assert _close(whole.loc[name, "equivalent_range_kn"], eq)
        assert _close(whole.loc[name, "largest_range_kn"], cycles.ranges.max())
        block = summary["series"][name]
        assert block["cycles"] == cycles.total
        assert _close(block["damage"], CURVE.damage(cycles), SUMMARY_REL)
        assert block["equivalent_range_kn"] == pytest.approx(eq, abs=0.005)  # to 0.01 kN
        moment = float(np.sum(cycles.counts * cycles.ranges**3))
        assert _close(block["moment"], moment, SUMMARY_REL)


def test_each_cycle_and_state_is_its_seconds_counted_on_their_own(analyzed, log):
    out, forces, states = analyzed
    loads = load_series(forces.to_numpy())
    damage = _damage(out, log.stem)
    table = pq.read_table(out / f"{log.stem}.cycles.parquet").to_pandas()
    assert len(table) == states["cycle"].nunique() >= 4
    checked = 0
    for number in table["cycle"]:
        mine = (states["cycle"] == number).to_numpy()
        row = table[table["cycle"] == number].iloc[0]
        for name, values in loads.items():
            cycles = count_cycles(values[mine])
            assert _close(row[f"damage_{name}"], CURVE.damage(cycles))
            seconds = int(np.isfinite(values[mine]).sum())
            assert _close(row[f"eq_range_{name}_kn"], CURVE.equivalent_range(cycles, seconds))
            whole = damage[
                (damage["cycle"] == number) & damage["state"].isna() & (damage["series"] == name)
            ]
            assert len(whole) == 1 and whole["cycles"].iloc[0] == cycles.total
            for state in states.loc[mine, "state"].unique():
                both = mine & (states["state"] == state).to_numpy()
                cycles = count_cycles(values[both])
                got = damage[
                    (damage["cycle"] == number)
                    & (damage["state"] == state)
                    & (damage["series"] == name)
                ]
                assert len(got) == 1
                assert got["cycles"].iloc[0] == cycles.total
                assert _close(got["damage"].iloc[0], CURVE.damage(cycles))
                checked += 1
    assert checked > 60


def test_the_parts_add_up_to_at_most_the_whole(analyzed, log):
    """A log counted whole joins its cycles' residues into larger cycles, so its damage
    is at least its cycles' damages summed (and a cycle's at least its states'); the
    full cycles of the parts are all the whole's, so the difference is small."""
    out, _, _ = analyzed
    damage = _damage(out, log.stem)
    whole = damage[damage["cycle"].isna()].set_index("series")["damage"]
    cycles = damage[damage["cycle"].notna() & damage["state"].isna()]
    states = damage[damage["state"].notna()]
    summed = cycles.groupby("series")["damage"].sum()
    for name in fatigue.SERIES:
        assert summed[name] <= whole[name] * (1 + 1e-12)
        assert summed[name] >= 0.2 * whole[name]
    per_cycle = cycles.set_index(["cycle", "series"])["damage"]
    by_states = states.groupby(["cycle", "series"])["damage"].sum()
    assert (by_states <= per_cycle.loc[by_states.index] * (1 + 1e-12)).all()
    seconds = cycles.groupby("series")["seconds"].sum()
    log_seconds = damage[damage["cycle"].isna()].set_index("series")["seconds"]
    assert (seconds.loc[log_seconds.index] == log_seconds).all()


def test_the_rainflow_file_is_the_logs_rainflow_matrix(analyzed, log):
    out, forces, _ = analyzed
    table = pq.read_table(out / f"{log.stem}.rainflow.parquet").to_pandas()
    assert list(table.columns) == list(
        ("series", "range_lo", "range_hi", "mean_lo", "mean_hi", "count", "damage")
    )
    for name, values in load_series(forces.to_numpy()).items():
        cycles = count_cycles(values)
        expected = pd.DataFrame(fatigue.rainflow_matrix(cycles, 100.0, 500.0))
        mine = table[table["series"] == name].reset_index(drop=True)
        columns = ["range_lo", "range_hi", "mean_lo", "mean_hi", "count"]
        pd.testing.assert_frame_equal(mine[columns], expected[columns])
        assert _close(mine["damage"].sum(), CURVE.damage(cycles))


def test_the_distance_is_the_speed_integrated_without_the_gaps(analyzed, log):
    out, forces, _ = analyzed
    raw = pd.read_csv(log).drop_duplicates("ReadTime")
    raw.index = pd.to_datetime(raw["ReadTime"], utc=True)
    summary = json.loads((out / f"{log.stem}.summary.json").read_text())
    km = summary["fatigue"]["km"]
    times = forces.index
    speed = raw["Ground Speed"].reindex(times).to_numpy(float)
    step = np.diff((times - times[0]).total_seconds().to_numpy(), prepend=np.nan)
    assert (step > 5).any()  # the gap: nothing is added across it
    fresh = (step > 0) & (step <= 5) & np.isfinite(speed)
    # The summary gives the distance to 0.1 m.
    assert km == pytest.approx(np.sum(speed[fresh] / 3.6 * step[fresh]) / 1000, abs=5e-5)
    damage = _damage(out, log.stem)
    cycles = damage[damage["cycle"].notna() & damage["state"].isna() & (damage["series"] == "LF")]
    assert cycles["distance_km"].sum() == pytest.approx(km, abs=5e-5)
    block = summary["fatigue"]["series"]["LR"]
    assert _close(block["damage_per_km"], block["damage"] / km, SUMMARY_REL)
    tonnes = summary["fatigue"]["tonnes"]
    assert tonnes == pytest.approx(summary["cycles"]["payload"]["mean_t"] * 4, rel=0.3)
    assert _close(block["damage_per_t"], block["damage"] / tonnes, SUMMARY_REL)


# -- independent of the chunks --------------------------------------------------------------


def _outputs(out: Path, stem: str) -> dict:
    summary = json.loads((out / f"{stem}.summary.json").read_text())
    return {
        "damage": (out / f"{stem}.damage.parquet").read_bytes(),
        "rainflow": (out / f"{stem}.rainflow.parquet").read_bytes(),
        "cycles": (out / f"{stem}.cycles.csv").read_bytes(),
        "fatigue": summary["fatigue"],
    }


def test_the_fatigue_outputs_do_not_depend_on_the_chunk_size(log, tmp_path, monkeypatch):
    made = []
    for rows in (997, 250):  # chunks far shorter than a haul cycle
        monkeypatch.setattr(readers, "BATCH_ROWS", rows)
        _analyze(log, tmp_path / str(rows), "none")
        made.append(_outputs(tmp_path / str(rows), log.stem))
    monkeypatch.undo()
    _analyze(log, tmp_path / "whole", "none")
    made.append(_outputs(tmp_path / "whole", log.stem))
    assert made[0] == made[1] == made[2]


def test_a_tally_fed_second_by_second_gives_the_same_counts():
    """States that come late and in odd pieces, cycles closed one by one."""
    rng = np.random.default_rng(4)
    n = 3000
    forces = 1500 + np.cumsum(rng.normal(0, 20, (n, 4)), axis=0) + rng.normal(0, 40, (n, 4))
    forces[rng.random((n, 4)) < 0.02] = np.nan
    codes = np.repeat(rng.integers(0, 6, 60), 50).astype(np.int8)
    rows = np.repeat(np.arange(12), 250)
    seconds = np.arange(n, dtype=float)

    def tally(step_add, step_take):
        t = FatigueTally(CURVE, 5.0)
        taken = 0
        for a in range(0, n, step_add):
            t.add(
                seconds[a : a + step_add],
                forces[a : a + step_add],
                np.full(len(seconds[a : a + step_add]), 20.0),
            )
            upto = min(a + step_add - step_take, n)
            if upto > taken:
                t.take(codes[taken:upto], rows[taken:upto])
                taken = upto
        t.take(codes[taken:], rows[taken:], final=True)
        return t

    one, other = tally(n, 1), tally(37, 111)
    for f in ("seconds", "cycles", "damage", "moment", "largest_range_kn"):
        assert np.array_equal(one.log_totals()[f], other.log_totals()[f])
    a, b = one.cycle_columns(), other.cycle_columns()
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)
    loads = load_series(forces)
    for j, (name, values) in enumerate(loads.items()):
        assert one.log_totals()["cycles"][j] == count_cycles(values).total
        for r in range(12):
            mine = rows == r
            assert _close(a[f"damage_{name}"][r], CURVE.damage(count_cycles(values[mine])))
    assert one.distance_km == pytest.approx(n * 20 / 3600 * (n - 1) / n, rel=1e-9)


# -- scaling, labels -----------------------------------------------------------------------


def test_pressures_scaled_by_k_scale_the_damage_by_k_to_the_m(log, tmp_path):
    raw = pd.read_csv(log, dtype=str)
    k = 1.2
    struts = [c for c in raw.columns if "Suspension Cylinder" in c]
    assert len(struts) == 4
    scaled = raw.copy()
    for column in struts:
        values = pd.to_numeric(raw[column], errors="coerce")
        scaled[column] = np.where(values.notna(), (values * k).map("{:.6f}".format), raw[column])
    path = tmp_path / "scaled.csv"
    scaled.to_csv(path, index=False)
    _analyze(log, tmp_path / "a", "none")
    _analyze(path, tmp_path / "b", "none")
    a = json.loads((tmp_path / "a" / f"{log.stem}.summary.json").read_text())["fatigue"]
    b = json.loads((tmp_path / "b" / "scaled.summary.json").read_text())["fatigue"]
    m = CURVE.exponent
    for name in fatigue.SERIES:
        x, y = a["series"][name], b["series"][name]
        assert x["seconds"] == y["seconds"] and x["cycles"] == y["cycles"]
        assert y["damage"] == pytest.approx(k**m * x["damage"], rel=SUMMARY_REL)
        assert y["moment"] == pytest.approx(k**m * x["moment"], rel=SUMMARY_REL)
        # each to 0.01 kN in the summary: k times one within k x 0.005 + 0.005
        eq = k * x["equivalent_range_kn"]
        assert y["equivalent_range_kn"] == pytest.approx(eq, abs=0.005 * (1 + k))


def test_the_built_in_curve_labels_every_damage_a_relative_index(analyzed, log):
    out, _, _ = analyzed
    summary = json.loads((out / f"{log.stem}.summary.json").read_text())
    assert summary["schema_version"] == contract.SCHEMA_VERSION
    block = summary["fatigue"]
    assert block["label"] == LABEL and block["curve"]["calibrated"] is False
    assert list(summary)[-3:] == ["fatigue", "problems", "outputs"]
    assert list(block["series"]) == list(fatigue.SERIES)
    for path in (out / f"{log.stem}.damage.parquet", out / f"{log.stem}.rainflow.parquet"):
        meta = pq.read_schema(path).metadata
        assert json.loads(meta[b"haulcli.fatigue"])["label"] == LABEL
    meta = pq.read_schema(out / f"{log.stem}.cycles.parquet").metadata
    assert meta[b"haulcli.damage_label"].decode() == LABEL
    header = (out / f"{log.stem}.cycles.csv").read_text().splitlines()[0].split(",")
    assert header[-12:] == list(contract.FATIGUE_CYCLE_COLUMNS)


def test_a_calibrated_curve_is_labelled_miner_damage(log, tmp_path):
    import dataclasses

    truck = dataclasses.replace(TRUCK, fatigue=dataclasses.replace(CURVE, calibrated=True))
    result = analyze_log(str(log), tmp_path, truck, Options(), ReadOptions(), "none")
    assert result.summary["fatigue"]["label"] == "Miner damage"


# -- the fleet ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fleet_logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fleet-logs")
    for name, cycles, seed in (("T01_a", 3, 1), ("T01_b", 2, 2), ("T02_a", 3, 3)):
        synth.write(folder / f"{name}.parquet", cycles, seed, scenario="haul")
    return folder


@pytest.fixture(scope="module")
def fleet(fleet_logs, tmp_path_factory):
    from typer.testing import CliRunner

    from haulcli.cli import app

    out = tmp_path_factory.mktemp("fleet-out")
    # One process: the subject is the fleet's sums, not the pool.
    args = ["batch", str(fleet_logs), "--out", str(out), "--truck-id-from", r"^(T\d+)",
            "--jobs", "1", "--report", "-q"]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    return out


def test_batch_writes_the_fleets_damage_per_truck_and_series(fleet):
    table = pq.read_table(fleet / "fleet" / "damage.parquet").to_pandas()
    assert list(table.columns) == [
        "scope", "truck_id", "series", "label", "logs", "seconds", "cycles",
        "largest_range_kn", "damage", "moment", "equivalent_range_kn", "tonnes", "km",
        "damage_per_t", "damage_per_km",
    ]  # fmt: skip
    assert set(table["label"]) == {LABEL}
    assert table[["scope", "truck_id"]].drop_duplicates().fillna("").values.tolist() == [
        ["truck", "T01"], ["truck", "T02"], ["fleet", ""],
    ]  # fmt: skip
    summaries = {
        p.name.split(".")[0]: json.loads(p.read_text())["fatigue"]
        for p in fleet.glob("*.summary.json")
    }
    mine = [summaries["T01_a"], summaries["T01_b"]]
    for name in fatigue.SERIES:
        row = table[(table["truck_id"] == "T01") & (table["series"] == name)].iloc[0]
        assert row["logs"] == 2
        assert row["damage"] == pytest.approx(sum(s["series"][name]["damage"] for s in mine))
        seconds = sum(s["series"][name]["seconds"] for s in mine)
        moment = sum(s["series"][name]["moment"] for s in mine)
        assert row["equivalent_range_kn"] == pytest.approx((moment / seconds) ** (1 / 3))
        km = sum(s["km"] for s in mine)
        assert row["damage_per_km"] == pytest.approx(row["damage"] / km)
        assert row["damage_per_t"] == pytest.approx(row["damage"] / sum(s["tonnes"] for s in mine))
        everyone = table[(table["scope"] == "fleet") & (table["series"] == name)].iloc[0]
        assert everyone["logs"] == 3
        assert everyone["damage"] == pytest.approx(
            sum(s["series"][name]["damage"] for s in summaries.values())
        )
    summary = json.loads((fleet / "fleet" / "summary.json").read_text())
    assert summary["fatigue"]["label"] == LABEL
    assert "damage.parquet" in summary["tables"]
    cycles = pq.read_table(fleet / "fleet" / "cycles.parquet", partitioning=None).to_pandas()
    assert cycles["damage_LR"].notna().all()


def test_the_reports_show_the_rainflow_histogram_and_the_damage_per_truck(fleet):
    for stem in ("T01_a", "T02_a"):
        png = fleet / f"{stem}.rainflow.png"
        assert png.stat().st_size > 20_000
        html = (fleet / f"{stem}.report.html").read_text()
        assert 'id="figure-rainflow"' in html and 'id="fatigue"' in html
        assert LABEL in html
        assert "| LR |" in (fleet / f"{stem}.report.md").read_text()
    png = fleet / "fleet.damage.png"
    assert png.stat().st_size > 20_000
    html = (fleet / "fleet.report.html").read_text()
    assert 'id="figure-damage"' in html and 'id="fatigue"' in html and LABEL in html


@pytest.mark.skipif(not HAVE_DASK, reason="dask.distributed is not installed")
def test_the_pool_and_dask_write_the_same_fleet_damage(
    fleet_logs, fleet, tmp_path, run, dask_scheduler
):
    out = tmp_path / "dask"
    result = run("batch", fleet_logs, "--out", out, "--truck-id-from", r"^(T\d+)",
                 "--executor", "dask", "--scheduler", dask_scheduler, "-q")  # fmt: skip
    assert result.exit_code == 0, result.output
    parts = [
        p.relative_to(fleet / "fleet")
        for p in (fleet / "fleet" / "cycles.parquet").rglob("*.parquet")
    ]
    for name in ("damage.parquet", *parts):
        assert (out / "fleet" / name).read_bytes() == (fleet / "fleet" / name).read_bytes()
    ours, theirs = (json.loads((o / "fleet" / "summary.json").read_text()) for o in (fleet, out))
    assert ours["fatigue"] == theirs["fatigue"]


# -- per road segment -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def route(tmp_path_factory):
    """One truck's 1.5 h on the sample route before grading, analyzed: its road rows and
    its summary."""
    from haulcli.synth import route as synth_route

    folder = tmp_path_factory.mktemp("route")
    (log,) = synth_route.write_route(folder / "logs", trucks=1, days=1, hours=1.5, seed=3,
                                     grading_day=1)  # fmt: skip
    result = _analyze(log, folder / "out", "none")
    return pq.read_table(folder / "out" / f"{log.stem}.road.parquet").to_pandas(), result.summary


def test_the_rough_stretch_costs_more_per_km_than_the_rest_of_the_empty_leg(route):
    from pyproj import Transformer

    from haulcli.synth import route as synth_route

    road, _ = route
    lo, hi = synth_route.FEATURES["rough"]
    lat, lon = synth_route.to_latlon(*synth_route.loop_xy(np.linspace(lo, hi, 100)))
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32612", always_xy=True).transform(lon, lat)
    near = [
        np.hypot(np.asarray(x) - r.x_m, np.asarray(y) - r.y_m).min() <= 1.5 * 25.0
        for r in road.itertuples()
    ]
    empty = road.assign(rough=near)[road["leg"] == "empty"]
    sums = empty.groupby("rough")[["distance_km", *(f"damage_{s}" for s in fatigue.SERIES)]].sum()
    assert sums["distance_km"].min() > 1.0  # km of both
    for name in fatigue.SERIES:
        per_km = sums[f"damage_{name}"] / sums["distance_km"]
        assert per_km[True] > 5 * per_km[False], name


def test_the_road_rows_add_up_to_the_log(route):
    """Every second of the route log with a speed is on the road, so the segments'
    distance is the log's; each pass counted alone does at most the log's damage."""
    road, summary = route
    block = summary["fatigue"]
    assert road["distance_km"].sum() == pytest.approx(block["km"], abs=5e-5)  # 0.1 m
    for name in fatigue.SERIES:
        total = road[f"damage_{name}"].sum()
        assert 0 < total <= block["series"][name]["damage"]


# -- a log faster than 1 Hz ------------------------------------------------------------------


@pytest.fixture(scope="module")
def fast_log(tmp_path_factory) -> tuple[Path, pd.DataFrame]:
    """A 10 Hz log: the 1 Hz sample cycle interpolated to 10 Hz with a 2.3 Hz road
    vibration on the struts that a 1 Hz log cannot see."""
    folder = tmp_path_factory.mktemp("fast")
    slow = folder / "slow.csv"
    synth.write(slow, 2, 5, scenario="haul")
    frame = pd.read_csv(slow)
    t = np.arange(len(frame))
    fine = np.arange(0, len(frame) - 1, 0.1)
    out = pd.DataFrame(
        {"ReadTime": pd.Timestamp(synth.START) + pd.to_timedelta(np.round(fine, 1), unit="s")}
    )
    rng = np.random.default_rng(1)
    for p in POSITIONS:
        column = synth.VIMS_HEADERS[p]
        base = np.interp(fine, t, frame[column].to_numpy(float))
        wobble = 0.04 * base * np.sin(2 * np.pi * 2.3 * fine + rng.uniform(0, 2 * np.pi))
        out[column] = np.round(base + wobble, 1)
    for column in ("Payload", "Ground Speed"):
        out[column] = np.round(np.interp(fine, t, frame[column].to_numpy(float)), 1)
    out["ReadTime"] = out["ReadTime"].dt.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
    path = folder / "fast.csv"
    out.to_csv(path, index=False)
    return path, out


def test_a_log_faster_than_1_hz_is_counted_at_its_own_rate(fast_log, tmp_path):
    path, frame = fast_log
    analyze_log(str(path), tmp_path, TRUCK, Options(), ReadOptions(resample="mean"), "parquet")
    forces = np.stack(
        [frame[synth.VIMS_HEADERS[p]].to_numpy(float) * TRUCK.strut(p).cylinder_area_m2
         for p in POSITIONS],
        axis=1,
    )  # fmt: skip
    summary = json.loads((tmp_path / "fast.summary.json").read_text())["fatigue"]
    for name, values in load_series(forces).items():
        cycles = count_cycles(values)  # the 10 Hz samples, counted directly
        assert summary["series"][name]["cycles"] == cycles.total
        assert _close(summary["series"][name]["damage"], CURVE.damage(cycles), SUMMARY_REL)
    # The per-second means see almost none of the 2.3 Hz vibration: counted at 1 Hz the
    # damage would be a small part of it.
    seconds = pd.read_parquet(tmp_path / "fast.seconds.parquet")
    per_second = seconds.pivot(index="time", columns="position", values="strut_force_kn")
    at_1_hz = count_cycles(load_series(per_second[list(POSITIONS)].to_numpy())["LR"])
    assert CURVE.damage(at_1_hz) < 0.5 * summary["series"]["LR"]["damage"]
    assert summary["series"]["LR"]["seconds"] == len(per_second)  # N_eq stays seconds
