"""The phantom discrepancy figure: residuals of w and v before and after the named extension."""

from __future__ import annotations

import textwrap
from pathlib import Path

from cardiocal.plots.common import plt, save_figure


def plot_residuals(path: str | Path, problem, analysis, sentence: str) -> None:
    """Offset-free residuals (model - measured, mm) of every marker component and case, then the
    residuals of the tagged-MRI sector strains when the fit used them (one y scale for the markers,
    one for the strains), baseline (grey) and, when a cause is named, the extended model (black),
    with the +-2 noise-SD band."""
    cases = problem.conditions
    names = sorted({name.split("/", 1)[1] for name in analysis.baseline.series})
    markers = [name for name in names if name.startswith("marker")]
    strains = [name for name in names if name.startswith("sector")]
    columns = markers + strains
    figure, axes = plt.subplots(
        len(cases),
        len(columns),
        figsize=(2.4 * len(columns), 2.2 * len(cases) + 1.0),
        sharex=True,
        squeeze=False,
    )
    for row, case in enumerate(cases):
        times = {m.name: m.time_s for m in problem.measured[case]} | {
            s.name: s.time_s for s in problem.measured_strain.get(case, ())
        }
        for column, name in enumerate(columns):
            axis = axes[row, column]
            key = f"{case}/{name}"
            if key not in analysis.baseline.series:
                axis.set_visible(False)
                continue
            time_s = times[name]
            sigma = problem.noise_sd[key]
            axis.fill_between(
                [time_s[0], time_s[-1]], -2 * sigma, 2 * sigma, color="tab:green", alpha=0.15, lw=0
            )
            axis.plot(time_s, analysis.baseline.series[key], color="0.55", lw=0.8, label="baseline")
            if analysis.extended is not None:
                axis.plot(
                    time_s,
                    analysis.extended.series[key],
                    color="k",
                    lw=0.8,
                    label=analysis.cause.replace("_", " "),
                )
            axis.set_title(
                f"case {case}: {name.replace('sector', 'sector ').replace('_', ' ')}", fontsize=8
            )
            axis.grid(alpha=0.3)
        axes[row, 0].set_ylabel("residual (mm)")
        if strains:
            axes[row, len(markers)].set_ylabel("residual (strain)")
    for group in (slice(0, len(markers)), slice(len(markers), len(columns))):
        shown = [axis for axis in axes[:, group].ravel() if axis.get_visible()]
        if shown:
            low = min(axis.get_ylim()[0] for axis in shown)
            high = max(axis.get_ylim()[1] for axis in shown)
            for axis in shown:
                axis.set_ylim(low, high)
    for axis in axes[-1]:
        axis.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle("\n".join(textwrap.wrap(sentence, 140)), fontsize=9)
    figure.tight_layout()
    save_figure(figure, path)
