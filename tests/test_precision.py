"""The precision rule (docs/outputs.md, "Numbers"): every number a text file, a screen or
a report shows is rounded once, by its unit, with one spelling of booleans and no
Python repr; Parquet files keep every digit."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from haulcli import api, contract
from haulcli.contract import csv_digits, csv_significant, display_value, number_text
from haulcli.io.writers import rows_csv


@pytest.mark.parametrize(
    ("value", "name", "text"),
    [
        # The values of the issue, each as its unit means it.
        (1316.1391901706452, "payload_t", "1316.14"),
        (329.0347975426613, "mean_t", "329.03"),
        (0.9919492359327785, "charge_ratio", "0.9919"),
        (0.02355929093108085, "min_stroke_m", "0.02356"),
        (581.7039900000001, "strut_force_kn", "581.7"),
        (26965.54, "peak_pressure_kpa", "26965.5"),
        (55.0, "duration_s", "55.0"),
        (-0.000001, "empty_stroke_change_m", "0.0"),  # never -0.0
        (5.029475780307977e-05, "ground_strain_permanent", "0.0000503"),  # positional
        (1.8142145394468105e-04, "rut_depth_m", "0.000181"),
        (0.07175123, "empty_stroke_m_LR", "0.07175"),  # a position does not change it
        (0.0001814, "rut_depth_m_high", "0.000181"),  # nor a band
        (7.607761234e-12, "damage_LF", "7.60776e-12"),  # a damage: significant digits
        (2089.123456, "pressure_psi", "2089.12"),
        (True, "partial", "true"),
        (False, "bottoming_out", "false"),
        (None, "payload_t", ""),
        (float("nan"), "payload_t", ""),
        (12, "passes", "12"),
    ],
)
def test_one_rule_writes_each_number_at_its_units_precision(value, name, text):
    assert number_text(value, name) == text


def test_times_and_counts_are_never_rounded():
    assert csv_digits("time") is None and csv_digits("start") is None
    assert csv_significant("strut_damage_per_km") == contract.DAMAGE_SIGNIFICANT


@pytest.mark.parametrize(
    ("value", "name", "text"),
    [
        (True, "", "yes"),
        ({"LF": 2020.0, "RF": 2020.0}, "reference_pressure_kpa", "LF 2,020, RF 2,020"),
        (-0.000001, "empty_stroke_change_m", "0"),
        (-1234.5678, "rack_kn", "-1,234.57"),
        (26965.5, "peak_pressure_kpa", "26,965.5"),
        (None, "", "–"),
    ],
)
def test_a_screen_shows_no_python_repr(value, name, text):
    assert display_value(value, name) == text


def test_formatted_has_no_signed_zero():
    assert contract.formatted(-0.00001, "{:+.4f}") == "0.0000"
    assert contract.formatted(0.0, "{:+.4f}") == "0.0000"
    assert contract.formatted(0.00031, "{:+.4f}") == "+0.0003"


def test_rows_csv_rounds_by_the_column_name_and_spells_booleans_lowercase():
    text = rows_csv(
        [{"payload_t": 1316.1391901706452, "charge_ratio": 0.9919492359327785, "ok": True}],
        ["payload_t", "charge_ratio", "ok"],
    )
    assert text == "payload_t,charge_ratio,ok\n1316.14,0.9919,true\n"


# -- every CSV of a batch ---------------------------------------------------------------

_NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


def _decimals(cell: str) -> int:
    return len(cell.partition(".")[2])


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    """A small batch of logs of two scenarios (a leaking strut among them), per-second
    CSV and reports: every text file a user opens."""
    logs = tmp_path_factory.mktemp("logs")
    for seed, scenario in ((3, "haul"), (4, "leak")):
        api.sample(logs / f"T{seed}.csv", cycles=2, seed=seed, scenario=scenario)
    out = tmp_path_factory.mktemp("out")
    api.batch(logs, out=out, seconds="csv", report=True, jobs=1)
    return out


def _csv_files(out: Path) -> list[Path]:
    return sorted(p for p in out.rglob("*.csv") if "cache" not in p.parts)


def test_every_csv_holds_each_number_at_its_precision_and_one_boolean_spelling(batch):
    files = _csv_files(batch)
    names = {p.name for p in files}
    assert {"logs.csv", "policy.csv", "struts.csv", "T3.seconds.csv", "T3.events.csv"} <= names
    assert "T4.cycles.csv" in names
    checked = 0
    for path in files:
        with path.open(encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh))
        for row in rows:
            for name, cell in row.items():
                assert cell not in ("True", "False"), (path.name, name)
                if not _NUMBER.match(cell) or "." not in cell:
                    continue
                digits = csv_digits(name)
                if digits is not None and csv_significant(name) is None:
                    assert _decimals(cell) <= digits, (path.name, name, cell)
                    checked += 1
    assert checked > 1000


def _numbers(value, name=""):
    """Every (key, float) of a summary, a position's values under their mapping's key."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _numbers(v, name if k in contract.POSITIONS else k)
    elif isinstance(value, list):
        for v in value:
            yield from _numbers(v, name)
    elif isinstance(value, float):
        yield name, value


def test_the_summary_s_results_are_at_their_units_precision(batch):
    """Seen: the summary JSON held float noise (``"charge_ratio": 0.9919492359327785``).
    Every result number of a log's and the fleet's summary is at the precision rule's
    step for its key (the parameters, the inputs as given, aside)."""
    import json

    checked = 0
    for path in sorted(batch.rglob("*.summary.json")):
        summary = json.loads(path.read_text(encoding="utf-8"))
        summary.pop("parameters", None)
        summary.pop("options", None)  # the fleet's: the batch's options as given
        for name, value in _numbers(summary):
            assert value == contract.round_number(value, name), (path.name, name, value)
            checked += 1
    assert checked > 100


def test_the_per_second_csv_is_the_parquet_within_half_a_step(batch, tmp_path):
    import pandas as pd

    api.sample(tmp_path / "T3.csv", cycles=2, seed=3, scenario="haul")
    table = api.analyze(tmp_path / "T3.csv").seconds.to_pandas()  # every digit
    text = pd.read_csv(batch / "T3.seconds.csv")
    assert text["bottoming_out"].dtype == bool  # true/false reads as booleans
    for name in ("strut_force_kn", "stroke_m", "suspension_strain", "g_level", "tire_strain"):
        step = 10.0 ** -csv_digits(name)
        np.testing.assert_allclose(text[name], table[name], rtol=0, atol=0.5 * step + 1e-12)
        assert not np.array_equal(text[name].to_numpy(), table[name].to_numpy()), name


def test_reports_show_no_python_repr(batch):
    for path in [*batch.glob("*.report.md"), *batch.glob("*.report.html")]:
        text = path.read_text(encoding="utf-8")
        assert "{'LF'" not in text and "True" not in text and "False" not in text, path.name
        assert "-0.0000" not in text and "+0.0000" not in text, path.name
    md = (batch / "T3.report.md").read_text(encoding="utf-8")
    assert "| bands | no |" in md
    assert "| reference_pressure_kpa | LF 2,020, RF 2,020, LR 2,020, RR 2,020 |" in md


def test_simulate_validate_and_compare_print_no_python_values(run, tmp_path):
    out = run("simulate", "--bump", "0.1", "--load", "1g")
    assert out.exit_code == 0, out.output
    assert "True" not in out.stdout and "False" not in out.stdout
    assert re.search(r"reaches_stop\s+│\s+(yes|no)", out.stdout)
    out = run("validate-model")
    assert "-0.0000" not in out.stdout and "+0.0000" not in out.stdout
    # Two summaries differing in a boolean: the difference in the files' own spelling.
    import json

    a, b = tmp_path / "a.summary.json", tmp_path / "b.summary.json"
    a.write_text(json.dumps({"parameters": {"bands": False}}), encoding="utf-8")
    b.write_text(json.dumps({"parameters": {"bands": True}}), encoding="utf-8")
    out = run("compare", a, b)
    assert out.exit_code == 1
    assert "expected false, actual true" in out.stdout
    assert "False" not in out.stdout
