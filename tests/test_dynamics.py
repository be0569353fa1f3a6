"""The two-mass model [7.2]-[7.3] and the simulate what-if tool (thesis Chapter 7)."""

import json

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES
from numpy.testing import assert_allclose

from haulcli import simulation as sim
from haulcli.errors import UsageError
from haulcli.models import dynamics, suspension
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
    assert not outcome.peaks["bottoms_out"] or setup.static_stroke < 0.025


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


def test_sweep_threshold_is_confirmed_by_runs_just_above_and_below():
    road = sim.bump_road(0.0)

    def bottoms(height):
        return sim.run(
            sim.setup(TRUCK, "RR", 1900.0), sim.bump_road(height, duration=road.duration)
        ).peaks["bottoms_out"]

    found = sim.threshold(bottoms, 0.02, 0.3, 1e-4)
    assert bottoms(found) and not bottoms(found - 1e-4)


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


def test_parsers():
    assert sim.parse_force("2080kN") == 2080.0 and sim.parse_force("2.08MN") == 2080.0
    assert sim.parse_load("1.2g") == 1.2
    name, values = sim.parse_sweep("bump=0.02:0.30:0.02")
    assert name == "bump" and len(values) == 15 and values[-1] == pytest.approx(0.30)
    for bad in (lambda: sim.parse_force("lots"), lambda: sim.parse_sweep("speed=1:2:1")):
        with pytest.raises(UsageError):
            bad()


def test_cli_simulate_prints_peaks_and_writes_table_and_figure(run, tmp_path):
    result = run("simulate", "--load", "1g", "--bump", "0.1", "--position", "LR", "--out", tmp_path)
    assert result.exit_code == 0, result.output
    assert "min_stroke_m" in result.stdout and "bottoms_out" in result.stdout
    table = pd.read_csv(tmp_path / "simulate.timeseries.csv")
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
    result = run("simulate", "--force", "2080kN", "--bump", "0.1", "--json", "--out", tmp_path)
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
    assert "smallest load that bottoms the strut" in result.stdout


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
        (["--load", "1g", "--force", "2000kN"], "give the static load one way"),
        (["--load", "1g", "--bump", "0.1", "--step", "0.1"], "give one road input"),
        (["--load", "1g", "--position", "XX"], "--position 'XX'"),
        (["--log", "x.csv", "--bump", "0.1"], "--log needs --at"),
        (["--load", "heavy"], "expected a g-level"),
    ],
)
def test_cli_simulate_usage_errors(run, tmp_path, args, message):
    result = run("simulate", *args, "--out", tmp_path)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
