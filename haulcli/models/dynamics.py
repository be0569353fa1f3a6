"""Two-mass (quarter-truck) model of a strut on its tires, thesis Chapter 7.

Coordinates are displacements measured downward from the unloaded, undeflected state,
so gravity loads are positive. ``x1`` is the sprung mass, ``x2`` the wheel, ``w`` the
road surface pushed *down* (a bump of height ``a`` is ``w = −a``). Then

``m1 x1'' = F − k1 (x1 − x2) − b1 (x1' − x2')``                 [7.2]

``m2 x2'' = k1 (x1 − x2) + b1 (x1' − x2') + k2 (w − x2)``        [7.3]

strut travel is ``x1 − x2`` and tire deflection ``x2 − w``. At rest these are ``F/k1``
and ``F/k2`` exactly: as in [7.3], the wheel's own weight is not added to the tire load.

References
----------
.. [1] S. Sundararajan, "A rheological model for composite truck ground behavior",
   MSc thesis, University of Alberta, 2014, Chapter 7.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from haulcli.models.suspension import N_PER_KN


def bump(time, height, start=0.5, duration=0.25):
    """Road elevation of the thesis's bump (positive height) or pothole (negative), [7.4]–[7.5].

    Parameters
    ----------
    time : float or ndarray
        Time. [s]
    height : float
        Bump height ``a``; negative for a pothole. [m]
    start : float, default 0.5
        Time the wheel reaches the bump. [s]
    duration : float, default 0.25
        Time the wheel takes to cross it. [s]

    Returns
    -------
    ``a (1 − cos(2π (t − start)/duration)) / 2`` inside the bump, 0 elsewhere. [m]

    Notes
    -----
    With the defaults this is the thesis's ``w(t) = a (1 − cos 8πt)/2`` for
    0.5 ≤ t ≤ 0.75 s.

    Examples
    --------
    A 0.1 m bump (thesis [7.4]): flat before it, half its height a quarter of the way
    across, its full height halfway across at 0.625 s, flat again after it:

    >>> [round(bump(t, 0.1), 4) for t in (0.4, 0.5625, 0.625, 0.8)]
    [0.0, 0.05, 0.1, 0.0]
    """
    t = np.asarray(time, dtype=float)
    inside = (t >= start) & (t <= start + duration)
    shape = 0.5 * (1.0 - np.cos(2.0 * np.pi * (t - start) / duration))
    out = np.where(inside, height * shape, 0.0)
    return out if out.ndim else float(out)


def step(time, height, start=0.5):
    """Road elevation of a step of ``height`` [m] at ``start`` [s]."""
    t = np.asarray(time, dtype=float)
    out = np.where(t >= start, float(height), 0.0)
    return out if out.ndim else float(out)


@dataclass(frozen=True)
class QuarterTruck:
    """Parameters of the two-mass model [7.2]–[7.3], SI units as the thesis uses them.

    Attributes
    ----------
    force : float
        Static load on the strut ``F``. [kN]
    sprung_mass : float
        ``m1``. [kg]
    unsprung_mass : float
        ``m2``, wheel, tire(s) and the axle share on this strut. [kg]
    strut_stiffness : float
        ``k1``, the strut's secant stiffness at ``F``. [kN/m]
    strut_damping : float
        ``b1``, the strut's damping coefficient at ``F``. [kN·s/m]
    tire_stiffness : float
        ``k2``, all tires on the strut together. [kN/m]
    """

    force: float
    sprung_mass: float
    unsprung_mass: float
    strut_stiffness: float
    strut_damping: float
    tire_stiffness: float

    @property
    def static_strut_travel(self) -> float:
        """``F / k1``. [m]"""
        return self.force / self.strut_stiffness

    @property
    def static_tire_deflection(self) -> float:
        """``F / k2``. [m]"""
        return self.force / self.tire_stiffness


@dataclass(frozen=True)
class Response:
    """Time series of the two-mass model. Lengths in m, forces in kN, acceleration m/s²."""

    time: np.ndarray
    road: np.ndarray
    strut_travel: np.ndarray
    tire_deflection: np.ndarray
    tire_force: np.ndarray
    sprung_acceleration: np.ndarray


def simulate(
    truck: QuarterTruck,
    road: Callable[[np.ndarray], np.ndarray],
    duration: float = 3.0,
    sample_interval: float = 0.001,
    max_step: float = 0.002,
) -> Response:
    """Integrate [7.2]–[7.3] from static equilibrium over a road elevation profile.

    Parameters
    ----------
    truck : QuarterTruck
        Masses, stiffnesses, damping and static load.
    road : callable
        Road elevation ``r(t)`` [m], upward positive, for an array of times [s].
    duration : float, default 3.0
        Simulated time. [s]
    sample_interval : float, default 0.001
        Spacing of the returned samples. [s]
    max_step : float, default 0.002
        Largest solver step, small enough to see a 0.25 s bump. [s]

    Returns
    -------
    Response
        Strut travel ``x1 − x2``, tire deflection ``x2 − w`` (negative: the tire has
        left the ground), tire force ``k2 (x2 − w)``, sprung acceleration ``x1''``.

    Notes
    -----
    Solved with ``scipy.integrate.solve_ivp`` (explicit Runge–Kutta 4(5), rtol 1e-9).
    The model is linear; as in the thesis the tire can pull on the road, so a negative
    deflection is reported as lift-off rather than clipped.
    """
    from scipy.integrate import solve_ivp  # imported here: importing the models stays fast

    k1 = truck.strut_stiffness * N_PER_KN
    b1 = truck.strut_damping * N_PER_KN
    k2 = truck.tire_stiffness * N_PER_KN
    force = truck.force * N_PER_KN
    m1, m2 = truck.sprung_mass, truck.unsprung_mass

    def rhs(t, y):
        x1, x2, v1, v2 = y
        w = -road(np.asarray(t))
        spring = k1 * (x1 - x2) + b1 * (v1 - v2)
        return [v1, v2, (force - spring) / m1, (spring + k2 * (w - x2)) / m2]

    x2_0 = truck.static_tire_deflection
    y0 = [truck.static_strut_travel + x2_0, x2_0, 0.0, 0.0]
    t_eval = np.arange(0.0, duration + sample_interval / 2, sample_interval)
    solution = solve_ivp(
        rhs, (0.0, float(t_eval[-1])), y0, t_eval=t_eval, max_step=max_step, rtol=1e-9, atol=1e-12
    )
    x1, x2, v1, v2 = solution.y
    w = -np.asarray(road(t_eval), dtype=float)
    spring = k1 * (x1 - x2) + b1 * (v1 - v2)
    deflection = x2 - w
    return Response(
        time=t_eval,
        road=-w,
        strut_travel=x1 - x2,
        tire_deflection=deflection,
        tire_force=truck.tire_stiffness * deflection,
        sprung_acceleration=(force - spring) / m1,
    )
