"""The payload calibration: fitted to a planted factor from the on-board channel and from
weighbridge tickets, outliers named, too little data refused, the written profile used
by analyze, and ``--payload-calibration onboard`` recorded in the summary."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pandas as pd
import pytest

from haulcli import contract
from haulcli.errors import UsageError
from haulcli.io import cycle_file
from haulcli.pipeline.payload_fit import fit_factor
from haulcli.profiles import load_truck
from haulcli.synth import cycles as synth

CYCLES = 20
# The haul scenario's whole cycles: the last loading's cycle runs to the log's end.
WHOLE = CYCLES - 1


@pytest.fixture(scope="module")
def haul(tmp_path_factory):
    """A 20-cycle payload-true log of truck T01 and its truth (what each cycle held)."""
    folder = tmp_path_factory.mktemp("haul")
    log, truth = folder / "T01_shift.csv", folder / "truth.csv"
    synth.write(log, cycles=CYCLES, seed=11, scenario="haul", truth=truth)
    with open(truth, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return log, rows


def _planted(source, target, factor: float, seed: int, drop_payload: bool = False):
    """The log with its Payload column × ``factor`` and 2 % multiplicative noise."""
    frame = pd.read_csv(source)
    if drop_payload:
        frame = frame.drop(columns="Payload")
    else:
        noise = 1 + np.random.default_rng(seed).normal(0, 0.02, len(frame))
        frame["Payload"] = (frame["Payload"] * factor * noise).round(3)
    frame.to_csv(target, index=False)
    return target


def _tickets(path, truth, factor: float, count: int = 10, truck="T01", extra=()):
    """Weighbridge tickets of the first ``count`` loads, weighed halfway along their
    loaded travel: tonnes = factor × the load's true payload; ``extra`` rows appended."""
    with open(path, "w", newline="") as fh:
        out = csv.writer(fh, lineterminator="\n")
        out.writerow(["truck", "time", "tonnes"])
        for row in truth[:count]:
            out.writerow([truck, _halfway(row), f"{factor * float(row['payload_t']):.3f}"])
        out.writerows(extra)
    return path


def _halfway(row) -> str:
    at = pd.Timestamp(row["loading_start"]) + pd.Timedelta(
        seconds=int(row["loading_s"]) + int(row["travel_loaded_s"]) // 2
    )
    return at.strftime("%Y-%m-%dT%H:%M:%SZ")


def _calibrate(run, *args):
    result = run("calibrate-payload", *args, "--json")
    data = json.loads(result.stdout) if result.exit_code == 0 else None
    return result, data


def _summary(folder, stem):
    return json.loads((folder / f"{stem}.summary.json").read_text())


def _rows(folder, stem):
    """The cycle rows of a log analyzed into ``folder``, from its cycles file."""
    return cycle_file.cycle_rows(_summary(folder, stem), contract.LogOutputs(folder, stem))


# -- the fit itself ----------------------------------------------------------------------


def test_the_fit_is_least_squares_through_the_origin_after_the_outliers():
    rng = np.random.default_rng(4)
    strut = rng.uniform(300, 360, 30)
    reference = 0.8 * strut * (1 + rng.normal(0, 0.01, 30))
    reference[[4, 17]] *= (1.3, 0.75)
    fit = fit_factor(strut, reference)
    assert fit.rejected == (4, 17) and fit.used == 28
    keep = np.ones(30, bool)
    keep[[4, 17]] = False
    x, y = strut[keep], reference[keep]
    assert fit.factor == pytest.approx((x @ y) / (x @ x), rel=1e-12)
    residual = y - fit.factor * x
    assert fit.standard_error == pytest.approx(
        math.sqrt(residual @ residual / 27 / (x @ x)), rel=1e-12
    )
    assert abs(fit.factor - 0.8) < 3 * fit.standard_error
    assert 0.5 < fit.rms_spread_pct < 1.5 and 0.5 < fit.robust_spread_pct < 1.5
    assert fit.residual_pct[4] < -20 and fit.residual_pct[17] > 30  # strut reads low, high


def test_too_few_loads_are_refused_with_the_reason():
    with pytest.raises(UsageError, match="2 loads with both a strut payload and a reference"):
        fit_factor([300.0, 310.0, float("nan")], [240.0, 250.0, 260.0])
    with pytest.raises(UsageError, match="only 2 of 3 loads agree"):
        fit_factor([300.0] * 3, [240.0, 240.0, 400.0])


def test_the_per_axle_model_finds_a_front_factor_of_its_own():
    rng = np.random.default_rng(4)
    front = rng.uniform(60, 130, 40)  # loads placed forward and back: shares vary
    rear = rng.uniform(200, 270, 40)
    noise = 1 + rng.normal(0, 0.005, 40)
    skewed = fit_factor(front + rear, (1.1 * front + 0.9 * rear) * noise, front, rear)
    axle = skewed.per_axle
    assert axle.warranted and axle.significant and axle.beyond_sigmas
    assert abs(axle.front_factor - 1.1) < 3 * axle.front_standard_error
    assert abs(axle.rear_factor - 0.9) < 3 * axle.rear_standard_error
    # The F statistic of one added parameter is the squared t of the difference.
    assert axle.f_statistic == pytest.approx(
        (axle.difference / axle.difference_standard_error) ** 2, rel=1e-9
    )
    assert axle.verdict.startswith("a per-axle factor is warranted")
    alike = fit_factor(front + rear, 0.9 * (front + rear) * noise, front, rear)
    assert not alike.per_axle.warranted
    assert alike.per_axle.verdict.startswith("one factor suffices")
    fixed = fit_factor(front + rear, 0.9 * (front + rear), front, 2 * front)
    assert fixed.per_axle is None and "cannot be told apart" in fixed.per_axle_note


# -- calibrate-payload -------------------------------------------------------------------


@pytest.mark.parametrize(("factor", "seed"), [(0.8, 1), (1.2, 2)])
def test_the_onboard_channel_gives_the_planted_factor(run, haul, tmp_path, factor, seed):
    log = _planted(haul[0], tmp_path / "T01_planted.csv", factor, seed)
    out = tmp_path / "my-truck.toml"
    result, data = _calibrate(run, log, "--out", out)
    assert result.exit_code == 0, result.output
    assert data["reference"] == "onboard" and data["used"] == WHOLE and data["rejected"] == 0
    assert data["factor"] == pytest.approx(factor, rel=0.01)
    assert 0 < data["standard_error"] < 0.01 * factor
    truck = load_truck(str(out))
    assert truck.payload_calibration == data["factor"] and truck.name == "cat-797b-calibrated"
    assert "against the on-board payload channel" in truck.description
    assert out.read_text().startswith("# Written by haulcli calibrate-payload")
    table = run("calibrate-payload", log, "--out", tmp_path / "again.toml")
    assert table.exit_code == 0 and "factor" in table.stdout and "cycles used" in table.stdout
    assert f"{data['factor']:.5f}" in table.stdout and "Per axle:" in table.stdout


def test_weighbridge_tickets_give_the_planted_factor(run, haul, tmp_path):
    log, truth = haul
    tickets = _tickets(tmp_path / "tickets.csv", truth, 1.2)
    args = ("--weighbridge", tickets, "--truck-id-from", r"^(T\d+)_", "--out")
    result, data = _calibrate(run, log, *args, tmp_path / "wb.toml")
    assert result.exit_code == 0, result.output
    assert data["reference"] == "weighbridge" and data["used"] == 10
    assert data["factor"] == pytest.approx(1.2, rel=0.01)
    assert data["tickets_not_used"] == [] and data["outliers"] == []
    assert [load["cycle"] for load in data["loads"]] == list(range(1, 11))
    assert "weighbridge tickets (tickets.csv)" in load_truck(str(tmp_path / "wb.toml")).description


def test_an_outlier_ticket_is_named_and_left_out(run, haul, tmp_path):
    log, truth = haul
    wrong = truth[5]  # cycle 6 weighed with another truck's load
    tickets = _tickets(tmp_path / "tickets.csv", truth, 0.8)
    lines = tickets.read_text().splitlines()
    lines[6] = f"T01,{_halfway(wrong)},{1.3 * 0.8 * float(wrong['payload_t']):.3f}"
    tickets.write_text("\n".join(lines) + "\n")
    args = ("--weighbridge", tickets, "--truck-id-from", r"^(T\d+)_", "--out", tmp_path / "o.toml")
    result, data = _calibrate(run, log, *args)
    assert result.exit_code == 0, result.output
    assert data["factor"] == pytest.approx(0.8, rel=0.01) and data["used"] == 9
    (outlier,) = data["outliers"]
    assert outlier["cycle"] == 6 and outlier["ticket_line"] == 7 and not outlier["used"]
    assert outlier["reference_t"] == pytest.approx(1.3 * 0.8 * float(wrong["payload_t"]), 1e-3)
    assert outlier["residual_pct"] == pytest.approx(100 * (1 / 1.3 - 1), abs=1.5)
    table = run("calibrate-payload", log, *args)
    assert table.exit_code == 0 and "Outliers" in table.stdout
    row = next(line for line in table.stdout.splitlines() if "T01_shift.csv" in line)
    assert "│ 6 " in row and f"│ {outlier['residual_pct']:.1f} " in row


def test_tickets_that_cannot_be_matched_are_reported_not_guessed(run, haul, tmp_path):
    log, truth = haul
    second = pd.Timestamp(truth[1]["loading_start"]) + pd.Timedelta(seconds=30)
    extra = [
        ["T01", "2024-03-04T06:00:10Z", "300"],  # in the seconds before the first loading
        ["T01", second.strftime("%Y-%m-%dT%H:%M:%SZ"), "300"],  # a second ticket on cycle 2
        ["T01", "2024-03-09T06:00:00Z", "300"],  # days after the log
        ["T07", _halfway(truth[3]), "300"],  # another truck's
    ]
    tickets = _tickets(tmp_path / "tickets.csv", truth, 1.0, extra=extra)
    args = ("--weighbridge", tickets, "--truck-id-from", r"^(T\d+)_", "--out", tmp_path / "o.toml")
    result, data = _calibrate(run, log, *args)
    assert result.exit_code == 0, result.output
    reasons = {t["line"]: t["reason"] for t in data["tickets_not_used"]}
    assert "cycle 0 is not a whole load" in reasons[12]
    assert reasons[3] == reasons[13] and "tickets on lines 3, 13 all fall on" in reasons[3]
    assert reasons[14] == "in no cycle of its truck's logs" and set(reasons) == {3, 12, 13, 14}
    assert data["tickets_other_trucks"] == 1 and data["used"] == 9
    table = run("calibrate-payload", log, *args)
    assert "Tickets not used" in table.stdout and "1 ticket of other trucks ignored" in table.stdout


def test_tickets_of_no_log_s_truck_say_how_to_name_the_trucks(run, haul, tmp_path):
    log, truth = haul
    tickets = _tickets(tmp_path / "tickets.csv", truth, 1.0)
    result = run("calibrate-payload", log, "--weighbridge", tickets, "--out", tmp_path / "o.toml")
    assert result.exit_code == 2
    assert "no ticket is of the logs' trucks (T01_shift); the tickets name T01" in result.stderr
    assert "--truck-id-from" in result.stderr and not (tmp_path / "o.toml").exists()


def test_fewer_than_three_cycles_are_refused(run, haul, tmp_path):
    log, truth = haul
    tickets = _tickets(tmp_path / "tickets.csv", truth, 1.0, count=2)
    args = ("--weighbridge", tickets, "--truck-id-from", r"^(T\d+)_", "--out", tmp_path / "o.toml")
    result = run("calibrate-payload", log, *args)
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert (
        "2 whole cycles with matched weighbridge tickets: at least 3 are needed to fit a "
        "payload calibration" in result.stderr
    )
    short = tmp_path / "short.csv"
    synth.write(short, cycles=3, seed=5, scenario="haul")  # two whole cycles
    result = run("calibrate-payload", short, "--out", tmp_path / "o.toml")
    assert result.exit_code == 2
    assert "2 whole cycles with on-board readings: at least 3 are needed" in result.stderr
    assert not (tmp_path / "o.toml").exists()


def test_a_log_without_the_onboard_channel_is_refused(run, haul, tmp_path):
    log = _planted(haul[0], tmp_path / "T01_bare.csv", 1.0, 0, drop_payload=True)
    result = run("calibrate-payload", log, "--out", tmp_path / "o.toml")
    assert result.exit_code == 2
    assert f"{log}: no on-board payload channel to calibrate against" in result.stderr
    assert "--weighbridge" in result.stderr


def test_unreadable_inputs_and_outputs_exit_1(run, haul, tmp_path):
    log, _ = haul
    bad = tmp_path / "tickets.csv"
    bad.write_text("truck,time,tonnes\nT01,yesterday noon,300\n")
    result = run("calibrate-payload", log, "--weighbridge", bad, "--out", tmp_path / "o.toml")
    assert result.exit_code == 1
    assert "tickets.csv:2: time 'yesterday noon' is neither an ISO 8601 time" in result.stderr
    bad.write_text("truck,when,weight\nT01,2024-03-04T06:00:00Z,300\n")
    result = run("calibrate-payload", log, "--weighbridge", bad, "--out", tmp_path / "o.toml")
    assert result.exit_code == 1 and "no time or tonnes column" in result.stderr
    (tmp_path / "file").write_text("x")
    result = run("calibrate-payload", log, "--out", tmp_path / "file" / "o.toml")
    assert result.exit_code == 1 and "nothing was written" in result.stderr
    assert "Traceback" not in result.output


# -- the profile written, and analyze ----------------------------------------------------


def test_analyze_with_the_written_profile_scales_the_payload(run, haul, tmp_path):
    log = _planted(haul[0], tmp_path / "T01_planted.csv", 0.8, 3)
    profile = tmp_path / "my-truck.toml"
    result, data = _calibrate(run, log, "--out", profile)
    assert result.exit_code == 0, result.output
    plain, calibrated = tmp_path / "plain", tmp_path / "calibrated"
    assert run("analyze", log, "--out", plain, "--seconds", "none", "-q").exit_code == 0
    result = run("analyze", log, "--out", calibrated, "--seconds", "none", "-q", "--truck", profile)
    assert result.exit_code == 0, result.output
    after = _summary(calibrated, log.stem)
    assert after["parameters"]["truck"] == "cat-797b-calibrated"
    assert after["parameters"]["truck_source"] == str(profile)
    factor = data["factor"]
    for a, b in zip(_rows(plain, log.stem), _rows(calibrated, log.stem), strict=True):
        for column in ("payload_t", "payload_front_t", "payload_rear_t"):
            if a[column] is None:
                assert b[column] is None
            else:
                assert b[column] == pytest.approx(factor * a[column], rel=1e-9)
    assert after["cycles"]["payload_calibration"] == {
        "requested": "profile",
        "factor": contract.round_number(factor, "factor"),  # the summary's numbers by the rule
        "source": "profile",
        "standard_error": None,
        "cycles": None,
        "rejected": None,
        "note": None,
    }
    # Calibrated against this very channel, the strut payload now agrees with it.
    assert abs(after["cycles"]["payload"]["onboard_diff_pct"]) < 0.5


def test_analyze_onboard_fits_the_factor_and_records_it(run, haul, tmp_path):
    log = _planted(haul[0], tmp_path / "T01_planted.csv", 0.8, 4)
    plain, fitted = tmp_path / "plain", tmp_path / "fitted"
    result = run("analyze", log, "--out", plain, "--seconds", "none", "-q")
    assert result.exit_code == 0, result.output
    args = ("--seconds", "none", "-q", "--payload-calibration", "onboard")
    result = run("analyze", log, "--out", fitted, *args)
    assert result.exit_code == 0, result.output
    before, after = _summary(plain, log.stem), _summary(fitted, log.stem)
    calibration = after["cycles"]["payload_calibration"]
    assert calibration["source"] == calibration["requested"] == "onboard"
    assert calibration["factor"] == pytest.approx(0.8, rel=0.01)
    assert calibration["cycles"] == WHOLE and calibration["rejected"] == 0
    assert 0 < calibration["standard_error"] < 0.01 and calibration["note"] is None
    # The same fit as calibrate-payload's over the same cycles.
    _, data = _calibrate(run, log, "--out", tmp_path / "p.toml")
    # (the summary written by the precision rule: the fit's factor to 4 decimals)
    assert calibration["factor"] == contract.round_number(data["factor"], "factor")
    factor = data["factor"]
    for a, b in zip(_rows(plain, log.stem), _rows(fitted, log.stem), strict=True):
        if a["payload_t"] is None:
            continue
        assert b["payload_t"] == pytest.approx(factor * a["payload_t"], rel=1e-9)
        assert b["payload_front_t"] == pytest.approx(factor * a["payload_front_t"], rel=1e-9)
        onboard = b["onboard_payload_t"]
        assert b["payload_diff_pct"] == pytest.approx(100 * (b["payload_t"] - onboard) / onboard)
        assert b["policy"] == ("ok" if b["payload_t"] <= 1.1 * 345 else "over_110")
    payload, policy = after["cycles"]["payload"], after["cycles"]["policy"]
    # (each mean written to 0.01 t: the rule's step, once before and once after scaling)
    expected = factor * before["cycles"]["payload"]["mean_t"]
    assert payload["mean_t"] == pytest.approx(expected, abs=0.01 * (1 + factor))
    assert policy["mean_t"] == pytest.approx(payload["mean_t"]) and policy["verdict"] == "pass"
    # The CSV carries the same numbers as the Parquet file, to 0.01 t.
    with open(fitted / f"{log.stem}.cycles.csv", newline="") as fh:
        first = next(r for r in csv.DictReader(fh) if r["cycle"] == "1")
    assert float(first["payload_t"]) == round(_rows(fitted, log.stem)[1]["payload_t"], 2)


def test_by_default_the_summary_says_the_profile_s_factor_1(run, haul, tmp_path):
    result = run("analyze", haul[0], "--out", tmp_path, "--seconds", "none", "-q")
    assert result.exit_code == 0, result.output
    calibration = _summary(tmp_path, haul[0].stem)["cycles"]["payload_calibration"]
    assert calibration["source"] == calibration["requested"] == "profile"
    assert calibration["factor"] == 1.0 and calibration["standard_error"] is None


def test_onboard_without_enough_cycles_keeps_the_profile_s_factor_and_says_why(run, tmp_path):
    short = tmp_path / "short.csv"
    synth.write(short, cycles=2, seed=6, scenario="haul")
    result = run("analyze", short, "--out", tmp_path / "o", "--payload-calibration", "onboard")
    assert result.exit_code == 0, result.output
    assert "1 whole cycle with an on-board payload reading, 3 needed" in result.stderr
    calibration = _summary(tmp_path / "o", "short")["cycles"]["payload_calibration"]
    assert calibration["requested"] == "onboard" and calibration["source"] == "profile"
    assert calibration["factor"] == 1.0 and "the profile's factor was kept" in calibration["note"]


def test_batch_fits_each_log_and_redoes_logs_calibrated_otherwise(run, haul, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    _planted(haul[0], logs / "T01_a.csv", 0.8, 5)
    _planted(haul[0], logs / "T02_a.csv", 1.2, 6)
    out = tmp_path / "out"
    args = ("--out", out, "-j", "1", "--truck-id-from", r"^(T\d+)_")
    assert run("batch", logs, *args, "-q", "--payload-calibration", "onboard").exit_code == 0
    fleet = pd.read_csv(out / "fleet" / "logs.csv")
    assert fleet["payload_calibration_source"].tolist() == ["onboard", "onboard"]
    assert fleet["payload_calibration"].tolist() == pytest.approx([0.8, 1.2], rel=0.01)
    summary = json.loads((out / "fleet" / "summary.json").read_text())
    assert summary["options"]["payload_calibration"] == "onboard"
    again = run("batch", logs, *args, "--payload-calibration", "onboard")
    assert "2 logs: 0 analyzed, 2 up to date" in again.stdout
    redone = run("batch", logs, *args)  # calibrated from the profile now: both redone
    assert "2 logs: 2 analyzed, 0 up to date" in redone.stdout
    fleet = pd.read_csv(out / "fleet" / "logs.csv")
    assert fleet["payload_calibration_source"].tolist() == ["profile", "profile"]
    assert fleet["payload_calibration"].tolist() == [1.0, 1.0]


def test_tickets_without_a_truck_column_are_the_one_truck_s(run, haul, tmp_path):
    log, truth = haul
    tickets = tmp_path / "tickets.csv"
    rows = [f"{_halfway(r)};{1.1 * float(r['payload_t']):.3f}" for r in truth[:6]]
    tickets.write_text("Time;Net_t\n" + "\n".join(rows) + "\n")  # semicolons, other names
    result, data = _calibrate(run, log, "--weighbridge", tickets, "--out", tmp_path / "o.toml")
    assert result.exit_code == 0, result.output
    assert data["used"] == 6 and data["factor"] == pytest.approx(1.1, rel=0.01)
    other = tmp_path / "T02_shift.csv"
    other.write_bytes(log.read_bytes())
    result = run("calibrate-payload", log, other, "--weighbridge", tickets, "--out", tmp_path / "o")
    assert result.exit_code == 2
    assert "tickets name no truck, and the logs are of 2 trucks (T01_shift, T02_shift)" in (
        result.stderr
    )
