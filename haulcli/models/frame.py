"""The truck's frame under its four struts: the load balance of the strut forces (the
shares front and left, the rack, pitch and bias) and the frame's load series fatigue is
counted on. Used by the haul cycles (:mod:`haulcli.pipeline.cycles.measure`) and by the
fatigue count (:func:`haulcli.models.fatigue.load_series`).
"""

from __future__ import annotations

import numpy as np


def balance(forces) -> dict:
    """Load balance of strut forces LF, RF, LR, RR (arrays of the last axis 4).

    Parameters
    ----------
    forces : ndarray
        Strut forces, last axis LF, RF, LR, RR. [kN]

    Returns
    -------
    dict
        ``front_share`` and ``left_share`` of the total [-]; ``rack_kn`` (LF+RR)−(RF+LR),
        ``pitch_kn`` (LF+RF)−(LR+RR), ``bias_kn`` (LF+LR)−(RF+RR). [kN]
    """
    lf, rf, lr, rr = np.moveaxis(np.asarray(forces, dtype=float), -1, 0)
    total = lf + rf + lr + rr
    with np.errstate(invalid="ignore", divide="ignore"):
        return {
            "front_share": (lf + rf) / total,
            "left_share": (lf + lr) / total,
            **imbalance(lf, rf, lr, rr),
        }


def imbalance(lf, rf, lr, rr) -> dict:
    """``rack_kn``, ``pitch_kn`` and ``bias_kn`` of :func:`balance`."""
    return {
        "rack_kn": (lf + rr) - (rf + lr),
        "pitch_kn": (lf + rf) - (lr + rr),
        "bias_kn": (lf + lr) - (rf + rr),
    }


def frame_loads(forces) -> dict:
    """The frame's rack and pitch from the four strut forces, as load series.

    They are the load balance's (:func:`balance`, the haul cycles' ``rack_kn`` and
    ``pitch_kn``): rack ``(LF + RR) − (RF + LR)`` twists the
    frame across its diagonals, pitch ``(LF + RF) − (LR + RR)`` bends it front to back.

    Parameters
    ----------
    forces : ndarray
        Strut forces, last axis LF, RF, LR, RR. [kN]

    Returns
    -------
    dict
        ``rack`` and ``pitch``. [kN]

    Examples
    --------
    >>> loads = frame_loads(np.array([[1000.0, 900.0, 2000.0, 2100.0]]))
    >>> float(loads["rack"][0]), float(loads["pitch"][0])
    (200.0, -2200.0)
    """
    each = balance(forces)
    return {"rack": each["rack_kn"], "pitch": each["pitch_kn"]}
