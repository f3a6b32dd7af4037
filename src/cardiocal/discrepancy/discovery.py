"""Discovery: a sparse additive correction from a library of physical terms, when no candidate
explains the misfit.

When the verdict is ``unexplained`` or ``partial`` the stage proposes what the missing term may look
like: the misfit the adopted model leaves, d = data - model, is regressed on a library of K terms
that a family writes from quantities with a physical meaning (time since the stimulus, length,
shortening velocity, force, load, the twitch's place in the recording; a marker's own model track,
its velocity and acceleration, the other in-plane component),

    d_s(t) / sigma_s ~ sum_k xi_k theta_sk(t) / sigma_s,

with few nonzero xi (sparse regression, as in SINDy: Brunton, Proctor & Kutz 2016, PNAS 113, 3932).
The sparsity is chosen on held-out data: for every penalty of the lasso path
(``sklearn.linear_model.lasso_path``, columns scaled to unit RMS), the support it selects is
refitted by least squares on each fold's training conditions and predicts its test conditions (the
family's own folds); the penalty with the smallest pooled held-out error wins, no correction at all
being one of the choices. On the chosen support the coefficients are refitted on every condition.
Residual series are autocorrelated, so the uncertainty comes from resampling whole series (B
bootstrap replicates of the selection and the refit): each term's selection frequency and the 95 %
percentile interval of its coefficient (zero where a replicate drops it). The held-out gain is
100 (1 - RMS_with / RMS_without) of the held-out predictions.

The result is a hypothesis for the user, not a cause: a term of the library can stand in for a
missing mechanism that merely correlates with it.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import lasso_path

from cardiocal.errors import InputError
from cardiocal.units import unit_suffix


@dataclass(frozen=True)
class Term:
    """One library term: a short name, what it is in words, and the units of its coefficient."""

    name: str
    description: str
    units: str


@dataclass(frozen=True)
class Library:
    """The terms and their values on every residual series: ``values[series]`` is (n_s, K), in the
    series' data units per unit coefficient; ``condition[series]`` names the series' condition (for
    the folds)."""

    terms: tuple[Term, ...]
    values: Mapping[str, np.ndarray]
    condition: Mapping[str, str]


@dataclass(frozen=True)
class DiscoverySettings:
    penalties: int = 40  # penalties of the lasso path, log-spaced down to 1e-3 of the largest
    bootstrap_samples: int = 200
    seed: int = 0

    @classmethod
    def from_config(
        cls, section: Mapping[str, Any], key: str, source: str | None = None
    ) -> DiscoverySettings:
        """From a family's config section ``key``: its ``discovery`` mapping (``penalties``,
        ``bootstrap_samples``) and the section's ``seed``."""
        discovery = section["discovery"]
        penalties, samples = int(discovery["penalties"]), int(discovery["bootstrap_samples"])
        if penalties < 2 or samples < 10:
            raise InputError(
                source,
                f"{key}.discovery",
                "penalties >= 2 and bootstrap_samples >= 10 "
                f"expected, got {penalties} and {samples}",
            )
        return cls(penalties, samples, int(section["seed"]))


@dataclass(frozen=True)
class Discovery:
    """The selected terms (``terms``: name, description, units, coefficient, ci95,
    selection_frequency) and the held-out RMS (noise SDs) without and with the correction."""

    terms: list[dict]
    heldout_rms_without: float
    heldout_rms_with: float
    of: str  # the model whose misfit was regressed: "baseline" or the partial candidate's name

    @property
    def heldout_gain_percent(self) -> float:
        return 100.0 * (1.0 - self.heldout_rms_with / self.heldout_rms_without)

    def in_words(self, top: int = 3) -> str:
        """The strongest selected terms as a sentence fragment (empty if none was selected)."""
        if not self.terms:
            return ""
        parts = [
            f"{t['description']} "
            f"({t['coefficient']:+.3g}{unit_suffix(t['units'])}, "
            f"selected in {100 * t['selection_frequency']:.0f} % of resamples)"
            for t in self.terms[:top]
        ]
        return "; ".join(parts)

    def as_dict(self) -> dict:
        return {
            "label": "hypothesis: a sparse additive correction of the misfit "
            "from a library of physical terms, not a named cause",
            "of": self.of,
            "terms": self.terms,
            "heldout_rms_without": self.heldout_rms_without,
            "heldout_rms_with": self.heldout_rms_with,
            "heldout_gain_percent": self.heldout_gain_percent,
        }


def _design(
    library: Library, misfit: Mapping[str, np.ndarray], noise_sd: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Whitened design X, target y, the series index of every row, the series' names."""
    names = list(misfit)
    x = np.vstack([np.asarray(library.values[s], dtype=float) / noise_sd[s] for s in names])
    y = np.concatenate([np.ravel(misfit[s]) / noise_sd[s] for s in names])
    rows = np.concatenate([np.full(np.size(misfit[s]), k) for k, s in enumerate(names)])
    return x, y, rows, names


def _supports(x: np.ndarray, y: np.ndarray, penalties: np.ndarray) -> list[np.ndarray]:
    """The lasso's support (boolean over the columns) at every penalty (columns already scaled)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        _, coefs, _ = lasso_path(x, y, alphas=penalties)
    return [np.abs(coefs[:, k]) > 0 for k in range(penalties.size)]


def _refit(x: np.ndarray, y: np.ndarray, support: np.ndarray) -> np.ndarray:
    """Least-squares coefficients on ``support`` (zero elsewhere)."""
    xi = np.zeros(x.shape[1])
    if support.any():
        xi[support] = np.linalg.lstsq(x[:, support], y, rcond=None)[0]
    return xi


def discover(
    library: Library,
    misfit: Mapping[str, np.ndarray],
    noise_sd: Mapping[str, float],
    folds: Sequence[tuple[Sequence[str], Sequence[str]]],
    settings: DiscoverySettings,
    of: str,
) -> Discovery:
    """The method of the module docstring on ``misfit`` (data - model per series, data units)."""
    x, y, rows, names = _design(library, misfit, noise_sd)
    scale = np.sqrt(np.mean(x**2, axis=0))
    usable = scale > 0
    xs = np.where(usable, x / np.where(usable, scale, 1.0), 0.0)
    top = float(np.max(np.abs(xs.T @ y))) / y.size
    penalties = top * np.logspace(0.0, -3.0, settings.penalties)
    row_condition = np.array([library.condition[names[k]] for k in rows])

    def rows_of(conditions: Sequence[str]) -> np.ndarray:
        return np.isin(row_condition, list(conditions))

    heldout_error = np.zeros(penalties.size + 1)  # the last: no correction
    for train, test in folds:
        train_rows, test_rows = rows_of(train), rows_of(test)
        supports = _supports(xs[train_rows], y[train_rows], penalties) + [
            np.zeros(xs.shape[1], dtype=bool)
        ]
        for k, support in enumerate(supports):
            xi = _refit(xs[train_rows], y[train_rows], support)
            heldout_error[k] += float(np.sum((y[test_rows] - xs[test_rows] @ xi) ** 2))
    tested = np.concatenate([rows_of(test) for _, test in folds]).sum()
    chosen = int(np.argmin(heldout_error))
    without, with_ = np.sqrt(heldout_error[-1] / tested), np.sqrt(heldout_error[chosen] / tested)
    if chosen == penalties.size:
        return Discovery([], float(without), float(without), of)
    penalty = penalties[chosen : chosen + 1]
    support = _supports(xs, y, penalty)[0]
    xi = _refit(xs, y, support)

    rng = np.random.default_rng(settings.seed)
    series_rows = [np.flatnonzero(rows == k) for k in range(len(names))]
    replicates = np.zeros((settings.bootstrap_samples, xs.shape[1]))
    for b in range(settings.bootstrap_samples):
        pick = np.concatenate([series_rows[k] for k in rng.integers(0, len(names), len(names))])
        replicates[b] = _refit(xs[pick], y[pick], _supports(xs[pick], y[pick], penalty)[0])
    frequency = np.mean(replicates != 0, axis=0)
    low, high = np.percentile(replicates, [2.5, 97.5], axis=0)
    terms: list[dict[str, Any]] = []
    for k in np.flatnonzero(support):  # type: ignore[assignment]  # numpy integer loop index
        term = library.terms[k]
        terms.append(
            {
                "name": term.name,
                "description": term.description,
                "units": term.units,
                "coefficient": float(xi[k] / scale[k]),
                "ci95": [float(low[k] / scale[k]), float(high[k] / scale[k])],
                "selection_frequency": float(frequency[k]),
                "share_of_correction": float(np.sum((xs[:, k] * xi[k]) ** 2)),
            }
        )
    total = sum(t["share_of_correction"] for t in terms) or 1.0
    for t in terms:
        t["share_of_correction"] /= total
    terms.sort(key=lambda t: -t["share_of_correction"])
    return Discovery(terms, float(without), float(with_), of)
