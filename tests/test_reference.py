"""``--reference log``: each strut's reference pressure P_u from the log's own empty truck
standing (the thesis's field setup, its Fig. 3.7), S_u the profile's."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import wide_log
from numpy.testing import assert_allclose

from haulcli.contract import rounded
from haulcli.errors import UsageError
from haulcli.io import readers
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.models import suspension
from haulcli.pipeline import Analysis, Options
from haulcli.pipeline import reference as ref
from haulcli.pipeline.cycles.levels import LEARN_S
from haulcli.profiles import POSITIONS, load_truck
from haulcli.reports.build import profiles
from haulcli.synth import cycles as synth

TRUCK = load_truck()
PRESSURES = [synth.VIMS_HEADERS[p] for p in POSITIONS]


@pytest.fixture(scope="module")
def haul(tmp_path_factory) -> Path:
    """Four well-placed cycles with the ground-speed channel."""
    log = tmp_path_factory.mktemp("haul") / "haul.parquet"
    synth.write(log, 4, 2, scenario="haul")
    return log


def _analyze(log: Path, out: Path, fmt: str = "parquet", **options):
    result = analyze_log(str(log), out, TRUCK, Options(**options), ReadOptions(), fmt)
    assert not result.failed, result.problems.listed
    frame = None
    if fmt != "none":
        frame = pd.read_parquet(out / f"{log.stem}.seconds.parquet")
    return result, frame


def _scaled(log: Path, target: Path, factor: float = 1.0, speed=None) -> Path:
    """``log`` with every strut pressure times ``factor`` (and ``speed`` applied to the
    ground speed), as Parquet."""
    frame = pd.read_parquet(log)
    frame[PRESSURES] = frame[PRESSURES] * factor
    if speed is not None:
        frame["Ground Speed"] = speed(frame["Ground Speed"])
    frame.to_parquet(target, index=False)
    return target


@pytest.fixture(scope="module")
def logged(haul, tmp_path_factory):
    """The haul log analyzed with ``--reference log`` (and its cycle columns)."""
    out = tmp_path_factory.mktemp("logged")
    return _analyze(haul, out, reference="log", cycle_columns=True)


def test_the_stroke_of_the_empty_truck_standing_is_the_reference_stroke(logged):
    result, frame = logged
    used = result.summary["parameters"]["reference_pressure_kpa"]
    for p in POSITIONS:
        strut = TRUCK.strut(p)
        rows = frame[frame.position == p]
        # Every stroke is the gas law [3.3] on the log's P_u and the profile's S_u ...
        expected = suspension.available_stroke(
            rows.pressure_kpa.to_numpy(), used[p], strut.reference_stroke_m, strut.gamma
        )
        assert_allclose(rows.stroke_m, expected, rtol=1e-12)
        # ... so where the truck stands empty the stroke is S_u: exactly at P_u, and
        # over its stops (the median) within the scatter of its standing pressures.
        at = np.isclose(rows.pressure_kpa, used[p], rtol=1e-12, atol=0)
        assert_allclose(rows.stroke_m[at], strut.reference_stroke_m, rtol=1e-12)
        standing = rows[rows.state == "stopped_empty"]
        assert len(standing) > 60
        assert standing.stroke_m.median() == pytest.approx(strut.reference_stroke_m, rel=1e-3)


def test_the_summary_records_the_reference_and_the_pressures_used(logged, haul, tmp_path):
    result, _ = logged
    parameters = result.summary["parameters"]
    assert parameters["reference"] == "log"
    levels = result.summary["cycles"]["levels"]
    assert levels["source"] == "log"
    # the parameters as used (every digit); the cycles' levels by the precision rule
    used = rounded(parameters["reference_pressure_kpa"], "standing_empty_pressure_kpa")
    assert used == levels["standing_empty_pressure_kpa"]
    for p in POSITIONS:  # the empty truck of the sample log: about the profile's empty
        assert parameters["reference_pressure_kpa"][p] == pytest.approx(
            TRUCK.strut(p).empty_pressure_kpa, rel=0.03
        )
    meta = pq.read_schema(Path(result.outputs[0])).metadata[b"haulcli.parameters"]
    assert json.loads(meta)["reference_pressure_kpa"] == parameters["reference_pressure_kpa"]
    plain, _ = _analyze(haul, tmp_path, "none")
    assert plain.summary["parameters"]["reference"] == "profile"
    assert plain.summary["parameters"]["reference_pressure_kpa"] == dict.fromkeys(POSITIONS, 2020.0)


def test_a_factor_on_every_pressure_changes_no_stroke_with_the_log_reference(haul, tmp_path):
    scaled = _scaled(haul, tmp_path / "scaled.parquet", 1.5)
    strokes = {}
    for name, log in (("original", haul), ("scaled", scaled)):
        for reference in ("profile", "log"):
            _, frame = _analyze(log, tmp_path / name / reference, reference=reference)
            strokes[name, reference] = frame.stroke_m.to_numpy()
    assert_allclose(strokes["scaled", "log"], strokes["original", "log"], rtol=1e-9)
    # With the profile's P_u the strokes follow the pressures: S ∝ P^(-1/γ).
    assert_allclose(
        strokes["scaled", "profile"], strokes["original", "profile"] * 1.5 ** (-1 / 1.39)
    )
    assert not np.allclose(strokes["scaled", "profile"], strokes["original", "profile"])


def test_the_pre_pass_stops_reading_once_the_levels_are_learned(tmp_path, monkeypatch):
    log = tmp_path / "long.parquet"
    synth.write(log, 0, 4, seconds=LEARN_S + 4 * 3600, scenario="haul")
    read: list[int] = []
    update = ref.LogReference.update

    def counted(self, chunk, screened):
        read.append(len(chunk))
        return update(self, chunk, screened)

    monkeypatch.setattr(ref.LogReference, "update", counted)
    monkeypatch.setattr(readers, "BATCH_ROWS", 1000)
    result, _ = _analyze(log, tmp_path / "out", "none", reference="log")
    assert LEARN_S <= sum(read) < LEARN_S + 1000  # the first 4 h, not the 8 h
    levels = result.summary["cycles"]["levels"]
    assert levels["seconds"] == LEARN_S
    used = result.summary["parameters"]["reference_pressure_kpa"]  # as used, every digit
    assert rounded(used, "standing_empty_pressure_kpa") == levels["standing_empty_pressure_kpa"]


def test_chunks_give_the_same_reference(haul, tmp_path, monkeypatch):
    whole, frame = _analyze(haul, tmp_path / "one", reference="log")
    monkeypatch.setattr(readers, "BATCH_ROWS", 37)
    cut, frame2 = _analyze(haul, tmp_path / "cut", reference="log")
    assert whole.summary["parameters"] == cut.summary["parameters"]
    pd.testing.assert_frame_equal(frame, frame2, check_exact=False, rtol=1e-12)


# -- where the log has no reference of its own ---------------------------------------------


def _never_stands(haul: Path, target: Path) -> Path:
    """The haul log with the truck always moving: empty and loaded, but never at rest."""
    return _scaled(haul, target, speed=lambda s: np.maximum(s, 5.0))


@pytest.mark.parametrize(
    ("kind", "why"),
    [
        ("one-level", "the log shows no empty and loaded truck to learn its levels from"),
        ("never-stands", "the log shows fewer than 60 s of the empty truck standing in its first"),
    ],
)
def test_a_log_without_the_empty_truck_standing_is_refused(run, haul, tmp_path, kind, why):
    if kind == "one-level":
        log = wide_log(tmp_path / "one-level.csv", n=600)
    else:
        log = _never_stands(haul, tmp_path / "never-stands.parquet")
    out = tmp_path / "out"
    assert run("analyze", log, "--out", out, "--quiet").exit_code == 0
    result = run("analyze", log, "--out", out, "--reference", "log")
    # The data cannot give it: the log is not analyzed (exit 1), as for any data that
    # stop a log, and its summary says why.
    assert result.exit_code == 1, result.output
    message = " ".join(result.stderr.split())
    assert why in message
    assert "so it has no unloaded reference pressure of its own; analyze it with " in message
    assert "--reference profile" in message and "Traceback" not in result.output
    summary = json.loads(next(out.glob("*.failed.json")).read_text())  # beside the good set
    assert [p["kind"] for p in summary["problems"]] == ["no-reference"]
    assert summary["quality"]["status"] == "failed"
    good = json.loads(next(out.glob("*.summary.json")).read_text())
    assert good["quality"]["status"] == "ok"  # the first run's, kept as it was


def test_stdin_is_refused_with_the_log_reference(run, tmp_path):
    text = wide_log(tmp_path / "log.csv", n=30).read_text()
    out = tmp_path / "out"
    result = run("analyze", "-", "--out", out, "--reference", "log", input=text)
    assert result.exit_code == 2
    assert "stdin can be read once" in " ".join(result.stderr.split())
    assert not out.exists()
    assert run("analyze", "-", "--out", out, "--quiet", input=text).exit_code == 0


def test_the_choice_is_checked(run, tmp_path):
    with pytest.raises(UsageError, match="^reference 'field': expected profile or log"):
        Options(reference="field")
    with pytest.raises(UsageError, match="learned before the analysis"):
        Analysis(TRUCK, Options(reference="log"), "seconds", has_speed=False)
    result = run("analyze", "x.csv", "--out", tmp_path, "--reference", "field")
    assert result.exit_code == 2
    assert "'field' is not one of 'profile', 'log'" in result.stderr
    for command in ("analyze", "batch"):
        help_text = " ".join(run(command, "--help").stdout.replace("│", " ").split())
        assert "--reference <profile|log>" in help_text
        assert "the stroke of this truck standing empty" in help_text


def test_batch_records_the_reference_and_redoes_a_log_when_it_changes(run, haul, tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    _scaled(haul, logs / "T01.parquet")
    wide_log(logs / "T02.csv", n=600)  # one level: no reference of its own
    out = tmp_path / "out"
    args = ("batch", logs, "--out", out, "--jobs", "1")
    result = run(*args, "--reference", "log")
    assert result.exit_code == 1
    assert "T02.csv" in result.stderr and "the data stopped the analysis" in result.stderr
    failed = json.loads((out / "T02.summary.json").read_text())
    assert "no empty and loaded truck" in failed["problems"][0]["message"]
    assert "1 analyzed" in result.stdout and "1 not analyzed" in result.stdout
    summary = json.loads((out / "T01.summary.json").read_text())
    assert summary["parameters"]["reference"] == "log"
    pressures = rounded(summary["parameters"]["reference_pressure_kpa"], "pressure_kpa")
    assert pressures == summary["cycles"]["levels"]["standing_empty_pressure_kpa"]
    assert "1 up to date" in run(*args, "--reference", "log").stdout
    result = run(*args)  # the profile's P_u: every log again, and T02 can be analyzed
    assert result.exit_code == 0, result.output
    assert "2 analyzed" in result.stdout
    summary = json.loads((out / "T01.summary.json").read_text())
    assert summary["parameters"]["reference"] == "profile"


def test_reports_show_the_pressures_the_log_was_analyzed_with(logged):
    result, _ = logged
    truck, _, notes = profiles(result.summary)
    used = result.summary["parameters"]["reference_pressure_kpa"]
    assert {p: truck.strut(p).reference_pressure_kpa for p in POSITIONS} == used
    assert any("--reference log" in note for note in notes)


def test_with_reference_keeps_everything_but_the_reference_pressure():
    changed = ref.with_reference(TRUCK, {"LF": 5000.0, "RF": None})
    assert changed.strut("LF").reference_pressure_kpa == 5000.0
    assert changed.strut("RF") == TRUCK.strut("RF")
    for p in POSITIONS:
        assert changed.strut(p).empty_force_kn == TRUCK.strut(p).empty_force_kn
        assert changed.strut(p).reference_stroke_m == TRUCK.strut(p).reference_stroke_m


def test_the_reference_is_documented():
    docs = Path(__file__).resolve().parents[1] / "docs"
    model = " ".join((docs / "model.md").read_text().split())
    assert "`--reference`" in model and "Fig. 3.7" in model and "is refused" in model
    outputs = (docs / "outputs.md").read_text()
    assert "reference_pressure_kpa" in outputs
