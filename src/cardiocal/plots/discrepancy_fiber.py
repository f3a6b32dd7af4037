"""Figure of the fibre discrepancy stage: residuals before and after the extension,
and the ranking."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from cardiocal.discrepancy.fiber import FiberAnalysis
from cardiocal.plots.common import plt, save_figure
from cardiocal.plots.ranking import plot_ranking


def plot_discrepancy_fiber(path: str | Path, result: FiberAnalysis) -> None:
    """Force (top) and length (middle) residuals model - data against time, high preload left, low
    right, one colour per afterload: baseline dotted, extended solid (only the baseline when no
    cause is significant). Bottom: held-out RMSE (noise SDs) of the baseline and of every fitted
    candidate. The quotable sentence is the title."""
    problem, analysis = result.problem, result.analysis
    preloads = sorted({t.preload_n for t in problem.twitch.values()}, reverse=True)
    figure = plt.figure(figsize=(5.4 * len(preloads), 10.5))
    grid = figure.add_gridspec(3, len(preloads), height_ratios=[1.0, 1.0, 0.8])
    fits = [("baseline", analysis.baseline, ":")] + (
        [(analysis.cause, analysis.extended, "-")] if analysis.extended else []
    )
    for column, preload in enumerate(preloads):
        names = [n for n in problem.conditions if problem.twitch[n].preload_n == preload]
        colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(names)))
        force_axis = figure.add_subplot(grid[0, column])
        length_axis = figure.add_subplot(grid[1, column], sharex=force_axis)
        for colour, name in zip(colours, names, strict=True):
            t = problem.twitch[name].time_s
            for _, fit, style in fits:
                force_axis.plot(
                    t,
                    fit.series[f"{name} force"],
                    style,
                    color=colour,
                    lw=1.0,
                    label=name.split("/")[1] if style == fits[-1][2] else None,
                )
                length_axis.plot(t, 1e3 * fit.series[f"{name} length"], style, color=colour, lw=1.0)
        sd = problem.noise_sd[f"{names[0]} force"]
        force_axis.axhspan(-2 * sd, 2 * sd, color="0.85", zorder=0)
        length_axis.axhspan(
            -2e3 * problem.noise_sd[f"{names[0]} length"],
            2e3 * problem.noise_sd[f"{names[0]} length"],
            color="0.85",
            zorder=0,
        )
        force_axis.set_title(f"preload {preload * 1e3:g} mN", fontsize=9)
        force_axis.set_ylabel("force residual (mN)")
        length_axis.set_ylabel("length residual (µm)")
        length_axis.set_xlabel("time (s)")
        force_axis.legend(fontsize=7, loc="upper right", title="afterload", title_fontsize=7)
        for axis in (force_axis, length_axis):
            axis.grid(alpha=0.3)
    plot_ranking(figure.add_subplot(grid[2, :]), analysis)
    what = (
        "dotted: baseline"
        + (f", solid: with {analysis.cause}" if analysis.extended else "")
        + "; grey band: +-2 noise SDs"
    )
    figure.suptitle("\n".join(textwrap.wrap(result.sentence(), 120) + [f"({what})"]), fontsize=9)
    figure.tight_layout()
    save_figure(figure, path)
