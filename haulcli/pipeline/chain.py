"""The model chain: from a strut pressure to every quantity of one position.

These functions compose the one-domain physics of :mod:`haulcli.models` (suspension,
tire, oil sand) into what one position of the truck goes through, for arrays of samples.
The streaming pipeline and the two-mass simulation both use them, so a second computed
by ``analyze`` and a second of a ``simulate --log`` run go through the same equations.
Nothing here keeps state between calls or knows about files.
"""

from __future__ import annotations

import numpy as np

from haulcli.contract import RIGID_COLUMNS
from haulcli.models import oilsand, suspension, tire
from haulcli.profiles import Ground, Strut, Truck


def rigid_ground(pressure, strut: Strut, truck: Truck, table: bool = True) -> dict:
    """Every rigid-ground quantity of one position for an array of pressures [kPa].

    Thesis [3.1]–[3.10] (tire), [5.9]–[5.24] (strut); see :mod:`haulcli.models`.
    Keys are the per-second contract's rigid-ground column names. A truck whose struts
    hold a compressible fluid rather than nitrogen over oil (``truck.gas_law`` false) has
    no stroke from the gas law: its stroke and what follows from it (travel, strain,
    stiffness, damping) are NaN and it never bottoms out. ``table=False``: without the
    quantities only the per-second table shows (travel, footprint, stiffness, damping).
    """
    t = truck.tire
    force = suspension.strut_force(pressure, strut.cylinder_area_m2)
    if truck.gas_law:
        stroke = suspension.available_stroke(
            pressure,
            strut.reference_pressure_kpa,
            strut.reference_stroke_m,
            strut.gamma,
            strut.full_extension_stroke_m,
        )
    else:
        stroke = np.full(np.shape(pressure), np.nan) if np.ndim(pressure) else np.nan
    tire_force = tire.tire_force(force, strut.tires)
    deflection = tire.deflection(tire_force, t.radial_stiffness)
    values = {
        "pressure_kpa": pressure,
        "strut_force_kn": force,
        "stroke_m": stroke,
        "suspension_strain": suspension.suspension_strain(stroke, strut.reference_stroke_m),
        "bottoming_out": suspension.bottoming_out(stroke, truck.bottoming_threshold_m),
        "tire_force_kn": tire_force,
        "g_level": tire.g_level(tire_force, t.rated_load_kn),
        "tire_deflection_m": deflection,
        "tire_strain": tire.tire_strain(deflection, t.diameter_m),
    }
    if not table:
        return values
    travel = suspension.strut_travel(stroke, strut.reference_stroke_m)
    stiffness = suspension.secant_stiffness(force, travel)
    mass = suspension.sprung_mass(force)
    ratio = suspension.damping_ratio(
        suspension.natural_frequency(stiffness, mass), truck.damping_frequency_hz
    )
    values.update(
        strut_travel_m=travel,
        footprint_m2=tire.footprint_area(deflection, t.diameter_m),
        spring_stiffness_kn_per_m=stiffness,
        damping_ratio=ratio,
        damping_kn_s_per_m=suspension.damping_coefficient(ratio, mass, stiffness),
    )
    # In the per-second contract's order.
    return {name: values[name] for name in RIGID_COLUMNS}


def oilsand_ground(tire_force, cycle, truck: Truck, ground: Ground) -> dict:
    """Sinkage, deflection on sand, contact area and ground stress, thesis [4.1]–[4.12].

    ``cycle`` is the loading cycle n of each sample (1 on fresh ground; the second of a
    stop when standing), which sets the oil-sand constant C(n) of the ground profile.
    """
    t = truck.tire
    c = oilsand.oilsand_constant(
        cycle, ground.c_first_cycle, ground.c_settled, ground.settled_cycle
    )
    sink = oilsand.sinkage(
        tire_force, t.modulus, t.diameter_m, c, ground.pressure_stiffness_kpa_per_m
    )
    deflection = oilsand.tire_deflection_on_sand(tire_force, sink, t.modulus, c)
    area = oilsand.contact_area(sink, deflection, t.diameter_m, c)
    return {
        "sinkage_m": sink,
        "tire_deflection_oilsand_m": deflection,
        "contact_area_m2": area,
        "ground_stress_kpa": oilsand.ground_stress(tire_force, area),
    }


def ground_strain(elastic, delayed, permanent, contact_area, suffix: str = "") -> dict:
    """The Burgers strain parts, their sum and the rut depth, thesis [6.14]–[6.15], [2.21].

    The rut depth is the permanent strain over the depth of influence of the contact
    patch. Keys are the contract's column names, with ``suffix`` (``_low``, ``_high``)
    for the ends of an uncertainty band (the elastic part is then left out: its band is
    that of E2 alone, and the total carries it).
    """
    elastic, delayed, permanent = (
        np.asarray(s, dtype=float) for s in (elastic, delayed, permanent)
    )
    out = {} if suffix else {"ground_strain_elastic": elastic}
    out[f"ground_strain_delayed{suffix}"] = delayed
    out[f"ground_strain_permanent{suffix}"] = permanent
    out[f"ground_strain_total{suffix}"] = elastic + delayed + permanent
    out[f"rut_depth_m{suffix}"] = permanent * oilsand.depth_of_influence(contact_area)
    return out


def total_strain(values: dict, truck: Truck):
    """The composite strain of one position, ``ε_s + ε_t + ε_g``, thesis [6.1] and [5.1].

    On rigid ground the suspension strain plus the tire strain; on oil sand the tire
    strain is that of the deflection on sand, and the ground's total strain is added.
    """
    if "ground_strain_total" not in values:
        return values["suspension_strain"] + values["tire_strain"]
    on_sand = tire.tire_strain(values["tire_deflection_oilsand_m"], truck.tire.diameter_m)
    return values["suspension_strain"] + on_sand + values["ground_strain_total"]
