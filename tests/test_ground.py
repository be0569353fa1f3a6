"""The ground as data: profiles, uncertainty bands, and a user's own calibrated ground."""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES, wide_log
from numpy.testing import assert_allclose
from typer.testing import CliRunner

from haulcli.calibrate.ground import Measurement, fit_ground
from haulcli.cli import app
from haulcli.contract import BAND_COLUMNS, BANDED_COLUMNS, columns
from haulcli.errors import HaulError, UsageError
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.pipeline import Options
from haulcli.profiles import available_grounds, load_ground, load_truck
from haulcli.profiles.ground import ground_toml

TRUCK = load_truck()
DEFAULT = load_ground()
CYCLE = SAMPLES / "cycle.csv"


def analyze(tmp_path, name, **options):
    out = tmp_path / name
    result = analyze_log(
        str(CYCLE), out, TRUCK, Options("oilsand", **options), ReadOptions(), "parquet"
    )
    assert not result.failed
    # The Parquet table: every digit the models give (the CSV rounds to each unit's step).
    return result, pd.read_parquet(out / "cycle.seconds.parquet")


def test_the_default_ground_is_sharmas_oil_sand():
    # Sharma's constants for 11 % bitumen oil sand (thesis §4.4, Chapter 6).
    assert available_grounds() == ["oilsand-11pct-bitumen"]
    g = DEFAULT
    assert (g.kelvin_modulus_mpa, g.kelvin_viscosity_mpa_s) == (7.3, 300.0)
    assert (g.maxwell_modulus_mpa, g.maxwell_viscosity_mpa_s) == (7.6, 8000.0)
    assert (g.kelvin_viscosity_low_mpa_s, g.kelvin_viscosity_high_mpa_s) == (200.0, 400.0)
    assert (g.maxwell_viscosity_low_mpa_s, g.maxwell_viscosity_high_mpa_s) == (4000.0, 12000.0)
    assert g.pressure_stiffness_kpa_per_m == 5500.0 and g.c_first_cycle == 1.66
    # The least strain at the most viscous end, the most at the least viscous.
    assert g.burgers("low")["maxwell_viscosity"] == 12000.0e3
    assert g.burgers("high")["kelvin_viscosity"] == 200.0e3


def test_profiles_round_trip(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(ground_toml(DEFAULT, "a copy"), encoding="utf-8")
    again = load_ground(str(path))
    assert dataclasses.replace(again, source="") == dataclasses.replace(DEFAULT, source="")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("maxwell_viscosity_mpa_s = 8000.0", "maxwell_viscosity_mpa_s = -1.0"), "must be > 0"),
        (("maxwell_viscosity_mpa_s = 8000.0", "maxwell_viscosity_mpa_s = 20000.0"), "outside"),
        (("c_settled = 1.11", "c_settled = 2.0"), "does not rise"),
        (("maxwell_viscosity_low_mpa_s = 4000.0", ""), "both ends of its range"),
        (("settled_cycle = 80.0", "settled_cycle = 80.0\nwetness = 3.0"), "unknown field"),
        (("kelvin_modulus_mpa = 7.3", 'kelvin_modulus_mpa = "soft"'), "is not a number"),
    ],
)
def test_bad_fields_are_refused_one_line_each(tmp_path, edit, message):
    text = ground_toml(DEFAULT)
    assert edit[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(edit[0], edit[1]), encoding="utf-8")
    with pytest.raises(HaulError, match=message):
        load_ground(str(path))


def test_an_unknown_ground_lists_the_known_ones():
    with pytest.raises(HaulError, match="known grounds: oilsand-11pct-bitumen"):
        load_ground("peat")


def test_half_the_viscosity_doubles_the_rut(tmp_path):
    half = dataclasses.replace(DEFAULT, maxwell_viscosity_mpa_s=4000.0)
    _, base = analyze(tmp_path, "base")
    _, soft = analyze(tmp_path, "soft", ground_profile=half)
    # Permanent strain and rut depth scale with 1/η2 (thesis [6.14]); elastic is σ/E2.
    assert_allclose(soft.ground_strain_permanent, 2 * base.ground_strain_permanent, rtol=1e-9)
    assert_allclose(soft.rut_depth_m, 2 * base.rut_depth_m, rtol=1e-9)
    assert_allclose(soft.ground_strain_elastic, base.ground_strain_elastic, rtol=0, atol=0)
    assert_allclose(soft.ground_strain_delayed, base.ground_strain_delayed, rtol=0, atol=0)


def test_bands_bracket_the_central_value_and_leave_it_unchanged(tmp_path):
    plain, base = analyze(tmp_path, "plain")
    banded, bands = analyze(tmp_path, "bands", bands=True)
    assert list(bands.columns) == columns("oilsand", bands=True)
    assert list(bands.columns)[len(base.columns) :] == list(BAND_COLUMNS)
    # The central columns are, to the last bit, those of a run without bands.
    pd.testing.assert_frame_equal(bands[list(base.columns)], base, check_exact=True)
    for column in BANDED_COLUMNS:
        low, mid, high = bands[f"{column}_low"], bands[column], bands[f"{column}_high"]
        assert (low <= mid).all() and (mid <= high).all(), column
    # The rut's band spans η2 = 12000 to 4000 MPa·s around 8000: 2/3 and 2 times.
    moving = bands.time >= bands.time.iloc[0]
    assert_allclose(bands.rut_depth_m_high[moving], 2 * bands.rut_depth_m[moving], rtol=1e-9)
    lr = banded.summary["positions"]["LR"]
    assert lr["max_rut_depth_m_low"] < lr["max_rut_depth_m"] < lr["max_rut_depth_m_high"]
    assert "max_rut_depth_m_low" not in plain.summary["positions"]["LR"]
    assert banded.summary["parameters"]["bands"] is True


def test_bands_and_a_ground_profile_need_oil_sand():
    with pytest.raises(UsageError, match="^bands is for oil sand: add ground=.oilsand.$"):
        Options("rigid", bands=True)
    result = CliRunner().invoke(app, ["analyze", str(CYCLE), "--out", "o", "--bands"])
    assert result.exit_code == 2 and "add --ground oilsand" in result.stderr


def test_the_cli_shows_ground_profiles():
    runner = CliRunner()
    listing = runner.invoke(app, ["profiles"], env={"COLUMNS": "200"})
    assert listing.exit_code == 0 and "oilsand-11pct-bitumen" in listing.stdout
    shown = runner.invoke(
        app, ["profiles", "show", "oilsand-11pct-bitumen"], env={"COLUMNS": "200"}
    )
    assert shown.exit_code == 0
    assert "maxwell_viscosity_mpa_s" in shown.stdout and "4000–12000" in shown.stdout
    assert "MPa·s" in shown.stdout


def _measurements(tmp_path, truth, every=97, noise=0.0, kind="rut_depth_m", seed=1):
    """Measurements made with a known ground on the sample cycle, with relative noise."""
    path = tmp_path / "truth.toml"
    path.write_text(ground_toml(truth), encoding="utf-8")
    _, frame = analyze(tmp_path, "truth", ground_profile=truth)
    rows = frame[frame.position.isin(["LR", "RF"])].iloc[::every]
    rng = np.random.default_rng(seed)
    values = rows[kind].to_numpy() * (1 + noise * rng.standard_normal(len(rows)))
    return [
        Measurement(str(CYCLE), t, p, kind, float(v), i + 2)
        for i, (t, p, v) in enumerate(zip(rows.time, rows.position, values, strict=True))
    ]


def test_calibration_recovers_the_viscosity_from_ruts(tmp_path):
    truth = dataclasses.replace(DEFAULT, maxwell_viscosity_mpa_s=5000.0)
    measured = _measurements(tmp_path, truth, noise=0.01)
    options = Options("oilsand", ground_profile=DEFAULT)
    fit = fit_ground(measured, TRUCK, DEFAULT, options)
    value, error = fit.parameters["maxwell_viscosity_mpa_s"]
    assert abs(value - 5000.0) < 3 * error + 1.0 and 0 < error < 50.0
    assert fit.rms_relative < 0.02 and len(fit.residuals) == len(measured)
    assert fit.ground.maxwell_viscosity_low_mpa_s < value < fit.ground.maxwell_viscosity_high_mpa_s


def test_calibration_recovers_three_parameters_from_total_strains(tmp_path):
    truth = dataclasses.replace(
        DEFAULT,
        maxwell_viscosity_mpa_s=6000.0,
        maxwell_modulus_mpa=9.0,
        kelvin_viscosity_mpa_s=250.0,
    )
    measured = _measurements(tmp_path, truth, every=23, kind="ground_strain_total")
    options = Options("oilsand", ground_profile=DEFAULT)
    names = ("maxwell_viscosity", "maxwell_modulus", "kelvin_viscosity")
    fit = fit_ground(measured, TRUCK, DEFAULT, options, names)
    assert_allclose(fit.parameters["maxwell_modulus_mpa"][0], 9.0, rtol=1e-4)
    assert_allclose(fit.parameters["kelvin_viscosity_mpa_s"][0], 250.0, rtol=1e-3)
    assert_allclose(fit.parameters["maxwell_viscosity_mpa_s"][0], 6000.0, rtol=1e-3)


def test_calibration_refuses_what_the_measurements_cannot_determine(tmp_path):
    options = Options("oilsand", ground_profile=DEFAULT)
    ruts = _measurements(tmp_path, DEFAULT)
    with pytest.raises(UsageError, match="depend on maxwell_viscosity alone"):
        fit_ground(ruts, TRUCK, DEFAULT, options, ("maxwell_viscosity", "maxwell_modulus"))
    with pytest.raises(UsageError, match="1 measurements cannot determine 1 parameters"):
        fit_ground(ruts[:1], TRUCK, DEFAULT, options)
    one = _measurements(tmp_path, DEFAULT, kind="ground_strain_total")[1]
    same = [dataclasses.replace(one, line=k) for k in range(5)]
    with pytest.raises(UsageError, match="one stress and one time"):
        fit_ground(same, TRUCK, DEFAULT, options, ("maxwell_viscosity", "maxwell_modulus"))


def test_calibrate_ground_command_writes_a_profile_analyze_takes(tmp_path):
    truth = dataclasses.replace(DEFAULT, maxwell_viscosity_mpa_s=5000.0)
    measured = _measurements(tmp_path, truth)
    csv = tmp_path / "measured.csv"
    pd.DataFrame(
        {
            "log": "cycle.csv",
            "time": [m.time for m in measured],
            "position": [m.position for m in measured],
            "rut_depth_m": [m.value for m in measured],
        }
    ).to_csv(csv, index=False)
    runner = CliRunner()
    out = tmp_path / "mine.toml"
    args = ["calibrate-ground", str(csv), "--log", str(CYCLE), "--out", str(out), "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert_allclose(report["parameters"]["maxwell_viscosity_mpa_s"]["value"], 5000.0, rtol=1e-6)
    assert load_ground(str(out)).maxwell_viscosity_mpa_s == pytest.approx(5000.0, rel=1e-6)
    analyzed = runner.invoke(
        app,
        [
            "analyze",
            str(CYCLE),
            "--out",
            str(tmp_path / "o"),
            "--ground",
            "oilsand",
            "--ground-profile",
            str(out),
            "--seconds",
            "none",
            "--json",
        ],
    )
    assert analyzed.exit_code == 0, analyzed.output
    assert json.loads(analyzed.stdout)["parameters"]["ground_profile"] == "calibrated-ground"


def test_calibrate_ground_refuses_too_few_with_exit_2(tmp_path):
    log = wide_log(tmp_path / "log.csv", n=30)
    csv = tmp_path / "measured.csv"
    csv.write_text("time,position,rut_depth_m\n5,LR,0.001\n", encoding="utf-8")
    args = [
        "calibrate-ground",
        str(csv),
        "--log",
        str(log),
        "--out",
        str(tmp_path / "g.toml"),
        "--ground-mode",
        "standing",
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert "1 measurements cannot determine 1 parameters" in result.stderr
    assert not (tmp_path / "g.toml").exists()
