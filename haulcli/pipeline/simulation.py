"""What-if runs of the two-mass model: a loaded strut and its tires over a bump.

Builds :class:`haulcli.models.dynamics.QuarterTruck` from a truck profile and a static
load (thesis Chapter 7): k1 and b1 are the strut's secant stiffness and damping at that
load (§1), k2 the tires on the strut together, m2 the profile's unsprung mass. Runs it
over a bump, pothole, step or road profile, reads off the peaks, and sweeps a bump
height or a load to find where the strut bottoms out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from haulcli.errors import HaulError, UsageError
from haulcli.io.times import parse_time
from haulcli.models import dynamics, suspension
from haulcli.pipeline.chain import rigid_ground
from haulcli.profiles import Truck

if TYPE_CHECKING:  # pandas and scipy load only when a run needs them
    import pandas as pd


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
    import pandas as pd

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
        raise UsageError("speed must be > 0 km/h to drive a road profile", field="speed")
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
        raise UsageError(
            f"position {position!r}: expected one of {', '.join(truck.struts)}", field="position"
        )
    strut = truck.strut(position)
    pressure = force / strut.cylinder_area_m2
    at_rest = rigid_ground(pressure, strut, truck)
    k1, b1 = at_rest["spring_stiffness_kn_per_m"], at_rest["damping_kn_s_per_m"]
    mass = suspension.sprung_mass(force)
    _refuse_unmodelled(truck, strut, force, at_rest, mass)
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


def _refuse_unmodelled(truck: Truck, strut, force: float, at_rest: dict, mass: float) -> None:
    """Refuse a load the two-mass model has no k1 or no b1 for, saying which and why."""
    where = f"{strut.position} at {force:g} kN ({at_rest['pressure_kpa']:.0f} kPa)"
    if not np.isfinite(at_rest["spring_stiffness_kn_per_m"]):
        raise HaulError(
            f"{where}: the stroke {at_rest['stroke_m']:.4f} m is at or above the reference "
            f"stroke {strut.reference_stroke_m:g} m (the pressure is at or below "
            f"{strut.reference_pressure_kpa:g} kPa), so the strut has no secant stiffness; "
            "no two-mass model for this load"
        )
    if not np.isfinite(at_rest["damping_kn_s_per_m"]):
        omega = suspension.natural_frequency(at_rest["spring_stiffness_kn_per_m"], mass)
        raise HaulError(
            f"{where}: no damping ratio under the {truck.damping_frequency_hz:g} Hz assumption "
            f"(the natural frequency, {omega / (2 * math.pi):.2f} Hz, is not above it); "
            "no two-mass model for this load"
        )


@dataclass(frozen=True)
class Outcome:
    """A run's time series and peaks."""

    table: pd.DataFrame
    peaks: dict
    stop_force: np.ndarray | None = None
    """Force on the strut's stop at each time of ``table`` (0 off the stop). [kN]"""


def run(s: Setup, road: Road) -> Outcome:
    """Integrate the model over ``road`` and read off the peaks.

    Tire deflection and force are per tire. In the thesis configuration (one tire's k2
    for the whole strut) they are divided by the tires on the strut afterwards, as the
    thesis halved its rear-tire result.

    The strut meets its stop where its available stroke reaches 0 (travel ``S_u``): a
    rigid stop and a plastic impact (:func:`haulcli.models.dynamics.simulate`), so the
    stroke is never below 0. The peaks flag it (``reaches_stop``) and say when it was
    first met, the largest impulse of an impact and the largest force on the stop; the
    force at each time is :attr:`Outcome.stop_force`.
    """
    import pandas as pd

    response = dynamics.simulate(
        s.model, road.elevation, duration=road.duration, stop_travel=s.reference_stroke
    )
    share = s.tires if s.thesis_config else 1  # deflection of one tire of k2's
    # On the stop the stroke is 0 to the solver's rounding (~1e-17 m): no negative stroke.
    stroke = np.maximum(s.reference_stroke - response.strut_travel, 0.0)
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
    impacts = response.impacts
    assert response.stop_force is not None  # simulated with a stop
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
        "reaches_stop": bool(impacts),
        "reaches_stop_at_s": float(impacts[0][0]) if impacts else None,
        "peak_stop_impulse_kn_s": float(max(j for _, j in impacts)) if impacts else 0.0,
        "peak_stop_force_kn": float(response.stop_force.max()),
    }
    return Outcome(table, peaks, response.stop_force)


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
        "tires": s.tires,
        "thesis_config": s.thesis_config,
        "bottoming_threshold_m": s.threshold,
        "stop_travel_m": s.reference_stroke,
        "road": road.description,
        "duration_s": road.duration,
    }


def sample_at(log, at: str, position: str) -> tuple[float, float | str]:
    """The strut pressure [kPa] of ``position`` at time ``at`` in a log, and that time
    as the log writes its times.

    ``at`` is ISO 8601 (UTC if no offset) or seconds: a log timed in seconds takes its
    own seconds, a timestamped log the seconds after its first sample (``226`` is the
    227th second of a 1 Hz log). The sample must be there and usable.

    Raises
    ------
    UsageError
        ``at`` is neither a time nor seconds, or an ISO time for a log timed in seconds.
    HaulError
        The log has no sample at ``at``, or that sample is not a usable pressure.
    """
    from haulcli.contract import format_time
    from haulcli.io.readers import LogReader
    from haulcli.io.validation import Problems

    problems = Problems(str(log))
    reader = LogReader(str(log), problems)
    try:
        target = None
        for chunk in reader.chunks():
            kind = reader.time_kind
            assert kind is not None  # a chunk comes only with a usable time
            if target is None:
                target = _target_second(at, kind, chunk.seconds)
            hit = np.flatnonzero(np.abs(chunk.seconds - target) < 0.5)
            if hit.size:
                pressure = float(chunk.pressure[position][hit[0]])
                if not pressure > 0 or math.isnan(pressure):
                    raise HaulError(
                        f"{log}: the {position} sample at {at} is not usable ({pressure})"
                    )
                return pressure, format_time(float(chunk.seconds[hit[0]]), kind)
    finally:
        reader.close()
    raise HaulError(f"{log}: no sample at {at}")


def _target_second(at: str, time_kind: str, first: np.ndarray) -> float:
    """``--at`` in log seconds: seconds after the first sample of a timestamped log."""
    if time_kind == "timestamp":
        try:
            offset = float(at)
        except ValueError:
            offset = None
        if offset is not None:
            if not math.isfinite(offset) or offset < 0:
                raise UsageError(
                    f"at {at!r}: seconds after the log's first sample, >= 0", field="at"
                )
            usable = first[np.isfinite(first)]
            if not usable.size:
                raise HaulError(
                    "at: the log's first rows have no usable time to count from", field="at"
                )
            return float(usable[0]) + offset
        try:
            return parse_time(at, time_kind, "at", field="at")
        except UsageError:
            raise UsageError(
                f"at {at!r}: expected an ISO 8601 time such as 2024-03-04T06:05:00Z, or "
                "seconds after the log's first sample such as 226",
                field="at",
            ) from None
    return parse_time(at, time_kind, "at", field="at")


def threshold(
    margin: Callable[[float], float],
    low: float,
    high: float,
    tolerance: float,
    known: dict[float, float] | None = None,
) -> float:
    """Smallest value in (low, high] where ``margin`` is negative, to within ``tolerance``.

    ``margin(low) >= 0 > margin(high)``; the margin is the smallest stroke of a run less
    the bottoming threshold, so a negative margin is a run that bottoms out. Brent's
    method on the margin needs fewer runs than bisecting on bottoms-or-not; ``known``
    holds margins already computed (the sweep's rows), which are not run again. The
    result is a value whose margin was negative, at most ``tolerance`` above a value
    whose margin was not.
    """
    seen = dict(known or {})

    def recorded(value: float) -> float:
        if value not in seen:
            seen[value] = margin(value)
        return seen[value]

    from scipy.optimize import brentq

    if not recorded(low) >= 0 > recorded(high):
        raise ValueError(f"no threshold between {low:g} and {high:g}: the margin must fall below 0")
    if high - low > tolerance:
        brentq(recorded, low, high, xtol=0.5 * tolerance)
    while True:
        high = min(v for v, m in seen.items() if m < 0 and v > low)
        low = max(v for v, m in seen.items() if m >= 0 and v < high)
        if high - low <= tolerance:
            return high
        recorded(0.5 * (low + high))  # the margin is not monotonic here: bisect


@dataclass(frozen=True)
class Sweep:
    """Peaks per swept value and the smallest value that bottoms the strut."""

    name: str
    unit: str
    rows: list[dict]
    threshold: dict | None

    def as_dict(self) -> dict:
        return {
            "sweep": self.name,
            "unit": self.unit,
            "rows": self.rows,
            "threshold": self.threshold,
        }


#: What a sweep varies: its unit, and how close the bottoming threshold is found.
SWEEPS = {"bump": ("m", 1e-4), "load": ("g", 1e-3)}


def sweep(
    truck: Truck,
    position: str,
    name: str,
    values,
    road: Road,
    force: float | None = None,
    thesis_config: bool = False,
    start: float = 0.5,
    length: float = 0.25,
) -> Sweep:
    """Run ``position`` over each value of a sweep and find where it starts to bottom out.

    ``name`` ``bump``: bump heights [m], over the thesis bump at ``start`` taking
    ``length`` s, for ``road.duration`` s, carrying ``force`` [kN]. ``load``: static
    loads [g] of the strut's 1 g force, over ``road``. Between the last value that does
    not bottom out and the first that does, the smallest that does is searched for
    (:func:`threshold`); if the first value already bottoms out, that is all it says.
    """
    if name not in SWEEPS:
        raise UsageError(f"sweep {name}: expected one of {', '.join(SWEEPS)}", field="sweep")
    unit, tolerance = SWEEPS[name]
    one_g = truck.strut(position).force_1g_kn
    if name == "bump" and force is None:
        raise UsageError("sweep bump: give the static strut force it carries", field="force")
    loaded = None
    if name == "bump" and force is not None:
        loaded = setup(truck, position, force, thesis_config)

    def case(value: float) -> Outcome:
        if loaded is not None:
            return run(loaded, bump_road(value, start, length, road.duration))
        return run(setup(truck, position, value * one_g, thesis_config), road)

    rows = [{name: float(v), **case(float(v)).peaks} for v in values]
    limit = truck.bottoming_threshold_m
    flags = [r["bottoms_out"] for r in rows]
    found = None
    if flags and flags[0]:
        found = {
            "value": rows[0][name],
            "exact": False,
            "note": "already bottoms at the first value of the sweep",
        }
    elif any(flags):
        below, above = rows[flags.index(True) - 1], rows[flags.index(True)]
        known = {r[name]: r["min_stroke_m"] - limit for r in (below, above)}
        value = threshold(
            lambda v: case(v).peaks["min_stroke_m"] - limit,
            below[name],
            above[name],
            tolerance,
            known,
        )
        found = {"value": value, "exact": True, "tolerance": tolerance}
    return Sweep(name, unit, rows, found)
