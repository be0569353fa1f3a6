"""Every figure's words against a case whose answer is known, so that a caption, title or
legend pointing the wrong way fails: the sample generator's scenarios (``haulcli sample
--scenario``: haul, overload, off-centre, leak; what each does is in haulcli.synth: an
overload loads 112-117 % and 121-125 % of the target in cycles 2 and 4 of every 5, an
off-centre load moves the left or front share by 0.07-0.10 every third cycle, a leak
takes 7 % of LR's gas a cycle), the per-second table the figure does not read (its
envelopes and cycle rows are separate outputs), the thesis's tables and the two-mass
model's own run. The fleet's strut-charge and payload figures are tested in
test_batch.py."""

from __future__ import annotations

import math
import re

import matplotlib.colors
import numpy as np
import pyarrow.parquet as pq
import pytest

from haulcli import api
from haulcli.contract import LogOutputs
from haulcli.profiles import POSITIONS
from haulcli.reports import build

SCENARIOS = ("haul", "overload", "off-centre", "leak")


def _text(fig) -> str:
    return " | ".join(t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text")))


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    """Four trucks, a scenario each (T1 haul, T2 overload, T3 off-centre, T4 leak), five
    haul cycles a log, batched with their per-second tables."""
    logs = tmp_path_factory.mktemp("logs")
    for n, scenario in enumerate(SCENARIOS, start=1):
        api.sample(logs / f"T{n}_{scenario}.csv", cycles=5, seed=n, scenario=scenario)
    out = tmp_path_factory.mktemp("out")
    api.batch(logs, out=out, truck_id_from=r"^(T\d+)_", jobs=1, seconds="parquet")
    return out


@pytest.fixture(scope="module")
def drawn(batch):
    """Each scenario's log figures by key, and its per-second table."""
    made = {}
    for n, scenario in enumerate(SCENARIOS, start=1):
        paths = LogOutputs(batch, f"T{n}_{scenario}")
        table = pq.read_table(paths.seconds).to_pandas()
        made[scenario] = (build.figures_of(paths), table)
    return made


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_strut_figure_gives_each_position_s_bottoming_seconds(drawn, scenario):
    """Each stroke panel says how many seconds its strut spent below the threshold: the
    per-second table's count of them, on the panel of that position (one panel a
    position, its stroke on the right axis: the stroke is the gas law of the pressure)."""
    figures, table = drawn[scenario]
    fig = figures["struts"]
    assert len(fig.axes) == len(POSITIONS)
    for k, position in enumerate(POSITIONS):
        seconds = int(table.loc[table["position"] == position, "bottoming_out"].sum())
        panel = fig.axes[k]
        said = panel.get_title(loc="right")
        (stroke,) = [t.get_text() for t in panel.texts if t.get_label() == "_stroke"]
        assert position in stroke and "stroke" in stroke  # the right axis
        assert said == (f"{seconds} s bottoming" if seconds else "no bottoming"), position
    total = int(table["bottoming_out"].sum())
    assert f"bottoming ({total} s)" in _text(fig)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_worst_seconds_figure_names_the_deepest_and_the_highest(drawn, scenario):
    """The title names the position and time of the smallest stroke and of the highest
    g-level of the whole per-second table."""
    figures, table = drawn[scenario]
    words = _text(figures["worst"])
    deepest = table.loc[table["stroke_m"].idxmin()]
    highest = table.loc[table["g_level"].idxmax()]
    when = deepest["time"].strftime("%Y-%m-%d %H:%M:%S")
    if table["bottoming_out"].any():
        said = re.search(r"Deepest bottoming: (\w\w) ([\d.]+) m at ([\d-]+ [\d:]+) UTC", words)
        assert said is not None, words
        assert said[1] == deepest["position"] and said[3] == when
        assert float(said[2]) == pytest.approx(deepest["stroke_m"], abs=5e-5)
    said = re.search(r"Highest g-level: (\w\w) ([\d.]+) g at ([\d-]+ [\d:]+) UTC", words)
    assert said is not None, words
    assert said[1] == highest["position"]
    assert said[3] == highest["time"].strftime("%Y-%m-%d %H:%M:%S")
    assert float(said[2]) == pytest.approx(highest["g_level"], abs=0.005)


def test_the_cycle_figure_marks_the_overloads_and_no_other_load(drawn):
    """The overloading truck's loads over 110 % and 120 % are named in the legend and
    drawn above those lines; the well-loaded truck's figure names none."""
    overload = _text(drawn["overload"][0]["cycles"])
    assert "load over 120 %" in overload and "load over 110 %" in overload
    for scenario in ("haul", "leak"):
        words = _text(drawn[scenario][0]["cycles"])
        assert "load over 110 %" not in words and "load over 120 %" not in words
    fig = drawn["overload"][0]["cycles"]
    payload = fig.axes[0]
    target = next(
        line.get_ydata()[0] for line in payload.get_lines() if line.get_label() == "target 345 t"
    )
    over = [
        np.asarray(line.get_ydata(), float)
        for line in payload.get_lines()
        if line.get_label().startswith("load over 120")
    ]
    assert over and all((y > 1.2 * target).all() for y in over)


def test_the_placement_panel_shows_the_off_centre_loads_off_the_ideal(drawn):
    """The off-centre truck's left (or front) shares stand 0.07-0.10 off the ideal line
    drawn beside them every third cycle; the well-placed truck's stay within 0.04."""

    def worst_offset(scenario: str) -> float:
        panel = drawn[scenario][0]["cycles"].axes[1]
        lines = {line.get_label(): line for line in panel.get_lines()}
        offsets = []
        for share in ("front share", "left share"):
            ideal = next(v for k, v in lines.items() if k.startswith("ideal") and v.get_color()
                         == lines[share].get_color()).get_ydata()[0]  # fmt: skip
            y = np.asarray(lines[share].get_ydata(), float)
            offsets.append(np.nanmax(np.abs(y - ideal)))
        return max(offsets)

    assert worst_offset("off-centre") > 0.06
    assert worst_offset("haul") < 0.04


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_rainflow_legend_puts_the_damage_where_the_load_is(drawn, scenario):
    """The legend's totals are the per-second forces' damage ranking: the rear struts
    carry two thirds of the load, so each rear strut's total is above each front one's."""
    words = _text(drawn[scenario][0]["rainflow"])
    totals = {
        p: float(m[1])
        for p in POSITIONS
        if (m := re.search(rf"{p}: [a-z ]+ \(total ([\d.e+-]+)\)", words))
    }
    assert set(totals) == set(POSITIONS), words
    assert min(totals["LR"], totals["RR"]) > max(totals["LF"], totals["RF"])


def test_the_damage_panels_scale_is_in_their_label_not_over_their_title(drawn):
    """A relative damage index of a few 1e-6 a bin: the ticks read 1, 2, 3 ... and the
    axis label gives the power of ten, with no offset text drawn over the panel's title."""
    fig = drawn["haul"][0]["rainflow"]
    fig.canvas.draw()
    damage_axes = [ax for ax in fig.axes if "where the damage comes from" in ax.get_title()]
    assert len(damage_axes) == 2
    for ax in damage_axes:
        peak = max(float(np.nanmax(s.get_data().values)) for s in ax.patches)
        power = math.floor(math.log10(peak))
        assert power < -2 and ax.get_ylabel().endswith(f"[×1e{power}]")
        assert ax.yaxis.get_offset_text().get_text() == ""
        shown = [float(t.get_text()) for t in ax.get_yticklabels() if t.get_text()]
        assert max(shown) == pytest.approx(ax.get_yticks().max() / 10.0**power)


def test_the_tire_and_stroke_figures_name_the_truck_s_ratings(drawn):
    """The g-level line is at the profile's rated load, the threshold at its S_min."""
    from haulcli.profiles import load_truck

    truck = load_truck("cat-797b")
    figures, _ = drawn["haul"]
    per_g = truck.tire.rated_load_kn / truck.tire.radial_stiffness
    rated = f"rated load (1 g = {truck.tire.rated_load_kn:g} kN a tire, {per_g:.3f} m deflection)"
    assert rated in _text(figures["tires"])
    threshold = f"bottoming threshold {truck.bottoming_threshold_m:g} m"
    assert threshold in _text(figures["stroke-deflection"])
    assert threshold in _text(figures["struts"])


def _line(ax, label: str):
    (line,) = [line for line in ax.get_lines() if line.get_label() == label]
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_tire_figure_s_band_reaches_each_tire_s_highest_load_read_as_a_deflection(
    drawn, scenario
):
    """Each position's panel (all on one g-level scale) reaches that position's highest
    g-level of the per-second table and marks it there; the right axis reads that
    height as the table's deflection at that second (the two are one line)."""
    figures, table = drawn[scenario]
    fig = figures["tires"]
    for k, position in enumerate(POSITIONS):
        ax = fig.axes[k]
        assert ax.get_title().startswith(position)
        mine = table[table["position"] == position]
        _, high = _line(ax, "_max")
        assert np.nanmax(high) == pytest.approx(mine["g_level"].max(), abs=1e-9)
        _, worst = _line(ax, "_worst")
        assert worst[0] == np.nanmax(high) and worst[0] <= ax.get_ylim()[1]
        (right,) = fig.axes[k - k % 2 + 1].child_axes  # the deflection axis of its row
        assert right.get_ylabel() == "tire deflection, rigid ground [m]"
        deflection = right._functions[0](np.array([worst[0]]))[0]
        assert deflection == pytest.approx(mine["tire_deflection_m"].max(), rel=1e-6)
    assert len({ax.get_ylim() for ax in fig.axes}) == 1  # one scale: the panels compare


def test_the_tire_figure_shows_the_overloading_truck_s_tires_over_their_rating(drawn):
    """The overloading truck's tires spend many times the well-loaded truck's time over
    the rated-load line (the means of its loaded hauls stand above it); what is drawn
    over the line is what the per-second table has over 1 g."""
    over = {}
    for scenario in ("haul", "overload"):
        figures, table = drawn[scenario]
        fig = figures["tires"]
        for k, position in enumerate(POSITIONS):
            _, mean = _line(fig.axes[k], "_mean")
            over[scenario, position] = np.count_nonzero(mean > 1.0)
            _, high = _line(fig.axes[k], "_max")
            seconds = int((table.loc[table["position"] == position, "g_level"] > 1.0).sum())
            assert (np.count_nonzero(high > 1.0) > 0) == (seconds > 0)
            assert np.count_nonzero(high > 1.0) <= seconds  # a bin over it holds one at least
    for position in POSITIONS:
        assert over["overload", position] > 4 * over["haul", position] + 10, over


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_stroke_deflection_shading_sits_on_the_model_curve(drawn, scenario):
    """On rigid ground each second is a point of the model curve: the shaded cells of
    each panel hold every usable second of the position, each on the black curve; the
    cells under the threshold line hold the table's bottoming seconds (those across it
    bound them)."""
    figures, table = drawn[scenario]
    fig = figures["stroke-deflection"]
    threshold = 0.025  # the cat-797b profile's S_min
    for k, position in enumerate(POSITIONS):
        ax = fig.axes[k]
        mine = table[table["position"] == position]
        (image,) = ax.images
        counts = np.nan_to_num(np.asarray(image.get_array(), float))
        usable = mine[["stroke_m", "tire_deflection_m"]].notna().all(axis=1)
        assert counts.sum() == usable.sum()
        left, right, bottom, top = image.get_extent()
        rows, cols = counts.shape
        dy, dx = (top - bottom) / rows, (right - left) / cols
        x, y = _line(ax, "_model")
        row, col = np.nonzero(counts)
        assert row.size
        # the curve, densely, in cell units: each shaded cell has it within a cell
        at = np.linspace(0, len(x) - 1, 20 * len(x))
        cx = (np.interp(at, np.arange(len(x)), x) - left) / dx
        cy = (np.interp(at, np.arange(len(y)), y) - bottom) / dy
        apart = np.maximum(
            np.abs(cx[None, :] - (col[:, None] + 0.5)), np.abs(cy[None, :] - (row[:, None] + 0.5))
        ).min(axis=1)
        assert apart.max() <= 1.0, (position, apart.max())
        under = counts[(bottom + (np.arange(rows) + 1) * dy) <= threshold].sum()
        across = counts[(bottom + np.arange(rows) * dy) < threshold].sum()
        seconds = int(mine["bottoming_out"].sum())
        assert under <= seconds <= across, (position, under, seconds, across)
        if position in ("LF", "RF"):
            assert across == 0  # the front struts never come near the threshold


def test_the_fleet_bottoming_and_damage_figures_rank_the_overloading_truck_first(batch):
    """The overloading truck (T2) bottoms and accumulates damage the most: its bars are
    the tallest, its damage line ends highest on the rear struts."""
    tables = build.read_fleet(batch / "fleet")
    made, _ = build.fleet_figures(tables)
    bars = made["bottoming"].axes[0]
    trucks = [t.get_text() for t in bars.get_xticklabels()]
    heights = np.zeros(len(trucks))
    for patch in bars.patches:
        heights[int(round(patch.get_x() + patch.get_width() / 2))] += patch.get_height()
    logs = {str(r["truck_id"]): r for r in tables["logs"]}
    expected = [sum(logs[t][f"bottoming_seconds_{p}"] for p in POSITIONS) for t in trucks]
    assert heights.tolist() == pytest.approx(expected)
    damage = made["damage"]
    truck_of = {
        matplotlib.colors.to_hex(h.get_color()): h.get_label()
        for h in damage.legends[0].legend_handles
    }
    for ax in damage.axes:
        if not ax.get_title().startswith(("LR", "RR")):
            continue
        ends = {
            truck_of[matplotlib.colors.to_hex(line.get_color())]: line.get_ydata()[-1]
            for line in ax.get_lines()
        }
        assert set(ends) == {"T1", "T2", "T3", "T4"}
        assert max(ends, key=lambda t: ends[t]) == "T2", ends


def test_the_validation_figure_counts_the_checks_within_tolerance():
    """Its strip's title is the thesis checks' own count."""
    from haulcli.reports import figures
    from haulcli.thesis import validation_checks

    checks = validation_checks()
    fig = figures.model_validation(checks)
    ok = sum(1 for c in checks if c.ok)
    assert f"every check: {ok} of {len(checks)} within tolerance" in _text(fig)


def test_the_simulation_figure_says_when_the_strut_bottoms_and_when_it_does_not():
    """A 0.3 m bump under a rear strut carrying its tires' rated load (2 x 1040 kN)
    bottoms it, the run's own stroke says when; a 1 cm bump does not, and the figure
    says so."""
    from haulcli.pipeline import simulation
    from haulcli.profiles import load_truck
    from haulcli.reports import figures

    truck = load_truck("cat-797b")
    for height, bottoms in ((0.3, True), (0.01, False)):
        setup = simulation.setup(truck, "LR", 2 * truck.tire.rated_load_kn, False)
        run = simulation.run(setup, api.road_input(bump_m=height))
        table = run.table
        fig = figures.two_mass_run(table, setup.threshold, "run", stop_force=run.stop_force)
        said = fig.axes[1].get_title(loc="right")
        below = np.flatnonzero(table["stroke_m"].to_numpy(float) < setup.threshold)
        if bottoms:
            assert below.size, height
            assert said.startswith(f"bottoms out at {table['time_s'].iloc[below[0]]:.3f} s")
        else:
            assert not below.size and said == "no bottoming"


def test_the_interval_figure_gives_each_position_s_bottoming_intervals(run, tmp_path):
    """A trend export of an overloading truck: each stroke panel says how many of its
    intervals reached the threshold (their minimum stroke below it): the rear struts,
    which carry the overload, do; the front ones do not, and say so."""
    log = tmp_path / "trend.csv"
    api.sample(log, cycles=4, seed=1, layout="trend", scenario="overload")
    assert run("analyze", log, "--out", tmp_path / "out", "-q").exit_code == 0
    paths = LogOutputs(tmp_path / "out", "trend")
    fig = build.figures_of(paths)["intervals"]
    table = pq.read_table(paths.intervals).to_pandas()
    threshold = 0.025  # the cat-797b profile's S_min
    assert f"bottoming threshold {threshold:g} m" in _text(fig)
    counts = {}
    for k, position in enumerate(POSITIONS):
        mine = table[table["position"] == position]
        counts[position] = int((mine["stroke_m_min"] < threshold).sum())
        said = fig.axes[2 * k + 1].get_title(loc="right")
        n = counts[position]
        assert said == (f"{n} interval{'s' if n != 1 else ''} bottoming" if n else "no bottoming")
    assert counts["LR"] and counts["RR"] and not counts["LF"] and not counts["RF"]


def test_the_sweep_figure_names_the_smallest_bump_that_bottoms_the_strut():
    """A sweep of bump height under a rear strut at its tires' rated load: the figure's
    words give the smallest height that bottoms it, between the sweep's last run that
    does not and its first that does; a sweep of small bumps says no run bottoms out."""
    from haulcli.pipeline import simulation
    from haulcli.profiles import load_truck
    from haulcli.reports import figures

    truck = load_truck("cat-797b")
    force = 2 * truck.tire.rated_load_kn
    road = api.road_input(bump_m=0.1)
    for heights, bottoms in (([0.005, 0.01, 0.05, 0.1], True), ([0.002, 0.005], False)):
        found = simulation.sweep(truck, "LR", "bump", heights, road, force=force)
        fig = figures.two_mass_sweep(
            found.rows, found.name, found.unit, truck.bottoming_threshold_m,
            found.threshold, "sweep",
        )  # fmt: skip
        said = fig.axes[0].get_title(loc="right")
        flags = [r["bottoms_out"] for r in found.rows]
        if not bottoms:
            assert not any(flags) and said == "no run bottoms out"
            continue
        first = flags.index(True)
        assert first > 0 and not any(flags[:first])
        value = re.search(r"smallest bump that bottoms the strut: ([\d.]+) m", said)
        assert value is not None, said
        assert heights[first - 1] < float(value[1]) <= heights[first]


@pytest.fixture(scope="module")
def oilsand(tmp_path_factory):
    """A truck on oil sand with known stops: constant strut pressures (a loaded truck
    standing still, then driving, then standing again), 200 s each, every second; its
    oil-sand figure and per-second table."""
    from helpers import wide_log

    folder = tmp_path_factory.mktemp("oilsand")
    n = 600
    moving = (np.arange(n) >= 200) & (np.arange(n) < 400)
    log = wide_log(
        folder / "stops.csv",
        [9000.0, 9100.0, 15000.0, 14800.0],
        n=n,
        extra={"Ground Speed (km/h)": np.where(moving, 12.0, 0.0)},
    )
    api.analyze(log, out=folder, ground="oilsand", seconds="parquet")
    paths = LogOutputs(folder, "stops")
    table = pq.read_table(paths.seconds).to_pandas()
    return build.figures_of(paths)["oilsand"], table, moving


def test_the_oil_sand_figure_s_rut_and_permanent_strain_grow_standing_and_fall_back_moving(
    oilsand,
):
    """What the caption says to look for, on a load held constant: standing, each
    position's rut depth and permanent strain grow second after second; the first second
    the truck moves they fall back to one fresh second's own, and stay there while it
    drives; the next stop starts again from that. The lines are the per-second table's."""
    fig, table, moving = oilsand
    words = _text(fig)
    assert "moving, each second loads fresh ground" in words and "standing, they grow" in words
    panels = np.array(fig.axes).reshape(3, 4)
    for k, position in enumerate(POSITIONS):
        mine = table[table["position"] == position]
        _, rut = _line(panels[2, k], "_mean")
        (permanent,) = [
            np.asarray(line.get_ydata(), float)
            for line in panels[1, k].get_lines()
            if matplotlib.colors.to_hex(line.get_color()) == "#8c564b"
        ]
        # the envelopes keep a rut to the nanometre, a strain to 1e-12
        for plotted, column, kept in (
            (rut, "rut_depth_m", 1e-9),
            (permanent, "ground_strain_permanent", 1e-12),
        ):
            assert plotted == pytest.approx(mine[column].to_numpy(), rel=0, abs=kept)
            first, drive, second = plotted[:200], plotted[200:400], plotted[400:]
            assert np.all(np.diff(first) > 0) and np.all(np.diff(second) > 0), column
            assert drive == pytest.approx(np.full(200, drive[0]))  # fresh ground, each second
            assert drive[0] < first[-1] / 20  # fallen back
            assert second[0] == pytest.approx(first[0])  # a new stop: fresh ground again
        assert not moving[:200].any() and moving[200:400].all()


def test_the_oil_sand_figure_marks_each_highest_second_inside_its_panel(oilsand):
    """Each sinkage and rut panel marks its highest second (named in the legend) at the
    table's largest value, with the whole marker inside the panel (it was clipped at the
    top edge)."""
    fig, table, _ = oilsand
    assert "highest second" in _text(fig)
    panels = np.array(fig.axes).reshape(3, 4)
    for k, position in enumerate(POSITIONS):
        mine = table[table["position"] == position]
        for ax, column in ((panels[0, k], "sinkage_m"), (panels[2, k], "rut_depth_m")):
            _, worst = _line(ax, "_worst")
            assert worst[0] == pytest.approx(mine[column].max(), rel=1e-6)
            bottom, top = ax.get_ylim()
            assert worst[0] + 0.02 * (top - bottom) < top, (position, column)
