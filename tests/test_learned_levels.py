"""Haul cycles, payload and strut health learned from each truck's own log.

Two kinds of data: logs from ``tests/heldout.py``, written without access to haulcli's
constants (another truck, other cylinder areas, a polytropic gas spring, irregular
loaders, stops mid-haul, a dump that tips load to the rear), and haulcli's own sample
scenarios with the constants varied far from the profile's (empty weight, every
pressure scaled or offset, load placement).
"""

from __future__ import annotations

import dataclasses

import heldout
import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES, cases
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from haulcli import contract
from haulcli.io import cycle_file
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.pipeline import Options, policy
from haulcli.pipeline.cycles import CycleTracker
from haulcli.pipeline.cycles.levels import learn, otsu
from haulcli.profiles import POSITIONS, load_truck
from haulcli.synth import cycles as synth

TRUCK = load_truck()
AREA = TRUCK.areas()
STATE_COLUMNS = (
    "cycle",
    "partial",
    "start",
    "end",
    "passes",
    "pass_times",
    "loading_s",
    "travel_loaded_s",
    "stopped_loaded_s",
    "dumping_s",
    "travel_empty_s",
    "stopped_empty_s",
)


def _analyze(frame: pd.DataFrame, folder, name="log") -> tuple[dict, list[dict]]:
    """Analyze a frame written as a CSV log: the summary and the cycle rows."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.csv"
    heldout.write_csv(frame, path)
    result = analyze_log(str(path), folder / "out", TRUCK, Options(), ReadOptions(), "none")
    assert not result.failed, result.summary["problems"]
    rows = cycle_file.cycle_rows(result.summary, contract.LogOutputs.of(str(path), folder / "out"))
    return result.summary, rows


def _seconds_of(frame: pd.DataFrame, times: str) -> list[int]:
    """Row indices of ``;``-joined cycle-file times in ``frame``."""
    first = pd.Timestamp(frame.iloc[0, 0])
    return [int((pd.Timestamp(t) - first).total_seconds()) for t in times.split(";")]


def _compare_loadings(frame, truth, rows) -> list[bool]:
    """Every loading of the truth found, starting within 2 s of its first pass; whether
    each one's pass count is exact."""
    loads = [r for r in rows if r["loading_s"]]
    assert len(loads) == len(truth), ([r["passes"] for r in loads], [t["passes"] for t in truth])
    exact = []
    for found, known in zip(loads, truth, strict=True):
        start = _seconds_of(frame, found["start"])[0]
        assert abs(start - known["loading_start_s"]) <= 2, (start, known["loading_start_s"])
        exact.append(found["passes"] == known["passes"])
    return exact


# -- held-out logs: another truck, empty pressures from 2 to 8 MPa ----------------------

EMPTIES = (2000.0, 3500.0, 5000.0, 6500.0, 8000.0)


@pytest.mark.parametrize("empty", EMPTIES)
@pytest.mark.parametrize("seed", range(4))
def test_heldout_cycles_and_passes_with_speed(tmp_path, seed, empty):
    frame, truth = heldout.make_log(seed, cycles=6, empty_kpa=empty)
    summary, rows = _analyze(frame, tmp_path)
    assert summary["cycles"]["levels"]["source"] == "log"
    assert all(_compare_loadings(frame, truth, rows))
    for found, known in zip([r for r in rows if r["loading_s"]], truth, strict=True):
        passes = _seconds_of(frame, found["pass_times"])
        assert np.abs(np.array(passes) - known["pass_s"]).max() <= 1


def test_heldout_cycles_without_speed(tmp_path):
    # Without a speed channel, travel is told from the road's fluctuation: every loading is
    # found; a pass landing a few seconds before the truck drives off can be missed, or
    # driving off counted as a pass (measured over 400 such logs: 2 loadings in 2400).
    exact = []
    for seed in range(4):
        for empty in EMPTIES:
            frame, truth = heldout.make_log(seed, cycles=6, empty_kpa=empty, speed=False)
            _, rows = _analyze(frame, tmp_path, f"{seed}-{empty:.0f}")
            exact += _compare_loadings(frame, truth, rows)
    assert np.mean(exact) >= 0.95, np.mean(exact)


@pytest.mark.parametrize("speed", [True, False])
def test_heldout_log_that_starts_loaded(tmp_path, speed):
    frame, truth = heldout.make_log(5, cycles=5, start_loaded=True, speed=speed)
    _, rows = _analyze(frame, tmp_path)
    assert rows[0]["partial"] and not rows[0]["loading_s"]
    _compare_loadings(frame, truth, rows)


@pytest.mark.parametrize("style", ["short", "units", "snake"])
def test_heldout_header_styles(tmp_path, style):
    frame, truth = heldout.make_log(2, cycles=4, header_style=style, empty_kpa=3000.0)
    _, rows = _analyze(frame, tmp_path)
    assert all(_compare_loadings(frame, truth, rows))


def test_heldout_clean_trucks_raise_no_strut_flag(tmp_path):
    for seed in range(3):
        for empty in (2000.0, 8000.0):
            frame, _ = heldout.make_log(seed, cycles=8, empty_kpa=empty)
            summary, _ = _analyze(frame, tmp_path, f"{seed}-{empty:.0f}")
            states = {p: s["state"] for p, s in summary["cycles"]["struts"].items()}
            assert set(states.values()) == {"ok"}, states


# -- the levels -------------------------------------------------------------------------


def test_otsu_parts_two_modes_and_is_affine_invariant():
    rng = np.random.default_rng(1)
    values = np.r_[rng.normal(2000, 30, 3000), rng.normal(5400, 90, 5000)]
    cut = otsu(values)
    assert (values[:3000] < cut).all() and (values[3000:] >= cut).all()
    assert otsu(values * 1.7 + 900) == pytest.approx(cut * 1.7 + 900, rel=1e-9)
    assert otsu(np.full(100, 3.0)) is None


def test_one_mode_teaches_nothing_and_the_profile_stands_in(tmp_path):
    # A truck that carried one load all along: no empty level to learn.
    loaded = np.array([9200.0, 9000.0, 18800.0, 18400.0])
    rng = np.random.default_rng(4)
    forces = (loaded + rng.normal(0, 400, (7200, 4))).T * AREA[:, None]
    assert learn(forces, AREA) is None
    frame = pd.DataFrame(
        {"time": pd.date_range("2024-01-01", periods=7200, freq="s", tz="UTC")}
        | {p: forces[i] / AREA[i] for i, p in enumerate(POSITIONS)}
    )
    summary, rows = _analyze(frame, tmp_path)
    levels = summary["cycles"]["levels"]
    assert levels["source"] == "profile" and levels["seconds"] == 0
    assert levels["span_t"] == pytest.approx(TRUCK.target_payload_t)
    assert len(rows) == 1 and rows[0]["partial"]


def test_the_summary_records_the_levels_learned():
    summary = _sample_summary()
    levels = summary["cycles"]["levels"]
    assert levels["source"] == "log" and levels["seconds"] == 1000
    # The sample's empty truck stands at the profile's pressures ±1 % (left a little
    # heavier): the levels read them back.
    for p in POSITIONS:
        expected = TRUCK.strut(p).empty_pressure_kpa
        assert levels["empty_pressure_kpa"][p] == pytest.approx(expected, rel=0.02)
        assert levels["standing_empty_pressure_kpa"][p] == pytest.approx(expected, rel=0.02)
    assert 320 < levels["span_t"] < 345


def _sample_summary() -> dict:
    return _sample()[0]


def _sample() -> tuple[dict, list[dict]]:
    """The demo sample analyzed: its summary (as read back from JSON) and cycle rows."""
    import json
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        log = str(SAMPLES / "cycle.csv")
        result = analyze_log(log, Path(folder), TRUCK, Options(), ReadOptions(), "none")
        summary = json.loads(json.dumps(result.summary))
        return summary, cycle_file.cycle_rows(summary, contract.LogOutputs.of(log, folder))


# -- properties: the same cycles whatever the truck's weight, charge and units ----------


def _track(pressure: np.ndarray, speed: np.ndarray | None, chunk: int = 4096) -> list[tuple]:
    """The cycles the tracker finds in strut pressures (n, 4) [kPa] at 1 Hz: the columns
    of :data:`STATE_COLUMNS` of each."""
    tracker = CycleTracker(TRUCK, has_speed=speed is not None)
    n = len(pressure)
    force = pressure * AREA
    zero = np.zeros(n)
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        each = {p: force[a:b, i] for i, p in enumerate(POSITIONS)}
        nothing = {p: zero[a:b] for p in POSITIONS}
        tracker.update(
            np.arange(a, b, dtype=float),
            None if speed is None else speed[a:b],
            each,
            nothing,
            nothing,
            nothing,
            each,
        )
    tracker.finish()
    return [tuple(r[c] for c in STATE_COLUMNS) for r in tracker.rows("seconds")]


def _own(seed: int, speed: bool, empty_factor: float = 1.0, cycles: int = 6):
    """Pressures (n, 4) and speed of one of haulcli's own sample logs."""
    scenario = dataclasses.replace(synth.SCENARIOS["off-centre"], empty_factor=empty_factor)
    frame = pd.concat(list(synth.frames(cycles, seed, scenario=scenario)), ignore_index=True)
    pressure = frame[[synth.VIMS_HEADERS[p] for p in POSITIONS]].to_numpy(float)
    return pressure, frame["Ground Speed"].to_numpy(float) if speed else None


def _held_out(seed: int, speed: bool, empty: float):
    frame, _ = heldout.make_log(seed, cycles=6, empty_kpa=empty)
    names = ["Left Front", "Right Front", "Left Rear", "Right Rear"]
    pressure = frame[[f"{n} Suspension Cylinder" for n in names]].to_numpy(float)
    return pressure, frame["Ground Speed"].to_numpy(float) if speed else None


_LOGS: dict = {}


def _log(kind: str, seed: int, speed: bool):
    key = (kind, seed, speed)
    if key not in _LOGS:
        pressure, s = _own(seed, speed) if kind == "own" else _held_out(seed, speed, 4000.0)
        _LOGS[key] = (pressure, s, _track(pressure, s))
    return _LOGS[key]


@settings(max_examples=cases(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    kind=st.sampled_from(["own", "held-out"]),
    seed=st.integers(0, 2),
    speed=st.booleans(),
    factor=st.floats(0.5, 2.0),
    offset=st.floats(-1000.0, 5000.0),
    chunk=st.integers(500, 20000),
)
def test_scaled_or_offset_pressures_give_the_same_cycles(kind, seed, speed, factor, offset, chunk):
    pressure, s, expected = _log(kind, seed, speed)
    changed = pressure * factor + offset
    if not (changed > 0).all():
        changed = pressure * factor  # an offset may not make a pressure negative
    assert _track(changed, s, chunk) == expected
    assert _track(pressure + offset if (pressure + offset > 0).all() else pressure, s) == expected


@settings(max_examples=cases(12), deadline=None)
@given(empty_factor=st.floats(0.85, 1.15), seed=st.integers(0, 50))
def test_trucks_heavier_or_lighter_empty_have_every_cycle(empty_factor, seed):
    # A fleet of clean trucks, each with its own empty weight (±15 %), off-centre loads
    # every third cycle: every loading is found with its passes.
    truth: list = []
    scenario = dataclasses.replace(synth.SCENARIOS["off-centre"], empty_factor=empty_factor)
    frame = pd.concat(list(synth.frames(5, seed, scenario=scenario, truth=truth)))
    pressure = frame[[synth.VIMS_HEADERS[p] for p in POSITIONS]].to_numpy(float)
    rows = _track(pressure, frame["Ground Speed"].to_numpy(float))
    passes = [r[4] for r in rows if r[6]]
    assert passes == [t["passes"] for t in truth]


# -- strut health -----------------------------------------------------------------------


def _health(scenario, seed: int, cycles: int, factor=1.0, offset=0.0, speed=True) -> dict:
    """Strut health of a sample log with every pressure scaled and offset."""
    frame = pd.concat(list(synth.frames(cycles, seed, scenario=scenario, speed=speed)))
    names = [synth.VIMS_HEADERS[p] for p in POSITIONS]
    frame[names] = frame[names] * factor + offset
    tracker = CycleTracker(TRUCK, has_speed=speed)
    force = frame[names].to_numpy(float) * AREA
    each = {p: force[:, i] for i, p in enumerate(POSITIONS)}
    zero = {p: np.zeros(len(frame)) for p in POSITIONS}
    speed_values = frame["Ground Speed"].to_numpy(float) if speed else None
    tracker.update(np.arange(len(frame), dtype=float), speed_values, each, zero, zero, zero, each)
    tracker.finish()
    rows = tracker.rows("seconds")
    return policy.strut_health(rows, TRUCK.strut_band)


@pytest.mark.parametrize(
    ("factor", "offset"), [(1.0, 0.0), (0.5, 0.0), (2.0, 0.0), (1.0, -1000.0), (1.0, 5000.0)]
)
@pytest.mark.parametrize("empty_factor", [0.85, 1.15])
def test_off_centre_loads_and_scaled_pressures_raise_no_flag(factor, offset, empty_factor):
    scenario = dataclasses.replace(synth.SCENARIOS["off-centre"], empty_factor=empty_factor)
    health = _health(scenario, 3, 9, factor, offset)
    assert {p: h["state"] for p, h in health.items()} == dict.fromkeys(POSITIONS, "ok")


@pytest.mark.parametrize(("factor", "offset"), [(1.0, 0.0), (0.6, 0.0), (1.8, 0.0), (1.0, 4000.0)])
@pytest.mark.parametrize("speed", [True, False])
def test_the_leaking_strut_is_flagged_within_a_few_cycles_and_no_other(factor, offset, speed):
    # The LR strut loses 7 % of its gas a cycle: its charge is below the band's
    # 1/(1 + 0.2) = 0.833 from the fourth cycle (0.79).
    scenario = synth.SCENARIOS["leak"]
    early = _health(scenario, 5, 3, factor, offset, speed)
    assert {p: h["state"] for p, h in early.items()} == dict.fromkeys(POSITIONS, "ok")
    late = _health(scenario, 5, 6, factor, offset, speed)
    assert {p: h["state"] for p, h in late.items()} == {
        "LF": "ok",
        "RF": "ok",
        "LR": "under-charged",
        "RR": "ok",
    }
    assert late["LR"]["short_since"] in (4, 5)
    long = _health(scenario, 5, 12, factor, offset, speed)
    assert long["LR"]["state"] == "collapsed" and long["RR"]["state"] == "ok"


# -- payload on the samples -------------------------------------------------------------


def test_the_demo_payload_matches_its_onboard_channel():
    summary, rows = _sample()
    cycles = summary["cycles"]
    whole = [r for r in rows if not r["partial"]]
    assert whole and all(abs(r["payload_diff_pct"]) < 3.0 for r in whole)
    assert cycles["policy"]["verdict"] == "pass"
    assert {s["state"] for s in cycles["struts"].values()} <= {"ok", None}


def test_a_fleet_of_default_samples_passes_the_policy(tmp_path):
    for seed in (1, 2, 3):
        log = tmp_path / f"t{seed}.parquet"
        synth.write(log, 10, seed)
        result = analyze_log(str(log), tmp_path / "out", TRUCK, Options(), ReadOptions(), "none")
        cycles = result.summary["cycles"]
        assert cycles["policy"]["verdict"] == "pass", cycles["policy"]
        assert abs(cycles["payload"]["onboard_diff_pct"]) < 1.5
        assert {s["state"] for s in cycles["struts"].values()} == {"ok"}


def test_the_overload_scenario_fails_the_clauses_it_was_built_to_fail(tmp_path):
    log = tmp_path / "over.parquet"
    synth.write(log, 10, 2, scenario="overload")
    result = analyze_log(str(log), tmp_path / "out", TRUCK, Options(), ReadOptions(), "none")
    failed = result.summary["cycles"]["policy"]["failed"]
    assert {"over_110_above_10_percent", "load_over_120"} <= set(failed)
