"""Figures of the fibre calibration, the analogues of Caruel 2013 Fig 3."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.calibrate.fiber_store import FiberCalibrationRecord
from cardiocal.plots.common import plt, save_figure


def plot_fiber_calibration(path: str | Path, record: FiberCalibrationRecord) -> None:
    """Strain e = ((L/L0)^2 - 1)/2 (top) and tension F/A0 (bottom) against time for the high (left)
    and low (right) preloads: data dashed, model solid, one colour per afterload (Fig 3(a)-(d))."""
    summary = record.summary
    L0 = summary["specimen"]["length_mm"]
    area_mm2 = summary["specimen"]["area_mm2"]
    preloads = sorted({t.preload_mn for t in record.twitches}, reverse=True)
    figure, axes = plt.subplots(
        2, len(preloads), figsize=(5.2 * len(preloads), 7), sharex=True, squeeze=False
    )
    for column, preload in enumerate(preloads):
        mine = [t for t in record.twitches if t.preload_mn == preload]
        colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(mine)))
        for colour, twitch in zip(colours, mine, strict=True):
            trace = twitch.traces
            label = "isometric" if twitch.isometric else f"$F_a$ = {twitch.afterload_mn:.4g} mN"
            for kind, style in (("measured", "--"), ("model", "-")):
                strain = 0.5 * ((trace[f"length_{kind}_mm"] / L0) ** 2 - 1.0)
                tension = trace[f"force_{kind}_mn"] / area_mm2  # mN/mm^2 = kPa
                axes[0, column].plot(
                    trace["time_s"],
                    strain,
                    style,
                    color=colour,
                    lw=1.0 if kind == "measured" else 1.6,
                    label=label if kind == "model" else None,
                )
                axes[1, column].plot(
                    trace["time_s"],
                    tension,
                    style,
                    color=colour,
                    lw=1.0 if kind == "measured" else 1.6,
                )
        axes[0, column].set_title(f"preload {preload:.3g} mN (dashed: data, solid: model)")
        axes[0, column].set_ylabel("strain e")
        axes[1, column].set_ylabel(r"tension $F_{tip}/A_0$ (kPa)")
        axes[1, column].set_xlabel("time (s)")
        axes[0, column].legend(fontsize=7, loc="lower right")
        for axis in axes[:, column]:
            axis.grid(alpha=0.3)
    figure.suptitle(
        f"1D fibre calibration: residual SD {summary['residual_sd_in_noise_units']:.3g} noise SDs"
    )
    save_figure(figure, path)


def plot_hill_curve(path: str | Path, hill: Mapping[str, Any]) -> None:
    """Peak shortening rate -de/dt against the afterload tension F_a/A0 per preload (Fig 3(e)):
    ``hill`` is the calibration summary's ``hill_curve`` (measured and model)."""
    figure, axis = plt.subplots(figsize=(5.5, 4.2))
    preloads = sorted(set(hill["measured"]["preload_n"]), reverse=True)
    for preload, colour in zip(preloads, ("tab:red", "tab:blue"), strict=False):
        for kind, style in (("measured", "o"), ("model", "-")):
            curve = hill[kind]
            pick = np.array(curve["preload_n"]) == preload
            tension = np.array(curve["tension_pa"])[pick] / 1e3
            rate = np.array(curve["peak_shortening_rate_per_s"])[pick]
            order = np.argsort(tension)
            axis.plot(
                tension[order],
                rate[order],
                style,
                color=colour,
                label=f"{kind}, preload {preload * 1e3:.3g} mN",
            )
    axis.set_xlabel(r"afterload tension $F_a/A_0$ (kPa)")
    axis.set_ylabel(r"peak shortening rate $-\dot e$ (1/s)")
    axis.set_title("Hill force-velocity curves")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    save_figure(figure, path)
