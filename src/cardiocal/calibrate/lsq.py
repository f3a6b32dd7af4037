"""The project's one bounded nonlinear least-squares engine: the calibrations
(:mod:`cardiocal.calibrate.fiber`, :mod:`cardiocal.calibrate.cavity`) and the discrepancy stage
(:func:`cardiocal.discrepancy.selection.fit`) all fit through :func:`minimise`.

The model is a function ``residuals(X)`` of a *batch* of parameter vectors ``X`` (shape (P, p))
returning whitened residuals (shape (P, m)); a forward-difference Jacobian is then one batched
call of p + 1 parameter sets (:func:`batched_jacobian`), which is what makes the twitch and beat
fits fast. Each parameter has a typical magnitude: the optimiser works on x / typical, so that
scipy's step tolerance is relative to every parameter whatever its units, and each difference
step is ``relative_step`` max(|x|, typical), into the feasible side of the upper bound.

Uncertainty (linearised, Gauss-Newton): with r = (model - data)/sd, s^2 = |r|^2/(m - p) and the
Jacobian J at the optimum, cov = s^2 (J^T J)^+, the pseudo-inverse taken on the correlation form
of J^T J (:func:`scaled_pinv`); a parameter is flagged not identifiable if its relative standard
error exceeds ``max_relative_se``, if its correlation with another parameter exceeds
``max_abs_correlation`` in magnitude, or if it sits on a bound (the linearisation does not hold
there).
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
            [n for n, b in zip(self.names, self.at_bound, strict=True) if b],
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
                self.names,
                self.value,
                self.standard_error,
                self.identifiable,
                self.reasons,
                strict=True,
            )
        }


def fit_ending(converged: bool, count: int, unit: str, at_bounds: Sequence[str]) -> dict:
    """How a bounded least-squares fit ended, for a JSON and a log: converged or stopped at its cap
    of ``count`` ``unit`` (evaluations, Jacobians), and the parameters on a bound,
    with a sentence."""
    words = "converged" if converged else f"stopped at its cap of {count} {unit} before converging"
    if at_bounds:
        words += f", with {', '.join(at_bounds)} on a bound"
    return {"converged": converged, unit: count, "at_bounds": list(at_bounds), "in_words": words}


def difference_steps(
    x: np.ndarray, upper: np.ndarray, typical: np.ndarray, relative: float
) -> np.ndarray:
    """Forward-difference steps ``relative`` max(|x|, typical), negative where x + step would pass
    the upper bound (the Jacobian at an optimum on a bound stays on the feasible side)."""
    step = relative * np.maximum(np.abs(x), typical)
    return np.where(x + step > upper, -step, step)


def batched_jacobian(
    residuals: BatchResiduals,
    x: np.ndarray,
    upper: np.ndarray,
    typical: np.ndarray,
    relative: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """Residual at ``x`` and its forward-difference Jacobian (:func:`difference_steps`), from one
    batched call."""
    x = np.asarray(x, float)
    step = difference_steps(x, np.asarray(upper, float), np.asarray(typical, float), relative)
    R = residuals(np.vstack([x, x + np.diag(step)]))
    return R[0], ((R[1:] - R[0]) / step[:, None]).T


def typical_magnitudes(x0: np.ndarray) -> np.ndarray:
    """The typical magnitude of each parameter from its start: |x0|, or 1 where x0 is 0."""
    x0 = np.asarray(x0, float)
    return np.where(np.abs(x0) > 0, np.abs(x0), 1.0)


@dataclass(frozen=True)
class Minimum:
    """Where :func:`minimise` ended: the parameters, the residual and Jacobian there, the
    optimiser's evaluations (each a batched call with its Jacobian; at most the cap), whether scipy
    met its tolerances, and the parameters on a bound."""

    x: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    evaluations: int
    converged: bool
    on_bound: np.ndarray


def minimise(
    residuals: BatchResiduals,
    x0: Sequence[float] | np.ndarray,
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    typical: Sequence[float] | np.ndarray,
    max_evaluations: int,
    tolerance: float = 1e-10,
    relative_step: float = 1e-6,
    start_margin: float = 1e-12,
    jacobian_scale: bool = False,
) -> Minimum:
    """Minimise |residuals(x)|^2 within [lower, upper] by scipy's trust-region reflective method on
    z = x / typical (module docstring), with the Jacobian of every trial point from the same
    batched call as its residual.

    The start is moved ``start_margin`` typical (at most a quarter of the range) inside its bounds:
    the method scales its steps by the distance to a bound, so a start on one never moves.
    ``jacobian_scale``: scale the trust region by the Jacobian's column norms (scipy's
    ``x_scale="jac"``) instead of by the typical magnitudes.
    """
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    typical = np.asarray(typical, float)
    margin = np.minimum(start_margin * typical, 0.25 * (upper - lower))
    start = np.clip(np.asarray(x0, float), lower + margin, upper - margin)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def at(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = np.asarray(z, float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = batched_jacobian(
                residuals, np.asarray(z, float) * typical, upper, typical, relative_step
            )
        return cache[key]

    solution = least_squares(
        lambda z: at(z)[0],
        start / typical,
        jac=lambda z: at(z)[1] * typical,
        bounds=(lower / typical, upper / typical),
        x_scale="jac" if jacobian_scale else 1.0,
        method="trf",
        max_nfev=max_evaluations,
        xtol=tolerance,
        ftol=tolerance,
        gtol=tolerance,
    )
    r, J = at(solution.x)
    return Minimum(
        solution.x * typical,
        r,
        J,
        int(solution.nfev),
        bool(solution.status > 0),
        np.asarray(solution.active_mask) != 0,
    )


def scaled_pinv(information: np.ndarray) -> np.ndarray:
    """The pseudo-inverse of a parameter information matrix A, taken on its correlation form:
    A^+ = D^-1 pinv(D^-1 A D^-1) D^-1 with D = diag(sqrt(A_ii)). Parameters of very different units
    (a compliance of 1e-9 m3/Pa next to a stiffness of 1e4 Pa) spread the diagonal of A over 30
    orders of magnitude, and ``np.linalg.pinv``'s cut of singular values below 1e-15 of the largest
    then drops the small ones as if they were undetermined (zero standard errors); the scaling
    changes nothing for a well-posed A and leaves the cut to measure true collinearity."""
    d = np.sqrt(np.clip(np.diag(information), 0.0, None))
    d = np.where(d > 0, d, 1.0)
    return np.linalg.pinv(information / np.outer(d, d)) / np.outer(d, d)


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
    """A calibration's fit: :func:`minimise` with each parameter's start as its typical magnitude
    and ``max_iterations`` batched evaluations, then :func:`uncertainty` at the optimum."""
    minimum = minimise(
        residuals,
        x0,
        lower,
        upper,
        typical_magnitudes(np.asarray(x0, float)),
        max_iterations,
        relative_step=relative_step,
    )
    return dataclasses.replace(
        uncertainty(
            tuple(names),
            minimum.x,
            minimum.residual,
            minimum.jacobian,
            lower,
            upper,
            max_relative_se,
            max_abs_correlation,
            minimum.evaluations,
        ),
        converged=minimum.converged,
    )


def uncertainty(
    names, x, r, J, lower, upper, max_relative_se=0.5, max_abs_correlation=0.99, evaluations=0
) -> FitResult:
    """Standard errors, correlations and identifiability flags at ``x`` (see module docstring)."""
    m, p = J.shape
    # the correlation form (:func:`scaled_pinv`): columns of unit norm, whatever their units
    norms = np.linalg.norm(J, axis=0)
    scale = 1.0 / np.where(norms > 0, norms, 1.0)
    U, s, Vt = np.linalg.svd(J * scale, full_matrices=False)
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
    tolerance = np.where(np.isfinite(width), 1e-6 * width, 1e-6 * typical_magnitudes(x))
    at_bound = (np.abs(x - lower) <= tolerance) | (np.abs(upper - x) <= tolerance)
    identifiable, reasons = [], []
    for k in range(len(names)):
        why = []
        if not np.isfinite(se[k]) or se[k] > max_relative_se * abs(x[k]):
            why.append(
                "relative standard error "
                f"{se[k] / abs(x[k]) if x[k] else np.inf:.2g} > {max_relative_se:g}"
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
