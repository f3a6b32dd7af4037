"""The 0D family: what the calibrated 0D ventricle gets wrong about a pressure-volume recording,
and which extension fixes it.

Baseline: the 0D ventricle of Caruel 2013 (section 2.1, :mod:`cardiocal.reduced.cavity0d`) with
the fibre calibration's muscle law, calibrated on the recording (:mod:`cardiocal.calibrate.cavity`,
``results/cavity0d/pv_calibration.json``); the parameters of config
``discrepancy_cavity0d.base_parameters`` (names of :data:`cardiocal.calibrate.cavity.PARAMETERS`,
bounds from ``cavity0d.calibration.bounds``) are refitted with every extension, from the
calibration's values, so that a candidate is judged against the best baseline and their shift
shows what the extension changes. The measurement model is the calibration's: the catheter
volume is the cavity's plus an offset that drifts linearly, the pressure is the cavity's.

Conditions are the beats of the recording (beat k holds the samples k periods after
``first_beat_s``; beat 0 the samples before it); held-out prediction (config ``folds``) predicts
every ``folds``-th beat from the others. One steady recording holds one loading condition, so the
folds test the model against fresh noise and the drift, not against a new preload: a misfit that
repeats in every beat is found, an effect that shows only when the loading changes is not (a
vena-cava occlusion series would be the recording for that). Each beat is cut into
``witness_windows`` windows of the cycle; a series is one channel (pressure in Pa, volume in mL)
of one window of one beat. The windows are the witnesses of model error
(:func:`~cardiocal.discrepancy.selection.witness_covariance`): a periodic model's error repeats in
every beat, so beats are not independent witnesses of it, whereas different parts of the cycle
(filling, the atrial kick, isovolumic contraction, ejection, relaxation) carry their own errors.
The intervals are cluster-robust over the windows, Student's t with windows - 1 degrees of freedom.

The simulations take the config's time step and a tighter periodic tolerance
(``discrepancy_cavity0d.steady_tolerance``, against the forward run's 1e-4): a fit's
finite-difference Jacobian is taken by runs whose number of beats to the steady state may differ,
and a tolerance of 1e-4 puts a step of up to 1e-4 of the volume between them. Every run starts its
arteries at the distal pressure of the start's periodic beat (one forward run at the config's
tolerance) and takes a Newton step on the distal Windkessel's slow mode after every beat
(``accelerate`` of :func:`cardiocal.reduced.cavity0d.simulate_cycles`): the distal time constant
Rd Cd can be several beats (6 s on a development case), and the plain iteration then needed over
150 beats to 1e-7; accelerated, 12-16 beats reach 1e-6, within 0.02 Pa of the periodic state for
Rd Cd = 6.6 s.

Candidates (zero = baseline, :data:`DEFAULT_BOUNDS`):
- ``pericardial_restraint``: a pericardial sac, P_ext = k ((V - V_f) / V_f)^2 above the free
  volume V_f = V_ref (1 + free_volume_shift), V_ref of config
  ``cavity0d.pericardial_restraint.free_volume_m3``
  (:class:`~cardiocal.reduced.cavity0d.PericardialRestraint`; with the free volume fixed at V_ref a
  sac that bites at a smaller volume was left unexplained in 4 of 8 evaluation cases);
- ``mitral_regurgitation``: the closed mitral valve leaks back, Q = G_reg (Pv - Pat)
  (:class:`~cardiocal.reduced.cavity0d.Valves`);
- ``viscous_wall``: the wall's passive viscosity is higher, eta + added_viscosity_pa_s in the
  viscous stress eta C_t (1 + 2 C^-6) of the passive law.
Adding a candidate is adding one :class:`CavityCandidate` to :func:`cavity_candidates`.
For ``unexplained`` and ``partial`` verdicts the discovery regresses the remaining misfit on the
terms of :func:`discovery_library` (a gain, a timing shift, a cross-talk, a drifting gain, the
atrial contraction's level and timing): a hypothesis for what the model misses.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from cardiocal.calibrate.cavity import PARAMETERS, model_beat, predicted
from cardiocal.calibrate.lsq import FAILED_RESIDUAL_SDS
from cardiocal.calibrate.papillary_data import noise_sd
from cardiocal.calibrate.pv_data import PVRecording
from cardiocal.discrepancy.candidates import Candidate, Parameter, candidate_limits, registry
from cardiocal.discrepancy.discovery import DiscoverySettings, Library, Term
from cardiocal.discrepancy.selection import Analysis, ProblemDefaults, Settings, analyse
from cardiocal.discrepancy.verdict import VerdictSettings
from cardiocal.errors import ConvergenceError, InputError
from cardiocal.muscle.batch import get_parameter, with_parameters
from cardiocal.muscle.laws import MuscleLaw
from cardiocal.units import unit_suffix

#: the units of each PV-calibration parameter (:data:`cardiocal.calibrate.cavity.PARAMETERS`)
PARAMETER_UNITS = {
    "sigma0_pa": "Pa",
    "passive_scale": "1",
    "circulation.Rp_pa_s_m3": "Pa s/m3",
    "circulation.Cp_m3_per_pa": "m3/Pa",
    "circulation.Rd_pa_s_m3": "Pa s/m3",
    "circulation.Cd_m3_per_pa": "m3/Pa",
    "atrial_pressure_scale": "1",
    "pericardial_restraint.stiffness_pa": "Pa",
    "pericardial_restraint.free_volume_m3": "m3",
    "volume_drift_m3_per_s": "m3/s",
    "parallel_conductance_m3": "m3",
}
#: volume series are in mL (m3 x 1e6), pressure series in Pa
ML_PER_M3 = 1e6


@dataclass(frozen=True)
class CavityCandidate(Candidate):
    """A candidate and how it acts on the 0D model: on the config section it is built from, on the
    muscle law, or on the calibration parameters
    (:data:`~cardiocal.calibrate.cavity.PARAMETERS`)."""

    def extend(
        self,
        section: Mapping[str, Any],
        law: MuscleLaw,
        values: dict[str, float],
        extension: np.ndarray,
    ) -> tuple[Mapping[str, Any], MuscleLaw, dict[str, float]]:
        return section, law, values


@dataclass(frozen=True)
class PericardialRestraintCandidate(CavityCandidate):
    """P_ext = stiffness_pa ((V - V_f) / V_f)^2 above V_f = V_ref (1 + free_volume_shift), V_ref the
    config's ``cavity0d.pericardial_restraint.free_volume_m3``
    (:class:`~cardiocal.reduced.cavity0d.PericardialRestraint`). With no stiffness the free volume
    does nothing: any shift is the baseline."""

    def extend(self, section, law, values, extension):
        reference = float(values["pericardial_restraint.free_volume_m3"])
        return (
            section,
            law,
            {
                **values,
                "pericardial_restraint.stiffness_pa": float(extension[0]),
                "pericardial_restraint.free_volume_m3": reference * (1.0 + float(extension[1])),
            },
        )


@dataclass(frozen=True)
class MitralRegurgitationCandidate(CavityCandidate):
    """The closed mitral valve passes G_reg max(Pv - Pat, 0) back to the atrium
    (:class:`~cardiocal.reduced.cavity0d.Valves`)."""

    def extend(self, section, law, values, extension):
        valves = {
            **section["valves"],
            "mitral_regurgitant_conductance_m3_per_pa_s": float(extension[0]),
        }
        return {**section, "valves": valves}, law, values


@dataclass(frozen=True)
class ViscousWallCandidate(CavityCandidate):
    """The passive viscosity eta of the wall's viscous stress eta C_t (1 + 2 C^-6) is
    eta + added_viscosity_pa_s."""

    def extend(self, section, law, values, extension):
        eta = float(get_parameter(law, "passive.eta_pa_s"))
        return (
            section,
            with_parameters(law, {"passive.eta_pa_s": eta + float(extension[0])}),
            values,
        )


#: default bounds of each candidate's parameter (config
#: ``discrepancy_cavity0d.candidate_bounds`` overrides)
DEFAULT_BOUNDS = {
    "pericardial_restraint": (0.0, 5.0e4),
    "mitral_regurgitation": (0.0, 1.0e-8),
    "viscous_wall": (0.0, 5.0e3),
}


def cavity_candidates(
    bounds: Mapping[str, Sequence[float]] | None = None,
    source: str | None = None,
    names: Sequence[str] | None = None,
    free_volume_shift: tuple[float, float] = (-0.4, 0.4),
) -> dict[str, CavityCandidate]:
    """The registry of 0D candidates (module docstring), with bounds from ``bounds`` where given,
    restricted to ``names`` (config ``discrepancy_cavity0d.candidates``; None: all), the
    restraint's free volume shifted within ``free_volume_shift`` of the config's (config
    ``discrepancy_cavity0d.free_volume_shift_bounds``). Unknown names, an empty list and bounds
    that do not hold 0 raise a one-line InputError."""
    limits = candidate_limits(DEFAULT_BOUNDS, bounds, names, "discrepancy_cavity0d", source)
    every = cast(
        dict[str, CavityCandidate],
        registry(
            PericardialRestraintCandidate(
                "pericardial_restraint",
                "a pericardial sac restrains filling: an external pressure "
                "stiffness_pa ((V - V_f)/V_f)^2 above its free volume V_f "
                "(the config's, shifted by free_volume_shift)",
                (
                    Parameter("stiffness_pa", "Pa", *limits["pericardial_restraint"], 0.0, 1.0e3),
                    Parameter("free_volume_shift", "1", *free_volume_shift, 0.0, 0.05),
                ),
            ),
            MitralRegurgitationCandidate(
                "mitral_regurgitation",
                "the closed mitral valve leaks: a back-flow G_reg (Pv - Pat) into the "
                "atrium whenever the ventricular pressure exceeds the atrial",
                (
                    Parameter(
                        "regurgitant_conductance_m3_per_pa_s",
                        "m3/(Pa s)",
                        *limits["mitral_regurgitation"],
                        0.0,
                        1.0e-9,
                    ),
                ),
            ),
            ViscousWallCandidate(
                "viscous_wall",
                "the wall is more viscous: an added passive "
                "viscosity in the viscous stress eta C_t (1 + 2 C^-6)",
                (Parameter("added_viscosity_pa_s", "Pa s", *limits["viscous_wall"], 0.0, 1.0e3),),
            ),
        ),
    )
    return every if names is None else {name: every[name] for name in names}


@dataclass(frozen=True)
class CavityDiscrepancySettings:
    """From config ``discrepancy_cavity0d`` (bounds of the base parameters from
    ``cavity0d.calibration.bounds``)."""

    base_parameters: Mapping[str, tuple[float, float]]
    candidate_bounds: Mapping[str, tuple[float, float]]
    candidates: tuple[str, ...] | None = None
    folds: int = 2
    witness_windows: int = 8
    #: [lower, upper] of the pericardial restraint's free-volume shift (a fraction of the config's)
    free_volume_shift_bounds: tuple[float, float] = (-0.4, 0.4)
    steady_tolerance: float = 1e-6
    max_cycles: int = 120
    selection: Settings = Settings()

    @classmethod
    def from_config(
        cls, section: Mapping[str, Any], cavity: Mapping[str, Any], source: str | None = None
    ) -> CavityDiscrepancySettings:
        key = "discrepancy_cavity0d"
        names = list(section["base_parameters"])
        bounds = cavity["calibration"]["bounds"]
        for name in names:
            if name not in PARAMETERS:
                raise InputError(
                    source,
                    f"{key}.base_parameters",
                    f"{name!r} is not a parameter of the PV-loop "
                    f"calibration (known: {', '.join(PARAMETERS)})",
                )
            if name not in bounds:
                raise InputError(
                    source,
                    "cavity0d.calibration.bounds",
                    f"no bounds for {name!r}, which {key}.base_parameters refits",
                )
        if not names or len(set(names)) != len(names):
            raise InputError(
                source,
                f"{key}.base_parameters",
                f"expected a non-empty list of distinct names, got {names}",
            )
        candidate_bounds = {}
        for name, value in section.get("candidate_bounds", {}).items():
            low, high = (float(v) for v in value)
            candidate_bounds[name] = (low, high)
        candidates = tuple(section["candidates"])
        low, high = (float(v) for v in section["free_volume_shift_bounds"])
        if not low < 0.0 < high or low <= -1.0:
            raise InputError(
                source,
                f"{key}.free_volume_shift_bounds",
                f"[{low:g}, {high:g}] must hold 0 (the config's free volume) and stay above -1",
            )
        cavity_candidates(candidate_bounds, source, candidates, (low, high))
        folds, windows = int(section["folds"]), int(section["witness_windows"])
        if windows < 3:
            raise InputError(
                source,
                f"{key}.witness_windows",
                f"at least 3 windows are needed for the cluster-robust intervals, got {windows}",
            )
        return cls(
            base_parameters={
                name: (float(bounds[name][0]), float(bounds[name][1])) for name in names
            },
            candidate_bounds=candidate_bounds,
            candidates=candidates,
            folds=folds,
            witness_windows=windows,
            free_volume_shift_bounds=(low, high),
            steady_tolerance=float(section["steady_tolerance"]),
            max_cycles=int(section["max_cycles"]),
            selection=Settings(
                significance=float(section["significance"]),
                fit_top=int(section["fit_top"]),
                bootstrap_samples=int(section["bootstrap_samples"]),
                seed=int(section["seed"]),
                max_nfev=int(section["max_nfev"]),
                tolerance=float(section["tolerance"]),
                min_gain_percent=float(section["min_gain_percent"]),
                x_scale=str(section["x_scale"]),
                extra_starts=int(section["extra_starts"]),
                start_backtracking=int(section["start_backtracking"]),
                difference_step=float(section["difference_step"]),
                parameter_error=str(section["parameter_error"]),
                verdict=VerdictSettings.from_config(section, key, source),
                discovery=DiscoverySettings.from_config(section, key, source),
            ),
        )


class CavityProblem(ProblemDefaults):
    """:class:`~cardiocal.discrepancy.selection.DiscrepancyProblem` of a pressure-volume recording
    (module docstring). ``start`` holds every calibration parameter's value (the PV calibration's
    fitted ones, the config's for the rest); residuals are model - data, pressure in Pa,
    volume in mL."""

    nuisance_parameters = 0
    witness_kind = "windows of the cardiac cycle"

    def __init__(
        self,
        recording: PVRecording,
        cavity: Mapping[str, Any],
        law: MuscleLaw,
        start: Mapping[str, float],
        settings: CavityDiscrepancySettings,
    ):
        self.recording, self.law, self.settings, self.start = recording, law, settings, dict(start)
        warm = model_beat(
            cavity, law, recording.period_s, self.start
        )  # the forward run's tolerance
        self.cavity = {
            **cavity,
            "steady_tolerance": settings.steady_tolerance,
            "max_cycles": settings.max_cycles,
            "initial_arterial_pressure_pa": float(warm.distal_pressure_pa[0]),
        }
        self.base_parameters = tuple(
            Parameter(
                name,
                PARAMETER_UNITS[name],
                low,
                high,
                float(start[name]),
                max(abs(float(start[name])), 1e-2 * (high - low)),
            )
            for name, (low, high) in settings.base_parameters.items()
        )
        self.candidates = cavity_candidates(
            settings.candidate_bounds,
            names=settings.candidates,
            free_volume_shift=settings.free_volume_shift_bounds,
        )
        period = recording.period_s
        beat = np.floor((recording.time_s - recording.first_beat_s) / period).astype(int) + 1
        window = np.minimum(
            (recording.beat_time_s() / period * settings.witness_windows).astype(int),
            settings.witness_windows - 1,
        )
        self.window_edges_s = np.linspace(0.0, period, settings.witness_windows + 1)
        self.indices: dict[str, dict[str, np.ndarray]] = {}
        for b in np.unique(beat):
            in_beat = {
                f"w{w}": np.flatnonzero((beat == b) & (window == w))
                for w in range(settings.witness_windows)
            }
            self.indices[f"beat {b}"] = {w: k for w, k in in_beat.items() if k.size}
        self.conditions = tuple(self.indices)
        if len(self.conditions) < settings.folds:
            raise InputError(
                recording.path,
                "time_s",
                f"{len(self.conditions)} beats are too few for {settings.folds} held-out folds",
            )
        self.folds = tuple(
            (
                tuple(c for k, c in enumerate(self.conditions) if k % settings.folds != f),
                tuple(c for k, c in enumerate(self.conditions) if k % settings.folds == f),
            )
            for f in range(settings.folds)
        )
        self.pressure_noise_sd_pa = noise_sd(recording.pressure_pa)
        self.volume_noise_sd_ml = ML_PER_M3 * noise_sd(recording.volume_m3)
        self.noise_sd = {
            f"{c} {w} {kind}": sd
            for c, windows in self.indices.items()
            for w in windows
            for kind, sd in (
                ("pressure", self.pressure_noise_sd_pa),
                ("volume", self.volume_noise_sd_ml),
            )
        }

    def witness(self, series: str) -> str:
        """A series' window of the cycle ("beat 3 w2 pressure" -> "w2")."""
        return series.split(" ")[2]

    def values_of(self, base: np.ndarray) -> dict[str, float]:
        return {
            **self.start,
            **{p.name: float(v) for p, v in zip(self.base_parameters, base, strict=True)},
        }

    def prediction(self, base: np.ndarray, candidate: Candidate | None, extension: np.ndarray):
        """The model's (pressure_pa, catheter volume_m3) at every sample, and its periodic beat."""
        section: Mapping[str, Any] = self.cavity
        law, values = self.law, self.values_of(base)
        if candidate is not None:
            section, law, values = cast(CavityCandidate, candidate).extend(
                section, law, values, np.asarray(extension, dtype=float)
            )
        beat = model_beat(section, law, self.recording.period_s, values, accelerate=True)
        pressure, volume = predicted(beat, self.recording, values)
        return pressure, volume, beat

    def residuals(self, base, candidate, extension, conditions):
        """Model - data of every window of ``conditions``; a parameter set whose simulation does not
        converge gets residuals of ``FAILED_RESIDUAL_SDS`` noise SDs, which the trust
        region rejects."""
        try:
            pressure, volume, _ = self.prediction(base, candidate, extension)
            r_p = pressure - self.recording.pressure_pa
            r_v = ML_PER_M3 * (volume - self.recording.volume_m3)
        except ConvergenceError:
            r_p = np.full(
                self.recording.time_s.size, FAILED_RESIDUAL_SDS * self.pressure_noise_sd_pa
            )
            r_v = np.full(self.recording.time_s.size, FAILED_RESIDUAL_SDS * self.volume_noise_sd_ml)
        series = {}
        for c in conditions:
            for w, k in self.indices[c].items():
                series[f"{c} {w} pressure"] = r_p[k]
                series[f"{c} {w} volume"] = r_v[k]
        return series

    def residuals_batch(self, rows, candidate, conditions):
        return [self.residuals(base, candidate, extension, conditions) for base, extension in rows]


def window_structure(problem: CavityProblem, series: Mapping[str, np.ndarray]) -> list[dict]:
    """The residual of every window of the cycle, pooled over the beats: its time span, the mean
    and RMS of the pressure (Pa) and volume (mL) residuals (model - data), each RMS also
    in noise SDs."""
    rows = []
    for k in range(problem.settings.witness_windows):
        w = f"w{k}"
        row: dict[str, Any] = {
            "window": w,
            "start_s": float(problem.window_edges_s[k]),
            "end_s": float(problem.window_edges_s[k + 1]),
        }
        for kind, unit, sd in (
            ("pressure", "pa", problem.pressure_noise_sd_pa),
            ("volume", "ml", problem.volume_noise_sd_ml),
        ):
            pooled = [r for name, r in series.items() if name.endswith(f" {w} {kind}")]
            values = np.concatenate(pooled) if pooled else np.zeros(0)
            rms = float(np.sqrt(np.mean(values**2))) if values.size else float("nan")
            row[f"{kind}_mean_{unit}"] = float(np.mean(values)) if values.size else float("nan")
            row[f"{kind}_rms_{unit}"] = rms
            row[f"{kind}_rms_noise_sds"] = rms / sd
        rows.append(row)
    return rows


@dataclass
class CavityAnalysis:
    problem: CavityProblem
    analysis: Analysis

    def per_window(self) -> list[dict]:
        """:func:`window_structure` before and after the extension (keys suffixed
        _before, _after)."""
        fits = [("before", self.analysis.baseline)] + (
            [("after", self.analysis.extended)] if self.analysis.extended else []
        )
        tables = {label: window_structure(self.problem, fit.series) for label, fit in fits}
        rows = []
        for k, base in enumerate(tables["before"]):
            row = {key: base[key] for key in ("window", "start_s", "end_s")}
            for label, table in tables.items():
                row.update(
                    {f"{key}_{label}": value for key, value in table[k].items() if key not in row}
                )
            rows.append(row)
        return rows

    def what_is_wrong(self) -> str:
        """The baseline's misfit in words: its size against the noise and the window of the cycle
        where each channel misses most, with the sign (model above or below the recording)."""
        rows = self.per_window()
        text = (
            f"the baseline misfit is {self.analysis.diagnostics_before.reduced_chi2:.3g} "
            "times the noise variance"
        )
        parts = []
        for kind, unit, scale in (("pressure", "Pa", 1.0), ("volume", "mL", 1.0)):
            worst = max(rows, key=lambda r: r[f"{kind}_rms_noise_sds_before"])
            mean = worst[f"{kind}_mean_{unit.lower()}_before"] * scale
            parts.append(
                f"the {kind} most between {worst['start_s']:.2f} and {worst['end_s']:.2f} s of the "
                f"beat ({worst[f'{kind}_rms_noise_sds_before']:.2g} noise SDs RMS, the model "
                f"{abs(mean):.3g} {unit} {'above' if mean > 0 else 'below'} the recording on "
                "average)"
            )
        return text + "; it misses " + " and ".join(parts)

    def sentence(self) -> str:
        """What is wrong, the verdict in words, and for a named or partial cause its parameter and
        the held-out gain."""
        a = self.analysis
        text = f"{self.what_is_wrong()}; {a.verdict_words()}"
        if a.extended is None:
            return text + "."
        assert a.gain_ci95 is not None
        low, high = a.gain_ci95
        values = "; ".join(
            f"{p['name']} = {p['value']:.4g}{unit_suffix(p['units'])}, 95 % interval "
            f"{p['ci95'][0]:.4g} to {p['ci95'][1]:.4g} (noise only ± {p['standard_error']:.2g})"
            for p in a.extension_parameters()
        )
        return text + (
            f"; {values} ({a.extended.uncertainty_label}), and modelling it "
            "cuts the held-out error beyond the parameters' "
            f"error by {a.gain_percent:.0f} % (95 % CI {low:.0f} to {high:.0f} %)."
        )

    def as_dict(self) -> dict:
        p = self.problem
        payload = self.analysis.as_dict()
        payload.update(
            sentence=self.sentence(),
            what_is_wrong=self.what_is_wrong(),
            windows=self.per_window(),
            folds=[{"train": list(train), "test": list(test)} for train, test in p.folds],
            noise_sd={"pressure_pa": p.pressure_noise_sd_pa, "volume_ml": p.volume_noise_sd_ml},
            candidates={
                name: {
                    "meaning": c.meaning,
                    "parameters": [dataclasses.asdict(q) for q in c.parameters],
                }
                for name, c in p.candidates.items()
            },
            time_step_s=float(p.cavity["time_step_s"]),
            steady_tolerance=p.settings.steady_tolerance,
        )
        return payload


def discovery_library(problem: CavityProblem, series: Mapping[str, np.ndarray]) -> Library:
    """The 0D family's library of correction terms (:mod:`cardiocal.discrepancy.discovery`) on the
    model traces (data + residual) less their mean over the recording (so that a gain scales the
    loop, not its offset), each channel with its own coefficients: the signal itself (a gain
    error), its rate (a timing shift or a sensor lag), the other channel (a cross-talk, a
    compliance), the signal times the time in the recording (a drifting gain), and the shape of the
    atrial pressure curve (config ``cavity0d.atrial_pressure``, scaled to the period) and its rate
    (the atrial contraction's level and timing: a kick earlier or later than the curve has it).
    No term is a free function of the time in the beat: a basis of bumps fits any periodic misfit
    and names nothing."""
    units = {"pressure": "Pa", "volume": "mL"}
    atrial = problem.cavity["atrial_pressure"]
    period = problem.recording.period_s
    knots = np.asarray(atrial["time_s"], dtype=float) * period / float(atrial["time_s"][-1])
    t = problem.recording.time_s
    tau = problem.recording.beat_time_s()
    curve = np.interp(tau, knots, np.asarray(atrial["pressure_pa"], dtype=float))
    curve = curve - curve.mean()
    curve_rate = np.interp(
        tau,
        knots[:-1] + 0.5 * np.diff(knots),
        np.diff(np.asarray(atrial["pressure_pa"], dtype=float)) / np.diff(knots),
        period=period,
    )
    terms: list[Term] = []
    for channel, other in (("pressure", "volume"), ("volume", "pressure")):
        unit, other_unit = units[channel], units[other]
        terms += [
            Term(f"{channel}: signal", f"the {channel} itself (a gain error)", "1"),
            Term(
                f"{channel}: rate",
                f"the rate of the {channel} (a timing shift or a sensor lag, negative: late)",
                "s",
            ),
            Term(
                f"{channel}: {other}",
                f"the {other} in the {channel} (a cross-talk or a compliance)",
                f"{unit}/{other_unit}",
            ),
            Term(
                f"{channel}: signal x time",
                f"the {channel} times the time in the recording "
                "over its duration (a drifting gain)",
                "1",
            ),
            Term(
                f"{channel}: atrial curve",
                "the shape of the atrial pressure curve in the "
                f"{channel} (the atrial contraction's level)",
                f"{unit}/Pa",
            ),
            Term(
                f"{channel}: atrial rate",
                "the rate of the atrial pressure curve in the "
                f"{channel} (the atrial contraction earlier or later)",
                f"{unit} s/Pa",
            ),
        ]
    per_channel = len(terms) // 2
    full = {
        "pressure": problem.recording.pressure_pa.copy(),
        "volume": ML_PER_M3 * problem.recording.volume_m3,
    }
    for name, residual in series.items():
        parts = name.split(" ")
        full[parts[3]][problem.indices[f"{parts[0]} {parts[1]}"][parts[2]]] += residual
    full = {kind: values - values.mean() for kind, values in full.items()}
    rates = {kind: np.gradient(values, t) for kind, values in full.items()}
    duration = float(t[-1] - t[0])
    values, condition_of = {}, {}
    for name in series:
        parts = name.split(" ")
        condition, window, kind = f"{parts[0]} {parts[1]}", parts[2], parts[3]
        k = problem.indices[condition][window]
        other = "volume" if kind == "pressure" else "pressure"
        own = np.column_stack(
            [
                full[kind][k],
                rates[kind][k],
                full[other][k],
                full[kind][k] * (t[k] - t[0]) / duration,
                curve[k],
                curve_rate[k],
            ]
        )
        block = np.zeros((k.size, len(terms)))
        offset = 0 if kind == "pressure" else per_channel
        block[:, offset : offset + own.shape[1]] = own
        values[name] = block
        condition_of[name] = condition
    return Library(tuple(terms), values, condition_of)


def analyse_cavity(
    recording: PVRecording,
    cavity: Mapping[str, Any],
    law: MuscleLaw,
    start: Mapping[str, float],
    settings: CavityDiscrepancySettings,
) -> CavityAnalysis:
    """The method of :func:`cardiocal.discrepancy.selection.analyse` on the 0D family."""
    problem = CavityProblem(recording, cavity, law, start, settings)
    return CavityAnalysis(
        problem,
        analyse(
            problem, settings.selection, library=lambda series: discovery_library(problem, series)
        ),
    )
