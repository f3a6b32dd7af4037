"""Is the misfit within the noise, and how much of it does an extension explain? The four verdicts.

A finding has one of four verdicts (design notes, "Open world"):

- ``none``: the baseline's held-out misfit is within the noise;
- ``named``: one candidate explains the misfit: after it the held-out misfit is within the noise;
- ``partial``: a candidate explains most of the excess misfit, but significant misfit remains;
- ``unexplained``: the misfit is significant and no candidate explains it.

Held-out misfit. Every held-out series s (residual / noise SD, predicted by a fit that did not see
its condition) gives a sum of squares over its n_s samples. A right model does not predict it to
within the noise alone: the prediction also carries the error of the parameters fitted on the
other conditions, large where a fold extrapolates (a preload predicted from the other, which
leaves the Frank-Starling curve undetermined). That error is taken out: S_s is the series' share
of the chi^2 that the fold's test conditions add to a fit of every condition,
chi^2_all(theta_all) - chi^2_train(theta_train) (``parameter_error = "refit"``, exact;
:func:`cardiocal.discrepancy.selection.refit_adjusted_sums`), or of its linearisation, the
generalised-least-squares form of a regression's prediction interval r^T (I + J A^-1 J^T)^-1 r
(A the training conditions' information, J the prediction's sensitivity; ``"linearised"``,
:func:`cardiocal.discrepancy.selection.parameter_adjusted_sums`). Both are chi-square on the fold's
samples for a right model, so that a direction the training conditions leave undetermined is
discounted and any other misfit counts in full; the linearised form is not where a fold's fit
moves a poorly determined parameter far (it kept 5.8 of a clean fibre fold's 9.9 noise SDs as
misfit, where the refit leaves 1.1). The misfit's measure is

    M = sum_s S_s / sum_s n_s,

1 for a model that is right up to the noise and its own parameters' error (no degrees of freedom
are lost to the fit, since no held-out sample was fitted). Within a series the residuals of a
wrong model are strongly autocorrelated, so a white-noise chi-square on sum n_s samples rejects any
model whose error is a fraction of the noise. The test takes the series as the independent unit:
M* is M over series resampled with replacement (Efron & Tibshirani 1993, ch. 16), M0 a right
model's chi^2(sum n_s) / sum n_s, and the hypothesis is a tolerance, not perfection,

    H0: M <= (1 + tolerance)^2      (the misfit's RMS at most 1 + tolerance noise SDs),

with p-value P(M* <= (1 + tolerance)^2 M0) over independent draws of both, rejected below alpha.
The tolerance (default 0.1: a structured error of RMS up to sqrt(1.1^2 - 1) = 0.46 noise SDs counts
as "within the noise") covers the noise SD's own estimation error (the second-difference estimator
is good to a few per cent) and the linearisation of the parameters' error.

Explained fraction. The share of the baseline's excess held-out mean square (over the noise's 1)
that an extension removes,

    f = (M_base - M_ext) / (M_base - 1),

on the same parameter-adjusted M as the test (so that "explains" and "within the noise" are one
measure: an extension whose extra parameter the training conditions determine poorly is not
charged with its own extrapolation error, which the raw held-out sums would count as misfit), with
a 95 % interval from the same paired resampling of whole series.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cardiocal.errors import InputError

VERDICTS = ("none", "named", "partial", "unexplained")


def _sums(series: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Sum of squares and sample count of every held-out series."""
    return np.array([float(np.sum(s**2)) for s in series]), np.array(
        [s.size for s in series], dtype=float
    )


def _resamples(count: int, samples: int, seed: int) -> np.ndarray:
    """(samples, count) indices of whole series drawn with replacement."""
    return np.random.default_rng(seed).integers(0, count, (samples, count))


@dataclass(frozen=True)
class MisfitTest:
    """The held-out misfit against the noise (module docstring), in noise SDs."""

    rms_noise_sds: float
    #: sqrt(sum S_s / sum n_s): the misfit beyond what the fitted parameters' error explains
    adjusted_rms_noise_sds: float
    tolerance: float
    p_value: float  # P(M* <= (1 + tolerance)^2 M0): small when the misfit is beyond the tolerance
    alpha: float
    rms_ci95: tuple[float, float]
    series: int

    @property
    def within_noise(self) -> bool:
        return self.p_value >= self.alpha

    def as_dict(self) -> dict:
        return {
            "rms_noise_sds": self.rms_noise_sds,
            "rms_ci95": list(self.rms_ci95),
            "adjusted_rms_noise_sds": self.adjusted_rms_noise_sds,
            "within_noise": self.within_noise,
            "test": (
                "held-out mean square, the fitted parameters' error taken out, "
                f"against (1 + {self.tolerance:g})^2 noise variances, whole residual "
                f"series resampled ({self.series} series; the series is the independent unit)"
            ),
            "tolerance": self.tolerance,
            "p_value": self.p_value,
            "alpha": self.alpha,
        }


def misfit_test(
    series: Sequence[np.ndarray],
    tolerance: float,
    alpha: float,
    samples: int,
    seed: int,
    adjusted_sums: Sequence[float] | None = None,
) -> MisfitTest:
    """The test of the module docstring on whitened held-out ``series`` with their
    parameter-adjusted sums of squares S_s (None: exact parameters, S_s = the series' own
    sum of squares)."""
    raw, counts = _sums(series)
    sums = raw if adjusted_sums is None else np.asarray(adjusted_sums, dtype=float)
    picks = _resamples(sums.size, samples, seed)
    resampled = sums[picks].sum(axis=1) / counts[picks].sum(axis=1)
    right_model = np.random.default_rng(seed + 1).chisquare(counts.sum(), samples) / counts.sum()
    low, high = np.sqrt(
        np.percentile(raw[picks].sum(axis=1) / counts[picks].sum(axis=1), [2.5, 97.5])
    )
    return MisfitTest(
        rms_noise_sds=float(np.sqrt(raw.sum() / counts.sum())),
        adjusted_rms_noise_sds=float(np.sqrt(max(sums.sum(), 0.0) / counts.sum())),
        tolerance=tolerance,
        p_value=float(np.mean(resampled <= (1.0 + tolerance) ** 2 * right_model)),
        alpha=alpha,
        rms_ci95=(float(low), float(high)),
        series=int(sums.size),
    )


def explained_fraction(
    before: Sequence[np.ndarray],
    after: Sequence[np.ndarray],
    samples: int,
    seed: int,
    adjusted_before: Sequence[float] | None = None,
    adjusted_after: Sequence[float] | None = None,
) -> tuple[float | None, tuple[float, float] | None]:
    """f = (M_base - M_ext) / (M_base - 1) and its paired-bootstrap 95 % interval (module docstring)
    from the held-out series before and after the extension and their parameter-adjusted sums S_s
    (None: exact parameters, S_s = the series' sum of squares); (None, None) when the baseline's
    held-out mean square is not above the noise's."""
    sums_before, counts = _sums(before)
    sums_after, counts_after = _sums(after)
    if not np.array_equal(counts, counts_after):
        raise ValueError(
            "the held-out series before and after the extension must be the same series"
        )
    if adjusted_before is not None:
        sums_before = np.asarray(adjusted_before, dtype=float)
    if adjusted_after is not None:
        sums_after = np.asarray(adjusted_after, dtype=float)

    def fraction(s_before: np.ndarray, s_after: np.ndarray, n: np.ndarray) -> np.ndarray:
        m_before, m_after = s_before / n, s_after / n
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(m_before > 1.0, (m_before - m_after) / (m_before - 1.0), np.nan)

    point = float(
        fraction(
            np.array([sums_before.sum()]), np.array([sums_after.sum()]), np.array([counts.sum()])
        )[0]
    )
    if not np.isfinite(point):
        return None, None
    picks = _resamples(sums_before.size, samples, seed)
    resampled = fraction(
        sums_before[picks].sum(axis=1), sums_after[picks].sum(axis=1), counts[picks].sum(axis=1)
    )
    low, high = np.nanpercentile(resampled, [2.5, 97.5])
    return point, (float(low), float(high))


@dataclass(frozen=True)
class VerdictSettings:
    """How the verdict is reached (module docstring); from the families' config sections."""

    #: the held-out misfit counts as within the noise up to (1 + tolerance) noise SDs RMS
    noise_tolerance: float = 0.1
    #: level of the held-out misfit test (0.05: with 10-30 series the test's power is modest, and a
    #: model error is better flagged as partial than hidden behind "named")
    alpha: float = 0.05
    #: smallest share of the baseline's excess misfit a candidate must explain to be named
    #: (named or partial)
    min_explained_fraction: float = 0.5

    @property
    def structured_rms_within_noise(self) -> float:
        """The largest structured RMS (noise SDs) that the tolerance counts as noise:
        sqrt((1 + tolerance)^2 - 1), the excess of an RMS of 1 + tolerance over white noise."""
        return float(np.sqrt((1.0 + self.noise_tolerance) ** 2 - 1.0))

    @classmethod
    def from_config(
        cls, section: Mapping[str, Any], key: str, source: str | None = None
    ) -> VerdictSettings:
        """From a family's config section ``key`` (``noise_tolerance``, ``misfit_alpha``,
        ``min_explained_fraction``; the schema gives the defaults and ranges)."""
        values = {
            "noise_tolerance": float(section["noise_tolerance"]),
            "alpha": float(section["misfit_alpha"]),
            "min_explained_fraction": float(section["min_explained_fraction"]),
        }
        if (
            not 0 < values["alpha"] < 1
            or values["noise_tolerance"] < 0
            or not 0 < values["min_explained_fraction"] <= 1
        ):
            raise InputError(
                source,
                key,
                "noise_tolerance >= 0, 0 < misfit_alpha < 1 and 0 < "
                f"min_explained_fraction <= 1 expected, got {values}",
            )
        return cls(**values)


def decide(
    baseline: MisfitTest,
    chosen: str | None,
    fraction: float | None,
    after: MisfitTest | None,
    settings: VerdictSettings,
) -> str:
    """The verdict from the baseline's held-out misfit test, the chosen candidate (one that passes
    the family's gates, or None), the share of the excess misfit it explains and its own held-out
    misfit test."""
    if baseline.within_noise:
        return "none"
    if chosen is None or fraction is None or fraction < settings.min_explained_fraction:
        return "unexplained"
    return "named" if after is not None and after.within_noise else "partial"
