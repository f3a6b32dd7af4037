"""Calibration of the 1D fibre model on papillary-muscle twitches (Caruel 2013, section
3, "Calibration").

The paper's sequence, then a joint refinement:

1. passive law from the passive equilibria (F_p, L_p) at every preload: the stress 2 dW_e/dC is
   linear in (C0, C2) for fixed exponents (C1, C3), so this is a linear least-squares problem;
2. n0(ec) (and sigma0, with n0 = 1 at the top knot) from the static force balance at maximum
   shortening (isotonic twitches) or peak force (isometric twitches): there ec_dot = 0, so
   F/(A0 lambda) - Sigma_p = sigma_1D gives ec and tau_c = n0(ec) sigma0 through eq. (4);
3. the activation u(t) from the isometric force kinetics at the highest preload;
4. alpha_r and m0(ec) from the relaxation paths (every twitch after maximum
   shortening / peak force);
5. a joint bounded least-squares refinement over all twitches (length and force, each weighted by
   its noise SD estimated from the data), with standard errors, correlations and identifiability
   flags (:mod:`cardiocal.calibrate.lsq`);
6. the ``probe`` parameters, held fixed at their initial values, are tested one by one from the
   data, and freed by forward selection where the data warrant it (below).

Freeing a held-fixed parameter
------------------------------
With r the weighted residuals at the joint fit, J_f the Jacobian of the free parameters (those
not at a bound), c the Jacobian column of a fixed parameter phi and M = I - J_f J_f^+ the
projection off the free columns, the score (Lagrange-multiplier) statistic of H0: phi = phi_0 is

    LM = (c^T M r)^2 / (c^T M c)            (noise variance 1: r is in noise SDs),

chi-square with one degree of freedom under H0 (Rao 1948; Silvey 1959). LM is also the linearised
drop of |r|^2 that freeing phi allows. At every step of the forward selection the parameters still
fixed are tested; one is freed if, in the order of LM,

1. p < ``freeing_significance`` / K (Bonferroni over the K parameters still fixed);
2. it is identifiable in the linearisation [J_f, c]: relative SE <= ``max_relative_se`` and no
   correlation above ``max_abs_correlation`` (the limits of the joint fit);
3. its linearised share of the excess misfit E = |r|^2 - (m - p) (the misfit over the noise, m
   residuals, p free parameters), LM / E, is at least ``min_predicted_reduction`` (a screen: only
   these are refitted);
4. refitted jointly with the free parameters (bounds ``bounds`` or [phi_0 / f, phi_0 f],
   f = ``free_bounds_factor``), it removes at least ``min_excess_reduction`` of E, is identifiable
   at the new fit and not on a bound;
5. its value is the same at every preload: refitted with one value of phi per preload (the other
   parameters shared), the split removes E - E_split of which the common value already removes
   E - E_1; the consistency (E - E_1) / (E - E_split) must be at least ``min_preload_consistency``.

After a freeing the rest are tested again at the new fit; selection stops when none qualifies.

Why not the score test alone: when the model is wrong elsewhere (an effect outside the model),
the residual is structured and every LM is huge on twelve twitches of 500 samples (on the shipped
data, with its preload-dependent relaxation, LM = 2.6e4 to 6.0e5 for the five probes), so a
significance test frees whatever parameter absorbs a little of the misfit. Conditions 3-5 ask
instead that the parameter explain a large part of the misfit, with one value for all preloads: a
different series stiffness or passive viscosity of the muscle acts at every preload in the way the
model says, while an effect outside the model that a parameter absorbs generally asks for a
different value at each preload (a parameter-constancy test, Chow 1960). Held-out prediction of
one preload from the others does not replace condition 5: fitted to one preload, the
Frank-Starling knots and the passive law are poorly determined, their extrapolation dominates the
held-out error, and a truly different Es (3.04 MPa refitted, 3.06 MPa true) fails it.
Limits: (i) a misspecification that one fixed parameter absorbs to more than
``min_excess_reduction``, with the same value at every preload, is taken for a different value of
that parameter; (ii) when the data carry another muscle *and* a large effect outside the model, or
several fixed parameters that differ, a parameter's share of the excess may stay below the
threshold and it stays fixed (the discrepancy stage then sees the whole misfit, and says so); a
freed parameter also absorbs what the parameters still fixed get wrong (the passive and series
viscosities are correlated above ``max_abs_correlation``: only one of them can be freed, and it
takes an effective value); (iii) E assumes the noise SDs estimated from the data
(:func:`cardiocal.calibrate.papillary_data.noise_sd`) are right: a 1 % error in them moves E by
2 % of m, which matters only when the misfit is near the noise (at E <= 0 nothing is freed);
(iv) with a single preload condition 5 cannot be evaluated and nothing is freed.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from scipy.optimize import brentq
from scipy.signal import savgol_filter
from scipy.stats import chi2

from cardiocal.calibrate.lsq import (
    FitResult,
    batched_jacobian,
    fit,
    typical_magnitudes,
    uncertainty,
)
from cardiocal.calibrate.papillary_data import PapillaryData, noise_sd
from cardiocal.errors import InputError
from cardiocal.muscle.batch import get_parameter, with_parameters
from cardiocal.muscle.config import law_from_config
from cardiocal.muscle.laws import UNIAXIAL, MuscleLaw, TwitchActivation
from cardiocal.reduced.fiber1d import (
    Fiber,
    Protocol,
    TwitchSimulation,
    simulate_twitches,
)

log = logging.getLogger("cardiocal")


def parameter_units(name: str) -> str:
    """Units of a parameter from its name (curve knots and exponents are dimensionless)."""
    if "[" in name:
        return "1"
    for suffix, units in (("_per_s", "1/s"), ("_pa_s", "Pa s"), ("_pa", "Pa"), ("_s", "s")):
        if name.endswith(suffix):
            return units
    return "1"


@dataclass(frozen=True)
class CalibrationSettings:
    """From config ``fiber``: discretisation, the free parameters of each stage,
    bounds, thresholds."""

    elements: int
    density_kg_m3: float
    time_step_s: float
    activation: tuple[str, ...]
    relaxation: tuple[str, ...]
    joint: tuple[str, ...]
    probe: tuple[str, ...]
    bounds: Mapping[str, tuple[float, float]]
    max_iterations: int = 30
    max_relative_se: float = 0.5
    max_abs_correlation: float = 0.99
    free_if_warranted: bool = True
    freeing_significance: float = 0.01
    min_predicted_reduction: float = 0.25
    min_excess_reduction: float = 0.5
    min_preload_consistency: float = 0.8
    free_bounds_factor: float = 10.0

    @classmethod
    def from_config(cls, fiber: Mapping[str, Any]) -> CalibrationSettings:
        c = fiber["calibration"]
        return cls(
            elements=int(fiber["elements"]),
            density_kg_m3=float(fiber["density_kg_m3"]),
            time_step_s=float(fiber["time_step_s"]),
            activation=tuple(c["activation"]),
            relaxation=tuple(c["relaxation"]),
            joint=tuple(c["joint"]),
            probe=tuple(c.get("probe", ())),
            bounds={k: (float(v[0]), float(v[1])) for k, v in c["bounds"].items()},
            max_iterations=int(c.get("max_iterations", 30)),
            max_relative_se=float(c.get("max_relative_se", 0.5)),
            max_abs_correlation=float(c.get("max_abs_correlation", 0.99)),
            free_if_warranted=bool(c.get("free_if_warranted", True)),
            freeing_significance=float(c.get("freeing_significance", 0.01)),
            min_predicted_reduction=float(c.get("min_predicted_reduction", 0.25)),
            min_excess_reduction=float(c.get("min_excess_reduction", 0.5)),
            min_preload_consistency=float(c.get("min_preload_consistency", 0.8)),
            free_bounds_factor=float(c.get("free_bounds_factor", 10.0)),
        )

    def bounds_of(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        missing = [n for n in names if n not in self.bounds]
        if missing:
            raise KeyError(f"fiber.calibration.bounds: no bounds for {', '.join(missing)}")
        return np.array([self.bounds[n][0] for n in names]), np.array(
            [self.bounds[n][1] for n in names]
        )

    def with_probe_bounds(self, law: MuscleLaw) -> CalibrationSettings:
        """Bounds for every ``probe`` parameter: its ``bounds`` entry, else [v / f, v f] around its
        value v in ``law`` (f = ``free_bounds_factor``; [-f, f] for v = 0)."""
        added = {}
        for name in self.probe:
            if name not in self.bounds:
                value = float(get_parameter(law, name))
                f = self.free_bounds_factor
                added[name] = (
                    (-f, f)
                    if value == 0
                    else cast(tuple[float, float], tuple(sorted((value / f, value * f))))
                )
        return dataclasses.replace(self, bounds={**self.bounds, **added})


#: the fewest time steps of the fibre solver over the activation's duration a fit accepts
MIN_ACTIVATION_STEPS = 10


def check_fiber_settings(config: Mapping[str, Any], source: str | None = None) -> None:
    """Before any work (the workflow calls it before the first job): every parameter the
    calibration frees or probes and every base parameter of the fibre discrepancy names a
    parameter of the config's law, every freed one has bounds lower < upper around its initial
    value, every bounds entry names a parameter, and the time step resolves the activation. One-line
    :class:`InputError` naming the key."""
    fiber = config["fiber"]
    law = law_from_config(fiber["law"], source, "fiber.law")
    settings = CalibrationSettings.from_config(fiber)
    duration_s = float(cast(TwitchActivation, law.activation).duration_s)
    if settings.time_step_s > duration_s / MIN_ACTIVATION_STEPS:
        raise InputError(
            source,
            "fiber.time_step_s",
            f"{settings.time_step_s:g} s resolves the {duration_s:g} s "
            "activation (fiber.law.activation.duration_s) in fewer than "
            f"{MIN_ACTIVATION_STEPS} steps (ms instead of s?)",
        )

    def known(name: str) -> bool:
        try:
            get_parameter(law, name)
        except KeyError:
            return False
        return True

    lists = {
        f"fiber.calibration.{key}": getattr(settings, key)
        for key in ("activation", "relaxation", "joint", "probe")
    }
    lists["discrepancy_fiber.base_parameters"] = tuple(
        config["discrepancy_fiber"]["base_parameters"]
    )
    lists["fiber.calibration.bounds"] = tuple(settings.bounds)
    for key, names in lists.items():
        unknown = [name for name in names if not known(name)]
        if unknown:
            raise InputError(
                source,
                key,
                f"{unknown[0]!r} is not a parameter of the fibre law "
                "(e.g. passive.C0_pa, crossbridge.n0[1], activation.duration_s)",
            )
    for name in dict.fromkeys((*settings.activation, *settings.relaxation, *settings.joint)):
        if name not in settings.bounds:
            raise InputError(
                source, "fiber.calibration.bounds", f"no bounds for {name!r}, which a stage frees"
            )
        low, high = settings.bounds[name]
        value = float(get_parameter(law, name))
        if not low < high or not low <= value <= high:
            raise InputError(
                source,
                f"fiber.calibration.bounds.{name}",
                f"[{low:g}, {high:g}] must be increasing and "
                f"hold the initial value {value:g} (fiber.law)",
            )


class TwitchResiduals:
    """Weighted residuals of a set of twitches for batches of parameter vectors.

    Residuals are (model - data)/sd for the length and the force of every sample in the window
    (``mask`` per twitch); the sd are the noise SDs estimated from the data. The model is sampled at
    the data times by linear interpolation of its trace.
    """

    def __init__(
        self,
        data: PapillaryData,
        law: MuscleLaw,
        names: Sequence[str],
        settings: CalibrationSettings,
        masks=None,
        which=None,
    ):
        self.data, self.law, self.names, self.settings = data, law, tuple(names), settings
        self.which = list(range(len(data.twitches))) if which is None else list(which)
        self.twitches = [data.twitches[k] for k in self.which]
        self.masks = (
            [np.ones(t.time_s.size, bool) for t in self.twitches]
            if masks is None
            else [masks[k] for k in self.which]
        )
        self.fiber = Fiber(data.length_m, data.radius_m, settings.elements, settings.density_kg_m3)
        self.length_sd = float(np.median([noise_sd(t.length_m) for t in data.twitches]))
        self.force_sd = float(np.median([noise_sd(t.force_n) for t in data.twitches]))
        self.duration = max(float(t.time_s[-1]) for t in self.twitches)

    @property
    def data_size(self) -> int:
        """Number of weighted residuals m (length and force of every sample in the masks)."""
        return 2 * int(sum(mask.sum() for mask in self.masks))

    def row_values(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Every parameter's value on the batch rows p * n_twitches + k (parameter set ``X[p]``)."""
        n = len(self.twitches)
        return {name: np.repeat(X[:, j], n) for j, name in enumerate(self.names)}

    def law_for(self, X: np.ndarray) -> MuscleLaw:
        """The law with parameter set ``X[p]`` for batch rows p * n_twitches + k."""
        return with_parameters(self.law, self.row_values(X))

    def simulate(self, X: np.ndarray) -> TwitchSimulation:
        P = X.shape[0]
        protocol = Protocol(
            np.tile([t.preload_n for t in self.twitches], P),
            np.tile([t.afterload_n for t in self.twitches], P),
            self.duration,
            self.settings.time_step_s,
        )
        return simulate_twitches(self.law_for(X), self.fiber, protocol)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        sim = self.simulate(np.atleast_2d(X))
        n = len(self.twitches)
        rows = []
        for p in range(np.atleast_2d(X).shape[0]):
            parts = []
            for k, (twitch, mask) in enumerate(zip(self.twitches, self.masks, strict=True)):
                b = p * n + k
                t = twitch.time_s[mask]
                parts.append(
                    (np.interp(t, sim.time_s, sim.length_m[b]) - twitch.length_m[mask])
                    / self.length_sd
                )
                parts.append(
                    (np.interp(t, sim.time_s, sim.force_n[b]) - twitch.force_n[mask])
                    / self.force_sd
                )
            rows.append(np.concatenate(parts))
        return np.array(rows)


class PreloadSplitResiduals(TwitchResiduals):
    """:class:`TwitchResiduals` in which the last of ``names`` takes one value per preload: the
    parameter vector is ``names[:-1]`` followed by that parameter at each of ``data.preloads_n``."""

    def __init__(
        self,
        data: PapillaryData,
        law: MuscleLaw,
        names: Sequence[str],
        settings: CalibrationSettings,
    ):
        super().__init__(data, law, names, settings)
        preloads = [float(p) for p in data.preloads_n]
        self.group = np.array([preloads.index(float(t.preload_n)) for t in self.twitches])

    def row_values(self, X: np.ndarray) -> dict[str, np.ndarray]:
        shared = len(self.names) - 1
        values = {
            name: np.repeat(X[:, j], len(self.twitches))
            for j, name in enumerate(self.names[:shared])
        }
        values[self.names[-1]] = X[:, shared + self.group].reshape(-1)
        return values


@dataclass(frozen=True)
class FixedParameterTest:
    """The test, from the data, of one parameter held fixed (module docstring, "Freeing a held-fixed
    parameter"): the score statistic and its p-value, the linearised and refitted shares of the
    excess misfit that freeing removes, the values fitted at each preload (``preload_values``,
    keyed by the preload in mN) and their consistency, the decision.

    ``value`` is the parameter's value in the calibrated law (its initial value unless freed);
    ``step`` the forward-selection step of this test (1 = at the joint fit of the initial free set);
    ``p_threshold`` the Bonferroni level at that step; ``refitted_value`` and ``standard_error``
    are those of the joint fit with the parameter free (the final fit for a freed one); what was
    not evaluated is None."""

    name: str
    units: str
    initial_value: float
    value: float
    step: int
    score: float
    p_value: float
    p_threshold: float
    predicted_reduction: float
    relative_se: float
    max_abs_correlation: float
    correlated_with: str
    refitted_value: float | None = None
    standard_error: float | None = None
    misfit_reduction: float | None = None
    preload_values: dict[str, float] | None = None
    preload_consistency: float | None = None
    freed: bool = False
    decision: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: non-finite numbers (an unidentifiable parameter's relative
        SE) become None."""
        items = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {
            k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in items.items()
        }


@dataclass
class CalibrationResult:
    law: MuscleLaw
    joint: FitResult
    probe: FitResult
    stages: dict[str, Any] = field(default_factory=dict)
    simulation: TwitchSimulation | None = None
    residuals: TwitchResiduals | None = None
    held_fixed: list[FixedParameterTest] = field(default_factory=list)

    @property
    def freed(self) -> tuple[str, ...]:
        """The ``probe`` parameters the data warranted freeing, in the order they were freed."""
        return tuple(t.name for t in sorted(self.held_fixed, key=lambda t: t.step) if t.freed)


def preload_lengths(data: PapillaryData) -> dict[float, float]:
    """Measured L_p of each preload: median length of the samples before the force
    starts to rise."""
    result = {}
    for preload in data.preloads_n:
        lengths = []
        for twitch in data.twitches:
            if twitch.preload_n == preload:
                sd = noise_sd(twitch.force_n)
                rising = np.flatnonzero(twitch.force_n > twitch.preload_n + 10.0 * sd)
                end = int(rising[0]) if rising.size else twitch.time_s.size
                lengths.append(twitch.length_m[: max(end, 3)])
        result[float(preload)] = float(np.median(np.concatenate(lengths)))
    return result


def calibrate_passive(law: MuscleLaw, data: PapillaryData) -> tuple[MuscleLaw, dict[str, Any]]:
    """Stage 1: (C0, C2) from A0 lambda_p [C0 f1(C_p) + C2 f4(C_p)] = F_p at every preload."""
    area = np.pi * data.radius_m**2
    lengths = preload_lengths(data)
    preload = np.array(list(lengths))
    stretch = np.array(list(lengths.values())) / data.length_m
    C = (stretch**2)[:, None]
    columns = []
    for unit in (
        {"passive.C0_pa": 1.0, "passive.C2_pa": 0.0},
        {"passive.C0_pa": 0.0, "passive.C2_pa": 1.0},
    ):
        stress, _ = with_parameters(law, unit).passive_stress(UNIAXIAL, C)
        columns.append(area * stretch * stress[:, 0])
    A = np.stack(columns, axis=1)
    (C0, C2), *_ = np.linalg.lstsq(A, preload, rcond=None)
    if not (C0 > 0 and C2 > 0):
        C0, C2 = (
            float(get_parameter(law, "passive.C0_pa")),
            float(get_parameter(law, "passive.C2_pa")),
        )
        log.warning(
            "passive stage: non-positive (C0, C2) from the equilibria; keeping the initial values"
        )
    info = {
        "preload_n": preload.tolist(),
        "preload_length_m": list(lengths.values()),
        "C0_pa": float(C0),
        "C2_pa": float(C2),
    }
    return with_parameters(law, {"passive.C0_pa": float(C0), "passive.C2_pa": float(C2)}), info


def static_balance_points(law: MuscleLaw, data: PapillaryData) -> tuple[np.ndarray, np.ndarray]:
    """(ec, tau_c) at maximum shortening (isotonic twitches) or peak force (isometric), eq. (4)
    with ec_dot = 0."""
    area = np.pi * data.radius_m**2
    Es = float(law.series.Es_pa)
    ecs, taus = [], []
    for twitch in data.twitches:
        length = savgol_filter(twitch.length_m, 21, 2)
        force = savgol_filter(twitch.force_n, 21, 2)
        k = int(np.argmax(force)) if twitch.isometric else int(np.argmin(length))
        stretch = length[k] / data.length_m
        e = 0.5 * (stretch**2 - 1.0)
        passive, _ = law.passive_stress(UNIAXIAL, np.array([[stretch**2]]))
        active = (twitch.afterload_n if not twitch.isometric else force[k]) / (
            area * stretch
        ) - float(passive[0, 0])
        if active <= 0:
            continue
        ec = brentq(
            lambda x, e=e, active=active: Es * (e - x) / (1.0 + 2.0 * x) ** 2 - active,
            e - 0.45,
            e,
        )
        ecs.append(ec)
        taus.append(active * (1.0 + 2.0 * e) / (1.0 + 2.0 * ec))
    return np.array(ecs), np.array(taus)


def calibrate_n0(law: MuscleLaw, data: PapillaryData) -> tuple[MuscleLaw, dict[str, Any]]:
    """Stage 2: sigma0 n0(ec_i) = tau_i on the hat basis of the n0 knots, n0 = 1 at the top knot;
    knots that no point informs keep their initial value."""
    ec, tau = static_balance_points(law, data)
    curve = law.crossbridge.n0
    knots = np.asarray(curve.strain)
    K = knots.size
    basis = np.stack([np.interp(ec, knots, np.eye(K)[k]) for k in range(K)], axis=1)
    supported = basis.max(axis=0) > 0.05
    products, *_ = np.linalg.lstsq(basis[:, supported], tau, rcond=None)
    values = np.array(curve.value, dtype=float)
    sigma0 = float(law.crossbridge.sigma0_pa)
    if supported[-1]:
        sigma0 = float(products[-1])
    values[supported] = np.clip(products / sigma0, 0.0, 1.0)
    values[-1] = 1.0
    info = {"ec": ec.tolist(), "tau_c_pa": tau.tolist(), "sigma0_pa": sigma0, "n0": values.tolist()}
    return with_parameters(
        law, {"crossbridge.sigma0_pa": sigma0, "crossbridge.n0": curve.with_values(values)}
    ), info


def refine(
    law: MuscleLaw,
    data: PapillaryData,
    names: Sequence[str],
    settings: CalibrationSettings,
    masks=None,
    which=None,
    label: str = "",
):
    """Bounded least squares of ``names`` from their values in ``law`` on the twitches ``which``
    (samples ``masks``); returns the fitted law, the FitResult and the residuals."""
    residuals = TwitchResiduals(data, law, names, settings, masks=masks, which=which)
    lower, upper = settings.bounds_of(names)
    x0 = np.array([float(get_parameter(law, n)) for n in names])
    result = fit(
        residuals,
        names,
        x0,
        lower,
        upper,
        settings.max_relative_se,
        settings.max_abs_correlation,
        settings.max_iterations,
    )
    log.info(
        "%s: cost %.6g after %d Jacobians; %s",
        label,
        result.cost,
        result.evaluations,
        dict(zip(names, np.round(result.value, 6), strict=True)),
    )
    ending = result.ending()
    if not ending["converged"] or ending["at_bounds"]:
        log.warning("%s %s", label, ending["in_words"])
    return with_parameters(law, dict(zip(names, result.value, strict=True))), result, residuals


def relaxation_masks(data: PapillaryData) -> list[np.ndarray]:
    """Samples after maximum shortening (isotonic) or after the peak force (isometric)."""
    masks = []
    for twitch in data.twitches:
        series = (
            -savgol_filter(twitch.length_m, 21, 2)
            if not twitch.isometric
            else savgol_filter(twitch.force_n, 21, 2)
        )
        masks.append(twitch.time_s >= twitch.time_s[int(np.argmax(series))])
    return masks


def calibrate(
    data: PapillaryData, initial: MuscleLaw, settings: CalibrationSettings
) -> CalibrationResult:
    """The full sequence (module docstring); returns the calibrated law, the uncertainty and the
    tests of the held-fixed parameters."""
    stages: dict[str, Any] = {}
    law, stages["passive"] = calibrate_passive(initial, data)
    law, stages["n0"] = calibrate_n0(law, data)
    high = float(np.max(data.preloads_n))
    isometric_high = [k for k, t in enumerate(data.twitches) if t.isometric and t.preload_n == high]
    if not isometric_high:
        raise ValueError(
            "papillary data: no isometric twitch at the highest "
            "preload (needed for the activation stage)"
        )
    law, result, _ = refine(
        law, data, settings.activation, settings, which=isometric_high, label="activation stage"
    )
    stages["activation"] = result.as_dict()
    stages["activation_fit"] = result.ending()
    law, result, _ = refine(
        law,
        data,
        settings.relaxation,
        settings,
        masks=relaxation_masks(data),
        label="relaxation stage",
    )
    stages["relaxation"] = result.as_dict()
    stages["relaxation_fit"] = result.ending()
    law, joint, residuals = refine(law, data, settings.joint, settings, label="joint refinement")
    stages["joint"] = {
        "cost": joint.cost,
        "jacobians": joint.evaluations,
        "residual_sd": joint.residual_sd,
        "fit": joint.ending(),
    }
    law, joint, residuals, probe, held_fixed = free_if_warranted(
        law, data, settings, joint, residuals
    )
    if joint.names != settings.joint:
        stages["joint_with_freed"] = {
            "freed": list(joint.names[len(settings.joint) :]),
            "cost": joint.cost,
            "residual_sd": joint.residual_sd,
        }
    simulation = residuals.simulate(np.array([[float(get_parameter(law, n)) for n in joint.names]]))
    return CalibrationResult(law, joint, probe, stages, simulation, residuals, held_fixed)


def identifiability(
    law: MuscleLaw,
    data: PapillaryData,
    settings: CalibrationSettings,
    free: Sequence[str],
    fixed: Sequence[str],
):
    """Standard errors and correlations of the ``free`` parameters together with the ``fixed`` ones,
    from the Jacobian at ``law`` (a fixed parameter that is not identifiable may stay fixed);
    returns the FitResult and the residual and Jacobian it was computed from."""
    names = tuple(free) + tuple(fixed)
    extended = TwitchResiduals(data, law, names, settings)
    x = np.array([float(get_parameter(law, n)) for n in names])
    lower = np.full(x.size, -np.inf)
    upper = np.full(x.size, np.inf)
    r, J = batched_jacobian(extended, x, upper, typical_magnitudes(x))
    return (
        uncertainty(
            names, x, r, J, lower, upper, settings.max_relative_se, settings.max_abs_correlation
        ),
        r,
        J,
    )


def excess_misfit(residual: np.ndarray, parameters: int) -> float:
    """E = |r|^2 - (m - p): the weighted misfit over what noise of the estimated SDs leaves."""
    return float(residual @ residual) - (residual.size - parameters)


def score_tests(
    r,
    J,
    free: FitResult,
    fixed: Sequence[str],
    fixed_values,
    settings: CalibrationSettings,
    step: int,
) -> list[FixedParameterTest]:
    """Score test and linearised identifiability of each ``fixed`` parameter (at ``fixed_values``)
    at the joint fit ``free`` (module docstring); ``r`` and ``J`` are those of
    :func:`identifiability`, the free columns first."""
    p = len(free.names)
    scale = np.where(free.value != 0, np.abs(free.value), 1.0)
    U, s, _ = np.linalg.svd((J[:, :p] * scale)[:, ~free.at_bound], full_matrices=False)
    U = U[:, s > s[0] * 1e-10]
    excess = excess_misfit(r, p)
    threshold = settings.freeing_significance / max(len(fixed), 1)
    unbounded = np.full(p + 1, np.inf)
    tests = []
    for j, (name, value) in enumerate(zip(fixed, fixed_values, strict=True)):
        c = J[:, p + j]
        projected = c - U @ (U.T @ c)
        score = (
            float((projected @ r) ** 2 / (projected @ projected))
            if projected @ projected > 0
            else 0.0
        )
        linear = uncertainty(
            free.names + (name,),
            np.r_[free.value, value],
            r,
            np.c_[J[:, :p], c],
            -unbounded,
            unbounded,
            settings.max_relative_se,
            settings.max_abs_correlation,
        )
        correlation = np.abs(np.nan_to_num(linear.correlation[-1, :-1]))
        worst = int(np.argmax(correlation))
        tests.append(
            FixedParameterTest(
                name=name,
                units=parameter_units(name),
                initial_value=float(value),
                value=float(value),
                step=step,
                score=score,
                p_value=float(chi2.sf(score, 1)),
                p_threshold=threshold,
                predicted_reduction=score / excess if excess > 0 else 0.0,
                relative_se=float(linear.standard_error[-1] / abs(value))
                if value
                else float("inf"),
                max_abs_correlation=float(correlation[worst]),
                correlated_with=free.names[worst],
            )
        )
    return tests


def screen(test: FixedParameterTest, settings: CalibrationSettings) -> str:
    """Why a tested parameter is not refitted (conditions 1-3 of the module docstring), or ''."""
    if not test.p_value < test.p_threshold:
        return f"not significant (p = {test.p_value:.2g} >= {test.p_threshold:.2g})"
    if not test.relative_se <= settings.max_relative_se:
        return (
            "not identifiable (relative standard error "
            f"{test.relative_se:.2g} > {settings.max_relative_se:g})"
        )
    if not test.max_abs_correlation <= settings.max_abs_correlation:
        return (
            "not identifiable (correlation "
            f"{test.max_abs_correlation:.3f} with {test.correlated_with})"
        )
    if not test.predicted_reduction >= settings.min_predicted_reduction:
        return (
            "linearised share of the excess misfit "
            f"{test.predicted_reduction:.2g} < {settings.min_predicted_reduction:g}"
        )
    return ""


def preload_split_fit(
    law: MuscleLaw, data: PapillaryData, names: Sequence[str], settings: CalibrationSettings
) -> FitResult:
    """The joint fit with the last of ``names`` split into one value per preload
    (:class:`PreloadSplitResiduals`), from the common fit's values in ``law``."""
    residuals = PreloadSplitResiduals(data, law, names, settings)
    preloads = len(data.preloads_n)
    lower, upper = settings.bounds_of(names)
    lower, upper = (
        np.r_[lower, np.repeat(lower[-1], preloads - 1)],
        np.r_[upper, np.repeat(upper[-1], preloads - 1)],
    )
    x0 = np.array(
        [float(get_parameter(law, n)) for n in names]
        + [float(get_parameter(law, names[-1]))] * (preloads - 1)
    )
    split_names = tuple(names[:-1]) + tuple(
        f"{names[-1]} (preload {p * 1e3:g} mN)" for p in data.preloads_n
    )
    result = fit(
        residuals,
        split_names,
        x0,
        lower,
        upper,
        settings.max_relative_se,
        settings.max_abs_correlation,
        settings.max_iterations,
    )
    log.info(
        "%s split by preload: cost %.6g after %d Jacobians; %s",
        names[-1],
        result.cost,
        result.evaluations,
        np.round(result.value[len(names) - 1 :], 6),
    )
    return result


@dataclass(frozen=True)
class _FreeSet:
    """The joint fit of one set of free parameters."""

    law: MuscleLaw
    fit: FitResult
    residuals: TwitchResiduals


def try_freeing(
    test: FixedParameterTest,
    current: _FreeSet,
    excess: float,
    data: PapillaryData,
    settings: CalibrationSettings,
):
    """Conditions 4 and 5 of the module docstring for a parameter that passed the screen: the test
    with its refits, shares and decision, and the new free set if it is freed (else None)."""
    names = current.fit.names + (test.name,)
    law, fit_, residuals = refine(
        current.law, data, names, settings, label=f"joint refinement with {test.name} free"
    )
    m = residuals.data_size
    reduction = (excess - (2.0 * fit_.cost - (m - len(names)))) / excess
    test = dataclasses.replace(
        test,
        refitted_value=float(fit_.value[-1]),
        standard_error=float(fit_.standard_error[-1]),
        misfit_reduction=reduction,
    )
    if not fit_.identifiable[-1]:
        return dataclasses.replace(
            test, decision=f"not identifiable when freed ({fit_.reasons[-1]})"
        ), None
    if reduction < settings.min_excess_reduction:
        return dataclasses.replace(
            test,
            decision=f"removes {reduction:.2g} of the excess "
            f"misfit < {settings.min_excess_reduction:g}",
        ), None
    if len(data.preloads_n) < 2:
        return dataclasses.replace(
            test, decision="single preload: the consistency over preloads cannot be tested"
        ), None
    split = preload_split_fit(law, data, names, settings)
    split_reduction = excess - (2.0 * split.cost - (m - split.value.size))
    consistency = min(excess * reduction / split_reduction, 1.0) if split_reduction > 0 else 1.0
    values = {
        f"{p * 1e3:g}": float(v)
        for p, v in zip(data.preloads_n, split.value[len(names) - 1 :], strict=True)
    }
    test = dataclasses.replace(test, preload_values=values, preload_consistency=consistency)
    if consistency < settings.min_preload_consistency:
        return dataclasses.replace(
            test,
            decision="not the same at every preload (consistency "
            f"{consistency:.2g} < {settings.min_preload_consistency:g})",
        ), None
    assert test.refitted_value is not None
    return dataclasses.replace(
        test, freed=True, value=test.refitted_value, decision="freed"
    ), _FreeSet(law, fit_, residuals)


def free_if_warranted(
    law: MuscleLaw,
    data: PapillaryData,
    settings: CalibrationSettings,
    joint: FitResult,
    residuals: TwitchResiduals,
):
    """Forward selection of the ``probe`` parameters to free (module docstring, conditions 1-5),
    from the joint fit (``law``, ``joint``, ``residuals``).

    Returns the law, the joint FitResult and residuals of the final free set, the identifiability
    of the free and still-fixed parameters together, and the last test of every probe parameter."""
    settings = settings.with_probe_bounds(law)
    initial = {name: float(get_parameter(law, name)) for name in settings.probe}
    current = _FreeSet(law, joint, residuals)
    fixed = list(settings.probe)
    records: dict[str, FixedParameterTest] = {}
    for step in range(1, len(fixed) + 2):
        probe, r, J = identifiability(current.law, data, settings, current.fit.names, fixed)
        excess = excess_misfit(r, len(current.fit.names))
        freed = None
        for test in sorted(
            score_tests(r, J, current.fit, fixed, [initial[n] for n in fixed], settings, step),
            key=lambda t: -t.score,
        ):
            why = screen(test, settings) if excess > 0 else "misfit within the noise"
            if not why and not settings.free_if_warranted:
                why = "warranted by the screen, not refitted (free_if_warranted is false)"
            if why:
                records[test.name] = dataclasses.replace(test, decision=why)
                continue
            records[test.name], freed = try_freeing(test, current, excess, data, settings)
            if freed is not None:
                break
        if freed is None:
            break
        current = freed
        name = freed.fit.names[-1]
        fixed.remove(name)
        log.info(
            "freed %s = %.6g +- %.3g (held at %.6g)",
            name,
            freed.fit.value[-1],
            freed.fit.standard_error[-1],
            initial[name],
        )
    final = dict(
        zip(
            current.fit.names,
            zip(current.fit.value, current.fit.standard_error, strict=True),
            strict=True,
        )
    )
    for name, record in records.items():
        if record.freed:
            records[name] = dataclasses.replace(
                record,
                value=float(final[name][0]),
                refitted_value=float(final[name][0]),
                standard_error=float(final[name][1]),
            )
    return (
        current.law,
        current.fit,
        current.residuals,
        probe,
        [records[name] for name in settings.probe],
    )


def shortening_rate(
    time_s: np.ndarray, length_m: np.ndarray, length0_m: float, window: int = 21
) -> np.ndarray:
    """Strain rate -de/dt (1/s, positive when shortening), e = ((L/L0)^2 - 1)/2, from a
    Savitzky-Golay derivative (quadratic, ``window`` samples) so data and model are
    treated alike."""
    step = float(np.median(np.diff(time_s)))
    strain = 0.5 * ((length_m / length0_m) ** 2 - 1.0)
    return -savgol_filter(strain, window, 2, deriv=1, delta=step)


def hill_curve(
    data: PapillaryData, length_model: np.ndarray | Sequence[np.ndarray] | None = None
) -> dict[str, list[float]]:
    """Peak shortening rate against afterload tension F_a/A0 for the afterloaded
    twitches (Fig 3(e)).

    ``length_model`` (one row per twitch on the data times) replaces the measured lengths."""
    area = np.pi * data.radius_m**2
    out: dict[str, list[float]] = {
        "preload_n": [],
        "tension_pa": [],
        "peak_shortening_rate_per_s": [],
    }
    for k, twitch in enumerate(data.twitches):
        if twitch.isometric:
            continue
        length = twitch.length_m if length_model is None else length_model[k]
        out["preload_n"].append(twitch.preload_n)
        out["tension_pa"].append(twitch.afterload_n / area)
        out["peak_shortening_rate_per_s"].append(
            float(np.max(shortening_rate(twitch.time_s, length, data.length_m)))
        )
    return out


def twitch_traces(result: CalibrationResult) -> list[dict[str, np.ndarray]]:
    """Measured and simulated length, force, strain and phase of every twitch on the data times."""
    residuals, sim = result.residuals, result.simulation
    assert residuals is not None and sim is not None
    traces = []
    for k, twitch in enumerate(residuals.twitches):
        length = np.interp(twitch.time_s, sim.time_s, sim.length_m[k])
        force = np.interp(twitch.time_s, sim.time_s, sim.force_n[k])
        index = np.clip(np.searchsorted(sim.time_s, twitch.time_s - 1e-12), 0, sim.time_s.size - 1)
        traces.append(
            {
                "time_s": twitch.time_s,
                "length_measured_m": twitch.length_m,
                "length_model_m": length,
                "force_measured_n": twitch.force_n,
                "force_model_n": force,
                "phase_model": sim.phase[k][index],
            }
        )
    return traces
