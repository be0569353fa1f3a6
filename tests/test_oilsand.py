"""Oil-sand sinkage (thesis Ch. 4) and Burgers body (Ch. 6), as docs/model.md states them."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from haulcli.models import oilsand as o
from haulcli.models import tire as t

K_R = t.radial_stiffness(600, 1.397, 3.84)
E_T = t.equivalent_modulus(1040.0, 3.84, K_R)


def _sand(force, cycle=1):
    c = o.oilsand_constant(cycle)
    sink = o.sinkage(force, E_T, 3.84, c)
    defl = o.tire_deflection_on_sand(force, sink, E_T, c)
    return c, sink, defl, o.contact_area(sink, defl, 3.84, c)


def test_c_schedule():
    assert_allclose(o.oilsand_constant(np.array([0, 1, 80, 200])), [1.66, 1.66, 1.11, 1.11])
    assert_allclose(o.oilsand_constant(40.5), 1.385)


@pytest.mark.parametrize("cycle", [1, 10, 80, 500])
@pytest.mark.parametrize("force", [200.0, 1040.0, 1500.0])
def test_closure_stress_over_sinkage_is_pressure_stiffness(force, cycle):
    # [4.12] with [4.8]: F_t / (A_os δ_os) = k_p to rounding.
    _, sink, _, area = _sand(force, cycle)
    assert_allclose(force / (area * sink), 5500.0, rtol=1e-10)
    assert_allclose(o.ground_stress(force, area), 5500.0 * sink, rtol=1e-10)


def test_deflection_on_sand_solves_its_quadratic():
    # [4.1]: F_t = C E_t δ_ts (δ_ts + δ_os) ... the root of δ² + δ_os δ − F/(C E_t) = 0.
    c, sink, defl, _ = _sand(1040.0)
    assert_allclose(defl**2 + sink * defl, 1040.0 / (c * E_T), rtol=1e-12)
    assert 0 < defl < t.deflection(1040.0, K_R)


def test_cat_797b_tire_at_1g_on_fresh_and_settled_sand():
    # This model's figures for the 55/80R63 at 1040 kN (E_t = 10.06 MPa), C = 1.66 and 1.11.
    for cycle, want in ((1, (0.0978, 0.2054, 1.9331)), (80, (0.1196, 0.2512, 1.5807))):
        _, sink, defl, area = _sand(1040.0, cycle)
        assert_allclose((sink, defl, area), want, atol=1e-4)
        assert defl < t.deflection(1040.0, K_R)


def test_depth_of_influence():
    assert_allclose(o.depth_of_influence(4.0), 6.0)


def test_recursion_under_constant_stress_equals_creep_6_14():
    sigma, n = 480.0, 30000  # longer than one 300-τ block
    strain = o.burgers_strain(np.full(n, sigma))
    closed = o.burgers_creep(sigma, np.arange(1, n + 1, dtype=float))
    for got, want in zip(strain, closed, strict=True):
        assert_allclose(got, want, rtol=1e-10, atol=1e-15)
    assert_allclose(strain.total, closed.total, rtol=1e-10)


def test_recursion_after_unloading_equals_recovery_6_15():
    sigma, load_time, rest = 600.0, 120, 400
    stress = np.r_[np.full(load_time, sigma), np.zeros(rest)]
    strain = o.burgers_strain(stress)
    after = o.burgers_recovery(sigma, float(load_time), np.arange(1, rest + 1, dtype=float))
    assert_allclose(strain.delayed[load_time:], after.delayed, rtol=1e-10)
    assert_allclose(strain.permanent[load_time:], after.permanent, rtol=1e-12)
    assert_allclose(strain.elastic[load_time:], 0.0)


def test_recursion_with_uneven_steps_and_a_start_state():
    # Two steps of 1 s equal one step of 2 s at the same stress.
    one = o.burgers_strain(np.array([500.0, 500.0]), 1.0, 1e-3, 2e-4)
    two = o.burgers_strain(np.array([500.0]), np.array([2.0]), 1e-3, 2e-4)
    assert_allclose(one.delayed[-1], two.delayed[-1], rtol=1e-12)
    assert_allclose(one.permanent[-1], two.permanent[-1], rtol=1e-12)


def test_series_in_series_out():
    stress = pd.Series([100.0, 200.0], index=[5, 6])
    strain = o.burgers_strain(stress)
    assert isinstance(strain.delayed, pd.Series) and strain.delayed.index.tolist() == [5, 6]
    c, sink, _, _ = _sand(pd.Series([1040.0, np.nan]))
    assert isinstance(sink, pd.Series) and np.isnan(sink.iloc[1])


def test_nan_gives_nan():
    _, sink, defl, area = _sand(np.array([np.nan, 1040.0]))
    assert np.isnan([sink[0], defl[0], area[0]]).all() and np.isfinite(area[1])


@pytest.mark.parametrize("seed", range(6))
def test_runs_at_once_are_each_run_alone_to_the_last_bit(seed):
    """burgers_strain_runs: every stop of a chunk at once, each stop exactly as
    burgers_strain gives it alone (short runs, runs of hours past its 300 τ blocks,
    uneven steps, strains carried in)."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, [5, 60, 700, 20_000][seed % 4], int(rng.integers(1, 30)))
    starts = np.r_[0, np.cumsum(sizes)[:-1]]
    n = int(sizes.sum())
    sigma = rng.uniform(0.0, 900.0, n)
    steps = rng.choice([1.0, 1.0, 2.0, 0.5, 3.0], n)
    delayed0 = rng.uniform(0, 0.05, len(sizes)) * (rng.random(len(sizes)) < 0.5)
    permanent0 = rng.uniform(0, 0.05, len(sizes))
    params = {"kelvin_viscosity": float(rng.choice([150e3, 300e3, 400e3]))}
    runs = o.burgers_strain_runs(sigma, steps, starts, delayed0, permanent0, **params)
    for i, (a, size) in enumerate(zip(starts, sizes, strict=True)):
        part = slice(a, a + size)
        alone = o.burgers_strain(sigma[part], steps[part], delayed0[i], permanent0[i], **params)
        assert np.array_equal(runs.delayed[part], alone.delayed)
        assert np.array_equal(runs.permanent[part], alone.permanent)
        assert np.array_equal(runs.elastic[part], alone.elastic)
