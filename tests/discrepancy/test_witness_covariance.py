"""The witness (cluster-robust) covariance behind every stated interval: honest where the model
error is shared within a witness, and no wider than the noise-only error where there is none.

A linear toy, y_gi = theta x_gi + b_g x_gi + noise, with G = 6 witnesses of 50 points each: b_g is
witness g's own model error (a marker on a mesh that moves it too much, a twitch the law fits
badly), drawn N(0, tau^2). The least-squares theta is unbiased but its noise-only interval ignores
b; the witness interval, Student's t with G - 1 degrees of freedom, must cover theta at about its
95 % over 400 seeds, and with tau = 0 stay of the noise-only interval's size.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from cardiocal.discrepancy.selection import HeldOut, bootstrap_gain, witness_covariance

WITNESSES, POINTS, THETA, NOISE = 6, 50, 2.0, 0.1
X = np.sin(np.linspace(0.3, 3.0, POINTS))


def coverage(tau: float, seeds: int = 400) -> tuple[float, float, float]:
    """(witness coverage, noise-only coverage, mean witness SE / noise-only SE)."""
    rows = [(f"w{g}", POINTS) for g in range(WITNESSES)]
    x = np.tile(X, WITNESSES)
    jacobian = (x / NOISE)[:, None]
    noise_se = NOISE / np.sqrt(x @ x)
    covered, covered_noise, ratio = 0, 0, []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        slope = THETA + np.repeat(rng.normal(0.0, tau, WITNESSES), POINTS)
        y = slope * x + rng.normal(0.0, NOISE, x.size)
        theta = (x @ y) / (x @ x)
        whitened = (theta * x - y) / NOISE
        assert abs(jacobian[:, 0] @ whitened) < 1e-8 * np.abs(jacobian[:, 0]).sum()  # the optimum
        covariance, count = witness_covariance(jacobian, whitened, rows, lambda name: name)
        se = float(np.sqrt(covariance[0, 0]))
        covered += abs(theta - THETA) <= stats.t.ppf(0.975, count - 1) * se
        covered_noise += abs(theta - THETA) <= 1.96 * noise_se
        ratio.append(se / noise_se)
    return covered / seeds, covered_noise / seeds, float(np.mean(ratio))


def test_the_witness_interval_covers_a_model_error_shared_within_witnesses():
    witness, noise_only, ratio = coverage(tau=0.1)
    assert 0.92 <= witness <= 0.99, witness
    assert noise_only < 0.5, noise_only  # the noise-only interval misses most of the time
    assert ratio > 4, ratio


def test_without_model_error_the_witness_interval_is_the_noise_one():
    witness, noise_only, ratio = coverage(tau=0.0)
    assert 0.92 <= witness <= 0.99 and 0.92 <= noise_only <= 0.98, (witness, noise_only)
    assert 0.9 < ratio < 1.05, ratio  # the sandwich is the noise-only error on average


def test_the_gain_interval_resamples_whole_witnesses():
    """Two held-out series a witness that carry the same model error (one copied into the other):
    resampled as series they look like twice the evidence and the gain's interval narrows; resampled
    as witnesses it does not (the same witnesses, each counted once, give the same interval)."""
    rng = np.random.default_rng(3)
    before_sums = rng.uniform(
        2.0, 8.0, 6
    )  # held-out sums beyond the parameters' error, per witness
    after_sums = before_sums * rng.uniform(0.3, 1.1, 6)

    def held(sums, copies):
        names = [f"w{g}/s{k}" for g in range(sums.size) for k in range(copies)]
        return HeldOut(
            [np.zeros(10)] * len(names),
            [0] * len(names),
            [float(s) for s in np.repeat(sums, copies)],
            names,
        )

    def by_witness(name):
        return name.split("/")[0]

    once = bootstrap_gain(held(before_sums, 1), held(after_sums, 1), 2000, 1, by_witness)
    twice = bootstrap_gain(held(before_sums, 2), held(after_sums, 2), 2000, 1, by_witness)
    as_series = bootstrap_gain(held(before_sums, 2), held(after_sums, 2), 2000, 1)
    np.testing.assert_allclose(twice, once)
    assert as_series[1] - as_series[0] < 0.85 * (twice[1] - twice[0]), (as_series, twice)


def test_parameters_of_very_different_units_keep_their_standard_errors():
    """A fit of a compliance (1e-9 m3/Pa) next to a stiffness (1e4 Pa): the diagonal of J^T J spans
    ~30 orders of magnitude, where np.linalg.pinv's cut (1e-15 of the largest singular value)
    drops the small parameter's direction and reports a zero standard error. The covariance of a
    linear least-squares problem is exact: (J^T J)^-1, whatever the units."""
    from cardiocal.calibrate.lsq import scaled_pinv

    rng = np.random.default_rng(3)
    unit_jacobian = rng.normal(size=(400, 3))
    scales = np.array(
        [1e9, 1.0, 1e-4]
    )  # d(residual)/d(parameter) of a compliance, a factor, a stiffness
    jacobian = unit_jacobian * scales
    information = jacobian.T @ jacobian
    exact = np.linalg.inv(unit_jacobian.T @ unit_jacobian) / np.outer(scales, scales)
    np.testing.assert_allclose(scaled_pinv(information), exact, rtol=1e-10)
    assert (
        np.linalg.pinv(information)[2, 2] < 1e-6 * exact[2, 2]
    )  # what the unscaled inverse reports
    # a true collinearity stays a pseudo-inverse: A X A = A
    collinear = np.column_stack([jacobian, 2.0 * jacobian[:, 1]])
    A = collinear.T @ collinear
    np.testing.assert_allclose(A @ scaled_pinv(A) @ A, A, rtol=1e-8, atol=1e-8 * np.abs(A).max())
