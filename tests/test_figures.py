"""The figures as objects: panels, labels with units, series, thresholds, time axes;
drawn from envelopes at any log length; the same bytes on every run."""

from __future__ import annotations

import dataclasses
import types

import matplotlib as mpl
import matplotlib.dates as mdates
import numpy as np
import pytest
from matplotlib.collections import Collection
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from test_envelopes import START, TRUCK, feed, pressures

from haulcli.pipeline import chain, envelopes
from haulcli.profiles import POSITIONS
from haulcli.reports import figures

#: Most points any one artist of a figure may hold.
MOST_POINTS = 5000


@pytest.fixture(scope="module")
def env():
    n = 6000
    seconds = START + np.arange(n, dtype=float)
    return feed(seconds, pressures(n)).with_meta(log="truck7.csv")


@pytest.fixture(scope="module")
def calm():
    """A log without bottoming."""
    n = 600
    seconds = START + np.arange(n, dtype=float)
    return feed(seconds, pressures(n, potholes=())).with_meta(log="calm.csv")


def _texts(fig) -> str:
    return " ".join(t.get_text() for t in fig.findobj(mpl.text.Text))


def _hlines(ax, y) -> list[Line2D]:
    return [
        line
        for line in ax.get_lines()
        if len(line.get_ydata()) == 2 and np.allclose(np.asarray(line.get_ydata(), float), y)
    ]


def _points(artist) -> int:
    if isinstance(artist, Line2D):
        return len(artist.get_xdata())
    if isinstance(artist, Collection):
        return sum(len(p.vertices) for p in artist.get_paths())
    return 0


def test_struts_panels_labels_threshold_and_time_axis(env):
    fig = figures.struts(env)
    axes = np.array(fig.axes).reshape(4, 2)
    for k, p in enumerate(POSITIONS):
        pressure, stroke = axes[k]
        assert pressure.get_ylabel() == f"{p} pressure [MPa]"
        assert stroke.get_ylabel() == f"{p} stroke [m]"
        assert len([line for line in stroke.get_lines() if line.get_label() == "_mean"]) == 1
        assert len(_hlines(stroke, 0.025)) == 1  # the bottoming threshold
        assert len(pressure.collections) == 1  # the min–max band
    assert axes[-1, 0].get_xlabel() == "time (UTC)"
    assert isinstance(axes[-1, 0].xaxis.get_major_formatter(), mdates.ConciseDateFormatter)
    text = _texts(fig)
    assert "truck7.csv" in text and "cat-797b" in text and "UTC" in text
    marks = [line for line in axes[3, 1].get_lines() if line.get_marker() == "v"]
    assert len(marks) == 1 and len(marks[0].get_xdata()) == 1  # the RR pothole's bin
    assert "1 s bottoming" in text and "no bottoming" in text  # RR hit, the others not


def test_struts_on_one_scale_when_the_stroke_is_the_gas_law_of_the_pressure(env):
    """Given the truck whose gas law made the stroke, one panel a position: the pressure
    band, the stroke on the right axis through that law (each tick's stroke is the gas
    law's at the tick's pressure), the bottoming marks at the bins' highest pressure and
    the threshold at its pressure where it is near the band, named where it is not."""
    fig = figures.struts(env, TRUCK)
    assert len(fig.axes) == 4
    for k, p in enumerate(POSITIONS):
        ax = fig.axes[k]
        (right,) = [t.get_text() for t in ax.texts if t.get_label() == "_stroke"]
        assert ax.get_ylabel() == f"{p} pressure [MPa]"
        assert right == f"{p} stroke [m]"
        strut = TRUCK.strut(p)
        at = np.asarray(ax.yaxis.get_minorticklocs(), float)  # the right ticks [MPa]
        assert 3 <= len(at) <= 6
        said = [t.get_text() for t in ax.yaxis.get_ticklabels(minor=True)]
        bottom, top = ax.get_ylim()
        assert ((at >= bottom) & (at <= top)).all()
        stroke = chain.rigid_ground(at * 1e3, strut, TRUCK)["stroke_m"]
        assert said == [f"{v:.{len(said[0].split('.')[1])}f}" for v in stroke]
        # round strokes, each where the gas law puts it: its label is the stroke there
        np.testing.assert_allclose(stroke, [float(v) for v in said], rtol=0, atol=1e-9)
        # the pressure at the threshold, S_a = S_u (P_u / P)^(1/γ) solved for P [MPa]
        ratio = strut.reference_stroke_m / TRUCK.bottoming_threshold_m
        threshold = strut.reference_pressure_kpa * ratio**strut.gamma * 1e-3
        lines = _hlines(ax, threshold)
        texts = [t.get_text() for t in ax.texts if "threshold" in t.get_text()]
        if threshold <= top:
            assert len(lines) == 1 and not texts
        else:
            assert not lines and texts == [f"threshold: {threshold:.3g} MPa, above"]
    marks = [line for line in fig.axes[3].get_lines() if line.get_marker() == "v"]
    assert len(marks) == 1 and len(marks[0].get_xdata()) == 1  # the RR pothole's bin
    peak = env.stats["pressure_kpa"]["max"][env.bottoming[:, 3] > 0, 3] * 1e-3
    np.testing.assert_allclose(marks[0].get_ydata(), peak)
    assert "1 s bottoming" in _texts(fig) and "bottoming threshold 0.025 m" in _texts(fig)
    figures.save(fig)


def test_struts_keep_two_columns_where_the_stroke_is_not_the_gas_law_given(env):
    """A truck charged otherwise than the one that made the envelopes (a log's own
    reference pressure not given), or a truck without a gas law: pressure and stroke
    each in a column, as without a truck."""
    other = dataclasses.replace(
        TRUCK,
        struts={
            p: dataclasses.replace(s, reference_pressure_kpa=s.reference_pressure_kpa * 1.05)
            for p, s in TRUCK.struts.items()
        },
    )
    fluid = types.SimpleNamespace(gas_law=False, strut=TRUCK.strut)  # its stroke NaN
    for truck in (other, fluid, None):
        fig = figures.struts(env, truck)
        assert len(fig.axes) == 8
        assert fig.axes[1].get_ylabel() == "LF stroke [m]"


def test_a_log_without_bottoming_says_so(calm):
    fig = figures.struts(calm)
    assert not [line for ax in fig.axes for line in ax.get_lines() if line.get_marker() == "v"]
    titles = [ax.get_title(loc="right") for ax in np.array(fig.axes).reshape(4, 2)[:, 1]]
    assert titles == ["no bottoming"] * 4
    assert "bottoming (none)" in _texts(fig)
    fig = figures.worst_seconds(calm)
    assert "Smallest stroke (no bottoming)" in _texts(fig)


def test_tires_rated_load_and_units(env):
    """One panel a position, all on one g-level scale, with the rated load at 1 g; the
    right axis reads the same line as the tire deflection on rigid ground (the tire
    force over the radial stiffness: the deflection at 1 g is the rated load over it)."""
    per_g = TRUCK.tire.rated_load_kn / TRUCK.tire.radial_stiffness
    for given in (per_g, None):  # the profile's, or (no profile) the envelopes' own ratio
        fig = figures.tires(env, 1040.0, given)
        axes = np.array(fig.axes).reshape(2, 2)
        for k, p in enumerate(POSITIONS):
            ax = axes.flat[k]
            assert ax.get_title().startswith(p)
            assert len(_hlines(ax, 1.0)) == 1
            assert len([line for line in ax.get_lines() if line.get_label() == "_mean"]) == 1
        assert axes[0, 0].get_ylabel() == "g-level: tire force / rated load [-]"
        for ax in axes[:, 1]:
            (right,) = ax.child_axes
            assert right.get_ylabel() == "tire deflection, rigid ground [m]"
            forward = right._functions[0]
            assert forward(np.array([1.0]))[0] == pytest.approx(per_g, rel=1e-9)
        text = _texts(fig)
        assert f"rated load (1 g = 1040 kN a tire, {per_g:.3f} m deflection)" in text


@pytest.fixture(scope="module")
def oilsand_env():
    """400 s on oil sand, every ground channel drawn at random below 0.01."""
    n = 400
    acc = envelopes.Envelopes(TRUCK, "timestamp", oilsand=True)
    seconds = START + np.arange(n, dtype=float)
    values = {}
    rng = np.random.default_rng(0)
    for k, p in enumerate(POSITIONS):
        v = chain.rigid_ground(pressures(n)[:, k], TRUCK.strut(p), TRUCK)
        for name, _ in envelopes.OILSAND_CHANNELS:
            v[name] = rng.uniform(0, 0.01, n)
        values[p] = v
    acc.update(seconds, np.ones(n, bool), {p: np.ones(n, bool) for p in POSITIONS}, values)
    return acc.result()


def test_oilsand_sinkage_strain_parts_and_rut(oilsand_env):
    fig = figures.oilsand(oilsand_env)
    axes = np.array(fig.axes).reshape(3, 4)
    assert [ax.get_ylabel() for ax in axes[:, 0]] == [
        "sinkage [m]",
        "ground strain [-]",
        "rut depth [m]",
    ]
    for ax in axes[1]:
        assert len(ax.get_lines()) == 3  # elastic, delayed, permanent
    assert "elastic strain" in _texts(fig) and "permanent strain" in _texts(fig)


def test_stroke_against_deflection_has_the_model_curve_and_the_density(env):
    fig = figures.stroke_deflection(env, TRUCK)
    panels = [ax for ax in fig.axes if ax.get_xlabel() == "tire deflection [m]"]
    assert len(panels) == 4
    for k, ax in enumerate(panels):
        # an axle's right strut on its left strut's scale (the same cells): labelled once
        assert ax.get_ylabel() == ("" if k % 2 else "available stroke [m]")
        assert ax.get_ylim() == panels[k - k % 2].get_ylim()
        assert len([i for i in ax.get_children() if isinstance(i, AxesImage)]) == 1
        curve = [line for line in ax.get_lines() if len(line.get_xdata()) > 2]
        assert len(curve) == 1
        assert np.all(np.diff(curve[0].get_ydata()) < 0)  # stroke falls as the tire deflects
        assert len(_hlines(ax, 0.025)) == 1


def test_worst_seconds_are_drawn_at_one_hertz(env):
    fig = figures.worst_seconds(env, 1040.0)
    lines = [line for line in fig.findobj(Line2D) if line.get_label() in POSITIONS]
    assert lines and all(len(line.get_xdata()) == 181 for line in lines)
    assert "Deepest bottoming: RR" in _texts(fig)


def test_cycles_payload_lines_and_per_position_strokes():
    rows = []
    for n in range(6):
        row = {
            "cycle": n,
            "partial": n == 0,
            "payload_t": 300.0 + 20 * n,
            "onboard_payload_t": 300.0,
            "policy": "ok" if n < 4 else "over_110",
            "front_share": 0.34,
            "left_share": 0.5,
            "peak_rack_kn": 100.0,
            "peak_pitch_kn": -800.0,
        }
        row |= {f"min_stroke_m_{p}": 0.05 for p in POSITIONS}
        rows.append(row)
    fig = figures.cycles(rows, {"log": "x.csv", "truck": "cat-797b"}, 345.0, 0.025, 1 / 3, 0.5)
    payload, shares, frame, strokes = fig.axes
    for share in (1.0, 1.1, 1.2):
        assert len(_hlines(payload, share * 345.0)) == 1
    assert payload.get_ylabel() == "payload [t]" and frame.get_ylabel() == "peak force [kN]"
    assert len([line for line in strokes.get_lines() if line.get_label() in POSITIONS]) == 4
    assert strokes.get_xlabel() == "haul cycle"
    for ax in fig.axes:
        assert ax.get_legend() is not None  # outside, on the right


def test_a_two_million_second_log_is_drawn_from_envelopes():
    n = 2_000_000
    seconds = START + np.arange(n, dtype=float)
    rng = np.random.default_rng(2)
    pressure = np.array([12000.0, 11500.0, 17000.0, 16000.0]) + rng.normal(0, 500, (n, 4))
    pressure[1_234_567, 2] = 27500.0
    env = feed(seconds, pressure, chunk=1 << 16).with_meta(log="long.parquet")
    for fig in (figures.struts(env), figures.tires(env), figures.worst_seconds(env)):
        largest = max(_points(a) for a in fig.findobj(lambda a: isinstance(a, Line2D | Collection)))
        assert largest <= MOST_POINTS, largest
    assert "20 min bins" in _texts(figures.struts(env))


def test_times_past_the_year_9999_are_drawn_as_seconds():
    seconds = 3.1e11 + np.arange(300, dtype=float)  # a fuzzed log in the year 11793
    env = feed(seconds, pressures(len(seconds)))
    for fig in (figures.struts(env), figures.worst_seconds(env)):
        figures.save(fig)
        assert fig.axes[-1].get_xlabel() == "time [s since 1970-01-01 UTC]"


def test_seconds_logs_have_a_time_axis_in_hours():
    seconds = np.arange(0, 20000, dtype=float)
    env = feed(seconds, pressures(len(seconds)), kind="seconds")
    fig = figures.struts(env)
    assert fig.axes[-1].get_xlabel() == "time [h]"


def test_fleet_figures():
    fig = figures.fleet_payload(
        [330.0, 350.0, 390.0, 420.0],
        {
            "loads": 4,
            "target_t": 345.0,
            "mean_percent": 108.0,
            "over_110_share": 0.5,
            "over_120": 1,
            "verdict": "fail",
        },
        {"log": "fleet of 2 logs"},
    )
    ax = fig.axes[0]
    assert ax.get_xlabel() == "payload [t]" and ax.get_ylabel() == "loads"
    assert {line.get_label() for line in ax.get_lines()} == {"target", "110 %", "120 %"}
    assert "FAIL" in _texts(fig) and "10/10/20 over 4 loads" in _texts(fig)
    fig = figures.fleet_bottoming({"t1": {"LR": 3}, "t2": {"RR": 1}}, {"log": "fleet"})
    assert len(fig.axes[0].patches) == 8 and fig.axes[0].get_ylabel() == "bottoming [s]"
    rows = [
        {"truck_id": t, "start": f"2024-03-0{d}T06:00:00Z", "charge_ratio_LR": 1.2 - 0.1 * d}
        for t in ("t1", "t2")
        for d in (4, 5, 6)
    ]
    flagged = [{"truck_id": "t2", "position": "LR", "state": "collapsed"}]
    fig = figures.fleet_strut_charge(rows, {"log": "fleet"}, flagged, band=0.2)
    assert fig.axes[2].get_ylabel() == "gas column / RR's [-]"
    # a line a truck, the line of 1, the under-charged and collapsed lines, the mark
    assert len(fig.axes[2].get_lines()) == 2 + 3 + 1
    assert "t2 LR: collapsed" in _texts(fig)


def test_saved_bytes_are_the_same_whatever_the_callers_style(env):
    first = figures.save(figures.tires(env))
    with mpl.rc_context({"lines.linewidth": 4.0, "font.size": 20, "axes.grid": False}):
        second = figures.save(figures.tires(env))
    assert first == second
    assert b"matplotlib" not in first.lower() and first[:8] == b"\x89PNG\r\n\x1a\n"
    svg = figures.save(figures.tires(env), fmt="svg")
    assert svg == figures.save(figures.tires(env), fmt="svg") and b"<dc:date>" not in svg


def test_a_one_bin_peak_shows_and_the_worst_second_is_marked():
    # Seen: a 30 MPa second in 150,000 s drawn in 2 min bins was a pale hairline that
    # the band's fill hid; the figure must show the peak it summarises.
    n = 150_000
    seconds = START + np.arange(n, dtype=float)
    p = pressures(n, potholes=())
    p[70_000, 0] = 30_000.0
    env = feed(seconds, p).with_meta(log="spike.csv")
    fig = figures.struts(env)
    ax_p = np.array(fig.axes).reshape(4, 2)[0, 0]
    top = max(np.nanmax(np.asarray(line.get_ydata(), float)) for line in ax_p.get_lines())
    assert top == pytest.approx(30.0)  # the band's edge is drawn: the spike is a line
    (worst,) = [line for line in ax_p.get_lines() if line.get_label() == "_worst"]
    assert np.asarray(worst.get_ydata(), float)[0] == pytest.approx(30.0)
    assert "worst second" in _texts(fig)


def test_the_oil_sand_figure_says_why_the_rut_falls_back(oilsand_env):
    text = _texts(figures.oilsand(oilsand_env))
    assert "each second loads fresh ground" in text and "fall back" in text


def test_every_worst_second_marker_is_drawn_whole(oilsand_env, env):
    """Seen: the oil-sand figure's sinkage maximum sat on the axes' top, its marker cut
    in half by the clip (the sample log on oil sand). Each marker is drawn whole."""
    from pathlib import Path

    from haulcli.pipeline import envelope_file

    golden = Path(__file__).parent / "golden" / "oilsand" / "cycle.envelopes.parquet"
    sample = envelope_file.read(golden)
    for fig in (figures.oilsand(sample), figures.oilsand(oilsand_env), figures.struts(env)):
        fig.canvas.draw()
        for ax in fig.axes:
            for line in ax.get_lines():
                if line.get_label() != "_worst":
                    continue
                x, y = ax.transData.transform(
                    (np.asarray(line.get_xdata(), float)[0], np.asarray(line.get_ydata())[0])
                )
                radius = line.get_markersize() / 2 * fig.dpi / 72 + line.get_markeredgewidth()
                box = ax.bbox
                inside = box.x0 + radius <= x <= box.x1 - radius
                inside &= box.y0 + radius <= y <= box.y1 - radius
                assert inside or not line.get_clip_on(), ax.get_title()
                assert fig.bbox.y0 < y - radius and y + radius < fig.bbox.y1


def test_pngs_are_compressed_at_a_fast_zlib_level_without_an_alpha_channel(env):
    """zlib's header names its level class (RFC 1950 FLEVEL): 0 for the fastest levels
    (0-1), 2 for the default 6, which encodes these plots about twice as slowly for a
    few per cent less; the figures are opaque, so the PNG is RGB (IHDR colour type 2),
    not RGBA (6), with the pixels matplotlib drew."""
    import io

    from PIL import Image

    fig = figures.worst_seconds(env)
    png = figures.save(fig)
    at = png.index(b"IDAT") + 4
    assert png[at] == 0x78 and png[at + 1] >> 6 == 0
    header = png.index(b"IHDR") + 4
    assert png[header + 9] == 2  # colour type: RGB
    drawn = np.asarray(Image.open(io.BytesIO(png)))
    width, height = fig.get_size_inches() * fig.dpi
    assert drawn.shape == (round(height), round(width), 3)
    assert (drawn[0, 0] == 255).all()  # the white face


def test_figures_are_drawn_with_the_cyclic_collector_held_off(env, monkeypatch):
    import gc

    from haulcli.reports import build

    seen = []
    drawn = figures.struts(env)
    monkeypatch.setattr(build, "log_figures", lambda *a, **k: {"struts": drawn})
    save = figures.save
    monkeypatch.setattr(figures, "save", lambda fig: seen.append(gc.isenabled()) or save(fig))
    assert gc.isenabled()
    images = build.log_images({}, env, None, [], "truck7")
    assert [i.key for i in images] == ["struts"] and seen == [False] and gc.isenabled()
    monkeypatch.setattr(build, "fleet_figures", lambda tables: ({"payload": drawn}, {}))
    images = build.fleet_images({})
    assert [i.key for i in images] == ["payload"] and seen == [False, False] and gc.isenabled()
    with pytest.raises(ValueError), figures.collection_paused():  # nested, then raised
        with figures.collection_paused():
            pass
        assert not gc.isenabled()
        raise ValueError
    assert gc.isenabled()
    gc.disable()
    try:  # a caller's own pause is kept
        with figures.collection_paused():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_log_scaled_labels_are_plain_numbers_not_typeset(env):
    """The density's colour bar reads 1, 10, 100 in plain text (no 10^n run through
    matplotlib's TeX parser), its minor ticks at 2 and 5 times each power of ten."""
    fig = figures.stroke_deflection(env, TRUCK)
    figures.save(fig)
    bar = fig.axes[-1]
    labels = [t.get_text() for t in bar.yaxis.get_ticklabels() if t.get_text()]
    assert "1" in labels and "10" in labels
    assert not any("$" in t.get_text() for t in fig.findobj(mpl.text.Text))
    minor = bar.yaxis.get_minorticklocs()
    mantissa = np.round(minor / 10.0 ** np.floor(np.log10(minor)), 6)
    assert len(minor) and set(mantissa) <= {2.0, 5.0}  # minor ticks at 2 and 5 only


def test_a_figure_from_the_kept_empty_layout_is_the_one_a_new_figure_makes(env, monkeypatch):
    """Each layout's empty figure is made (and drawn, its ticks set up) once a process
    and copied from then on: the figures drawn on the copy are the same bytes as on a
    figure made anew, panel by panel, for the figures that share an axis too."""
    import inspect

    sig = inspect.signature(figures._figure)

    def fresh(*args, **kwargs):
        bound = sig.bind(*args, **kwargs)
        bound.apply_defaults()
        values = dict(bound.arguments)
        share = values.pop("share")
        return figures._blank_figure(*values.values(), **share)

    kept = [figures.save(draw(env)) for draw in (figures.struts, figures.tires)]
    kept.append(figures.save(figures.stroke_deflection(env, TRUCK)))
    assert figures._BLANKS  # the layouts kept
    monkeypatch.setattr(figures, "_figure", fresh)
    anew = [figures.save(draw(env)) for draw in (figures.struts, figures.tires)]
    anew.append(figures.save(figures.stroke_deflection(env, TRUCK)))
    assert kept == anew
