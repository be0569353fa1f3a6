"""A truck's strut areas and forces in one place: ``Truck.areas()`` (LF, RF, LR, RR) and
``Truck.forces(pressures)`` (thesis [3.1], ``F_s = P_s A_c``), and no copy of the
arithmetic elsewhere in the package."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from haulcli.models import suspension
from haulcli.profiles import POSITIONS, available_trucks, load_truck

PACKAGE = Path(__file__).resolve().parents[1] / "haulcli"


def _uneven(name: str):
    """A built-in truck with four different areas (a front strut replaced, a rear one
    resized), so an area read at the wrong position shows."""
    truck = load_truck(name)
    struts = dict(truck.struts)
    for scale, p in zip((0.9, 1.0, 1.07, 1.21), POSITIONS, strict=True):
        struts[p] = dataclasses.replace(
            struts[p], cylinder_area_m2=struts[p].cylinder_area_m2 * scale
        )
    return dataclasses.replace(truck, struts=struts)


@pytest.mark.parametrize("name", ["cat-797b", "komatsu-830e", "liebherr-t264", "cat-777g"])
def test_areas_are_each_struts_in_position_order(name):
    truck = _uneven(name)
    areas = truck.areas()
    assert areas.shape == (4,)
    for i, p in enumerate(POSITIONS):
        assert areas[i] == truck.strut(p).cylinder_area_m2
    areas[0] = -1.0  # a new array each call: the profile is not changed through it
    assert truck.areas()[0] == truck.strut("LF").cylinder_area_m2


@pytest.mark.parametrize("name", ["cat-797b", "hitachi-eh4000ac-3"])
def test_forces_are_each_struts_gas_force_of_a_second_or_many(name):
    truck = _uneven(name)
    rng = np.random.default_rng(4)
    pressures = rng.uniform(800.0, 30_000.0, (50, 4))  # kPa
    pressures[3, 2] = np.nan  # an invalid sample stays NaN, alone
    forces = truck.forces(pressures)
    for i, p in enumerate(POSITIONS):
        expected = suspension.strut_force(pressures[:, i], truck.strut(p).cylinder_area_m2)
        assert np.array_equal(forces[:, i], expected, equal_nan=True)  # to the bit
    assert np.isnan(forces[3]).tolist() == [False, False, True, False]
    one = truck.forces(pressures[0].tolist())  # one second, as a list
    assert one.shape == (4,) and np.array_equal(one, forces[0])


def test_the_1g_force_of_every_built_in_truck():
    # The profiles' own loaded pressures give back their 1 g strut loads.
    for name in available_trucks():
        truck = load_truck(name)
        loaded = [truck.strut(p).force_1g_kn / truck.strut(p).cylinder_area_m2 for p in POSITIONS]
        expected = [truck.strut(p).force_1g_kn for p in POSITIONS]
        assert truck.forces(loaded) == pytest.approx(expected, rel=1e-12), name


def test_the_areas_are_not_read_out_strut_by_strut_anywhere_else():
    copy = re.compile(r"cylinder_area_m2\s+for\s+\w+\s+in\s+POSITIONS")
    found = [
        str(path.relative_to(PACKAGE))
        for path in sorted(PACKAGE.rglob("*.py"))
        if path.relative_to(PACKAGE).as_posix() != "profiles/truck.py"
        and copy.search(path.read_text(encoding="utf-8"))
    ]
    assert not found, f"strut areas read out again (use Truck.areas()): {found}"
