"""Tire on oil sand: sinkage (thesis Chapter 4) and the Burgers ground body (Chapter 6).

Oil sand with 11 % bitumen at room temperature. Stresses and moduli in kPa, viscosities
in kPa·s, lengths in m, time in s. Vectorised: floats, ndarrays and pandas Series go in
and the same kind comes out.

References
----------
.. [1] S. Sundararajan, "A rheological model for composite truck ground behavior",
   MSc thesis, University of Alberta, 2014.
.. [2] A. Sharma, "Tire–oil sand interaction", MSc thesis, University of Alberta, 2009.
.. [3] M. Sharif-Abadi, "Performance of oil sands under heavy loads", PhD thesis,
   University of Alberta, 2006.
.. [4] M. Joseph, "Rut formation in oil sand under haul trucks", 2002 (depth of
   influence, thesis [2.21]).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from haulcli.models._arrays import like

#: Pressure stiffness of 11 % bitumen oil sand (Sharif-Abadi): 5.5 kPa/mm. [kPa/m]
PRESSURE_STIFFNESS = 5500.0
#: Oil-sand constant C at the first loading cycle (Sharma). [-]
C_FIRST_CYCLE = 1.66
#: Oil-sand constant C at and after the settled loading cycle (Sharma). [-]
C_CYCLE_80 = 1.11
#: Loading cycle from which C stays at ``C_CYCLE_80`` (Sharma's 80th). [-]
SETTLED_CYCLE = 80.0
#: Burgers constants for 11 % bitumen oil sand (Sharma), in kPa and kPa·s.
KELVIN_MODULUS = 7.3e3  # E1, 7.3 MPa
KELVIN_VISCOSITY = 300.0e3  # η1, 200–400 MPa·s, mid value
MAXWELL_MODULUS = 7.6e3  # E2, 7.6 MPa
MAXWELL_VISCOSITY = 8000.0e3  # η2, 4000–12000 MPa·s, mid value


def oilsand_constant(
    cycle, c_first=C_FIRST_CYCLE, c_settled=C_CYCLE_80, settled_cycle=SETTLED_CYCLE
):
    """Oil-sand constant C for the n-th loading cycle of the same ground.

    Parameters
    ----------
    cycle : float, ndarray or Series
        Loading cycle n, 1 for fresh ground. Values below 1 are taken as 1. [-]
    c_first, c_settled : float, default 1.66 and 1.11
        C at the first loading and at the ``settled_cycle``-th and after. [-]
    settled_cycle : float, default 80
        The loading from which C stays at ``c_settled``. [-]

    Returns
    -------
    C, linear from 1.66 at n = 1 to 1.11 at n = 80 and held at 1.11 after. [-]

    Notes
    -----
    Sharma reports C = 1.66 at the first and 1.11 at the 80th cycle (thesis §4.4); the
    shape in between is not given, so it is taken linear (an assumption, see
    docs/model.md).

    Examples
    --------
    Sharma's two published values (thesis §4.4), halfway between them, and the value
    held after the 80th cycle:

    >>> oilsand_constant(np.array([1.0, 40.5, 80.0, 200.0])).round(4).tolist()
    [1.66, 1.385, 1.11, 1.11]
    """
    n = np.clip(cycle, 1.0, settled_cycle)
    return c_first + (c_settled - c_first) * (n - 1.0) / (settled_cycle - 1.0)


def sinkage(
    tire_force, tire_modulus, diameter, oilsand_constant, pressure_stiffness=PRESSURE_STIFFNESS
):
    """Oil-sand deformation (sinkage) under a tire, thesis [4.12] and [8.3].

    Parameters
    ----------
    tire_force : float, ndarray or Series
        Force on the tire. [kN]
    tire_modulus : float
        Equivalent Young's modulus of the tire ``E_t``. [kPa]
    diameter : float
        Overall tire diameter ``φ_t``. [m]
    oilsand_constant : float, ndarray or Series
        Oil-sand constant C for this loading cycle. [-]
    pressure_stiffness : float, default 5500
        Oil-sand pressure stiffness ``k_p``. [kPa/m]

    Returns
    -------
    ``δ_os = sqrt(F_t E_t / (k_p² C φ_t² + k_p C E_t φ_t))``. [m]

    Examples
    --------
    The CAT 797B's 55/80R63 tire at its 1 g load of 1040 kN (``E_t`` = 10.06 MPa, thesis
    [4.2]–[4.4]) on fresh 11 % bitumen oil sand (C = 1.66) and on ground loaded 80
    times (C = 1.11), with Sharif-Abadi's 5.5 kPa/mm:

    >>> from haulcli.models.tire import equivalent_modulus, radial_stiffness
    >>> e_t = equivalent_modulus(1040.0, 3.84, radial_stiffness(600.0, 1.397, 3.84))
    >>> c = oilsand_constant(1.0)
    >>> sink = sinkage(1040.0, e_t, 3.84, c)
    >>> print(f"{sink:.4f} {sinkage(1040.0, e_t, 3.84, oilsand_constant(80.0)):.4f}")
    0.0978 0.1196
    """
    k_p, c = pressure_stiffness, oilsand_constant
    denominator = k_p**2 * c * diameter**2 + k_p * c * tire_modulus * diameter
    with np.errstate(invalid="ignore"):
        return np.sqrt(tire_force * tire_modulus / denominator)


def tire_deflection_on_sand(tire_force, sinkage, tire_modulus, oilsand_constant):
    """Tire deflection on oil sand, thesis [4.1] and [4.5].

    Parameters
    ----------
    tire_force : float, ndarray or Series
        Force on the tire. [kN]
    sinkage : float, ndarray or Series
        Oil-sand deformation ``δ_os``. [m]
    tire_modulus : float
        Equivalent Young's modulus of the tire ``E_t``. [kPa]
    oilsand_constant : float, ndarray or Series
        Oil-sand constant C. [-]

    Returns
    -------
    ``δ_ts = ½ (sqrt(δ_os² + 4 F_t / (C E_t)) − δ_os)``. [m]

    Examples
    --------
    The CAT 797B's tire at 1 g on fresh oil sand (as in :func:`sinkage`) deflects
    0.205 m, less than the 0.277 m on rigid ground (thesis Table 3.3):

    >>> from haulcli.models.tire import equivalent_modulus, radial_stiffness
    >>> e_t = equivalent_modulus(1040.0, 3.84, radial_stiffness(600.0, 1.397, 3.84))
    >>> c = oilsand_constant(1.0)
    >>> sink = sinkage(1040.0, e_t, 3.84, c)
    >>> print(f"{tire_deflection_on_sand(1040.0, sink, e_t, c):.4f}")
    0.2054
    """
    with np.errstate(invalid="ignore"):
        root = np.sqrt(sinkage**2 + 4.0 * tire_force / (oilsand_constant * tire_modulus))
    return 0.5 * (root - sinkage)


def contact_area(sinkage, tire_deflection, diameter, oilsand_constant):
    """Tire contact area on oil sand, thesis [4.8].

    Parameters
    ----------
    sinkage : float, ndarray or Series
        Oil-sand deformation ``δ_os``. [m]
    tire_deflection : float, ndarray or Series
        Tire deflection on sand ``δ_ts``. [m]
    diameter : float
        Overall tire diameter. [m]
    oilsand_constant : float, ndarray or Series
        Oil-sand constant C. [-]

    Returns
    -------
    ``A_os = C (δ_os + δ_ts) φ_t``. [m²]

    Examples
    --------
    The CAT 797B's tire at 1 g on fresh oil sand (as in :func:`sinkage`): 1.93 m²,
    against 1.44 m² on rigid ground (thesis Table 3.3):

    >>> from haulcli.models.tire import equivalent_modulus, radial_stiffness
    >>> e_t = equivalent_modulus(1040.0, 3.84, radial_stiffness(600.0, 1.397, 3.84))
    >>> c = oilsand_constant(1.0)
    >>> sink = sinkage(1040.0, e_t, 3.84, c)
    >>> area = contact_area(sink, tire_deflection_on_sand(1040.0, sink, e_t, c), 3.84, c)
    >>> print(f"{area:.4f}")
    1.9331
    """
    return oilsand_constant * (sinkage + tire_deflection) * diameter


def ground_stress(tire_force, contact_area):
    """Mean vertical stress on the ground under the tire, thesis §4.5.4.

    Parameters
    ----------
    tire_force : float, ndarray or Series
        Force on the tire. [kN]
    contact_area : float, ndarray or Series
        Contact area. [m²]

    Returns
    -------
    ``σ_g = F_t / A_os``. [kPa]

    Notes
    -----
    With [4.12] and [4.8], ``F_t / (A_os δ_os) = k_p``: the stress is the oil sand's
    pressure stiffness times its sinkage.

    Examples
    --------
    The CAT 797B's tire at 1 g on fresh oil sand (as in :func:`sinkage`): the stress
    equals 5500 kPa/m times the sinkage:

    >>> from haulcli.models.tire import equivalent_modulus, radial_stiffness
    >>> e_t = equivalent_modulus(1040.0, 3.84, radial_stiffness(600.0, 1.397, 3.84))
    >>> c = oilsand_constant(1.0)
    >>> sink = sinkage(1040.0, e_t, 3.84, c)
    >>> area = contact_area(sink, tire_deflection_on_sand(1040.0, sink, e_t, c), 3.84, c)
    >>> print(f"{ground_stress(1040.0, area):.1f} {PRESSURE_STIFFNESS * sink:.1f}")
    538.0 538.0
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return tire_force / contact_area


def depth_of_influence(area):
    """Depth of ground that a footprint strains, Joseph's rule, thesis [2.21].

    Parameters
    ----------
    area : float, ndarray or Series
        Footprint (contact) area. [m²]

    Returns
    -------
    ``D = 3 sqrt(A)``. [m]

    Examples
    --------
    The CAT 797B's tire at 1 g: its 1.44 m² rigid-ground footprint (thesis Table 3.3)
    strains the ground to 3.6 m:

    >>> print(f"{depth_of_influence(1.44):.2f}")
    3.60
    """
    with np.errstate(invalid="ignore"):
        return 3.0 * np.sqrt(area)


class BurgersStrain(NamedTuple):
    """The three parts of a Burgers body's strain (each a float, an ndarray or a Series,
    as the stress is). [-]"""

    elastic: Any
    """Instantaneous elastic strain of the Maxwell spring, ``σ/E2``; gone on unloading."""
    delayed: Any
    """Delayed elastic strain of the Kelvin–Voigt element; recovers over ``η1/E1``."""
    permanent: Any
    """Viscous flow of the Maxwell dashpot; stays (rutting)."""

    @property
    def total(self):
        """Sum of the three parts. [-]"""
        return self.elastic + self.delayed + self.permanent


def burgers_creep(
    stress,
    time,
    kelvin_modulus=KELVIN_MODULUS,
    kelvin_viscosity=KELVIN_VISCOSITY,
    maxwell_modulus=MAXWELL_MODULUS,
    maxwell_viscosity=MAXWELL_VISCOSITY,
):
    """Strain of a Burgers body under a constant stress held for ``time``, thesis [6.14].

    Parameters
    ----------
    stress : float, ndarray or Series
        Constant applied stress σ. [kPa]
    time : float, ndarray or Series
        Time under load. [s]
    kelvin_modulus, kelvin_viscosity : float
        Kelvin–Voigt element E1 [kPa] and η1 [kPa·s]. Defaults: Sharma's 7.3 MPa and
        300 MPa·s.
    maxwell_modulus, maxwell_viscosity : float
        Maxwell element E2 [kPa] and η2 [kPa·s]. Defaults: 7.6 MPa and 8000 MPa·s.

    Returns
    -------
    BurgersStrain
        ``σ/E2``, ``σ/E1 (1 − exp(−E1 t/η1))`` and ``σ t/η2``. [-]

    Examples
    --------
    The 538 kPa under the CAT 797B's tire at 1 g on fresh oil sand (as in
    :func:`ground_stress`), with Sharma's constants: held for the one second of a moving
    tire, and for a minute under the shovel:

    >>> for seconds in (1.0, 60.0):
    ...     strain = burgers_creep(538.0, seconds)
    ...     print(" ".join(f"{part:.6f}" for part in (*strain, strain.total)))
    0.070789 0.001772 0.000067 0.072628
    0.070789 0.056583 0.004035 0.131408
    """
    delayed = stress / kelvin_modulus * (1.0 - np.exp(-kelvin_modulus * time / kelvin_viscosity))
    return BurgersStrain(
        elastic=stress / maxwell_modulus,
        delayed=delayed,
        permanent=stress * time / maxwell_viscosity,
    )


def burgers_recovery(
    stress,
    load_time,
    time_since_unloading,
    kelvin_modulus=KELVIN_MODULUS,
    kelvin_viscosity=KELVIN_VISCOSITY,
    maxwell_viscosity=MAXWELL_VISCOSITY,
):
    """Strain left in a Burgers body after a constant stress is removed, thesis [6.15].

    Parameters
    ----------
    stress : float, ndarray or Series
        Stress σ that was held. [kPa]
    load_time : float
        How long it was held, ``t_L``. [s]
    time_since_unloading : float, ndarray or Series
        Time since it was removed, ``t_u``. [s]
    kelvin_modulus, kelvin_viscosity, maxwell_viscosity : float
        E1 [kPa], η1 [kPa·s], η2 [kPa·s], as in :func:`burgers_creep`.

    Returns
    -------
    BurgersStrain
        Elastic part zero, delayed part ``σ/E1 (1 − exp(−E1 t_L/η1)) exp(−E1 t_u/η1)``,
        permanent part ``σ t_L/η2``. [-]

    Examples
    --------
    A minute after a minute at 538 kPa (the CAT 797B's tire at 1 g under the shovel, as
    in :func:`burgers_creep`): the delayed strain has fallen to a quarter, the
    permanent strain stays:

    >>> strain = burgers_recovery(538.0, 60.0, 60.0)
    >>> print(" ".join(f"{part:.6f}" for part in strain))
    0.000000 0.013141 0.004035
    """
    rate = kelvin_modulus / kelvin_viscosity
    delayed = (
        stress
        / kelvin_modulus
        * (1.0 - np.exp(-rate * load_time))
        * np.exp(-rate * time_since_unloading)
    )
    return BurgersStrain(
        elastic=delayed * 0.0,
        delayed=delayed,
        permanent=delayed * 0.0 + stress * load_time / maxwell_viscosity,
    )


#: Longest stretch of memory handled in one block of :func:`burgers_strain`, in units of
#: the retardation time: exp(300) is far from overflow and keeps full precision.
_BLOCK_RETARDATIONS = 300.0


def burgers_strain(
    stress,
    time_step=1.0,
    initial_delayed=0.0,
    initial_permanent=0.0,
    kelvin_modulus=KELVIN_MODULUS,
    kelvin_viscosity=KELVIN_VISCOSITY,
    maxwell_modulus=MAXWELL_MODULUS,
    maxwell_viscosity=MAXWELL_VISCOSITY,
):
    """Burgers strain under a stress that changes from sample to sample (thesis §6.3).

    The body is linear, so the response to a piecewise-constant stress is the
    superposition of [6.14] and [6.15]. Over a step of length ``Δt_k`` at stress ``σ_k``:

    ``ε1_k = ε1_(k−1) exp(−Δt_k/τ) + (σ_k/E1)(1 − exp(−Δt_k/τ))``,  ``τ = η1/E1``

    ``εp_k = εp_(k−1) + σ_k Δt_k / η2``,  ``εe_k = σ_k / E2``.

    The recursion is exact for a stress held over each step, and it is a first-order
    linear filter: it is evaluated in closed form, with no loop over samples.

    Parameters
    ----------
    stress : ndarray or Series
        Stress held over each step, one value per sample. [kPa]
    time_step : float or ndarray, default 1.0
        Length of each step: a constant or one value per sample. [s]
    initial_delayed, initial_permanent : float
        Delayed and permanent strain before the first sample (to continue a series). [-]
    kelvin_modulus, kelvin_viscosity, maxwell_modulus, maxwell_viscosity : float
        E1 [kPa], η1 [kPa·s], E2 [kPa], η2 [kPa·s], as in :func:`burgers_creep`.

    Returns
    -------
    BurgersStrain
        The strain at the end of each step, as the stress's kind. [-]

    Notes
    -----
    With ``T_k`` the time at the end of step k, ``ε1_k = exp(−T_k/τ) (ε1_0 +
    Σ_(j≤k) u_j exp(T_j/τ))`` where ``u_j = (σ_j/E1)(1 − exp(−Δt_j/τ))``. The series is
    cut into blocks of at most 300 τ so the exponentials stay finite. A NaN stress makes
    the memory NaN from there on: split the series at bad samples before calling.

    Examples
    --------
    A minute of 1 s samples at a constant 538 kPa ends where :func:`burgers_creep` of a
    minute does, and the minute after unloading where :func:`burgers_recovery` does:

    >>> strain = burgers_strain(np.r_[np.full(60, 538.0), np.zeros(60)])
    >>> print(f"{strain.total[59]:.6f} {strain.delayed[-1]:.6f} {strain.permanent[-1]:.6f}")
    0.131408 0.013141 0.004035
    """
    sigma = np.asarray(stress, dtype=float)
    steps = np.broadcast_to(np.asarray(time_step, dtype=float), sigma.shape)
    tau = kelvin_viscosity / kelvin_modulus
    ends = np.cumsum(steps)
    forcing = sigma / kelvin_modulus * -np.expm1(-steps / tau)
    delayed = np.empty_like(sigma)
    carry, origin, start = float(initial_delayed), 0.0, 0
    while start < sigma.size:
        stop = start + int(np.searchsorted(ends[start:], origin + _BLOCK_RETARDATIONS * tau))
        stop = max(stop, start + 1)
        scaled = (ends[start:stop] - origin) / tau
        delayed[start:stop] = np.exp(-scaled) * (
            carry + np.cumsum(forcing[start:stop] * np.exp(scaled))
        )
        carry, origin, start = delayed[stop - 1], ends[stop - 1], stop
    permanent = initial_permanent + np.cumsum(sigma * steps) / maxwell_viscosity
    return BurgersStrain(
        elastic=like(sigma / maxwell_modulus, stress),
        delayed=like(delayed, stress),
        permanent=like(permanent, stress),
    )


def burgers_strain_runs(
    stress,
    time_step,
    starts,
    initial_delayed=0.0,
    initial_permanent=0.0,
    kelvin_modulus=KELVIN_MODULUS,
    kelvin_viscosity=KELVIN_VISCOSITY,
    maxwell_modulus=MAXWELL_MODULUS,
    maxwell_viscosity=MAXWELL_VISCOSITY,
):
    """:func:`burgers_strain` of many runs of samples at once, each run on its own (thesis
    §6.3): a standing tire's stops, each from its own initial strains.

    Each run's strains are those :func:`burgers_strain` gives for it alone, to the last
    bit: the runs are laid side by side as the rows of blocks (runs within a factor of
    two in length together, zeros after their ends) and summed along the rows, which adds
    each run's samples one after another as a one-dimensional sum does. A run longer
    than one of :func:`burgers_strain`'s blocks (300 τ) is computed by it on its own.

    Parameters
    ----------
    stress, time_step : ndarray
        Stress held over each step [kPa] and each step's length [s], one value per
        sample, the runs one after another.
    starts : ndarray of int
        Where each run begins (ascending, the first 0).
    initial_delayed, initial_permanent : float or ndarray
        Each run's strains before its first sample (one value for all, or one a run). [-]
    kelvin_modulus, kelvin_viscosity, maxwell_modulus, maxwell_viscosity : float
        E1 [kPa], η1 [kPa·s], E2 [kPa], η2 [kPa·s], as in :func:`burgers_creep`.

    Returns
    -------
    BurgersStrain
        Arrays over the samples. [-]

    Examples
    --------
    Two stops of a minute at 538 kPa, the second starting from strains already there;
    each is :func:`burgers_strain` of it alone:

    >>> sigma, steps = np.full(120, 538.0), np.ones(120)
    >>> runs = burgers_strain_runs(sigma, steps, [0, 60], [0.0, 0.01], [0.0, 0.002])
    >>> alone = burgers_strain(sigma[60:], steps[60:], 0.01, 0.002)
    >>> bool((runs.delayed[60:] == alone.delayed).all())
    True
    """
    sigma = np.asarray(stress, dtype=float)
    steps = np.asarray(time_step, dtype=float)
    starts = np.asarray(starts, dtype=np.int64)
    k = len(starts)
    delayed, permanent = np.empty_like(sigma), np.empty_like(sigma)
    if not k:
        return BurgersStrain(sigma / maxwell_modulus, delayed, permanent)
    sizes = np.diff(np.r_[starts, sigma.size])
    first_d = np.broadcast_to(np.asarray(initial_delayed, dtype=float), (k,))
    first_p = np.broadcast_to(np.asarray(initial_permanent, dtype=float), (k,))
    tau = kelvin_viscosity / kelvin_modulus
    run = np.repeat(np.arange(k), sizes)
    place = np.arange(sigma.size) - starts[run]
    # Each run's time at the end of each step, summed as burgers_strain sums it.
    ends = _run_cumsum(steps, run, place, sizes)
    forcing = sigma / kelvin_modulus * -np.expm1(-steps / tau)
    scaled = (ends - 0.0) / tau
    sums = _run_cumsum(forcing * np.exp(scaled), run, place, sizes)
    delayed[:] = np.exp(-scaled) * (first_d[run] + sums)
    flow = _run_cumsum(sigma * steps, run, place, sizes)
    permanent[:] = first_p[run] + flow / maxwell_viscosity
    # One block of burgers_strain holds a run whose every step ends before 300 τ; a stop
    # of hours goes through its blocks.
    longer = ends[starts + sizes - 1] >= _BLOCK_RETARDATIONS * tau
    for i in np.flatnonzero(longer):
        part = slice(starts[i], starts[i] + sizes[i])
        alone = burgers_strain(
            sigma[part],
            steps[part],
            first_d[i],
            first_p[i],
            kelvin_modulus,
            kelvin_viscosity,
            maxwell_modulus,
            maxwell_viscosity,
        )
        delayed[part], permanent[part] = alone.delayed, alone.permanent
    return BurgersStrain(sigma / maxwell_modulus, delayed, permanent)


def _run_cumsum(values, run, place, sizes) -> np.ndarray:
    """The cumulative sum of each run of ``values`` on its own (``run`` and ``place``
    each value's run and place in it; ``sizes`` the runs'), each the same to the last bit
    as ``np.cumsum`` of that run alone: runs within a factor of two in length share a
    block, one a row, zeros after each run's end, summed along the rows."""
    out = np.empty(len(values))
    scale = np.log2(np.maximum(sizes, 1)).astype(np.int64)
    for size in np.unique(scale):
        rows = np.flatnonzero(scale == size)
        row_of = np.full(len(sizes), -1)
        row_of[rows] = np.arange(len(rows))
        mine = np.flatnonzero(row_of[run] >= 0)
        block = np.zeros((len(rows), int(sizes[rows].max())))
        at = (row_of[run[mine]], place[mine])
        block[at] = values[mine]
        np.cumsum(block, axis=1, out=block)
        out[mine] = block[at]
    return out
