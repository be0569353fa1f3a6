"""The built-in truck models: their published figures and sources, the estimates derived
from them, a compressible-fluid strut without the gas law, and the wrong truck noticed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from coarse_day import day
from numpy.testing import assert_allclose

from haulcli.errors import HaulError
from haulcli.jobs import ReadOptions, analyze_log
from haulcli.models import suspension
from haulcli.pipeline import Options, chain
from haulcli.profiles import POSITIONS, available_trucks, load_truck
from haulcli.profiles import spec as specs

MODELS = {
    "cat-777g": ("Caterpillar", "777G"),
    "cat-785d": ("Caterpillar", "785D"),
    "cat-789d": ("Caterpillar", "789D"),
    "cat-793f": ("Caterpillar", "793F"),
    "cat-794ac": ("Caterpillar", "794 AC"),
    "cat-797f": ("Caterpillar", "797F"),
    "komatsu-730e": ("Komatsu", "730E"),
    "komatsu-830e": ("Komatsu", "830E"),
    "komatsu-930e": ("Komatsu", "930E"),
    "komatsu-980e": ("Komatsu", "980E"),
    "liebherr-t264": ("Liebherr", "T 264"),
    "liebherr-t274": ("Liebherr", "T 274"),
    "liebherr-t284": ("Liebherr", "T 284"),
    "hitachi-eh3500ac-3": ("Hitachi", "EH3500AC-3"),
    "hitachi-eh4000ac-3": ("Hitachi", "EH4000AC-3"),
    "hitachi-eh5000ac-3": ("Hitachi", "EH5000AC-3"),
    "belaz-75131": ("BelAZ", "75131"),
}
SPEC_FIGURES = (
    "rated_payload_t",
    "gross_machine_weight_t",
    "empty_weight_t",
    "empty_front_share",
    "loaded_front_share",
    "tire_size",
)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_each_model_is_built_in_with_its_figures_sourced_or_marked(name):
    truck = load_truck(name)
    spec = truck.spec
    assert (spec.make, spec.model) == MODELS[name]
    assert truck.target_payload_t == spec.rated_payload_t  # the 10/10/20 target
    for figure in SPEC_FIGURES:
        # Every figure is either sourced by name in `sources` or marked an estimate
        # with its derivation in `notes`.
        if figure in spec.estimated:
            assert f"{figure}:" in spec.notes, figure
        else:
            assert f"{figure}:" in spec.sources, figure
    assert spec.gas_law == (spec.make != "Hitachi")


# Figures as the cited sources give them (the profiles' `sources`).
@pytest.mark.parametrize(
    "name, payload_t, gross_t",
    [
        ("cat-797f", 363.0, 623.7),  # 400 short tons; 623 690 kg
        ("hitachi-eh5000ac-3", 296.0, 500.0),  # EH5000AC-3 brochure
        ("liebherr-t284", 363.0, 600.0),  # 400 and 661 short tons
        ("cat-789d", 181.4, 324.3),  # 200 short tons; 715 000 lb
    ],
)
def test_published_figures_are_the_sources(name, payload_t, gross_t):
    spec = load_truck(name).spec
    assert spec.rated_payload_t == payload_t and spec.gross_machine_weight_t == gross_t
    assert "rated_payload_t" in spec.published and "gross_machine_weight_t" in spec.published


@pytest.mark.parametrize("name", sorted(MODELS))
def test_the_estimates_add_up_to_the_published_weights(name):
    truck = load_truck(name)
    spec = truck.spec
    unsprung = specs.unsprung_t(spec)
    front = sum(truck.strut(p).empty_force_kn for p in ("LF", "RF")) / specs.G
    rear = sum(truck.strut(p).empty_force_kn for p in ("LR", "RR")) / specs.G
    # The struts carry each axle's share of the empty weight less its unsprung mass.
    assert_allclose(
        front + 2 * unsprung["front_wheel"], spec.empty_front_share * spec.empty_weight_t
    )
    assert_allclose(
        rear + unsprung["rear_axle"], (1 - spec.empty_front_share) * spec.empty_weight_t
    )
    loaded = sum(truck.strut(p).force_1g_kn for p in POSITIONS) / specs.G
    assert_allclose(
        loaded + 2 * unsprung["front_wheel"] + unsprung["rear_axle"], spec.gross_machine_weight_t
    )
    # The ideal front share of the strut forces is the loaded split less the unsprung.
    assert 0.3 < truck.ideal_front_share < 0.37
    assert truck.placement_against == "log"  # the areas are estimates
    if truck.gas_law:
        # A truck loaded to 120 % of its rated payload at rest keeps more stroke than
        # the bottoming threshold on every strut.
        for p in POSITIONS:
            s = truck.strut(p)
            axle = "front" if p in ("LF", "RF") else "rear"
            mass = spec.empty_weight_t + 1.2 * spec.rated_payload_t
            share = spec.loaded_front_share  # the load's own split is about the truck's
            force = specs.strut_loads_kn(spec, mass, share)[axle]
            stroke = suspension.available_stroke(
                force / s.cylinder_area_m2, s.reference_pressure_kpa, s.reference_stroke_m, s.gamma
            )
            assert stroke > truck.bottoming_threshold_m, p


def test_tire_sizes_are_read_from_their_names():
    # 59/80R63: a 63 in rim and 59 in of section at 80 %: (63 + 2 x 0.8 x 59) in.
    assert_allclose(specs.tire_dimensions("59/80R63"), (3.99796, 1.4986), atol=1e-5)
    # 40.00R57: the .00 series' height taken 1.05 x the width: (57 + 2 x 1.05 x 40) in.
    assert_allclose(specs.tire_dimensions("40.00R57"), (3.5814, 1.016), atol=1e-5)
    with pytest.raises(ValueError, match="not a tire size"):
        specs.tire_dimensions("big")


def test_a_spec_that_does_not_add_up_is_refused_one_line_each(tmp_path):
    text = load_truck("cat-793f").source
    assert text.startswith("builtin:")
    path = tmp_path / "bad.toml"
    path.write_text(
        'name = "bad"\n[spec]\nmake = "X"\nmodel = "Y"\nrated_payload_t = 100.0\n'
        "gross_machine_weight_t = 300.0\nempty_weight_t = 100.0\nempty_front_share = 0.5\n"
        'loaded_front_share = 0.33\ntire_size = "huge"\nsources = ""\n'
        'strut_fluid = "water"\nestimated = ["colour"]\n'
    )
    with pytest.raises(HaulError) as caught:
        load_truck(str(path))
    lines = caught.value.details
    assert any("spec.strut_fluid: 'water' must be one of" in line for line in lines)
    assert any("spec.estimated: 'colour' is not a field" in line for line in lines)
    assert any("more than 5 % from gross_machine_weight_t" in line for line in lines)
    assert any("spec.tire_size: 'huge' is not a tire size" in line for line in lines)


def test_a_compressible_fluid_strut_has_no_gas_law_stroke():
    truck = load_truck("hitachi-eh5000ac-3")
    out = chain.rigid_ground(np.array([3500.0, 9000.0]), truck.strut("LR"), truck)
    for key in ("stroke_m", "strut_travel_m", "spring_stiffness_kn_per_m", "damping_ratio"):
        assert np.isnan(out[key]).all(), key
    assert not out["bottoming_out"].any()
    assert np.isfinite(out["tire_force_kn"]).all()  # loads still follow
    nitrogen = load_truck("cat-793f")
    assert np.isfinite(
        chain.rigid_ground(np.array([3500.0]), nitrogen.strut("LR"), nitrogen)["stroke_m"]
    ).all()


def _day(tmp_path, truck, **kw):
    frame, truth = day(seed=1, hauls=10, gaps=(4,), face_before=6, **kw)
    log = tmp_path / "day.csv"
    frame.to_csv(log, index=False)
    result = analyze_log(
        str(log), tmp_path / truck, load_truck(truck), Options(), ReadOptions(), "none"
    )
    assert not result.failed
    return result, pd.read_csv(tmp_path / truck / "day.cycles.csv"), truth


def test_a_240_t_truck_as_a_797b_is_noticed_and_as_a_793f_it_is_not(tmp_path):
    # Empty struts at 3.2 / 3.7 MPa, loads of 200-270 t: a 240 t class truck.
    result, _, _ = _day(tmp_path, "cat-797b")
    note = result.summary["cycles"]["payload"]["profile_note"]
    assert note.startswith("the log's empty truck weighs")
    assert "far from what a cat-797b weighs" in note and "models that fit:" in note
    # The on-board payload channel weighs the loads whatever the struts' areas, and each
    # model is judged through its own: the 240 t class model is named first.
    assert note.split("models that fit: ")[1].startswith("cat-793f"), note
    # ... and the log's report says so too.
    from haulcli.contract import LogOutputs
    from haulcli.reports.build import write_log_report

    paths = LogOutputs.of(str(tmp_path / "day.csv"), tmp_path / "cat-797b", "none")
    written = write_log_report(paths, png=False)
    for page in written:
        text = " ".join(page.read_text(encoding="utf-8").split())
        assert "far from what a cat-797b weighs" in text, page.name
    result, cycles, _ = _day(tmp_path, "cat-793f")
    note = result.summary["cycles"]["payload"]["profile_note"] or ""
    assert "the log's empty truck weighs" not in note
    policy = result.summary["cycles"]["policy"]
    assert policy["target_t"] == 226.8  # the 793F's rated payload
    # Every load placed alike: judged against the truck's own usual split.
    assert result.summary["cycles"]["badly_placed_cycles"] <= 1


def test_a_hitachi_log_is_analysed_without_strokes(tmp_path):
    result, cycles, truth = _day(tmp_path, "hitachi-eh4000ac-3")
    assert cycles.min_stroke_m_LR.isna().all()
    assert result.summary["cycles"]["policy"]["loads"] == 10
    assert dataclasses.is_dataclass(load_truck("hitachi-eh4000ac-3").spec)


def test_every_built_in_truck_is_listed_by_make_and_model(run):
    result = run("profiles")
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "Trucks, by make and model" in text
    for name in available_trucks():
        assert name in result.output
    assert "Komatsu" in text and "Liebherr" in text and "BelAZ" in text
