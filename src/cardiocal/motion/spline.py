"""Robust smoothing splines with the smoothing chosen from the data.

The cubic smoothing spline f minimises  sum_i w_i (y_i - f(t_i))^2 + lam * int f''(t)^2 dt,
with lam chosen by generalized cross-validation (Craven & Wahba 1979; scipy's
``make_smoothing_spline``). Outliers (a mis-detected marker) are down-weighted by iteratively
reweighted least squares with Tukey's bisquare weights

    w_i = (1 - (r_i / (c s))^2)^2  if |r_i| < c s, else 0,

where r_i are the residuals of the previous fit and s = 1.4826 * median|r_i| is their robust
standard deviation. Repeated abscissae (two cameras seeing one frame) are merged exactly: the
weighted least-squares term of several points at one time equals that of their weighted mean
with the summed weight.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import BSpline, make_smoothing_spline

MAD_TO_SD = 1.4826


@dataclass(frozen=True)
class RobustSplineSettings:
    robust_iterations: int = 6
    tukey_c: float = 4.685
    outlier_threshold_sd: float = 4.0

    @classmethod
    def from_config(cls, spline: Mapping[str, Any]) -> RobustSplineSettings:
        """The config's ``motion.spline`` section (validated by the schema)."""
        return cls(
            int(spline["robust_iterations"]),
            float(spline["tukey_c"]),
            float(spline["outlier_threshold_sd"]),
        )


@dataclass(frozen=True)
class RobustSplineFit:
    spline: BSpline
    weights: np.ndarray  # final robustness weight of every input point, in [0, 1]
    inlier: np.ndarray  # bool: |residual| <= outlier_threshold_sd * robust SD
    residual: np.ndarray  # y - f(t) at every input point
    residual_rms: float  # RMS residual of the inliers
    robust_sd: float  # 1.4826 * median |residual|


def _merge_repeated(
    t: np.ndarray, y: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sum weights and take weighted means of points sharing one abscissa; drop
    zero-weight times."""
    unique_t, index = np.unique(t, return_inverse=True)
    weight_sum = np.bincount(index, weights=w, minlength=unique_t.size)
    weighted_y = np.bincount(index, weights=w * y, minlength=unique_t.size)
    keep = weight_sum > 1e-9
    return unique_t[keep], weighted_y[keep] / weight_sum[keep], weight_sum[keep]


def _fit(t: np.ndarray, y: np.ndarray, w: np.ndarray) -> BSpline:
    merged_t, merged_y, merged_w = _merge_repeated(t, y, w)
    if merged_t.size < 5:
        raise ValueError("fewer than 5 distinct times carry weight: cannot fit a smoothing spline")
    return make_smoothing_spline(merged_t, merged_y, w=merged_w / merged_w.mean(), lam=None)


def robust_smoothing_spline(
    time_s: np.ndarray, values: np.ndarray, settings: RobustSplineSettings = RobustSplineSettings()
) -> RobustSplineFit:
    """Fit a GCV smoothing spline to (time_s, values), robust to outliers (module docstring)."""
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(values, dtype=float)
    weights = np.ones_like(y)
    spline = _fit(t, y, weights)
    for _ in range(settings.robust_iterations):
        residual = y - spline(t)
        scale = MAD_TO_SD * np.median(np.abs(residual))
        if scale <= 0:
            break
        ratio = residual / (settings.tukey_c * scale)
        weights = np.where(np.abs(ratio) < 1, (1 - ratio**2) ** 2, 0.0)
        spline = _fit(t, y, weights)
    residual = y - spline(t)
    robust_sd = MAD_TO_SD * float(np.median(np.abs(residual)))
    inlier = np.abs(residual) <= settings.outlier_threshold_sd * robust_sd
    residual_rms = float(np.sqrt(np.mean(residual[inlier] ** 2)))
    return RobustSplineFit(spline, weights, inlier, residual, residual_rms, robust_sd)
