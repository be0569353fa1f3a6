"""Ground profiles: the oil-sand parameters as data, with the ranges their source gives.

A ground profile is a TOML file like a truck profile: the Burgers body's two moduli and
two viscosities (each with its published range where the source gives one), the
pressure stiffness ``k_p`` and the schedule of the oil-sand constant C(n). haulcli
ships ``oilsand-11pct-bitumen`` (Sharma's constants, the thesis's choice); a user's own
ground, for instance one written by ``haulcli calibrate-ground``, is a file of the same
form.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path

from haulcli.profiles.truck import _build, _names, _read_toml, _refuse, _resolve

#: The ground profile ``--ground oilsand`` uses unless ``--ground-profile`` names another.
DEFAULT_GROUND = "oilsand-11pct-bitumen"
#: Burgers parameters that may carry a range: (field, unit).
RANGED = (
    ("kelvin_modulus", "mpa"),
    ("kelvin_viscosity", "mpa_s"),
    ("maxwell_modulus", "mpa"),
    ("maxwell_viscosity", "mpa_s"),
)
#: Band ends: ``low`` gives the least strain (stiffest, most viscous ground), ``high``
#: the most.
BANDS = ("low", "high")


@dataclass(frozen=True)
class Ground:
    """An oil-sand ground: Burgers body, sinkage constants, and where they come from.

    Attributes
    ----------
    name, description, reference : str
        Short name (``--ground-profile NAME``), what it is, the source of its values.
    kelvin_modulus_mpa, kelvin_viscosity_mpa_s : float
        Kelvin–Voigt element E1 [MPa] and η1 [MPa·s] (delayed elastic strain).
    maxwell_modulus_mpa, maxwell_viscosity_mpa_s : float
        Maxwell element E2 [MPa] and η2 [MPa·s] (elastic strain and viscous flow).
    <parameter>_low_<unit>, <parameter>_high_<unit> : float or None
        The published range of a parameter; None where the source gives one value.
    pressure_stiffness_kpa_per_m : float
        Oil-sand pressure stiffness ``k_p`` of the sinkage [4.12]. [kPa/m]
    c_first_cycle, c_settled, settled_cycle : float
        Oil-sand constant C at the first loading, at the ``settled_cycle``-th loading
        and after; linear in n between them. [-]
    source : str
        Where the profile was read from.
    """

    name: str
    kelvin_modulus_mpa: float
    kelvin_viscosity_mpa_s: float
    maxwell_modulus_mpa: float
    maxwell_viscosity_mpa_s: float
    pressure_stiffness_kpa_per_m: float
    c_first_cycle: float
    c_settled: float
    settled_cycle: float
    kelvin_modulus_low_mpa: float | None = None
    kelvin_modulus_high_mpa: float | None = None
    kelvin_viscosity_low_mpa_s: float | None = None
    kelvin_viscosity_high_mpa_s: float | None = None
    maxwell_modulus_low_mpa: float | None = None
    maxwell_modulus_high_mpa: float | None = None
    maxwell_viscosity_low_mpa_s: float | None = None
    maxwell_viscosity_high_mpa_s: float | None = None
    description: str = ""
    reference: str = ""
    source: str = ""

    def value(self, parameter: str, unit: str, end: str | None = None) -> float:
        """A Burgers parameter at its central value or at the ``low``/``high`` end of its
        range (the central value where there is no range)."""
        central = getattr(self, f"{parameter}_{unit}")
        if end is None:
            return central
        bound = getattr(self, f"{parameter}_{end}_{unit}")
        return central if bound is None else bound

    def burgers(self, band: str | None = None) -> dict:
        """Keyword arguments of :func:`haulcli.models.oilsand.burgers_strain` [kPa, kPa·s].

        ``band`` ``None`` gives the central values; ``low`` the range ends that give the
        least strain (the highest moduli and viscosities), ``high`` the most.
        """
        end = {None: None, "low": "high", "high": "low"}[band]
        return {
            f"{parameter}": self.value(parameter, unit, end) * 1000.0 for parameter, unit in RANGED
        }

    def sinkage(self) -> dict:
        """Keyword arguments of the sinkage functions: ``k_p`` and the C(n) schedule."""
        return {
            "pressure_stiffness": self.pressure_stiffness_kpa_per_m,
            "c_first": self.c_first_cycle,
            "c_settled": self.c_settled,
            "settled_cycle": self.settled_cycle,
        }


def available_grounds() -> list[str]:
    """Names of the ground profiles shipped with haulcli."""
    return _names("grounds")


def _check_ranges(ground: Ground, problems: list[str]) -> None:
    for parameter, unit in RANGED:
        central = ground.value(parameter, unit)
        low = getattr(ground, f"{parameter}_low_{unit}")
        high = getattr(ground, f"{parameter}_high_{unit}")
        if (low is None) != (high is None):
            problems.append(f"ground.{parameter}: give both ends of its range, or neither")
        elif low is not None and not low <= central <= high:
            problems.append(
                f"ground.{parameter}_{unit}: {central:g} is outside its range {low:g}-{high:g}"
            )
    if ground.c_settled > ground.c_first_cycle:
        problems.append("ground.c_settled: C does not rise with loading (must be <= c_first_cycle)")


def load_ground(name_or_path: str = DEFAULT_GROUND) -> Ground:
    """Load a ground profile by packaged name (default the 11 % bitumen oil sand) or path.

    Raises
    ------
    HaulError
        Unknown name (the message lists the known ones) or bad fields, one line each
        (unknown, missing, not a number, not positive, a value outside its own range).
    """
    source, text = _resolve(name_or_path, "ground", "grounds", available_grounds)
    problems: list[str] = []
    ground = _build(Ground, _read_toml(Path(source), text), "ground", problems, source=source)
    if ground is not None:
        _check_ranges(ground, problems)
    _refuse(source, problems)
    return ground


def ground_toml(ground: Ground, comment: str = "") -> str:
    """A ground profile as TOML text that :func:`load_ground` reads back unchanged."""
    lines = [f"# {line}" for line in comment.splitlines()]
    for f in fields(Ground):
        value = getattr(ground, f.name)
        if f.name == "source" or value is None:
            continue
        text = (
            json.dumps(value, ensure_ascii=False) if isinstance(value, str) else repr(float(value))
        )
        lines.append(f"{f.name} = {text}")
    return "\n".join(lines) + "\n"
