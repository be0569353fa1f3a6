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
    at_stop: np.ndarray | None = None
    """Where the strut is on its stop (None without a stop: ``stop_travel`` not given)."""
    stop_force: np.ndarray | None = None
    """Force the stop carries while the strut is on it, 0 elsewhere. [kN]"""
    impacts: tuple[tuple[float, float], ...] = ()
    """Each time the strut hit its stop: (time [s], impulse the stop took [kN·s])."""


def simulate(
    truck: QuarterTruck,
    road: Callable[[np.ndarray], np.ndarray],
    duration: float = 3.0,
    sample_interval: float = 0.001,
    max_step: float = 0.002,
    stop_travel: float | None = None,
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
    stop_travel : float, optional
        Strut travel ``x1 − x2`` at which the strut meets its stop (its reference
        stroke ``S_u``: no stroke left). [m] Without it the strut is the thesis's linear
        spring with no end, and its travel may pass any stroke.

    Returns
    -------
    Response
        Strut travel ``x1 − x2``, tire deflection ``x2 − w`` (negative: the tire has
        left the ground), tire force ``k2 (x2 − w)``, sprung acceleration ``x1''``; with
        ``stop_travel``, where the strut is on its stop, the stop's force, and the
        impulse of each impact.

    Notes
    -----
    Solved with ``scipy.integrate.solve_ivp`` (explicit Runge–Kutta 4(5), rtol 1e-9).
    The model is linear; as in the thesis the tire can pull on the road, so a negative
    deflection is reported as lift-off rather than clipped.

    The stop, with ``stop_travel``, is rigid and the impact plastic, which needs no
    parameter the thesis does not give: where the travel reaches ``stop_travel`` the
    two masses take their common velocity (momentum kept; the stop takes the impulse
    ``m1 (v1 − v)``) and move as one on the tires, the stop carrying
    ``N = F − k1 S_u − m1 a``, until ``N`` falls to 0 and the strut extends again. A
    rigid stop takes its impulse in no time, so the peak force of an impact is not a
    number this model gives; the impulse is.
    """
    from scipy.integrate import solve_ivp  # imported here: importing the models stays fast

    k1 = truck.strut_stiffness * N_PER_KN
    b1 = truck.strut_damping * N_PER_KN
    k2 = truck.tire_stiffness * N_PER_KN
    force = truck.force * N_PER_KN
    m1, m2 = truck.sprung_mass, truck.unsprung_mass

    def free(t, y):
        x1, x2, v1, v2 = y
        w = -road(np.asarray(t))
        spring = k1 * (x1 - x2) + b1 * (v1 - v2)
        return [v1, v2, (force - spring) / m1, (spring + k2 * (w - x2)) / m2]

    x2_0 = truck.static_tire_deflection
    y0 = [truck.static_strut_travel + x2_0, x2_0, 0.0, 0.0]
    t_eval = np.arange(0.0, duration + sample_interval / 2, sample_interval)
    options = {"max_step": max_step, "rtol": 1e-9, "atol": 1e-12}
    if stop_travel is None:
        solution = solve_ivp(free, (0.0, float(t_eval[-1])), y0, t_eval=t_eval, **options)
        return _response(truck, road, t_eval, solution.y, None, [])
    x1, x2, v1, v2, contact, impacts = _with_stop(
        free, y0, t_eval, options, float(stop_travel), (k1, k2, force, m1, m2), road
    )
    return _response(truck, road, t_eval, (x1, x2, v1, v2), contact, impacts)


def _response(truck, road, t_eval, states, contact, impacts) -> Response:
    """The two-mass model's series at ``t_eval`` from its states x1, x2, v1, v2 [m, m/s]
    and, with a stop (``contact`` not None), the stop's force [N] and its impacts (time,
    impulse N·s)."""
    k1 = truck.strut_stiffness * N_PER_KN
    b1 = truck.strut_damping * N_PER_KN
    force = truck.force * N_PER_KN
    x1, x2, v1, v2 = states
    w = -np.asarray(road(t_eval), dtype=float)
    spring = k1 * (x1 - x2) + b1 * (v1 - v2)
    deflection = x2 - w
    extra = {}
    if contact is not None:
        extra = {
            "at_stop": contact > 0.0,
            "stop_force": contact / N_PER_KN,
            "impacts": tuple((t, j / N_PER_KN) for t, j in impacts),
        }
        contact_n = contact
    else:
        contact_n = 0.0
    return Response(
        time=t_eval,
        road=-w,
        strut_travel=x1 - x2,
        tire_deflection=deflection,
        tire_force=truck.tire_stiffness * deflection,
        sprung_acceleration=(force - spring - contact_n) / truck.sprung_mass,
        **extra,
    )


#: Travel a strut leaving its stop must extend before it can meet it again, and the most
#: it may pass the stop between two solver events (1 nm: far below any stroke reported).
_STOP_SLACK = 1.0e-9
#: Most contacts and releases in one run (a guard: a run has a few).
_MAX_SWITCHES = 10_000


def _with_stop(free, y0, t_eval, options, stop, constants, road):
    """Integrate the model with a rigid stop at travel ``stop`` (see :func:`simulate`):
    free flight and contact in turn, switched by events. Returns x1, x2, v1, v2, the
    stop's force [N] (0 off the stop) at ``t_eval``, and the impacts (time, impulse N·s).
    """
    from scipy.integrate import solve_ivp

    m1, m2 = constants[3:]
    end = float(t_eval[-1])
    n = len(t_eval)
    x1, x2, v1, v2, contact = (np.zeros(n) for _ in range(5))
    impacts: list[tuple[float, float]] = []
    common, stop_force, hits, rearms, passes, releases = _stop_model(stop, constants, road)

    t, done, mode, y = 0.0, 0, "armed", np.asarray(y0, dtype=float)
    for _ in range(_MAX_SWITCHES):
        samples = t_eval[done:]
        on_stop = mode == "contact"
        if on_stop:
            events = [releases]
            state = np.array([y[1], y[3]])
            rhs = common
        else:
            events = [hits] if mode == "armed" else [rearms, passes]
            state, rhs = y, free
        solution = (
            solve_ivp(rhs, (t, end), state, t_eval=samples, events=events, **options)
            if t < end
            else None
        )
        k = 0 if solution is None else len(solution.t)
        if solution is not None and k:  # no sample may fall between two events
            if on_stop:
                z, u = solution.y
                x1[done : done + k], x2[done : done + k] = z + stop, z
                v1[done : done + k] = v2[done : done + k] = u
                contact[done : done + k] = np.maximum(stop_force(solution.t, z), 0.0)
            else:
                x1[done : done + k], x2[done : done + k] = solution.y[0], solution.y[1]
                v1[done : done + k], v2[done : done + k] = solution.y[2], solution.y[3]
            done += k
        fired = (
            []
            if solution is None
            else [
                (e, found[0])
                for e, found in zip(events, solution.y_events, strict=True)
                if len(found)
            ]
        )
        if not fired:
            if done < n:
                raise RuntimeError(f"the two-mass model did not integrate to {end:g} s")
            return x1, x2, v1, v2, contact, impacts
        assert solution is not None  # an event fired in it
        event, at = fired[0]
        t = float(solution.t_events[events.index(event)][0])
        if event is releases:  # off the stop, at rest relative to it
            y, mode = np.array([at[0] + stop, at[0], at[1], at[1]]), "released"
        elif event is rearms:
            y, mode = at, "armed"
        else:  # hits or passes: a plastic impact, the masses take their common velocity
            v = (m1 * at[2] + m2 * at[3]) / (m1 + m2)
            y = np.array([at[1] + stop, at[1], v, v])
            impacts.append((t, m1 * (at[2] - v)))
            mode = "contact" if stop_force(t, at[1]) > 0.0 else "released"
    raise RuntimeError("the strut met and left its stop more often than a run can")


def _stop_model(stop, constants, road):
    """The model on its stop at travel ``stop`` and the solver events that switch it on
    and off: the masses' common motion, the stop's force [N], and the events hits,
    rearms, passes (free flight) and releases (on the stop)."""
    k1, k2, force, m1, m2 = constants

    def acceleration(t, x2_):  # strut on its stop: the masses move as one on the tires
        return (force + k2 * (-road(np.asarray(t)) - x2_)) / (m1 + m2)

    def common(t, y):
        return [y[1], acceleration(t, y[0])]

    def stop_force(t, x2_):
        return force - k1 * stop - m1 * acceleration(t, x2_)

    def hits(t, y):  # free, armed: the travel reaches the stop
        return y[0] - y[1] - stop

    def rearms(t, y):  # free, just off the stop: extended enough to meet it again
        return y[0] - y[1] - (stop - _STOP_SLACK)

    def passes(t, y):  # free, just off the stop: back on it before it extended
        return y[0] - y[1] - (stop + _STOP_SLACK)

    def releases(t, y):  # on the stop: it no longer pushes
        return stop_force(t, y[0])

    for event, direction in ((hits, 1), (rearms, -1), (passes, 1), (releases, -1)):
        # solve_ivp reads an event's options from attributes of the function.
        event.terminal, event.direction = True, direction  # type: ignore[attr-defined]

    return common, stop_force, hits, rearms, passes, releases
