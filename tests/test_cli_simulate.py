"""simulate through the CLI: option text parsed, a refused load from a log explained."""

import json

import numpy as np
import pytest
from helpers import wide_log

from haulcli.cli._parse import parse_force, parse_load, parse_sweep
from haulcli.errors import UsageError


def test_parsers():
    assert parse_force("2080kN") == 2080.0 and parse_force("2.08MN") == 2080.0
    assert parse_force("2080000N") == pytest.approx(2080.0) and parse_force("2080") == 2080.0
    assert parse_load("1.2g") == 1.2 and parse_load(" 0.8 ") == 0.8
    name, values = parse_sweep("bump=0.02:0.30:0.02")
    assert name == "bump" and len(values) == 15 and values[-1] == pytest.approx(0.30)
    name, values = parse_sweep("load=0.8:1.0:0.1")
    assert name == "load" and values.tolist() == [0.8, 0.9, 1.0]


@pytest.mark.parametrize(
    ("parse", "text", "message"),
    [
        (parse_force, "lots", "--strut-force 'lots': expected a force such as 2080kN or 2.08MN"),
        (parse_force, "0kN", "--strut-force '0kN': must be > 0"),
        (parse_load, "0g", "--load '0g': expected a g-level such as 1g or 1.2g"),
        (parse_sweep, "speed=1:2:1", "--sweep 'speed=1:2:1': expected bump=START:STOP:STEP"),
        (parse_sweep, "bump=0.3:0.1:0.1", "STEP must be > 0 and STOP >= START"),
    ],
)
def test_parsers_refuse_with_the_option_named(parse, text, message):
    with pytest.raises(UsageError) as refused:
        parse(text)
    assert message in str(refused.value)


def test_position_is_read_in_either_case(run, tmp_path):
    result = run("simulate", "--position", "rf", "--load", "1g", "--json", "--out", tmp_path)
    assert result.exit_code == 0, result.output
    parameters = json.loads(result.stdout)["parameters"]
    assert parameters["position"] == "RF" and parameters["force_kn"] == 1040.0


@pytest.mark.parametrize(
    ("position", "pressure", "why"),
    [
        (
            "LR",
            1500.0,
            "LR at 154.35 kN (1500 kPa): the stroke 0.1883 m is at or above the reference "
            "stroke 0.152 m (the pressure is at or below 2020 kPa)",
        ),
        (
            "LF",
            13000.0,
            "LF at 1337.7 kN (13000 kPa): no damping ratio under the 1 Hz assumption (the "
            "natural frequency, 0.99 Hz, is not above it)",
        ),
    ],
)
def test_a_second_the_model_refuses_says_why(run, tmp_path, position, pressure, why):
    others = {"LF": 9000.0, "RF": 9100.0, "LR": 15000.0, "RR": 14800.0}
    others[position] = np.r_[np.full(5, others[position]), pressure, np.full(4, others[position])]
    log = wide_log(tmp_path / "log.csv", list(others.values()), n=10)
    out = tmp_path / "out"
    args = ["--log", log, "--at", "5", "--position", position, "--bump", "0.05", "--out", out]
    result = run("simulate", *args)
    assert result.exit_code == 1, result.output
    assert result.stderr.startswith(f"Error: {log} at 5: {why}")
    assert result.stderr.rstrip().endswith("no two-mass model for this load")
    assert result.stdout == "" and not out.exists()
    # The second before is an ordinary one.
    result = run("simulate", *args[:3], "4", *args[4:], "--json")
    assert result.exit_code == 0, result.output
    force = json.loads(result.stdout)["parameters"]["force_kn"]
    assert force == pytest.approx(others[position][4] * 0.1029)
