"""Truck, tire and ground parameter sets, shipped as TOML data, loaded into frozen dataclasses."""

from haulcli.profiles.ground import DEFAULT_GROUND, Ground, available_grounds, load_ground
from haulcli.profiles.truck import (
    POSITIONS,
    Strut,
    Tire,
    Truck,
    available_tires,
    available_trucks,
    load_tire,
    load_truck,
)

__all__ = [
    "DEFAULT_GROUND",
    "Ground",
    "available_grounds",
    "load_ground",
    "POSITIONS",
    "Strut",
    "Tire",
    "Truck",
    "available_tires",
    "available_trucks",
    "load_tire",
    "load_truck",
]
