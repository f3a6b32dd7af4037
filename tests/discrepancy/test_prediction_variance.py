"""The held-out misfit test carries the fitted parameters' prediction error (issue 18).

A right straight-line model y = a + b x fitted on conditions near x = 0 and asked to predict
conditions far from them (x = 2-2.6: an extrapolation, like a preload predicted from the other)
misses the held-out data by more than the noise because a and b carry their fitting error. For a
linear model with Gaussian noise E[S_s] = n_s + v_s exactly, v_s = sum_i J_i (J^T J)^{-1} J_i^T
(the prediction-interval term), so the mean of sum S / sum (n + v) over seeds is 1; the misfit test
that uses v (and the spread of the parameter error a fold shares) keeps its level on a right model
(at zero tolerance, 2.5 % of 200 seeds rejected at alpha = 5 %; resampling the series as if they
were independent rejected 12 of 60 even at tolerance 0.1), and the one that ignores v rejects it
(88 % of 200).
"""

from __future__ import annotations

import numpy as np

from cardiocal.discrepancy import Parameter, Settings
from cardiocal.discrepancy.selection import held_out
from cardiocal.discrepancy.verdict import misfit_test

POSITIONS = {"x000": 0.0, "x010": 0.1, "x020": 0.2, "x030": 0.3, "x200": 2.0, "x220": 2.2, "x240": 2.4, "x260": 2.6}
SAMPLES = 20
NEAR, FAR = tuple(POSITIONS)[:4], tuple(POSITIONS)[4:]


class LineProblem:
    """Series of SAMPLES unit-noise samples of y = a + b x at each position; near -> far and back."""

    base_parameters = (Parameter("a", "1", -10.0, 10.0, 0.0, 1.0), Parameter("b", "1", -10.0, 10.0, 0.0, 1.0))
    candidates: dict = {}
    conditions = tuple(POSITIONS)
    folds = ((NEAR, FAR), (FAR, NEAR))
    nuisance_parameters = 0

    def __init__(self, seed: int, a: float = 1.0, b: float = 0.5):
        rng = np.random.default_rng(seed)
        self.data = {c: a + b * x + rng.normal(0.0, 1.0, SAMPLES) for c, x in POSITIONS.items()}
        self.noise_sd = {c: 1.0 for c in POSITIONS}

    def residuals(self, base, candidate, extension, conditions):
        return {c: base[0] + base[1] * POSITIONS[c] - self.data[c] for c in conditions}


def test_a_right_model_predicts_within_its_prediction_variance():
    settings = Settings(difference_step=1e-6, tolerance=1e-10)
    ratios, rejected_with, rejected_without = [], 0, 0
    seeds = range(60)
    for seed in seeds:
        out = held_out(LineProblem(seed), None, settings)
        sums = sum(float(np.sum(s**2)) for s in out.series)
        counts = sum(s.size for s in out.series)
        ratios.append(sums / (counts + sum(out.prediction_variance)))
        rejected_with += not misfit_test(out.series, 0.0, 0.05, 1000, seed, out.prediction_error()).within_noise
        rejected_without += not misfit_test(out.series, 0.0, 0.05, 1000, seed).within_noise
    # the far conditions' lever arm: the prediction variance is of the order of the noise itself
    assert np.mean(out.prediction_variance) > 0.5 * SAMPLES
    assert abs(np.mean(ratios) - 1.0) < 3 * np.std(ratios) / np.sqrt(len(ratios))
    assert rejected_with <= 0.1 * len(seeds)
    assert rejected_without >= 0.5 * len(seeds)
