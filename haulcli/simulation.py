"""What-if runs of the two-mass model: a loaded strut and its tires over a bump.

Builds :class:`haulcli.models.dynamics.QuarterTruck` from a truck profile and a static
load (thesis Chapter 7): k1 and b1 are the strut's secant stiffness and damping at that
load (§1), k2 the tires on the strut together, m2 the profile's unsprung mass. Runs it
over a bump, pothole, step or road profile, reads off the peaks, and sweeps a bump
height or a load to find where the strut bottoms out.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from haulcli.errors import HaulError, UsageError
from haulcli.io.readers import LogReader
from haulcli.io.validation import Problems
from haulcli.models import dynamics, suspension
from haulcli.pipeline import rigid_ground
from haulcli.profiles import Truck

_FORCE_UNITS = {"n": 1e-3, "kn": 1.0, "mn": 1e3, "": 1.0}


def parse_force(text: str) -> float:
    """``2080kN``, ``2.08MN``, ``2080000N`` or ``2080`` (kN) to kN."""
    match = re.fullmatch(r"\s*([0-9.]+(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*", text)
    if not match or match.group(2).lower() not in _FORCE_UNITS:
        raise UsageError(f"--force {text!r}: expected a force such as 2080kN or 2.08MN")
    value = float(match.group(1)) * _FORCE_UNITS[match.group(2).lower()]
    if not value > 0:
        raise UsageError(f"--force {text!r}: must be > 0")
    return value


def parse_load(text: str) -> float:
    """``1.2g`` or ``1.2`` to a g-level."""
    match = re.fullmatch(r"\s*([0-9.]+)\s*[gG]?\s*", text)
    if not match or not float(match.group(1)) > 0:
        raise UsageError(f"--load {text!r}: expected a g-level such as 1g or 1.2g")
    return float(match.group(1))


def parse_sweep(text: str) -> tuple[str, np.ndarray]:
    """``bump=0.02:0.30:0.02`` or ``load=0.8:1.6:0.1`` to (name, values)."""
    match = re.fullmatch(r"(bump|load)=([0-9.eE+-]+):([0-9.eE+-]+):([0-9.eE+-]+)", text.strip())
    if not match:
        raise UsageError(f"--sweep {text!r}: expected bump=START:STOP:STEP or load=START:STOP:STEP")
    start, stop, step = (float(g) for g in match.groups()[1:])
    if not (step > 0 and stop >= start):
        raise UsageError(f"--sweep {text!r}: STEP must be > 0 and STOP >= START")
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    return match.group(1), np.round(start + step * np.arange(count), 12)


@dataclass(frozen=True)
class Road:
    """A road input: its elevation over time and how to describe it."""

    elevation: Callable[[np.ndarray], np.ndarray]
    description: str
    duration: float


def bump_road(
    height: float, start: float = 0.5, length: float = 0.25, duration: float = 3.0
) -> Road:
    """The thesis's bump (height > 0) or pothole (height < 0), [7.4]–[7.5]."""
    kind = "bump" if height >= 0 else "pothole"
    return Road(
        lambda t: dynamics.bump(t, height, start, length),
        f"{kind} {abs(height):g} m at {start:g} s over {length:g} s",
        duration,
    )


def step_road(height: float, start: float = 0.5, duration: float = 3.0) -> Road:
    """A step of ``height`` m at ``start`` s."""
    return Road(
        lambda t: dynamics.step(t, height, start), f"step {height:g} m at {start:g} s", duration
    )


def profile_road(path: Path, speed_kmh: float, duration: float | None = None) -> Road:
    """A road profile CSV (distance m, elevation m) driven at ``speed_kmh``."""
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise HaulError(f"{path}: cannot read the road profile: {exc}") from None
    if frame.shape[1] < 2:
        raise HaulError(f"{path}: a road profile needs two columns: distance m, elevation m")
    distance = pd.to_numeric(frame.iloc[:, 0], errors="coerce").to_numpy()
    elevation = pd.to_numeric(frame.iloc[:, 1], errors="coerce").to_numpy()
    if np.isnan(distance).any() or np.isnan(elevation).any() or len(distance) < 2:
        raise HaulError(f"{path}: distance and elevation must be numbers, at least two rows")
    if np.any(np.diff(distance) <= 0):
        raise HaulError(f"{path}: distance must increase from row to row")
    if not speed_kmh > 0:
        raise UsageError("--speed must be > 0 km/h to drive a road profile")
    speed = speed_kmh / 3.6
    elevation = elevation - elevation[0]  # the model starts at rest on the first point
    length = float(distance[-1] - distance[0])
    return Road(
        lambda t: np.interp(distance[0] + speed * np.asarray(t), distance, elevation),
        f"road profile {Path(path).name} at {speed_kmh:g} km/h",
        duration if duration is not None else length / speed + 2.0,
    )


@dataclass(frozen=True)
class Setup:
    """A quarter truck at a static load, and how it was built."""

    model: dynamics.QuarterTruck
    position: str
    tires: int
    reference_stroke: float
    threshold: float
    thesis_config: bool

    @property
    def static_stroke(self) -> float:
        return self.reference_stroke - self.model.static_strut_travel


def setup(truck: Truck, position: str, force: float, thesis_config: bool = False) -> Setup:
    """The two-mass model of ``position`` carrying ``force`` [kN] at rest.

    k1 = secant stiffness and b1 = damping coefficient at that load (thesis Table 7.1,
    [5.20]–[5.24]); k2 = tires × Rhyne stiffness; m1 = F/g; m2 = the profile's unsprung
    mass. ``thesis_config``: m2 = m1 and k2 = one tire's stiffness, as the thesis ran it.
    """
    if position not in truck.struts:
        raise UsageError(f"--position {position!r}: expected one of {', '.join(truck.struts)}")
    strut = truck.strut(position)
    pressure = force / strut.cylinder_area_m2
    at_rest = rigid_ground(pressure, strut, truck)
    k1, b1 = at_rest["spring_stiffness_kn_per_m"], at_rest["damping_kn_s_per_m"]
    mass = suspension.sprung_mass(force)
    if not (np.isfinite(k1) and np.isfinite(b1)):
        raise HaulError(
            f"{position} at {force:g} kN ({pressure:.0f} kPa): the strut is at or above its "
            "reference stroke or its damping ratio is undefined at the 1 Hz assumption; "
            "no two-mass model for this load"
        )
    tires = 1 if thesis_config else strut.tires
    model = dynamics.QuarterTruck(
        force=float(force),
        sprung_mass=float(mass),
        unsprung_mass=float(mass) if thesis_config else strut.unsprung_mass_kg,
        strut_stiffness=float(k1),
        strut_damping=float(b1),
        tire_stiffness=tires * truck.tire.radial_stiffness,
    )
    return Setup(
        model,
        position,
        strut.tires,
        strut.reference_stroke_m,
        truck.bottoming_threshold_m,
        thesis_config,
    )


@dataclass(frozen=True)
class Outcome:
    """A run's time series and peaks."""

    table: pd.DataFrame
    peaks: dict


def run(s: Setup, road: Road) -> Outcome:
    """Integrate the model over ``road`` and read off the peaks.

    Tire deflection and force are per tire. In the thesis configuration (one tire's k2
    for the whole strut) they are divided by the tires on the strut afterwards, as the
    thesis halved its rear-tire result.
    """
    response = dynamics.simulate(s.model, road.elevation, duration=road.duration)
    share = s.tires if s.thesis_config else 1  # deflection of one tire of k2's
    stroke = s.reference_stroke - response.strut_travel
    deflection = response.tire_deflection / share
    tire_force = response.tire_force / s.tires
    table = pd.DataFrame(
        {
            "time_s": response.time,
            "road_m": response.road,
            "strut_travel_m": response.strut_travel,
            "stroke_m": stroke,
            "tire_deflection_m": deflection,
            "tire_force_kn": tire_force,
            "sprung_acceleration_m_s2": response.sprung_acceleration,
        }
    )
    bottom = np.flatnonzero(stroke < s.threshold)
    lift = np.flatnonzero(response.tire_deflection < 0)
    m = s.model
    peaks = {
        "static_strut_travel_m": m.static_strut_travel,
        "static_tire_deflection_m": m.static_tire_deflection / share,
        "peak_strut_travel_m": float(response.strut_travel.max()),
        "min_stroke_m": float(stroke.min()),
        "peak_tire_force_kn": float(tire_force.max()),
        "bottoms_out": bool(bottom.size),
        "bottoms_out_at_s": float(response.time[bottom[0]]) if bottom.size else None,
        "static_stroke_m": s.static_stroke,
        "min_tire_force_kn": float(tire_force.min()),
        "tire_leaves_ground": bool(lift.size),
        "tire_leaves_ground_at_s": float(response.time[lift[0]]) if lift.size else None,
        "peak_sprung_acceleration_m_s2": float(np.abs(response.sprung_acceleration).max()),
    }
    return Outcome(table, peaks)


def parameters(s: Setup, road: Road) -> dict:
    """What a run used: masses, stiffnesses, damping, road."""
    m = s.model
    return {
        "position": s.position,
        "force_kn": m.force,
        "sprung_mass_kg": m.sprung_mass,
        "unsprung_mass_kg": m.unsprung_mass,
        "k1_kn_per_m": m.strut_stiffness,
        "b1_kn_s_per_m": m.strut_damping,
        "k2_kn_per_m": m.tire_stiffness,
        "thesis_config": s.thesis_config,
        "bottoming_threshold_m": s.threshold,
        "road": road.description,
        "duration_s": road.duration,
    }


def pressure_at(log, at: str, position: str) -> float:
    """The strut pressure [kPa] of ``position`` at time ``at`` in a log.

    ``at`` is ISO 8601 for timestamped logs (UTC if no offset) or seconds for logs timed
    in seconds. The sample must be there and usable.
    """
    problems = Problems(str(log))
    reader = LogReader(str(log), problems)
    try:
        target = None
        for chunk in reader.chunks():
            if target is None:
                target = _target_seconds(at, reader.time_kind)
            hit = np.flatnonzero(np.abs(chunk.seconds - target) < 0.5)
            if hit.size:
                pressure = float(chunk.pressure[position][hit[0]])
                if not pressure > 0 or math.isnan(pressure):
                    raise HaulError(
                        f"{log}: the {position} sample at {at} is not usable ({pressure})"
                    )
                return pressure
    finally:
        reader.close()
    raise HaulError(f"{log}: no sample at {at}")


def _target_seconds(at: str, time_kind: str) -> float:
    if time_kind == "seconds":
        try:
            return float(at)
        except ValueError:
            raise UsageError(f"--at {at!r}: this log is timed in seconds; give seconds") from None
    try:
        stamp = pd.Timestamp(at)
    except ValueError:
        raise UsageError(
            f"--at {at!r}: expected an ISO 8601 time such as 2024-03-04T06:05:00Z"
        ) from None
    stamp = stamp.tz_localize("UTC") if stamp.tzinfo is None else stamp
    return stamp.timestamp()


def threshold(
    predicate: Callable[[float], bool], low: float, high: float, tolerance: float
) -> float:
    """Smallest value in (low, high] where ``predicate`` holds, by bisection.

    ``predicate(low)`` is false and ``predicate(high)`` true; the result is within
    ``tolerance`` above the true threshold.
    """
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if predicate(middle):
            high = middle
        else:
            low = middle
    return high
