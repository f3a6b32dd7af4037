"""Naming the cause: fit nested extensions, test them, choose by held-out prediction,
measure the gain.

One method for every model family. A family implements :class:`DiscrepancyProblem`: its baseline
parameters, its candidate extensions, its measured conditions (cases, twitches) with the folds
used for held-out prediction, and the residuals of a simulation. Everything here works on the
whitened residuals f = (model - data) / sigma, so chi^2 = sum f^2.

Steps (:func:`analyse`):
1. Fit the baseline on all conditions (bounded least squares, ``scipy.optimize.least_squares``);
   parameter covariance C = (J^T J)^{-1} max(1, chi^2/nu).
2. Score every candidate at the baseline fit with the Lagrange-multiplier (score) test
   LM = f^T J_e (J_e^T M J_e)^{-1} J_e^T f,  M = I - J_b (J_b^T J_b)^{-1} J_b^T  (Rao 1948),
   which needs only the sensitivity J_e of the residuals to the extension's parameters at zero:
   one extra simulation per parameter. LM estimates the chi^2 the extension can remove.
3. Fit the ``fit_top`` best-scoring candidates; likelihood-ratio test
   D = chi^2_base - chi^2_ext ~ chi^2(q) (halved tail for a parameter on its bound: Self & Liang
   1987), Bonferroni-corrected over the candidates fitted; AIC and BIC. With misspecified data
   every candidate passes the LRT, so it is a gate, never the evidence that names a cause.
4. Held-out prediction: for every fold, fit on the training conditions and predict the others;
   each candidate's share of the baseline's excess held-out misfit that it removes
   (:func:`cardiocal.discrepancy.verdict.explained_fraction`).
5. A candidate is eligible if its LRT is significant and it lowers the held-out RMS beyond the
   fitted parameters' error (:func:`heldout_gain`) by at least ``Settings.min_gain_percent``; the
   eligible one with the lowest such RMS is chosen.
6. The verdict (:mod:`cardiocal.discrepancy.verdict`): ``none`` if the baseline's held-out misfit is
   within the noise; else ``unexplained`` if no candidate is eligible or the chosen one explains
   less than ``VerdictSettings.min_explained_fraction`` of the excess misfit; else ``named`` if
   its own held-out misfit is within the noise, ``partial`` if not.
7. Gain: held-out RMS beyond the parameters' error before and after (the raw held-out RMSE's gain
   is reported beside it), with a 95 % bootstrap interval from resampling whole residual series
   (which keeps their autocorrelation), or whole witnesses when the family names them; the
   extension's parameters with 95 % intervals (:func:`witness_covariance`: the model error shared
   within a witness, a marker or a twitch); the shift of the baseline parameters once the
   cause is modelled.
8. Discovery, for ``unexplained`` and ``partial`` when the family gives a library of terms
   (:mod:`cardiocal.discrepancy.discovery`): a hypothesis for the missing term, not a cause.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, cast

import numpy as np
from scipy import stats

from cardiocal.calibrate.lsq import batched_jacobian, fit_ending, minimise, scaled_pinv
from cardiocal.discrepancy.candidates import Candidate, Parameter
from cardiocal.discrepancy.discovery import Discovery, DiscoverySettings, Library, discover
from cardiocal.discrepancy.residuals import ResidualDiagnostics, diagnose
from cardiocal.discrepancy.verdict import (
    MisfitTest,
    VerdictSettings,
    decide,
    explained_fraction,
    misfit_test,
)
from cardiocal.units import unit_suffix

log = logging.getLogger("cardiocal")


class DiscrepancyProblem(Protocol):
    """What a model family provides to :func:`analyse`."""

    base_parameters: tuple[Parameter, ...]

    @property
    def candidates(self) -> Mapping[str, Candidate]: ...

    conditions: tuple[str, ...]

    @property
    def folds(
        self,
    ) -> tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]: ...  # (train, test) condition names

    noise_sd: dict[str, float]  # series name -> measurement noise SD (data units)
    #: parameters fitted inside ``residuals`` that are not reported (e.g. one offset a series);
    #: they count against the degrees of freedom of the residual diagnostics
    nuisance_parameters: int

    @property
    def witness_kind(self) -> str:
        """What the witnesses are, in words ("markers", "twitches")."""

    def witness(self, series: str) -> str | None:
        """The independent witness a residual series belongs to (a marker, a twitch): series of
        one witness share its model error, witnesses are taken as independent
        (:func:`witness_covariance`); None: the family names no witnesses."""

    def residuals(
        self,
        base: np.ndarray,
        candidate: Candidate | None,
        extension: np.ndarray,
        conditions: tuple[str, ...],
    ) -> dict[str, np.ndarray]:
        """(model - data) in data units, one array per named series, for the given conditions."""

    def residuals_batch(
        self,
        rows: list[tuple[np.ndarray, np.ndarray]],
        candidate: Candidate | None,
        conditions: tuple[str, ...],
    ) -> list[dict[str, np.ndarray]]:
        """The residuals of many (base, extension) rows at once: a family with a vectorised
        simulation makes every fit's Jacobian and the score test's sensitivities one call."""


class ProblemDefaults:
    """The parts of :class:`DiscrepancyProblem` a family may leave out: residuals of many rows
    computed one row at a time, no nuisance parameters, no witnesses."""

    nuisance_parameters: int = 0

    @property
    def witness_kind(self) -> str:
        return "witnesses"

    def witness(self, series: str) -> str | None:
        return None

    def residuals_batch(self, rows, candidate, conditions):
        residuals = self.residuals  # type: ignore[attr-defined]
        return [residuals(base, candidate, extension, conditions) for base, extension in rows]


@dataclass(frozen=True)
class Settings:
    significance: float = 0.01
    fit_top: int = 3
    bootstrap_samples: int = 2000
    seed: int = 0
    max_nfev: int = 200
    #: ftol = xtol = gtol of ``scipy.optimize.least_squares`` (its default 1e-8)
    tolerance: float = 1e-8
    #: smallest held-out gain (percent) for a cause to be named: a practical-significance floor
    #: against effects the LRT finds significant but that predict no better (e.g. absorbing the
    #: solver's discretisation error); 0 keeps only the requirement that the held-out RMSE falls
    min_gain_percent: float = 0.0
    #: parameter scaling of the trust region: "typical" (each parameter's typical magnitude) or
    #: "jac" (the inverse column norms of the Jacobian, scipy's choice for badly scaled problems:
    #: with "typical" a strongly nonlinear extension can shrink the region until xtol stops the fit)
    x_scale: str = "typical"
    #: relative forward-difference step of the fits' Jacobians: parameter x moves by
    #: difference_step max(|x|, typical). A step must stay below the scale on which the residuals
    #: stop being smooth (a fixed-step simulation with located events has kinks where an event
    #: crosses a grid time) and below the distance to the minimum along a stiff parameter.
    difference_step: float = 1e-3
    #: extra starts of each extension's fit, at k/(n+1) (k = 1..n) of the way from 0 to the bound on
    #: the side the score points to (for extensions whose misfit has local minima); the
    #: lowest chi^2 wins
    extra_starts: int = 0
    #: halvings of the one-step start of an extension's fit towards 0 while its chi^2 exceeds the
    #: baseline's (:func:`backtracked_start`); 0 starts from the one-step estimate as it is
    start_backtracking: int = 0
    #: how the fitted parameters' error is taken out of the held-out sums (:func:`held_out`):
    #: "refit" (exact: the chi^2 the fold's test conditions add to the fit of every condition) or
    #: "linearised" (the prediction interval of the fold's own fit, :func:`parameter_adjusted_sums`)
    parameter_error: str = "refit"
    verdict: VerdictSettings = VerdictSettings()
    discovery: DiscoverySettings = DiscoverySettings()

    def __post_init__(self) -> None:
        if self.parameter_error not in ("refit", "linearised"):
            raise ValueError(
                f"parameter_error must be 'refit' or 'linearised', got {self.parameter_error!r}"
            )


def witness_covariance(
    jacobian: np.ndarray,
    whitened: np.ndarray,
    rows: Sequence[tuple[str, int]],
    witness_of: Callable[[str], str],
) -> tuple[np.ndarray, int]:
    """Cluster-robust (sandwich) covariance of a least-squares fit whose model error is shared
    within a witness and independent between witnesses, and the number of witnesses G.

    With J and f the whitened Jacobian and residual at the optimum, A = J^T J and s_g = J_g^T f_g
    the score of witness g's rows (``rows``: each series' name and row count, in J's order),

        C = G / (G - 1) A^-1 (sum_g s_g s_g^T) A^-1

    (White 1980; Liang & Zeger 1986; CR1 of Cameron & Miller 2015, J. Human Resources 50:317).
    It needs no model for the error's form: a misfit that pulls different witnesses' parameters
    apart (each marker's or twitch's own model error) widens C, white noise alone gives the
    ordinary A^-1 back on average. Its small-sample reference is Student's t with G - 1 degrees of
    freedom (:meth:`Fit.ci95`)."""
    scores: dict[str, np.ndarray] = {}
    start = 0
    for name, size in rows:
        block = slice(start, start + size)
        scores[witness_of(name)] = (
            scores.get(witness_of(name), 0.0) + jacobian[block].T @ whitened[block]
        )
        start += size
    count = len(scores)
    inverse = scaled_pinv(jacobian.T @ jacobian)
    meat = sum(np.outer(score, score) for score in scores.values()) * count / max(count - 1, 1)
    return inverse @ meat @ inverse, count


@dataclass
class Fit:
    candidate: Candidate | None
    values: np.ndarray  # base parameters followed by extension parameters
    covariance: np.ndarray
    #: J^T J of the whitened residuals at the optimum: the information the fitted conditions carry
    information: np.ndarray
    chi2: float
    n_points: int
    series: dict[str, np.ndarray]  # unwhitened residuals per series
    names: tuple[str, ...]
    units: tuple[str, ...]
    #: residual evaluations of the optimiser, and whether it met its tolerances before ``max_nfev``
    evaluations: int = 0
    converged: bool = True
    #: the parameters the optimum sits on a bound of (the standard errors there are
    #: not a Gaussian's)
    at_bounds: tuple[str, ...] = ()
    #: :func:`witness_covariance`, its number of witnesses and what they are (None: the family
    #: names no witnesses)
    witness_covariance: np.ndarray | None = None
    witnesses: int = 0
    witness_kind: str = "witnesses"
    #: the parameters' bounds (lower, upper), for the intervals
    bounds: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def n_parameters(self) -> int:
        return self.values.size

    def status(self) -> dict:
        """How the fit ended, for the JSON (:func:`cardiocal.calibrate.lsq.fit_ending`)."""
        return fit_ending(self.converged, self.evaluations, "evaluations", self.at_bounds)

    @property
    def standard_errors(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.covariance), 0, None))

    def correlations(self) -> np.ndarray:
        se = self.standard_errors
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.outer(se, se) > 0, self.covariance / np.outer(se, se), 0.0)

    def aic(self) -> float:
        return self.chi2 + 2 * self.n_parameters

    def bic(self) -> float:
        return self.chi2 + self.n_parameters * np.log(self.n_points)

    @property
    def model_error_standard_errors(self) -> np.ndarray | None:
        """Standard errors with the model error shared within a witness
        (:func:`witness_covariance`), never below the noise-only ones: the sandwich's middle term
        has rank at most G, so with fewer witnesses than parameters (the fibre's twelve twitches and
        fifteen parameters) it vanishes along some directions, where the noise still bounds what the
        data can tell."""
        if self.witness_covariance is None:
            return None
        return np.maximum(
            np.sqrt(np.clip(np.diag(self.witness_covariance), 0, None)), self.standard_errors
        )

    def ci95(self) -> np.ndarray:
        """(n, 2) 95 % intervals: value +- t_(G-1, 0.975) times the witness standard error with G
        witnesses (the noise-only error times 1.96 when the family names none), clipped to the
        bounds (:data:`UNCERTAINTY_METHODS`)."""
        if self.witness_covariance is not None and self.witnesses >= 3:
            half = stats.t.ppf(0.975, self.witnesses - 1) * self.model_error_standard_errors
        else:
            half = stats.norm.ppf(0.975) * self.standard_errors
        low, high = self.values - half, self.values + half
        if self.bounds is not None:
            low, high = np.maximum(low, self.bounds[0]), np.minimum(high, self.bounds[1])
        return np.stack([low, high], axis=-1)

    @property
    def _method(self) -> str:
        return "witness" if self.witness_covariance is not None and self.witnesses >= 3 else "noise"

    @property
    def uncertainty_method(self) -> str:
        """What produced the intervals, in full (the JSON's ``uncertainty_method``)."""
        return UNCERTAINTY_METHODS[self._method].format(
            g=self.witnesses, kind=self.witness_kind, dof=self.witnesses - 1
        )

    @property
    def uncertainty_label(self) -> str:
        """The same in a few words, for a sentence."""
        return UNCERTAINTY_LABELS[self._method].format(
            g=self.witnesses, kind=self.witness_kind, dof=self.witnesses - 1
        )

    def parameter_table(self) -> list[dict]:
        robust = self.model_error_standard_errors
        rows = []
        for k, (n, v, s, u, ci) in enumerate(
            zip(self.names, self.values, self.standard_errors, self.units, self.ci95(), strict=True)
        ):
            row = {
                "name": n,
                "value": float(v),
                "standard_error": float(s),
                "units": u,
                "ci95": [float(ci[0]), float(ci[1])],
            }
            if robust is not None:
                row["model_error_standard_error"] = float(robust[k])
            rows.append(row)
        return rows


#: what produced a fit's intervals (``uncertainty_method`` in the JSON; {g} witnesses of {kind})
UNCERTAINTY_METHODS = {
    "witness": (
        "cluster-robust over {g} {kind} as independent witnesses of model error "
        "(shared by every series of one of them; selection.witness_covariance); 95 % "
        "intervals from Student's t with {dof} degrees of freedom, clipped to the bounds"
    ),
    "noise": "noise only (white measurement noise, covariance (J^T J)^-1 max(1, "
    "reduced chi^2)); 95 % intervals +- 1.96 SE, clipped to the bounds",
}
UNCERTAINTY_LABELS = {
    "witness": "model error from the spread over {g} {kind}, t with {dof} degrees of freedom",
    "noise": "noise only",
}


def _parameters(problem: DiscrepancyProblem, candidate: Candidate | None) -> tuple[Parameter, ...]:
    return tuple(problem.base_parameters) + (candidate.parameters if candidate else ())


def _whiten(problem: DiscrepancyProblem, series: dict[str, np.ndarray]) -> np.ndarray:
    return np.concatenate([np.ravel(r) / problem.noise_sd[name] for name, r in series.items()])


def _split(problem: DiscrepancyProblem, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n_base = len(problem.base_parameters)
    return values[:n_base], values[n_base:]


def fit(
    problem: DiscrepancyProblem,
    candidate: Candidate | None,
    conditions: tuple[str, ...],
    settings: Settings = Settings(),
    start: np.ndarray | None = None,
) -> Fit:
    """Bounded least-squares fit of the baseline (``candidate=None``) or of one extension."""
    parameters = _parameters(problem, candidate)
    names = tuple(p.name for p in parameters)
    units = tuple(p.units for p in parameters)
    lower = np.array([p.lower for p in parameters], dtype=float)
    upper = np.array([p.upper for p in parameters], dtype=float)
    typical = np.array([p.typical for p in parameters], dtype=float)
    x0 = (
        np.array([p.initial for p in parameters], dtype=float)
        if start is None
        else np.asarray(start, dtype=float)
    )
    ending: dict[str, Any]
    if parameters:
        # the one engine (cardiocal.calibrate.lsq.minimise): on x / typical, every trial point's
        # Jacobian from one batched call, steps difference_step max(|x|, typical) to
        # the feasible side
        model = _WhitenedRows(problem, candidate, conditions)
        minimum = minimise(
            model,
            x0,
            lower,
            upper,
            typical,
            settings.max_nfev,
            settings.tolerance,
            settings.difference_step,
            start_margin=1e-2,
            jacobian_scale=settings.x_scale == "jac",
        )
        values, jacobian = minimum.x, minimum.jacobian
        ending = {
            "evaluations": minimum.evaluations,
            "converged": minimum.converged,
            "at_bounds": tuple(n for n, on in zip(names, minimum.on_bound, strict=True) if on),
        }
        series = model.first_series  # at minimum.x: the engine's last batch
    else:
        values, jacobian, ending = x0, np.zeros((0, 0)), {}
        base, extension = _split(problem, values)
        series = problem.residuals(base, candidate, extension, conditions)
    f = _whiten(problem, series)
    chi2 = float(f @ f)
    n_points = f.size
    if parameters:
        reduced = chi2 / max(n_points - values.size, 1)
        information = jacobian.T @ jacobian
    else:
        reduced, information = 1.0, np.zeros((0, 0))
    if parameters and all(problem.witness(name) is not None for name in series):
        rows = [(name, np.size(r)) for name, r in series.items()]
        ending["witness_covariance"], ending["witnesses"] = witness_covariance(
            jacobian, f, rows, cast(Callable[[str], str], problem.witness)
        )
        ending["witness_kind"] = problem.witness_kind
    covariance = scaled_pinv(information) * max(1.0, reduced) if parameters else information
    if parameters:
        # a parameter the residuals do not depend on at the optimum (a pericardial restraint whose
        # free volume the loop never reaches) is not determined: its variance is that of its whole
        # range, not the pseudo-inverse's 0, so its interval spans the bounds
        inert = np.flatnonzero(np.diag(information) == 0.0)
        covariance[inert, :] = covariance[:, inert] = 0.0
        covariance[inert, inert] = (upper[inert] - lower[inert]) ** 2
    return Fit(
        candidate,
        values,
        covariance,
        information,
        chi2,
        n_points,
        series,
        names,
        units,
        bounds=(lower, upper),
        **ending,
    )


class _WhitenedRows:
    """The whitened residuals of a batch of parameter vectors (P, p) as (P, m), the engine's model
    (:mod:`cardiocal.calibrate.lsq`), keeping the series of the last batch's first row: the
    engine's last batch is at the point it returns, so a fit's series at its optimum (and a
    fold's prediction at its fit) need no simulation of their own."""

    def __init__(
        self, problem: DiscrepancyProblem, candidate: Candidate | None, conditions: tuple[str, ...]
    ):
        self.problem, self.candidate, self.conditions = problem, candidate, conditions
        self.first_series: dict[str, np.ndarray] = {}

    def __call__(self, points: np.ndarray) -> np.ndarray:
        evaluated = self.problem.residuals_batch(
            [_split(self.problem, point) for point in points], self.candidate, self.conditions
        )
        self.first_series = evaluated[0]
        return np.array([_whiten(self.problem, series) for series in evaluated])


def score_test(
    problem: DiscrepancyProblem, baseline: Fit, candidate: Candidate, conditions: tuple[str, ...]
) -> tuple[float, float, np.ndarray]:
    """Score (Lagrange-multiplier) statistic of ``candidate`` at the baseline fit, its p-value, and
    the one-step (Gauss-Newton) estimate of the extension's parameters, -I^{-1} g, which starts
    the extension's fit.

    The sensitivities are one-sided finite differences into the feasible side of each parameter.
    """
    f = _whiten(problem, baseline.series)
    base, _ = _split(problem, baseline.values)
    rows, steps = [], []
    for index, parameter in enumerate(candidate.parameters):
        step = 1e-2 * parameter.typical * (1.0 if parameter.upper > 0 else -1.0)
        extension = np.zeros(candidate.size)
        extension[index] = step
        rows.append((base, extension))
        steps.append(step)
    # the base sensitivities at zero extension (= the baseline, the candidates are nested)
    for index, parameter in enumerate(problem.base_parameters):
        shifted, actual = _base_step(base, index, parameter)
        rows.append((shifted, np.zeros(candidate.size)))
        steps.append(actual)
    columns = [
        (_whiten(problem, series) - f) / step
        for series, step in zip(
            problem.residuals_batch(rows, candidate, conditions), steps, strict=True
        )
    ]
    j_extension = np.stack(columns[: candidate.size], axis=1)
    if len(problem.base_parameters):
        j_base = np.stack(columns[candidate.size :], axis=1)
        norms = np.linalg.norm(j_base, axis=0)
        unit = j_base / np.where(norms > 0, norms, 1.0)  # columns of one size, as in scaled_pinv
        projection = j_extension - unit @ np.linalg.lstsq(unit, j_extension, rcond=None)[0]
    else:
        projection = j_extension
    gradient = projection.T @ f
    information = projection.T @ projection
    statistic = float(gradient @ np.linalg.pinv(information) @ gradient)
    # one-sided parameters: a score pointing out of the feasible set explains nothing
    one_sided = [p.lower == 0.0 or p.upper == 0.0 for p in candidate.parameters]
    if candidate.size == 1 and one_sided[0]:
        descent = -gradient[0] / max(information[0, 0], 1e-300)
        feasible = descent > 0 if candidate.parameters[0].lower == 0.0 else descent < 0
        if not feasible:
            statistic = 0.0
    one_step = -np.linalg.pinv(information) @ gradient
    return statistic, float(stats.chi2.sf(statistic, candidate.size)), one_step


def _base_step(base: np.ndarray, index: int, parameter: Parameter) -> tuple[np.ndarray, float]:
    """``base`` with parameter ``index`` moved by 1e-3 typical (backwards at the upper bound)."""
    step = 1e-3 * parameter.typical
    shifted = base.copy()
    shifted[index] = min(base[index] + step, parameter.upper)
    actual = shifted[index] - base[index]
    if actual == 0:
        shifted[index] = base[index] - step
        actual = -step
    return shifted, actual


def backtracked_start(
    problem: DiscrepancyProblem,
    baseline: Fit,
    candidate: Candidate,
    one_step: np.ndarray,
    conditions: tuple[str, ...],
    halvings: int,
) -> np.ndarray:
    """The one-step (Gauss-Newton) estimate of the extension's parameters, clipped to their bounds
    and halved towards 0 until its chi^2 (the base parameters at the baseline fit) is below the
    baseline's, at most ``halvings`` times. The score test's linearisation can send a strongly
    nonlinear extension far beyond its optimum, to where the simulation fails or the misfit is worse
    than none (a linear wall viscosity started at its bound, 200 times its optimum, on a 0D
    development case), and a trust region started there can stop at once."""
    lower = np.array([p.lower for p in candidate.parameters])
    upper = np.array([p.upper for p in candidate.parameters])
    start = np.clip(one_step, lower, upper)
    base, _ = _split(problem, baseline.values)
    for _ in range(halvings):
        f = _whiten(problem, problem.residuals_batch([(base, start)], candidate, conditions)[0])
        if float(f @ f) < baseline.chi2:
            break
        start = 0.5 * start
    return start


def _extra_starts(candidate: Candidate, direction: np.ndarray, count: int) -> list[np.ndarray]:
    """``count`` starts between 0 and the bound each parameter's score direction points to."""
    bounds = np.array(
        [
            p.upper if d >= 0 else p.lower
            for p, d in zip(candidate.parameters, direction, strict=True)
        ]
    )
    return [bounds * k / (count + 1) for k in range(1, count + 1)]


def _lrt_p_value(delta_chi2: float, candidate: Candidate, fit_: Fit) -> float:
    p = float(stats.chi2.sf(max(delta_chi2, 0.0), candidate.size))
    on_bound = any(p_.lower == 0.0 or p_.upper == 0.0 for p_ in candidate.parameters)
    return 0.5 * p if on_bound and candidate.size == 1 else p


@dataclass
class HeldOut:
    """Whitened held-out residual series (residual / noise SD), the fold each came from, and each
    series' sum of squares beyond what its fold's fitted parameters' error explains
    (:func:`refit_adjusted_sums` or :func:`parameter_adjusted_sums`)."""

    series: list[np.ndarray] = field(default_factory=list)
    fold: list[int] = field(default_factory=list)  # index into the problem's folds, per series
    adjusted_sums: list[float] = field(default_factory=list)
    names: list[str] = field(default_factory=list)  # the series' names, per series

    @property
    def rmse(self) -> float:
        """RMSE pooled over every held-out sample, in noise SDs."""
        pooled = np.concatenate(self.series)
        return float(np.sqrt(np.mean(pooled**2)))

    @property
    def adjusted_rms(self) -> float:
        """RMS beyond the fitted parameters' error, sqrt(sum S_s / sum n_s), in noise SDs."""
        return float(np.sqrt(max(sum(self.adjusted_sums), 0.0) / sum(s.size for s in self.series)))

    def of_folds(self, folds: Sequence[int]) -> HeldOut:
        """The series of the folds numbered ``folds`` only (e.g. one family of a pooled set)."""
        wanted = set(folds)
        keep = [i for i, f in enumerate(self.fold) if f in wanted]
        names = [self.names[i] for i in keep] if self.names else []
        return HeldOut(
            [self.series[i] for i in keep],
            [self.fold[i] for i in keep],
            [self.adjusted_sums[i] for i in keep],
            names,
        )


def parameter_adjusted_sums(
    series: Sequence[np.ndarray], sensitivities: Sequence[np.ndarray], information: np.ndarray
) -> list[float]:
    """Each held-out series' sum of squares with the fitted parameters' error taken out, the
    generalised-least-squares form of a regression's prediction interval.

    A right model predicts a fold's held-out residual r = e + J delta: noise e ~ N(0, I) plus the
    parameter error delta ~ N(0, A^-1) of the fit on the training conditions, A = J_train^T J_train
    (whitened), so Cov r = I + J A^-1 J^T and the whitened statistic is, by Woodbury,

        q = r^T (I + J A^-1 J^T)^-1 r = r^T r - g^T (A + J^T J)^-1 g,   g = J^T r,

    chi-square on the fold's samples whatever A: a direction the training conditions leave
    undetermined (A singular) is discounted, any other misfit counts in full. Split over the fold's
    series s as q_s = r_s^T r_s - g_s^T (A + J^T J)^-1 g (exact: the q_s add up to q). Sensitivities
    that are not finite (a simulation that failed) leave the sums unadjusted."""
    sums = [float(r @ r) for r in series]
    if information.size == 0 or not all(np.all(np.isfinite(J)) for J in sensitivities):
        return sums
    g_each = [J.T @ r for J, r in zip(sensitivities, series, strict=True)]
    total = information + sum(J.T @ J for J in sensitivities)
    pulled = scaled_pinv(total) @ sum(g_each)
    return [s - float(g @ pulled) for s, g in zip(sums, g_each, strict=True)]


def refit_adjusted_sums(
    in_sample: Sequence[np.ndarray], predicted: Sequence[np.ndarray], compromise: float
) -> list[float]:
    """Each held-out series' sum of squares with the fitted parameters' error taken out, exactly:
    the chi^2 that the fold's test conditions add to a fit of every condition.

    With theta_T the fit on the fold's training conditions T and theta_A the fit on every condition
    A = T + test, the fold's statistic is

        q = chi^2_A(theta_A) - chi^2_T(theta_T)
          = sum_test |r_s(theta_A)|^2 + [chi^2_T(theta_A) - chi^2_T(theta_T)],

    the test series' residuals at the common fit plus the compromise the training conditions make
    for them. For a model linear in its parameters q equals the prediction-interval form
    r^T (I + J A^-1 J^T)^-1 r of :func:`parameter_adjusted_sums` (the minimum of a ridge-penalised
    least-squares problem equals its generalised-least-squares form); for a nonlinear one it needs
    no linearisation, where a fold's fit moves a parameter its training conditions hardly determine
    by many of its standard errors (a relaxation rate fitted on one preload's afterloaded twitches)
    and the linearised form keeps most of the resulting prediction error as misfit. For a right
    model q is chi-square on the test samples (Dawid's prequential deviance, Laplace approximation);
    since q <= sum_test |r_s(theta_T)|^2, a misfit no parameter can mimic still counts in full.

    ``in_sample`` are the test series at theta_A, ``predicted`` at theta_T (whitened),
    ``compromise`` the bracket; the compromise is split over the series in proportion to what each
    gains from it, |r_s(theta_T)|^2 - |r_s(theta_A)|^2 clipped at 0 (by sample count
    when none gains)."""
    own = np.array([float(r @ r) for r in in_sample])
    gained = np.clip(np.array([float(r @ r) for r in predicted]) - own, 0.0, None)
    weights = gained if gained.sum() > 0 else np.array([r.size for r in in_sample], dtype=float)
    return [float(v) for v in own + max(compromise, 0.0) * weights / weights.sum()]


def held_out(
    problem: DiscrepancyProblem,
    candidate: Candidate | None,
    settings: Settings,
    whole: Fit | None = None,
) -> HeldOut:
    """Fit on each fold's training conditions, predict its test conditions, and take the fitted
    parameters' error out of the predicted series' sums of squares (``settings.parameter_error``:
    :func:`refit_adjusted_sums` from ``whole``, the fit on every condition (fitted here if not
    given), or :func:`parameter_adjusted_sums` with the sensitivities from one batched evaluation).
    The folds' fits start from ``whole``'s optimum (fewer iterations; each converges to its own)."""
    parameters = _parameters(problem, candidate)
    whole = fit(problem, candidate, tuple(problem.conditions), settings) if whole is None else whole
    linearised = settings.parameter_error == "linearised" and bool(parameters)
    upper = np.array([p.upper for p in parameters], dtype=float)
    typical = np.array([p.typical for p in parameters], dtype=float)
    # every series of the fit on all conditions, whitened, and its sum of squares (the refit form)
    whole_whitened = {
        name: np.ravel(r) / problem.noise_sd[name] for name, r in whole.series.items()
    }
    whole_sums = {name: float(w @ w) for name, w in whole_whitened.items()}
    out = HeldOut()
    for index, (train, test) in enumerate(problem.folds):
        trained = fit(problem, candidate, train, settings, whole.values)
        if linearised:
            model = _WhitenedRows(problem, candidate, test)
            _, sensitivity = batched_jacobian(
                model, trained.values, upper, typical, settings.difference_step
            )
            predicted = model.first_series  # row 0 of the batch: the fold's fit
        else:
            base, extension = _split(problem, trained.values)
            predicted = problem.residuals(base, candidate, extension, test)
        whitened = [np.ravel(r) / problem.noise_sd[name] for name, r in predicted.items()]
        out.series += whitened
        out.fold += [index] * len(whitened)
        out.names += list(predicted)
        if linearised:
            rows = np.cumsum([0] + [w.size for w in whitened])
            out.adjusted_sums += parameter_adjusted_sums(
                whitened,
                [sensitivity[a:b] for a, b in zip(rows[:-1], rows[1:], strict=True)],
                trained.information,
            )
        else:
            compromise = sum(whole_sums[name] for name in trained.series) - trained.chi2
            out.adjusted_sums += refit_adjusted_sums(
                [whole_whitened[name] for name in predicted], whitened, compromise
            )
    return out


def _gain_percent(sum_before: float, sum_after: float) -> float:
    """100 (1 - sqrt(S_after / S_before)) of two adjusted sums over the same series (negative sums,
    possible in the linearised form, count as zero)."""
    return 100 * (1 - np.sqrt(max(sum_after, 0.0) / max(sum_before, 0.0)))


def heldout_gain(before: HeldOut, after: HeldOut) -> float:
    """100 (1 - R_after / R_before), R the held-out RMS beyond the fitted parameters' error
    (:attr:`HeldOut.adjusted_rms`): what modelling the extension gains in prediction, not counting
    the error of parameters that the training conditions leave poorly determined (the raw RMSE of a
    cross-preload fold is dominated by it, and can rise when the right extension is added)."""
    return _gain_percent(sum(before.adjusted_sums), sum(after.adjusted_sums))


def bootstrap_gain(
    before: HeldOut,
    after: HeldOut,
    samples: int,
    seed: int,
    witness: Callable[[str], str] | None = None,
) -> tuple[float, float]:
    """95 % interval of :func:`heldout_gain`, resampling whole held-out series, or with ``witness``
    (the family's :meth:`DiscrepancyProblem.witness`) whole witnesses: every held-out series of a
    marker or a twitch together, since they share its model error."""
    rng = np.random.default_rng(seed)
    sum_before = np.array(before.adjusted_sums, dtype=float)
    sum_after = np.array(after.adjusted_sums, dtype=float)
    if witness is not None:
        if before.names != after.names:
            raise ValueError(
                "the held-out series before and after the extension must be the same series"
            )
        groups = sorted({witness(name) for name in before.names})
        member = np.array([groups.index(witness(name)) for name in before.names])
        sum_before = np.bincount(member, weights=sum_before, minlength=len(groups))
        sum_after = np.bincount(member, weights=sum_after, minlength=len(groups))
    gains = np.empty(samples)
    for b in range(samples):
        pick = rng.integers(0, sum_before.size, sum_before.size)
        gains[b] = _gain_percent(sum_before[pick].sum(), sum_after[pick].sum())
    low, high = np.percentile(gains, [2.5, 97.5])
    return float(low), float(high)


@dataclass
class Analysis:
    """The finding: its verdict (:mod:`cardiocal.discrepancy.verdict`), the fits, the ranking, the
    held-out predictions, and for ``named``/``partial`` the extension's gain and explained share."""

    verdict: str
    cause: str  # the candidate's name (named, partial), "unexplained" or "none"
    baseline: Fit
    extended: Fit | None
    diagnostics_before: ResidualDiagnostics
    diagnostics_after: ResidualDiagnostics | None
    ranking: list[dict]
    baseline_heldout: HeldOut
    extended_heldout: HeldOut | None
    gain_percent: float | None
    gain_ci95: tuple[float, float] | None
    baseline_misfit: MisfitTest
    #: the held-out misfit of the adopted model: the extension's (named, partial),
    #: else the baseline's
    remaining_misfit: MisfitTest
    explained_fraction: float | None
    explained_fraction_ci95: tuple[float, float] | None
    discovery: Discovery | None = None

    @property
    def has_extension(self) -> bool:
        return self.extended is not None

    @property
    def baseline_heldout_rmse(self) -> float:
        return self.baseline_heldout.rmse

    @property
    def extended_heldout_rmse(self) -> float | None:
        return None if self.extended_heldout is None else self.extended_heldout.rmse

    def best_explained_fraction(self) -> tuple[str | None, float | None]:
        """The fitted candidate that explains the largest share of the excess misfit,
        and that share."""
        shares = [
            (e["explained_fraction"], e["name"])
            for e in self.ranking
            if e.get("explained_fraction") is not None
        ]
        if not shares:
            return None, None
        share, name = max(shares)
        return name, share

    def rivals(self) -> list[dict]:
        """The other fitted candidates whose explained fraction's 95 % interval reaches the named
        one's lower bound: by the share of the misfit they explain the data do not single out the
        named cause (it is chosen by the lowest held-out RMS beyond the parameters' error among
        the eligible)."""
        if self.extended is None or self.explained_fraction_ci95 is None:
            return []
        low = self.explained_fraction_ci95[0]
        return [
            {
                key: e.get(key)
                for key in (
                    "name",
                    "explained_fraction",
                    "explained_fraction_ci95",
                    "eligible",
                    "extension_on_bound",
                )
            }
            for e in self.ranking
            if e["name"] not in (self.cause, "baseline")
            and e.get("explained_fraction_ci95") is not None
            and e["explained_fraction_ci95"][1] >= low
        ]

    def candidate_count(self) -> int:
        return sum(1 for e in self.ranking if e["name"] != "baseline")

    def verdict_words(self) -> str:
        """The open-world verdict in words (the families prefix what is wrong and the parameter):
        the held-out misfit against the noise, the share the candidate explains or the largest share
        any candidate explains, what remains, and what the misfit looks like."""
        base = self.baseline_misfit
        low, high = base.rms_ci95
        misses = (
            f"held out, the model misses the data by {base.rms_noise_sds:.3g} "
            f"noise SDs (95 % CI {low:.3g} to {high:.3g}; "
            f"{base.adjusted_rms_noise_sds:.3g} beyond what its fitted parameters' error explains)"
        )
        if self.verdict == "none":
            return (
                f"{misses}, within the noise "
                f"(tolerance {1 + base.tolerance:g}, p = {base.p_value:.2g}): no discrepancy"
            )
        if self.verdict == "unexplained":
            name, share = self.best_explained_fraction()
            if share is None or share <= 0:
                best = "none of them lowers the held-out misfit"
            else:
                assert name is not None
                best = (
                    f"the best, {name.replace('_', ' ')}, "
                    f"explains {100 * share:.0f} %{self._unnamed_parameters_in_words(name)}"
                )
            text = (
                f"{misses}; none of the {self.candidate_count()} "
                f"candidates explains it ({best}): unexplained"
            )
        else:
            assert (
                self.explained_fraction_ci95 is not None
                and self.explained_fraction is not None
                and self.extended is not None
            )
            rest = self.remaining_misfit
            low_f, high_f = self.explained_fraction_ci95
            text = (
                f"{misses}; {self.cause.replace('_', ' ')} explains "
                f"{100 * self.explained_fraction:.0f} % (95 % CI {100 * low_f:.0f} to "
                f"{100 * high_f:.0f} %) of the misfit beyond the noise and the parameters' error"
            )
            for rival in self.rivals():
                r_low, r_high = rival["explained_fraction_ci95"]
                held = (
                    f", with {' and '.join(rival['extension_on_bound'])} on its bound"
                    if rival.get("extension_on_bound")
                    else ""
                )
                text += (
                    f" (so might {rival['name'].replace('_', ' ')}: "
                    f"{100 * rival['explained_fraction']:.0f} %, 95 % CI "
                    f"{100 * r_low:.0f} to {100 * r_high:.0f} %{held})"
                )
            ending = self.extended.status()
            if not ending["converged"] or ending["at_bounds"]:
                text += f" (its fit {ending['in_words']})"
            if self.verdict == "named":
                return (
                    text
                    + f", and after it the held-out misfit is {rest.rms_noise_sds:.3g} noise SDs, "
                    f"within the noise ({rest.adjusted_rms_noise_sds:.3g} beyond the parameters' "
                    f"error, tolerance {1 + rest.tolerance:g}, p = {rest.p_value:.2g})"
                )
            text += (
                f", but {rest.rms_noise_sds:.3g} noise SDs remain "
                f"({rest.adjusted_rms_noise_sds:.3g} beyond the parameters' "
                f"error, above {1 + rest.tolerance:g}, p = {rest.p_value:.2g}): partial"
            )
        if self.discovery is not None and self.discovery.terms:
            text += (
                "; the misfit looks like (a hypothesis from the term library, held-out gain "
                f"{self.discovery.heldout_gain_percent:.0f} %): {self.discovery.in_words()}"
            )
        else:
            text += (
                "; no term of the library lowers the held-out misfit, "
                + self._fit_residuals_in_words()
            )
        return text

    def stated_uncertainty_method(self, best_name: str | None) -> str:
        """What produced the intervals the sentence states: the adopted extension's fit, else that
        of the best candidate ``best_name`` (whose parameter and interval an unnamed verdict
        quotes, :meth:`_unnamed_parameters_in_words`), else the baseline's."""
        if self.extended is not None:
            return self.extended.uncertainty_method
        row = next(
            (e for e in self.ranking if e["name"] == best_name and "uncertainty_method" in e), None
        )
        return row["uncertainty_method"] if row else self.baseline.uncertainty_method

    def _unnamed_parameters_in_words(self, name: str) -> str:
        """The fitted extension parameters of a candidate that is not named, with their 95 %
        intervals (the stated ``uncertainty_method``): what it would say if it were the cause."""
        (row,) = [e for e in self.ranking if e["name"] == name]
        parameters = [
            f"{p['name']} = {p['value']:.3g}{unit_suffix(p['units'])}, 95 % interval "
            f"{p['ci95'][0]:.3g} to {p['ci95'][1]:.3g}{unit_suffix(p['units'])}"
            for p in row.get("parameters", [])
            if p.get("ci95") is not None
        ]
        return f", with {'; '.join(parameters)}, too little to name it" if parameters else ""

    def _fit_residuals_in_words(self) -> str:
        """What the adopted fit's own residuals say when the discovery has no term: white residuals
        with a held-out misfit mean the error shows only in prediction (the parameters fitted on
        some conditions do not carry over to the others)."""
        adopted = self.diagnostics_after or self.diagnostics_before
        rho = adopted.lag1_autocorrelation
        if adopted.ljung_box_p_value > 0.05:
            return (
                "and the fit's own residuals are white (lag-1 autocorrelation "
                f"{rho:.2f}, Ljung-Box p = {adopted.ljung_box_p_value:.2g}): the "
                "misfit shows only in predicting held-out conditions"
            )
        return (
            "and the fit's own residuals are structured in time "
            f"(lag-1 autocorrelation {rho:.2f}; white noise: 0)"
        )

    def extension_parameters(self) -> list[dict]:
        if self.extended is None:
            return []
        return self.extended.parameter_table()[len(self.baseline.values) :]

    def base_parameter_shift(self) -> list[dict]:
        if self.extended is None:
            return []
        after = self.extended.parameter_table()[: len(self.baseline.values)]

        def se(row: dict) -> float:  # the stated method's (uncertainty_method)
            return row.get("model_error_standard_error", row["standard_error"])

        return [
            {
                "name": b["name"],
                "units": b["units"],
                "baseline": b["value"],
                "baseline_se": se(b),
                "baseline_ci95": b["ci95"],
                "extended": a["value"],
                "extended_se": se(a),
                "extended_ci95": a["ci95"],
            }
            for b, a in zip(self.baseline.parameter_table(), after, strict=True)
        ]

    def as_dict(self) -> dict:
        best_name, best_share = self.best_explained_fraction()
        return {
            "verdict": self.verdict,
            "cause": self.cause,
            "ranking": self.ranking,
            "baseline_heldout_rmse": self.baseline_heldout_rmse,
            "extended_heldout_rmse": self.extended_heldout_rmse,
            "heldout_rmse_units": "noise SD (residual / measurement noise SD, "
            "pooled over held-out conditions)",
            "baseline_misfit": self.baseline_misfit.as_dict(),
            "remaining_misfit": self.remaining_misfit.as_dict(),
            "explained_fraction": self.explained_fraction,
            "explained_fraction_ci95": list(self.explained_fraction_ci95)
            if self.explained_fraction_ci95
            else None,
            "best_candidate": {"name": best_name, "explained_fraction": best_share},
            "rivals": self.rivals(),
            "gain_percent": self.gain_percent,
            "gain_ci95": list(self.gain_ci95) if self.gain_ci95 else None,
            "extension_parameters": self.extension_parameters(),
            "uncertainty_method": self.stated_uncertainty_method(best_name),
            "extension_fit": self.extended.status() if self.extended is not None else None,
            "baseline_parameters": self.baseline.parameter_table(),
            "baseline_fit": self.baseline.status(),
            "base_parameter_shift": self.base_parameter_shift(),
            "diagnostics_before": self.diagnostics_before.as_dict(),
            "diagnostics_after": self.diagnostics_after.as_dict()
            if self.diagnostics_after
            else None,
            "discovery": self.discovery.as_dict() if self.discovery else None,
        }


def extension_on_bound(candidate: Candidate, fit_: Fit) -> list[str]:
    """The candidate's parameters whose all-condition fit ends on a bound other than the baseline's
    zero: the data ask for more of the candidate than its plausible range allows, so it does not
    explain them within its physics (a camera-scale error held at its 10 % bound tied a continuum
    pad's base compliance, 42.0 against 41.8 % gain, on phantom seed 4005)."""
    extension = fit_.values[len(fit_.values) - candidate.size :]
    # the bound a parameter sits on is the nearer one: a one-sided extension at (within the fit's
    # start margin of) its lower bound 0 is at the baseline, not asking for more of itself
    return [
        p.name
        for p, value in zip(candidate.parameters, extension, strict=True)
        if p.name in fit_.at_bounds
        and (p.lower if abs(value - p.lower) <= abs(value - p.upper) else p.upper) != 0.0
    ]


def _log_ending(name: str, fit_: Fit) -> None:
    """A warning in the log when an all-condition fit stopped at its cap or sits on a bound."""
    if not fit_.converged or fit_.at_bounds:
        log.warning("%s fit %s", name, fit_.status()["in_words"])


def analyse(
    problem: DiscrepancyProblem,
    settings: Settings = Settings(),
    library: Callable[[dict[str, np.ndarray]], Library] | None = None,
) -> Analysis:
    """The whole method of the module docstring, on all of ``problem``'s conditions.

    ``library`` builds the discovery's library of terms from the residual series (model - data)
    of the model whose misfit is regressed; without it there is no discovery.
    """
    conditions = tuple(problem.conditions)
    verdict_settings = settings.verdict
    baseline = fit(problem, None, conditions, settings)
    _log_ending("baseline", baseline)
    nuisance = problem.nuisance_parameters
    before = diagnose(baseline.series, problem.noise_sd, baseline.n_parameters + nuisance)
    baseline_out = held_out(problem, None, settings, baseline)
    baseline_misfit = misfit_test(
        baseline_out.series,
        verdict_settings.noise_tolerance,
        verdict_settings.alpha,
        settings.bootstrap_samples,
        settings.seed,
        baseline_out.adjusted_sums,
    )

    scored, one_steps = [], {}
    for candidate in problem.candidates.values():
        statistic, p_value, one_steps[candidate.name] = score_test(
            problem, baseline, candidate, conditions
        )
        scored.append((statistic, p_value, candidate))
    scored.sort(key=lambda item: -item[0])
    to_fit = scored[: settings.fit_top]
    alpha = settings.significance / max(len(to_fit), 1)

    ranking, eligible = [], []
    for statistic, p_value, candidate in scored:
        entry = {
            "name": candidate.name,
            "meaning": candidate.meaning,
            "score": statistic,
            "score_p_value": p_value,
            "fitted": False,
        }
        if (statistic, p_value, candidate) in to_fit:
            first = one_steps[candidate.name]
            if settings.start_backtracking:
                first = backtracked_start(
                    problem, baseline, candidate, first, conditions, settings.start_backtracking
                )
            extended = fit(
                problem, candidate, conditions, settings, np.concatenate([baseline.values, first])
            )
            for value in _extra_starts(candidate, one_steps[candidate.name], settings.extra_starts):
                other = fit(
                    problem,
                    candidate,
                    conditions,
                    settings,
                    np.concatenate([baseline.values, value]),
                )
                extended = other if other.chi2 < extended.chi2 else extended
            delta = baseline.chi2 - extended.chi2
            lrt_p = _lrt_p_value(delta, candidate, extended)
            out = held_out(problem, candidate, settings, extended)
            share, share_ci = explained_fraction(
                baseline_out.series,
                out.series,
                settings.bootstrap_samples,
                settings.seed,
                baseline_out.adjusted_sums,
                out.adjusted_sums,
            )
            gain = heldout_gain(baseline_out, out)
            entry.update(
                fitted=True,
                delta_chi2=delta,
                lrt_p_value=lrt_p,
                aic=extended.aic(),
                bic=extended.bic(),
                heldout_rmse=out.rmse,
                heldout_gain_percent=gain,
                raw_heldout_gain_percent=100 * (1 - out.rmse / baseline_out.rmse),
                explained_fraction=share,
                explained_fraction_ci95=list(share_ci) if share_ci else None,
                parameters=extended.parameter_table()[len(baseline.values) :],
                uncertainty_method=extended.uncertainty_method,
                fit_status=extended.status(),
            )
            _log_ending(candidate.name, extended)
            entry["extension_on_bound"] = extension_on_bound(candidate, extended)
            entry["eligible"] = bool(
                lrt_p < alpha
                and out.adjusted_rms < baseline_out.adjusted_rms
                and gain >= settings.min_gain_percent
                and not entry["extension_on_bound"]
            )
            if entry["eligible"]:
                eligible.append((out.adjusted_rms, candidate, extended, out, share, share_ci))
        ranking.append(entry)
    ranking.append(
        {
            "name": "baseline",
            "fitted": True,
            "aic": baseline.aic(),
            "bic": baseline.bic(),
            "heldout_rmse": baseline_out.rmse,
            "score": 0.0,
            "fit_status": baseline.status(),
        }
    )

    chosen = min(eligible, key=lambda item: item[0]) if eligible else None
    after_misfit = None
    if chosen is not None:
        after_misfit = misfit_test(
            chosen[3].series,
            verdict_settings.noise_tolerance,
            verdict_settings.alpha,
            settings.bootstrap_samples,
            settings.seed,
            chosen[3].adjusted_sums,
        )
    verdict = decide(
        baseline_misfit,
        chosen[1].name if chosen else None,
        chosen[4] if chosen else None,
        after_misfit,
        verdict_settings,
    )
    if verdict in ("none", "unexplained"):
        analysis = Analysis(
            verdict,
            verdict,
            baseline,
            None,
            before,
            None,
            ranking,
            baseline_out,
            None,
            None,
            None,
            baseline_misfit,
            baseline_misfit,
            None,
            None,
        )
    else:
        assert chosen is not None and after_misfit is not None
        _, candidate, extended, out, share, share_ci = chosen
        after = diagnose(extended.series, problem.noise_sd, extended.n_parameters + nuisance)
        gain = heldout_gain(baseline_out, out)
        ci = bootstrap_gain(
            baseline_out,
            out,
            settings.bootstrap_samples,
            settings.seed,
            cast(Callable[[str], str], problem.witness)
            if all(problem.witness(n) is not None for n in baseline_out.names)
            else None,
        )
        analysis = Analysis(
            verdict,
            candidate.name,
            baseline,
            extended,
            before,
            after,
            ranking,
            baseline_out,
            out,
            gain,
            ci,
            baseline_misfit,
            after_misfit,
            share,
            share_ci,
        )
    if library is not None and verdict in ("unexplained", "partial"):
        adopted = analysis.extended if analysis.extended is not None else baseline
        misfit = {name: -np.asarray(r, dtype=float) for name, r in adopted.series.items()}
        analysis.discovery = discover(
            library(adopted.series),
            misfit,
            problem.noise_sd,
            problem.folds,
            settings.discovery,
            analysis.cause if analysis.extended else "baseline",
        )
    return analysis
