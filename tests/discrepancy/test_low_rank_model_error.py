"""The low-rank model error of a series: known shapes of unknown amplitudes.

The whitening must be exact (W^T W = (sigma^2 I + V V^T)^-1, one shape or two), and on a linear toy,
y = theta x + a v + noise with a ~ N(0, 1) (the model error the shape describes, of the size
estimated), the fit on the whitened residuals must cover theta at its 95 % over 2000 seeds, where
the fit that ignores v, with v leaning on x, does not; an overstated v (the true error a third of
it) keeps the coverage at least nominal.
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.discrepancy.residuals import LowRankModelError

POINTS, THETA, NOISE = 19, 0.5, 0.005
X = np.sin(np.linspace(0.2, 3.0, POINTS)) * 0.1  # a strain response per unit of the parameter
V = 0.01 * np.linspace(0.0, 1.0, POINTS) ** 2  # a mesh error growing over the cycle


@pytest.mark.parametrize("rank", [1, 2])
def test_the_whitening_is_the_inverse_square_root_of_the_covariance(rank):
    errors = np.stack([V, 0.004 * np.sin(np.linspace(0.0, 6.0, POINTS))][:rank])
    error = LowRankModelError.of(errors, NOISE)
    whitening = np.stack([error.projected(column) for column in np.eye(POINTS)], axis=1) / NOISE
    covariance = NOISE**2 * np.eye(POINTS) + errors.T @ errors
    np.testing.assert_allclose(whitening.T @ whitening @ covariance, np.eye(POINTS), atol=1e-10)
    # no error: the residual is left as it is
    residual = np.random.default_rng(0).normal(size=POINTS)
    np.testing.assert_array_equal(
        LowRankModelError.of(np.zeros(POINTS), NOISE).projected(residual), residual
    )


def coverage(amplitude_sd: float, with_error: bool, seeds: int = 2000) -> float:
    """How often theta +- 1.96 SE covers theta, SE from the whitened least squares."""
    error = LowRankModelError.of(V, NOISE)
    x = error.projected(X) / NOISE if with_error else X / NOISE
    se = 1.0 / np.sqrt(x @ x)
    covered = 0
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        y = THETA * X + rng.normal(0.0, amplitude_sd) * V + rng.normal(0.0, NOISE, POINTS)
        w = error.projected(y) / NOISE if with_error else y / NOISE
        theta = (x @ w) / (x @ x)
        covered += abs(theta - THETA) <= 1.96 * se
    return covered / seeds


def test_the_model_error_restores_the_coverage():
    assert abs(coverage(1.0, with_error=True) - 0.95) < 0.015
    assert coverage(1.0, with_error=False) < 0.6  # v leans on x: the plain fit is biased


@pytest.mark.parametrize("amplitude_sd", [0.0, 1.0 / 3.0])
def test_an_overstated_model_error_is_conservative(amplitude_sd):
    assert coverage(amplitude_sd, with_error=True) >= 0.95 - 0.015
