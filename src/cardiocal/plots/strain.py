"""Fig 9 analogue (Zhu 2014): sector-mean Err and Ezz from BSDIR (circles) against the FE (line),
each panel titled with the RMSE between the two and labelled with both peak strains."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cardiocal.plots.common import plt, save_figure


def plot_sector_strains(
    path: str | Path, time_s: np.ndarray, bsdir: dict, fe: dict, case: str, comparison: dict
) -> None:
    sectors = sorted(bsdir)
    figure, axes = plt.subplots(
        2, len(sectors), figsize=(4.2 * len(sectors), 6), sharex=True, squeeze=False
    )
    for column, sector in enumerate(sectors):
        for row, component in enumerate(("Err", "Ezz")):
            axis = axes[row, column]
            peaks = comparison["peak_strain"][sector][component]
            axis.plot(
                time_s,
                bsdir[sector][component],
                "o",
                mfc="none",
                color="0.3",
                label=f"BSDIR (peak {peaks['bsdir']:+.3f})",
            )
            axis.plot(
                time_s,
                fe[sector][component],
                "-",
                color="k",
                label=f"FE, base fixed (peak {peaks['fe']:+.3f})",
            )
            axis.set_title(
                f"case {case}, sector {sector}: {component} "
                f"(RMSE {comparison['rmse'][sector][component]:.3f})",
                fontsize=9,
            )
            axis.grid(alpha=0.3)
            axis.set_ylabel("Green strain")
            axis.legend(fontsize=7)
        axes[1, column].set_xlabel("time (s)")
    figure.tight_layout()
    save_figure(figure, path)
