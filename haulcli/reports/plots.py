"""Figures from a per-second table: strut stroke and pressure per position over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
from matplotlib.figure import Figure

from haulcli.io.writers import atomic_path
from haulcli.profiles import POSITIONS

#: Beyond this many seconds a position's series is drawn as per-bin extremes.
MAX_POINTS = 20000


def _load(path: Path):
    columns = ["time", "position", "stroke_m", "pressure_kpa"]
    if path.suffix == ".parquet":
        return pq.read_table(path, columns=columns).to_pandas()
    return pacsv.read_csv(
        path, convert_options=pacsv.ConvertOptions(include_columns=columns)
    ).to_pandas()


def plot_seconds(seconds_path, target, threshold: float = 0.025) -> Path:
    """Draw available stroke (with the bottoming threshold) and pressure for each position.

    Long logs are reduced to the minimum stroke and maximum pressure per bin, so a
    bottoming second is never averaged away. Written atomically as PNG.
    """
    frame = _load(Path(seconds_path))
    fig = Figure(figsize=(11, 6.5))
    ax_stroke, ax_pressure = fig.subplots(2, 1, sharex=True)
    for position in POSITIONS:
        part = frame[frame["position"] == position]
        time = part["time"].to_numpy()
        stroke, pressure = part["stroke_m"].to_numpy(), part["pressure_kpa"].to_numpy()
        if len(part) > MAX_POINTS:
            bins = np.array_split(np.arange(len(part)), MAX_POINTS // 2)
            time = np.array([time[b[0]] for b in bins])
            stroke = np.array([stroke[b].min() for b in bins])
            pressure = np.array([pressure[b].max() for b in bins])
        ax_stroke.plot(time, stroke, lw=0.8, label=position)
        ax_pressure.plot(time, pressure / 1000.0, lw=0.8, label=position)
    ax_stroke.axhline(threshold, color="red", ls="--", lw=1, label=f"bottoming {threshold:g} m")
    ax_stroke.set_ylabel("available stroke [m]")
    ax_pressure.set_ylabel("strut pressure [MPa]")
    ax_pressure.set_xlabel("time")
    ax_stroke.legend(ncol=5, fontsize=8, loc="upper right")
    ax_stroke.set_title(Path(seconds_path).name)
    for ax in (ax_stroke, ax_pressure):
        ax.grid(alpha=0.3)
    return _save(fig, target)


def plot_response(table, target, threshold: float, title: str) -> Path:
    """Figure of a two-mass run: road, available stroke (with threshold), tire force."""
    fig = Figure(figsize=(9, 7))
    axes = fig.subplots(3, 1, sharex=True)
    t = table["time_s"]
    axes[0].plot(t, table["road_m"], color="0.3")
    axes[0].set_ylabel("road [m]")
    axes[1].plot(t, table["stroke_m"], label="available stroke")
    axes[1].axhline(threshold, color="red", ls="--", lw=1, label=f"bottoming {threshold:g} m")
    axes[1].set_ylabel("stroke [m]")
    axes[1].legend(fontsize=8)
    axes[2].plot(t, table["tire_force_kn"], color="tab:green")
    axes[2].set_ylabel("tire force [kN]")
    axes[2].set_xlabel("time [s]")
    axes[0].set_title(title)
    for ax in axes:
        ax.grid(alpha=0.3)
    return _save(fig, target)


def _save(fig, target) -> Path:
    """Write a figure as PNG atomically (no pyplot, no display needed)."""
    fig.tight_layout()
    target = Path(target)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    return target
