"""Which truck profiles a log's weights fit: the empty truck on its struts and its mean
load, against each profile's own (the wrong-truck note of the cycles' summary)."""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from haulcli.models import suspension
from haulcli.profiles.truck import POSITIONS, Truck, available_trucks, load_truck

#: A log's empty truck on its struts within this share of a profile's own: that truck. [-]
TARE_BAND = (0.8, 1.25)
#: A log's mean load within this share of a profile's rated payload. [-]
LOAD_BAND = (0.5, 1.35)


def profile_sprung_t(truck: Truck) -> float:
    """The empty truck's weight on its struts in a profile: its struts' empty forces
    over g. [t]"""
    return sum(truck.strut(p).empty_force_kn for p in POSITIONS) / suspension.G


def profile_fits(truck: Truck, tare_t: float, mean_load_t: float | None) -> bool:
    """Whether a log's empty truck on its struts ``tare_t`` [t] is within
    :data:`TARE_BAND` of the profile's (:func:`profile_sprung_t`), and its mean load
    ``mean_load_t`` [t] (None: not judged) within :data:`LOAD_BAND` of the profile's
    rated payload."""
    ok = TARE_BAND[0] <= tare_t / profile_sprung_t(truck) <= TARE_BAND[1]
    if mean_load_t is not None and math.isfinite(mean_load_t):
        ok = ok and LOAD_BAND[0] <= mean_load_t / truck.target_payload_t <= LOAD_BAND[1]
    return bool(ok)


def weights_through(
    truck: Truck,
    empty_forces_kn: np.ndarray,
    area_now_m2: np.ndarray,
    mean_load_t: float | None,
    onboard_t: float | None = None,
) -> tuple[float, float | None]:
    """A log's empty truck on its struts and its mean load [t] as ``truck``'s own struts
    would weigh them: the empty pressures (the forces read with the areas
    ``area_now_m2`` over those areas) times ``truck``'s areas, and the mean load scaled
    alike; the on-board payload channel's mean ``onboard_t``, where the log has one, is
    the load as it is (it needs no strut area)."""
    pressure_kpa = np.asarray(empty_forces_kn, dtype=float) / area_now_m2
    forces = truck.forces(pressure_kpa)
    tare_t = float(forces.sum() / suspension.G)
    load = onboard_t
    if load is None or not math.isfinite(load):
        load = None
        if mean_load_t is not None and math.isfinite(mean_load_t):
            load = mean_load_t * float(forces.sum() / np.sum(empty_forces_kn))
    return tare_t, load


@cache
def _built_in() -> tuple[Truck, ...]:
    return tuple(load_truck(name) for name in available_trucks())


def fitting_trucks(
    empty_forces_kn: np.ndarray,
    area_now_m2: np.ndarray,
    mean_load_t: float | None,
    onboard_t: float | None = None,
) -> list[Truck]:
    """The built-in truck profiles a log's weights fit (:func:`profile_fits`), each
    judged through its own strut areas (:func:`weights_through`), the closest rated
    payload first."""
    fits = []
    for truck in _built_in():
        tare_t, load = weights_through(truck, empty_forces_kn, area_now_m2, mean_load_t, onboard_t)
        if profile_fits(truck, tare_t, load):
            fits.append((truck, load))
    return [
        t
        for t, load in sorted(
            fits,
            key=lambda f: 0.0 if f[1] is None else abs(math.log(f[1] / f[0].target_payload_t)),
        )
    ]
