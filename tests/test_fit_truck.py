"""``fit-truck``: a truck fitted from its own logs, against the generator's true loads
(tests/coarse_day.py), with and without the on-board payload channel."""

from __future__ import annotations

import pytest
from coarse_day import day
from helpers import wide_log

from haulcli.calibrate.truck import fit_truck
from haulcli.errors import UsageError
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.profiles import spec as specs


def _log(folder, onboard=True, **kw):
    frame, truth = day(hauls=kw.pop("hauls", 12), gaps=(3,), face_before=7, **kw)
    if not onboard:
        frame = frame.drop(columns="payload")
    folder.mkdir(parents=True, exist_ok=True)
    log = folder / "day.csv"
    frame.to_csv(log, index=False)
    return str(log), truth[truth.haul].payload_t.mean()


def _mean_payload(log, truck, folder):
    result = analyze_log(log, folder, truck, Options(), ReadOptions(), "none")
    return result.summary["cycles"]["payload"]["mean_t"]


# The generator's 793F-class truck: 163 t empty, 48/52, unsprung 6 t a front wheel and
# 38 t on the rear axle (the profile's estimates: 6.5 t and 37.6 t).
@pytest.mark.parametrize("scale", [0.6, 1.0, 1.9])  # the log's areas, so its pressures
def test_without_the_onboard_channel_the_day_is_within_five_percent(tmp_path, scale):
    log, truth = _log(tmp_path / "log", onboard=False, seed=2, scale=scale)
    fit = fit_truck([log], load_truck("cat-793f"), Options(), ReadOptions())
    assert fit.refinement is None
    mean = _mean_payload(log, fit.truck, tmp_path / "out")
    assert abs(mean / truth - 1) < 0.05
    names = [v.name for v in fit.values]
    assert names == ["tare LF", "tare RF", "tare LR", "tare RR", "area front", "area rear"]
    assert all(v.standard_error > 0 and v.basis for v in fit.values)


def test_with_the_onboard_channel_the_day_is_within_two_percent(tmp_path):
    # A truck whose unsprung masses are not the estimates' (rear axle 50 t, not 37.6 t).
    log, truth = _log(tmp_path / "log", seed=4, scale=1.3, unsprung_rear_t=50.0)
    plain = fit_truck([log], load_truck("cat-793f"), Options(), ReadOptions())
    assert plain.refinement is not None and plain.refinement["loads"] >= 8
    mean = _mean_payload(log, plain.truck, tmp_path / "out")
    assert abs(mean / truth - 1) < 0.02
    assert [v.name for v in plain.values][-2:] == ["refined area front", "refined area rear"]


def test_the_unsprung_estimate_moves_the_payload_as_docs_say(tmp_path):
    # The fit takes each axle's sprung empty weight as the published weight less the
    # unsprung estimate; a truck whose true unsprung mass differs reads each axle's
    # payload by (estimated sprung / true sprung): docs/payload.md, the assumptions.
    spec = load_truck("cat-793f").spec
    u = specs.unsprung_t(spec)
    empty_t = 163.0
    pay_front = (0.333 * (empty_t + 235.0) - 0.48 * empty_t) / 235.0  # the generator's
    for rear_t in (38.0, 50.0):
        log, truth = _log(
            tmp_path / f"{rear_t:g}", onboard=False, seed=6, hauls=8, unsprung_rear_t=rear_t
        )
        fit = fit_truck([log], load_truck("cat-793f"), Options(), ReadOptions())
        ratio = _mean_payload(log, fit.truck, tmp_path / f"{rear_t:g}-out") / truth
        front = (spec.empty_front_share * spec.empty_weight_t - 2 * u["front_wheel"]) / (
            0.48 * empty_t - 12.0
        )
        rear = ((1 - spec.empty_front_share) * spec.empty_weight_t - u["rear_axle"]) / (
            0.52 * empty_t - rear_t
        )
        predicted = pay_front * front + (1 - pay_front) * rear
        assert abs(ratio - predicted) < 0.015, (rear_t, ratio, predicted)
    # 12 t more on the rear axle than estimated reads the day about 20 % heavy.
    assert predicted > 1.15


def test_three_makes_each_within_three_percent_after_fitting(tmp_path):
    for i, (name, empty_t, loads) in enumerate(
        [
            ("cat-793f", 163.3, (200.0, 250.0)),
            ("komatsu-930e", 210.0, (260.0, 320.0)),
            ("liebherr-t284", 237.0, (330.0, 390.0)),
        ]
    ):
        spec = load_truck(name).spec
        log, truth = _log(
            tmp_path / name,
            seed=10 + i,
            empty_t=empty_t,
            empty_front=spec.empty_front_share,
            loads=loads,
            scale=0.8 + 0.4 * i,
        )
        fit = fit_truck([log], load_truck(name), Options(), ReadOptions())
        mean = _mean_payload(log, fit.truck, tmp_path / f"{name}-out")
        assert abs(mean / truth - 1) < 0.03, name


def test_the_fit_refuses_where_the_logs_cannot_tell(tmp_path):
    log, _ = _log(tmp_path / "log", seed=1, hauls=3)
    with pytest.raises(UsageError, match="no published weights"):
        fit_truck([log], load_truck("cat-797b"), Options(), ReadOptions())
    # A log of a truck that only stood loaded: no empty truck, one level.
    still = wide_log(tmp_path / "still.csv", n=600)
    with pytest.raises(UsageError, match="no log shows the empty truck standing") as caught:
        fit_truck([str(still)], load_truck("cat-793f"), Options(), ReadOptions())
    assert "still.csv: it does not show an empty and a loaded truck" in str(caught.value)


def test_fit_truck_command_writes_a_profile_that_loads(run, tmp_path):
    log, _ = _log(tmp_path / "log", seed=3, hauls=6)
    out = tmp_path / "t07.toml"
    result = run("fit-truck", log, "--truck", "cat-793f", "--out", out)
    assert result.exit_code == 0, result.output
    fitted = load_truck(str(out))
    assert fitted.placement_against == "profile" and fitted.spec.model == "793F"
    assert "refined:" in " ".join(result.output.split())
    result = run("fit-truck", log, "--truck", "cat-797b", "--out", tmp_path / "x.toml")
    assert result.exit_code == 2
    assert "no published weights" in " ".join(result.stderr.split())
    assert not (tmp_path / "x.toml").exists()
