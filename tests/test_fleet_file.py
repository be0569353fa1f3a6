"""``batch --fleet trucks.csv``: a mixed fleet, each truck analyzed with its own profile
(fitted with fit-truck), the policy per truck against its model's rated payload and per
model too; a truck without a row named."""

from __future__ import annotations

import pandas as pd
import pytest
from coarse_day import day

from haulcli import api
from haulcli.calibrate.truck import fit_truck
from haulcli.errors import HaulError
from haulcli.fleet.trucks import read_fleet
from haulcli.jobs import ReadOptions
from haulcli.pipeline import Options
from haulcli.profiles import load_truck
from haulcli.profiles.truck import truck_toml
from haulcli.reports.build import write_fleet_report

# Three makes; each truck's day made by the generator with its own empty weight, split,
# loads and pressure scale.
FLEET = [
    ("T01", "cat-793f", 163.3, (200.0, 250.0), 0.8),
    ("T02", "komatsu-930e", 210.0, (260.0, 320.0), 1.2),
    ("T03", "liebherr-t284", 237.0, (330.0, 390.0), 1.6),
]


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    root = tmp_path_factory.mktemp("fleet")
    logs, truth, rows = root / "logs", {}, ["truck_id,profile,site"]
    logs.mkdir()
    for i, (tid, name, empty_t, loads, scale) in enumerate(FLEET):
        spec = load_truck(name).spec
        frame, known = day(
            seed=20 + i,
            hauls=8,
            gaps=(3,),
            face_before=5,
            empty_t=empty_t,
            empty_front=spec.empty_front_share,
            loads=loads,
            scale=scale,
        )
        log = logs / f"{tid}_day.csv"
        frame.to_csv(log, index=False)
        truth[tid] = known[known.haul].payload_t.mean()
        fitted = fit_truck([str(log)], load_truck(name), Options(), ReadOptions()).truck
        (root / f"{tid}.toml").write_text(truck_toml(fitted))
        rows.append(f"{tid},{tid}.toml,north")
    # A fourth truck's log with no row: analyzed with --truck, and named.
    frame, _ = day(seed=30, hauls=3, gaps=(), face_before=99)
    frame.to_csv(logs / "T04_day.csv", index=False)
    (root / "trucks.csv").write_text("\n".join(rows) + "\n")
    notes: list[str] = []

    def run(plan):
        notes.extend(plan.notes)
        return plan.run()

    done = api.batch(
        logs,
        root / "out",
        truck="cat-793f",
        truck_id_from=r"^(T\d+)_",
        fleet_file=root / "trucks.csv",
        jobs=1,
        run=run,
    )
    # Only the fleet's page is read here (batch --report's logs' pages: test_batch.py).
    out = root / "out"
    write_fleet_report(out / "fleet", out, out)
    return done, truth, root, notes


def test_each_truck_is_weighed_within_three_percent(mixed):
    done, truth, *_ = mixed
    rows = {r["truck_id"]: r for r in done.policy if r["scope"] == "truck"}
    for tid, name, *_ in FLEET:
        assert abs(rows[tid]["mean_t"] / truth[tid] - 1) < 0.03, tid
        # The 10/10/20 target is the truck's model's rated payload.
        assert rows[tid]["target_t"] == load_truck(name).target_payload_t


def test_the_policy_is_grouped_by_model_and_the_fleet_judged_per_load(mixed):
    done, _, root, _ = mixed
    models = {r["truck_id"]: r for r in done.policy if r["scope"] == "model"}
    assert set(models) == {"Caterpillar 793F", "Komatsu 930E", "Liebherr T 284"}
    assert models["Komatsu 930E"]["target_t"] == 290.0
    fleet = [r for r in done.policy if r["scope"] == "fleet"]
    assert len(fleet) == 1 and fleet[0]["target_t"] is None  # targets differ
    table = pd.read_csv(root / "out" / "fleet" / "policy.csv")
    assert (table.scope == "model").sum() == 3
    # The fleet's report has a row per model, and says how the fleet is judged.
    pages = list((root / "out").rglob("*.html"))
    texts = [" ".join(p.read_text(encoding="utf-8").split()) for p in pages]
    fleet_page = [t for t in texts if "each against its own truck" in t]
    assert len(fleet_page) == 1
    for model in ("Caterpillar 793F", "Komatsu 930E", "Liebherr T 284"):
        assert f"<td>{model}</td>" in fleet_page[0]


def test_a_truck_without_a_row_is_named(mixed):
    *_, notes = mixed
    assert any(n.startswith("truck T04: no row in the fleet file trucks.csv") for n in notes)


def test_a_bad_fleet_file_is_refused_line_by_line(tmp_path):
    path = tmp_path / "trucks.csv"
    path.write_text("truck_id,profile\nT01,cat-793f\nT01,cat-797f\n,cat-793f\nT03,nope-9\n")
    with pytest.raises(HaulError) as caught:
        read_fleet(path)
    lines = caught.value.details
    assert lines[0] == "line 3: truck 'T01' is listed twice"
    assert lines[1] == "line 4: a truck_id and a profile are needed"
    assert lines[2].startswith("line 5: unknown truck profile 'nope-9'")
    path.write_text("truck,model\nT01,x\n")
    with pytest.raises(HaulError, match="no profile column"):
        read_fleet(path)
    fleet = read_fleet(_good(tmp_path))
    assert fleet["T01"].model == "Caterpillar 793F" and fleet["T02"].model == "my 930E"
    # A mine's own target for a truck, else the model's rated payload.
    assert fleet["T01"].truck.target_payload_t == 226.8
    assert fleet["T02"].truck.target_payload_t == 280.0
    path.write_text("truck_id,profile,target_t\nT01,cat-793f,heavy\n")
    with pytest.raises(HaulError) as caught:
        read_fleet(path)
    assert caught.value.details == ["line 2: target_t 'heavy' must be a number of tonnes > 0"]


def _good(folder):
    path = folder / "good.csv"
    path.write_text("Truck,Profile,Model,target_t\nT01,cat-793f,,\nT02,komatsu-930e,my 930E,280\n")
    return path
