"""Fatigue from loads (haulcli.models.fatigue): rainflow counting as ASTM E1049-85 defines
it, through fatpack; chunked counting equal to counting at once; Basquin and Miner; the
rainflow matrix; the frame's loads; the truck profile's S-N curve."""

from __future__ import annotations

import dataclasses
import math

import fatpack
import numpy as np
import pytest
from helpers import cases
from hypothesis import given, settings
from hypothesis import strategies as st

from haulcli.errors import HaulError
from haulcli.models import fatigue
from haulcli.models.fatigue import Cycles, RainflowCounter, SNCurve, count_cycles
from haulcli.pipeline.cycles import balance
from haulcli.profiles import load_truck
from haulcli.profiles.truck import truck_toml

#: ASTM E1049-85 §5.4.4's rainflow example: the load history (its peaks and valleys) and
#: the published counts by range.
ASTM_SERIES = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
ASTM_COUNTS = {3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5}


def _by_range(cycles: Cycles) -> dict:
    out: dict = {}
    for r, n in zip(cycles.ranges.tolist(), cycles.counts.tolist(), strict=True):
        out[r] = out.get(r, 0.0) + n
    return out


def _rows(cycles: Cycles) -> list:
    """The cycles as sorted (range, mean, count) rows: the same cycles in any order."""
    columns = (cycles.ranges.tolist(), cycles.means.tolist(), cycles.counts.tolist())
    return sorted(zip(*columns, strict=True))


def _chunked(values, cuts) -> RainflowCounter:
    counter = RainflowCounter()
    for part in np.split(np.asarray(values, dtype=float), sorted(cuts)):
        counter.update(part)
    return counter


# -- rainflow counting ----------------------------------------------------------------


def test_the_astm_e1049_example_gives_the_published_counts():
    cycles = count_cycles(ASTM_SERIES)
    assert _by_range(cycles) == ASTM_COUNTS
    assert cycles.total == 4.0
    # one full cycle (-1 to 3, mean 1), the rest half cycles of the residue
    full = cycles.counts == 1.0
    assert cycles.ranges[full].tolist() == [4.0] and cycles.means[full].tolist() == [1.0]
    assert _rows(cycles) == [
        (3.0, -0.5, 0.5),
        (4.0, -1.0, 0.5),
        (4.0, 1.0, 1.0),
        (6.0, 1.0, 0.5),
        (8.0, 0.0, 0.5),
        (8.0, 1.0, 0.5),
        (9.0, 0.5, 0.5),
    ]


def test_samples_between_the_reversals_change_nothing():
    # the same history sampled more often: rising and falling samples, flat tops, NaNs
    dense = [-2, -0.5, 1, 1, -3, 0, 2.5, 5, np.nan, -1, 3, 3, 3, -4, 0, 4, 1, -2, -2]
    assert _by_range(count_cycles(dense)) == ASTM_COUNTS


def test_the_counts_are_fatpacks_own_on_a_whole_series():
    rng = np.random.default_rng(22)
    for _ in range(50):
        y = rng.integers(-20, 21, rng.integers(3, 400)).astype(float)
        if np.ptp(y) == 0:
            continue
        # fatpack directly: classes one unit wide are exact on whole numbers
        rev, _ = fatpack.find_reversals(y, k=int(np.ptp(y)))
        full, residue = fatpack.find_rainflow_cycles(rev)
        half = np.column_stack([residue[:-1], residue[1:]])
        assert _rows(count_cycles(y)) == _rows(Cycles.of_pairs(full, half))


_SAMPLE = st.one_of(
    st.integers(-6, 6).map(float),  # many ties and flat runs
    st.floats(-1e4, 1e4, allow_nan=False),
    st.just(math.nan),
)


@settings(max_examples=cases(200), deadline=None)
@given(
    values=st.lists(_SAMPLE, max_size=300),
    cuts=st.lists(st.integers(0, 300), max_size=12),
)
def test_the_cycles_do_not_depend_on_the_chunks(values, cuts):
    whole = RainflowCounter().update(values)
    chunked = _chunked(values, [c for c in cuts if c <= len(values)])
    assert _rows(chunked.finish()) == _rows(whole.finish())
    assert chunked.residue.tolist() == whole.residue.tolist()
    assert chunked.samples == whole.samples == int(np.isfinite(values).sum())


@settings(max_examples=cases(50), deadline=None)
@given(seed=st.integers(0, 2**32 - 1), size=st.integers(1, 50))
def test_one_sample_at_a_time_is_the_whole_series(seed, size):
    y = np.cumsum(np.random.default_rng(seed).normal(size=2000))
    chunked = _chunked(y, range(size, len(y), size))
    assert _rows(chunked.finish()) == _rows(count_cycles(y))


def test_nan_and_infinite_samples_are_skipped():
    y = np.array([0.0, 3.0, np.nan, 1.0, np.inf, 4.0, -np.inf, -2.0, np.nan])
    assert _rows(count_cycles(y)) == _rows(count_cycles([0.0, 3.0, 1.0, 4.0, -2.0]))
    assert RainflowCounter().update(y).samples == 5


@pytest.mark.parametrize(
    ("values", "ranges"),
    [
        ([], []),
        ([np.nan, np.nan], []),
        ([7.0], []),
        ([7.0, 7.0, 7.0], []),
        ([1.0, 2.0, 5.0], [4.0]),  # monotone: one half cycle, first to last
        ([5.0, 2.0, 2.0, 1.0], [4.0]),
        ([0.0, 2.0, 0.0], [2.0, 2.0]),
    ],
)
def test_short_and_flat_series(values, ranges):
    cycles = count_cycles(values)
    assert cycles.ranges.tolist() == ranges
    assert cycles.counts.tolist() == [0.5] * len(ranges)
    one_by_one = _chunked(values, range(1, len(values)))
    assert _rows(one_by_one.finish()) == _rows(cycles)


def test_finish_leaves_the_counter_counting():
    counter = RainflowCounter().update(ASTM_SERIES[:5])
    early = counter.finish()
    assert early.total > 0
    counter.update(ASTM_SERIES[5:])
    assert _by_range(counter.finish()) == ASTM_COUNTS


def test_reversals_are_the_series_own_values():
    y = np.random.default_rng(3).normal(size=500) * 1e3 + 1e4
    rev = fatigue.reversals(y)
    assert np.isin(rev, y).all() and rev[0] == y[0] and rev[-1] == y[-1]
    assert (np.diff(np.sign(np.diff(rev))) != 0).all()  # they alternate


# -- S-N curve, Miner, equivalent range ------------------------------------------------


def _road(seed: int, n: int = 5000) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return 2000.0 + np.convolve(rng.normal(size=n) * 200.0, np.ones(5) / 5, mode="same")


@pytest.mark.parametrize("exponent", [3.0, 5.0, 2.5])
@pytest.mark.parametrize("k", [0.5, 1.7, 3.0])
def test_scaling_the_loads_by_k_scales_damage_by_k_to_the_m(exponent, k):
    curve = SNCurve(exponent=exponent)
    y = _road(1)
    base = curve.damage(count_cycles(y))
    assert curve.damage(count_cycles(k * y)) == pytest.approx(k**exponent * base, rel=1e-12)


def test_the_equivalent_range_does_not_depend_on_the_reference():
    cycles = count_cycles(_road(2))
    ranges = {
        SNCurve(reference_cycles=n, reference_range_kn=s).equivalent_range(cycles, 1e6)
        for n in (1e5, 2e6, 1e9)
        for s in (100.0, 1000.0)
    }
    assert len(ranges) == 1
    # and it does the counted cycles' damage in 1e6 cycles
    curve = SNCurve(reference_cycles=5e6, reference_range_kn=300.0)
    s_eq = ranges.pop()
    assert 1e6 / curve.cycles_to_failure(s_eq) == pytest.approx(curve.damage(cycles), rel=1e-12)


def test_basquin_and_miner_by_hand():
    curve = SNCurve(exponent=3.0, reference_range_kn=1000.0, reference_cycles=2e6)
    assert curve.cycles_to_failure(2000.0) == pytest.approx(2.5e5)
    assert curve.cycles_to_failure(0.0) == math.inf
    cycles = Cycles(np.array([1000.0, 2000.0]), np.zeros(2), np.array([1.0, 0.5]))
    assert curve.damage(cycles) == pytest.approx(1 / 2e6 + 0.5 / 2.5e5)
    assert curve.equivalent_range(cycles, 5.0) == pytest.approx((5.0 / 5.0) ** (1 / 3) * 1000.0)


def test_an_endurance_limit_removes_the_small_ranges():
    big = [0.0, 1000.0, 0.0]
    ripple = np.tile([0.0, 50.0], 200)
    y = np.concatenate([ripple, big, ripple])
    limited = SNCurve(endurance_limit_kn=100.0)
    assert limited.damage(count_cycles(y)) == limited.damage(count_cycles(big))
    assert SNCurve().damage(count_cycles(y)) > SNCurve().damage(count_cycles(big))
    assert limited.cycles_to_failure(np.array([99.9, 100.0])).tolist() == [math.inf, 2e9]


# -- rainflow matrix ---------------------------------------------------------------------


def test_the_rainflow_matrix_holds_every_cycle_in_its_cell():
    cycles = count_cycles(_road(4))
    table = fatigue.rainflow_matrix(cycles, 25.0, 50.0)
    assert set(table) == {"range_lo", "range_hi", "mean_lo", "mean_hi", "count"}
    assert table["count"].sum() == pytest.approx(cycles.total)
    assert (table["count"] > 0).all()
    assert np.allclose(table["range_hi"] - table["range_lo"], 25.0)
    assert np.allclose(table["mean_lo"] / 50.0, np.round(table["mean_lo"] / 50.0))
    for r, m, n in zip(cycles.ranges, cycles.means, cycles.counts, strict=True):
        cell = (table["range_lo"] <= r) & (r < table["range_hi"])
        cell &= (table["mean_lo"] <= m) & (m < table["mean_hi"])
        assert cell.sum() == 1 and table["count"][cell][0] >= n


def test_the_rainflow_matrix_of_nothing_is_empty():
    table = fatigue.rainflow_matrix(count_cycles([1.0]), 10.0, 10.0)
    assert all(len(column) == 0 for column in table.values())
    with pytest.raises(ValueError):
        fatigue.rainflow_matrix(count_cycles(ASTM_SERIES), 0.0, 1.0)


# -- load series and tables --------------------------------------------------------------


def test_the_frame_loads_are_the_balances_rack_and_pitch():
    forces = np.random.default_rng(5).uniform(500, 3000, size=(100, 4))
    loads = fatigue.load_series(forces)
    assert tuple(loads) == fatigue.SERIES
    each = balance(forces)
    assert np.array_equal(loads["rack"], each["rack_kn"])
    assert np.array_equal(loads["pitch"], each["pitch_kn"])
    assert np.array_equal(loads["LR"], forces[:, 2])


def test_the_damage_table_has_a_row_a_series():
    forces = np.random.default_rng(6).uniform(500, 3000, size=(600, 4))
    cycles = fatigue.count_all(fatigue.load_series(forces))
    table = fatigue.damage_table(cycles, load_truck().fatigue, equivalent_cycles=600)
    assert table["series"] == list(fatigue.SERIES)
    assert table["calibrated"] == [False] * 6
    for name, damage, s_eq in zip(
        table["series"], table["damage"], table["equivalent_range_kn"], strict=True
    ):
        assert damage == load_truck().fatigue.damage(cycles[name]) > 0
        assert s_eq == pytest.approx(load_truck().fatigue.equivalent_range(cycles[name], 600))
    assert len({len(column) for column in table.values()}) == 1


# -- the truck profile's S-N curve -------------------------------------------------------


def test_the_builtin_curve_is_not_calibrated():
    curve = load_truck().fatigue
    assert curve.exponent == 3.0 and curve.reference_cycles == 2e6
    assert curve.reference_range_kn == 1000.0 and curve.endurance_limit_kn is None
    assert curve.calibrated is False and curve.label == "relative damage index"
    assert dataclasses.replace(curve, calibrated=True).label == "Miner damage"


def _profile(tmp_path, fatigue_table: str | None):
    text = truck_toml(load_truck())
    head, _, rest = text.partition("\n[fatigue]\n")
    rest = rest[rest.index("\n[") :]  # the tables after [fatigue]
    body = head + ("" if fatigue_table is None else "\n[fatigue]\n" + fatigue_table) + rest
    path = tmp_path / "truck.toml"
    path.write_text(body, encoding="utf-8")
    return str(path)


def test_a_profile_without_a_fatigue_table_gets_the_builtin_curve(tmp_path):
    assert load_truck(_profile(tmp_path, None)).fatigue == SNCurve()


def test_a_calibrated_curve_round_trips(tmp_path):
    table = (
        "exponent = 5.0\nreference_range_kn = 412.5\nreference_cycles = 1e7\n"
        'endurance_limit_kn = 80.0\ncalibrated = true\ndescription = "fitted"\n'
    )
    truck = load_truck(_profile(tmp_path, table))
    assert truck.fatigue == SNCurve(5.0, 412.5, 1e7, 80.0, True, "fitted")
    again = tmp_path / "again.toml"
    again.write_text(truck_toml(truck), encoding="utf-8")
    assert load_truck(str(again)).fatigue == truck.fatigue


def test_a_bad_fatigue_table_is_refused_one_line_a_field(tmp_path):
    table = 'exponent = 0\nreference_range_kn = "big"\ncalibrated = 1\nslope = 3\n'
    with pytest.raises(HaulError) as info:
        load_truck(_profile(tmp_path, table))
    assert sorted(info.value.details) == [
        "fatigue.calibrated: 1 must be true or false",
        "fatigue.exponent: 0 must be > 0",
        "fatigue.reference_range_kn: 'big' is not a number",
        "fatigue.slope: unknown field",
    ]
