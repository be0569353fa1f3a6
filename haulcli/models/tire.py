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

from haulcli.models.suspension import GAMMA_NITROGEN

#: Sharma's footprint factor: rigid-ground footprint area over deflection × diameter. [-]
FOOTPRINT_FACTOR = 1.35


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

    Examples
    --------
    The CAT 797B's 55/80R63 tire (3.84 m, 1.397 m wide, 600 kPa; thesis §3.6.2) and
    Sharma's 0.368 m laboratory tire at 138 kPa (thesis Table 3.1; its width is not
    printed, 0.13 m reproduces the table's model column):

    >>> print(f"{radial_stiffness(600.0, 1.397, 3.84):.1f}")
    3757.4
    >>> print(f"{radial_stiffness(138.0, 0.13, 0.368):.1f}")
    114.0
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

    Examples
    --------
    The CAT 797B rear strut at 1 g carries 2080 kN on two tires (thesis Table 7.1), the
    tire's rated load:

    >>> tire_force(2080.0, 2)
    1040.0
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

    Examples
    --------
    Thesis Table 3.1, Sharma's 0.368 m tire at 138 kPa and 2.0 kN: the thesis's model
    gives 0.018 m (measured 0.019 m):

    >>> print(f"{deflection(2.0, radial_stiffness(138.0, 0.13, 0.368)):.4f}")
    0.0175

    Thesis Table 3.2, Bolster's 2.85 m tire at 552 kPa and 500 kN: the thesis's model
    gives 0.230 m (measured 0.221 m); with the printed 0.762 m width this model runs
    1.8 % below it:

    >>> print(f"{deflection(500.0, radial_stiffness(552.0, 0.762, 2.85)):.4f}")
    0.2259

    Thesis Table 3.3, the CAT 797B rear tire at 1 g (1040 kN): the thesis's model gives
    0.277 m (field 0.270 m):

    >>> print(f"{deflection(1040.0, radial_stiffness(600.0, 1.397, 3.84)):.4f}")
    0.2768
    """
    return tire_force / radial_stiffness


def deflection_from_stroke(
    stroke,
    reference_stroke,
    reference_pressure,
    cylinder_area,
    tires_per_strut,
    radial_stiffness,
    gamma=GAMMA_NITROGEN,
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

    Examples
    --------
    The CAT 797B rear strut at 1 g (2080 kN, thesis Table 7.1) has 0.029 m of stroke
    left; its two tires deflect the 0.277 m of thesis Table 3.3:

    >>> from haulcli.models.suspension import available_stroke
    >>> stroke = available_stroke(2080.0 / 0.1029, 2020.0, 0.152)
    >>> k_r = radial_stiffness(600.0, 1.397, 3.84)
    >>> print(f"{deflection_from_stroke(stroke, 0.152, 2020.0, 0.1029, 2, k_r):.4f}")
    0.2768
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

    Examples
    --------
    Thesis Table 3.3, the CAT 797B rear tire at 1 g: the thesis gives 1.44 m² (field
    1.30 m²), computed from its rounded 0.277 m deflection; the unrounded 0.2768 m
    gives 1.435 m²:

    >>> print(f"{footprint_area(0.277, 3.84):.3f}")
    1.436
    >>> d_1g = deflection(1040.0, radial_stiffness(600.0, 1.397, 3.84))
    >>> print(f"{footprint_area(d_1g, 3.84):.3f}")
    1.435

    Thesis Table 3.1, Sharma's 0.368 m tire at 138 kPa and 2.0 kN: 0.009 m² in the
    thesis's model (measured 0.012 m²):

    >>> print(f"{footprint_area(0.01754, 0.368):.4f}")
    0.0087
    """
    return FOOTPRINT_FACTOR * deflection * diameter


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

    Examples
    --------
    The CAT 797B rear tire at 1 g deflects 0.2768 m (thesis Table 3.3): a strain of
    7 %, as the thesis reports:

    >>> print(f"{tire_strain(0.2768, 3.84):.4f}")
    0.0721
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

    Examples
    --------
    The CAT 797B's 55/80R63 is rated 1040 kN at 1 g (thesis §3.6.2); a rear strut at
    2600 kN puts 1300 kN on each of its two tires:

    >>> g_level(tire_force(2600.0, 2), 1040.0)
    1.25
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

    Examples
    --------
    The CAT 797B's 55/80R63 tire at its 1040 kN rated load (thesis §3.6.2):

    >>> print(f"{equivalent_modulus(1040.0, 3.84, radial_stiffness(600.0, 1.397, 3.84)):.0f}")
    10056
    """
    deflection_1g = deflection(rated_load, radial_stiffness)
    return rated_load * diameter / (deflection_1g * footprint_area(deflection_1g, diameter))
