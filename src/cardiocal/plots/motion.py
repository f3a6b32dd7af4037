"""Apex-plane motion figure, the analogue of Zhu 2014 Figs 3-4."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cardiocal.motion.store import ApexMotionFit
from cardiocal.plots.common import plt, save_figure


def plot_apex_motion(path: str | Path, motion: ApexMotionFit, case: str) -> None:
    """Raw points (+) and robust smoothing-spline fit of w (mm) and theta (rad) against time;
    flagged outliers are shown as red crosses."""
    table = motion.table
    panels = [
        ("w", table.w_mm, "w (mm)", "mm"),
        ("theta", table.theta_rad, r"$\theta$ (rad)", "rad"),
    ]
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for axis, (name, fitted, label, units) in zip(axes, panels, strict=True):
        points = motion.points[name]
        raw_t, raw_y, inlier, rms = points.time_s, points.value, points.inlier, points.residual_rms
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
            table.time_s,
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
