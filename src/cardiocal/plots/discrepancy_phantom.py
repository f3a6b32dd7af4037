"""The phantom discrepancy figure: residuals of w and v before and after the named extension."""

from __future__ import annotations

from pathlib import Path
import textwrap

from cardiocal.plots.common import plt, save_figure


def plot_residuals(path: str | Path, problem, analysis, sentence: str) -> None:
    """Offset-free residuals (model - measured, mm) of every marker component and case, baseline
    (grey) and, when a cause is named, the extended model (black), with the +-2 noise-SD band."""
    cases = problem.conditions
    names = sorted({name.split("/", 1)[1] for name in analysis.baseline.series})
    figure, axes = plt.subplots(len(cases), len(names), figsize=(2.4 * len(names), 2.2 * len(cases) + 1.0), sharex=True, sharey=True, squeeze=False)
    for row, case in enumerate(cases):
        measured = {m.name: m for m in problem.measured[case]}
        for column, name in enumerate(names):
            axis = axes[row, column]
            key = f"{case}/{name}"
            time_s = measured[name].time_s
            sigma = problem.noise_sd[key]
            axis.fill_between([time_s[0], time_s[-1]], -2 * sigma, 2 * sigma, color="tab:green", alpha=0.15, lw=0)
            axis.plot(time_s, analysis.baseline.series[key], color="0.55", lw=0.8, label="baseline")
            if analysis.extended is not None:
                axis.plot(time_s, analysis.extended.series[key], color="k", lw=0.8, label=analysis.cause.replace("_", " "))
            axis.set_title(f"case {case}: {name.replace('_', ' ')}", fontsize=8)
            axis.grid(alpha=0.3)
        axes[row, 0].set_ylabel("residual (mm)")
    for axis in axes[-1]:
        axis.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle("\n".join(textwrap.wrap(sentence, 140)), fontsize=9)
    figure.tight_layout()
    save_figure(figure, path)
