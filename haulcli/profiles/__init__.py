"""Truck and tire parameter sets, shipped as TOML data and loaded into frozen dataclasses."""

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
    "POSITIONS",
    "Strut",
    "Tire",
    "Truck",
    "available_tires",
    "available_trucks",
    "load_tire",
    "load_truck",
]
