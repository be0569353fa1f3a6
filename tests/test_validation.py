"""The screen's thresholds: one constant each, in the check and in its message."""

import numpy as np
import pyarrow as pa
import pytest

from haulcli.io import validation
from haulcli.io.chunk import Chunk
from haulcli.io.unit_check import ProfileBand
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
    for step, flagged in ((low, False), (high, False), (high * 1.5, False), (low * 0.99, True)):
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


def test_a_slow_log_has_no_gaps_at_its_own_step():
    problems = Problems("f")
    screen = Screen(problems)
    screen(chunk([0, 2, 4, 6, 8, 10, 20, 22], np.full(8, 9000.0)))
    [gap] = [p for p in problems.listed if p.kind == "gap"]
    assert screen.step_s == 2.0 and problems.counts["gap"] == 1 and not problems.errors
    assert (gap.row, gap.value) == (6, "8 s missing") and screen.missing_seconds == 8


def test_a_fast_log_is_refused_with_the_resample_hint():
    problems = Problems("f")
    Screen(problems)(chunk(np.arange(20) * 0.1, np.full(20, 9000.0)))
    [rate] = problems.listed
    assert rate.kind == "sample-rate" and problems.errors == 1
    assert "samples are 0.1 s apart (10 Hz)" in rate.message
    assert "pass --resample mean, max or last to reduce it to 1 Hz" in rate.message


def test_mostly_bad_positions_and_times():
    values = np.full(10, 9000.0)
    values[:6] = np.nan
    problems = Problems("f")
    screen = Screen(problems)
    screen(chunk(range(10), values))
    screen.finish({})
    bad = sorted((p for p in problems.listed if p.kind == "mostly-bad"), key=lambda p: p.column)
    assert {p.column for p in bad} == set(POSITIONS) and problems.errors == 4
    assert bad[0].message == (
        "60% of the LF samples are unusable (blank, text, zero or implausible), "
        "more than --max-bad-fraction 0.5 allows"
    )
    problems = Problems("f")
    screen = Screen(problems, max_bad_fraction=0.7)
    screen(chunk(range(10), values))
    screen.finish({})
    assert not problems.errors and problems.counts["missing-sample"] == 24


def test_absent_positions_are_not_screened():
    problems = Problems("f")
    screen = Screen(problems)
    c = chunk(range(5), np.full(5, 9000.0))
    c.pressure["RR"] = np.full(5, np.nan)
    c.absent = frozenset({"RR"})
    screened = screen(c)
    screen.finish({})
    assert not screened.valid["RR"].any() and not problems.counts
    assert screen.dropped["RR"] == 0


def test_all_times_equal_is_an_error():
    problems = Problems("f")
    screen = Screen(problems)
    screen(chunk(np.zeros(1000), np.full(1000, 9000.0)))
    screen.finish({})
    [error] = [p for p in problems.listed if p.kind == "bad-time"]
    assert error.message == "all 1000 usable times are the same (0.0): no usable seconds"
    assert problems.errors == 1 and problems.counts["duplicate-time"] == 999


def test_the_profile_band_names_the_likely_unit():
    band = ProfileBand({p: (5000.0, 10000.0) for p in POSITIONS})
    band.truck = "test"
    # A hauling truck (empty and loaded seconds) whose pressures are psi read as kPa.
    hauling = np.r_[np.full(20, 5000.0), np.full(80, 9000.0)]
    for read_as, factor, likely in (("kpa", 1 / 6.894757293168361, "psi"), ("kpa", 1e-2, "bar")):
        problems = Problems("f")
        screen = Screen(problems)
        screen(chunk(range(100), hauling * factor))
        screen.finish(dict.fromkeys(POSITIONS, read_as), band)
        found = [p for p in problems.listed if p.kind == "implausible-unit"]
        if likely == "bar":  # 50-90 kPa: below the floor, refused by the floor check instead
            assert not found and problems.counts["unit"] == 4
            assert "it looks like bar: pass --units bar" in problems.listed[0].message
            continue
        assert len(found) == 4 and found[0].severity == "warning"
        assert found[0].message == (
            "LF: 725-1305 kPa read in kPa (no unit given) (10th to 90th percentile): its "
            "loaded struts stay below 3000 kPa, less than any truck of the kind holds loaded; "
            "in psi they would be 5000-9000 kPa, in the range of the test profile (5000 kPa "
            "empty, 10000 kPa loaded): it looks like psi, pass --units psi"
        )
    for pressures in (hauling, hauling * 0.4):  # right, and a lighter truck of the kind
        problems = Problems("f")
        screen = Screen(problems)
        screen(chunk(range(100), pressures))
        screen.finish(dict.fromkeys(POSITIONS, "kpa"), band)
        assert not problems.counts


def test_overflowing_times_are_shown_as_text():
    far = pa.array([10**17, 10**17], pa.timestamp("ms", tz="UTC"))  # 1e14 s: 3.2 My
    assert validation.time_values(far) == ["3170843-11-07T09:46:40Z"] * 2
    near = pa.array([1_709_532_300_000], pa.timestamp("ms", tz="UTC"))
    assert validation.time_values(near) == ["2024-03-04T06:05:00Z"]  # as the outputs write


# -- sensor glitches -------------------------------------------------------------------------


def _strut_log(scale: float, n: int = 40, seed: int = 0):
    """Four struts at a truck's levels (times ``scale``: another truck, another unit
    read right) with road noise of a few percent, a second apart."""
    rng = np.random.default_rng(seed)
    level = scale * np.array([5600.0, 5500.0, 5800.0, 5600.0])
    return {p: level[i] * (1 + 0.03 * rng.standard_normal(n)) for i, p in enumerate(POSITIONS)}


def _chunks(seconds, pressures, cuts):
    """The log cut into chunks at ``cuts`` (row indices)."""
    edges = [0, *cuts, len(seconds)]
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        s = np.asarray(seconds[a:b], float)
        out.append(
            Chunk(
                pa.array(s),
                s,
                np.arange(a, b),
                {p: v[a:b].copy() for p, v in pressures.items()},
                {p: np.zeros(b - a, bool) for p in POSITIONS},
            )
        )
    return out


def _screen(pressures, cuts=(), keep=False):
    problems = Problems("f")
    screen = Screen(problems, keep_glitches=keep)
    seconds = np.arange(len(pressures["LF"]), dtype=float)
    valid = {p: [] for p in POSITIONS}
    parts = _chunks(seconds, pressures, list(cuts))
    for part, following in zip(parts, parts[1:], strict=False):
        part.following = following  # as the reader sets it
    for part in parts:
        screened = screen(part)
        for p in POSITIONS:
            valid[p].append(screened.valid[p])
    return problems, {p: np.concatenate(v) for p, v in valid.items()}


@pytest.mark.parametrize("scale", [0.25, 1.0, 3.0])
@pytest.mark.parametrize("cuts", [(), (20,), (21,), (19, 20, 21)])
def test_a_one_second_spike_on_one_strut_is_a_glitch(scale, cuts):
    """A sample four times its strut's level a second each side, the others still, is
    dropped as a glitch (whatever the truck's pressures, wherever the chunks end)."""
    log = _strut_log(scale)
    log["LR"][20] = 4.0 * log["LR"][19]  # 22 MPa on a 5.6 MPa strut (67 MPa at 3 times)
    problems, valid = _screen(log, cuts)
    assert np.flatnonzero(~valid["LR"]).tolist() == [20]
    assert all(valid[p].all() for p in ("LF", "RF", "RR"))
    assert problems.counts["glitch"] == 1 and KINDS["glitch"][0] == "warning"
    (listed,) = [p for p in problems.listed if p.kind == "glitch"]
    assert listed.row == 20 and listed.column == "LR" and "sensor glitch" in listed.message
    assert float(listed.value) == log["LR"][20]
    log["LR"][20] = log["LR"][19] / 2.5  # a sample fallen to 40 % alone: a glitch too
    assert _screen(log, cuts)[0].counts["glitch"] == 1


@pytest.mark.parametrize("scale", [0.25, 1.0, 3.0])
def test_real_peaks_are_kept(scale):
    """A bump that lasts seconds, a one-second jolt the frame takes (the truck's own
    pothole: the rear at 2.2 times, the front on its side 1.35 times), a 1.7-times
    jolt on one strut alone (below twice its level), and two seconds apart: all kept."""
    for change in (
        {"LR": [1.0, 1.8, 2.6, 2.4, 1.5, 1.0]},  # seconds 18..23: a bottoming bump
        {"LR": [1.0, 1.0, 2.2, 1.0, 1.0, 1.0], "LF": [1.0, 1.0, 1.35, 1.0, 1.0, 1.0]},
        {"RR": [1.0, 1.0, 1.7, 1.0, 1.0, 1.0]},
        {"RR": [1.0, 2.5, 2.5, 1.0, 1.0, 1.0]},
    ):
        log = _strut_log(scale)
        for p, factors in change.items():
            log[p][18:24] *= factors
        problems, valid = _screen(log)
        assert problems.counts["glitch"] == 0, change
        assert all(v.all() for v in valid.values())


def test_glitches_are_kept_with_the_option_and_still_named():
    log = _strut_log(1.0)
    log["RF"][5] = 30000.0
    problems, valid = _screen(log, keep=True)
    assert valid["RF"].all() and problems.counts["glitch"] == 1
    assert "(kept: --keep-glitches)" in problems.listed[0].message


def test_a_glitch_needs_its_neighbours_and_the_other_struts():
    """No verdict at the log's ends, across a gap, or where no other strut is read."""
    log = _strut_log(1.0, n=6)
    log["LF"][0] = log["LF"][5] = 30000.0
    assert _screen(log)[0].counts["glitch"] == 0
    alone = {p: np.full(6, np.nan) for p in POSITIONS}
    alone["LR"] = np.array([5000.0, 5000, 30000, 5000, 5000, 5000])
    assert not validation.glitches(alone, np.arange(6.0))["LR"].any()
    gap = np.array([0.0, 1, 5, 6, 7, 8])  # 4 s before the spike
    log = _strut_log(1.0, n=6)
    log["LR"][2] = 30000.0
    assert not validation.glitches(log, gap)["LR"].any()
    assert validation.glitches(log, np.arange(6.0))["LR"].tolist() == [0, 0, 1, 0, 0, 0]


def test_a_newest_first_log_is_said_to_run_backwards():
    """Seen: a newest-first export was refused as "100% of the lines have no usable
    time"; the message now says the log runs backwards and what to do."""
    problems = Problems("f")
    screen = Screen(problems)
    screen(chunk(np.arange(100.0)[::-1], np.full(100, 9000.0)))
    screen.finish({})
    (stop,) = [p for p in problems.listed if p.kind == "mostly-bad"]
    assert "the log runs backwards, newest first, 99 of 100 lines" in stop.message
    assert "sort it by time" in stop.message


def test_the_unit_checks_sample_holds_its_own_rows_not_the_chunks():
    """The bounded sample of pressures the unit checks keep is its rows alone, not a view
    holding each sampled chunk's whole array (memory a few chunks' worth larger)."""
    from haulcli.io.unit_check import UNIT_SAMPLE_ROWS, PressureTally

    tally = PressureTally()
    n = 4 * UNIT_SAMPLE_ROWS
    values = np.linspace(3000.0, 9000.0, n)
    every = np.ones(n, bool)
    tally.add("LF", values, every, every)
    (sample,) = tally.positive_values["LF"]
    assert len(sample) == UNIT_SAMPLE_ROWS
    assert sample.base is None or sample.base.nbytes <= sample.nbytes
