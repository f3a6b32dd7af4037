"""Bounded nonlinear least squares with batched finite-difference Jacobians, standard errors,
correlations and identifiability flags.

The model is a function ``residuals(X)`` of a *batch* of parameter vectors ``X`` (shape (P, p))
returning weighted residuals (shape (P, m)); a forward-difference Jacobian is then one batched
call (p + 1 parameter sets), which is what makes the twitch calibration fast.

Uncertainty (linearised, Gauss-Newton): with r = (model - data)/sd, s^2 = |r|^2/(m - p) and the
Jacobian J at the optimum, cov = s^2 (J^T J)^-1 (pseudo-inverse on the column-scaled J); a
parameter is flagged not identifiable if its relative standard error exceeds ``max_relative_se``,
if its correlation with another parameter exceeds ``max_abs_correlation`` in magnitude, or if it
sits on a bound (the linearisation does not hold there).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

#: whitened residual (noise SDs) of every sample at a trial point whose simulation fails (no
#: convergence, no periodic beat): the trust region rejects it, so a fit steps back instead of
#: stopping; every fit of the calibration and discrepancy stages uses this one value
FAILED_RESIDUAL_SDS = 1.0e3
BatchResiduals = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class FitResult:
    names: tuple[str, ...]
    value: np.ndarray
    standard_error: np.ndarray
    correlation: np.ndarray
    identifiable: np.ndarray
    reasons: tuple[str, ...]
    at_bound: np.ndarray
    residual_sd: float
    cost: float
    evaluations: int
    singular_values: np.ndarray
    #: whether the optimiser met its tolerances before its iteration cap
    converged: bool = True

    def ending(self) -> dict:
        """How the fit ended, for the JSON and the log (:func:`fit_ending`)."""
        return fit_ending(
            self.converged,
            self.evaluations,
            "jacobians",
            [n for n, b in zip(self.names, self.at_bound) if b],
        )

    def as_dict(self) -> dict:
        return {
            name: {
                "value": float(v),
                "standard_error": float(se),
                "identifiable": bool(ok),
                "note": why,
            }
            for name, v, se, ok, why in zip(
                self.names, self.value, self.standard_error, self.identifiable, self.reasons
            )
        }


def fit_ending(converged: bool, count: int, unit: str, at_bounds: Sequence[str]) -> dict:
    """How a bounded least-squares fit ended, for a JSON and a log: converged or stopped at its cap
    of ``count`` ``unit`` (evaluations, Jacobians), and the parameters on a bound, with a sentence."""
    words = "converged" if converged else f"stopped at its cap of {count} {unit} before converging"
    if at_bounds:
        words += f", with {', '.join(at_bounds)} on a bound"
    return {"converged": converged, unit: count, "at_bounds": list(at_bounds), "in_words": words}


def _steps(x: np.ndarray, lower: np.ndarray, upper: np.ndarray, relative: float) -> np.ndarray:
    width = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
    step = relative * np.where(np.abs(x) > 0, np.abs(x), 1e-3 * width)
    return np.where(x + step > upper, -step, step)


def batched_jacobian(
    residuals: BatchResiduals, x: np.ndarray, lower, upper, relative: float = 1e-6
):
    """Residual at ``x`` and its forward-difference Jacobian, from one batched call."""
    step = _steps(x, np.asarray(lower, float), np.asarray(upper, float), relative)
    X = np.repeat(x[None, :], x.size + 1, axis=0)
    X[1:] += np.diag(step)
    R = residuals(X)
    return R[0], ((R[1:] - R[0]) / step[:, None]).T


def fit(
    residuals: BatchResiduals,
    names: Sequence[str],
    x0: Sequence[float] | np.ndarray,
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    max_relative_se: float = 0.5,
    max_abs_correlation: float = 0.99,
    max_iterations: int = 30,
    relative_step: float = 1e-6,
) -> FitResult:
    """Minimise |residuals(x)|^2 within bounds (scipy trust-region reflective), then the uncertainty."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    x0 = np.clip(
        np.asarray(x0, float), lower + 1e-12 * np.abs(lower), upper - 1e-12 * np.abs(upper)
    )
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    count = [0]

    def both(x):
        key = np.asarray(x, float).tobytes()
        if key not in cache:
            cache.clear()
            count[0] += 1
            cache[key] = batched_jacobian(
                residuals, np.asarray(x, float), lower, upper, relative_step
            )
        return cache[key]

    solution = least_squares(
        lambda x: both(x)[0],
        x0,
        jac=lambda x: both(x)[1],
        bounds=(lower, upper),
        x_scale=np.where(
            np.abs(x0) > 0, np.abs(x0), 1.0
        ),  # parameter magnitudes ('jac' stalls on these twitches)
        method="trf",
        max_nfev=max_iterations,
        xtol=1e-10,
        ftol=1e-10,
        gtol=1e-10,
    )
    r, J = both(solution.x)
    return dataclasses.replace(
        uncertainty(
            tuple(names),
            solution.x,
            r,
            J,
            lower,
            upper,
            max_relative_se,
            max_abs_correlation,
            count[0],
        ),
        converged=bool(solution.status > 0),
    )


def uncertainty(
    names, x, r, J, lower, upper, max_relative_se=0.5, max_abs_correlation=0.99, evaluations=0
) -> FitResult:
    """Standard errors, correlations and identifiability flags at ``x`` (see module docstring)."""
    m, p = J.shape
    scale = np.where(np.abs(x) > 0, np.abs(x), 1.0)
    Js = J * scale
    U, s, Vt = np.linalg.svd(Js, full_matrices=False)
    tiny = s > s[0] * 1e-12
    inv = (Vt[tiny].T / s[tiny] ** 2) @ Vt[tiny]
    residual_sd = float(np.sqrt(r @ r / max(m - p, 1)))
    cov = residual_sd**2 * inv * np.outer(scale, scale)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if not np.all(tiny):
        se = np.where(np.abs(Vt[~tiny]).max(axis=0) > 1e-6, np.inf, se)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    np.fill_diagonal(corr, 1.0)
    width = np.asarray(upper, float) - np.asarray(lower, float)
    tolerance = np.where(np.isfinite(width), 1e-6 * width, 1e-6 * scale)
    at_bound = (np.abs(x - lower) <= tolerance) | (np.abs(upper - x) <= tolerance)
    identifiable, reasons = [], []
    for k, name in enumerate(names):
        why = []
        if not np.isfinite(se[k]) or se[k] > max_relative_se * abs(x[k]):
            why.append(
                f"relative standard error {se[k] / abs(x[k]) if x[k] else np.inf:.2g} > {max_relative_se:g}"
            )
        others = [
            j
            for j in range(p)
            if j != k and np.isfinite(corr[k, j]) and abs(corr[k, j]) > max_abs_correlation
        ]
        if others:
            why.append(
                "correlation with " + ", ".join(f"{names[j]} ({corr[k, j]:+.3f})" for j in others)
            )
        if at_bound[k]:
            why.append("at a bound")
        identifiable.append(not why)
        reasons.append("; ".join(why))
    return FitResult(
        names=tuple(names),
        value=np.asarray(x, float),
        standard_error=se,
        correlation=corr,
        identifiable=np.array(identifiable),
        reasons=tuple(reasons),
        at_bound=at_bound,
        residual_sd=residual_sd,
        cost=float(0.5 * r @ r),
        evaluations=evaluations,
        singular_values=s,
    )
