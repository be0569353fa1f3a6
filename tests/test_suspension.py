"""Golden values: thesis (Sundararajan 2014) §3.3, §5.4.1, Table 7.1; docs/model.md."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from haulcli.models import suspension as s

P_U, S_U_REAR, S_U_FRONT, AREA = 2020.0, 0.152, 0.343, 0.1029


def test_stroke_at_reference_pressure_is_reference_stroke():
    assert_allclose(s.available_stroke(P_U, P_U, S_U_REAR), S_U_REAR, rtol=1e-12)


def test_front_strut_at_13200_kpa_has_88_mm():
    # Thesis §3.3: 13200 kPa -> 0.088 m (printed truncated; the formula gives 0.0889).
    assert_allclose(s.available_stroke(13200.0, P_U, S_U_FRONT), 0.0889, atol=0.0001)


def test_strain_at_bottoming_threshold_is_834_permille():
    # Thesis §5.4.1: S_a = 0.025 m is 83.4 % strain (formula 0.8355; thesis rounding).
    assert_allclose(s.suspension_strain(0.025, S_U_REAR), 0.834, atol=0.002)
    assert s.bottoming_out(0.0249) and not s.bottoming_out(0.0251)


def test_secant_stiffness_at_1g_matches_table_7_1():
    # Table 7.1: k1 = 16.86 MN/m at 2080 kN; A_c = 0.1029 m² is assumed (0.3 % off).
    pressure = 2080.0 / AREA
    stroke = s.available_stroke(pressure, P_U, S_U_REAR)
    k1 = s.secant_stiffness(s.strut_force(pressure, AREA), s.strut_travel(stroke, S_U_REAR))
    assert_allclose(k1, 16860.0, rtol=0.005)


def test_secant_stiffness_is_nan_at_or_above_reference_stroke():
    result = s.secant_stiffness(np.array([100.0, 100.0, 100.0]), np.array([0.01, 0.0, -0.01]))
    assert np.isfinite(result[0]) and np.isnan(result[1:]).all()


def test_tangent_rate_is_the_derivative_of_the_gas_force():
    pressure, h = 15000.0, 1e-5
    force = lambda x: s.strut_force(P_U * (S_U_REAR / (S_U_REAR - x)) ** 1.39, AREA)  # noqa: E731
    x = s.strut_travel(s.available_stroke(pressure, P_U, S_U_REAR), S_U_REAR)
    numeric = (force(x + h) - force(x - h)) / (2 * h)
    stroke = s.available_stroke(pressure, P_U, S_U_REAR)
    assert_allclose(s.tangent_stiffness(pressure, AREA, stroke), numeric, rtol=1e-6)


def test_damping_at_1g_rear():
    # CAT 797B rear strut at 2080 kN (Table 7.1), the thesis's 1 Hz assumption [5.21]-[5.24].
    force = 2080.0
    stroke = s.available_stroke(force / AREA, P_U, S_U_REAR)
    travel = s.strut_travel(stroke, S_U_REAR)
    k = s.secant_stiffness(force, travel)
    m = s.sprung_mass(force)
    assert_allclose(m, 212028.5, atol=0.1)
    omega = s.natural_frequency(k, m)
    # Secant stiffness over F/g: the force cancels, omega_0 = sqrt(g / x_s).
    assert_allclose(omega, np.sqrt(9.81 / travel), rtol=1e-12)
    assert_allclose(omega, 8.930, atol=0.001)
    zeta = s.damping_ratio(omega)
    # omega_d = omega_0 sqrt(1 - zeta^2) must give the assumed 1 Hz back.
    assert_allclose(omega * np.sqrt(1 - zeta**2), 2 * np.pi, rtol=1e-12)
    assert_allclose(zeta, 0.7106, atol=0.0001)
    assert_allclose(s.damping_coefficient(zeta, m, k), 2691.0, atol=0.5)


def test_damping_ratio_undefined_below_the_assumed_frequency():
    assert np.isnan(s.damping_ratio(2 * np.pi * 0.9))
    assert np.isnan(s.damping_ratio(2 * np.pi))
    assert_allclose(s.damping_ratio(2 * np.pi * 2.0), np.sqrt(0.75), rtol=1e-12)
    assert_allclose(s.damping_ratio(2 * np.pi * 0.5, frequency=0.25), np.sqrt(0.75))


def test_damping_ratio_is_nan_on_loaded_front_struts_only():
    # omega_0 = sqrt(g / x_s) <= 2 pi at x_s >= g / (2 pi)^2 = 0.2485 m: the front strut
    # (S_u = 0.343 m) above about 12 120 kPa; the rear (S_u = 0.152 m) never.
    pressure = np.array([3000.0, 10000.0, 12000.0, 12200.0, 13200.0, 60000.0])
    expected_nan = {S_U_FRONT: [False, False, False, True, True, True], S_U_REAR: [False] * 6}
    for reference_stroke, nan in expected_nan.items():
        travel = s.strut_travel(
            s.available_stroke(pressure, P_U, reference_stroke), reference_stroke
        )
        force = s.strut_force(pressure, AREA)
        mass = s.sprung_mass(force)
        omega = s.natural_frequency(s.secant_stiffness(force, travel), mass)
        ratio = s.damping_ratio(omega)
        assert np.isnan(ratio).tolist() == nan
        damping = s.damping_coefficient(ratio, mass, s.secant_stiffness(force, travel))
        assert np.isnan(damping).tolist() == nan


def test_models_import_without_scipy():
    code = "import sys, haulcli.models.suspension, haulcli.models.tire, haulcli.models.oilsand, "
    code += "haulcli.models.dynamics; print('scipy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_strain_response_settles():
    assert_allclose(s.strain_response(0.5, 100.0, 10.0, np.array([0.0, 1e3])), [0.0, 0.5])


@pytest.mark.parametrize("kind", [float, np.array, pd.Series])
def test_kinds_come_back_as_they_went_in(kind):
    pressure = kind([15000.0, 3000.0]) if kind is not float else 15000.0
    stroke = s.available_stroke(pressure, P_U, S_U_REAR)
    travel = s.strut_travel(stroke, S_U_REAR)
    stiffness = s.secant_stiffness(s.strut_force(pressure, AREA), travel)
    ratio = s.damping_ratio(s.natural_frequency(stiffness, s.sprung_mass(pressure * AREA)))
    for value in (stroke, travel, stiffness, ratio):
        if kind is float:
            assert isinstance(value, float)
        elif kind is pd.Series:
            assert isinstance(value, pd.Series)
        else:
            assert isinstance(value, np.ndarray) and not isinstance(value, pd.Series)


def test_nan_and_bad_pressures_give_nan_without_raising():
    pressure = pd.Series([np.nan, 0.0, -5.0, 15000.0], index=[10, 11, 12, 13])
    stroke = s.available_stroke(pressure, P_U, S_U_REAR)
    assert stroke.index.tolist() == [10, 11, 12, 13]
    assert stroke.isna().tolist() == [True, True, True, False]
    assert not s.bottoming_out(stroke).iloc[:3].any()


def test_rebound_gives_negative_strain_and_topping_out():
    stroke = s.available_stroke(1500.0, P_U, S_U_REAR)
    assert stroke > S_U_REAR and s.suspension_strain(stroke, S_U_REAR) < 0
    assert s.topping_out(stroke, 0.16) and not s.topping_out(stroke, None)
