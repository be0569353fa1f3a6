"""The per-second pipeline: the contract, events, oil sand standing and moving, memory."""

import csv

import numpy as np
import pandas as pd
import pytest
from helpers import SAMPLES, wide_log
from numpy.testing import assert_allclose

from haulcli.contract import OILSAND_COLUMNS, RIGID_COLUMNS, columns, csv_digits
from haulcli.errors import HaulError
from haulcli.io import readers
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.models import oilsand, suspension
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.reports.comparison import compare

TRUCK = load_truck()
CONTRACT = [
    "time",
    "position",
    "pressure_kpa",
    "strut_force_kn",
    "stroke_m",
    "strut_travel_m",
    "suspension_strain",
    "bottoming_out",
    "tire_force_kn",
    "g_level",
    "tire_deflection_m",
    "footprint_m2",
    "tire_strain",
    "spring_stiffness_kn_per_m",
    "damping_ratio",
    "damping_kn_s_per_m",
]
GROUND = [
    "sinkage_m",
    "tire_deflection_oilsand_m",
    "contact_area_m2",
    "ground_stress_kpa",
    "ground_strain_elastic",
    "ground_strain_delayed",
    "ground_strain_permanent",
    "ground_strain_total",
    "rut_depth_m",
]


def run(path, tmp_path, fmt="parquet", **options):
    """Analyze ``path``; the per-second table read back (Parquet by default: every digit
    the models give, where the CSV holds each number at its unit's precision)."""
    result = analyze_log(str(path), tmp_path, TRUCK, Options(**options), ReadOptions(), fmt)
    seconds = tmp_path / f"{path.stem}.seconds.{fmt}"
    frame = pd.read_csv(seconds) if fmt == "csv" and seconds.exists() else None
    if fmt == "parquet" and seconds.exists():
        frame = pd.read_parquet(seconds)
    return result, frame


def test_contract_columns_exactly():
    # The per-second contract (docs/outputs.md): names, order, total_strain last.
    assert columns("rigid") == [*CONTRACT, "total_strain"]
    assert columns("oilsand") == [*CONTRACT, *GROUND, "total_strain"]
    assert list(RIGID_COLUMNS) == CONTRACT[2:] and list(OILSAND_COLUMNS) == GROUND


def test_rows_ordered_by_time_then_position_and_values_from_the_models(tmp_path):
    log = wide_log(tmp_path / "log.csv", [10107.0, 9000.0, 20214.0, 15000.0], n=5)
    result, frame = run(log, tmp_path / "out")
    assert not result.failed
    assert list(frame.columns) == columns("rigid")
    assert frame["position"].tolist() == ["LF", "RF", "LR", "RR"] * 5
    assert frame["time"].tolist() == list(np.repeat(np.arange(5.0), 4))
    lr = frame[frame.position == "LR"].iloc[0]
    # 1 g on the rear: 2080 kN over two tires, 0.277 m deflection (thesis Table 3.3).
    assert_allclose(lr.strut_force_kn, 20214.0 * 0.1029)
    assert_allclose(lr.tire_deflection_m, 0.277, atol=0.0005)
    assert_allclose(lr.g_level, 20214.0 * 0.1029 / 2 / 1040.0)
    assert_allclose(lr.stroke_m, suspension.available_stroke(20214.0, 2020.0, 0.152))
    assert_allclose(lr.total_strain, lr.suspension_strain + lr.tire_strain)


def test_dropped_samples_are_not_in_the_output(tmp_path):
    lr = np.full(6, 15000.0)
    lr[2] = np.nan
    lr[4] = -3.0
    log = wide_log(tmp_path / "log.csv", [9000.0, 9000.0, lr, 15000.0], n=6)
    result, frame = run(log, tmp_path / "out")
    assert not result.failed and result.problems.warnings == 2
    assert frame[frame.position == "LR"]["time"].tolist() == [0.0, 1.0, 3.0, 5.0]
    assert result.summary["quality"]["dropped_samples"]["LR"] == 2
    assert len(frame) == 22


def test_bottoming_events(tmp_path):
    lr = np.full(20, 15000.0)
    lr[[3, 4, 5, 12]] = [26000.0, 28000.0, 25500.0, 30000.0]
    rr = np.full(20, 15000.0)
    rr[12] = 18000.0  # the frame takes the one-second jolt: a real event, not a glitch
    log = wide_log(tmp_path / "log.csv", [9000.0, 9000.0, lr, rr], n=20)
    result, frame = run(log, tmp_path / "out")
    assert result.summary["events"]["count"] == 2
    events = list(csv.DictReader(open(tmp_path / "out" / "log.events.csv")))
    events = [
        {
            k: float(v) if k not in ("position", "cycle", "onboard_payload_t", "speed_kmh") else v
            for k, v in e.items()
        }
        for e in events
    ]
    assert [(e["position"], e["start"], e["end"], e["duration_s"]) for e in events] == [
        ("LR", 3.0, 5.0, 3.0),
        ("LR", 12.0, 12.0, 1.0),
    ]
    # events.csv holds the stroke at its unit's precision (docs/outputs.md, "Numbers").
    half_step = 0.5 * 10.0 ** -csv_digits("min_stroke_m")
    assert_allclose(
        events[0]["min_stroke_m"],
        suspension.available_stroke(28000.0, 2020.0, 0.152),
        rtol=0,
        atol=half_step,
    )
    assert events[0]["peak_pressure_kpa"] == 28000.0
    assert result.summary["positions"]["LR"]["bottoming_seconds"] == 4
    assert frame.bottoming_out.sum() == 4


def test_small_chunks_give_the_same_outputs(tmp_path, monkeypatch):
    # State carried across chunks (events, stops, Burgers memory, extremes) must not
    # depend on where the chunks are cut.
    whole, frame = run(
        SAMPLES / "cycle_parquet.parquet", tmp_path / "a", "parquet", ground="oilsand"
    )
    monkeypatch.setattr(readers, "BATCH_ROWS", 37)
    cut, frame2 = run(
        SAMPLES / "cycle_parquet.parquet", tmp_path / "b", "parquet", ground="oilsand"
    )
    pd.testing.assert_frame_equal(frame, frame2, check_exact=False, rtol=1e-12)
    # Sums cut at other places differ in the last bits only.
    for name in ("cycle_parquet.summary.json", "cycle_parquet.cycles.csv"):
        assert compare(tmp_path / "a" / name, tmp_path / "b" / name, rtol=1e-12).same
    assert whole.summary["events"] == cut.summary["events"]


def test_oilsand_moving_is_one_second_of_fresh_ground(tmp_path):
    log = wide_log(tmp_path / "log.csv", n=10)
    _, frame = run(log, tmp_path / "out", ground="oilsand", ground_mode="moving", passes=3)
    lr = frame[frame.position == "LR"]
    stress = lr.ground_stress_kpa.to_numpy()
    creep = oilsand.burgers_creep(stress, 1.0)
    assert_allclose(lr.ground_strain_permanent, creep.permanent)
    assert_allclose(lr.ground_strain_delayed, creep.delayed)
    # F_t / (A_os δ_os) = k_p, and C from the pass number (n = 3).
    force = lr.tire_force_kn.to_numpy()
    assert_allclose(force / (lr.contact_area_m2 * lr.sinkage_m), 5500.0, rtol=1e-9)
    c = oilsand.oilsand_constant(3)
    assert_allclose(lr.sinkage_m, oilsand.sinkage(force, TRUCK.tire.modulus, 3.84, c))
    assert_allclose(lr.rut_depth_m, creep.permanent * 3 * np.sqrt(lr.contact_area_m2))


def test_oilsand_standing_carries_the_stop_history(tmp_path):
    log = wide_log(tmp_path / "log.csv", n=30)
    _, frame = run(log, tmp_path / "out", ground="oilsand", ground_mode="standing")
    lr = frame[frame.position == "LR"]
    stress = lr.ground_stress_kpa.to_numpy()
    # C falls with each second of the stop (n = 1, 2, ...), so sinkage and stress rise.
    assert np.all(np.diff(stress) > 0)
    expected = oilsand.burgers_strain(stress)
    assert_allclose(lr.ground_strain_delayed, expected.delayed, rtol=1e-10)
    assert_allclose(lr.ground_strain_permanent, expected.permanent, rtol=1e-10)
    assert np.all(np.diff(lr.rut_depth_m) > 0)


def test_memory_restarts_after_a_long_gap_only(tmp_path):
    time = np.r_[np.arange(10.0), np.arange(13.0, 20.0), np.arange(40.0, 50.0)]
    log = wide_log(tmp_path / "log.csv", n=len(time), time=time)
    result, frame = run(log, tmp_path / "out", ground="oilsand", ground_mode="standing")
    lr = frame[frame.position == "LR"].set_index("time")
    assert result.summary["quality"]["gaps"] == 2
    # A 3 s gap is bridged: the delayed strain decays over it; n counts on.
    assert lr.loc[13.0, "ground_strain_permanent"] > lr.loc[9.0, "ground_strain_permanent"]
    # A 20 s gap (> --max-gap 5) restarts the stop: the first second again.
    assert_allclose(lr.loc[40.0, "ground_strain_permanent"], lr.loc[0.0, "ground_strain_permanent"])
    assert_allclose(lr.loc[40.0, "ground_stress_kpa"], lr.loc[0.0, "ground_stress_kpa"])


def test_standing_and_moving_from_the_speed_channel(tmp_path):
    speed = np.r_[np.zeros(5), np.full(5, 20.0), np.zeros(5)]
    log = wide_log(tmp_path / "log.csv", n=15, extra={"Ground Speed": speed})
    result, frame = run(log, tmp_path / "out", ground="oilsand")
    assert result.summary["quality"]["standing_seconds"] == 10
    lr = frame[frame.position == "LR"].set_index("time")
    # Each stop starts a fresh patch: second 10 equals second 0.
    assert_allclose(lr.loc[10.0, "ground_strain_permanent"], lr.loc[0.0, "ground_strain_permanent"])
    assert_allclose(lr.loc[7.0, "ground_strain_permanent"], lr.loc[0.0, "ground_strain_permanent"])


def test_oilsand_without_speed_needs_a_ground_mode(tmp_path):
    # The library names the keyword; the command line says --ground-mode (test_cli_*).
    with pytest.raises(HaulError, match="pass ground_mode='standing' or ground_mode='moving'") as e:
        run(wide_log(tmp_path / "log.csv"), tmp_path / "out", ground="oilsand")
    assert e.value.field == "ground_mode"


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"ground": "clay"}, "expected rigid or oilsand"),
        ({"passes": 0}, "fresh ground is 1"),
        ({"max_gap": 0}, "must be > 0"),
        ({"ground_mode": "parked"}, "standing or moving"),
    ],
)
def test_bad_options(options, message):
    with pytest.raises(HaulError, match=message):
        Options(**options)


def test_errors_stop_the_analysis_and_only_the_summary_is_written(tmp_path):
    strict = ReadOptions(strict=True)  # the faulty sample's warnings become errors
    result = analyze_log(str(SAMPLES / "cycle_faulty.csv"), tmp_path, TRUCK, Options(), strict)
    frame = None
    assert result.failed and frame is None
    assert [p.name for p in result.outputs] == ["cycle_faulty.summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cycle_faulty.summary.json"]
    assert result.summary["quality"]["status"] == "failed"


def test_the_logs_cycle_counter_is_kept_beside_the_detected_cycles(tmp_path):
    # No loading in this log: one partial cycle, with the counter it started under.
    cycle = np.repeat([7, 8], 10)
    log = wide_log(tmp_path / "log.csv", n=20, extra={"Cycle": cycle})
    result, _ = run(log, tmp_path / "out")
    cycles = pd.read_csv(tmp_path / "out" / "log.cycles.csv")
    assert cycles.partial.tolist() == [True] and cycles.log_cycle.tolist() == [7]
    assert cycles.start.tolist() == [0.0] and cycles.end.tolist() == [19.0]
    assert cycles.passes.tolist() == [0] and cycles.payload_t.isna().all()


def _with_sample(tmp_path, name: str, line: int, column: int, value: str):
    """The cycle sample with one cell changed (``line``: 0 the header)."""
    lines = (SAMPLES / "cycle.csv").read_text().splitlines()
    cells = lines[line].split(",")
    cells[column] = value
    lines[line] = ",".join(cells)
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_one_second_spike_is_screened_out_of_events_and_fatigue(tmp_path):
    """A 30 MPa sample on the standing empty truck's LR (5.7 MPa a second each side) was
    the log's deepest bottoming event, 0 warnings: now a glitch, named and counted, no
    event, and the fatigue is that of the log with the sample blank; --keep-glitches
    keeps it in (still named). The sample's real bottoming at 06:03:10 (RR) stays."""
    spike = _with_sample(tmp_path, "spike.csv", 31, 4, "30000")
    blank = _with_sample(tmp_path, "blank.csv", 31, 4, "")
    runs = {}
    for name, log, read in (
        ("screened", spike, ReadOptions()),
        ("kept", spike, ReadOptions(keep_glitches=True)),
        ("blank", blank, ReadOptions()),
    ):
        runs[name] = analyze_log(str(log), tmp_path / name, TRUCK, Options(), read, "none")
    screened, kept, blank_run = (runs[k].summary for k in ("screened", "kept", "blank"))
    assert screened["quality"]["problems"]["glitch"] == 1
    assert screened["quality"]["warnings"] == 1
    (problem,) = [p for p in screened["problems"] if p["kind"] == "glitch"]
    assert problem["column"] == "Left Rear Suspension Cylinder" and problem["value"] == "30000.0"
    events = [(e["position"], e["start"]) for e in screened["events"]["worst"]]
    assert events == [("RR", "2024-03-04T06:03:10Z")]
    assert [(e["position"], e["peak_pressure_kpa"]) for e in kept["events"]["worst"]][0] == (
        "LR",
        30000.0,
    )
    assert kept["quality"]["problems"]["glitch"] == 1
    assert screened["fatigue"] == blank_run["fatigue"]
    assert screened["positions"] == blank_run["positions"]
    assert kept["fatigue"] != screened["fatigue"]
