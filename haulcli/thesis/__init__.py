"""The thesis's published figures beside this model's output (``haulcli validate-model``).

The CSV files beside this module are copies of the thesis's tables 3.1–3.3 (Sharma's
0.368 m laboratory tire, Bolster's 2.85 m tire, the CAT 797B field test). "thesis" is the
thesis's own model output, which this implementation must reproduce within the stated
tolerance; "measured" is the laboratory or field value, shown for context and never
fitted. Tolerances (the thesis rounds to 3 decimals; tire widths not all printed):
0.368 m tire within 0.001, 2.85 m tire within 3 %, CAT 797B within rounding.
"""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass
from importlib import resources

from haulcli.models import suspension, tire
from haulcli.profiles import Tire, load_tire, load_truck


@dataclass(frozen=True)
class Check:
    """One published figure beside the model's value."""

    table: str
    case: str
    quantity: str
    unit: str
    thesis: float
    model: float
    measured: float | None
    tolerance: float
    relative: bool
    inflation_kpa: float | None = None
    """The tire's inflation pressure, for the tire tables' rows. [kPa]"""
    load_kn: float | None = None
    """The tire's load, for the tire tables' rows. [kN]"""

    @property
    def deviation(self) -> float:
        """Model minus thesis, in the quantity's unit (relative: as a fraction)."""
        diff = self.model - self.thesis
        return diff / self.thesis if self.relative else diff

    @property
    def ok(self) -> bool:
        return math.isfinite(self.model) and abs(self.deviation) <= self.tolerance + 1e-12

    def as_dict(self) -> dict:
        return {**asdict(self), "deviation": self.deviation, "ok": self.ok}


def _rows(filename: str) -> list[dict]:
    text = (resources.files("haulcli.thesis") / filename).read_text(encoding="utf-8")
    return list(csv.DictReader(text.splitlines()))


def _tire_checks(table: str, filename: str, base: Tire, tolerance: float, relative: bool):
    for row in _rows(filename):
        inflation, load = float(row["inflation_kpa"]), float(row["load_kn"])
        stiffness = tire.radial_stiffness(inflation, base.width_m, base.diameter_m)
        deflection = float(tire.deflection(load, stiffness))
        footprint = float(tire.footprint_area(deflection, base.diameter_m))
        case = f"{inflation:g} kPa, {load:g} kN"
        yield Check(
            table,
            case,
            "deflection",
            "m",
            float(row["deflection_model_m"]),
            deflection,
            float(row["deflection_measured_m"]),
            tolerance,
            relative,
            inflation,
            load,
        )
        yield Check(
            table,
            case,
            "footprint",
            "m²",
            float(row["footprint_model_m2"]),
            footprint,
            float(row["footprint_measured_m2"]),
            tolerance,
            relative,
            inflation,
            load,
        )


def _field_checks():
    """Table 3.3: the CAT 797B rear tire at 1 g, the thesis's model against the field."""
    truck = load_truck("cat-797b")
    rows = {r["description"]: r for r in _rows("table_3_3_cat797b_field.csv")}
    field, thesis = rows["field"], rows["thesis_model"]
    t = truck.tire
    deflection = float(tire.deflection(float(thesis["load_kn"]), t.radial_stiffness))
    footprint = float(tire.footprint_area(deflection, t.diameter_m))
    case = "CAT 797B rear tire, 1 g"
    table = "3.3"
    yield Check(
        table,
        case,
        "deflection",
        "m",
        float(thesis["deflection_m"]),
        deflection,
        float(field["deflection_m"]),
        0.0005,
        False,
    )
    # The thesis took the footprint from its rounded 0.277 m (1.436 -> 1.44): 0.01 m².
    yield Check(
        table,
        case,
        "footprint",
        "m²",
        float(thesis["footprint_m2"]),
        footprint,
        float(field["footprint_m2"]),
        0.01,
        False,
    )
    # The thesis's 7 % strain of the same tire (0.277 m over 3.84 m): 0.072.
    yield Check(
        table,
        case,
        "tire strain",
        "-",
        0.072,
        float(tire.tire_strain(deflection, t.diameter_m)),
        None,
        0.0005,
        False,
    )


def _strut_checks():
    """The strut figures the thesis prints in its text and Table 7.1."""
    truck = load_truck("cat-797b")
    rear, front = truck.strut("LR"), truck.strut("LF")
    # 1 − 0.025/0.152 = 0.8355; the thesis prints 83.4 %: 0.002.
    yield Check(
        "§5.4.1",
        "rear strut at S_a = 0.025 m",
        "suspension strain",
        "-",
        0.834,
        float(suspension.suspension_strain(0.025, rear.reference_stroke_m)),
        None,
        0.002,
        False,
    )
    front_stroke = suspension.available_stroke(
        13200.0, front.reference_pressure_kpa, front.reference_stroke_m, front.gamma
    )
    # The thesis prints 0.088 m; the formula gives 0.0889 m, so it truncated: 0.001 m.
    yield Check(
        "§3.3",
        "front strut at 13200 kPa",
        "available stroke",
        "m",
        0.088,
        float(front_stroke),
        None,
        0.001,
        False,
    )
    pressure = rear.force_1g_kn / rear.cylinder_area_m2
    stroke = suspension.available_stroke(
        pressure, rear.reference_pressure_kpa, rear.reference_stroke_m, rear.gamma
    )
    k1 = suspension.secant_stiffness(
        rear.force_1g_kn, suspension.strut_travel(stroke, rear.reference_stroke_m)
    )
    # Table 7.1's k1; the cylinder area is not printed, 0.1029 m² is assumed: 0.5 %.
    yield Check(
        "7.1",
        "rear strut at 2080 kN",
        "secant stiffness k1",
        "MN/m",
        16.86,
        float(k1) / 1000.0,
        None,
        0.005,
        True,
    )


def validation_checks() -> list[Check]:
    """Every published figure this model must reproduce, with the model's value."""
    checks = list(
        _tire_checks("3.1", "table_3_1_lab_tire_0368m.csv", load_tire("lab-0368m"), 0.001, False)
    )
    checks += _tire_checks("3.2", "table_3_2_tire_285m.csv", load_tire("30-00r51"), 0.03, True)
    checks += _field_checks()
    checks += _strut_checks()
    return checks
