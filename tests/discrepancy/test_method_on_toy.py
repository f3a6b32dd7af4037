"""The discrepancy method finds a hidden effect in a toy family, and nothing when there is none.

The toy's hidden effects are its own candidates: this checks the method's identifiability (a
candidate that is the truth is named and recovered), not discovery; effects outside the list are
in test_verdicts_on_toy.py.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from cardiocal.discrepancy import Settings, analyse, second_difference_noise_sd

spec = importlib.util.spec_from_file_location("toy", Path(__file__).with_name("toy.py"))
toy = importlib.util.module_from_spec(spec)
spec.loader.exec_module(toy)

RANGES = {
    "load_dependent_decay": (0.15, 0.4),
    "time_offset": (0.04, 0.12),
    "gain_nonlinearity": (0.08, 0.25),
}


def draw(seed: int) -> tuple[str | None, float]:
    rng = np.random.default_rng(seed)
    hidden = ([None] + list(RANGES))[seed % 4]
    if hidden is None:
        return None, 0.0
    low, high = RANGES[hidden]
    return hidden, float(
        rng.choice([-1, 1]) * rng.uniform(low, high)
    ) if hidden != "time_offset" else float(rng.uniform(low, high))


@pytest.mark.parametrize("seed", range(8))
def test_hidden_effect_is_named(seed):
    hidden, value = draw(seed)
    problem = toy.ToyProblem(toy.synthesize(seed, hidden, value))
    result = analyse(problem, Settings(bootstrap_samples=300, seed=seed))
    assert result.cause == (hidden or "none")
    assert result.verdict == ("named" if hidden else "none")
    if hidden is not None:
        (parameter,) = result.extension_parameters()
        assert abs(parameter["value"] - value) < 3 * parameter["standard_error"]
        assert result.gain_percent > 0 and result.gain_ci95[0] > 0
        assert result.baseline.values[0] != pytest.approx(result.extended.values[0], rel=1e-6)
    else:
        assert result.baseline_misfit.within_noise


def test_noise_estimate_from_data():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 400)
    values = np.sin(2 * np.pi * t) + rng.normal(0, 0.05, t.size)
    assert second_difference_noise_sd(values) == pytest.approx(0.05, rel=0.1)


def test_held_out_series_of_some_folds_pool_as_if_predicted_alone():
    """A family's held-out error is sliced from the pooled predictions: the RMSE of the kept
    series over all their samples, the series' order and folds kept."""
    from cardiocal.discrepancy.selection import HeldOut

    series = [np.array([1.0, -1.0]), np.array([2.0]), np.array([3.0, 0.0, 0.0]), np.array([-4.0])]
    pooled = HeldOut(series, [0, 0, 1, 2], [0.5, 0.25, 1.0, 2.0])
    assert pooled.rmse == pytest.approx(np.sqrt((1 + 1 + 4 + 9 + 16) / 7))
    family = pooled.of_folds(range(1, 3))
    assert family.fold == [1, 2] and [s.tolist() for s in family.series] == [
        [3.0, 0.0, 0.0],
        [-4.0],
    ]
    assert family.rmse == pytest.approx(np.sqrt((9 + 16) / 4))
    assert family.adjusted_sums == [1.0, 2.0]


def test_an_overshooting_one_step_start_is_halved_until_it_beats_the_baseline():
    """The start of an extension's fit: the one-step estimate clipped to the bounds, halved towards
    0 while its chi^2 is above the baseline's. A gain nonlinearity of 0.1 started at 0.5 (its bound,
    far worse than no nonlinearity) comes back below the baseline's chi^2; a start that already
    beats it, and no backtracking, are left as they are."""
    from cardiocal.discrepancy.selection import backtracked_start, fit

    problem = toy.ToyProblem(toy.synthesize(11, "gain_nonlinearity", 0.1))
    baseline = fit(problem, None, problem.conditions)
    candidate = problem.candidates["gain_nonlinearity"]

    def chi2(value):
        series = problem.residuals(
            baseline.values, candidate, np.array([value]), problem.conditions
        )
        return sum(float(np.sum((r / toy.NOISE) ** 2)) for r in series.values())

    assert chi2(0.5) > baseline.chi2
    start = backtracked_start(problem, baseline, candidate, np.array([3.0]), problem.conditions, 8)
    assert (
        0 < start[0] < 0.5
        and chi2(start[0]) < baseline.chi2
        and chi2(2 * start[0]) >= baseline.chi2
    )
    assert (
        backtracked_start(problem, baseline, candidate, np.array([0.08]), problem.conditions, 8)[0]
        == 0.08
    )
    assert (
        backtracked_start(problem, baseline, candidate, np.array([3.0]), problem.conditions, 0)[0]
        == 0.5
    )
