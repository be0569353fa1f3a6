"""Golden values from thesis tables 3.1–3.3 and §3.6.2 (Sundararajan 2014); docs/model.md."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from haulcli.models import tire as t

# Table 3.1, Sharma's 0.368 m lab tire (width 0.13 m assumed): thesis model column,
# printed to 3 decimals: within 0.001 m.
TABLE_3_1 = [
    (138, 2.0, 0.018, 0.009),
    (138, 2.5, 0.022, 0.011),
    (138, 3.0, 0.026, 0.013),
    (138, 3.5, 0.031, 0.015),
    (165, 2.0, 0.015, 0.008),
    (165, 2.5, 0.019, 0.010),
    (165, 3.0, 0.023, 0.011),
    (165, 3.5, 0.027, 0.013),
]
# Table 3.2, Bolster's 2.85 m tire at 552 kPa, printed width 0.762 m: within 3 %.
TABLE_3_2 = [
    (182.14, 0.084, 0.322),
    (421.43, 0.193, 0.744),
    (457.14, 0.210, 0.807),
    (500.00, 0.230, 0.883),
    (535.71, 0.246, 0.946),
    (578.57, 0.266, 1.022),
]


@pytest.mark.parametrize(("inflation", "load", "deflection", "footprint"), TABLE_3_1)
def test_table_3_1_lab_tire(inflation, load, deflection, footprint):
    k = t.radial_stiffness(inflation, 0.13, 0.368)
    d = t.deflection(load, k)
    assert_allclose(d, deflection, atol=0.001)
    assert_allclose(t.footprint_area(d, 0.368), footprint, atol=0.001)


@pytest.mark.parametrize(("load", "deflection", "footprint"), TABLE_3_2)
def test_table_3_2_bolster_tire(load, deflection, footprint):
    d = t.deflection(load, t.radial_stiffness(552, 0.762, 2.85))
    assert_allclose(d, deflection, rtol=0.03)
    assert_allclose(t.footprint_area(d, 2.85), footprint, rtol=0.03)


def test_cat_797b_rear_tire_at_1g():
    # Table 3.3: 0.277 m, 1.44 m² (from the rounded 0.277); thesis: 7 % strain (0.072).
    k = t.radial_stiffness(600, 1.397, 3.84)
    d = t.deflection(t.tire_force(2080.0, 2), k)
    assert_allclose(d, 0.277, atol=0.0005)
    assert_allclose(t.footprint_area(d, 3.84), 1.44, atol=0.01)
    assert_allclose(t.tire_strain(d, 3.84), 0.072, atol=0.0005)
    assert_allclose(t.g_level(1040.0, 1040.0), 1.0)
    assert_allclose(t.g_level(t.tire_force(2600.0, 2), 1040.0), 1.25)


def test_deflection_from_stroke_equals_deflection_from_force():
    k = t.radial_stiffness(600, 1.397, 3.84)
    pressure = np.array([5000.0, 18000.0])
    stroke = 0.152 * (2020.0 / pressure) ** (1 / 1.39)
    direct = t.deflection(t.tire_force(pressure * 0.1029, 2), k)
    assert_allclose(t.deflection_from_stroke(stroke, 0.152, 2020.0, 0.1029, 2, k), direct)


def test_equivalent_modulus_of_the_55_80r63_is_about_10_mpa():
    # [4.2]-[4.4] at the rated 1040 kN: 0.2768 m and 1.435 m² on a 3.84 m column.
    k = t.radial_stiffness(600, 1.397, 3.84)
    assert_allclose(k, 3757.4, atol=0.1)
    assert_allclose(t.equivalent_modulus(1040.0, 3.84, k), 10056.0, atol=1.0)


def test_deflection_from_stroke_defaults_to_the_strut_gamma():
    from haulcli.models.suspension import GAMMA_NITROGEN

    k = t.radial_stiffness(600, 1.397, 3.84)
    stroke = 0.152 * (2020.0 / 12000.0) ** (1 / GAMMA_NITROGEN)
    assert_allclose(
        t.deflection_from_stroke(stroke, 0.152, 2020.0, 0.1029, 2, k),
        t.deflection_from_stroke(stroke, 0.152, 2020.0, 0.1029, 2, k, gamma=1.39),
    )
    assert_allclose(
        t.deflection_from_stroke(stroke, 0.152, 2020.0, 0.1029, 2, k), 0.1643, atol=1e-4
    )


def test_series_and_nan():
    force = pd.Series([1040.0, np.nan], index=["a", "b"])
    d = t.deflection(force, 3757.4)
    assert isinstance(d, pd.Series) and d.index.tolist() == ["a", "b"] and np.isnan(d["b"])
