"""The 10/10/20 payload policy, load placement and strut health over cycle rows."""

from __future__ import annotations

import pytest

from haulcli.pipeline.policy import (
    counted_loads,
    payload_policy,
    placement,
    strut_health,
    verdict,
)
from haulcli.profiles import POSITIONS

TARGET = 345.0


@pytest.mark.parametrize(
    ("payload", "expected"),
    [
        (300.0, "ok"),
        (TARGET, "ok"),
        (1.1 * TARGET, "ok"),  # exceeding 110 % is what counts
        (1.1 * TARGET + 0.01, "over_110"),
        (1.2 * TARGET, "over_110"),
        (1.2 * TARGET + 0.01, "over_120"),
        (None, None),
        (float("nan"), None),
    ],
)
def test_verdict_per_load(payload, expected):
    assert verdict(payload, TARGET) == expected


@pytest.mark.parametrize(
    ("loads", "verdict_", "failed"),
    [
        ([330.0] * 20, "pass", []),
        # exactly 10 % of the loads above 110 %: still within the clause
        ([320.0] * 18 + [385.0] * 2, "pass", []),
        ([350.0] * 10, "fail", ["mean_over_target"]),
        ([320.0] * 17 + [385.0] * 3, "fail", ["over_110_above_10_percent"]),
        ([320.0] * 19 + [420.0], "fail", ["load_over_120"]),
        (
            [360.0] * 8 + [420.0] * 2,
            "fail",
            ["mean_over_target", "over_110_above_10_percent", "load_over_120"],
        ),
    ],
    ids=["pass", "ten-percent-pass", "mean", "over-110", "over-120", "all-three"],
)
def test_policy_over_a_set(loads, verdict_, failed):
    result = payload_policy(loads, TARGET)
    assert result["verdict"] == verdict_ and result["failed"] == failed
    assert result["loads"] == len(loads)
    assert result["mean_t"] == pytest.approx(sum(loads) / len(loads))


def test_policy_without_loads_has_no_verdict():
    result = payload_policy([None, float("nan")], TARGET)
    assert result["loads"] == 0 and result["verdict"] is None and result["failed"] == []


def test_a_fleet_is_the_union_of_its_logs():
    one = [
        {"cycle": 0, "loading_s": 0, "payload_t": 410.0},
        {"cycle": 1, "loading_s": 90, "payload_t": 330.0},
    ]
    two = [
        {"cycle": 1, "loading_s": 80, "payload_t": 420.0},
        {"cycle": 2, "loading_s": 95, "payload_t": None},
    ]
    # The first log's leading partial load was loaded in an earlier log: not counted.
    assert counted_loads(one + two) == [330.0, 420.0]
    fleet = payload_policy(counted_loads(one + two), TARGET)
    assert fleet["loads"] == 2 and fleet["over_120"] == 1 and fleet["mean_t"] == 375.0


@pytest.mark.parametrize(
    ("front", "left", "expected"),
    [
        (1 / 3, 0.5, "ok"),
        (0.37, 0.53, "ok"),
        (0.40, 0.5, "front_heavy"),
        (0.26, 0.5, "rear_heavy"),
        (1 / 3, 0.58, "left_heavy"),
        (0.40, 0.42, "front_heavy+right_heavy"),
        (None, 0.5, None),
    ],
)
def test_placement(front, left, expected):
    assert placement(front, left, 1 / 3, 0.5, 0.05, 0.05) == expected


def _rows(charge_lr, payload_ratio=None, cycles=6):
    """Cycle rows with a given LR/RR gas-column ratio (RR the reciprocal), fronts healthy."""
    rows = []
    for k in range(cycles):
        ratio = charge_lr[k] if isinstance(charge_lr, list) else charge_lr
        row = {"cycle": k + 1}
        for p in POSITIONS:
            row[f"charge_ratio_{p}"] = {"LR": ratio, "RR": 1 / ratio}.get(p, 1.0)
            row[f"partner_ratio_{p}"] = 1.0
            row[f"payload_ratio_{p}"] = (payload_ratio or {}).get(p, 1.0)
            row[f"empty_stroke_m_{p}"] = 0.12
        rows.append(row)
    return rows


def test_healthy_struts_are_ok():
    health = strut_health(_rows([1.05, 0.95, 1.1, 0.9, 1.0, 1.02]), 0.2)
    assert {e["state"] for e in health.values()} == {"ok"}


def test_a_strut_losing_gas_is_under_charged_and_its_partner_ok():
    health = strut_health(_rows([1.0, 0.93, 0.86, 0.79, 0.72, 0.65]), 0.2)
    assert health["LR"]["state"] == "under-charged" and health["RR"]["state"] == "ok"
    assert health["LR"]["cycles"] == 6 and health["LR"]["cycles_out_of_band"] == 3
    assert health["LR"]["first_charge_ratio"] == 1.0 and health["LR"]["last_charge_ratio"] == 0.65
    assert {health[p]["state"] for p in ("LF", "RF")} == {"ok"}


def test_a_strut_with_almost_no_gas_is_collapsed():
    assert strut_health(_rows(0.4), 0.2)["LR"]["state"] == "collapsed"


def test_over_charged_when_the_long_column_also_carries_too_much():
    health = strut_health(_rows(0.6, {"RR": 1.3}), 0.2)
    assert health["RR"]["state"] == "over-charged" and health["LR"]["state"] == "ok"


def test_too_few_cycles_give_no_state():
    health = strut_health(_rows(0.5, cycles=2), 0.2)
    assert {e["state"] for e in health.values()} == {None}


def test_the_empty_stroke_ends_are_the_cycles_that_have_one():
    """A partial last cycle has a charge ratio but no empty travel: the last empty stroke
    is the latest cycle's that has one (the per-log report showed a dash)."""
    rows = _rows(1.0)
    for k, row in enumerate(rows):
        row["empty_stroke_m_LR"] = 0.12 - 0.01 * k
    rows[0]["empty_stroke_m_LR"] = rows[-1]["empty_stroke_m_LR"] = None
    lr = strut_health(rows, 0.2)["LR"]
    assert lr["first_empty_stroke_m"] == pytest.approx(0.11)
    assert lr["last_empty_stroke_m"] == pytest.approx(0.08)
