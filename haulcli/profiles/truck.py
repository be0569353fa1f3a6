"""Truck and tire profiles: TOML files in the package (or the user's) as frozen dataclasses.

A profile is refused with one line per bad field (missing, not a number, impossible),
never a traceback: :class:`haulcli.errors.HaulError` carries the lines.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import MISSING, dataclass, fields
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from haulcli.contract import POSITIONS
from haulcli.errors import HaulError
from haulcli.models import suspension, tire
from haulcli.models.fatigue import SNCurve
from haulcli.profiles import spec as specs
from haulcli.profiles.spec import Spec

_DATA = resources.files("haulcli.profiles") / "data"


@dataclass(frozen=True)
class Tire:
    """One tire model.

    Attributes
    ----------
    name : str
        Short name, as passed on the command line.
    description : str
        What it is and where its numbers come from.
    diameter_m : float
        Overall diameter ``φ_t``. [m]
    width_m : float
        Section width ``w_t``. [m]
    inflation_kpa : float
        Cold inflation pressure ``p_i``. [kPa]
    rated_load_kn : float or None
        Tire load at 1 g ``F_1g``; None for a laboratory tire without one. [kN]
    rated_tkph : float or None
        The tire's rated TKPH, mean tire load times mean speed it can work at without
        overheating; None: not checked. [t·km/h]
    """

    name: str
    diameter_m: float
    width_m: float
    inflation_kpa: float
    rated_load_kn: float | None = None
    rated_tkph: float | None = None
    description: str = ""

    @cached_property
    def radial_stiffness(self) -> float:
        """Rhyne radial stiffness at the profile's inflation, [3.4]. [kN/m]"""
        return float(tire.radial_stiffness(self.inflation_kpa, self.width_m, self.diameter_m))

    @cached_property
    def modulus(self) -> float:
        """Equivalent Young's modulus at the rated load, [4.2]–[4.4]; NaN without one. [kPa]"""
        if self.rated_load_kn is None:
            return math.nan
        return float(
            tire.equivalent_modulus(self.rated_load_kn, self.diameter_m, self.radial_stiffness)
        )


@dataclass(frozen=True)
class Strut:
    """The suspension strut at one position and what it carries.

    Attributes
    ----------
    position : str
        LF, RF, LR or RR.
    tires : int
        Tires carried: 1 front, 2 on rear duals.
    reference_pressure_kpa : float
        Reference gas pressure ``P_u`` (the thesis's "unloaded" state). [kPa]
    reference_stroke_m : float
        Available stroke at ``P_u``, ``S_u``. [m]
    cylinder_area_m2 : float
        Cylinder area ``A_c``. [m²]
    gamma : float
        Isentropic exponent of the gas. [-]
    force_1g_kn : float
        Strut force of the loaded truck at rest (1 g). [kN]
    unsprung_mass_kg : float
        Wheel(s), tire(s) and axle share below the strut, for the dynamics. [kg]
    full_extension_stroke_m : float or None
        Available stroke at full extension: the strut rests on its extension stop there,
        so no stroke is longer (:attr:`extension_pressure_kpa`). None: not limited. [m]
    empty_pressure_kpa : float or None
        Strut pressure of the empty truck at rest, the payload's last-resort empty
        reference; None: the reference pressure ``P_u``. [kPa]
    """

    position: str
    tires: int
    reference_pressure_kpa: float
    reference_stroke_m: float
    cylinder_area_m2: float
    gamma: float
    force_1g_kn: float
    unsprung_mass_kg: float
    full_extension_stroke_m: float | None = None
    empty_pressure_kpa: float | None = None

    @property
    def extension_pressure_kpa(self) -> float | None:
        """The pressure below which the strut rests on its extension stop: the gas law
        [3.3] at the full-extension stroke, ``P_u (S_u / S_ext)^γ``; None without a
        full-extension stroke. [kPa]"""
        if self.full_extension_stroke_m is None:
            return None
        ratio = self.reference_stroke_m / self.full_extension_stroke_m
        return float(self.reference_pressure_kpa * ratio**self.gamma)

    @property
    def empty_force_kn(self) -> float:
        """Strut force of the empty truck at rest, ``P_empty A_c``. [kN]"""
        pressure = self.empty_pressure_kpa or self.reference_pressure_kpa
        return float(suspension.strut_force(pressure, self.cylinder_area_m2))


@dataclass(frozen=True)
class Truck:
    """A truck: four struts, one tire model, and the thresholds used on it.

    Attributes
    ----------
    name : str
        Short name, as passed with ``--truck``.
    description : str
        What it is and where its numbers come from.
    tire : Tire
        The tire on every position.
    struts : dict
        Position name to :class:`Strut`, in the order LF, RF, LR, RR.
    bottoming_threshold_m : float
        Smallest safe available stroke ``S_min``. [m]
    damping_frequency_hz : float
        Damped frequency assumed for the damping ratio [5.21]. [Hz]
    target_payload_t : float
        Target payload of the 10/10/20 policy (the nominal payload). [t]
    payload_calibration : float
        Factor on the strut-derived payload, fitted against the scale. [-]
    ideal_front_share : float
        Ideal share of the loaded strut force on the front struts. [-]
    ideal_left_share : float
        Ideal share of the loaded strut force on the left struts. [-]
    front_share_tolerance : float
        A load whose front share is further than this from the ideal is badly placed. [-]
    left_share_tolerance : float
        A load whose left share is further than this from the ideal is badly placed. [-]
    strut_band : float
        Relative band a strut's gas column may differ from its axle partner's before
        it is flagged. [-]
    placement_against : str
        What a load's front share is judged against: ``profile``, the ideal front share
        (the struts' areas known, or fitted: ``haulcli fit-truck``); ``log``, the truck's
        own usual split, the median front share of the log's loads (a profile whose
        areas are estimates: its shares are only as good as they are).
    fatigue : SNCurve
        The S-N curve fatigue damage is counted on (the ``[fatigue]`` table; without one
        the built-in curve, not calibrated: its damage is a relative index).
    spec : Spec or None
        The model's published figures and their sources (the ``[spec]`` table,
        :mod:`haulcli.profiles.spec`); None for a profile without one.
    source : str
        Where the profile was read from.
    """

    name: str
    tire: Tire
    struts: dict
    bottoming_threshold_m: float = suspension.BOTTOMING_THRESHOLD
    damping_frequency_hz: float = 1.0
    target_payload_t: float = 345.0
    payload_calibration: float = 1.0
    ideal_front_share: float = 1 / 3
    ideal_left_share: float = 0.5
    front_share_tolerance: float = 0.05
    left_share_tolerance: float = 0.05
    strut_band: float = 0.2
    placement_against: str = "profile"
    fatigue: SNCurve = SNCurve()
    spec: Spec | None = None
    description: str = ""
    source: str = ""

    def strut(self, position: str) -> Strut:
        """The strut at ``position`` (LF, RF, LR, RR)."""
        return self.struts[position]

    def areas(self) -> np.ndarray:
        """The struts' cylinder areas ``A_c``, LF, RF, LR, RR (a new array each call). [m²]"""
        return np.array([self.struts[p].cylinder_area_m2 for p in POSITIONS])

    def forces(self, pressures_kpa) -> np.ndarray:
        """The strut forces ``F_s = P_s · A_c`` [3.1] of pressures whose last axis is
        LF, RF, LR, RR (one row of four, or one row a second). [kN]"""
        return suspension.strut_force(np.asarray(pressures_kpa, dtype=float), self.areas())

    @property
    def gas_law(self) -> bool:
        """Whether the struts' stroke follows the gas law: not for struts that hold a
        compressible fluid (``spec.strut_fluid``), whose stroke is not computed."""
        return self.spec is None or self.spec.gas_law

    @property
    def make_model(self) -> str:
        """The maker and model (``Caterpillar 793F``), or the profile's name."""
        return f"{self.spec.make} {self.spec.model}" if self.spec else self.name


# What each field must satisfy, as (test, words for the message).
_POSITIVE = (lambda v: v > 0, "must be > 0")
_SHARE = (lambda v: 0 < v < 1, "must be between 0 and 1")
_TOLERANCE = (lambda v: 0 < v < 0.5, "must be between 0 and 0.5")
_CHECKS = {
    "diameter_m": _POSITIVE,
    "width_m": _POSITIVE,
    "inflation_kpa": _POSITIVE,
    "rated_load_kn": _POSITIVE,
    "reference_pressure_kpa": _POSITIVE,
    "reference_stroke_m": _POSITIVE,
    "cylinder_area_m2": _POSITIVE,
    "gamma": (lambda v: v > 1, "must be > 1 (an isentropic exponent)"),
    "force_1g_kn": _POSITIVE,
    "unsprung_mass_kg": _POSITIVE,
    "full_extension_stroke_m": _POSITIVE,
    "bottoming_threshold_m": _POSITIVE,
    "damping_frequency_hz": _POSITIVE,
    "rated_tkph": _POSITIVE,
    "empty_pressure_kpa": _POSITIVE,
    "target_payload_t": _POSITIVE,
    "payload_calibration": _POSITIVE,
    "ideal_front_share": _SHARE,
    "ideal_left_share": _SHARE,
    "front_share_tolerance": _TOLERANCE,
    "left_share_tolerance": _TOLERANCE,
    "strut_band": _SHARE,
    "tires": (lambda v: v >= 1 and float(v).is_integer(), "must be a whole number >= 1"),
    # the truck's [spec] table (haulcli.profiles.spec.Spec)
    "rated_payload_t": _POSITIVE,
    "gross_machine_weight_t": _POSITIVE,
    "empty_weight_t": _POSITIVE,
    "empty_front_share": _SHARE,
    "loaded_front_share": _SHARE,
    "tire_rated_tkph": _POSITIVE,
    # the truck's [fatigue] table (haulcli.models.fatigue.SNCurve)
    "exponent": _POSITIVE,
    "reference_range_kn": _POSITIVE,
    "reference_cycles": _POSITIVE,
    "endurance_limit_kn": _POSITIVE,
    # ground profiles (haulcli.profiles.ground)
    "kelvin_modulus_mpa": _POSITIVE,
    "kelvin_viscosity_mpa_s": _POSITIVE,
    "kelvin_viscosity_low_mpa_s": _POSITIVE,
    "kelvin_viscosity_high_mpa_s": _POSITIVE,
    "kelvin_modulus_low_mpa": _POSITIVE,
    "kelvin_modulus_high_mpa": _POSITIVE,
    "maxwell_modulus_mpa": _POSITIVE,
    "maxwell_viscosity_mpa_s": _POSITIVE,
    "maxwell_viscosity_low_mpa_s": _POSITIVE,
    "maxwell_viscosity_high_mpa_s": _POSITIVE,
    "maxwell_modulus_low_mpa": _POSITIVE,
    "maxwell_modulus_high_mpa": _POSITIVE,
    "pressure_stiffness_kpa_per_m": _POSITIVE,
    "c_first_cycle": _POSITIVE,
    "c_settled": _POSITIVE,
    "settled_cycle": (lambda v: v > 1, "must be > 1 (the first loading is n = 1)"),
}
_TEXT_FIELDS = {
    "name",
    "description",
    "position",
    "source",
    "reference",
    "make",
    "model",
    "tire_size",
    "sources",
    "strut_fluid",
    "notes",
    "placement_against",
}
_LIST_FIELDS = {"estimated"}
_FLAG_FIELDS = {"calibrated"}


def _build(cls, table, where: str, problems: list[str], **given):
    """Fill dataclass ``cls`` from a TOML table, adding one line per bad field to ``problems``.

    ``given`` are fields filled by the caller. Returns None when any field is bad.
    """
    if not isinstance(table, dict):
        problems.append(f"{where}: missing (a table of values is needed)")
        return None
    values = dict(given)
    count = len(problems)
    settable = [f for f in fields(cls) if f.name not in given and f.name != "source"]
    for key in table:
        if key not in {f.name for f in settable}:
            problems.append(f"{where}.{key}: unknown field")
    for f in settable:
        if f.name not in table:
            if f.default is MISSING and f.default_factory is MISSING:
                problems.append(f"{where}.{f.name}: missing")
            continue
        value = table[f.name]
        if f.name in _TEXT_FIELDS:
            values[f.name] = str(value)
        elif f.name in _LIST_FIELDS:
            if isinstance(value, list) and all(isinstance(v, str) for v in value):
                values[f.name] = list(value)
            else:
                problems.append(f"{where}.{f.name}: {value!r} must be a list of field names")
        elif f.name in _FLAG_FIELDS:
            if isinstance(value, bool):
                values[f.name] = value
            else:
                problems.append(f"{where}.{f.name}: {value!r} must be true or false")
        elif isinstance(value, bool) or not isinstance(value, int | float):
            problems.append(f"{where}.{f.name}: {value!r} is not a number")
        elif not math.isfinite(value) or not _CHECKS[f.name][0](value):
            problems.append(f"{where}.{f.name}: {value!r} {_CHECKS[f.name][1]}")
        else:
            values[f.name] = int(value) if f.name == "tires" else float(value)
    if len(problems) > count:
        return None
    return cls(**values)


def _read_toml(path: Path, text: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise HaulError(f"{path}: not a valid TOML profile: {exc}") from None


def _resolve(name_or_path: str, kind: str, folder: str, listing) -> tuple[str, str]:
    """Find a profile by packaged name or file path; return (source, text)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise HaulError(f"{kind} profile file not found: {path}")
        return str(path), path.read_text(encoding="utf-8")
    packaged = _DATA / folder / f"{name_or_path}.toml"
    if not packaged.is_file():
        known = ", ".join(listing())
        raise HaulError(f"unknown {kind} profile {name_or_path!r}; known {kind}s: {known}")
    return f"builtin:{name_or_path}", packaged.read_text(encoding="utf-8")


def _names(folder: str) -> list[str]:
    return sorted(
        p.name.removesuffix(".toml") for p in (_DATA / folder).iterdir() if p.name.endswith(".toml")
    )


def available_trucks() -> list[str]:
    """Names of the truck profiles shipped with haulcli."""
    return _names("trucks")


def available_tires() -> list[str]:
    """Names of the tire profiles shipped with haulcli."""
    return _names("tires")


def _refuse(source: str, problems: list[str]) -> None:
    if problems:
        raise HaulError(f"profile {source} is not usable:", problems)


def load_tire(name_or_path: str) -> Tire:
    """Load a tire profile by packaged name or TOML path.

    Raises
    ------
    HaulError
        Unknown name (the message lists the known ones) or bad fields, one line each.
    """
    source, text = _resolve(name_or_path, "tire", "tires", available_tires)
    problems: list[str] = []
    result = _build(Tire, _read_toml(Path(source), text), "tire", problems)
    _refuse(source, problems)
    return result


def load_truck(name_or_path: str = "cat-797b") -> Truck:
    """Load a truck profile by packaged name (default ``cat-797b``) or TOML path.

    Raises
    ------
    HaulError
        Unknown name (the message lists the known ones) or bad fields, one line each
        (area ≤ 0, γ ≤ 1, stroke ≤ 0, a position missing, ...).
    """
    source, text = _resolve(name_or_path, "truck", "trucks", available_trucks)
    data = _read_toml(Path(source), text)
    problems: list[str] = []
    spec = None
    if "spec" in data:
        spec = _build(Spec, data["spec"], "spec", problems)
        if spec is not None:
            problems += specs.problems(spec)
        if spec is not None and not problems:
            data = _with_derived(data, spec, problems)
    tire_profile = _build(Tire, data.get("tire"), "tire", problems)
    positions = data.get("positions")
    struts = {}
    if not isinstance(positions, dict):
        problems.append("positions: missing (tables [positions.LF] ... [positions.RR])")
        positions = {}
    for extra in sorted(set(positions) - set(POSITIONS)):
        problems.append(f"positions.{extra}: unknown position (expected {', '.join(POSITIONS)})")
    for position in POSITIONS:
        if position not in positions:
            problems.append(f"positions.{position}: missing")
            continue
        strut = _build(
            Strut, positions[position], f"positions.{position}", problems, position=position
        )
        if strut is not None:
            struts[position] = strut
    fatigue = SNCurve()  # without a [fatigue] table: the built-in curve, not calibrated
    if "fatigue" in data:
        fatigue = _build(SNCurve, data["fatigue"], "fatigue", problems)
    top = {k: v for k, v in data.items() if k not in ("tire", "positions", "fatigue", "spec")}
    truck = _build(
        Truck,
        top,
        "truck",
        problems,
        tire=tire_profile,
        struts=struts,
        fatigue=fatigue,
        spec=spec,
        source=source,
    )
    if truck is not None:
        _check_limits(truck, problems)
        if truck.placement_against not in ("profile", "log"):
            problems.append(
                f"truck.placement_against: {truck.placement_against!r} must be profile or log"
            )
    _refuse(source, problems)
    return truck


def _with_derived(data: dict, spec: Spec, problems: list[str]) -> dict:
    """A profile's tables with what its ``[spec]`` implies (:func:`~haulcli.profiles.spec.
    derive`, every value an estimate) filled in where the profile gives none: the target
    payload and ideal front share, the ``[tire]`` table, each ``[positions.P]`` table."""
    try:
        derived = specs.derive(spec)
    except ValueError as exc:
        problems.append(f"spec: {exc}")
        return data
    out = {**derived["top"], **data}
    out.setdefault("tire", derived["tire"])
    given = data.get("positions")
    if given is None:
        out["positions"] = derived["positions"]
        out.setdefault("placement_against", "log")  # the areas are estimates
    elif isinstance(given, dict):
        out["positions"] = {
            p: {**derived["positions"][p], **(given.get(p) or {})} if p in POSITIONS else given[p]
            for p in dict.fromkeys([*POSITIONS, *given])
        }
    return out


def _check_limits(truck: Truck, problems: list[str]) -> None:
    """Fields that must agree with each other: a full extension beyond the bottoming
    threshold, and an empty truck that does not rest on its extension stops."""
    for position, strut in truck.struts.items():
        where = f"positions.{position}"
        extension = strut.full_extension_stroke_m
        if extension is None:
            continue
        if extension <= truck.bottoming_threshold_m:
            problems.append(
                f"{where}.full_extension_stroke_m: {extension!r} must be above the "
                f"bottoming threshold ({truck.bottoming_threshold_m:g} m)"
            )
        elif strut.empty_pressure_kpa is not None:
            stop = strut.extension_pressure_kpa
            if strut.empty_pressure_kpa <= stop:
                problems.append(
                    f"{where}.empty_pressure_kpa: {strut.empty_pressure_kpa!r} would leave the "
                    f"empty truck on its extension stop (below {stop:.0f} kPa, the gas law at "
                    f"full_extension_stroke_m {extension:g} m)"
                )


# -- writing a profile back as TOML ---------------------------------------------------


def _toml_value(value) -> str:
    """One value as TOML: text as a basic string, a flag as true or false, a count as an
    integer, a number with ``repr`` (the shortest text that reads back as the same
    float)."""
    if isinstance(value, str):
        import json

        # JSON's escapes are TOML's; TOML also forbids a raw DEL in a basic string.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007F")
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def _toml_lines(obj, skip=("source",)) -> list[str]:
    """``field = value`` for every field of a profile dataclass but ``skip`` and those
    left at None (which is what a missing field loads as); its name and description
    first."""
    lines = []
    first = [n for n in ("name", "description") if n in {f.name for f in fields(obj)}]
    for name in dict.fromkeys([*first, *(f.name for f in fields(obj))]):
        value = getattr(obj, name)
        if name in skip or value is None or isinstance(value, Tire | SNCurve | Spec | dict):
            continue
        lines.append(f"{name} = {_toml_value(value)}")
    return lines


def _comment(comment: str) -> list[str]:
    return [f"# {line}".rstrip() for line in comment.splitlines()]


def tire_toml(tire: Tire, comment: str = "") -> str:
    """A tire profile as TOML text that :func:`load_tire` reads back equal (every field
    but ``source``; floats written with ``repr``)."""
    return "\n".join([*_comment(comment), *_toml_lines(tire)]) + "\n"


def truck_toml(truck: Truck, comment: str = "") -> str:
    """A truck profile as TOML text that :func:`load_truck` reads back equal.

    Every field is written (but ``source``, and those that are None), its tire as the
    ``[tire]`` table, its S-N curve as ``[fatigue]`` and its struts as ``[positions.LF]``
    ... ``[positions.RR]``; floats
    with ``repr``, so they read back to the same bits.

    Parameters
    ----------
    truck : Truck
        The profile.
    comment : str, optional
        Text put at the top as ``#`` comment lines (one per line of the text).

    Returns
    -------
    str
        The TOML text, ending with a newline.
    """
    lines = [*_comment(comment), *_toml_lines(truck)]
    lines += ["", "[tire]", *_toml_lines(truck.tire)]
    lines += ["", "[fatigue]", *_toml_lines(truck.fatigue)]
    if truck.spec is not None:
        lines += ["", "[spec]", *_toml_lines(truck.spec)]
    for position in POSITIONS:
        strut = truck.strut(position)
        lines += ["", f"[positions.{position}]", *_toml_lines(strut, skip=("position",))]
    return "\n".join(lines) + "\n"
