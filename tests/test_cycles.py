"""Haul cycles from the log itself, against sample logs whose every cycle is known."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pandas as pd
import pytest
from helpers import wide_log
from numpy.testing import assert_allclose

from haulcli import contract
from haulcli.errors import HaulError
from haulcli.io import cycle_file, readers
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.models import suspension
from haulcli.pipeline import Options
from haulcli.pipeline.cycles import MAX_CYCLE_S, CycleTracker, balance
from haulcli.pipeline.cycles.levels import LEARN_MAX_S
from haulcli.pipeline.policy import verdict
from haulcli.profiles import POSITIONS, load_truck
from haulcli.reports.comparison import compare
from haulcli.synth import cycles as synth

TRUCK = load_truck()
CYCLES = 8
#: The profile fields the haul cycles use, all optional.
CYCLE_FIELDS = {
    "target_payload_t",
    "payload_calibration",
    "ideal_front_share",
    "ideal_left_share",
    "front_share_tolerance",
    "left_share_tolerance",
    "strut_band",
    "rated_tkph",
    "empty_pressure_kpa",
}


def _log(folder, scenario, seed, speed=True, cycles=CYCLES, suffix=".parquet"):
    """A sample log and its truth (one row per loading)."""
    name = f"{scenario}-{seed}-{'speed' if speed else 'nospeed'}"
    log, truth = folder / f"{name}{suffix}", folder / f"{name}.truth.csv"
    synth.write(log, cycles, seed, scenario=scenario, speed=speed, truth=truth)
    return log, pd.read_csv(truth)


def _analyze(log, out, fmt="none", **options):
    result = analyze_log(str(log), out, TRUCK, Options(**options), ReadOptions(), fmt)
    assert not result.failed
    return result, pd.read_parquet(out / f"{log.stem}.cycles.parquet")  # every digit


@pytest.fixture(scope="module", params=[True, False], ids=["speed", "no-speed"])
def mixed(request, tmp_path_factory):
    """Off-centre loads, overloads and a leaking LR strut, with and without speed."""
    folder = tmp_path_factory.mktemp("mixed")
    log, truth = _log(folder, "mixed", 11, request.param)
    result, cycles = _analyze(log, folder / "out")
    return result, cycles, truth


def _loads(cycles):
    """The cycles that begin with a loading, numbered as the truth numbers them."""
    return cycles[cycles.loading_s > 0].set_index("cycle")


def test_every_cycle_is_found_with_its_boundaries(mixed):
    _, cycles, truth = mixed
    loads = _loads(cycles)
    assert loads.index.tolist() == truth.cycle.tolist()
    found = pd.to_datetime(loads.start).to_numpy()
    known = pd.to_datetime(truth.loading_start).to_numpy()
    assert np.abs((found - known) / np.timedelta64(1, "s")).max() <= 2
    # Before the first loading and after the last: partial; every other cycle whole.
    assert cycles.partial.tolist() == [True] + [False] * (CYCLES - 1) + [True]
    assert cycles.cycle.tolist() == list(range(CYCLES + 1))


def test_payload_within_two_percent_on_every_whole_cycle(mixed):
    _, cycles, truth = mixed
    loads = _loads(cycles)
    whole = loads[~loads.partial]
    error = (
        100 * (whole.payload_t - truth.set_index("cycle").payload_t[whole.index]) / whole.payload_t
    )
    assert len(whole) == CYCLES - 1 and error.abs().max() < 2.0
    assert (whole.empty_reference == "cycle").all()


def test_pass_counts_are_exact_and_timed(mixed):
    _, cycles, truth = mixed
    loads = _loads(cycles)
    assert loads.passes.tolist() == truth.passes.tolist()
    for found, known in zip(loads.pass_times, truth.pass_seconds, strict=True):
        found = pd.to_datetime(found.split(";")).to_numpy()
        known = pd.to_datetime(known.split(";")).to_numpy()
        assert np.abs((found - known) / np.timedelta64(1, "s")).max() <= 1


def test_load_shares_and_placement(mixed):
    _, cycles, truth = mixed
    loads, known = _loads(cycles), truth.set_index("cycle")
    assert_allclose(loads.front_share, known.front_share, atol=0.02)
    assert_allclose(loads.left_share, known.left_share, atol=0.02)
    expected = known.placement.map(
        {
            "ok": "ok",
            "left": "left_heavy",
            "right": "right_heavy",
            "front": "front_heavy",
            "rear": "rear_heavy",
        }
    )
    assert loads.placement.tolist() == expected.tolist()
    assert (loads.peak_pitch_kn < 0).all()  # the rear struts carry more


def test_policy_verdict_per_load_and_over_the_log(mixed):
    result, cycles, truth = mixed
    loads = _loads(cycles)
    assert loads.policy.tolist() == [verdict(p, 345.0) for p in truth.payload_t]
    policy = result.summary["cycles"]["policy"]
    assert policy["loads"] == CYCLES and policy["verdict"] == "fail"
    assert "load_over_120" in policy["failed"]


def test_the_leaking_strut_is_flagged_and_the_healthy_ones_not(mixed):
    result, _, truth = mixed
    struts = result.summary["cycles"]["struts"]
    assert struts["LR"]["state"] in ("under-charged", "collapsed")
    assert {struts[p]["state"] for p in ("LF", "RF", "RR")} == {"ok"}
    evidence = struts["LR"]
    assert evidence["charge_ratio"] < 1 / 1.2
    assert evidence["last_charge_ratio"] < evidence["first_charge_ratio"]
    assert evidence["cycles"] == CYCLES


def test_onboard_payload_compared(mixed):
    result, cycles, truth = mixed
    loads = _loads(cycles)
    assert_allclose(loads.onboard_payload_t, truth.onboard_payload_t, rtol=2e-3)
    diff = 100 * (loads.payload_t - loads.onboard_payload_t) / loads.onboard_payload_t
    assert_allclose(loads.payload_diff_pct, diff, rtol=1e-9)
    assert abs(result.summary["cycles"]["payload"]["onboard_diff_pct"]) < 3


def test_log_counter_kept_and_compared(mixed):
    result, cycles, _ = mixed
    assert _loads(cycles).log_cycle.tolist() == list(range(1, CYCLES + 1))
    counter = result.summary["cycles"]["log_counter"]
    assert counter == {
        "steps": CYCLES,
        "loading_starts": CYCLES,
        "agreeing": CYCLES,
        "tolerance_s": 10,
    }


def test_states_add_up_and_speed_columns(mixed):
    result, cycles, _ = mixed
    states = [f"{s}_s" for s in contract.CYCLE_STATES]
    assert (cycles[states].sum(axis=1) == cycles.duration_s).all()
    speed = "speed" in result.summary["input"]["channels"]
    assert cycles.max_speed_kmh.notna().all() == speed
    assert cycles.tkph_LR.notna().all() == speed
    assert (_loads(cycles).dumping_s >= 4).all()


def test_healthy_struts_stay_ok(tmp_path):
    log, truth = _log(tmp_path, "haul", 5)
    result, cycles = _analyze(log, tmp_path / "out")
    assert {e["state"] for e in result.summary["cycles"]["struts"].values()} == {"ok"}
    assert result.summary["cycles"]["policy"]["verdict"] == "pass"
    assert set(_loads(cycles).placement) == {"ok"}


def test_a_cycle_cut_by_a_chunk_boundary_gives_the_same_row(tmp_path, monkeypatch):
    log, _ = _log(tmp_path, "mixed", 3, cycles=4)
    _analyze(log, tmp_path / "one")
    for rows in (37, 1000):
        monkeypatch.setattr(readers, "BATCH_ROWS", rows)
        _analyze(log, tmp_path / f"cut{rows}")
        name = f"{log.stem}.cycles.csv"
        assert compare(tmp_path / "one" / name, tmp_path / f"cut{rows}" / name, rtol=1e-9).same


def test_tkph_is_mean_tire_load_times_mean_speed(tmp_path):
    log, _ = _log(tmp_path, "haul", 2, cycles=2)
    _, cycles = _analyze(log, tmp_path / "out", fmt="parquet")
    seconds = pd.read_parquet(tmp_path / "out" / f"{log.stem}.seconds.parquet")
    raw = pd.read_parquet(log)
    row = cycles.iloc[1]
    span = (seconds.time >= pd.Timestamp(row.start)) & (seconds.time <= pd.Timestamp(row.end))
    inside = (raw.ReadTime >= pd.Timestamp(row.start)) & (raw.ReadTime <= pd.Timestamp(row.end))
    speed = raw["Ground Speed"][inside].mean()
    for p in POSITIONS:
        load = seconds[span & (seconds.position == p)].tire_force_kn.mean() / suspension.G
        assert_allclose(row[f"tkph_{p}"], load * speed, rtol=1e-9)


def test_balance_columns_only_when_asked(tmp_path):
    log, _ = _log(tmp_path, "haul", 2, cycles=2)
    plain = analyze_log(str(log), tmp_path / "a", TRUCK, Options(), ReadOptions(), "parquet")
    table = pd.read_parquet(plain.outputs[0])
    assert table.columns.tolist() == contract.columns("rigid")
    analyze_log(str(log), tmp_path / "b", TRUCK, Options(balance=True), ReadOptions(), "parquet")
    table = pd.read_parquet(tmp_path / "b" / f"{log.stem}.seconds.parquet")
    assert table.columns.tolist() == contract.columns("rigid") + list(contract.BALANCE_COLUMNS)
    forces = table.pivot(index="time", columns="position", values="strut_force_kn")
    first = table.groupby("time").first()
    expected = balance(forces[list(POSITIONS)].to_numpy())
    for name in contract.BALANCE_COLUMNS:
        assert_allclose(first[name], expected[name], rtol=1e-12)


def test_target_payload_overrides_the_profile(tmp_path):
    log, _ = _log(tmp_path, "haul", 2, cycles=2)
    # The haul scenario's loads are 88-106 % of 345 t: all above 120 % of 250 t.
    result, cycles = _analyze(log, tmp_path / "out", target_payload=250.0)
    assert result.summary["parameters"]["target_payload_t"] == 250.0
    assert result.summary["cycles"]["policy"]["target_t"] == 250.0
    assert set(_loads(cycles).policy) == {"over_120"}
    with pytest.raises(HaulError, match="must be > 0"):
        Options(target_payload=0)


def test_a_log_without_loading_is_one_partial_cycle(tmp_path):
    log = wide_log(tmp_path / "log.csv", n=30)
    result = analyze_log(str(log), tmp_path / "out", TRUCK, Options(), ReadOptions(), "none")
    rows = cycle_file.cycle_rows(result.summary, contract.LogOutputs.of(str(log), tmp_path / "out"))
    assert len(rows) == 1 and rows[0]["partial"] and rows[0]["payload_t"] is None
    assert list(rows[0]) == list(contract.CYCLE_COLUMNS)
    assert result.summary["cycles"]["log_counter"] is None
    worst = result.summary["cycles"]["worst"]
    assert worst["heaviest"] == []  # no loading, no load
    assert [(w["cycle"], w["partial"]) for w in worst["smallest_stroke"]] == [(0, True)]


def _feed(tracker, seconds, total_kn, chunk):
    force = total_kn / 4
    for s0 in range(0, len(seconds), chunk):
        part = seconds[s0 : s0 + chunk]
        f = {p: force[s0 : s0 + chunk] for p in POSITIONS}
        zero = {p: np.zeros(len(part)) for p in POSITIONS}
        tracker.update(part, np.zeros(len(part)), f, zero, zero, zero, f)
        yield len(tracker._buffer["seconds"])


def test_memory_does_not_grow_with_the_log():
    # A truck parked for two days: it shows no levels, so the tracker holds the seconds
    # it seeks them in (up to LEARN_MAX_S), then takes the profile's; cycles are cut at
    # the longest cycle, and from then on the tracker never holds more than one cycle,
    # a chunk and the margin.
    tracker = CycleTracker(TRUCK, has_speed=True)
    n = 2 * 86400
    sizes = list(_feed(tracker, np.arange(float(n)), np.full(n, 1250.0), 4096))
    tracker.finish()
    assert max(sizes) <= LEARN_MAX_S + 4096
    after = sizes[LEARN_MAX_S // 4096 + 1 :]
    assert max(after) <= MAX_CYCLE_S + 4096 + 64
    assert tracker.levels.source == "profile"
    rows = tracker.rows("seconds")
    assert sum(r["duration_s"] for r in rows) == n
    assert all(r["partial"] for r in rows)
    assert max(r["duration_s"] for r in rows) == MAX_CYCLE_S


def test_sample_writes_the_truth_and_leaves_out_speed(run, tmp_path):
    log, truth = tmp_path / "s.csv", tmp_path / "truth.csv"
    result = run(
        "sample",
        "--out",
        log,
        "--cycles",
        "3",
        "--scenario",
        "overload",
        "--without-speed",
        "--truth",
        truth,
    )
    assert result.exit_code == 0, result.output
    assert "Ground Speed" not in pd.read_csv(log, nrows=1).columns
    table = pd.read_csv(truth)
    assert table.columns.tolist() == list(synth.TRUTH_COLUMNS) and len(table) == 3
    assert {s.replace("-", "_") for s in synth.SCENARIOS} == {
        "field",
        "haul",
        "off_centre",
        "overload",
        "leak",
        "mixed",
    }


def test_field_scenario_is_unchanged_by_the_scenarios(tmp_path):
    from helpers import SAMPLES

    synth.write(tmp_path / "c.csv", 1, 7, seconds=1000)
    assert (tmp_path / "c.csv").read_bytes() == (SAMPLES / "cycle.csv").read_bytes()


def test_profile_fields_for_cycles_are_optional_and_checked(tmp_path):
    base = (resources.files("haulcli.profiles") / "data/trucks/cat-797b.toml").read_text()
    lean = "\n".join(
        line for line in base.splitlines() if line.split("=")[0].strip() not in CYCLE_FIELDS
    )
    (tmp_path / "lean.toml").write_text(lean)
    truck = load_truck(str(tmp_path / "lean.toml"))
    assert truck.target_payload_t == 345.0 and truck.ideal_front_share == pytest.approx(1 / 3)
    assert truck.tire.rated_tkph is None
    assert truck.strut("LR").empty_force_kn == pytest.approx(2020.0 * 0.1029)
    bad = base.replace("ideal_left_share = 0.5", "ideal_left_share = 1.5")
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(HaulError) as info:
        load_truck(str(tmp_path / "bad.toml"))
    assert info.value.details == ["truck.ideal_left_share: 1.5 must be between 0 and 1"]


def test_analyze_options_reach_the_cycles(run, tmp_path):
    log, _ = _log(tmp_path, "haul", 2, cycles=2)
    out = tmp_path / "out"
    result = run(
        "analyze",
        log,
        "--out",
        out,
        "--balance",
        "--target-payload",
        "300",
        "--seconds",
        "csv",
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / f"{log.stem}.summary.json").read_text())
    assert summary["parameters"]["target_payload_t"] == 300.0
    assert summary["parameters"]["balance"] is True
    header = pd.read_csv(out / f"{log.stem}.seconds.csv", nrows=1).columns
    assert header[-5:].tolist() == list(contract.BALANCE_COLUMNS)
    shown = run("analyze", log, "--out", tmp_path / "shown", "--seconds", "none")
    assert "Haul cycles" in shown.stdout and "10/10/20 over 2 loads" in shown.stdout


@pytest.mark.parametrize("seconds", [0, 1, 3, 9])
@pytest.mark.parametrize("n", [0, 1, 2, 7, 500])
def test_any_ahead_is_the_window_ahead(seconds, n):
    """Whether a flag holds at a second or in the ``seconds`` after it: the window of
    each second, counted one by one, for logs shorter than the window too."""
    from haulcli.pipeline.cycles.states import _any_ahead

    flag = np.random.default_rng(n * 10 + seconds).random(n) > 0.8
    expected = [bool(flag[i : i + seconds + 1].any()) for i in range(n)]
    assert _any_ahead(flag, seconds).tolist() == expected
