"""The fibre family: what the calibrated 1D fibre gets wrong about the twitches, and which
extension fixes it.

Baseline: the 1D fibre of Caruel 2013 (section 2.2, :mod:`cardiocal.reduced.fiber1d`) with the
calibrated law (``results/fiber/calibration.json``), of which the base parameters of config
``discrepancy_fiber.base_parameters`` are refitted with every extension, so that a candidate is
judged against the best baseline and the shift of those parameters shows what the extension
changes. The shipped config refits all the calibration's joint parameters and the two viscosities
it holds fixed (series mu, passive eta): a finite-difference Jacobian is one batched simulation
whatever their number, and parameters held at values that absorbed the effect during the
calibration would bias the extension's parameter. The viscosities matter most: a series viscosity
low-passes the recorded force as a transducer does, so with mu held at the config's 100 Pa s
against a muscle's 256 a second-order transducer of 5.4 ms delay was fitted as a 2.0 ms lag
explaining 19 % of the misfit (98 % with mu refitted), and a passive viscosity 2.75 times the
config's left a clean muscle 1.14 noise SDs off (within the noise with eta refitted; development
seeds 4003, 4040).

Conditions are the twitches; the series are the length and the force of each twitch, whitened by
the noise SDs estimated from the data (the pooled second-difference estimator of the
calibration). Held-out prediction (config ``heldout_folds``) pools two families of folds, both of
which keep the isometric twitches of every preload in training (a preload-dependent effect is
identified from them):
- ``afterload``: the afterloaded twitches of *every* preload split into interleaved groups by
  afterload; each fold predicts its group at both preloads (:func:`interleaved_folds`);
- ``preload``: the afterloaded twitches of one preload predicted from those of the other
  (:func:`preload_folds`).
An effect that changes the twitches' shape with the load (a strain-dependent series modulus)
shows little in the first family, where every afterload has a neighbour in training, and much in
the second (a hidden series-elastic stiffening of ~100 on two development seeds cut the
interleaved held-out error by 1-2 % and the cross-preload error by ~50 %). The
gain and its interval are reported for each family too.

The force samples about the lever's re-clamp carry no weight (config ``reclamp_guard_s``,
:func:`reclamp_weights`). The simulator treats the re-clamp as an inelastic impact
(:mod:`cardiocal.reduced.fiber1d`): the recorded force steps there from the afterload to the
clamped muscle's reaction, by the tip mass times its deceleration (a one-sample chi^2 step of 577
is 24 noise SDs, about 7 mN). Each value is continuous in the parameters, but the step's *time* is
not resolved by 1 kHz samples, so a sample next to it flips between the two values when a
parameter moves the event across the sample time: a jump of the chi^2. A fit can then rest on the
jump's edge, where one sample's side rather than the noise decides it and the Jacobian's standard
errors do not describe it: on fibre coverage seed 9101 the chi^2 steps by 577 between 0 and 0.1
standard errors above the fitted delay, whose interval misses the truth by 2.6 noise-only SEs; with
the guard the largest step within 3 SEs is 3 and the interval covers
(``benchmarks/fiber_reclamp_guard.py``). The window is placed once, from the calibrated law, so
every fit is judged on the same samples.

Candidates (zero = baseline, :mod:`cardiocal.muscle.extensions`):
- ``preload_dependent_relaxation``: relaxation starts ``delay_s_per_strain (e_ref - e_p)`` later
  at a lower preload strain e_p (the paper's suspect, Caruel 2013 section 4);
- ``series_elastic_nonlinearity``: tangent modulus Es (1 + 2 stiffening e_s) of the series element;
- ``transducer_lag``: the force transducer is first order with time constant ``lag_s``;
- ``length_dependent_activation``: binding rate |u|+ exp(sensitivity (ec - e_ref)).
Adding a candidate is adding one :class:`FiberCandidate` to :func:`fiber_candidates`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from scipy.signal import savgol_filter

from cardiocal.calibrate.fiber import parameter_units
from cardiocal.calibrate.lsq import FAILED_RESIDUAL_SDS
from cardiocal.calibrate.papillary_data import PapillaryData, Twitch, noise_sd
from cardiocal.discrepancy.candidates import Candidate, Parameter, candidate_limits, registry
from cardiocal.discrepancy.discovery import DiscoverySettings, Library, Term
from cardiocal.discrepancy.residuals import autocorrelation
from cardiocal.discrepancy.selection import (
    Analysis,
    ProblemDefaults,
    Settings,
    analyse,
    bootstrap_gain,
    heldout_gain,
)
from cardiocal.discrepancy.verdict import VerdictSettings
from cardiocal.errors import ConvergenceError, InputError
from cardiocal.muscle.batch import get_parameter, with_parameters
from cardiocal.muscle.extensions import (
    LengthDependentActivation,
    NonlinearSeriesElement,
    PreloadDependentRelaxation,
    TransducerLag,
)
from cardiocal.muscle.laws import MuscleLaw, TwitchActivation
from cardiocal.reduced.fiber1d import ISOMETRIC_RELAXATION, Fiber, Protocol, simulate_twitches
from cardiocal.units import unit_suffix


@dataclass(frozen=True)
class FiberCandidate(Candidate):
    """A candidate and how it acts on the fibre model: on the law, on the recorded force, or both.

    ``values`` maps the candidate's parameter names to per-batch arrays (one value per twitch).
    """

    def extend_law(self, law: MuscleLaw, values: Mapping[str, np.ndarray]) -> MuscleLaw:
        return law

    def record_force(
        self, time_s: np.ndarray, force_n: np.ndarray, values: Mapping[str, np.ndarray]
    ) -> np.ndarray:
        return force_n


def _activation_fields(law: MuscleLaw) -> dict[str, Any]:
    return {f.name: getattr(law.activation, f.name) for f in dataclasses.fields(TwitchActivation)}


@dataclass(frozen=True)
class PreloadRelaxationCandidate(FiberCandidate):
    """Relaxation at a low preload starts later: active duration d + delay_s_per_strain
    (e_ref - e_p) (:class:`~cardiocal.muscle.extensions.PreloadDependentRelaxation`; Caruel
    2013 section 4)."""

    reference_strain: float = 0.4

    def extend_law(self, law, values):
        activation = PreloadDependentRelaxation(
            **_activation_fields(law),
            delay_s_per_strain=values["delay_s_per_strain"],
            reference_strain=self.reference_strain,
        )
        return dataclasses.replace(law, activation=activation)


@dataclass(frozen=True)
class SeriesNonlinearityCandidate(FiberCandidate):
    """A strain-stiffening series element, W_s = Es (e_s^2/2 + stiffening e_s^3/3)
    (:class:`~cardiocal.muscle.extensions.NonlinearSeriesElement`; eq. 4 of Caruel 2013 has
    stiffening = 0)."""

    def extend_law(self, law, values):
        series = NonlinearSeriesElement(
            law.series.Es_pa, law.series.mu_pa_s, stiffening=values["stiffening"]
        )
        return dataclasses.replace(law, series=series)


@dataclass(frozen=True)
class TransducerLagCandidate(FiberCandidate):
    """The recorded force is the lever force through a first-order transducer of time constant lag_s
    (:class:`~cardiocal.muscle.extensions.TransducerLag`)."""

    def record_force(self, time_s, force_n, values):
        return TransducerLag(values["lag_s"]).record(time_s, force_n)


@dataclass(frozen=True)
class LengthActivationCandidate(FiberCandidate):
    """Binding kinetics depend on the sarcomere strain: |u|+ exp(sensitivity (ec - e_ref))
    (:class:`~cardiocal.muscle.extensions.LengthDependentActivation`)."""

    reference_strain: float = 0.4

    def extend_law(self, law, values):
        activation = LengthDependentActivation(
            **_activation_fields(law),
            sensitivity=values["sensitivity"],
            reference_strain=self.reference_strain,
        )
        return dataclasses.replace(law, activation=activation)


#: default bounds of each candidate's parameter (config
#: ``discrepancy_fiber.candidate_bounds`` overrides)
DEFAULT_BOUNDS = {
    "preload_dependent_relaxation": (-0.5, 0.5),
    "series_elastic_nonlinearity": (-60.0, 400.0),
    "transducer_lag": (0.0, 0.03),
    "length_dependent_activation": (-6.0, 6.0),
}


def fiber_candidates(
    bounds: Mapping[str, Sequence[float]] | None = None,
    reference_strain: float = 0.4,
    source: str | None = None,
    names: Sequence[str] | None = None,
) -> dict[str, FiberCandidate]:
    """The registry of fibre candidates (module docstring), with bounds from ``bounds`` where given,
    restricted to ``names`` (config ``discrepancy_fiber.candidates``; None: all)."""
    limits = candidate_limits(DEFAULT_BOUNDS, bounds, names, "discrepancy_fiber", source)
    every = cast(
        dict[str, FiberCandidate],
        registry(
            PreloadRelaxationCandidate(
                "preload_dependent_relaxation",
                "relaxation kinetics depend on the preload: the active state "
                "ends later the less the muscle is stretched by its preload",
                (
                    Parameter(
                        "delay_s_per_strain",
                        "s",
                        *limits["preload_dependent_relaxation"],
                        0.0,
                        0.05,
                    ),
                ),
                reference_strain,
            ),
            SeriesNonlinearityCandidate(
                "series_elastic_nonlinearity",
                "the series elastic element stiffens with its strain "
                "(tangent modulus Es (1 + 2 stiffening e_s))",
                (Parameter("stiffening", "1", *limits["series_elastic_nonlinearity"], 0.0, 20.0),),
            ),
            TransducerLagCandidate(
                "transducer_lag",
                "the force transducer has first-order dynamics (time constant lag_s)",
                (Parameter("lag_s", "s", *limits["transducer_lag"], 0.0, 0.002),),
            ),
            LengthActivationCandidate(
                "length_dependent_activation",
                "the binding rate of the cross-bridges depends on the "
                "sarcomere length (exp(sensitivity (ec - e_ref)))",
                (Parameter("sensitivity", "1", *limits["length_dependent_activation"], 0.0, 0.5),),
                reference_strain,
            ),
        ),
    )
    return every if names is None else {name: every[name] for name in names}


@dataclass(frozen=True)
class FiberDiscrepancySettings:
    """From config ``discrepancy_fiber`` (units in the key names)."""

    base_parameters: Mapping[str, tuple[float, float]]
    candidate_bounds: Mapping[str, tuple[float, float]]
    #: the candidates analysed (None: every one of :func:`fiber_candidates`)
    candidates: tuple[str, ...] | None = None
    reference_strain: float = 0.4
    folds: int = 2
    #: fold families pooled for held-out prediction (:data:`FOLD_FAMILIES`)
    heldout_folds: tuple[str, ...] = ("afterload", "preload")
    time_step_s: float = 1e-3
    elements: int = 1
    density_kg_m3: float = 1000.0
    #: half-width (s) of the window about each afterloaded twitch's re-clamp whose force
    #: samples carry no weight
    reclamp_guard_s: float = 0.003
    selection: Settings = Settings()

    @classmethod
    def from_config(
        cls, section: Mapping[str, Any], source: str | None = None
    ) -> FiberDiscrepancySettings:
        def pair(where: str, value: Any) -> tuple[float, float]:
            try:
                low, high = (float(v) for v in value)
            except (TypeError, ValueError):
                raise InputError(source, where, f"expected [lower, upper], got {value!r}") from None
            if not low < high:
                raise InputError(source, where, f"lower {low} not below upper {high}")
            return low, high

        base = {
            name: pair(f"discrepancy_fiber.base_parameters.{name}", v)
            for name, v in section["base_parameters"].items()
        }
        bounds = {
            name: pair(f"discrepancy_fiber.candidate_bounds.{name}", v)
            for name, v in section.get("candidate_bounds", {}).items()
        }
        families = tuple(section.get("heldout_folds", ("afterload", "preload")))
        unknown = [name for name in families if name not in FOLD_FAMILIES]
        if unknown or not families:
            raise InputError(
                source,
                "discrepancy_fiber.heldout_folds",
                f"expected a non-empty list of {sorted(FOLD_FAMILIES)}, got {list(families)}",
            )
        candidates = tuple(section["candidates"]) if "candidates" in section else None
        fiber_candidates(
            bounds, source=source, names=candidates
        )  # unknown names fail here, before any work
        return cls(
            base_parameters=base,
            candidate_bounds=bounds,
            candidates=candidates,
            reference_strain=float(section.get("reference_strain", 0.4)),
            folds=int(section.get("folds", 2)),
            heldout_folds=families,
            time_step_s=float(section["time_step_s"]),
            elements=int(section.get("elements", 1)),
            density_kg_m3=float(section.get("density_kg_m3", 1000.0)),
            reclamp_guard_s=float(section.get("reclamp_guard_s", 0.003)),
            selection=Settings(
                significance=float(section["significance"]),
                fit_top=int(section["fit_top"]),
                bootstrap_samples=int(section["bootstrap_samples"]),
                seed=int(section["seed"]),
                max_nfev=int(section.get("max_nfev", 40)),
                tolerance=float(section.get("tolerance", 1e-6)),
                min_gain_percent=float(section.get("min_gain_percent", 1.0)),
                x_scale=str(section.get("x_scale", "jac")),
                extra_starts=int(section.get("extra_starts", 2)),
                difference_step=float(section.get("difference_step", 1e-6)),
                parameter_error=str(section.get("parameter_error", "refit")),
                verdict=VerdictSettings.from_config(section, "discrepancy_fiber", source),
                discovery=DiscoverySettings.from_config(section, "discrepancy_fiber", source),
            ),
        )


def condition_name(twitch: Twitch) -> str:
    after = "isometric" if twitch.isometric else f"{twitch.afterload_n * 1e3:g} mN"
    return f"{twitch.preload_n * 1e3:g} mN/{after}"


def interleaved_folds(
    data: PapillaryData, count: int
) -> tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]:
    """Folds across afterloads at every preload (module docstring): group k holds the afterloaded
    twitches of rank k, k + count, ... (by afterload) of each preload; the isometric twitches
    always train."""
    names = [condition_name(t) for t in data.twitches]
    group = {}
    for preload in data.preloads_n:
        loaded = sorted(
            (t.afterload_n, condition_name(t))
            for t in data.twitches
            if t.preload_n == preload and not t.isometric
        )
        for rank, (_, name) in enumerate(loaded):
            group[name] = rank % count
    folds = []
    for k in range(count):
        test = tuple(n for n in names if group.get(n) == k)
        if test:
            folds.append((tuple(n for n in names if n not in test), test))
    if len(folds) < 2:
        raise InputError(
            None,
            "papillary twitches",
            f"held-out prediction needs afterloaded twitches for {count} folds at each preload",
        )
    return tuple(folds)


def preload_folds(data: PapillaryData) -> tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]:
    """Held-out prediction across preloads: fold k predicts the afterloaded twitches of preload k
    from the isometric twitches of every preload and the afterloaded twitches of the others (the
    isometric twitches stay in training: a preload-dependent effect is identified from them)."""
    names = [condition_name(t) for t in data.twitches]
    folds = []
    for preload in data.preloads_n:
        test = tuple(
            condition_name(t) for t in data.twitches if t.preload_n == preload and not t.isometric
        )
        if test:
            folds.append((tuple(n for n in names if n not in test), test))
    if len(folds) < 2:
        raise InputError(
            None,
            "papillary twitches",
            "prediction across preloads needs afterloaded twitches at two preloads",
        )
    return tuple(folds)


#: fold families of held-out prediction (module docstring), by their config name
FOLD_FAMILIES = {
    "afterload": lambda data, settings: interleaved_folds(data, settings.folds),
    "preload": lambda data, settings: preload_folds(data),
}


def heldout_folds(
    data: PapillaryData, settings: FiberDiscrepancySettings, families: Sequence[str] | None = None
) -> tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]:
    """The (train, test) folds of ``families`` (default: ``settings.heldout_folds``), pooled
    in that order."""
    return tuple(
        fold
        for name in (settings.heldout_folds if families is None else families)
        for fold in FOLD_FAMILIES[name](data, settings)
    )


def family_fold_numbers(
    data: PapillaryData, settings: FiberDiscrepancySettings
) -> dict[str, range]:
    """Where each family's folds sit among the pooled folds of :func:`heldout_folds`."""
    numbers, start = {}, 0
    for name in settings.heldout_folds:
        count = len(FOLD_FAMILIES[name](data, settings))
        numbers[name] = range(start, start + count)
        start += count
    return numbers


def reclamp_weights(
    sample_time_s: np.ndarray, simulation_time_s: np.ndarray, phase: np.ndarray, guard_s: float
) -> np.ndarray:
    """Weights (1 or 0) of one twitch's force samples: 0 within ``guard_s`` of the re-clamp.

    The re-clamp (phase (c) -> (d) of :mod:`cardiocal.reduced.fiber1d`) lies in the simulation's
    step (t_(k-1), t_k] that ends at the first sample of ``phase`` = ISOMETRIC_RELAXATION; its time
    is taken as the step's middle, so that the window holds the samples on both sides of the force
    step wherever in the step it falls. A twitch that never leaves the clamp (isometric) keeps all
    its samples (module docstring)."""
    weights = np.ones(np.size(sample_time_s))
    reclamped = np.flatnonzero(np.asarray(phase) == ISOMETRIC_RELAXATION)
    if guard_s > 0 and reclamped.size and reclamped[0] > 0:
        k = reclamped[0]
        event_s = 0.5 * (simulation_time_s[k - 1] + simulation_time_s[k])
        weights[np.abs(np.asarray(sample_time_s) - event_s) <= guard_s] = 0.0
    return weights


def series_noise_sd(data: PapillaryData) -> dict[str, float]:
    """Noise SD of every series ("<twitch> length" in mm, "<twitch> force" in mN): the median over
    the twitches of the second-difference estimate
    (:func:`~cardiocal.calibrate.papillary_data.noise_sd`), one value a channel."""
    length_sd_mm = 1e3 * float(np.median([noise_sd(t.length_m) for t in data.twitches]))
    force_sd_mn = 1e3 * float(np.median([noise_sd(t.force_n) for t in data.twitches]))
    return {
        f"{condition_name(t)} {kind}": sd
        for t in data.twitches
        for kind, sd in (("length", length_sd_mm), ("force", force_sd_mn))
    }


class FiberProblem(ProblemDefaults):
    """:class:`~cardiocal.discrepancy.selection.DiscrepancyProblem` of the papillary twitches.

    Residuals are model - data in mm (length) and mN (force), two series a twitch, the model
    linearly interpolated from its time grid to the data times; a force residual within the
    re-clamp window is 0 (``force_weights``, :func:`reclamp_weights`; the window's few samples still
    count in the RMS, which lowers it by well under 1 %). ``residuals_batch`` runs every
    (base, extension) row and every twitch in one vectorised :func:`simulate_twitches` call.
    """

    nuisance_parameters = 0

    def __init__(self, data: PapillaryData, law: MuscleLaw, settings: FiberDiscrepancySettings):
        self.data, self.law, self.settings = data, law, settings
        self.base_parameters = tuple(
            Parameter(
                name,
                parameter_units(name),
                low,
                high,
                float(get_parameter(law, name)),
                max(abs(float(get_parameter(law, name))), 1e-2 * (high - low)),
            )
            for name, (low, high) in settings.base_parameters.items()
        )
        self.candidates = fiber_candidates(
            settings.candidate_bounds, settings.reference_strain, names=settings.candidates
        )
        self.twitch = {condition_name(t): t for t in data.twitches}
        self.conditions = tuple(self.twitch)
        self.folds = heldout_folds(data, settings)
        self.noise_sd = series_noise_sd(data)
        self.fiber = Fiber(data.length_m, data.radius_m, settings.elements, settings.density_kg_m3)
        self.duration_s = max(float(t.time_s[-1]) for t in data.twitches)
        self.force_weights = self._reclamp_weights(law)

    def _protocol(self, conditions: Sequence[str], repeats: int = 1) -> Protocol:
        """The twitches of ``conditions``, ``repeats`` times over (one batch row each)."""
        twitches = [self.twitch[c] for c in conditions]
        return Protocol(
            np.tile([t.preload_n for t in twitches], repeats),
            np.tile([t.afterload_n for t in twitches], repeats),
            self.duration_s,
            self.settings.time_step_s,
        )

    def _reclamp_weights(self, law: MuscleLaw) -> dict[str, np.ndarray]:
        """:func:`reclamp_weights` of every twitch, from one simulation of ``law``
        (the calibrated one)."""
        simulation = simulate_twitches(law, self.fiber, self._protocol(self.conditions))
        guard_s = self.settings.reclamp_guard_s
        return {
            c: reclamp_weights(
                self.twitch[c].time_s, simulation.time_s, simulation.phase[k], guard_s
            )
            for k, c in enumerate(self.conditions)
        }

    witness_kind = "twitches"

    def witness(self, series: str) -> str:
        """A series' twitch ("<twitch> length" -> "<twitch>"): its length and force share the
        twitch's model error."""
        return series.rsplit(" ", 1)[0]

    def residuals(self, base, candidate, extension, conditions):
        return self.residuals_batch([(base, extension)], candidate, conditions)[0]

    def model_traces(self, rows, candidate, conditions):
        """Simulated (time_s, length_m, recorded force_n) with one row per (row, condition)."""
        P, n = len(rows), len(conditions)
        base = np.array([np.asarray(r[0], dtype=float) for r in rows]).reshape(
            P, len(self.base_parameters)
        )
        law = with_parameters(
            self.law, {p.name: np.repeat(base[:, j], n) for j, p in enumerate(self.base_parameters)}
        )
        values = {}
        if candidate is not None:
            extension = np.array([np.asarray(r[1], dtype=float) for r in rows]).reshape(
                P, candidate.size
            )
            values = {
                p.name: np.repeat(extension[:, j], n) for j, p in enumerate(candidate.parameters)
            }
            law = candidate.extend_law(law, values)
        simulation = simulate_twitches(law, self.fiber, self._protocol(conditions, P))
        force = (
            candidate.record_force(simulation.time_s, simulation.force_n, values)
            if candidate is not None
            else simulation.force_n
        )
        return simulation.time_s, simulation.length_m, force

    def residuals_batch(self, rows, candidate, conditions):
        """Residual series of every row. If the batch's Newton solve fails, the rows are run one by
        one and a failing row gets residuals of ``FAILED_RESIDUAL_SDS`` noise SDs, which the
        least-squares trust region rejects (a parameter set the simulator cannot integrate)."""
        try:
            return self._residual_rows(rows, candidate, conditions)
        except ConvergenceError:
            if len(rows) == 1:
                return [
                    {
                        name: np.full(
                            self.twitch[name.rsplit(" ", 1)[0]].time_s.size,
                            FAILED_RESIDUAL_SDS * sd,
                        )
                        for name, sd in self._series_sd(conditions)
                    }
                ]
            return [self.residuals_batch([row], candidate, conditions)[0] for row in rows]

    def _series_sd(self, conditions):
        return [
            (f"{name} {kind}", self.noise_sd[f"{name} {kind}"])
            for name in conditions
            for kind in ("length", "force")
        ]

    def _residual_rows(self, rows, candidate, conditions):
        time_s, length_m, force_n = self.model_traces(rows, candidate, conditions)
        n, out = len(conditions), []
        for p in range(len(rows)):
            series = {}
            for k, name in enumerate(conditions):
                t = self.twitch[name]
                series[f"{name} length"] = 1e3 * (
                    np.interp(t.time_s, time_s, length_m[p * n + k]) - t.length_m
                )
                series[f"{name} force"] = (
                    1e3
                    * (np.interp(t.time_s, time_s, force_n[p * n + k]) - t.force_n)
                    * self.force_weights[name]
                )
            out.append(series)
        return out


def relaxation_time_s(time_s: np.ndarray, values: np.ndarray, falling: bool) -> float:
    """Half-relaxation time: after the extremum (peak force, or minimum length of an afterloaded
    twitch), the first time the signal is back half-way from the extremum to its starting value."""
    start = float(np.median(values[:5]))
    k = int(np.argmax(values) if falling else np.argmin(values))
    half = 0.5 * (start + values[k])
    after = values[k:] - half
    crossing = (
        np.flatnonzero((after[:-1] > 0) != (after[1:] > 0))
        if falling
        else np.flatnonzero((after[:-1] < 0) != (after[1:] < 0))
    )
    if crossing.size == 0:
        return float("nan")
    i = k + int(crossing[0])
    return float(
        time_s[i] + (half - values[i]) * (time_s[i + 1] - time_s[i]) / (values[i + 1] - values[i])
    )


def relaxation_offsets_ms(
    problem: FiberProblem, series: Mapping[str, np.ndarray]
) -> dict[str, float]:
    """Model minus muscle half-relaxation time (ms) of every twitch (negative: the model relaxes
    earlier), from the force of isometric twitches and the length of afterloaded ones; the data are
    smoothed (Savitzky-Golay, 21 samples, quadratic) before the crossing is located."""
    offsets = {}
    for name in problem.conditions:
        twitch = problem.twitch[name]
        signal, key, falling = (
            (twitch.force_n * 1e3, "force", True)
            if twitch.isometric
            else (twitch.length_m * 1e3, "length", False)
        )
        model = signal + series[f"{name} {key}"]
        measured = savgol_filter(signal, 21, 2)
        offsets[name] = 1e3 * (
            relaxation_time_s(twitch.time_s, model, falling)
            - relaxation_time_s(twitch.time_s, measured, falling)
        )
    return offsets


def twitch_structure(
    problem: FiberProblem, series: Mapping[str, np.ndarray]
) -> dict[str, dict[str, float]]:
    """Residual structure of every twitch, the way the misfit is looked at by twitch and load: RMS
    of the length (um) and force (mN) residuals, each also in noise SDs of the data
    (:attr:`FiberProblem.noise_sd`, estimated from the recordings), the lag-1 autocorrelation of
    each series (about 0 +- 1/sqrt(n) for white noise, near 1 for a systematic misfit), and the
    half-relaxation offset (:func:`relaxation_offsets_ms`)."""
    offsets = relaxation_offsets_ms(problem, series)
    out = {}
    for name in problem.conditions:
        row = {}
        for kind, key, to_unit in (
            ("length", "length_rmse_um", 1e3),
            ("force", "force_rmse_mn", 1.0),
        ):
            residual = series[f"{name} {kind}"]
            rms = float(np.sqrt(np.mean(residual**2)))
            row[key] = to_unit * rms
            row[f"{kind}_rms_noise_sds"] = rms / problem.noise_sd[f"{name} {kind}"]
            row[f"{kind}_lag1_autocorrelation"] = float(autocorrelation(residual, 1)[0])
        row["relaxation_offset_ms"] = offsets[name]
        out[name] = row
    return out


@dataclass
class FiberAnalysis:
    problem: FiberProblem
    analysis: Analysis
    #: the named cause's held-out prediction per fold family (:func:`family_prediction`), empty if
    #: nothing is named
    by_family: dict[str, dict] = dataclasses.field(default_factory=dict)

    def per_twitch(self) -> list[dict]:
        """The residual structure of every twitch (:func:`twitch_structure`), before and after
        the extension."""
        fits = [("before", self.analysis.baseline)] + (
            [("after", self.analysis.extended)] if self.analysis.extended else []
        )
        structure = {label: twitch_structure(self.problem, fit.series) for label, fit in fits}
        rows = []
        for name in self.problem.conditions:
            twitch = self.problem.twitch[name]
            row = {
                "twitch": name,
                "preload_mn": twitch.preload_n * 1e3,
                "afterload_mn": None if twitch.isometric else twitch.afterload_n * 1e3,
            }
            for label, by_twitch in structure.items():
                row.update({f"{key}_{label}": value for key, value in by_twitch[name].items()})
            rows.append(row)
        return rows

    def what_is_wrong(self) -> str:
        """The baseline's misfit in words: the relaxation offset at each preload and its size
        against the noise."""
        rows = self.per_twitch()
        diagnostics = self.analysis.diagnostics_before
        parts = []
        for preload in sorted({r["preload_mn"] for r in rows}):
            offsets = [
                r["relaxation_offset_ms_before"]
                for r in rows
                if r["preload_mn"] == preload and np.isfinite(r["relaxation_offset_ms_before"])
            ]
            if offsets:
                mean = float(np.mean(offsets))
                if abs(mean) < 1.0:
                    parts.append(
                        f"at the {preload:g} mN preload the model relaxes within 1 ms of the muscle"
                    )
                else:
                    parts.append(
                        f"at the {preload:g} mN preload the model relaxes "
                        f"{abs(mean):.0f} ms {'earlier' if mean < 0 else 'later'} than the muscle"
                    )
        misfit = f"the baseline misfit is {diagnostics.reduced_chi2:.2g} times the noise variance"
        return "; ".join(parts + [misfit]) if parts else misfit

    def parameter_changes(self, threshold_sds: float = 3.0) -> list[dict]:
        """What the extension changes in the other parameters: the refitted base parameters whose
        shift (extended - baseline) exceeds ``threshold_sds`` combined standard errors
        sqrt(se_b^2 + se_e^2), largest relative change first (``relative_change`` None from 0)."""
        rows = []
        for row in self.analysis.base_parameter_shift():
            shift = row["extended"] - row["baseline"]
            se = float(np.hypot(row["baseline_se"], row["extended_se"]))
            if shift != 0 and (se == 0 or abs(shift) > threshold_sds * se):
                relative = shift / abs(row["baseline"]) if row["baseline"] else None
                rows.append(
                    {**row, "shift_sds": shift / se if se else None, "relative_change": relative}
                )
        return sorted(
            rows,
            key=lambda r: (
                -abs(r["relative_change"]) if r["relative_change"] is not None else -np.inf
            ),
        )

    def sentence(self) -> str:
        """What is wrong, the verdict in words (:meth:`Analysis.verdict_words`), and for a named or
        partial cause its parameter, the held-out gain and what it changes in the
        base parameters."""
        a = self.analysis
        text = f"{self.what_is_wrong()}; {a.verdict_words()}"
        if a.extended is None:
            return text + "."
        (parameter,) = a.extension_parameters()
        assert a.gain_ci95 is not None
        low, high = a.gain_ci95
        text += (
            f"; {parameter['name']} = {parameter['value']:.4g}"
            f"{unit_suffix(parameter['units'])}, 95 % interval {parameter['ci95'][0]:.4g} to "
            f"{parameter['ci95'][1]:.4g} "
            f"({a.extended.uncertainty_label}; noise only ± {parameter['standard_error']:.2g}), "
            "and modelling it cuts the held-out error beyond the parameters' "
            f"error by {a.gain_percent:.0f} % (95 % CI {low:.0f} to {high:.0f} %)"
        )
        if "preload" in self.by_family:
            text += (
                f", by {self.by_family['preload']['gain_percent']:.0f} % "
                "predicting the afterloaded twitches of the other preload"
            )
        moves = [
            f"{r['name']}{' moves' if k == 0 else ''} from {r['baseline']:.3g} to "
            f"{r['extended']:.3g}{unit_suffix(r['units'])}"
            for k, r in enumerate(self.parameter_changes()[:2])
        ]
        if moves:
            text += "; once it is modelled, " + " and ".join(moves)
        return text + "."

    def as_dict(self) -> dict:
        payload = self.analysis.as_dict()
        payload.update(
            sentence=self.sentence(),
            what_is_wrong=self.what_is_wrong(),
            twitches=self.per_twitch(),
            folds=[
                {"train": list(train), "test": list(test)} for train, test in self.problem.folds
            ],
            noise_sd={
                "length_mm": self.problem.noise_sd[f"{self.problem.conditions[0]} length"],
                "force_mn": self.problem.noise_sd[f"{self.problem.conditions[0]} force"],
            },
            candidates={
                name: {
                    "meaning": c.meaning,
                    "parameters": [dataclasses.asdict(p) for p in c.parameters],
                }
                for name, c in self.problem.candidates.items()
            },
            time_step_s=self.problem.settings.time_step_s,
            parameter_changes=self.parameter_changes(),
            heldout_by_family=self.by_family,
        )
        return payload


#: centres (s after the stimulus) of the Gaussian time bumps of the discovery
#: library, and their width
LIBRARY_BUMPS_S = (0.05, 0.1, 0.15, 0.2, 0.3)
LIBRARY_BUMP_WIDTH_S = 0.03


def discovery_library(problem: FiberProblem, series: Mapping[str, np.ndarray]) -> Library:
    """The fibre's library of correction terms (:mod:`cardiocal.discrepancy.discovery`) on the model
    traces (data + residual), each channel with its own coefficients: the model signal itself, the
    signal times the twitch's place in the recording (0 first, 1 last: a rundown or a drift),
    the signal times the preload (over the largest), the shortening velocity v = -dL/dt and
    v |v| (a linear and a quadratic viscosity), the other channel (a series compliance, a force
    cross-talk), the rate of the signal (a sensor lag), the signal's square (a sensor
    nonlinearity), and Gaussian bumps in the time since the stimulus (an active-state time course
    that differs), at :data:`LIBRARY_BUMPS_S`."""
    order = {
        name: k / max(len(problem.conditions) - 1, 1) for k, name in enumerate(problem.conditions)
    }
    top_preload = max(t.preload_n for t in problem.twitch.values())
    terms: list[Term] = []
    for channel, unit, other, other_unit in (
        ("force", "mN", "length", "mm"),
        ("length", "mm", "force", "mN"),
    ):
        terms += [
            Term(f"{channel}: signal", f"the {channel} itself (a gain error)", "1"),
            Term(
                f"{channel}: signal x order",
                f"the {channel} times the twitch's place in the recording (a rundown or drift)",
                "1",
            ),
            Term(
                f"{channel}: signal x preload",
                f"the {channel} times the preload over the largest preload",
                "1",
            ),
            Term(
                f"{channel}: velocity",
                f"the shortening velocity (a linear viscosity) in the {channel}",
                f"{unit} s/mm",
            ),
            Term(
                f"{channel}: velocity |velocity|",
                "the shortening velocity times its magnitude (a "
                f"quadratic viscosity) in the {channel}",
                f"{unit} s^2/mm^2",
            ),
            Term(
                f"{channel}: {other}",
                f"the {other} in the {channel} (a compliance or cross-talk)",
                f"{unit}/{other_unit}",
            ),
            Term(
                f"{channel}: rate",
                f"the rate of the {channel} (a sensor lag, negative coefficient)",
                "s",
            ),
            Term(
                f"{channel}: signal squared",
                f"the square of the {channel} (a sensor nonlinearity)",
                f"1/{unit}",
            ),
        ]
        terms += [
            Term(
                f"{channel}: bump {c:g} s",
                f"a bump of the {channel} {c:g} s after the stimulus (an active-state time course)",
                unit,
            )
            for c in LIBRARY_BUMPS_S
        ]
    values, condition = {}, {}
    for name in problem.conditions:
        twitch = problem.twitch[name]
        t = twitch.time_s
        length_mm = 1e3 * twitch.length_m + series[f"{name} length"]
        force_mn = 1e3 * twitch.force_n + series[f"{name} force"]
        velocity = -np.gradient(length_mm, t)
        bumps = [np.exp(-0.5 * ((t - c) / LIBRARY_BUMP_WIDTH_S) ** 2) for c in LIBRARY_BUMPS_S]
        preload = twitch.preload_n / top_preload
        for channel, signal, other_signal in (
            ("force", force_mn, length_mm - length_mm[0]),
            ("length", length_mm - length_mm[0], force_mn),
        ):
            columns = [
                signal,
                signal * order[name],
                signal * preload,
                velocity,
                velocity * np.abs(velocity),
                other_signal,
                np.gradient(signal, t),
                signal**2,
            ]
            own = np.column_stack(columns + bumps)
            block = np.zeros((t.size, len(terms)))
            start = 0 if channel == "force" else len(terms) // 2
            block[:, start : start + own.shape[1]] = own
            values[f"{name} {channel}"] = block
            condition[f"{name} {channel}"] = name
    return Library(tuple(terms), values, condition)


def analyse_fiber(
    data: PapillaryData, law: MuscleLaw, settings: FiberDiscrepancySettings
) -> FiberAnalysis:
    """The method of :func:`cardiocal.discrepancy.selection.analyse` on the fibre family."""
    problem = FiberProblem(data, law, settings)
    analysis = analyse(
        problem, settings.selection, library=lambda series: discovery_library(problem, series)
    )
    by_family = (
        {
            name: family_prediction(problem, analysis, settings, name)
            for name in settings.heldout_folds
        }
        if analysis.has_extension
        else {}
    )
    return FiberAnalysis(problem, analysis, by_family)


def family_prediction(
    problem: FiberProblem, analysis: Analysis, settings: FiberDiscrepancySettings, family: str
) -> dict:
    """Held-out RMSE of the baseline and of the named extension on the folds of one family
    (:data:`FOLD_FAMILIES`), raw and beyond the fitted parameters' error, the gain
    (:func:`~cardiocal.discrepancy.selection.heldout_gain`) and its bootstrap 95 % interval: the
    pooled gain that chose the cause, broken down (e.g. ``preload``: predicting the other
    preload). The pooled folds are the families' folds in ``settings.heldout_folds`` order, so the
    family's series are sliced out of the held-out predictions the analysis made
    (no fit is repeated)."""
    numbers = family_fold_numbers(problem.data, settings)[family]
    before = analysis.baseline_heldout.of_folds(numbers)
    assert analysis.extended_heldout is not None
    after = analysis.extended_heldout.of_folds(numbers)
    low, high = bootstrap_gain(
        before,
        after,
        settings.selection.bootstrap_samples,
        settings.selection.seed,
        problem.witness,
    )
    return {
        "folds": [
            {"train": list(train), "test": list(test)}
            for train, test in (problem.folds[i] for i in numbers)
        ],
        "baseline_heldout_rmse": before.rmse,
        "extended_heldout_rmse": after.rmse,
        "baseline_adjusted_rms": before.adjusted_rms,
        "extended_adjusted_rms": after.adjusted_rms,
        "gain_percent": heldout_gain(before, after),
        "raw_gain_percent": 100 * (1 - after.rmse / before.rmse),
        "gain_ci95": [low, high],
    }
