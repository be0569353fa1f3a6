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
import gc
import io
import math
import pickle
import threading
from typing import TYPE_CHECKING, Any

import matplotlib as mpl
import matplotlib.dates as mdates
import matplotlib.style
import matplotlib.ticker
import numpy as np
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from haulcli.contract.text import percent_against
from haulcli.pipeline import chain
from haulcli.pipeline.envelopes import CURVE_MAX_KPA, WINDOW_HALF_S, model_curve
from haulcli.pipeline.policy import COLLAPSED_RATIO, PARTNER
from haulcli.profiles import POSITIONS

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.typing import RcKeyType

#: One colour per position, the same in every figure.
COLORS = {"LF": "#1f77b4", "RF": "#ff7f0e", "LR": "#2ca02c", "RR": "#9467bd"}
#: Thresholds and bottoming, in every figure.
ALARM = "#d62728"
NAMES = {"LF": "left front", "RF": "right front", "LR": "left rear", "RR": "right rear"}
#: Policy verdicts of a load, as coloured in the cycle and fleet figures.
VERDICT_COLORS = {"ok": "#2ca02c", "over_110": "#ff7f0e", "over_120": ALARM}

STYLE: dict[RcKeyType, Any] = {
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans"],
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    # a title at a fixed height over its panel: matplotlib otherwise measures every
    # tick label of the panel to place it (a quarter of the drawing time)
    "axes.titley": 1.0,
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
    # glyphs drawn as the font has them: no pass of FreeType's auto-hinter over each
    "text.hinting": "no_hinting",
    "image.interpolation": "nearest",
    "legend.frameon": False,
}
#: What the figure files must not carry, so two runs give the same bytes.
METADATA = {
    "png": {"Software": None, "Creation Time": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}
#: zlib's level for a figure's PNG: on these flat-coloured plots within a few per cent of
#: the default level 6's size (3 %), at half its encoding time.
PNG_COMPRESS_LEVEL = 1
UTC = dt.UTC
#: The steps of a value axis's ticks (matplotlib's own).
Y_STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)
#: matplotlib's date number of the Unix epoch (its date axis counts days from its own).
_EPOCH_DAYS = float(mdates.date2num(np.datetime64(0, "s")))


@contextlib.contextmanager
def style():
    """matplotlib's built-in defaults (not the user's matplotlibrc) and :data:`STYLE`."""
    with mpl.style.context("default"), mpl.rc_context(STYLE):
        yield


_PAUSE_LOCK = threading.Lock()
_PAUSES = [0, False]  # callers inside collection_paused(); whether the collector was on


@contextlib.contextmanager
def collection_paused():
    """Python's cyclic garbage collector held off while a report's figures are drawn and
    saved: a figure is tens of thousands of linked objects, and the collections their
    making sets off walk every one of them again and again (a fifth of a log's report).
    The figures are collected as usual once they are let go."""
    with _PAUSE_LOCK:
        if _PAUSES[0] == 0:
            _PAUSES[1] = gc.isenabled()
            gc.disable()
        _PAUSES[0] += 1
    try:
        yield
    finally:
        with _PAUSE_LOCK:
            _PAUSES[0] -= 1
            if _PAUSES[0] == 0 and _PAUSES[1]:
                gc.enable()


def _styled(function):
    """Draw the figure inside :func:`style`, whatever the caller's rcParams, its ticks
    made only where they show (:class:`_InView`)."""

    @functools.wraps(function)
    def draw(*args, **kwargs):
        with style():
            fig = function(*args, **kwargs)
        _ticks_in_view(fig)
        return fig

    return draw


class _InView(matplotlib.ticker.Locator):
    """A locator's ticks inside the axis's view only. Matplotlib's locators give a tick
    or two beyond each end of the view, and the axis makes a tick (its lines, its two
    labels, copied one property at a time) for each one before it leaves them undrawn:
    a quarter of all the ticks of a log's figures. The ticks drawn are the same."""

    def __init__(self, base: matplotlib.ticker.Locator):
        self.base = base
        self._last: tuple = (None, None)  # (the view and the panel's size, the ticks)

    def set_axis(self, axis) -> None:
        super().set_axis(axis)
        self.base.set_axis(axis)

    def __call__(self):
        # The same ticks for the same view of a panel of the same size: asked again for
        # each panel sharing the axis, and thrice a panel as it is drawn.
        axis = self.axis
        owner = getattr(axis, "axes", None)
        key = None
        if axis is not None and owner is not None:
            box = owner.bbox
            key = (*axis.get_view_interval(), box.width, box.height)
            if key == self._last[0]:
                return self._last[1].copy()
        locs = self._within(np.asarray(self.base(), dtype=float))
        if key is not None:
            self._last = (key, locs.copy())
        return locs

    def tick_values(self, vmin, vmax):
        return self.base.tick_values(vmin, vmax)

    def nonsingular(self, v0, v1):
        return self.base.nonsingular(v0, v1)

    def view_limits(self, vmin, vmax):
        return self.base.view_limits(vmin, vmax)

    def _within(self, locs: np.ndarray) -> np.ndarray:
        axis = self.axis
        if axis is None or not locs.size:
            return locs
        low, high = sorted(axis.get_view_interval())
        transform = getattr(axis, "get_transform", None)
        if transform is None:  # a locator asked outside an axis: all of them
            return locs
        transform = transform()
        ends = transform.transform(np.array([low, high], dtype=float))
        with np.errstate(invalid="ignore", divide="ignore"):
            at = transform.transform(locs)
        slack = 1e-10 * max(abs(ends[1] - ends[0]), 1e-300)
        keep = (at >= ends[0] - slack) & (at <= ends[1] + slack)
        return locs[keep]


def _ticks_in_view(fig: Figure) -> None:
    """Every axis of ``fig`` (major and minor ticks) located by :class:`_InView`."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for ticker in (axis.major, axis.minor):
                locator = ticker.locator
                if locator is None or isinstance(locator, _InView | matplotlib.ticker.NullLocator):
                    continue
                wrapped = _InView(locator)
                wrapped.set_axis(axis)
                ticker.locator = wrapped


def save(fig: Figure, target=None, fmt: str = "png") -> bytes:
    """The figure's bytes in ``fmt`` (png, svg, pdf), written to ``target`` if given."""
    buffer = io.BytesIO()
    if fmt == "png":
        _png(fig, buffer)
    else:
        with style():
            fig.savefig(buffer, format=fmt, metadata=METADATA.get(fmt))
    data = buffer.getvalue()
    if target is not None:
        from haulcli.io.writers import atomic_path

        with atomic_path(target) as tmp:
            tmp.write_bytes(data)
    return data


def _png(fig: Figure, buffer) -> None:
    """The figure drawn by Agg and written as an RGB PNG: the figures are opaque (a
    white face), so the alpha channel matplotlib writes is 255 everywhere; without it
    the file is a tenth smaller and encodes faster. No text chunks (no software, no
    time), so two runs write the same bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    before = fig.canvas
    try:
        with style():
            canvas = FigureCanvasAgg(fig)
            canvas.draw()
            rgb = np.asarray(canvas.buffer_rgba())[..., :3]
        dpi = fig.dpi
        Image.fromarray(rgb).save(
            buffer, format="png", compress_level=PNG_COMPRESS_LEVEL, dpi=(dpi, dpi)
        )
    finally:
        fig.set_canvas(before)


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
    data. Made once a process a layout, empty, and copied from then on (a copy of an
    empty figure is made in a sixth of the time its panels take to set up)."""
    key = (width, height, rows, cols, top, bottom, left, right, hspace, wspace,
           tuple(sorted(share.items())))  # fmt: skip
    blank = _BLANKS.get(key)
    if blank is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        empty, _ = _blank_figure(*key[:10], **share)
        FigureCanvasAgg(empty).draw()  # its panels' ticks made once, kept in the copy
        empty.set_canvas(FigureCanvasBase(empty))
        blank = _BLANKS[key] = pickle.dumps(empty, protocol=pickle.HIGHEST_PROTOCOL)
    fig = pickle.loads(blank)
    return fig, np.array(fig.axes, dtype=object).reshape(rows, cols)


#: Each layout's empty figure, pickled (:func:`_figure`).
_BLANKS: dict[tuple, bytes] = {}


def _blank_figure(width, height, rows, cols, top, bottom, left, right, hspace, wspace, **share):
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
    for ax in axes.flat:  # at most six values up a panel: each tick costs its drawing
        ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(nbins=5, steps=Y_STEPS))
    return fig, axes


def _plain_log(axis, minor: bool = True) -> None:
    """A log-scaled axis's tick labels as plain numbers (1, 10, 100) in place of
    matplotlib's 10^n, which it typesets with its TeX parser (a tenth of a log's report),
    and its minor ticks at 2 and 5 times each power of ten (not at every 2 to 9: a fifth
    of all the ticks of a log's figures, each tick costly to make), or none."""
    axis.set_major_formatter(matplotlib.ticker.LogFormatter())
    if not minor:
        axis.set_minor_locator(matplotlib.ticker.NullLocator())
        return
    axis.set_minor_locator(matplotlib.ticker.LogLocator(subs=(2.0, 5.0)))
    axis.set_minor_formatter(matplotlib.ticker.LogFormatter(labelOnlyBase=False))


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


#: The legend's entry for the mark on each band's worst second.
_WORST_HANDLE = Line2D(
    [], [], ls="none", marker="o", mfc="none", mec=ALARM, mew=1.4,
    label="worst second (highest; lowest stroke)",
)  # fmt: skip
#: The same mark where every band's worst second is its highest.
_HIGHEST_HANDLE = Line2D(
    [], [], ls="none", marker="o", mfc="none", mec=ALARM, mew=1.4, label="highest second",
)  # fmt: skip
#: Channels whose worst second is their smallest (the rest: their largest).
_WORST_LOW = ("stroke_m",)


def _band(ax, clock, env, channel, k, scale=1.0, color=None):
    """One position's min–max band and mean line of a channel over the log; the band's
    edges drawn as thin lines too, so that a one-bin extreme shows as a spike, and the
    worst second (the largest, or the smallest stroke) marked."""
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
        ax.plot(x, high, color=color, lw=0.4, alpha=0.7, label="_max")
        ax.plot(x, low, color=color, lw=0.4, alpha=0.7, label="_min")
    ax.plot(x, mean, color=color, lw=0.9, label="_mean")
    edge = low if channel in _WORST_LOW else high
    if np.isfinite(edge).any():
        at = int(np.nanargmin(edge) if channel in _WORST_LOW else np.nanargmax(edge))
        ax.plot([x[at]], [edge[at]], ls="none", marker="o", ms=6, mfc="none", mec=ALARM,
                mew=1.4, label="_worst", zorder=5, clip_on=False)  # fmt: skip
        ax.margins(y=0.08)  # room above (or below) the extreme for its whole marker


def _room_for_marks(ax, share: float = 0.06) -> None:
    """The panel's top raised, where needed, so that each worst-second mark (its whole
    circle) sits inside it, ``share`` of the panel's height below the top: a margin
    asked for before the bottom was pinned at 0 is a share of the data's span, not of
    the panel's."""
    marks = [
        float(np.max(line.get_ydata()))
        for line in ax.get_lines()
        if line.get_label() == "_worst" and len(line.get_ydata())
    ]
    if not marks:
        return
    bottom, top = ax.get_ylim()
    highest = max(marks)
    if highest > top - share * (top - bottom):
        ax.set_ylim(top=bottom + (highest - bottom) / (1 - share))


def _no_data(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.35")


# -- the figures of one log --------------------------------------------------------------


@_styled
def struts(env, truck=None) -> Figure:
    """Strut pressure and available stroke of each position over the log: min–max bands
    and means, the bottoming threshold, and the bins with bottoming seconds marked.

    With ``truck`` (the log's own gas charge) and the envelopes' stroke the gas law of
    their pressure over the whole log (:func:`_gas_laws`), one panel a position: the
    stroke is then one monotonic function of the pressure, so the pressure band reads as
    the stroke band on the right axis (the highest pressure is the smallest stroke).
    Otherwise (no truck, no gas law, a stroke that is not that one function) a column of
    pressure and one of stroke."""
    laws = _gas_laws(env, truck)
    if laws is not None:
        return _struts_one_scale(env, laws)
    fig, axes = _figure(10.5, 9.5, 4, 2, top=0.95, bottom=1.05, hspace=0.45, sharex=True)
    clock = _Clock(env.time_kind, env.first, env.last)
    for k, p in enumerate(POSITIONS):
        ax_p, ax_s = axes[k]
        if env.empty or not env.samples[:, k].any():
            _no_data(ax_p, f"{p}: no usable seconds")
            _no_data(ax_s, f"{p}: no usable seconds")
            continue
        _band(ax_p, clock, env, "pressure_kpa", k, scale=1e-3)
        _band(ax_s, clock, env, "stroke_m", k)
        ax_s.axhline(env.threshold_m, color=ALARM, ls="--", lw=1.0)
        _bottoming_marks(ax_s, clock, env, k, env.stats["stroke_m"]["min"][:, k])
        ax_p.set_ylabel(f"{p} pressure [MPa]")
        ax_s.set_ylabel(f"{p} stroke [m]")
        ax_s.set_ylim(bottom=0)
    axes[0, 0].set_title("strut pressure")
    axes[0, 1].set_title("available stroke")
    for ax in axes[-1]:
        clock.axis(ax)
    _title(fig, "Strut pressure and available stroke", env)
    _struts_legend(fig, env)
    return fig


def _bottoming_marks(ax, clock, env, k: int, edge) -> None:
    """The bins with bottoming seconds marked on ``edge`` (the bins' smallest stroke, or
    their highest pressure), and the panel's count of them on its right."""
    hit = env.bottoming[:, k] > 0
    if hit.any():
        centre = env.start[hit] + env.width_s / 2.0
        ax.plot(clock.x(centre), edge[hit], ls="none", marker="v", ms=5, color=ALARM)
        note = f"{int(env.bottoming[:, k].sum())} s bottoming"
    else:
        note = "no bottoming"
    ax.set_title(note, loc="right", fontsize=8, color=ALARM if hit.any() else "0.3")


def _struts_legend(fig: Figure, env) -> None:
    total = int(env.bottoming.sum())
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
        _WORST_HANDLE,
    ]
    _legend(fig, handles, ncols=3)


class _GasLaw:
    """A strut's available stroke [m] at a pressure [MPa], thesis [3.3]
    (:func:`haulcli.models.suspension.available_stroke`), as a secondary axis's
    conversion; ``inverse``: the pressure at a stroke. A class, so a figure pickles."""

    def __init__(self, strut, inverse: bool = False):
        self.reference_mpa = strut.reference_pressure_kpa * 1e-3
        self.reference_m = strut.reference_stroke_m
        self.gamma = strut.gamma
        self.full_m = strut.full_extension_stroke_m
        self.inverse = inverse

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self.inverse:  # the pressure at a stroke; past full extension, the stop's
                s = np.maximum(x, 1e-6)
                if self.full_m is not None:
                    s = np.minimum(s, self.full_m)
                return self.reference_mpa * (self.reference_m / s) ** self.gamma
            stroke = self.reference_m * (self.reference_mpa / np.maximum(x, 1e-6)) ** (
                1 / self.gamma
            )
            return stroke if self.full_m is None else np.minimum(stroke, self.full_m)

    def of(self) -> _GasLaw:
        twin = _GasLaw.__new__(_GasLaw)
        twin.__dict__.update(self.__dict__, inverse=not self.inverse)
        return twin


def _gas_laws(env, truck) -> dict | None:
    """Each position's gas law (:class:`_GasLaw`) when the envelopes' stroke is that one
    function of their pressure in every bin of the log: each bin's smallest stroke the
    stroke at its highest pressure and its largest the one at its lowest (to 1e-6 of the
    stroke). None without a truck, for a truck without a gas law (its stroke is NaN), or
    when a bin's stroke is not the truck's gas law of its pressure (a charge other than
    the one given)."""
    if truck is None or not getattr(truck, "gas_law", False) or env.empty:
        return None
    from haulcli.models import suspension

    laws = {}
    pressure, stroke = env.stats["pressure_kpa"], env.stats["stroke_m"]
    for k, p in enumerate(POSITIONS):
        strut = truck.strut(p)
        for high, low in (("max", "min"), ("min", "max")):
            given = pressure[high][:, k]
            drawn = stroke[low][:, k]
            expected = suspension.available_stroke(
                given,
                strut.reference_pressure_kpa,
                strut.reference_stroke_m,
                strut.gamma,
                strut.full_extension_stroke_m,
            )
            both = np.isfinite(expected) & np.isfinite(drawn)
            if (np.isfinite(drawn) & ~both).any():
                return None
            if not np.allclose(drawn[both], expected[both], rtol=1e-6, atol=1e-9):
                return None
        laws[p] = _GasLaw(strut)
    return laws


def _stroke_ticks(ax, law: _GasLaw, count: int = 6, apart: float = 0.07) -> None:
    """Round strokes on the right axis of a pressure panel, at most ``count``, spread
    over the panel's height (the nearest round stroke to each of ``count`` heights
    evenly apart) and at least ``apart`` of it from each other: the gas law crowds the
    large strokes into the low pressures, where the round values of a linear locator
    would overlap each other and leave the high pressures without one."""
    bottom, top = ax.get_ylim()
    low, high = sorted((float(law(top)), float(law(bottom))))
    strokes = matplotlib.ticker.MaxNLocator(nbins=30, steps=Y_STEPS).tick_values(low, high)
    if law.full_m is not None:
        strokes = strokes[strokes <= law.full_m]
    places = law.of()(strokes)
    inside = (places >= bottom) & (places <= top)
    strokes, places = strokes[inside], places[inside]
    kept: list[float] = []
    at: list[float] = []
    for height in np.linspace(top, bottom, count):
        if not strokes.size:
            break
        i = int(np.argmin(np.abs(places - height)))
        if any(abs(places[i] - other) < apart * (top - bottom) for other in at):
            continue
        kept.append(float(strokes[i]))
        at.append(float(places[i]))
    # On the right, as the panel's minor ticks: a second axis (an axes of its own, with
    # its limits and ticks made again at each drawing) costs a quarter of the figure.
    decimals = max((len(f"{v:.4f}".rstrip("0").split(".")[1]) for v in kept), default=0)
    ax.yaxis.set_minor_locator(matplotlib.ticker.FixedLocator(sorted(at)))
    ax.yaxis.set_minor_formatter(_StrokeLabel(law, max(decimals, 2)))
    ax.tick_params(
        axis="y", which="minor", left=False, right=True, labelleft=False, labelright=True,
        length=3.5, width=0.8,
    )  # fmt: skip


class _StrokeLabel(matplotlib.ticker.Formatter):
    """A pressure tick's label: the stroke there, ``decimals`` after the point."""

    def __init__(self, law: _GasLaw, decimals: int):
        self.law = law
        self.decimals = decimals

    def __call__(self, x, pos=None):
        return f"{float(self.law(x)):.{self.decimals}f}"


def _struts_one_scale(env, laws: dict) -> Figure:
    """:func:`struts` on one scale a position: the pressure band, the stroke on the
    right axis through the strut's gas law."""
    fig, axes = _figure(
        10.5, 7.4, 2, 2, top=0.95, bottom=1.05, right=0.75, hspace=0.3, wspace=0.42,
        sharex=True,
    )  # fmt: skip
    clock = _Clock(env.time_kind, env.first, env.last)
    for k, p in enumerate(POSITIONS):
        ax = axes.flat[k]
        ax.set_title(f"{p} {NAMES[p]}", loc="left")
        ax.set_ylabel(f"{p} pressure [MPa]")
        ax.annotate(
            f"{p} stroke [m]", xy=(1, 0.5), xycoords="axes fraction", xytext=(40, 0),
            textcoords="offset points", rotation=90, ha="center", va="center",
            label="_stroke",
        )  # fmt: skip
        if env.empty or not env.samples[:, k].any():
            _no_data(ax, f"{p}: no usable seconds")
            ax.set_title("no bottoming", loc="right", fontsize=8, color="0.3")
            continue
        _band(ax, clock, env, "pressure_kpa", k, scale=1e-3)
        _bottoming_marks(ax, clock, env, k, env.stats["pressure_kpa"]["max"][:, k] * 1e-3)
        _room_for_marks(ax)
        at = float(laws[p].of()(env.threshold_m))  # the pressure at the threshold [MPa]
        bottom, top = ax.get_ylim()
        if at <= top + 0.5 * (top - bottom):  # near enough to draw without losing the band
            ax.axhline(at, color=ALARM, ls="--", lw=1.0)
            ax.set_ylim(top=max(top, at + 0.04 * (at - bottom)))
        else:
            ax.text(
                0.01, 0.97, f"threshold: {at:.3g} MPa, above", transform=ax.transAxes,
                ha="left", va="top", fontsize=7, color=ALARM,
            )  # fmt: skip
    for ax, p in zip(axes.flat, POSITIONS, strict=True):
        _stroke_ticks(ax, laws[p])
    for ax in axes[-1]:
        clock.axis(ax)
    _title(
        fig,
        "Strut pressure and available stroke",
        env,
        note=f"{_resolution(env.width_s)} · right axis: the stroke at the pressure, from "
        "the strut's gas law (the highest pressure is the smallest stroke)",
    )
    _struts_legend(fig, env)
    return fig


@_styled
def intervals(table, meta: dict, threshold_m: float, interval_s: float) -> Figure:
    """A trend export's intervals (a DataFrame of ``<stem>.intervals.parquet``): each
    position's strut pressure and available stroke as the interval's min–max band (exact
    for both) and the value at its mean pressure, the bottoming threshold and the
    intervals that reached it marked."""
    fig, axes = _figure(10.5, 9.5, 4, 2, top=0.95, bottom=1.05, hspace=0.45, sharex=True)
    times = table["time"]
    stamps = str(times.dtype).startswith("datetime64")
    if stamps:  # UTC timestamps as epoch seconds
        epoch = np.datetime64(0, "ms")
        naive = times.dt.tz_convert("UTC").dt.tz_localize(None).to_numpy("datetime64[ms]")
        seconds = (naive - epoch).astype(np.int64) / 1000.0
    else:
        seconds = times.to_numpy(dtype=float)
    first = float(np.nanmin(seconds)) if len(seconds) else 0.0
    last = float(np.nanmax(seconds + table["interval_s"].to_numpy())) if len(seconds) else 0.0
    clock = _Clock("timestamp" if stamps else "seconds", first, last)
    reached = 0
    for k, p in enumerate(POSITIONS):
        ax_p, ax_s = axes[k]
        mine = (table["position"] == p).to_numpy()
        if not mine.any():
            _no_data(ax_p, f"{p}: no {p} parameter")
            _no_data(ax_s, f"{p}: no {p} parameter")
            continue
        start = seconds[mine]
        x = clock.x(start + table["interval_s"].to_numpy()[mine] / 2.0)
        color = COLORS[p]
        for ax, name, scale in ((ax_p, "pressure_kpa", 1e-3), (ax_s, "stroke_m", 1.0)):
            low, mid, high = (
                table[f"{name}_{s}"].to_numpy(dtype=float)[mine] * scale
                for s in ("min", "mean", "max")
            )
            xs, low, mid, high = _gapped(x, clock.x(interval_s) - clock.x(0.0), low, mid, high)
            ax.fill_between(xs, low, high, color=color, alpha=0.25, lw=0)
            ax.plot(xs, high, color=color, lw=0.4, alpha=0.7)
            ax.plot(xs, low, color=color, lw=0.4, alpha=0.7)
            ax.plot(xs, mid, color=color, lw=0.9)
        ax_s.axhline(threshold_m, color=ALARM, ls="--", lw=1.0)
        hit = table["bottoming_reached"].to_numpy()[mine] == True  # noqa: E712 (nullable)
        if hit.any():
            stroke = table["stroke_m_min"].to_numpy(dtype=float)[mine]
            ax_s.plot(x[hit], stroke[hit], ls="none", marker="v", ms=5, color=ALARM)
            reached += int(hit.sum())
        count = int(hit.sum())
        note = f"{count} interval{'s' if count != 1 else ''} bottoming" if count else "no bottoming"
        ax_s.set_title(note, loc="right", fontsize=8, color=ALARM if hit.any() else "0.3")
        ax_p.set_ylabel(f"{p} pressure [MPa]")
        ax_s.set_ylabel(f"{p} stroke [m]")
        ax_s.set_ylim(bottom=0)
    axes[0, 0].set_title("strut pressure")
    axes[0, 1].set_title("available stroke")
    for ax in axes[-1]:
        clock.axis(ax)
    span = f" · {clock.text(first)} to {clock.text(last)}" if len(seconds) else ""
    width = f"{interval_s / 60:g} min" if interval_s % 60 == 0 else f"{interval_s:g} s"
    _title(
        fig,
        "Trend export: strut pressure and available stroke per interval",
        meta={**meta, "log": f"{meta.get('log', '')}{span}"},
        note=f"{width} intervals (band: the interval's min–max, exact; line: at its mean pressure)",
    )
    handles = _position_handles() + [
        Line2D([], [], color=ALARM, ls="--", label=f"bottoming threshold {threshold_m:g} m"),
        Line2D(
            [], [], color=ALARM, ls="none", marker="v",
            label=f"bottoming reached ({reached} interval{'s' if reached != 1 else ''})"
            if reached else "bottoming (none)",
        ),
    ]  # fmt: skip
    _legend(fig, handles, ncols=3)
    return fig


@_styled
def tires(
    env, rated_load_kn: float | None = None, deflection_per_g_m: float | None = None
) -> Figure:
    """The g-level (tire force over the rated load) of each position over the log, a
    panel a position on one scale, with the tire deflection on rigid ground on the right
    axis: both are the tire force over a constant (the rated load; the radial stiffness),
    so one line reads as either. ``deflection_per_g_m`` is the deflection at 1 g (the
    rated load over the radial stiffness); without it, the envelopes' own ratio."""
    fig, axes = _figure(
        10.5, 7.4, 2, 2, top=0.95, bottom=1.05, right=0.9, hspace=0.3, wspace=0.12,
        sharex=True, sharey=True,
    )  # fmt: skip
    clock = _Clock(env.time_kind, env.first, env.last)
    per_g = deflection_per_g_m or _deflection_per_g(env)
    for k, p in enumerate(POSITIONS):
        ax = axes.flat[k]
        ax.set_title(f"{p} {NAMES[p]}")
        if env.empty or not env.samples[:, k].any():
            _no_data(ax, f"{p}: no usable seconds")
            continue
        _band(ax, clock, env, "g_level", k)
        ax.axhline(1.0, color=ALARM, ls="--", lw=1.0)
    axes[0, 0].set_ylim(bottom=0)
    for ax in axes.flat:
        _room_for_marks(ax)
    for ax in axes[:, 0]:
        ax.set_ylabel("g-level: tire force / rated load [-]")
    if per_g:
        for ax in axes[:, 1]:
            right = ax.secondary_yaxis("right", functions=(_Scale(per_g), _Scale(1 / per_g)))
            right.set_ylabel("tire deflection, rigid ground [m]")
    for ax in axes[-1]:
        clock.axis(ax)
    _title(fig, "Tire g-level and deflection", env)
    rated = f" = {rated_load_kn:g} kN a tire" if rated_load_kn else ""
    at_1g = f", {per_g:.3f} m deflection" if per_g else ""
    handles = _position_handles() + [
        Line2D([], [], color=ALARM, ls="--", label=f"rated load (1 g{rated}{at_1g})"),
        _HIGHEST_HANDLE,
    ]
    _legend(fig, handles, ncols=3)
    return fig


class _Scale:
    """``x * factor``: a secondary axis's conversion (a class, so a figure pickles)."""

    def __init__(self, factor: float):
        self.factor = factor

    def __call__(self, x):
        return np.asarray(x, dtype=float) * self.factor


def _deflection_per_g(env) -> float | None:
    """The tire deflection at 1 g from the envelopes: deflection over g-level, one
    constant for every second (both are the tire force over a constant). [m]"""
    if env.empty:
        return None
    deflection = env.stats["tire_deflection_m"]["max"]
    g = env.stats["g_level"]["max"]
    ratio = deflection[g > 0] / g[g > 0]
    ratio = ratio[np.isfinite(ratio)]
    return float(np.median(ratio)) if ratio.size else None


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
        11.5, 8.2, 3, 4, top=1.25, bottom=1.0, wspace=0.12, hspace=0.3, sharex=True, sharey="row"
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
    for ax in axes.flat:  # a row shares its scale: the highest mark of the row decides
        _room_for_marks(ax)
    axes[0, 0].set_ylabel("sinkage [m]")
    axes[1, 0].set_ylabel("ground strain [-]")
    axes[2, 0].set_ylabel("rut depth [m]")
    for ax in axes[-1]:
        clock.axis(ax)
    _title(
        fig,
        "Oil sand: sinkage, ground strain and rut depth",
        env,
        note=("" if env.empty else _resolution(env.width_s) + "\n")
        + "moving, each second loads fresh ground: its rut and permanent strain are that "
        "second's own, so they fall back as the truck drives on; standing, they grow",
    )
    binned = env.width_s > 1  # at one second a bin's min, mean and max are one value
    handles: list[Artist] = [
        Line2D([], [], color=color, lw=1.6, label=f"{label} strain" + (" (mean)" * binned))
        for _, label, color in STRAIN_PARTS
    ]
    if binned:
        handles.append(Patch(color="0.3", alpha=0.3, label="min–max band"))
    handles.append(_HIGHEST_HANDLE)
    _legend(fig, handles)
    return fig


@_styled
def stroke_deflection(env, truck=None) -> Figure:
    """Available stroke against tire deflection per position: the model curve (thesis
    Fig. 3.14, from :func:`haulcli.pipeline.chain.rigid_ground` over a pressure sweep) and the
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
            curve = _model_curve(truck, p, grid.deflection_max_m)
            ax.plot(curve["tire_deflection_m"], curve["stroke_m"], color="black", lw=1.0,
                    label="_model")  # fmt: skip
        ax.axhline(env.threshold_m, color=ALARM, ls="--", lw=1.0)
        ax.set_xlim(0, grid.deflection_max_m)
        ax.set_ylim(0, grid.stroke_max_m)
        ax.set_xlabel("tire deflection [m]")
        if k % 2 == 0 or env.grids[POSITIONS[k - 1]] != grid:
            ax.set_ylabel("available stroke [m]")
        else:  # the scale of its left neighbour (the axle's other strut): read there
            ax.tick_params(labelleft=False)
        ax.grid(alpha=0.25)
    if image is not None:
        # In the right margin, clear of the right panels' tick labels.
        width, height = fig.get_size_inches()
        cax = fig.add_axes([1 - 1.0 / width, 0.2, 0.14 / width, 0.6])
        bar = fig.colorbar(image, cax=cax)
        _plain_log(bar.ax.yaxis)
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


def _model_curve(truck, position: str, deflection_max_m: float) -> dict:
    """The model curve of a position (:func:`~haulcli.pipeline.envelopes.model_curve`)
    on to the right edge of its histogram, so that the seconds of the histogram's margin
    (pressures above the sweep's top) sit on a drawn curve too: the tire deflection is
    the strut pressure over a constant, so the pressure at the edge is the sweep's top
    scaled by the deflections' ratio."""
    curve = model_curve(truck, position)
    last = float(curve["tire_deflection_m"][-1])
    if not last > 0 or deflection_max_m <= last:
        return curve
    top = CURVE_MAX_KPA * deflection_max_m / last
    more = chain.rigid_ground(
        np.geomspace(CURVE_MAX_KPA, top, 12)[1:], truck.strut(position), truck
    )
    return {k: np.r_[curve[k], more[k]] for k in ("tire_deflection_m", "stroke_m")}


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
        (
            policy["mean_percent"] <= 100,
            f"mean {percent_against(policy['mean_percent'])} % of target (≤ 100 %)",
        ),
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
def fleet_strut_charge(
    rows: list[dict],
    meta: dict,
    flagged: list[dict] | None = None,
    band: float | None = None,
    collapsed: float = COLLAPSED_RATIO,
) -> Figure:
    """Each strut's gas column against its axle partner's (``charge_ratio_<P>``), cycle
    after cycle, one line a truck: what tells a strut losing gas. Its empty stroke
    cannot: computed from the static pressure through the profile's gas charge, it moves
    with the load the strut carries, not with the gas it holds. The ratio comes from the
    road's pressure fluctuation in loaded travel against the gas law, so a leaking strut's
    line falls below 1 (its partner's rises above); the lines of ``1/(1 + band)``
    (under-charged) and ``collapsed`` are the struts table's thresholds, and the struts it
    flags (``flagged``: rows of ``truck_id``, ``position``, ``state``) are named at
    their last cycle."""
    fig, axes = _figure(10.5, 8.0, 2, 2, top=1.25, bottom=1.2, hspace=0.3, sharex=True)
    axes = axes.ravel()
    trucks, clock = _trucks(rows)
    handles = []
    ends: dict = {}  # (truck, position): its last cycle's (x, ratio)
    for truck, color, mine in trucks:
        when = clock.x(np.array([_seconds(r.get("start")) for r in mine]))
        order = np.argsort(when, kind="stable")
        for k, p in enumerate(POSITIONS):
            y = _values(mine, f"charge_ratio_{p}")[order]
            ok = np.isfinite(y)
            axes[k].plot(when[order][ok], y[ok], marker="o", ms=3, lw=0.8, color=color)
            if ok.any():
                ends[(truck, p)] = (when[order][ok][-1], y[ok][-1])
        handles.append(Line2D([], [], color=color, marker="o", ms=3, label=truck))
    for k, p in enumerate(POSITIONS):
        ax = axes[k]
        ax.set_title(f"{p} {NAMES[p]}")
        ax.set_ylabel(f"gas column / {PARTNER[p]}'s [-]")
        if not rows:
            _no_data(ax, "no cycles")
        ax.axhline(1.0, color="0.5", lw=0.8)
        if band is not None:
            ax.axhline(1.0 / (1.0 + band), color="#ff7f0e", ls="--", lw=1.0)
        ax.axhline(collapsed, color=ALARM, ls="--", lw=1.0)
        ax.set_ylim(0, max(2.0, ax.get_ylim()[1]))
    for flag in flagged or []:
        end = ends.get((str(flag.get("truck_id")), flag.get("position")))
        if end is None or flag.get("state") in (None, "ok"):
            continue
        ax = axes[POSITIONS.index(flag["position"])]
        ax.plot([end[0]], [end[1]], ls="none", marker="o", ms=10, mfc="none", mec=ALARM,
                mew=1.8, label="_flagged", clip_on=False, zorder=5)  # fmt: skip
        ax.annotate(f"{flag['truck_id']} {flag['position']}: {flag['state']}", end,
                    xytext=(-10, 14), textcoords="offset points", ha="right", color=ALARM,
                    fontsize=9, weight="bold",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none"})  # fmt: skip
    for ax in axes[2:]:
        clock.axis(ax)
    _title(
        fig,
        "Strut gas charge against its axle partner, cycle after cycle",
        meta=meta,
        note="each strut's gas column over its axle partner's, from the road's pressure "
        "fluctuation in loaded travel (1: charged alike)\na strut losing gas falls below "
        "the dashed lines (its partner rises): recharge the strut marked, as the struts "
        "table flags it",
    )
    handles = _first_trucks(handles)
    if band is not None:
        handles.append(
            Line2D([], [], color="#ff7f0e", ls="--", label=f"under-charged {1 / (1 + band):.2f}")
        )
    handles.append(Line2D([], [], color=ALARM, ls="--", label=f"collapsed {collapsed:g}"))
    _legend(fig, handles, ncols=min(len(handles), 7) or 1)
    return fig


def _trucks(rows: list[dict]):
    """The trucks of fleet cycle rows, each with its colour and its rows (by truck id),
    and the clock their starts are drawn on."""
    palette = mpl.colormaps["tab10"]
    names = sorted({str(r.get("truck_id")) for r in rows})
    trucks = [
        (name, palette(n % 10), [r for r in rows if str(r.get("truck_id")) == name])
        for n, name in enumerate(names)
    ]
    dates = any(isinstance(r.get("start"), str) for r in rows)
    return trucks, _Clock("timestamp" if dates else "seconds", 0.0, 0.0)


#: Trucks a fleet figure's legend names; the rest are counted.
LEGEND_TRUCKS = 12


def _first_trucks(handles: list) -> list:
    """A legend's truck entries, the first :data:`LEGEND_TRUCKS` and a count of the rest."""
    if len(handles) <= LEGEND_TRUCKS:
        return handles
    rest = len(handles) - LEGEND_TRUCKS
    return handles[:LEGEND_TRUCKS] + [Line2D([], [], color="none", label=f"+{rest}")]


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


# -- fatigue ------------------------------------------------------------------------------

#: Colours of the frame's load series (the struts keep their position colours).
FRAME_COLORS = {"rack": "#8c564b", "pitch": "#e377c2"}
#: What each load series is, in the figures.
SERIES_NAMES = {**NAMES, "rack": "frame rack (LF + RR) − (RF + LR)",
                "pitch": "frame pitch (LF + RF) − (LR + RR)"}  # fmt: skip


def _series_color(name: str) -> str:
    return COLORS.get(name) or FRAME_COLORS[name]


def _power_of_ten(axis, peak: float) -> str:
    """Tick labels of ``axis`` over a power of ten where its values (up to ``peak``) are
    too small or large to read as they are; the factor for the axis label (`` [×1e-6]``),
    so no offset text sits over the panel's title."""
    if not peak > 0 or -2 <= math.floor(math.log10(peak)) <= 3:
        return ""
    power = math.floor(math.log10(peak))
    axis.set_major_formatter(
        matplotlib.ticker.FuncFormatter(lambda value, _: f"{value / 10.0**power:g}")
    )
    return f" [×1e{power}]"


@_styled
def rainflow(matrix, meta: dict, fatigue: dict) -> Figure:
    """The log's rainflow cycles by range (a line a load series, counts on a log scale)
    and the damage each range bin does, struts above, the frame below; from
    ``<stem>.rainflow.parquet`` (``matrix``: its rows, a pandas DataFrame) and the
    summary's ``fatigue`` block (the curve's label, the totals)."""
    fig, axes = _figure(
        10.5, 9.0, 2, 2, top=1.4, bottom=1.45, hspace=0.45, wspace=0.28, sharex=True
    )  # one range axis: read under the frame's panels
    label = fatigue.get("label") or "damage"
    curve = fatigue.get("curve") or {}
    groups = (("struts", POSITIONS), ("frame", ("rack", "pitch")))
    width = float((matrix["range_hi"] - matrix["range_lo"]).max()) if len(matrix) else 100.0
    top = float(matrix["range_hi"].max()) if len(matrix) else width
    edges = np.arange(0.0, top + width / 2, width)
    handles = []
    for row, (what, names) in enumerate(groups):
        count_ax, damage_ax = axes[row]
        peak = 0.0
        for name in names:
            mine = matrix[matrix["series"] == name]
            at = np.rint(mine["range_lo"].to_numpy(float) / width).astype(int)
            counts = np.bincount(at, mine["count"].to_numpy(float), minlength=len(edges) - 1)
            damage = np.bincount(at, mine["damage"].to_numpy(float), minlength=len(edges) - 1)
            color = _series_color(name)
            if counts.any():
                count_ax.stairs(np.where(counts > 0, counts, np.nan), edges, color=color, lw=1.4)
                damage_ax.stairs(damage, edges, color=color, lw=1.4)
                peak = max(peak, float(np.nanmax(damage)))
            total = ((fatigue.get("series") or {}).get(name) or {}).get("damage")
            text = f"{name}: {SERIES_NAMES[name]}"
            if total is not None:
                text += f" (total {total:.3g})"
            handles.append(Line2D([], [], color=color, lw=1.6, label=text))
        count_ax.set_yscale("log")
        _plain_log(count_ax.yaxis, minor=False)  # counts: the decades are what is read
        count_ax.set_ylabel("cycles (a half cycle 0.5)")
        count_ax.set_title(f"{what}: rainflow cycles by range")
        scale = _power_of_ten(damage_ax.yaxis, peak)  # in the label, not over the title
        damage_ax.set_ylabel(f"{label} per {width:g} kN bin{scale}")
        damage_ax.set_title(f"{what}: where the damage comes from ({label})")
        for ax in (count_ax, damage_ax):
            if row:
                ax.set_xlabel("range [kN]")
            ax.set_xlim(0, top)
        if not len(matrix):
            _no_data(count_ax, "no cycle counted")
    note = (
        f"rainflow counting (ASTM E1049-85) over the whole log, {width:g} kN range bins\n"
        f"damage by Miner's rule on the truck's S-N curve: m = {curve.get('exponent', 3):g}, "
        f"{curve.get('reference_range_kn', 0):g} kN good for "
        f"{curve.get('reference_cycles', 0):.3g} cycles\nevery damage a {label}"
    )
    if not curve.get("calibrated"):
        note += ": the curve is not calibrated, it ranks logs, struts and roads, it tells no life"
    _title(fig, f"Rainflow cycles and fatigue damage by range ({label})", meta=meta, note=note)
    _legend(fig, handles, ncols=2)
    return fig


@_styled
def fleet_damage(rows: list[dict], meta: dict, label: str) -> Figure:
    """Each truck's fatigue damage accumulated over its cycles in time, a line a truck, a
    panel a load series (the fleet's ``cycles.parquet`` rows, their ``damage_<series>``
    columns)."""
    names = (*POSITIONS, "rack", "pitch")
    fig, axes = _figure(10.5, 10.0, 3, 2, top=0.95, bottom=1.2, hspace=0.35, sharex=True)
    axes = axes.ravel()
    trucks, clock = _trucks(rows)
    handles = []
    drawn = False
    for truck, color, mine in trucks:
        start = clock.x(np.array([_seconds(r.get("start")) for r in mine]))
        end = clock.x(np.array([_seconds(r.get("end")) for r in mine]))
        order = np.argsort(start, kind="stable")
        # A cycle's damage is counted once it is over: the line steps up at its end.
        when = np.r_[start[order][:1], end[order]]
        for k, name in enumerate(names):
            damage = _values(mine, f"damage_{name}")[order]
            if not np.isfinite(damage).any():
                continue
            total = np.r_[0.0, np.cumsum(np.nan_to_num(damage))]
            axes[k].plot(when, total, lw=1.2, color=color, drawstyle="steps-post")
            drawn = True
        handles.append(Line2D([], [], color=color, lw=1.6, label=truck))
    for k, name in enumerate(names):
        ax = axes[k]
        ax.set_title(f"{name}: {SERIES_NAMES[name]}")
        ax.set_ylabel(f"{label}, accumulated")
        ax.set_ylim(bottom=0)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
        if not drawn:
            _no_data(ax, "no cycle with a damage")
    for ax in axes[-2:]:
        clock.axis(ax)
    _title(
        fig,
        f"Fatigue damage accumulated per truck ({label})",
        meta=meta,
        note="each truck's haul cycles in time order, their damage summed (Miner's rule) as "
        "each cycle ends: the steeper the line, the more its roads cost the truck",
    )
    handles = _first_trucks(handles)
    _legend(fig, handles, ncols=min(len(handles), 7) or 1)
    return fig


# -- the two-mass model (simulate) and the thesis's tables (validate-model) ------------

#: Colours of the two-mass figures' quantities (the position colours are for logs).
_STROKE, _TIRE, _STOP = "#1f77b4", "#2ca02c", "#8c564b"


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in ``flags``."""
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _run_stroke(ax, t, stroke, threshold_m: float, contact) -> np.ndarray:
    """The simulated strut's available stroke, its threshold and stop, and where it
    bottoms out; returns the seconds below the threshold (their indices)."""
    ax.plot(t, stroke, color=_STROKE)
    ax.axhline(threshold_m, color=ALARM, ls="--", lw=1.0)
    ax.axhline(0.0, color="black", lw=1.4)
    below = np.flatnonzero(stroke < threshold_m)
    if below.size:
        ax.plot(t[below[0]], stroke[below[0]], ls="none", marker="v", ms=7, color=ALARM)
        words = f"bottoms out at {t[below[0]]:.3f} s"
        if contact:
            words += f"; on its stop from {t[contact[0][0]]:.3f} s"
        ax.set_title(words, loc="right", fontsize=8, color=ALARM)
    else:
        ax.set_title("no bottoming", loc="right", fontsize=8, color="0.3")
    ax.set_ylim(bottom=-0.004)
    ax.set_ylabel("stroke [m]")
    ax.set_title("available stroke of the strut", loc="left")
    return below


@_styled
def two_mass_run(table, threshold_m: float, what: str, note: str = "", stop_force=None) -> Figure:
    """A run of the two-mass model (``haulcli simulate``) over time: the road, the
    strut's available stroke with the bottoming threshold and its stop (no stroke
    left), the force on each tire, and where the strut reaches its stop the force the
    stop carries.

    Parameters
    ----------
    table : pandas.DataFrame
        The run's time series, as :func:`haulcli.pipeline.simulation.run` makes it (``time_s``,
        ``road_m``, ``stroke_m``, ``tire_force_kn`` per tire).
    threshold_m : float
        The bottoming threshold S_min. [m]
    what, note : str
        The figure's title, and the line under it.
    stop_force : ndarray, optional
        The force on the strut's stop at each time (0 off it). [kN]

    Returns
    -------
    Figure
    """
    t = table["time_s"].to_numpy(dtype=float)
    stop_force = np.zeros(len(t)) if stop_force is None else np.asarray(stop_force, float)
    at_stop = stop_force > 0
    contact = _runs(at_stop)
    rows = 4 if contact else 3
    fig, axes = _figure(10.5, 2.1 * rows + 1.7, rows, 1, top=1.0, bottom=1.0, sharex=True)
    axes = axes[:, 0]
    axes[0].plot(t, table["road_m"], color="0.3")
    axes[0].set_ylabel("road [m]")
    axes[0].set_title("road under the tires", loc="left")
    for first, last in contact:
        for a in axes[1:]:
            a.axvspan(t[first], t[last], color=_STOP, alpha=0.15, lw=0)
    below = _run_stroke(axes[1], t, table["stroke_m"].to_numpy(dtype=float), threshold_m, contact)
    ax = axes[2]
    tire = table["tire_force_kn"].to_numpy(dtype=float)
    ax.plot(t, tire, color=_TIRE)
    ax.axhline(tire[0], color="0.45", ls=":", lw=1.0)
    if tire.min() < 0:
        ax.axhline(0.0, color="0.2", lw=0.8)
        lift = t[np.flatnonzero(tire < 0)[0]]
        ax.set_title(
            f"the tire leaves the ground at {lift:.3f} s (below 0: lift-off, the linear tire "
            "does not let go)",
            loc="right",
            fontsize=8,
            color=ALARM,
        )
    ax.set_ylabel("per tire [kN]")
    ax.set_title("force on each tire", loc="left")
    if contact:
        ax = axes[3]
        ax.plot(t, stop_force, color=_STOP)
        ax.set_ylabel("on the stop [kN]")
        ax.set_ylim(bottom=0)
        ax.set_title(
            "force on the strut's stop (rigid stop: each impact's impulse is in the summary)",
            loc="left",
        )
    axes[-1].set_xlabel("time [s]")
    _title(fig, what, meta={}, note=note)
    handles: list[Artist] = [
        Line2D([], [], color=_STROKE, label="available stroke"),
        Line2D([], [], color=ALARM, ls="--", label=f"bottoming threshold {threshold_m:g} m"),
        Line2D([], [], color="black", lw=1.4, label="stop: no stroke left"),
        Line2D([], [], color=_TIRE, label="force per tire"),
        Line2D([], [], color="0.45", ls=":", label="per tire at rest"),
    ]
    if below.size:
        handles.append(Line2D([], [], color=ALARM, ls="none", marker="v", label="bottoms out"))
    if contact:
        handles.append(Patch(color=_STOP, alpha=0.3, label="on its stop"))
    _legend(fig, handles, ncols=4)
    return fig


@_styled
def two_mass_sweep(
    rows: list[dict],
    name: str,
    unit: str,
    threshold_m: float,
    found: dict | None,
    what: str,
    note: str = "",
) -> Figure:
    """A sweep of the two-mass model (``haulcli simulate --sweep``): the smallest
    available stroke and the largest force per tire of each run against the value
    swept, with the bottoming threshold, the stop, and the smallest value that bottoms
    the strut.

    Parameters
    ----------
    rows : list of dict
        One run a row: the value swept under ``name`` and the run's peaks
        (:func:`haulcli.pipeline.simulation.sweep`).
    name, unit : str
        What was swept (``bump``, ``load``) and its unit (``m``, ``g``).
    threshold_m : float
        The bottoming threshold S_min. [m]
    found : dict or None
        The sweep's threshold (``value``, ``exact``), None where no run bottoms out.
    what, note : str
        The figure's title, and the line under it.

    Returns
    -------
    Figure
    """
    fig, axes = _figure(10.5, 7.2, 2, 1, top=1.0, bottom=1.0, sharex=True)
    ax_s, ax_t = axes[:, 0]
    x = np.array([r[name] for r in rows], dtype=float)
    stroke = np.array([r["min_stroke_m"] for r in rows], dtype=float)
    bottoms = np.array([r["bottoms_out"] for r in rows], dtype=bool)
    stops = np.array([r.get("reaches_stop", False) for r in rows], dtype=bool)
    ax_s.plot(x, stroke, color=_STROKE, marker="o", ms=4)
    ax_s.plot(x[bottoms], stroke[bottoms], ls="none", marker="o", ms=6, color=ALARM)
    ax_s.plot(x[stops], stroke[stops], ls="none", marker="s", ms=7, mfc="none", color="black")
    ax_s.axhline(threshold_m, color=ALARM, ls="--", lw=1.0)
    ax_s.axhline(0.0, color="black", lw=1.4)
    ax_s.set_ylim(bottom=-0.004)
    ax_s.set_ylabel("smallest stroke [m]")
    ax_s.set_title("smallest available stroke of each run", loc="left")
    peak = np.array([r["peak_tire_force_kn"] for r in rows], dtype=float)
    low = np.array([r["min_tire_force_kn"] for r in rows], dtype=float)
    ax_t.plot(x, peak, color=_TIRE, marker="o", ms=4)
    ax_t.plot(x, low, color=_TIRE, marker="o", ms=3, ls=":", mfc="none")
    if low.min() < 0:
        ax_t.axhline(0.0, color="0.2", lw=0.8)
    ax_t.set_ylabel("per tire [kN]")
    ax_t.set_title("largest and smallest force on each tire", loc="left")
    ax_t.set_xlabel(f"{name} [{unit}]")
    if found is not None:
        for ax in (ax_s, ax_t):
            ax.axvline(found["value"], color=ALARM, ls=":", lw=1.2)
        words = (
            f"smallest {name} that bottoms the strut: {found['value']:.4g} {unit}"
            if found.get("exact")
            else f"bottoms out already at the first {name}, {found['value']:g} {unit}"
        )
        ax_s.set_title(words, loc="right", fontsize=8, color=ALARM)
    else:
        ax_s.set_title("no run bottoms out", loc="right", fontsize=8, color="0.3")
    _title(fig, what, meta={}, note=note)
    handles = [
        Line2D([], [], color=_STROKE, marker="o", ms=4, label="smallest stroke"),
        Line2D([], [], color=ALARM, ls="none", marker="o", ms=6, label="bottoms out"),
        Line2D([], [], color="black", ls="none", marker="s", mfc="none", label="meets its stop"),
        Line2D([], [], color=ALARM, ls="--", label=f"bottoming threshold {threshold_m:g} m"),
        Line2D([], [], color="black", lw=1.4, label="stop: no stroke left"),
        Line2D([], [], color=_TIRE, marker="o", ms=4, label="largest per tire"),
        Line2D(
            [], [], color=_TIRE, marker="o", ms=3, ls=":", mfc="none", label="smallest per tire"
        ),
    ]
    if found is not None:
        handles.append(Line2D([], [], color=ALARM, ls=":", label=f"smallest {name} bottoming"))
    _legend(fig, handles, ncols=4)
    return fig


@_styled
def model_validation(checks) -> Figure:
    """The thesis's published values beside this model's (``haulcli validate-model
    --plot``): tables 3.1 and 3.2 as deflection and footprint against load, the thesis's
    model column, haulcli's and the measured values; below, every check's deviation
    from the thesis as a share of its tolerance.

    Parameters
    ----------
    checks : list of haulcli.thesis.Check
        The checks of :func:`haulcli.thesis.validation_checks`.

    Returns
    -------
    Figure
    """
    fig = Figure(figsize=(10.5, 11.5))
    grid = fig.add_gridspec(
        2, 2, left=0.09, right=0.98, top=0.9, bottom=0.42, hspace=0.42, wspace=0.22
    )
    strip = fig.add_gridspec(1, 1, left=0.27, right=0.98, top=0.34, bottom=0.09)
    palette = mpl.colormaps["tab10"]
    titles = {
        "3.1": "Table 3.1, Sharma's 0.368 m laboratory tire",
        "3.2": "Table 3.2, Bolster's 2.85 m tire",
    }
    for r, table in enumerate(titles):
        for c, quantity in enumerate(("deflection", "footprint")):
            ax = fig.add_subplot(grid[r, c])
            mine = [k for k in checks if k.table == table and k.quantity == quantity]
            inflations = sorted({k.inflation_kpa for k in mine if k.inflation_kpa is not None})
            for n, inflation in enumerate(inflations):
                rows = sorted((k for k in mine if k.inflation_kpa == inflation), key=_load)
                load = np.array([_load(k) for k in rows])
                color = palette(n)
                ax.plot(load, [k.model for k in rows], color=color, marker="o", ms=4)
                ax.plot(
                    load, [k.thesis for k in rows], ls="none", marker="s", ms=8, mfc="none",
                    color=color,
                )  # fmt: skip
                measured = [np.nan if k.measured is None else k.measured for k in rows]
                ax.plot(load, measured, ls="none", marker="x", ms=6, color=color, alpha=0.6)
                ax.plot([], [], color=color, lw=6, alpha=0.6, label=f"{inflation:g} kPa")
            unit = mine[0].unit if mine else ""
            ax.set_title(f"{titles[table]}: {quantity}", loc="left")
            ax.set_xlabel("load [kN]")
            ax.set_ylabel(f"{quantity} [{unit}]")
            if len(inflations) > 1:
                ax.legend(loc="upper left", title="inflation")
            else:
                ax.text(
                    0.02, 0.95, f"inflation {inflations[0]:g} kPa" if inflations else "",
                    transform=ax.transAxes, va="top", fontsize=8.5, color="0.25",
                )  # fmt: skip
    _deviation_strip(fig.add_subplot(strip[0, 0]), checks)
    _title(
        fig,
        "haulcli against the thesis's published tables",
        meta={},
        note="the thesis's model column is what haulcli must reproduce; the measured "
        "values are shown for context and never fitted",
    )
    _legend(
        fig,
        [
            Line2D([], [], color="0.2", marker="o", ms=4, label="haulcli"),
            Line2D(
                [],
                [],
                color="0.2",
                ls="none",
                marker="s",
                ms=8,
                mfc="none",
                label="thesis model (published)",
            ),  # fmt: skip
            Line2D([], [], color="0.45", ls="none", marker="x", ms=6, label="measured"),
            Patch(color="#2ca02c", alpha=0.25, label="within tolerance"),
            Line2D([], [], color=ALARM, ls="none", marker="D", label="out of tolerance"),
        ],
    )
    return fig


def _deviation_strip(ax, checks) -> None:
    """Every validation check's deviation from the thesis as a share of its tolerance,
    a row per table, quantity and tolerance."""
    labels = [_check_group(k) for k in checks]
    groups = list(dict.fromkeys(labels))
    y_of = {g: i for i, g in enumerate(groups)}
    share = np.array([k.deviation / k.tolerance if k.tolerance else np.nan for k in checks])
    y = np.array([y_of[label] for label in labels], dtype=float)
    ok = np.array([k.ok for k in checks])
    ax.axvspan(-1.0, 1.0, color="#2ca02c", alpha=0.12, lw=0)
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.plot(share[ok], y[ok], ls="none", marker="o", ms=5, color="#2ca02c", alpha=0.8)
    ax.plot(share[~ok], y[~ok], ls="none", marker="D", ms=6, color=ALARM)
    reach = np.nanmax(np.abs(share)) if np.isfinite(share).any() else 1.0
    ax.set_xlim(-max(1.25, reach * 1.1), max(1.25, reach * 1.1))
    ax.set_yticks(range(len(groups)), groups)
    ax.set_ylim(len(groups) - 0.5, -0.5)
    ax.set_xlabel("haulcli − thesis, as a share of the tolerance (inside ±1: reproduced)")
    ax.set_title(
        f"every check: {int(ok.sum())} of {len(checks)} within tolerance", loc="left",
        color="0.1" if ok.all() else ALARM,
    )  # fmt: skip


def _check_group(check) -> str:
    """A row of the validation figure's strip: table, quantity and tolerance."""
    unit = "" if check.unit in ("-", "") else f" {check.unit}"
    tolerance = f"{check.tolerance:.1%}" if check.relative else f"{check.tolerance:g}{unit}"
    return f"{check.table} {check.quantity} (±{tolerance})"


def _load(check) -> float:
    return float(check.load_kn) if check.load_kn is not None else np.nan


# -- the road ----------------------------------------------------------------------------

#: The road map's panels: column of a place, title, format of its colour bar.
ROAD_PANELS = (
    ("roughness_index", "roughness index", "{:.3f}"),
    ("jolts_per_pass", "jolts per pass", "{:.2f}"),
    ("bottoming_per_pass", "bottoming seconds per pass", "{:.2f}"),
    ("priority", "priority (where to grade first)", "{:.2f}"),
)
#: On oil sand the third panel shows the accumulated rut instead of bottoming.
RUT_PANEL = ("rut_depth_m", "rut depth accumulated [m]", "{:.3f}")


@_styled
def road_map(places, grid: dict, meta: dict, top: int = 5, roads=None) -> Figure:
    """The fleet's road segments as squares on the grid, coloured by roughness, jolts,
    bottoming (or the rut on oil sand) and priority; equal aspect, a scale bar, the
    first ``top`` ranked segments numbered on every panel. The background is the road
    network where one was given (``roads``: (name, longitude, latitude) lines, drawn
    grey beneath the cells, each named once); no map tiles (nothing is downloaded). Each
    colour scale runs from the smallest figure to the largest (a square-root scale where
    the largest stands far above the rest: a pothole beside a graded road), so the top
    segment's colour is on its bar. Without grid positions (the road as distance along
    the cycle) each leg is a strip of bins."""
    from matplotlib.collections import LineCollection, PolyCollection
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    panels = list(ROAD_PANELS)
    if places["rut_depth_m"].notna().any():
        panels[2] = RUT_PANEL
    fig, axes = _figure(11.0, 10.0, 2, 2, top=0.95, bottom=0.55, right=0.4, hspace=0.25)
    size = float(grid["segment_m"])
    located = "x_m" in places and places["x_m"].notna().any()
    if located:
        x, y = places["x_m"].to_numpy(float), places["y_m"].to_numpy(float)
    else:  # distance bins: loaded above, empty below
        x = places["distance_m"].to_numpy(float) + size / 2
        y = np.where(places["segment"].str.contains("loaded"), 1.5 * size, -1.5 * size)
    cx, cy = np.nanmean(x) if len(x) else 0.0, np.nanmean(y) if len(y) else 0.0
    x, y = x - cx, y - cy  # metres about the road's centre
    h = size / 2
    squares = np.stack(
        [np.stack([x - h, y - h], 1), np.stack([x + h, y - h], 1),
         np.stack([x + h, y + h], 1), np.stack([x - h, y + h], 1)], axis=1,
    )  # fmt: skip
    ranked = places["rank"].notna() & (places["rank"] <= top)
    lines = _road_lines(roads, grid, cx, cy) if located else []
    for ax, (column, title, fmt) in zip(axes.ravel(), panels, strict=True):
        values = places[column].to_numpy(float)
        known = np.isfinite(values)
        if lines:
            ax.add_collection(LineCollection([xy for _, xy in lines], colors="0.6", lw=1.0,
                                             alpha=0.9, zorder=3))  # fmt: skip
            for name, xy in lines if column == "priority" else ():
                middle = xy[len(xy) // 2]
                ax.annotate(name, middle, xytext=(0, -12), textcoords="offset points",
                            fontsize=7, color="0.25", ha="center", zorder=4,
                            bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 1})  # fmt: skip
        ax.add_collection(PolyCollection(squares[~known], facecolors="0.85", edgecolors="none"))
        if known.any():
            _road_cells(fig, ax, squares[known], values[known], fmt)
        else:
            _no_data(ax, f"no {title}")
        marks = sorted(zip(places["rank"][ranked], x[ranked], y[ranked], strict=True))
        for i, (rank, xi, yi) in enumerate(marks):
            ax.plot([xi], [yi], marker="o", mfc="none", mec=ALARM, ms=9, mew=1.5)
            if column == "priority":  # numbered once, each label on its own line
                ax.annotate(
                    str(int(rank)), (xi, yi), xytext=(18, 14 + 13 * i), textcoords="offset points",
                    fontsize=9, color=ALARM, weight="bold",
                    arrowprops={"arrowstyle": "-", "color": ALARM, "lw": 0.6},
                )  # fmt: skip
        if len(x):
            pad = 3 * size
            ax.set_xlim(np.nanmin(x) - pad, np.nanmax(x) + pad)
            ax.set_ylim(np.nanmin(y) - pad, np.nanmax(y) + pad)
        ax.set_aspect("equal", adjustable="box")  # the limits hold: no warning
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("east [m]" if located else "distance along the cycle [m]")
        ax.set_ylabel("north [m]" if located else "")
        span = (np.nanmax(x) - np.nanmin(x)) if len(x) else 100.0
        length = float(10 ** np.floor(np.log10(max(span / 4, 1.0))))
        ax.add_artist(AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower right",
                                      frameon=False, size_vertical=size / 4))  # fmt: skip
    where = grid.get("crs") or "a local grid"
    centre = f"centre at {cx:.0f} E, {cy:.0f} N" if located else "distance bins"
    if lines:
        centre += f"; grey lines: the {len(lines)} roads of --roads"
    _title(
        fig,
        "Road segments: what each did to the trucks",
        meta=meta,
        note=f"{size:g} m cells on {where} ({centre}); grey: no figure; "
        f"red: the {top} first segments to grade (numbered on the priority panel)",
    )
    return fig


def _road_cells(fig: Figure, ax, squares, values, fmt: str) -> None:
    """The segments that have a figure, coloured from the smallest to the largest (a
    square-root scale where the largest stands far above the rest), with their bar."""
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize, PowerNorm

    low, high = float(np.nanmin(values)), float(np.nanmax(values))
    high = high if high > low else low + 1e-12
    typical = float(np.nanquantile(values, 0.98))
    skewed = low >= 0 and high - low > 3 * max(typical - low, 1e-12)
    norm = PowerNorm(0.5, low, high) if skewed else Normalize(low, high)
    cells = PolyCollection(squares, array=values, cmap="viridis", edgecolors="none", norm=norm)
    ax.add_collection(cells)
    bar = fig.colorbar(cells, ax=ax, shrink=0.8, pad=0.02)
    bar.ax.yaxis.set_major_formatter(
        matplotlib.ticker.FuncFormatter(lambda v, _p, f=fmt: f.format(v))
    )


def _road_lines(roads, grid: dict, cx: float, cy: float) -> list:
    """The road network's lines (name, longitude, latitude) as (name, xy) on the map's
    metres about its centre; none without a network or a known grid."""
    if not roads or not grid.get("crs"):
        return []
    from pyproj import Transformer

    forward = Transformer.from_crs("EPSG:4326", grid["crs"], always_xy=True)
    out = []
    for name, lon, lat in roads:
        x, y = forward.transform(np.asarray(lon, float), np.asarray(lat, float))
        out.append((name, np.column_stack([np.asarray(x) - cx, np.asarray(y) - cy])))
    return out


@_styled
def road_trend(rows, places, meta: dict, top: int = 5) -> Figure:
    """Each day's roughness index of the roughest segments (a line a segment): grading
    shows as a segment's line falling the day after."""
    fig, axes = _figure(10.5, 5.0, 1, 1, top=0.95, bottom=1.0, right=2.4)
    ax = axes[0, 0]
    worst = places.sort_values("roughness_index", ascending=False)
    worst = worst[worst["passes"] >= 3].head(top)["segment"].tolist()
    days = sorted(d for d in rows["day"].dropna().unique())
    handles = []
    if not days or not worst:
        _no_data(ax, "no dated segment rows: the logs' times are seconds, not dates")
    else:
        by_day = rows[rows["segment"].isin(worst)].groupby(["segment", "day"])
        sums = by_day[["roughness_sq_sum", "roughness_n"]].sum()
        index = np.sqrt(
            sums["roughness_sq_sum"] / sums["roughness_n"].where(sums["roughness_n"] > 0)
        )
        x = np.arange(len(days))
        palette = matplotlib.colormaps["tab10"]
        for k, segment in enumerate(worst):
            series = index.get(segment)
            values = [series.get(d, np.nan) if series is not None else np.nan for d in days]
            ax.plot(x, values, marker="o", color=palette(k % 10), lw=1.5)
            handles.append(Line2D([], [], color=palette(k % 10), marker="o", label=segment))
        ax.set_xticks(x, days, rotation=30 if len(days) > 6 else 0)
        ax.set_ylabel("roughness index [-]")
        ax.set_xlabel("day (UTC)")
        ax.set_ylim(bottom=0)
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8.5,
                  title="segment", frameon=False)  # fmt: skip
    _title(
        fig,
        "Roughness of the roughest segments, day by day",
        meta=meta,
        note="root-mean-square over each day's passes; a grader's work shows as a fall",
    )
    return fig
