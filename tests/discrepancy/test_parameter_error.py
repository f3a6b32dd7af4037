"""The held-out misfit test takes the fitted parameters' prediction error out.

A right straight-line model y = a + b x fitted on conditions near x = 0 and asked to predict
conditions far from them (x = 2-2.6: an extrapolation, like a preload predicted from the other)
misses the held-out data by more than the noise because a and b carry their fitting error. For a
linear model with Gaussian noise the parameter-adjusted sum of a fold,
r^T (I + J A^-1 J^T)^-1 r, is exactly chi-square on its samples, so its mean over seeds is the
sample count; the misfit test on it keeps its level on a right model, the one on the raw sums
rejects it (at zero tolerance and alpha = 5 %, measured over 200 seeds: 2 rejected against 175 on
the raw sums). A misfit that no parameter change can mimic (a wave of 0.8 noise SDs along every
series) still counts: rejected in 36 of 40 seeds. And the extension that models that wave is
credited with all of the excess misfit on the same adjusted sums (median share near 1, at least
half in every one of 40 seeds), where the raw sums charge it with the line's extrapolation error
(a share below one half in 34 of 40 seeds: a right extension would be called ``unexplained``).

The default ``parameter_error = "refit"`` statistic, chi^2 of every condition minus chi^2 of the
fold's training conditions, is the prediction-interval form exactly for the line (fold totals
agree to 1e-6), and stays chi-square where the model is nonlinear in a parameter the training
conditions hardly determine: for y = a + exp(b x) predicted far from near (measured over 100
seeds: mean statistic 0.96 of the sample count, chi-square up to the Laplace approximation, 3 seeds
above the (1 + 0.1)^2 tolerance) where the linearised form, evaluated at the training fit's b, keeps
much of the extrapolation error as misfit (53 seeds above the tolerance, mean 3.4).
"""

from __future__ import annotations

import numpy as np

from cardiocal.discrepancy import Candidate, Parameter, Settings
from cardiocal.discrepancy.selection import ProblemDefaults, held_out
from cardiocal.discrepancy.verdict import explained_fraction, misfit_test

POSITIONS = {
    "x000": 0.0,
    "x010": 0.1,
    "x020": 0.2,
    "x030": 0.3,
    "x200": 2.0,
    "x220": 2.2,
    "x240": 2.4,
    "x260": 2.6,
}
SAMPLES = 20
NEAR, FAR = tuple(POSITIONS)[:4], tuple(POSITIONS)[4:]


class LineProblem(ProblemDefaults):
    """Series of SAMPLES unit-noise samples of y = a + b x at each position; near -> far and
    back."""

    base_parameters = (
        Parameter("a", "1", -10.0, 10.0, 0.0, 1.0),
        Parameter("b", "1", -10.0, 10.0, 0.0, 1.0),
    )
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


def test_a_right_model_predicts_within_its_parameters_error():
    settings = Settings(difference_step=1e-6, tolerance=1e-10, parameter_error="linearised")
    ratios, rejected_with, rejected_without = [], 0, 0
    seeds = range(200)
    for seed in seeds:
        out = held_out(LineProblem(seed), None, settings)
        counts = sum(s.size for s in out.series)
        ratios.append(sum(out.adjusted_sums) / counts)
        rejected_with += not misfit_test(
            out.series, 0.0, 0.05, 1000, seed, out.adjusted_sums
        ).within_noise
        rejected_without += not misfit_test(out.series, 0.0, 0.05, 1000, seed).within_noise
    raw = sum(float(s @ s) for s in out.series) / counts
    assert (
        raw > 1.5
    )  # the far conditions' lever arm: the parameters' error is of the order of the noise
    assert abs(np.mean(ratios) - 1.0) < 3 * np.std(ratios) / np.sqrt(len(ratios))
    assert rejected_with <= 0.1 * len(seeds)
    assert rejected_without >= 0.5 * len(seeds)


class BumpProblem(LineProblem):
    """The line's data with a wave of 0.8 noise SDs (RMS) along every series: no straight line can
    mimic it (the model is constant along a series)."""

    def __init__(self, seed: int):
        super().__init__(seed)
        bump = 0.8 * np.sqrt(2.0) * np.sin(np.linspace(0.0, 2.0 * np.pi, SAMPLES))
        self.data = {c: y + bump for c, y in self.data.items()}


def test_a_misfit_no_parameter_can_mimic_still_counts():
    settings = Settings(difference_step=1e-6, tolerance=1e-10)
    rejected = sum(
        not misfit_test(
            (out := held_out(BumpProblem(seed), None, settings)).series,
            0.0,
            0.05,
            1000,
            seed,
            out.adjusted_sums,
        ).within_noise
        for seed in range(40)
    )
    assert rejected >= 0.8 * 40


WAVE = np.sqrt(2.0) * np.sin(np.linspace(0.0, 2.0 * np.pi, SAMPLES))


class WaveProblem(BumpProblem):
    """The bump's data, with the extension that models the wave: its amplitude (0.8 in the data)."""

    candidates = {
        "wave": Candidate(
            "wave",
            "a wave along every series",
            (Parameter("amplitude", "1", -10.0, 10.0, 0.0, 1.0),),
        )
    }

    def residuals(self, base, candidate, extension, conditions):
        amplitude = extension[0] if candidate is not None else 0.0
        return {
            c: base[0] + base[1] * POSITIONS[c] + amplitude * WAVE - self.data[c]
            for c in conditions
        }


def test_the_right_extension_explains_the_whole_excess_beyond_the_parameters_error():
    settings = Settings(difference_step=1e-6, tolerance=1e-10)
    adjusted, raw = [], []
    for seed in range(40):
        problem = WaveProblem(seed)
        before, after = (
            held_out(problem, None, settings),
            held_out(problem, problem.candidates["wave"], settings),
        )
        raw.append(explained_fraction(before.series, after.series, 200, seed)[0])
        adjusted.append(
            explained_fraction(
                before.series, after.series, 200, seed, before.adjusted_sums, after.adjusted_sums
            )[0]
        )
    assert 0.8 < np.median(adjusted) < 1.25
    assert sum(share >= 0.5 for share in adjusted) >= 0.9 * len(adjusted)
    assert sum(share < 0.5 for share in raw) >= 0.7 * len(raw)


def fold_totals(out) -> list[float]:
    return [
        sum(q for q, f in zip(out.adjusted_sums, out.fold, strict=True) if f == k)
        for k in sorted(set(out.fold))
    ]


def test_the_refit_statistic_is_the_prediction_interval_for_a_linear_model():
    for seed in range(5):
        refit = held_out(
            LineProblem(seed),
            None,
            Settings(difference_step=1e-6, tolerance=1e-10, parameter_error="refit"),
        )
        linearised = held_out(
            LineProblem(seed),
            None,
            Settings(difference_step=1e-6, tolerance=1e-10, parameter_error="linearised"),
        )
        np.testing.assert_allclose(fold_totals(refit), fold_totals(linearised), rtol=1e-6)


class ExponentialProblem(LineProblem):
    """y = a + exp(b x), b = 1: the near conditions determine b to about +-0.6, on which the far
    conditions' prediction depends exponentially."""

    def __init__(self, seed: int, a: float = 1.0, b: float = 1.0):
        rng = np.random.default_rng(seed)
        self.data = {
            c: a + np.exp(b * x) + rng.normal(0.0, 1.0, SAMPLES) for c, x in POSITIONS.items()
        }
        self.noise_sd = {c: 1.0 for c in POSITIONS}

    def residuals(self, base, candidate, extension, conditions):
        return {c: base[0] + np.exp(base[1] * POSITIONS[c]) - self.data[c] for c in conditions}


def test_the_refit_statistic_keeps_a_nonlinear_right_model_within_the_noise():
    tolerance = 1.1**2
    statistic = {}
    for method in ("refit", "linearised"):
        settings = Settings(difference_step=1e-6, tolerance=1e-10, parameter_error=method)
        statistic[method] = np.array(
            [
                sum((out := held_out(ExponentialProblem(seed), None, settings)).adjusted_sums)
                / sum(s.size for s in out.series)
                for seed in range(100)
            ]
        )
    raw = held_out(ExponentialProblem(0), None, Settings(difference_step=1e-6, tolerance=1e-10))
    assert (
        sum(float(s @ s) for s in raw.series) / sum(s.size for s in raw.series) > 4.0
    )  # the prediction's own error is large
    refit, linearised = statistic["refit"], statistic["linearised"]
    assert (
        abs(np.mean(refit) - 1.0) < 0.05
    )  # chi-square up to the Laplace approximation (0.96 measured)
    assert np.sum(refit > tolerance) <= 10
    assert np.sum(linearised > tolerance) >= 30
