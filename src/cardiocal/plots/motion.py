"""Apex-plane motion figure, the analogue of Zhu 2014 Figs 3-4."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cardiocal.plots.common import plt, save_figure


def plot_apex_motion(path: str | Path, motion_h5: str | Path, case: str) -> None:
    """Raw points (+) and robust smoothing-spline fit of w (mm) and theta (rad) against time;
    flagged outliers are shown as red crosses."""
    import h5py

    with h5py.File(motion_h5, "r") as handle:
        time_s = handle["time_s"][()]
        fit = dict(handle["fit"].attrs)
        panels = [
            ("w", "w_mm", handle["w_mm"][()], "w (mm)", fit["w_residual_rms_mm"], "mm"),
            (
                "theta",
                "theta_rad",
                handle["theta_rad"][()],
                r"$\theta$ (rad)",
                fit["theta_residual_rms_rad"],
                "rad",
            ),
        ]
        raw = {
            name: (
                handle[f"raw/{name}/time_s"][()],
                handle[f"raw/{name}/{key}"][()],
                handle[f"raw/{name}/inlier"][()],
            )
            for name, key, *_ in panels
        }
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for axis, (name, _, fitted, label, rms, units) in zip(axes, panels):
        raw_t, raw_y, inlier = raw[name]
        axis.plot(
            raw_t[inlier], raw_y[inlier], "+", color="0.35", markersize=5, label="camera data"
        )
        if np.any(~inlier):
            axis.plot(
                raw_t[~inlier],
                raw_y[~inlier],
                "x",
                color="tab:red",
                label=f"outliers ({(~inlier).sum()})",
            )
        axis.plot(
            time_s,
            fitted,
            "-",
            color="k",
            lw=1.6,
            label=f"smoothing spline (GCV), rms {rms:.3g} {units}",
        )
        axis.set_xlabel("time (s)")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, loc="best")
    axes[0].set_title(f"Case {case}: long-axis displacement of the apex plane")
    axes[1].set_title(f"Case {case}: rotation of the apex plane")
    save_figure(figure, path)
