"""One truck fitted from its own logs (``haulcli fit-truck``, docs/payload.md).

1. **Tare per strut**: each log is analyzed as ``analyze`` does (nothing written) and its
   learned levels give the pressure of every strut while the empty truck stands
   (:mod:`~haulcli.pipeline.cycles.levels`); the logs' tares are averaged per strut.
2. **Area per axle**: the model's published empty weight and empty axle split, less
   the unsprung-mass estimates (:mod:`~haulcli.profiles.spec`), give each axle's sprung
   empty weight; over the mean tare pressure of the axle's two struts that is the
   effective cylinder area. No reference weight is needed.
3. **Refined per axle** where the logs carry an on-board payload channel or weighbridge
   tickets are given: the truck refitted with those areas is analyzed again, its whole
   loads' strut payloads fitted to the reference (:func:`~haulcli.pipeline.payload_fit.
   fit_factor`); where a factor per axle is warranted each axle's areas are multiplied
   by its own factor, else both by the one factor (the payload is linear in the areas).

Every fitted value is reported with its standard error and what it rests on. The fit is
refused with the reason where the logs cannot tell: no profile weights, no log with a
standing empty truck.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from haulcli.errors import UsageError
from haulcli.profiles import POSITIONS, Truck
from haulcli.profiles import spec as specs

#: Relative uncertainty of the unsprung-mass estimates (a wheel's, an axle's). [-]
UNSPRUNG_UNCERTAINTY = 0.3
#: The axles and their struts.
AXLES = {"front": ("LF", "RF"), "rear": ("LR", "RR")}


@dataclass
class FittedValue:
    """One fitted value, its standard error and what it rests on."""

    name: str
    value: float
    standard_error: float
    unit: str
    basis: str

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def line(self) -> str:
        return (
            f"{self.name} = {self.value:.6g} ± {self.standard_error:.2g} {self.unit}: {self.basis}"
        )


@dataclass
class TruckFit:
    """A truck fitted from its logs: the profile, each fitted value, the logs used and
    those that could not give a tare (with the reason), and the refinement (None where
    the logs carry no reference)."""

    truck: Truck
    values: list[FittedValue]
    logs: list[str]
    skipped: list[dict]
    refinement: dict | None

    def comment(self) -> str:
        """The lines at the top of the written profile."""
        lines = [
            f"Written by haulcli fit-truck from {len(self.logs)} log(s) of a "
            f"{self.truck.make_model} (the base profile's published weights in [spec]).",
            *(v.line() for v in self.values),
        ]
        if self.refinement is None:
            lines.append(
                "Not refined: no on-board payload channel or weighbridge tickets; the areas "
                "rest on the unsprung-mass estimates (docs/payload.md)."
            )
        else:
            lines.append(f"Refined: {self.refinement['how']}.")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {
            "truck": self.truck.name,
            "model": self.truck.make_model,
            "logs": self.logs,
            "skipped": self.skipped,
            "values": [v.as_dict() for v in self.values],
            "refinement": self.refinement,
        }


def _tare(path: str, truck: Truck, options, read, progress) -> tuple[np.ndarray, float] | str:
    """A log's standing-empty pressure per strut and its fluctuation at rest [kPa]; or,
    where it shows none, the reason."""
    from haulcli.calibrate.payload import analyzed_uncalibrated

    result = analyzed_uncalibrated(path, truck, options, read, progress)
    analysis = result.analysis
    levels = analysis.cycles.levels
    if levels is None or levels.source != "log":
        return "it does not show an empty and a loaded truck (one load level only)"
    tare = np.asarray(levels.standing_empty_kpa, dtype=float)
    if not np.isfinite(tare).all():
        return "the empty truck never stands in it"
    return tare, float(levels.quiet_kpa)


def fit_truck(
    paths: list[str],
    base: Truck,
    options,
    read,
    tickets=None,
    tickets_name: str | None = None,
    name: str | None = None,
    on_log=None,
    progress=None,
) -> TruckFit:
    """Fit ``base``'s struts to a truck's logs (see the module's description).

    Raises
    ------
    UsageError
        The profile has no published weights; no log has a standing empty truck.
    HaulError
        A log cannot be read or its data stop the analysis.
    """
    from haulcli.calibrate.payload import fit_payload, log_cycles

    spec = base.spec
    if spec is None:
        raise UsageError(
            f"truck {base.name}: no published weights ([spec]: empty weight and axle split) "
            "to fit the areas from; start from a built-in model (haulcli profiles)",
            field="truck",
        )
    tares, quiet, used, skipped = _standing_empty(paths, base, options, read, on_log, progress)
    tare, tare_se, values = _tare_of(tares, quiet)
    area = _areas_of(spec, tare, tare_se, values)
    fitted = _with_areas(base, area, tare, name)
    refinement: dict[str, Any] | None = None
    cycles = [log_cycles(p, fitted, options, read, None, progress) for p in used]
    if tickets is not None or all(c.has_onboard for c in cycles):
        try:
            calibration = fit_payload(cycles, fitted, tickets, tickets_name, fitted.name)
        except UsageError as exc:
            refinement = {"how": f"not refined: {exc}", "factor": None}
        else:
            area, refinement = _refined(calibration, area, values)
            fitted = _with_areas(base, area, tare, name)
    return TruckFit(fitted, values, used, skipped, refinement)


def _standing_empty(paths, base: Truck, options, read, on_log, progress):
    """Each log's standing-empty pressures and fluctuation at rest, the logs that show
    them and those skipped (with the reason); UsageError where no log shows them."""
    tares, quiet, used, skipped = [], [], [], []
    for path in paths:
        if on_log is not None:
            on_log(path)
        got = _tare(path, base, options, read, progress)
        if isinstance(got, str):
            skipped.append({"log": path, "reason": got})
            continue
        tares.append(got[0])
        quiet.append(got[1])
        used.append(path)
    if not tares:
        reasons = "; ".join(f"{Path(s['log']).name}: {s['reason']}" for s in skipped)
        raise UsageError(
            "no log shows the empty truck standing, so its tare cannot be told"
            + (f" ({reasons})" if reasons else "")
        )
    return tares, quiet, used, skipped


def _tare_of(tares: list, quiet: list) -> tuple[np.ndarray, np.ndarray, list[FittedValue]]:
    """The tare pressure per strut over the logs, its standard error (the logs' spread
    and the fluctuation at rest) [kPa], and the fitted values that tell them."""
    tare = np.mean(tares, axis=0)
    n = len(tares)
    spread = np.std(tares, axis=0, ddof=1) if n > 1 else np.zeros(4)
    rest = np.nanmean(quiet) if np.isfinite(quiet).any() else 0.0
    tare_se = np.sqrt(spread**2 + rest**2) / math.sqrt(n)
    values = [
        FittedValue(
            f"tare {p}",
            float(tare[i]),
            float(tare_se[i]),
            "kPa",
            f"the empty truck standing, {n} log{'' if n == 1 else 's'}",
        )
        for i, p in enumerate(POSITIONS)
    ]
    return tare, tare_se, values


def _areas_of(spec, tare: np.ndarray, tare_se: np.ndarray, values: list) -> dict:
    """Each axle's cylinder area [m²]: the published empty strut load over the tare;
    its fitted value (with the tare's and the unsprung estimate's error) added to
    ``values``."""
    empty = specs.strut_loads_kn(spec, spec.empty_weight_t, spec.empty_front_share)
    unsprung = specs.unsprung_t(spec)
    unsprung_kn = {
        "front": unsprung["front_wheel"] * specs.G,
        "rear": unsprung["rear_axle"] * specs.G / 2,
    }
    area = {}
    for axle, names in AXLES.items():
        idx = [POSITIONS.index(p) for p in names]
        pressure = float(tare[idx].mean())
        rel_p = float(np.sqrt((tare_se[idx] ** 2).sum()) / 2 / pressure)
        rel_u = UNSPRUNG_UNCERTAINTY * unsprung_kn[axle] / empty[axle]
        area[axle] = empty[axle] / pressure
        values.append(
            FittedValue(
                f"area {axle}",
                area[axle],
                area[axle] * math.hypot(rel_p, rel_u),
                "m²",
                f"tare over the published empty weight {spec.empty_weight_t:g} t and split "
                f"{spec.empty_front_share:g} less the unsprung estimate "
                f"({unsprung_kn[axle] / specs.G:.1f} t a strut, ±{UNSPRUNG_UNCERTAINTY:.0%})",
            )
        )
    return area


def _refined(calibration, area: dict, values: list) -> tuple[dict, dict[str, Any]]:
    """The areas refined by a payload calibration's factors (one per axle where
    warranted, else one), their fitted values added to ``values``, and how."""
    fit = calibration.fit
    per_axle = fit.per_axle
    if per_axle is not None and per_axle.warranted:
        factors = {"front": per_axle.front_factor, "rear": per_axle.rear_factor}
        errors = {
            "front": per_axle.front_standard_error,
            "rear": per_axle.rear_standard_error,
        }
        how = f"a factor per axle against {calibration.against}, {fit.used} loads"
    else:
        factors = {"front": fit.factor, "rear": fit.factor}
        errors = {"front": fit.standard_error, "rear": fit.standard_error}
        why = per_axle.verdict if per_axle is not None else fit.per_axle_note
        how = f"one factor against {calibration.against}, {fit.used} loads ({why})"
    area = {k: area[k] * factors[k] for k in area}
    for k in AXLES:
        values.append(
            FittedValue(
                f"refined area {k}",
                area[k],
                area[k] * errors[k] / factors[k],
                "m²",
                f"× {factors[k]:.4f} ({how})",
            )
        )
    refinement = {
        "how": how,
        "factor": fit.factor,
        "front_factor": factors["front"],
        "rear_factor": factors["rear"],
        "per_axle": per_axle.as_dict() if per_axle is not None else None,
        "loads": fit.used,
    }
    return area, refinement


def _with_areas(base: Truck, area: dict, tare: np.ndarray, name: str | None) -> Truck:
    """``base`` with each axle's ``area`` and each strut's ``tare`` as its empty and
    reference pressure; the placement judged against the ideal (the areas known)."""
    struts = {}
    for i, p in enumerate(POSITIONS):
        axle = "front" if p in AXLES["front"] else "rear"
        struts[p] = dataclasses.replace(
            base.strut(p),
            cylinder_area_m2=float(area[axle]),
            empty_pressure_kpa=float(tare[i]),
            reference_pressure_kpa=float(tare[i]),
        )
    return dataclasses.replace(
        base,
        name=name or f"{base.name}-fitted",
        description=f"{base.make_model} fitted to its own logs (haulcli fit-truck)",
        struts=struts,
        payload_calibration=1.0,
        placement_against="profile",
        source="",
    )
