"""Properties that hold for any input, checked with hypothesis."""

import numpy as np
from helpers import cases
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from haulcli.models import oilsand, suspension, tire

pressures = st.floats(min_value=300.0, max_value=80000.0)
forces = st.floats(min_value=1.0, max_value=3000.0)
cycles = st.floats(min_value=1.0, max_value=500.0)
stress_series = st.lists(st.floats(min_value=0.0, max_value=2000.0), min_size=2, max_size=200)


@given(pressures)
def test_stroke_and_strain_are_consistent(pressure):
    stroke = suspension.available_stroke(pressure, 2020.0, 0.152)
    assert stroke > 0
    assert_allclose(suspension.suspension_strain(stroke, 0.152) + stroke / 0.152, 1.0)
    # The gas law closes: P S^γ is the reference state's.
    assert_allclose(pressure * stroke**1.39, 2020.0 * 0.152**1.39, rtol=1e-10)


@given(forces, cycles)
def test_oil_sand_closure_holds_for_any_load_and_cycle(force, cycle):
    k_r = tire.radial_stiffness(600, 1.397, 3.84)
    modulus = tire.equivalent_modulus(1040.0, 3.84, k_r)
    c = oilsand.oilsand_constant(cycle)
    sink = oilsand.sinkage(force, modulus, 3.84, c)
    deflection = oilsand.tire_deflection_on_sand(force, sink, modulus, c)
    area = oilsand.contact_area(sink, deflection, 3.84, c)
    assert_allclose(force / (area * sink), 5500.0, rtol=1e-9)
    assert 1.11 <= c <= 1.66


@settings(max_examples=cases(50))
@given(stress_series, st.integers(min_value=1, max_value=199))
def test_burgers_recursion_can_be_cut_anywhere(stress, cut):
    stress = np.array(stress)
    cut = min(cut, len(stress) - 1)
    whole = oilsand.burgers_strain(stress)
    first = oilsand.burgers_strain(stress[:cut])
    rest = oilsand.burgers_strain(stress[cut:], 1.0, first.delayed[-1], first.permanent[-1])
    assert_allclose(np.r_[first.delayed, rest.delayed], whole.delayed, rtol=1e-9, atol=1e-15)
    assert_allclose(np.r_[first.permanent, rest.permanent], whole.permanent, rtol=1e-9, atol=1e-15)
