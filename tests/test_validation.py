"""The screen's thresholds: one constant each, in the check and in its message."""

import numpy as np
import pyarrow as pa

from haulcli.io import validation
from haulcli.io.chunk import Chunk
from haulcli.io.validation import GAP_STEP_S, KINDS, PLAUSIBLE_KPA, RATE_BAND_S, Problems, Screen
from haulcli.profiles import POSITIONS


def chunk(seconds, pressure):
    seconds = np.asarray(seconds, float)
    n = len(seconds)
    return Chunk(
        pa.array(seconds),
        seconds,
        np.arange(n),
        {p: np.asarray(pressure, float) for p in POSITIONS},
        {p: np.zeros(n, bool) for p in POSITIONS},
    )


def test_the_plausible_band_is_checked_and_named():
    low, high = PLAUSIBLE_KPA
    problems = Problems("f")
    screened = Screen(problems)(chunk(range(4), [low, high, low - 1, high + 1]))
    assert list(screened.valid["LF"]) == [True, True, False, False]
    implausible = [p for p in problems.listed if p.kind == "implausible" and p.column == "LF"]
    assert [p.row for p in implausible] == [2, 3]
    band = f"{low:g}-{high:g} kPa"
    assert (
        implausible[0].message == f"a pressure outside {band}" and band in KINDS["implausible"][1]
    )


def test_the_rate_band_and_gap_step(monkeypatch):
    low, high = RATE_BAND_S
    for step, flagged in ((low, False), (high, False), (high * 1.01, True), (low * 0.99, True)):
        problems = Problems("f")
        Screen(problems)(chunk(np.arange(6) * step, np.full(6, 9000.0)))
        assert bool(problems.counts["sample-rate"]) == flagged, step
    problems = Problems("f")
    Screen(problems)(chunk([0, 1, 2, 3, 3 + GAP_STEP_S, 5 + GAP_STEP_S], np.full(6, 9000.0)))
    [gap] = [p for p in problems.listed if p.kind == "gap"]
    assert gap.row == 5 and gap.value == "1 s missing"
    monkeypatch.setattr(validation, "GAP_STEP_S", 0.5)
    problems = Problems("f")
    Screen(problems)(chunk([0, 1, 2, 3], np.full(4, 9000.0)))
    assert problems.counts["gap"] == 3
