"""The two-mass model [7.2]-[7.3] and the simulate what-if tool (thesis Chapter 7)."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES
from numpy.testing import assert_allclose

from haulcli.errors import HaulError, UsageError
from haulcli.models import dynamics, suspension
from haulcli.pipeline import simulation as sim
from haulcli.profiles import load_truck

TRUCK = load_truck()


def test_bump_shape_is_the_thesis_road_input():
    t = np.array([0.4, 0.5, 0.625, 0.75, 0.8])
    # [7.4]: a (1 - cos 8πt)/2 for 0.5 <= t <= 0.75 s.
    assert_allclose(dynamics.bump(t, 0.1), [0, 0, 0.1, 0, 0], atol=1e-15)
    assert_allclose(dynamics.bump(0.55, 0.1), 0.1 * (1 - np.cos(8 * np.pi * 0.55)) / 2)


def test_k1_and_b1_at_1g_are_the_suspension_module_values():
    setup = sim.setup(TRUCK, "LR", 2080.0)
    stroke = suspension.available_stroke(2080.0 / 0.1029, 2020.0, 0.152)
    k = suspension.secant_stiffness(2080.0, suspension.strut_travel(stroke, 0.152))
    m = suspension.sprung_mass(2080.0)
    c = suspension.damping_coefficient(
        suspension.damping_ratio(suspension.natural_frequency(k, m)), m, k
    )
    assert setup.model.strut_stiffness == pytest.approx(k, rel=1e-12)
    assert setup.model.strut_damping == pytest.approx(c, rel=1e-12)
    assert setup.model.strut_stiffness == pytest.approx(16860.0, rel=0.005)  # Table 7.1
    assert setup.model.tire_stiffness == pytest.approx(2 * TRUCK.tire.radial_stiffness)
    assert setup.model.unsprung_mass == TRUCK.strut("LR").unsprung_mass_kg


def test_at_rest_the_model_stays_at_the_static_values():
    setup = sim.setup(TRUCK, "LR", 2080.0)
    outcome = sim.run(setup, sim.bump_road(0.0, duration=5.0))
    m = setup.model
    assert_allclose(outcome.table.strut_travel_m, m.force / m.strut_stiffness, atol=1e-6)
    assert_allclose(outcome.table.tire_deflection_m, m.force / m.tire_stiffness, atol=1e-6)
    # At 2080 kN the rear strut stands 0.029 m from its stops, above the 0.025 m limit.
    assert setup.static_stroke == pytest.approx(0.029, abs=0.001)
    assert not outcome.peaks["bottoms_out"]


def test_bump_response_returns_to_equilibrium_and_decays():
    setup = sim.setup(TRUCK, "LF", 1040.0)
    outcome = sim.run(setup, sim.bump_road(0.05, duration=40.0))
    travel = outcome.table.strut_travel_m.to_numpy() - setup.model.static_strut_travel
    t = outcome.table.time_s.to_numpy()
    early = np.abs(travel[(t > 0.5) & (t < 5)]).max()
    late = np.abs(travel[(t > 30)]).max()
    assert late < 0.01 * early
    assert abs(travel[-1]) < 1e-4


def test_thesis_config():
    setup = sim.setup(TRUCK, "LR", 2080.0, thesis_config=True)
    assert setup.model.unsprung_mass == setup.model.sprung_mass
    assert setup.model.tire_stiffness == pytest.approx(TRUCK.tire.radial_stiffness)
    outcome = sim.run(setup, sim.bump_road(0.0, duration=1.0))
    # One tire's k2 for the whole strut, halved afterwards: 0.277 m per tire (Table 3.3).
    assert outcome.peaks["static_tire_deflection_m"] == pytest.approx(0.277, abs=0.0005)
    assert_allclose(outcome.table.tire_force_kn, 1040.0, rtol=1e-9)


def _margin(position, force):
    """Smallest stroke over a bump of a given height, less the bottoming threshold."""
    model = sim.setup(TRUCK, position, force)
    limit = TRUCK.bottoming_threshold_m
    return lambda height: sim.run(model, sim.bump_road(height)).peaks["min_stroke_m"] - limit


def test_sweep_threshold_is_confirmed_by_runs_just_above_and_below():
    margin = _margin("RR", 1900.0)
    found = sim.threshold(margin, 0.02, 0.3, 1e-4)
    assert margin(found) < 0 <= margin(found - 1e-4)
    assert 0.02 < found < 0.3


@pytest.mark.parametrize(
    "margin",
    [
        lambda v: 0.3 - v,
        lambda v: 1.0 if v <= 0.3 else -1.0,  # a step: Brent's method still closes in
        lambda v: (0.3 - v) * (1.5 + np.sin(400 * v)),
    ],
)
def test_threshold_is_the_first_negative_margin_within_tolerance(margin):
    found = sim.threshold(margin, 0.0, 1.0, 1e-3)
    assert 0.3 < found <= 0.3 + 1e-3
    assert margin(found) < 0 <= margin(found - 1e-3)


def test_threshold_bisects_where_the_margin_is_not_monotonic():
    # Negative on (0.2, 0.21) and from 0.5 on: any crossing will do, within tolerance.
    def margin(v):
        return -1.0 if 0.2 < v < 0.21 or v > 0.5 else 1.0

    found = sim.threshold(margin, 0.0, 1.0, 1e-3)
    assert margin(found) < 0 <= margin(found - 1e-3)
    with pytest.raises(ValueError, match="no threshold between 0 and 0.1"):
        sim.threshold(margin, 0.0, 0.1, 1e-3)


def test_sweep_of_bumps_needs_fewer_runs_than_bisection(monkeypatch):
    runs = []
    solve = dynamics.simulate
    monkeypatch.setattr(dynamics, "simulate", lambda *a, **k: runs.append(a) or solve(*a, **k))
    result = sim.sweep(TRUCK, "LR", "bump", [0.01, 0.02, 0.03], sim.bump_road(0.0), 2080.0)
    assert [r["bump"] for r in result.rows] == [0.01, 0.02, 0.03]
    assert [r["bottoms_out"] for r in result.rows] == [False, False, True]
    found = result.threshold
    assert found["exact"] is True and found["tolerance"] == 1e-4
    assert 0.02 < found["value"] <= 0.03
    margin = _margin("LR", 2080.0)
    assert margin(found["value"]) < 0 <= margin(found["value"] - 1e-4)
    bisection = math.ceil(math.log2((0.03 - 0.02) / 1e-4))  # 7 runs
    assert len(runs) - len(result.rows) < bisection
    assert result.as_dict() == {
        "sweep": "bump",
        "unit": "m",
        "rows": result.rows,
        "threshold": found,
    }


def test_sweep_says_where_it_does_not_search():
    road = sim.bump_road(0.02)
    low = sim.sweep(TRUCK, "LR", "load", [0.5, 0.6], road)
    assert low.unit == "g" and low.threshold is None
    assert [r["load"] for r in low.rows] == [0.5, 0.6]
    high = sim.sweep(TRUCK, "LR", "load", [1.5, 1.6], road)
    assert high.threshold == {
        "value": 1.5,
        "exact": False,
        "note": "already bottoms at the first value of the sweep",
    }
    with pytest.raises(UsageError, match="^sweep speed") as refused:
        sim.sweep(TRUCK, "LR", "speed", [1.0], road)
    assert refused.value.field == "sweep"


@pytest.mark.parametrize(
    ("position", "pressure", "message"),
    [
        (
            "LR",
            1500.0,
            "LR at 154.35 kN (1500 kPa): the stroke 0.1883 m is at or above the reference "
            "stroke 0.152 m (the pressure is at or below 2020 kPa), so the strut has no "
            "secant stiffness; no two-mass model for this load",
        ),
        (
            "LF",
            13000.0,
            "LF at 1337.7 kN (13000 kPa): no damping ratio under the 1 Hz assumption (the "
            "natural frequency, 0.99 Hz, is not above it); no two-mass model for this load",
        ),
    ],
)
def test_setup_says_why_it_refuses_a_load(position, pressure, message):
    with pytest.raises(HaulError) as refused:
        sim.setup(TRUCK, position, pressure * TRUCK.strut(position).cylinder_area_m2)
    assert str(refused.value) == message


def test_road_profile_driven_at_speed(tmp_path):
    path = tmp_path / "road.csv"
    pd.DataFrame({"distance_m": [0, 10, 10.5, 11, 30], "elevation_m": [0, 0, 0.08, 0, 0]}).to_csv(
        path, index=False
    )
    road = sim.profile_road(path, 36.0)  # 10 m/s: the bump at 1.0-1.1 s
    assert road.duration == pytest.approx(3.0 + 2.0)
    assert road.elevation(np.array([1.05]))[0] == pytest.approx(0.08)
    outcome = sim.run(sim.setup(TRUCK, "LR", 1800.0), road)
    assert outcome.peaks["peak_tire_force_kn"] > 900.0


def test_cli_simulate_prints_peaks_and_writes_table_and_figure(run, tmp_path):
    result = run("simulate", "--load", "1g", "--bump", "0.1", "--position", "LR", "--out", tmp_path)
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "simulate.summary.json").read_text())
    assert summary["parameters"]["position"] == "LR"
    assert summary["parameters"]["force_kn"] == TRUCK.strut("LR").force_1g_kn
    assert summary["parameters"]["road"] == "bump 0.1 m at 0.5 s over 0.25 s"
    assert f"min_stroke_m                  │ {summary['min_stroke_m']:.4g}" in result.stdout
    assert summary["bottoms_out"] is True and "bottoms_out                   │ yes" in (
        result.stdout
    )
    table = pd.read_csv(tmp_path / "simulate.timeseries.csv")
    assert table.stroke_m.min() == pytest.approx(summary["min_stroke_m"], rel=1e-12)
    assert list(table.columns) == [
        "time_s",
        "road_m",
        "strut_travel_m",
        "stroke_m",
        "tire_deflection_m",
        "tire_force_kn",
        "sprung_acceleration_m_s2",
    ]
    assert (tmp_path / "simulate.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_simulate_json(run, tmp_path):
    result = run(
        "simulate", "--strut-force", "2080kN", "--bump", "0.1", "--json", "--out", tmp_path
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    keys = [
        "static_strut_travel_m",
        "static_tire_deflection_m",
        "peak_strut_travel_m",
        "min_stroke_m",
        "peak_tire_force_kn",
        "bottoms_out",
        "bottoms_out_at_s",
    ]
    assert list(data)[:7] == keys
    assert data["bottoms_out"] is True and 0.5 < data["bottoms_out_at_s"] < 1.0
    assert data["static_tire_deflection_m"] == pytest.approx(0.277, abs=0.0005)


def test_cli_sweep_bump(run, tmp_path):
    result = run(
        "simulate", "--load", "1g", "--sweep", "bump=0.01:0.05:0.01", "--json", "--out", tmp_path
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert [r["bump"] for r in data["rows"]] == [0.01, 0.02, 0.03, 0.04, 0.05]
    found = data["threshold"]["value"]
    assert 0.02 < found <= 0.03
    just = [
        sim.run(sim.setup(TRUCK, "LR", 2080.0), sim.bump_road(h)).peaks["bottoms_out"]
        for h in (found - 1e-4, found)
    ]
    assert just == [False, True]


def test_cli_sweep_load(run, tmp_path):
    result = run("simulate", "--bump", "0.02", "--sweep", "load=0.6:1.2:0.2", "--out", tmp_path)
    assert result.exit_code == 0, result.output
    data = json.loads((tmp_path / "sweep_load.json").read_text())
    assert [r["load"] for r in data["rows"]] == [0.6, 0.8, 1.0, 1.2]
    assert [r["bottoms_out"] for r in data["rows"]] == [False, False, False, True]
    found = data["threshold"]
    assert found["exact"] is True and 1.0 < found["value"] <= 1.2
    one_g = TRUCK.strut("LR").force_1g_kn
    just = [
        sim.run(sim.setup(TRUCK, "LR", g * one_g), sim.bump_road(0.02)).peaks["bottoms_out"]
        for g in (found["value"] - 1e-3, found["value"])
    ]
    assert just == [False, True]
    assert f"smallest load that bottoms the strut: {found['value']:.4f} g (to 0.001 g)" in (
        result.stdout
    )
    table = pd.read_csv(tmp_path / "sweep_load.csv")
    assert table.load.tolist() == [0.6, 0.8, 1.0, 1.2]
    assert_allclose(table.min_stroke_m, [r["min_stroke_m"] for r in data["rows"]], rtol=1e-12)


def test_cli_load_from_a_log(run, tmp_path):
    result = run(
        "simulate",
        "--log",
        SAMPLES / "cycle.csv",
        "--at",
        "2024-03-04T06:05:00Z",
        "--position",
        "LR",
        "--bump",
        "0.05",
        "--json",
        "--out",
        tmp_path,
    )
    assert result.exit_code == 0, result.output
    frame = pd.read_csv(SAMPLES / "cycle.csv")
    pressure = frame.loc[frame.ReadTime == "2024-03-04T06:05:00Z", "Left Rear Suspension Cylinder"]
    assert json.loads(result.stdout)["parameters"]["force_kn"] == pytest.approx(
        pressure.iloc[0] * 0.1029
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--bump", "0.1"], "give the static load one way"),
        (["--load", "1g", "--strut-force", "2000kN"], "give the static load one way"),
        (["--load", "1g", "--bump", "0.1", "--step", "0.1"], "give one road input"),
        (["--log", "x.csv", "--bump", "0.1"], "--log needs --at TIME"),
        (["--load", "heavy"], "--load 'heavy': expected a g-level such as 1g or 1.2g"),
    ],
)
def test_cli_simulate_usage_errors(run, tmp_path, args, message):
    result = run("simulate", *args, "--out", tmp_path / "out")
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"Error: {message}")
    assert result.stdout == "" and not (tmp_path / "out").exists()
