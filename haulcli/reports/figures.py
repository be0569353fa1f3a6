"""The figures of a log and of a fleet: one function a figure, each returning a Figure.

Every figure of a log is drawn from its envelopes (:mod:`haulcli.pipeline.envelopes`:
per-bin min/mean/max, the stroke × deflection histogram, the 1 Hz windows around the
worst seconds) or from its cycle rows, never from the per-second table, so a log of any
length draws in the same time and no line holds more than a few thousand points. Fleet
figures are drawn from the fleet tables. Matplotlib is imported with this module, which
is imported only when a figure is made; no pyplot, no display.

The output is deterministic: one fixed style over matplotlib's defaults (whatever the
user's matplotlibrc), DejaVu Sans (shipped with matplotlib), no creation time or
software version in the files, so two runs write the same bytes.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import functools
import io

import matplotlib as mpl
import matplotlib.dates as mdates
import matplotlib.style
import matplotlib.ticker
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from haulcli.pipeline.envelopes import WINDOW_HALF_S, model_curve
from haulcli.profiles import POSITIONS

#: One colour per position, the same in every figure.
COLORS = {"LF": "#1f77b4", "RF": "#ff7f0e", "LR": "#2ca02c", "RR": "#9467bd"}
#: Thresholds and bottoming, in every figure.
ALARM = "#d62728"
NAMES = {"LF": "left front", "RF": "right front", "LR": "left rear", "RR": "right rear"}
#: Policy verdicts of a load, as coloured in the cycle and fleet figures.
VERDICT_COLORS = {"ok": "#2ca02c", "over_110": "#ff7f0e", "over_120": ALARM}

STYLE = {
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "figure.titlesize": 11.0,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.0,
    "figure.dpi": 100.0,
    "savefig.dpi": 100.0,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "svg.hashsalt": "haulcli",
    "svg.fonttype": "path",
    "pdf.fonttype": 42,
    "path.simplify": True,
    "image.interpolation": "nearest",
    "legend.frameon": False,
}
#: What the figure files must not carry, so two runs give the same bytes.
METADATA = {
    "png": {"Software": None, "Creation Time": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}
UTC = dt.UTC
#: matplotlib's date number of the Unix epoch (its date axis counts days from its own).
_EPOCH_DAYS = float(mdates.date2num(np.datetime64(0, "s")))


@contextlib.contextmanager
def style():
    """matplotlib's built-in defaults (not the user's matplotlibrc) and :data:`STYLE`."""
    with mpl.style.context("default"), mpl.rc_context(STYLE):
        yield


def _styled(function):
    """Draw the figure inside :func:`style`, whatever the caller's rcParams."""

    @functools.wraps(function)
    def draw(*args, **kwargs):
        with style():
            return function(*args, **kwargs)

    return draw


def save(fig: Figure, target=None, fmt: str = "png") -> bytes:
    """The figure's bytes in ``fmt`` (png, svg, pdf), written to ``target`` if given."""
    buffer = io.BytesIO()
    with style():
        fig.savefig(buffer, format=fmt, metadata=METADATA.get(fmt))
    data = buffer.getvalue()
    if target is not None:
        from haulcli.io.writers import atomic_path

        with atomic_path(target) as tmp:
            tmp.write_bytes(data)
    return data


def _figure(
    width: float,
    height: float,
    rows: int,
    cols: int,
    top: float = 0.95,
    bottom: float = 1.0,
    left: float = 0.8,
    right: float = 0.25,
    hspace: float = 0.35,
    wspace: float = 0.3,
    **share,
):
    """A figure of ``rows`` × ``cols`` panels with fixed margins in inches (room for the
    title above and the legend below): a fixed layout, fast to draw and the same at any
    data."""
    fig = Figure(figsize=(width, height))
    grid = fig.add_gridspec(
        rows,
        cols,
        left=left / width,
        right=1 - right / width,
        top=1 - top / height,
        bottom=bottom / height,
        hspace=hspace,
        wspace=wspace,
    )
    axes = grid.subplots(squeeze=False, **share)
    return fig, axes


# -- time axes -------------------------------------------------------------------------


class _Clock:
    """How a log's times are drawn: UTC dates, or seconds (hours on a long log)."""

    #: The times matplotlib can draw as dates (years 1 to 9999). [s]
    DRAWABLE = (-62_135_596_800.0, 253_402_300_799.0)

    def __init__(self, time_kind: str, first: float, last: float):
        low, high = self.DRAWABLE
        self.stamps = time_kind == "timestamp"
        self.dates = self.stamps and low < first <= last < high
        span = (last - first) if np.isfinite(last - first) else 0.0
        self.scale = 3600.0 if not self.dates and span > 3 * 3600 else 1.0

    def x(self, seconds) -> np.ndarray:
        seconds = np.asarray(seconds, dtype=float)
        if self.dates:
            return seconds / 86400.0 + _EPOCH_DAYS
        return seconds / self.scale

    def axis(self, ax, label: bool = True) -> None:
        if self.dates:
            locator = mdates.AutoDateLocator(tz=UTC, minticks=3, maxticks=8)
            formatter = mdates.ConciseDateFormatter(
                locator,
                tz=UTC,
                formats=["%Y", "%Y-%m", "%m-%d", "%H:%M", "%H:%M", "%H:%M:%S"],
                zero_formats=["", "%Y", "%Y-%m", "%m-%d", "%H:%M", "%H:%M"],
                offset_formats=["", "%Y", "%Y-%m", "%Y-%m-%d", "%Y-%m-%d", "%Y-%m-%d %H:%M"],
                show_offset=True,
            )
            ax.xaxis.set_major_locator(locator)
            ax.xaxis.set_major_formatter(formatter)
            if label:
                ax.set_xlabel("time (UTC)")
        elif label:
            unit = "h" if self.scale == 3600.0 else "s"
            since = " since 1970-01-01 UTC" if self.stamps else ""
            ax.set_xlabel(f"time [{unit}{since}]")

    def text(self, seconds: float) -> str:
        if not self.stamps:
            return f"{seconds:g} s"
        stamp = np.datetime64(int(round(seconds)), "s").astype(str)
        return stamp.replace("T", " ") + " UTC"


def _gapped(seconds, step: float, *arrays):
    """The arrays with a NaN row where the seconds jump by more than ``step`` (a gap in
    the log), so no line is drawn across it."""
    seconds = np.asarray(seconds, dtype=float)
    breaks = np.flatnonzero(np.diff(seconds) > 1.5 * step) + 1
    if not len(breaks):
        return (seconds, *arrays)
    out = [np.insert(seconds, breaks, np.nan)]
    for array in arrays:
        out.append(np.insert(np.asarray(array, dtype=float), breaks, np.nan, axis=0))
    return tuple(out)


def _resolution(width_s: int) -> str:
    if width_s == 1:
        return "every second"
    for size, unit in ((86400, "d"), (3600, "h"), (60, "min")):
        if width_s % size == 0:
            return f"{width_s // size} {unit} bins (band: min–max, line: mean)"
    return f"{width_s} s bins (band: min–max, line: mean)"


def _label(meta: dict) -> str:
    parts = [meta.get("log"), f"truck {meta['truck']}" if meta.get("truck") else None]
    if meta.get("truck_id"):
        parts.insert(1, str(meta["truck_id"]))
    return " · ".join(p for p in parts if p)


def _title(fig: Figure, what: str, env=None, meta: dict | None = None, note: str = ""):
    meta = meta if meta is not None else (env.meta if env is not None else {})
    lines = [what, _label(meta)]
    if env is not None and not env.empty:
        clock = _Clock(env.time_kind, env.first, env.last)
        lines[1] += f" · {clock.text(env.first)} to {clock.text(env.last)}"
        note = note or _resolution(env.width_s)
    height = fig.get_size_inches()[1]
    fig.text(0.01, 1 - 0.12 / height, lines[0], ha="left", va="top", fontsize=11, fontweight="bold")
    rest = "\n".join(line for line in [lines[1], note] if line)
    fig.text(0.01, 1 - 0.36 / height, rest, ha="left", va="top", fontsize=8.5, color="0.25")


def _legend(fig: Figure, handles, ncols: int | None = None) -> None:
    """The figure's legend below its panels, outside the data."""
    fig.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, 0.0),
        ncols=ncols or len(handles),
        handlelength=1.8,
        columnspacing=1.4,
    )


def _position_handles() -> list:
    return [Line2D([], [], color=COLORS[p], lw=1.6, label=f"{p} {NAMES[p]}") for p in POSITIONS]


def _band(ax, clock, env, channel, k, scale=1.0, color=None):
    """One position's min–max band and mean line of a channel over the log."""
    stats = env.stats[channel]
    x, low, mean, high = _gapped(
        env.start + env.width_s / 2.0,
        env.width_s,
        stats["min"][:, k] * scale,
        stats["mean"][:, k] * scale,
        stats["max"][:, k] * scale,
    )
    x = clock.x(x)
    color = color or COLORS[POSITIONS[k]]
    if env.width_s > 1:
        ax.fill_between(x, low, high, color=color, alpha=0.25, lw=0, label="_band")
    ax.plot(x, mean, color=color, lw=0.9, label="_mean")


def _no_data(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.35")


# -- the figures of one log --------------------------------------------------------------


@_styled
def struts(env) -> Figure:
    """Strut pressure and available stroke of each position over the log: min–max bands
    and means, the bottoming threshold, and the bins with bottoming seconds marked."""
    fig, axes = _figure(10.5, 9.5, 4, 2, top=0.95, bottom=1.05, hspace=0.45, sharex=True)
    clock = _Clock(env.time_kind, env.first, env.last)
    total = int(env.bottoming.sum())
    for k, p in enumerate(POSITIONS):
        ax_p, ax_s = axes[k]
        if env.empty or not env.samples[:, k].any():
            _no_data(ax_p, f"{p}: no usable seconds")
            _no_data(ax_s, f"{p}: no usable seconds")
            continue
        _band(ax_p, clock, env, "pressure_kpa", k, scale=1e-3)
        _band(ax_s, clock, env, "stroke_m", k)
        ax_s.axhline(env.threshold_m, color=ALARM, ls="--", lw=1.0)
        hit = env.bottoming[:, k] > 0
        if hit.any():
            centre = env.start[hit] + env.width_s / 2.0
            ax_s.plot(
                clock.x(centre),
                env.stats["stroke_m"]["min"][hit, k],
                ls="none",
                marker="v",
                ms=5,
                color=ALARM,
            )
            seconds = int(env.bottoming[:, k].sum())
            note = f"{seconds} s bottoming"
        else:
            note = "no bottoming"
        ax_s.set_title(note, loc="right", fontsize=8, color=ALARM if hit.any() else "0.3")
        ax_p.set_ylabel(f"{p} pressure [MPa]")
        ax_s.set_ylabel(f"{p} stroke [m]")
        ax_s.set_ylim(bottom=0)
    axes[0, 0].set_title("strut pressure")
    axes[0, 1].set_title("available stroke")
    for ax in axes[-1]:
        clock.axis(ax)
    _title(fig, "Strut pressure and available stroke", env)
    handles = _position_handles() + [
        Line2D([], [], color=ALARM, ls="--", label=f"bottoming threshold {env.threshold_m:g} m"),
        Line2D(
            [],
            [],
            color=ALARM,
            ls="none",
            marker="v",
            label=f"bottoming ({total} s)" if total else "bottoming (none)",
        ),
    ]
    _legend(fig, handles, ncols=3)
    return fig


@_styled
def tires(env, rated_load_kn: float | None = None) -> Figure:
    """Tire deflection and g-level of each position over the log, with the rated load."""
    fig, axes = _figure(10.5, 9.5, 4, 2, top=0.95, bottom=1.05, hspace=0.45, sharex=True)
    clock = _Clock(env.time_kind, env.first, env.last)
    for k, p in enumerate(POSITIONS):
        ax_d, ax_g = axes[k]
        if env.empty or not env.samples[:, k].any():
            _no_data(ax_d, f"{p}: no usable seconds")
            _no_data(ax_g, f"{p}: no usable seconds")
            continue
        _band(ax_d, clock, env, "tire_deflection_m", k)
        _band(ax_g, clock, env, "g_level", k)
        ax_g.axhline(1.0, color=ALARM, ls="--", lw=1.0)
        ax_d.set_ylabel(f"{p} deflection [m]")
        ax_g.set_ylabel(f"{p} g-level [-]")
        ax_d.set_ylim(bottom=0)
        ax_g.set_ylim(bottom=0)
    axes[0, 0].set_title("tire deflection (rigid ground)")
    axes[0, 1].set_title("g-level: tire force / rated load")
    for ax in axes[-1]:
        clock.axis(ax)
    _title(fig, "Tire deflection and g-level", env)
    rated = f" = {rated_load_kn:g} kN a tire" if rated_load_kn else ""
    handles = _position_handles() + [
        Line2D([], [], color=ALARM, ls="--", label=f"rated load (1 g{rated})")
    ]
    _legend(fig, handles, ncols=5)
    return fig


#: The parts of the ground strain, as drawn.
STRAIN_PARTS = (
    ("ground_strain_elastic", "elastic", "#1f77b4"),
    ("ground_strain_delayed", "delayed elastic", "#ff7f0e"),
    ("ground_strain_permanent", "permanent", "#8c564b"),
)


@_styled
def oilsand(env) -> Figure:
    """On oil sand, per position: sinkage, the ground strain in its elastic, delayed and
    permanent parts (bin means), and the rut depth."""
    fig, axes = _figure(
        11.5, 8.0, 3, 4, top=1.05, bottom=1.0, wspace=0.12, hspace=0.3, sharex=True, sharey="row"
    )
    clock = _Clock(env.time_kind, env.first, env.last)
    for k, p in enumerate(POSITIONS):
        ax_s, ax_e, ax_r = axes[:, k]
        ax_s.set_title(f"{p} {NAMES[p]}")
        if env.empty or not env.samples[:, k].any():
            for ax in axes[:, k]:
                _no_data(ax, "no usable seconds")
            continue
        _band(ax_s, clock, env, "sinkage_m", k, color="0.3")
        for channel, _, color in STRAIN_PARTS:
            x, mean = _gapped(
                env.start + env.width_s / 2.0, env.width_s, env.stats[channel]["mean"][:, k]
            )
            ax_e.plot(clock.x(x), mean, color=color, lw=1.0)
        _band(ax_r, clock, env, "rut_depth_m", k, color="#8c564b")
        for ax in (ax_s, ax_e, ax_r):
            ax.set_ylim(bottom=0)
    axes[0, 0].set_ylabel("sinkage [m]")
    axes[1, 0].set_ylabel("ground strain [-]")
    axes[2, 0].set_ylabel("rut depth [m]")
    for ax in axes[-1]:
        clock.axis(ax)
    _title(fig, "Oil sand: sinkage, ground strain and rut depth", env)
    binned = env.width_s > 1  # at one second a bin's min, mean and max are one value
    handles = [
        Line2D([], [], color=color, lw=1.6, label=f"{label} strain" + (" (mean)" * binned))
        for _, label, color in STRAIN_PARTS
    ]
    if binned:
        handles.append(Patch(color="0.3", alpha=0.3, label="min–max band"))
    _legend(fig, handles)
    return fig


@_styled
def stroke_deflection(env, truck=None) -> Figure:
    """Available stroke against tire deflection per position: the model curve (thesis
    Fig. 3.14, from :func:`haulcli.chain.rigid_ground` over a pressure sweep) and the
    log's seconds as a density over it."""
    fig, axes = _figure(10.5, 8.5, 2, 2, top=0.95, bottom=0.75, right=1.3, hspace=0.4, wspace=0.25)
    axes = axes.ravel()
    image = None
    peak = max((int(h.max()) for h in env.histograms.values()), default=0)
    for k, p in enumerate(POSITIONS):
        ax = axes[k]
        grid, counts = env.grids[p], env.histograms[p]
        ax.set_title(f"{p} {NAMES[p]}")
        if counts.any():
            shown = np.where(counts > 0, counts, np.nan)
            image = ax.imshow(
                shown,
                origin="lower",
                extent=(0, grid.deflection_max_m, 0, grid.stroke_max_m),
                aspect="auto",
                cmap="viridis",
                norm=LogNorm(vmin=1, vmax=max(peak, 2)),
            )
        else:
            _no_data(ax, "no usable seconds")
        if truck is not None:
            curve = model_curve(truck, p)
            ax.plot(curve["tire_deflection_m"], curve["stroke_m"], color="black", lw=1.0)
        ax.axhline(env.threshold_m, color=ALARM, ls="--", lw=1.0)
        ax.set_xlim(0, grid.deflection_max_m)
        ax.set_ylim(0, grid.stroke_max_m)
        ax.set_xlabel("tire deflection [m]")
        ax.set_ylabel("available stroke [m]")
        ax.grid(alpha=0.25)
    if image is not None:
        # In the right margin, clear of the right panels' tick labels.
        width, height = fig.get_size_inches()
        cax = fig.add_axes([1 - 1.0 / width, 0.2, 0.14 / width, 0.6])
        bar = fig.colorbar(image, cax=cax)
        bar.set_label("seconds of the log in the cell")
    note = "the model on rigid ground; shading: how many seconds of the log sit there"
    if truck is None:
        note = "the truck profile could not be read: no model curve; shading: seconds of the log"
    _title(fig, "Available stroke against tire deflection (thesis Fig. 3.14)", env, note=note)
    handles = [
        Line2D([], [], color="black", lw=1.2, label="model curve (pressure sweep)"),
        Line2D([], [], color=ALARM, ls="--", label=f"bottoming threshold {env.threshold_m:g} m"),
    ]
    _legend(fig, handles)
    return fig


#: The worst-second windows, as titled.
WINDOW_TITLES = {
    "min_stroke": "Smallest available stroke",
    "max_g_level": "Highest g-level",
}


@_styled
def worst_seconds(env, rated_load_kn: float | None = None) -> Figure:
    """The full 1 Hz seconds around the deepest bottoming (smallest stroke) and the
    highest g-level: stroke and g-level of every position, the worst seconds marked. One
    panel pair when both fall in the same stretch of the log."""
    names = [n for n in WINDOW_TITLES if n in env.windows]
    if len(names) == 2:
        a, b = (env.windows[n] for n in names)
        if abs(a.at - b.at) <= WINDOW_HALF_S / 3:
            names = names[:1]
    fig, axes = _figure(10.5, 7.0, 2, max(len(names), 1), top=1.35, bottom=1.05, hspace=0.12)
    if not names:
        for ax in axes.ravel():
            _no_data(ax, "no usable seconds")
    for col, name in enumerate(names):
        window = env.windows[name]
        clock = _Clock(env.time_kind, window.seconds[0], window.seconds[-1])
        ax_s, ax_g = axes[:, col]
        ax_s.sharex(ax_g)
        for k, p in enumerate(POSITIONS):
            x, stroke, g = _gapped(
                window.seconds, 1.0, window.values["stroke_m"][:, k], window.values["g_level"][:, k]
            )
            ax_s.plot(clock.x(x), stroke, color=COLORS[p], lw=1.0, marker=".", ms=2, label=p)
            ax_g.plot(clock.x(x), g, color=COLORS[p], lw=1.0, marker=".", ms=2, label=p)
        marked = [w for w in env.windows.values() if len(names) == 1 or w is window]
        titles = []
        for w in marked:
            for ax in (ax_s, ax_g):
                ax.axvline(clock.x(w.at), color="0.4", lw=0.8, ls=":")
            titles.append(_worst_title(env, w, clock))
        ax_s.axhline(env.threshold_m, color=ALARM, ls="--", lw=1.0, label="threshold")
        ax_g.axhline(1.0, color=ALARM, ls="--", lw=1.0, label="rated load")
        ax_s.set_ylim(bottom=0)
        ax_g.set_ylim(bottom=0)
        ax_s.set_ylabel("available stroke [m]")
        ax_g.set_ylabel("g-level [-]")
        ax_s.set_title("\n".join(titles), fontsize=9)
        clock.axis(ax_g)
        ax_s.tick_params(labelbottom=False)
    _title(
        fig,
        "The worst seconds at 1 Hz",
        env,
        note=f"every second within {WINDOW_HALF_S} s of the worst one",
    )
    rated = f" = {rated_load_kn:g} kN a tire" if rated_load_kn else ""
    handles = _position_handles() + [
        Line2D([], [], color=ALARM, ls="--", label=f"threshold {env.threshold_m:g} m / 1 g{rated}"),
        Line2D([], [], color="0.4", ls=":", label="worst second"),
    ]
    _legend(fig, handles, ncols=3)
    return fig


def _worst_title(env, window, clock) -> str:
    if window.name == "min_stroke":
        what = (
            "Deepest bottoming"
            if window.value < env.threshold_m
            else "Smallest stroke (no bottoming)"
        )
        value = f"{window.value:.4f} m"
    else:
        what, value = "Highest g-level", f"{window.value:.2f} g"
    return f"{what}: {window.position} {value} at {clock.text(window.at)}"


# -- per cycle ---------------------------------------------------------------------------


def _values(rows, key) -> np.ndarray:
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows])


@_styled
def cycles(
    rows: list[dict],
    meta: dict,
    target_t: float,
    threshold_m: float,
    ideal_front: float | None = None,
    ideal_left: float | None = None,
) -> Figure:
    """Per haul cycle: payload against the 10/10/20 lines, load shares, peak rack and
    pitch, and the smallest available stroke of each position."""
    fig, axes = _figure(10.5, 10.0, 4, 1, top=0.95, bottom=0.6, right=2.3, hspace=0.45, sharex=True)
    axes = axes[:, 0]
    number = _values(rows, "cycle")
    size = 6.0 if len(rows) <= 60 else 3.0 if len(rows) <= 400 else 1.5
    _payload_panel(axes[0], rows, number, size, target_t)
    _shares_panel(axes[1], rows, number, size, ideal_front, ideal_left)
    _frame_panel(axes[2], rows, number, size)
    _strokes_panel(axes[3], rows, number, size, threshold_m)
    for ax in axes:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    _title(
        fig,
        "Haul cycles",
        meta=meta,
        note=f"{len(rows)} cycles; hollow markers: partial cycles (the log began or ended "
        "inside them)",
    )
    return fig


def _payload_panel(ax, rows: list[dict], number, size: float, target_t: float) -> None:
    """Each cycle's payload, coloured by its verdict, against the 10/10/20 lines."""
    many = len(rows) > 60
    partial = np.array([bool(r.get("partial")) for r in rows])
    payload = _values(rows, "payload_t")
    for verdict, color in VERDICT_COLORS.items():
        pick = np.array([r.get("policy") == verdict for r in rows])
        for part, face, what in ((~partial, color, ""), (partial, "none", ", partial")):
            chosen = pick & part
            if chosen.any():
                ax.plot(
                    number[chosen],
                    payload[chosen],
                    ls="none",
                    marker="o",
                    ms=size,
                    mfc=face,
                    mec=color,
                    label=f"load {verdict.replace('_', ' ')} %{what}"
                    if verdict != "ok"
                    else f"load ok{what}",
                )
    onboard = _values(rows, "onboard_payload_t")
    if np.isfinite(onboard).any():
        ax.plot(
            number,
            onboard,
            ls="none",
            marker="_",
            ms=2 * size,
            mew=1.5 if not many else 0.8,
            color="0.3",
            label="on-board payload",
        )
    for share, ls, label in (
        (1.0, "-", f"target {target_t:g} t"),
        (1.1, "--", "110 %"),
        (1.2, ":", "120 %"),
    ):
        ax.axhline(
            share * target_t, color=ALARM if share > 1 else "0.2", ls=ls, lw=1.0, label=label
        )
    if not np.isfinite(payload).any():
        _no_data(ax, "no load read in these cycles")
    ax.set_ylabel("payload [t]")
    ax.set_title("payload against the 10/10/20 policy")


def _shares_panel(ax, rows, number, size, ideal_front, ideal_left) -> None:
    """Front and left shares of the loaded strut force, with the ideal ones."""
    for key, color, ideal, label in (
        ("front_share", "#1f77b4", ideal_front, "front share"),
        ("left_share", "#ff7f0e", ideal_left, "left share"),
    ):
        ax.plot(
            number,
            _values(rows, key),
            ls="none",
            marker="s",
            ms=size * 0.8,
            color=color,
            label=label,
        )
        if ideal is not None:
            ax.axhline(ideal, color=color, ls="--", lw=0.9, label=f"ideal {ideal:.3g}")
    ax.set_ylabel("share of load [-]")
    ax.set_title("load placement: front and left shares of the loaded strut force")


def _frame_panel(ax, rows, number, size) -> None:
    """Each cycle's peak rack and pitch."""
    for key, color, label in (
        ("peak_rack_kn", "#17becf", "peak rack"),
        ("peak_pitch_kn", "#e377c2", "peak pitch"),
    ):
        ax.plot(
            number,
            _values(rows, key),
            ls="none",
            marker="D",
            ms=size * 0.7,
            color=color,
            label=label,
        )
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_ylabel("peak force [kN]")
    ax.set_title("frame: rack (LF+RR)−(RF+LR) and pitch (LF+RF)−(LR+RR)")


def _strokes_panel(ax, rows, number, size, threshold_m) -> None:
    """Each position's smallest available stroke in the cycle, with the bottoming line."""
    many = len(rows) > 60
    for p in POSITIONS:
        ax.plot(
            number,
            _values(rows, f"min_stroke_m_{p}"),
            ls="none" if many else "-",
            marker="o",
            ms=min(size, 3.0),
            color=COLORS[p],
            lw=0.7,
            label=p,
        )
    ax.axhline(
        threshold_m, color=ALARM, ls="--", lw=1.0, zorder=1.5, label=f"bottoming {threshold_m:g} m"
    )  # under the points, so a cycle that bottomed shows
    ax.set_ylim(bottom=0)
    ax.set_ylabel("min stroke [m]")
    ax.set_title("smallest available stroke in the cycle")
    ax.set_xlabel("haul cycle")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    if len(number) and np.isfinite(number).any():
        ax.set_xlim(np.nanmin(number) - 0.6, np.nanmax(number) + 0.6)


# -- the fleet ---------------------------------------------------------------------------


def _verdict_text(policy: dict) -> str:
    if not policy.get("loads"):
        return "no loads: no verdict"
    checks = [
        (policy["mean_percent"] <= 100, f"mean {policy['mean_percent']:.1f} % of target (≤ 100 %)"),
        (
            policy["over_110_share"] <= 0.10,
            f"{100 * policy['over_110_share']:.1f} % of loads over 110 % (≤ 10 %)",
        ),
        (policy["over_120"] == 0, f"{policy['over_120']} loads over 120 % (none)"),
    ]
    lines = [f"{'pass' if good else 'FAIL'}: {text}" for good, text in checks]
    verdict = str(policy.get("verdict") or "-").upper()
    return f"10/10/20 over {policy['loads']} loads: {verdict}\n" + "\n".join(lines)


@_styled
def fleet_payload(loads, policy: dict, meta: dict) -> Figure:
    """The fleet's loads as a histogram against the target, 110 % and 120 %, with the
    10/10/20 verdict and each clause."""
    fig, axes = _figure(10.5, 5.5, 1, 1, top=0.95, bottom=1.05, right=3.3)
    ax = axes[0, 0]
    loads = np.asarray([x for x in loads if x is not None and np.isfinite(x)], dtype=float)
    target = float(policy["target_t"])
    if len(loads):
        low = min(loads.min(), 0.7 * target)
        high = max(loads.max(), 1.3 * target)
        step = target * 0.01
        edges = np.arange(np.floor(low / step) * step, high + 2 * step, step)
        counts, _ = np.histogram(loads, edges)
        colors = [
            VERDICT_COLORS["over_120"]
            if e >= 1.2 * target
            else VERDICT_COLORS["over_110"]
            if e >= 1.1 * target
            else "#4c72b0"
            for e in edges[:-1]
        ]
        ax.bar(
            edges[:-1], counts, width=step, align="edge", color=colors, edgecolor="white", lw=0.3
        )
    else:
        _no_data(ax, "no loads in the fleet's cycles")
    for share, ls, label in ((1.0, "-", "target"), (1.1, "--", "110 %"), (1.2, ":", "120 %")):
        ax.axvline(share * target, color="0.2" if share == 1 else ALARM, ls=ls, lw=1.2, label=label)
    ax.set_xlabel("payload [t]")
    ax.set_ylabel("loads")
    ax.text(
        1.01, 1.0, _verdict_text(policy), transform=ax.transAxes, va="top", ha="left", fontsize=8.5
    )
    _title(
        fig,
        "Fleet payload against the 10/10/20 policy",
        meta=meta,
        note=f"1 % of target ({target * 0.01:g} t) bins; the verdict counts each load once",
    )
    _legend(
        fig,
        [
            Patch(color="#4c72b0", label="loads ≤ 110 %"),
            Patch(color=VERDICT_COLORS["over_110"], label="110–120 %"),
            Patch(color=VERDICT_COLORS["over_120"], label="> 120 %"),
            Line2D([], [], color="0.2", label=f"target {target:g} t"),
            Line2D([], [], color=ALARM, ls="--", label="110 %"),
            Line2D([], [], color=ALARM, ls=":", label="120 %"),
        ],
    )
    return fig


@_styled
def fleet_bottoming(per_truck: dict, meta: dict) -> Figure:
    """Bottoming seconds of each truck and position (a grouped bar a truck); a fleet
    without bottoming says so."""
    trucks = list(per_truck)
    fig, axes = _figure(10.5, 5.0, 1, 1, top=0.95, bottom=1.3 if len(trucks) > 8 else 1.0)
    ax = axes[0, 0]
    totals = np.array([[per_truck[t].get(p, 0) or 0 for p in POSITIONS] for t in trucks], float)
    if not len(trucks) or not totals.sum():
        ax.set_xticks([])
        ax.set_yticks([])
        _no_data(ax, f"no bottoming: no strut went below the threshold in {len(trucks)} trucks")
    else:
        x = np.arange(len(trucks))
        width = 0.8 / len(POSITIONS)
        for k, p in enumerate(POSITIONS):
            ax.bar(x + (k - 1.5) * width, totals[:, k], width=width, color=COLORS[p])
        ax.set_xticks(
            x,
            trucks,
            rotation=45 if len(trucks) > 8 else 0,
            ha="right" if len(trucks) > 8 else "center",
        )
        ax.set_ylabel("bottoming [s]")
        ax.set_xlabel("truck")
        ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    _title(fig, "Bottoming seconds per truck and position", meta=meta)
    _legend(fig, [Patch(color=COLORS[p], label=f"{p} {NAMES[p]}") for p in POSITIONS])
    return fig


@_styled
def fleet_empty_stroke(rows: list[dict], meta: dict, threshold_m: float | None = None) -> Figure:
    """Each strut's empty-truck available stroke cycle after cycle, one line a truck: a
    strut losing gas shows as a falling line."""
    fig, axes = _figure(10.5, 8.0, 2, 2, top=0.95, bottom=1.2, hspace=0.3, sharex=True)
    axes = axes.ravel()
    trucks = sorted({str(r.get("truck_id")) for r in rows})
    palette = mpl.colormaps["tab10"]
    dates = any(isinstance(r.get("start"), str) for r in rows)
    clock = _Clock("timestamp" if dates else "seconds", 0.0, 0.0)
    handles = []
    for n, truck in enumerate(trucks):
        color = palette(n % 10)
        mine = [r for r in rows if str(r.get("truck_id")) == truck]
        when = clock.x(np.array([_seconds(r.get("start")) for r in mine]))
        order = np.argsort(when, kind="stable")
        for k, p in enumerate(POSITIONS):
            y = _values(mine, f"empty_stroke_m_{p}")[order]
            ok = np.isfinite(y)
            axes[k].plot(when[order][ok], y[ok], marker="o", ms=3, lw=0.8, color=color)
        handles.append(Line2D([], [], color=color, marker="o", ms=3, label=truck))
    for k, p in enumerate(POSITIONS):
        ax = axes[k]
        ax.set_title(f"{p} {NAMES[p]}")
        ax.set_ylabel("empty stroke [m]")
        if not rows:
            _no_data(ax, "no cycles")
        if threshold_m is not None:
            ax.axhline(threshold_m, color=ALARM, ls="--", lw=1.0)
        ax.set_ylim(bottom=0)
    for ax in axes[2:]:
        clock.axis(ax)
    _title(
        fig,
        "Empty-truck available stroke per strut, cycle after cycle",
        meta=meta,
        note="struts lose stroke as gas leaks: a falling line is a strut to recharge",
    )
    if len(handles) > 12:
        handles = handles[:12] + [Line2D([], [], color="none", label=f"+{len(trucks) - 12}")]
    if threshold_m is not None:
        handles.append(Line2D([], [], color=ALARM, ls="--", label=f"bottoming {threshold_m:g} m"))
    _legend(fig, handles, ncols=min(len(handles), 7) or 1)
    return fig


def _seconds(value) -> float:
    """A cycle's start as seconds: ISO text (UTC) or a number."""
    if value is None:
        return np.nan
    if isinstance(value, str):
        text = value.rstrip("Z")
        try:
            stamp = np.datetime64(text, "ms")
        except ValueError:
            return np.nan
        return stamp.astype("int64") / 1000.0
    if hasattr(value, "timestamp"):
        return float(value.timestamp())
    return float(value)
