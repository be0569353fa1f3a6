"""Tire on rigid ground: stiffness, deflection, footprint and strain (thesis Chapters 3–5).

Vectorised: floats, ndarrays and pandas Series go in and the same kind comes out.

References
----------
.. [1] S. Sundararajan, "A rheological model for composite truck ground behavior",
   MSc thesis, University of Alberta, 2014.
.. [2] T. B. Rhyne, "Development of a vertical stiffness relationship for belted
   radial tires", Tire Science and Technology 33(3), 2005.
.. [3] A. Sharma, "Tire–oil sand interaction", MSc thesis, University of Alberta, 2009.
"""

from __future__ import annotations

import numpy as np


def radial_stiffness(inflation_pressure, section_width, diameter):
    """Radial (vertical) tire stiffness from Rhyne's regression, thesis [3.4].

    Parameters
    ----------
    inflation_pressure : float, ndarray or Series
        Cold inflation pressure ``p_i``. [kPa]
    section_width : float
        Tire section width ``w_t``. [m]
    diameter : float
        Overall tire diameter ``φ_t``. [m]

    Returns
    -------
    ``k_r = 2.68 p_i sqrt(w_t φ_t) + 33.1``. [kN/m]
    """
    return 2.68 * inflation_pressure * np.sqrt(section_width * diameter) + 33.1


def tire_force(strut_force, tires_per_strut):
    """Force on one tire of a strut's position, thesis [3.2].

    Parameters
    ----------
    strut_force : float, ndarray or Series
        Strut force. [kN]
    tires_per_strut : int
        1 for a front strut, 2 for a rear strut on duals.

    Returns
    -------
    ``F_t = F_s / n_tires``. [kN]
    """
    return strut_force / tires_per_strut


def deflection(tire_force, radial_stiffness):
    """Tire deflection on rigid ground, thesis [3.6]–[3.7].

    Parameters
    ----------
    tire_force : float, ndarray or Series
        Force on the tire. [kN]
    radial_stiffness : float
        Radial tire stiffness ``k_r``. [kN/m]

    Returns
    -------
    ``δ_tr = F_t / k_r``. [m]
    """
    return tire_force / radial_stiffness


def deflection_from_stroke(
    stroke,
    reference_stroke,
    reference_pressure,
    cylinder_area,
    tires_per_strut,
    radial_stiffness,
    gamma=1.39,
):
    """Tire deflection written in terms of the strut's available stroke, thesis [3.8]–[3.9].

    Parameters
    ----------
    stroke : float, ndarray or Series
        Available stroke ``S_a``. [m]
    reference_stroke : float
        Stroke ``S_u`` at the reference pressure. [m]
    reference_pressure : float
        Reference pressure ``P_u``. [kPa]
    cylinder_area : float
        Cylinder area ``A_c``. [m²]
    tires_per_strut : int
        Tires carried by the strut.
    radial_stiffness : float
        Radial tire stiffness ``k_r``. [kN/m]
    gamma : float, default 1.39
        Isentropic exponent. [-]

    Returns
    -------
    ``δ_tr = P_u A_c / (n_tires (S_a/S_u)^γ k_r)``. [m]

    Notes
    -----
    The same number as :func:`deflection` of the strut's force: it links the two
    measurements (strut stroke and tire deflection) through the load path [3.1].
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.power(stroke / reference_stroke, gamma)
        return reference_pressure * cylinder_area / (tires_per_strut * ratio * radial_stiffness)


def footprint_area(deflection, diameter):
    """Tire footprint (contact) area on rigid ground, Sharma's relation, thesis [3.10].

    Parameters
    ----------
    deflection : float, ndarray or Series
        Tire deflection ``δ_tr``. [m]
    diameter : float
        Overall tire diameter ``φ_t``. [m]

    Returns
    -------
    ``A_tr = 1.35 δ_tr φ_t``. [m²]
    """
    return 1.35 * deflection * diameter


def tire_strain(deflection, diameter):
    """Tire strain, deflection over diameter, thesis [5.17]–[5.19].

    Parameters
    ----------
    deflection : float, ndarray or Series
        Tire deflection. [m]
    diameter : float
        Overall tire diameter. [m]

    Returns
    -------
    ``ε_t = δ_tr / φ_t``. [-]
    """
    return deflection / diameter


def g_level(tire_force, rated_load):
    """Tire load in multiples of the rated (1 g) load, thesis §5.4.

    Parameters
    ----------
    tire_force : float, ndarray or Series
        Force on the tire. [kN]
    rated_load : float
        Tire load at 1 g. [kN]

    Returns
    -------
    ``F_t / F_1g``. [-]
    """
    return tire_force / rated_load


def equivalent_modulus(rated_load, diameter, radial_stiffness):
    """Equivalent Young's modulus of the tire at its rated load, thesis [4.2]–[4.4].

    Parameters
    ----------
    rated_load : float
        Tire load at 1 g, ``F_1g``. [kN]
    diameter : float
        Overall tire diameter ``φ_t``. [m]
    radial_stiffness : float
        Radial tire stiffness ``k_r``. [kN/m]

    Returns
    -------
    ``E_t = F_1g φ_t / (δ_tr,1g A_tr,1g)`` with the rigid-ground deflection and
    footprint at the rated load. [kPa]

    Notes
    -----
    The tire is taken as a column of height ``φ_t`` and section ``A_tr,1g`` compressed by
    ``δ_tr,1g`` under ``F_1g``. For the CAT 797B's 55/80R63 tire this is about 10 MPa.
    """
    deflection_1g = deflection(rated_load, radial_stiffness)
    return rated_load * diameter / (deflection_1g * footprint_area(deflection_1g, diameter))
