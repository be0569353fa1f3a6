"""Column resolution: headers and options to a plan, no file read."""

import dataclasses

import pytest

from haulcli.errors import UsageError
from haulcli.io.plan import (
    ColumnPlan,
    channel_unit,
    field_channel,
    looks_long,
    resolve,
    unit_options,
)
from haulcli.io.validation import ReadError
from haulcli.profiles import POSITIONS

VIMS = [
    "ReadTime",
    "Cycle",
    "Left Front Suspension Cylinder",
    "Right Front Suspension Cylinder",
    "Left Rear Suspension Cylinder",
    "Right Rear Suspension Cylinder",
    "Payload",
    "Ground Speed",
    "Engine Speed",
]


def test_wide_vims_headers():
    plan = resolve(VIMS)
    assert plan.layout == "wide"
    assert dict(plan.columns) == {
        "time": "ReadTime",
        "cycle": "Cycle",
        "LF": "Left Front Suspension Cylinder",
        "RF": "Right Front Suspension Cylinder",
        "LR": "Left Rear Suspension Cylinder",
        "RR": "Right Rear Suspension Cylinder",
        "payload": "Payload",
        "speed": "Ground Speed",
    }
    assert list(plan.columns) == ["time", "cycle", "LF", "RF", "LR", "RR", "payload", "speed"]
    assert dict(plan.units) == dict.fromkeys(POSITIONS, "kpa")
    assert plan.ignored == ("Engine Speed",)
    assert plan.channels == ("speed", "payload", "cycle")
    assert plan.read == list(plan.columns.values())


def test_the_plan_is_frozen():
    plan = resolve(VIMS)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.layout = "long"
    with pytest.raises(TypeError):
        plan.columns["LF"] = "Engine Speed"


def test_units_from_headers_and_option():
    headers = ["time", "LF (psi)", "RF", "LR bar", "RR"]
    assert dict(resolve(headers).units) == {"LF": "psi", "RF": "kpa", "LR": "bar", "RR": "kpa"}
    plan = resolve(["time", "LF", "RF MPa", "LR", "RR"], units="MPa")
    assert dict(plan.units) == dict.fromkeys(POSITIONS, "mpa") and plan.option_units == "mpa"
    # --units overrides a pressure's header (a header that lies about its unit is fixed
    # so; physics then checks the pressures): where each unit came from is kept.
    plan = resolve(headers, units="kpa")
    assert dict(plan.units) == dict.fromkeys(POSITIONS, "kpa")
    assert dict(resolve(headers).unit_sources) == {
        "LF": "header", "RF": "default", "LR": "header", "RR": "default"
    }  # fmt: skip
    assert set(plan.unit_sources.values()) == {"option"}
    with pytest.raises(ReadError, match="speed: the header says km/h but --units says mph"):
        resolve(["time", "LF", "Speed (km/h)"], units="speed=mph")  # not for speed


def test_column_map_takes_a_channel_from_the_aliases():
    headers = ["time", "LF", "RF", "LR", "RR", "Press 3 (psi)", "Notes"]
    plan = resolve(headers, {"LR": "Press 3 (psi)"})
    assert plan.columns["LR"] == "Press 3 (psi)" and plan.units["LR"] == "psi"
    assert list(plan.columns)[-1] == "LR"  # mapped channels come after the folded ones
    assert plan.ignored == ("Notes",)  # the LR header is neither read nor ignored


def test_column_map_unignores_its_column():
    assert resolve(["t", "LF", "RF", "LR", "RR"], {"time": "t"}).ignored == ()
    mapping = {"time": "t", **{p: f"P{i}" for p, i in zip(POSITIONS, "1234", strict=True)}}
    with pytest.raises(ReadError, match="--map time=t"):
        resolve(["P1", "P2", "P3", "P4"], mapping)
    plan = resolve(["t", "P1", "P2", "P3", "P4"], mapping)
    assert plan.ignored == () and plan.columns["RR"] == "P4"


@pytest.mark.parametrize(
    ("headers", "column_map", "message"),
    [
        (["time", "Notes"], None, r"no LF, RF, LR, RR column \(columns: time, Notes\)"),
        (["LF", "RF", "LR", "RR"], None, "no time column"),
        (["time", "LF", "RF", "LR", "RR", "Left Rear"], None, "2 columns read as LR"),
        (["time", "LF", "RF", "LR", "RR"], {"LR": "X"}, "--map LR=X: no column 'X'"),
        (["Time", "Field"], None, "no LF, RF, LR, RR column"),
    ],
)
def test_what_is_missing_is_refused(headers, column_map, message):
    with pytest.raises(ReadError, match=message) as info:
        resolve(headers, column_map)
    assert info.value.kind == "missing-column"


def test_long_layout():
    headers = ["Timestamp", "Name", "Field", "Value"]
    assert looks_long(headers) and not looks_long(["Time", "LF", "RF", "LR", "RR", "Value"])
    plan = resolve(headers, units="psi")
    assert plan.layout == "long" and dict(plan.units) == {}
    assert dict(plan.columns) == {
        "time": "Timestamp",
        "name": "Name",
        "field": "Field",
        "value": "Value",
    }
    assert "name" not in resolve(["Name", *VIMS]).columns  # only the long layout reads it


def test_field_channels():
    assert field_channel("Left Rear Suspension Cylinder Value kPa", None) == ("LR", "kpa")
    assert field_channel("LR", "psi") == ("LR", "psi")
    assert field_channel("Ground Speed Value km/h", "psi") == ("speed", "km/h")
    assert field_channel("Ground Speed Value mph", None) == ("speed", "mph")
    assert field_channel("Payload", {"payload": "short-tons"}) == ("payload", "short-tons")
    assert field_channel("Cycle Value", None) == ("cycle", None)
    assert field_channel("Engine Speed", None) == (None, None)
    assert field_channel("LR psi", "bar") == ("LR", "bar")  # --units overrides the field
    with pytest.raises(ReadError) as info:
        field_channel("Ground Speed Value mph", {"speed": "km/h"})
    assert info.value.kind == "unit"


def test_unit_options_and_channel_unit():
    assert unit_options(None) == {} and unit_options("PSI") == {"pressure": "psi"}
    with pytest.raises(UsageError, match="pressure units are kpa, psi, bar, mpa"):
        unit_options("atm")
    assert channel_unit("LF", None, None) == "kpa"
    assert channel_unit("LF", "bar", "bar") == "bar"
    assert channel_unit("LF", None, "bar") == "bar"
    assert channel_unit("LF", "bar", "psi") == "psi"  # --units over what a header states


def test_plan_is_a_plain_value():
    plan = ColumnPlan("wide", {"time": "t"}, {}, ())
    assert plan.read == ["t"] and plan.channels == () and plan.option_units is None


def test_a_missing_position_is_read_without():
    plan = resolve(["time", "LF", "RF", "LR"])
    assert plan.missing == ("RR",) and "RR" not in plan.units and "RR" not in plan.columns
    assert resolve(VIMS).missing == () and resolve(["Time", "Field", "Value"]).missing == ()


@pytest.mark.parametrize(
    ("header", "channel", "unit"),
    [
        ("Ground Speed (mph)", "speed", "mph"),
        ("Speed m/s", "speed", "m/s"),
        ("Ground Speed (km/h)", "speed", "km/h"),
        ("Ground Speed", "speed", "km/h"),
        ("Payload (tons)", "payload", "short-tons"),
        ("Payload tn", "payload", "short-tons"),
        ("Payload (long tons)", "payload", "long-tons"),
        ("Payload (t)", "payload", "t"),
        ("Payload", "payload", "t"),
    ],
)
def test_speed_and_payload_units_from_the_header(header, channel, unit):
    plan = resolve(["time", *POSITIONS, header])
    assert plan.columns[channel] == header and plan.channel_units[channel] == unit


def test_speed_and_payload_units_from_the_option():
    headers = ["time", *POSITIONS, "Speed", "Payload"]
    plan = resolve(headers, units=["speed=mph", "payload=long tons", "bar"])
    assert dict(plan.channel_units) == {"speed": "mph", "payload": "long-tons"}
    assert dict(plan.units) == dict.fromkeys(POSITIONS, "bar")
    with pytest.raises(ReadError, match="speed: the header says km/h but --units says mph"):
        resolve(["time", *POSITIONS, "Speed (km/h)"], units="speed=mph")


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("Speed (knots)", "Speed (knots): unknown speed unit 'knots' (haulcli converts km/h, mph"),
        ("LF (atm)", "LF (atm): unknown pressure unit 'atm' (haulcli converts kpa, psi, bar"),
        ("Payload [lb]", "Payload [lb]: unknown payload unit 'lb' (haulcli converts t, short-tons"),
    ],
)
def test_an_unknown_unit_on_a_used_channel_is_refused(header, message):
    headers = ["time", *POSITIONS, header]
    if header.startswith("LF"):
        headers = ["time", header, "RF", "LR", "RR"]
    with pytest.raises(ReadError) as info:
        resolve(headers)
    assert message in str(info.value)
    assert info.value.kind == "unit" and "--units" in str(info.value)
    assert resolve(["time", *POSITIONS, "Engine Temp (degC)"]).ignored == ("Engine Temp (degC)",)


@pytest.mark.parametrize(
    ("value", "kind", "unit"),
    [
        ("psi", "pressure", "psi"),
        ("PSI", "pressure", "psi"),
        ("pressure=bar", "pressure", "bar"),
        ("speed=mph", "speed", "mph"),
        ("speed=km/h", "speed", "km/h"),
        ("Speed=M/S", "speed", "m/s"),
        ("payload=tons", "payload", "short-tons"),
        ("payload=long-tons", "payload", "long-tons"),
        ("payload=t", "payload", "t"),
    ],
)
def test_unit_options(value, kind, unit):
    assert unit_options([value]) == {kind: unit}


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("atm", "pressure units are kpa, psi, bar, mpa"),
        ("speed=knots", "speed units are km/h, mph, m/s"),
        ("colour=red", "expected a pressure unit"),
    ],
)
def test_bad_unit_options(value, message):
    with pytest.raises(UsageError, match=message):
        unit_options([value])
    with pytest.raises(UsageError, match="two pressure units given"):
        unit_options(["psi", "bar"])


def test_the_time_header_states_a_unit():
    assert resolve(["ReadTime (UTC)", *POSITIONS]).time_unit == "utc"
    assert resolve(["Elapsed (ms)", *POSITIONS]).time_unit == "ms"
    assert resolve(["time", *POSITIONS]).time_unit is None
