"""Suspension strut: an isentropic nitrogen-over-oil gas spring (thesis Chapters 3, 5, 8).

All functions are vectorised: floats, ndarrays and pandas Series go in and the same kind
comes out. NaN gives NaN; a pressure at or below zero gives NaN stroke (it is a data
fault, flagged by the readers, never a number).

References
----------
.. [1] S. Sundararajan, "A rheological model for composite truck ground behavior",
   MSc thesis, University of Alberta, 2014.
"""

from __future__ import annotations

import numpy as np

from haulcli.models._arrays import nan_where

#: Isentropic exponent of nitrogen. [-]
GAMMA_NITROGEN = 1.39
#: Industry rule for safe operation: less stroke than this is bottoming out. [m]
BOTTOMING_THRESHOLD = 0.025
#: Standard gravity. [m/s²]
G = 9.81


def strut_force(pressure, cylinder_area):
    """Force the strut carries.

    Parameters
    ----------
    pressure : float, ndarray or Series
        Strut gas pressure. [kPa]
    cylinder_area : float
        Cylinder (piston) area. [m²]

    Returns
    -------
    Strut force. [kN]

    Notes
    -----
    ``F_s = P_s · A_c``, thesis [3.1]. kPa × m² = kN.
    """
    return pressure * cylinder_area


def available_stroke(pressure, reference_pressure, reference_stroke, gamma=GAMMA_NITROGEN):
    """Stroke left before the strut is fully compressed.

    Parameters
    ----------
    pressure : float, ndarray or Series
        Strut gas pressure. [kPa]
    reference_pressure : float
        Pressure of the reference gas state (the thesis's "unloaded" state). [kPa]
    reference_stroke : float
        Available stroke at the reference pressure. [m]
    gamma : float, default 1.39
        Isentropic exponent of the gas. [-]

    Returns
    -------
    Available stroke ``S_a``; NaN where the pressure is not positive. [m]

    Notes
    -----
    Isentropic compression ``P V^γ = const`` with a constant cylinder area, thesis
    [3.3] and [5.9]: ``S_a = S_u (P_u / P_s)^(1/γ)``. Below the reference pressure the
    strut extends past the reference and ``S_a > S_u``.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        stroke = reference_stroke * np.power(reference_pressure / pressure, 1.0 / gamma)
    return nan_where(stroke, ~(np.asarray(pressure) > 0))


def strut_travel(stroke, reference_stroke):
    """Strut travel from the reference state ("suspension deformation"), thesis Table 8.1.

    Parameters
    ----------
    stroke : float, ndarray or Series
        Available stroke. [m]
    reference_stroke : float
        Available stroke at the reference pressure. [m]

    Returns
    -------
    ``x_s = S_u − S_a``. [m]
    """
    return reference_stroke - stroke


def suspension_strain(stroke, reference_stroke):
    """Suspension strain, the fraction of the reference stroke used.

    Parameters
    ----------
    stroke : float, ndarray or Series
        Available stroke. [m]
    reference_stroke : float
        Available stroke at the reference pressure. [m]

    Returns
    -------
    ``ε_s = 1 − S_a / S_u``; negative where the strut extends past the reference. [-]

    Notes
    -----
    Thesis [5.10]. The thesis prints the left side as ``S_a/S_u``; strain is one minus it
    (0.834 at ``S_a = 0.025 m`` with ``S_u = 0.152 m``, thesis §5.4.1).
    """
    return 1.0 - stroke / reference_stroke


def bottoming_out(stroke, threshold=BOTTOMING_THRESHOLD):
    """True where the strut has less stroke left than the safe threshold (§5.4.1).

    Parameters
    ----------
    stroke : float, ndarray or Series
        Available stroke. [m]
    threshold : float, default 0.025
        Smallest safe stroke. [m]

    Returns
    -------
    bool (or bool array / Series); False where the stroke is NaN.
    """
    return stroke < threshold


def topping_out(stroke, full_extension_stroke):
    """True where the stroke exceeds the strut's full extension (a physical limit).

    Parameters
    ----------
    stroke : float, ndarray or Series
        Available stroke. [m]
    full_extension_stroke : float or None
        Stroke at full extension; None (not in the profile) gives all False. [m]
    """
    limit = np.inf if full_extension_stroke is None else full_extension_stroke
    return stroke > limit


def secant_stiffness(force, travel):
    """Secant spring stiffness of the strut, force over travel from the reference.

    Parameters
    ----------
    force : float, ndarray or Series
        Strut force. [kN]
    travel : float, ndarray or Series
        Strut travel ``S_u − S_a``. [m]

    Returns
    -------
    ``k_s = F_s / x_s``; NaN where ``x_s ≤ 0`` (at or above the reference stroke). [kN/m]

    Notes
    -----
    Thesis Table 7.1: k1 = 16.86 MN/m at 2080 kN for the CAT 797B rear strut.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        stiffness = force / travel
    return nan_where(stiffness, ~(np.asarray(travel) > 0))


def tangent_stiffness(pressure, cylinder_area, stroke, gamma=GAMMA_NITROGEN):
    """Tangent (small-motion) rate of the gas spring, ``dF/dx`` at this state.

    Parameters
    ----------
    pressure : float, ndarray or Series
        Strut gas pressure. [kPa]
    cylinder_area : float
        Cylinder area. [m²]
    stroke : float, ndarray or Series
        Available stroke. [m]
    gamma : float, default 1.39
        Isentropic exponent. [-]

    Returns
    -------
    ``k_tan = γ P_s A_c / S_a``. [kN/m]

    Notes
    -----
    Differentiating ``P S^γ = const``: ``dP/dS = −γ P / S``, so ``dF/dx = γ P A_c / S_a``.
    Not in the thesis (which uses the secant stiffness); offered as the physical rate.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return gamma * pressure * cylinder_area / stroke


def sprung_mass(force):
    """Mass that loads the strut with this force at rest, Table 7.1.

    Parameters
    ----------
    force : float, ndarray or Series
        Strut force. [kN]

    Returns
    -------
    ``m_s = 1000 F_s / g``. [kg]
    """
    return 1000.0 * force / G


def natural_frequency(stiffness, mass):
    """Undamped natural frequency of the sprung mass on the strut, thesis [5.20].

    Parameters
    ----------
    stiffness : float, ndarray or Series
        Spring stiffness. [kN/m]
    mass : float, ndarray or Series
        Sprung mass. [kg]

    Returns
    -------
    ``ω_0 = sqrt(1000 k / m)``. [rad/s]
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(1000.0 * stiffness / mass)


def damping_ratio(natural_frequency, frequency=1.0):
    """Damping ratio that makes the damped frequency equal ``frequency``, [5.21]–[5.22].

    Parameters
    ----------
    natural_frequency : float, ndarray or Series
        Undamped natural frequency ``ω_0``. [rad/s]
    frequency : float, default 1.0
        Damped vibration frequency. The thesis assumes one vibration a second. [Hz]

    Returns
    -------
    ``ζ = sqrt(1 − (2π f / ω_0)²)``; NaN where ``ω_0 ≤ 2π f`` (undefined). [-]

    Notes
    -----
    From ``ω_d = ω_0 sqrt(1 − ζ²)`` with ``ω_d = 2π f``. The 1 Hz damped frequency is
    the thesis's assumption, not a measurement (see docs/model.md).
    """
    omega_d = 2.0 * np.pi * frequency
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.sqrt(1.0 - (omega_d / natural_frequency) ** 2)
    return nan_where(ratio, ~(np.asarray(natural_frequency) > omega_d))


def damping_coefficient(damping_ratio, mass, stiffness):
    """Viscous damping coefficient of the strut, thesis [5.24].

    Parameters
    ----------
    damping_ratio : float, ndarray or Series
        Damping ratio ζ. [-]
    mass : float, ndarray or Series
        Sprung mass. [kg]
    stiffness : float, ndarray or Series
        Spring stiffness. [kN/m]

    Returns
    -------
    ``c = 2 ζ sqrt(m · 1000 k) / 1000``. [kN·s/m]
    """
    with np.errstate(invalid="ignore"):
        return 2.0 * damping_ratio * np.sqrt(mass * 1000.0 * stiffness) / 1000.0


def strain_response(final_strain, stiffness, damping, time):
    """Kelvin–Voigt strain response of the strut to a load step, thesis [8.4].

    Parameters
    ----------
    final_strain : float, ndarray or Series
        Strain the step settles to, ``ε_s,∞``. [-]
    stiffness : float
        Spring stiffness ``k_s``. [kN/m]
    damping : float
        Damping coefficient ``c``. [kN·s/m]
    time : float, ndarray or Series
        Time since the step. [s]

    Returns
    -------
    ``ε_s(t) = ε_s,∞ (1 − exp(−k_s t / c))``. [-]
    """
    return final_strain * (1.0 - np.exp(-stiffness * time / damping))
