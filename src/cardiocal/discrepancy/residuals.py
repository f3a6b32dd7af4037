"""What is wrong: residual structure against the measurement noise.

A model that explains the data leaves residuals that look like the measurement noise: of the
noise's size and uncorrelated in time. Two statistics test that:

- the reduced chi-square  X2/nu = sum(r_i^2 / sigma^2) / (n - k), with the upper-tail
  probability of X2 under chi^2(n - k) (misfit larger than the noise explains);
- the lag-1 autocorrelation rho_1 of the residuals within each series, whose sampling
  distribution under white noise is ~ N(0, 1/n) (Box & Jenkins), turned into a Ljung-Box
  statistic Q = n (n + 2) sum_{h<=H} rho_h^2 / (n - h) ~ chi^2(H).

The noise level sigma is estimated from the data themselves where possible, by the
second-difference estimator for smooth signals sampled densely (Gasser, Sroka & Jennen-Steinmetz
1986, equally spaced samples): d_i = y_{i+1} - 2 y_i + y_{i-1} has variance 6 sigma^2 where the
smooth part's second difference is negligible; its robust form
sigma = 1.4826 median|d_i - median d| / sqrt(6) ignores the few samples at a sharp peak.

A series whose model error has known shapes v_1..v_k (data units, each an estimated error itself)
of unknown amplitudes has the covariance sigma^2 I + V V^T, V = [v_1 .. v_k] = U S W^T (thin SVD).
Its residual is whitened by (I - U diag(alpha) U^T) / sigma with
alpha_i = 1 - sigma / sqrt(sigma^2 + s_i^2): its square is (sigma^2 I + V V^T)^-1 times sigma^2
(Sherman-Morrison-Woodbury), so r - U (alpha * U^T r) has the covariance sigma^2 I and every
statistic on r / sigma keeps its meaning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats


def second_difference_noise_sd(values: np.ndarray) -> float:
    """Noise SD of a densely sampled smooth signal from its second differences
    (module docstring)."""
    values = np.asarray(values, dtype=float)
    second = values[2:] - 2 * values[1:-1] + values[:-2]
    return float(1.4826 * np.median(np.abs(second - np.median(second))) / np.sqrt(6.0))


@dataclass(frozen=True)
class LowRankModelError:
    """The model errors v_1..v_k (data units) of one series of noise SD ``noise_sd``: its residuals
    are whitened against sigma^2 I + V V^T by :meth:`projected` (module docstring)."""

    directions: np.ndarray  # (n, rank) U, orthonormal columns
    alpha: np.ndarray  # (rank,)

    @classmethod
    def of(cls, errors: np.ndarray, noise_sd: float) -> LowRankModelError:
        """From the (k, n) errors (rows: the shapes)."""
        u, sizes, _ = np.linalg.svd(np.atleast_2d(np.asarray(errors, float)).T, full_matrices=False)
        kept = sizes > 1e-12 * max(float(sizes.max(initial=0.0)), noise_sd)
        return cls(u[:, kept], 1.0 - noise_sd / np.hypot(noise_sd, sizes[kept]))

    def projected(self, residual: np.ndarray) -> np.ndarray:
        """r - U (alpha * U^T r): residuals of covariance sigma^2 I + V V^T made sigma^2 I."""
        return residual - self.directions @ (self.alpha * (self.directions.T @ residual))


def autocorrelation(residual: np.ndarray, max_lag: int) -> np.ndarray:
    """Sample autocorrelation rho_1..rho_max_lag of one residual series."""
    centred = np.asarray(residual, dtype=float) - np.mean(residual)
    denominator = np.sum(centred**2)
    if denominator == 0:
        return np.zeros(max_lag)
    return np.array(
        [np.sum(centred[h:] * centred[:-h]) / denominator for h in range(1, max_lag + 1)]
    )


@dataclass(frozen=True)
class ResidualDiagnostics:
    n_points: int
    n_parameters: int
    reduced_chi2: float
    chi2_p_value: float  # P(X2 >= observed | the model is right and sigma is the noise)
    lag1_autocorrelation: float  # mean over series
    ljung_box_p_value: float  # combined over series
    rms_by_group: dict[str, float]
    bias_by_group: dict[str, float]

    @property
    def misfit_exceeds_noise(self) -> bool:
        return self.chi2_p_value < 0.01 or self.ljung_box_p_value < 0.01

    def as_dict(self) -> dict:
        return {
            "n_points": self.n_points,
            "n_parameters": self.n_parameters,
            "reduced_chi2": self.reduced_chi2,
            "chi2_p_value": self.chi2_p_value,
            "lag1_autocorrelation": self.lag1_autocorrelation,
            "ljung_box_p_value": self.ljung_box_p_value,
            "misfit_exceeds_noise": self.misfit_exceeds_noise,
            "rms_by_group": self.rms_by_group,
            "bias_by_group": self.bias_by_group,
        }


def diagnose(
    series: dict[str, np.ndarray], noise_sd: dict[str, float], n_parameters: int, max_lag: int = 10
) -> ResidualDiagnostics:
    """Residual diagnostics of named residual series (data - model), each with its noise SD."""
    chi2 = sum(float(np.sum((r / noise_sd[name]) ** 2)) for name, r in series.items())
    n_points = sum(r.size for r in series.values())
    dof = max(n_points - n_parameters, 1)
    q_total, lags_total, rho1 = 0.0, 0, []
    for residual in series.values():
        n = residual.size
        lags = min(max_lag, n // 4)
        if lags < 1:
            continue
        rho = autocorrelation(residual, lags)
        q_total += n * (n + 2) * np.sum(rho**2 / (n - np.arange(1, lags + 1)))
        lags_total += lags
        rho1.append(rho[0])
    return ResidualDiagnostics(
        n_points=n_points,
        n_parameters=n_parameters,
        reduced_chi2=chi2 / dof,
        chi2_p_value=float(stats.chi2.sf(chi2, dof)),
        lag1_autocorrelation=float(np.mean(rho1)) if rho1 else 0.0,
        ljung_box_p_value=float(stats.chi2.sf(q_total, lags_total)) if lags_total else 1.0,
        rms_by_group={name: float(np.sqrt(np.mean(r**2))) for name, r in series.items()},
        bias_by_group={name: float(np.mean(r)) for name, r in series.items()},
    )
