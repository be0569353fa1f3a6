"""The figure of a two-mass run (``haulcli simulate``); a log's figures are in
:mod:`haulcli.reports.figures`, drawn from its envelopes."""

from __future__ import annotations

from pathlib import Path

from haulcli.reports.figures import Figure, save, style


def plot_response(table, target, threshold: float, title: str) -> Path:
    """Figure of a two-mass run: road, available stroke (with threshold), tire force."""
    with style():
        fig = Figure(figsize=(9, 7), layout="constrained")
        axes = fig.subplots(3, 1, sharex=True)
        t = table["time_s"]
        axes[0].plot(t, table["road_m"], color="0.3")
        axes[0].set_ylabel("road [m]")
        axes[1].plot(t, table["stroke_m"], label="available stroke")
        axes[1].axhline(threshold, color="red", ls="--", lw=1, label=f"bottoming {threshold:g} m")
        axes[1].set_ylabel("stroke [m]")
        axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        axes[2].plot(t, table["tire_force_kn"], color="tab:green")
        axes[2].set_ylabel("tire force [kN]")
        axes[2].set_xlabel("time [s]")
        axes[0].set_title(title)
    save(fig, target)
    return Path(target)
