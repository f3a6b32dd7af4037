"""Hidden effects for the fibre discrepancy stage, written independently of the stage.

A seeded case is *another muscle* with *one effect* (or none), recorded with the papillary
protocol of :mod:`cardiocal.synth.papillary` (an isometric twitch then afterloaded twitches at
fractions of its peak, at each preload) and written as ``twitches.csv`` and ``specimen.yaml`` in
the documented formats (data/raw/README.md). The truth is the paper's model (Caruel 2013, the
simulator :func:`cardiocal.reduced.fiber1d.simulate_twitches` and the components of
:mod:`cardiocal.muscle.laws`) plus the effect, in functional forms of this module's own (nothing
here comes from the stage's candidates), on a finer discretisation than the stage's
(:data:`TRUTH_DISCRETISATION`: 2 elements, 0.125 ms, against 1 element and 1 ms). The stage is
never handed this law: a case is read back and calibrated as a user's data would be.

The muscle (:func:`draw_muscle`), per seed, log-uniform in a range around the paper's Fig 3
values (C0 = C2 = 9e4 Pa, C1 = C3 = 4e-3, eta = mu = 100 Pa s, Es = 5e6 Pa, alpha_r = 0.12 s) or,
where the paper gives none, around the shipped truth's (:data:`MUSCLE_RANGES`):
- the parameters the calibration holds fixed: Es in 3-8 MPa and eta, mu in 30-300 Pa s (a factor
  1.6-3 either side: series compliance and viscosity are the least constrained parameters of a
  preparation); the passive exponents C1, C3 from the paper's 4e-3 (a nearly linear law) to 0.4
  (then the fibre-direction stiffness at a preload stretch of 1.3 is 1.7 times its linearisation),
  with C0, C2 scaled by 4e-3 / C1 so that the small-strain stiffness C0 C1 stays within a factor
  0.6-1.6 of the paper's;
- the calibrated ones within about 30 % of the shipped truth's (k0, sigma0, the n0 and m0 knots,
  the activation): a specimen of the same kind, another animal.

Effects (:data:`KINDS`; the draw cycles through them, ``KINDS[seed % 8]``), magnitudes in
:data:`EFFECT_RANGES`:
- ``preload_dependent_relaxation`` (:class:`PreloadSlowedRelaxation`): at a low preload *force*
  the active state lasts longer and releases slower, by a Hill (saturating) fraction of the
  preload, s(F_p) = 1 / (1 + (F_p / F_half)^4): duration d + D s, release rate k_rs / (1 + r s);
- ``series_elastic_nonlinearity`` (:class:`ExponentialSeries`):
  W_s = Es (exp(b e_s) - 1 - b e_s) / b^2, a tangent modulus Es exp(b e_s);
- ``transducer_lag`` (:class:`SecondOrderTransducer`): a two-pole force sensor
  w_n^2 / (s^2 + 2 zeta w_n s + w_n^2), discretised by ``scipy.signal.cont2discrete``;
- ``length_dependent_activation`` (:class:`HillLengthActivation`): binding scaled by a Hill
  function of the sarcomere stretch, H(lambda_c) / H(lambda_top),
  H = lambda^n / (lambda^n + lambda_50^n);
and three effects that are *not* candidates of the stage:
- ``nonlinear_viscosity`` (:class:`QuadraticDragLaw`): a passive drag quadratic in the strain rate,
  (q / 2) k dC/dt |dC/dt| added to the viscous stress;
- ``stimulus_variability``: the stimulus strength (the binding rate) of every twitch scaled by
  exp(sigma z), z standard normal (:class:`ScaledStimulus`);
- ``force_rundown``: the functional cross-bridges (k0, sigma0) decline linearly with the twitch's
  place in the recording sequence, by a fraction R over the recording.
Twitches are recorded in blocks by preload (the order of the preloads drawn), each block's
isometric twitch first (its peak sets the afterloads) and its afterloaded twitches in a drawn
order; the rows of ``twitches.csv`` are in recording order. Specimen, preloads, sample rate and
noise are the shipped protocol's (the ``papillary`` section of data/truth/truth.yaml).

Coverage cases (``linear_relaxation_delay``, :class:`LinearDurationDelay`; not in ``KINDS``)
write the preload-dependent relaxation in the stage's own linear form, so that the stated interval
of its parameter can be checked against a truth in its terms.

:meth:`HiddenEffect.equivalent` gives, for the candidates' physics, the effect's size in terms a
simpler law of the same physics would have (a delay per unit preload strain, a small-strain
stiffening slope, a low-frequency delay, a log-sensitivity to the sarcomere strain), so that a
test can judge whether a fitted parameter is plausible.

Seeds: :data:`DEVELOPMENT_SEEDS` (0-99) are for developing the generator and tuning the stage (the
effect ranges were set on seeds 1-13); :data:`EVALUATION_SEEDS` (9300-9363, 8 a kind) are kept for
the confusion tables of a frozen method. Seeds 1000-1007, 2000-2025, 3000-3063, 4000-4063,
5000-5063 and 6000-6063 are development seeds too: the stage was tuned on them, so they do not
test it blind.
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
import yaml
from scipy import signal

from cardiocal.io import atomic_path
from cardiocal.muscle.config import law_from_config
from cardiocal.muscle.laws import (
    MuscleLaw,
    ReducedKinematics,
    TwitchActivation,
    TwitchContext,
    column,
)
from cardiocal.reduced.fiber1d import Fiber, Protocol, passive_stretch, simulate_twitches

CANDIDATE_KINDS = (
    "preload_dependent_relaxation",
    "series_elastic_nonlinearity",
    "transducer_lag",
    "length_dependent_activation",
)
OUT_OF_LIST_KINDS = ("nonlinear_viscosity", "stimulus_variability", "force_rundown")
KINDS = ("none", *CANDIDATE_KINDS, *OUT_OF_LIST_KINDS)
DEVELOPMENT_SEEDS = range(0, 100)
EVALUATION_SEEDS = range(9300, 9300 + 8 * len(KINDS))
#: the coverage study's kind (:class:`LinearDurationDelay`), outside ``KINDS`` so that the
#: confusion seeds' draws do not depend on it
COVERAGE_KINDS = ("linear_relaxation_delay",)


@dataclass(frozen=True)
class Discretisation:
    """Elements along the fibre and the implicit time step of a simulation."""

    elements: int
    time_step_s: float


#: the truth's fibre: finer in space and time than the stage's (1 element, 1 ms)
TRUTH_DISCRETISATION = Discretisation(elements=2, time_step_s=1.25e-4)


@dataclass(frozen=True)
class Signal:
    """The recorded protocol: afterloads as fractions of (isometric peak - preload),
    record length."""

    afterload_fractions: tuple[float, ...]
    duration_s: float


#: the shipped protocol (data/truth/truth.yaml ``papillary``)
FULL_SIGNAL = Signal((0.15, 0.3, 0.45, 0.6, 0.8), 0.5)
#: a short one for the default suite: three afterloads a preload, 0.4 s
SHORT_SIGNAL = Signal((0.2, 0.5, 0.8), 0.4)

#: name -> (low, high) of the log-uniform draw of the muscle (module docstring); the passive
#: entries ``C0_stiffness_factor`` / ``C2_stiffness_factor`` scale C0 C1 / C2 C3 against the paper's
MUSCLE_RANGES: dict[str, tuple[float, float]] = {
    "passive.C1": (4.0e-3, 0.4),
    "passive.C3": (4.0e-3, 0.4),
    "C0_stiffness_factor": (0.6, 1.6),
    "C2_stiffness_factor": (0.6, 1.6),
    "passive.eta_pa_s": (30.0, 300.0),
    "series.Es_pa": (3.0e6, 8.0e6),
    "series.mu_pa_s": (30.0, 300.0),
    "crossbridge.k0_pa": (4.5e4, 8.0e4),
    "crossbridge.sigma0_pa": (1.8e4, 3.2e4),
    "crossbridge.n0[1]": (0.42, 0.68),
    "relaxation.alpha_r_s": (0.09, 0.16),
    "relaxation.m0[0]": (1.4, 2.2),
    "activation.k_atp_per_s": (19.0, 32.0),
    "activation.k_rs_per_s": (13.0, 24.0),
    "activation.onset_s": (0.008, 0.016),
    "activation.duration_s": (0.11, 0.15),
}
PAPER_PASSIVE = {"C0_pa": 9.0e4, "C1": 4.0e-3, "C2_pa": 9.0e4, "C3": 4.0e-3}
N0_STRAIN = (0.0, 0.2, 0.4)
M0_STRAIN = (0.15, 0.4)
RAMP_S = 0.002

#: kind -> {parameter: (low, high)}, uniform
EFFECT_RANGES: dict[str, dict[str, tuple[float, float]]] = {
    # coverage cases: 0.05-0.2 s more activation per unit of preload strain below 0.3 (the shipped
    # truth's preload-dependent relaxation is 0.12 s per strain over its two preloads)
    "linear_relaxation_delay": {"delay_s_per_strain": (0.05, 0.2)},
    # 12-40 ms longer activation at zero preload, release 20-40 % slower; half effect at 4.5-6.5 mN
    "preload_dependent_relaxation": {
        "delay_s": (0.012, 0.040),
        "rate_slowing": (0.2, 0.4),
        "half_preload_mn": (4.5, 6.5),
    },
    # tangent modulus Es exp(b e_s) ~ Es + b S: 1.5-8 times Es at the series strain of a twitch's
    # peak (0.003-0.012); even so the twitches move by only 1-5 noise SDs
    "series_elastic_nonlinearity": {"exponent": (150.0, 350.0)},
    # a 25-60 Hz sensor, damping 0.6-1 (low-frequency delay 2 zeta / w_n of 3-13 ms)
    "transducer_lag": {"natural_frequency_hz": (25.0, 60.0), "damping_ratio": (0.6, 1.0)},
    # Hill exponent 6-12 of the sarcomere stretch, half-activation at a stretch of 1.1-1.2: binding
    # at the strain 0.15 is 45-70 % of that at 0.4
    "length_dependent_activation": {"hill_exponent": (6.0, 12.0), "half_stretch": (1.1, 1.2)},
    # at the fastest shortening (dC/dt ~ 6 /s) 25-100 % of the paper's linear viscous stress
    # (eta = 100 Pa s): the length of a lightly loaded twitch moves by tens of noise SDs
    "nonlinear_viscosity": {"drag_pa_s2": (4.0, 16.0)},
    # stimulus strength varying by 4-10 % (SD) from twitch to twitch
    "stimulus_variability": {"sd": (0.04, 0.10)},
    # 5-15 % of the active force lost over the recording
    "force_rundown": {"fraction": (0.05, 0.15)},
}


def _rng(seed: int, stream: int) -> np.random.Generator:
    """Independent streams of one seed: 0 muscle, 1 effect, 2 recording order, 3 per-twitch
    draws, 4 noise."""
    return np.random.default_rng([seed, stream])


def draw_muscle(seed: int) -> dict[str, Any]:
    """The base law of seed ``seed`` as a ``law`` config mapping
    (:func:`cardiocal.muscle.config.law_from_config`)."""
    rng = _rng(seed, 0)
    value = {
        name: float(np.exp(rng.uniform(np.log(low), np.log(high))))
        for name, (low, high) in MUSCLE_RANGES.items()
    }
    n0_first = float(rng.uniform(0.0, 0.08))
    C1, C3 = value["passive.C1"], value["passive.C3"]
    return {
        "passive": {
            "C0_pa": PAPER_PASSIVE["C0_pa"]
            * PAPER_PASSIVE["C1"]
            / C1
            * value["C0_stiffness_factor"],
            "C1": C1,
            "C2_pa": PAPER_PASSIVE["C2_pa"]
            * PAPER_PASSIVE["C3"]
            / C3
            * value["C2_stiffness_factor"],
            "C3": C3,
            "eta_pa_s": value["passive.eta_pa_s"],
        },
        "series": {"Es_pa": value["series.Es_pa"], "mu_pa_s": value["series.mu_pa_s"]},
        "crossbridge": {
            "k0_pa": value["crossbridge.k0_pa"],
            "sigma0_pa": value["crossbridge.sigma0_pa"],
            "n0": {"strain": list(N0_STRAIN), "value": [n0_first, value["crossbridge.n0[1]"], 1.0]},
        },
        "relaxation": {
            "alpha_r_s": value["relaxation.alpha_r_s"],
            "m0": {"strain": list(M0_STRAIN), "value": [value["relaxation.m0[0]"], 1.0]},
        },
        "activation": {
            name: value[f"activation.{name}"]
            for name in ("k_atp_per_s", "k_rs_per_s", "onset_s", "duration_s")
        }
        | {"ramp_s": RAMP_S},
    }


def hill_fraction(x: np.ndarray, half: float, exponent: float) -> np.ndarray:
    """x^n / (x^n + half^n) for x >= 0."""
    ratio = (np.asarray(x, dtype=float) / half) ** exponent
    return ratio / (1.0 + ratio)


@dataclass(frozen=True)
class PreloadSlowedRelaxation:
    """Relaxation later and slower at a low preload force F_p, saturating (module docstring):

    d(F_p) = d + delay_s s(F_p),  k_rs(F_p) = k_rs / (1 + rate_slowing s(F_p)),
    s(F_p) = 1 - F_p^4 / (F_p^4 + F_half^4),

    applied to the chemical input u(t) of the paper's activation (Caruel 2013 eq. 3, ``base``).
    """

    base: TwitchActivation
    delay_s: float
    rate_slowing: float
    half_preload_n: float
    exponent: float = 4.0

    def low_preload_fraction(self, preload_n: np.ndarray) -> np.ndarray:
        return 1.0 - hill_fraction(preload_n, self.half_preload_n, self.exponent)

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        s = self.low_preload_fraction(context.preload_n)
        slowed = dataclasses.replace(
            self.base,
            duration_s=np.asarray(self.base.duration_s, dtype=float) + self.delay_s * s,
            k_rs_per_s=np.asarray(self.base.k_rs_per_s, dtype=float)
            / (1.0 + self.rate_slowing * s),
        )
        return slowed.rates(time_s, context, ec)


@dataclass(frozen=True)
class LinearDurationDelay:
    """The active state lasts longer in proportion to how much less the preload stretches the
    muscle than a reference does (coverage cases: :func:`draw_effect` of kind
    ``linear_relaxation_delay``):

    d(e_p) = d + delay_s_per_strain (e_0 - e_p),  e_p the Green-Lagrange preload strain,

    applied to the paper's activation (``base``). It is the stage's candidate physics on purpose,
    so that a coverage study has the truth in the parameter's own terms."""

    base: TwitchActivation
    delay_s_per_strain: float
    reference_strain: float = 0.3

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        extra = self.delay_s_per_strain * (
            self.reference_strain - np.asarray(context.preload_strain, dtype=float)
        )
        return dataclasses.replace(
            self.base, duration_s=np.asarray(self.base.duration_s, dtype=float) + extra
        ).rates(time_s, context, ec)


@dataclass(frozen=True)
class HillLengthActivation:
    """Binding rate scaled by a Hill function of the sarcomere stretch lambda_c = sqrt(1 + 2 ec):

    |u|+ a(ec),  a = H(lambda_c) / H(lambda_top),  H(lambda) = lambda^n / (lambda^n + lambda_50^n),

    normalised at the stretch ``top_strain`` where the Frank-Starling fraction n0 saturates. With
    d ln H / d lambda = n (1 - H) / lambda and d lambda / d ec = 1 / lambda,
    d|u|+/dec = |u|+ n (1 - H) / lambda_c^2.
    """

    base: TwitchActivation
    hill_exponent: float
    half_stretch: float
    top_strain: float = N0_STRAIN[-1]

    def log_sensitivity(self, ec: np.ndarray) -> np.ndarray:
        """d ln a / d ec."""
        stretch2 = 1.0 + 2.0 * np.asarray(ec, dtype=float)
        return (
            self.hill_exponent
            * (1.0 - hill_fraction(np.sqrt(stretch2), self.half_stretch, self.hill_exponent))
            / stretch2
        )

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        u_plus, u_minus, _, _ = self.base.rates(time_s, context, ec)
        top = hill_fraction(
            np.sqrt(1.0 + 2.0 * self.top_strain), self.half_stretch, self.hill_exponent
        )
        factor = hill_fraction(np.sqrt(1.0 + 2.0 * ec), self.half_stretch, self.hill_exponent) / top
        bound = u_plus * factor
        return bound, u_minus, bound * self.log_sensitivity(ec), 0.0


@dataclass(frozen=True)
class ScaledStimulus:
    """A stimulus of per-twitch strength: |u|+ scaled by ``gain`` (one value a batch member)."""

    base: TwitchActivation
    gain: np.ndarray

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        u_plus, u_minus, _, _ = self.base.rates(time_s, context, ec)
        return u_plus * column(self.gain), u_minus, 0.0, 0.0


@dataclass(frozen=True)
class ExponentialSeries:
    """Series element of exponential energy in e_s = (e - ec) / (1 + 2 ec):

    W_s = Es (exp(b e_s) - 1 - b e_s) / b^2,  dW_s/de_s = Es (exp(b e_s) - 1) / b,
    tangent Es exp(b e_s),

    with Caruel 2013 eq. (4): tau_c + mu dec/dt = S = -dW_s/dec = (dW_s/de_s)(1 + 2e) / (1 + 2ec)^2
    (b -> 0 is the paper's linear element).
    """

    Es_pa: Any
    mu_pa_s: Any
    exponent: float

    def _strain(self, e, ec):
        return (e - ec) / (1.0 + 2.0 * ec)

    def energy(self, e, ec):
        b, es = self.exponent, self._strain(e, ec)
        return column(self.Es_pa) * (np.expm1(b * es) - b * es) / b**2

    def stress(self, e, ec):
        """S(e, ec) and its partial derivatives dS/de, dS/dec."""
        Es, b = column(self.Es_pa), self.exponent
        es = self._strain(e, ec)
        first = Es * np.expm1(b * es) / b
        second = Es * np.exp(b * es)
        a, c = 1.0 + 2.0 * e, 1.0 + 2.0 * ec
        S = first * a / c**2
        dS_de = second * a / c**3 + 2.0 * first / c**2
        dS_dec = -second * a**2 / c**4 - 4.0 * first * a / c**3
        return S, dS_de, dS_dec


@dataclass(frozen=True)
class QuadraticDragLaw(MuscleLaw):
    """The paper's law with a passive drag quadratic in the strain rate added to its viscous stress:

    eta q(C) dC/dt / 2 + drag q(C) dC/dt |dC/dt| / 2   (drag in Pa s^2).
    """

    drag_pa_s2: float = 0.0

    def viscous_stress(self, kinematics: ReducedKinematics, C, C_dot):
        stress, d_C, d_C_dot = super().viscous_stress(kinematics, C, C_dot)
        q, dq = kinematics.viscous_factor(C)
        speed = np.abs(C_dot)
        return (
            stress + 0.5 * self.drag_pa_s2 * q * C_dot * speed,
            d_C + 0.5 * self.drag_pa_s2 * dq * C_dot * speed,
            d_C_dot + self.drag_pa_s2 * q * speed,
        )


@dataclass(frozen=True)
class SecondOrderTransducer:
    """Two-pole force sensor w_n^2 / (s^2 + 2 zeta w_n s + w_n^2) at rest at the first sample,
    discretised on the simulation's grid by the bilinear transform
    (``scipy.signal.cont2discrete``)."""

    natural_frequency_hz: float
    damping_ratio: float

    @property
    def low_frequency_delay_s(self) -> float:
        """Group delay at zero frequency, 2 zeta / w_n."""
        return 2.0 * self.damping_ratio / (2.0 * np.pi * self.natural_frequency_hz)

    def record(self, time_s: np.ndarray, force: np.ndarray) -> np.ndarray:
        omega = 2.0 * np.pi * self.natural_frequency_hz
        numerator, denominator, _ = signal.cont2discrete(
            ([omega**2], [1.0, 2.0 * self.damping_ratio * omega, omega**2]),
            float(time_s[1] - time_s[0]),
            method="bilinear",
        )
        b, a = np.ravel(numerator), np.ravel(denominator)
        force = np.atleast_2d(force)
        recorded, _ = signal.lfilter(
            b, a, force, axis=-1, zi=signal.lfilter_zi(b, a)[None, :] * force[:, :1]
        )
        return recorded


@dataclass(frozen=True)
class HiddenEffect:
    """One drawn effect: its kind (:data:`KINDS`) and parameters (:data:`EFFECT_RANGES`)."""

    kind: str
    parameters: Mapping[str, float] = field(default_factory=dict)

    def law(self, base: MuscleLaw, place: np.ndarray, gains: np.ndarray) -> MuscleLaw:
        """The truth's law for a batch of twitches: ``place`` is each one's position in the
        recording in [0, 1], ``gains`` its stimulus strength (used by ``stimulus_variability``)."""
        p = self.parameters
        if self.kind == "preload_dependent_relaxation":
            activation = PreloadSlowedRelaxation(
                cast(TwitchActivation, base.activation),
                p["delay_s"],
                p["rate_slowing"],
                p["half_preload_mn"] * 1e-3,
            )
            return dataclasses.replace(base, activation=activation)
        if self.kind == "linear_relaxation_delay":
            return dataclasses.replace(
                base,
                activation=LinearDurationDelay(
                    cast(TwitchActivation, base.activation), p["delay_s_per_strain"]
                ),
            )
        if self.kind == "series_elastic_nonlinearity":
            return dataclasses.replace(
                base,
                series=ExponentialSeries(base.series.Es_pa, base.series.mu_pa_s, p["exponent"]),  # type: ignore[arg-type]  # duck-typed series
            )
        if self.kind == "length_dependent_activation":
            return dataclasses.replace(
                base,
                activation=HillLengthActivation(
                    cast(TwitchActivation, base.activation), p["hill_exponent"], p["half_stretch"]
                ),
            )
        if self.kind == "nonlinear_viscosity":
            return QuadraticDragLaw(
                **{f.name: getattr(base, f.name) for f in dataclasses.fields(MuscleLaw)},
                drag_pa_s2=p["drag_pa_s2"],
            )
        if self.kind == "stimulus_variability":
            return dataclasses.replace(
                base, activation=ScaledStimulus(cast(TwitchActivation, base.activation), gains)
            )
        if self.kind == "force_rundown":
            left = 1.0 - p["fraction"] * np.asarray(place, dtype=float)
            crossbridge = dataclasses.replace(
                base.crossbridge,
                k0_pa=base.crossbridge.k0_pa * left,
                sigma0_pa=base.crossbridge.sigma0_pa * left,
            )
            return dataclasses.replace(base, crossbridge=crossbridge)
        return base

    def record(self, time_s: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """The force the transducer records."""
        if self.kind == "transducer_lag":
            return SecondOrderTransducer(
                self.parameters["natural_frequency_hz"], self.parameters["damping_ratio"]
            ).record(time_s, force_n)
        return force_n

    def equivalent(self, base: MuscleLaw, fiber: Fiber, preloads_n: np.ndarray) -> dict[str, float]:
        """The effect's size as a simpler law of the same physics would have it (module docstring);
        empty for ``none`` and the effects that are not candidates' physics."""
        p = self.parameters
        if self.kind == "preload_dependent_relaxation":
            strain = 0.5 * (
                passive_stretch(base, fiber, np.asarray(preloads_n, dtype=float)) ** 2 - 1.0
            )
            shape = PreloadSlowedRelaxation(
                cast(TwitchActivation, base.activation),
                p["delay_s"],
                p["rate_slowing"],
                p["half_preload_mn"] * 1e-3,
            )
            delay = p["delay_s"] * shape.low_preload_fraction(np.asarray(preloads_n, dtype=float))
            high, low = int(np.argmax(preloads_n)), int(np.argmin(preloads_n))
            return {
                "delay_per_strain_s": float(
                    (delay[low] - delay[high]) / (strain[high] - strain[low])
                )
            }
        if self.kind == "linear_relaxation_delay":
            return {"delay_per_strain_s": p["delay_s_per_strain"]}
        if self.kind == "series_elastic_nonlinearity":
            return {"tangent_slope": p["exponent"]}
        if self.kind == "transducer_lag":
            return {
                "delay_s": SecondOrderTransducer(
                    p["natural_frequency_hz"], p["damping_ratio"]
                ).low_frequency_delay_s
            }
        if self.kind == "length_dependent_activation":
            strain = 0.5 * (
                passive_stretch(base, fiber, np.array([float(np.max(preloads_n))])) ** 2 - 1.0
            )
            return {
                "log_sensitivity": float(
                    HillLengthActivation(
                        cast(TwitchActivation, base.activation),
                        p["hill_exponent"],
                        p["half_stretch"],
                    ).log_sensitivity(strain)[0]
                )
            }
        return {}


def draw_effect(seed: int, kind: str | None = None) -> HiddenEffect:
    """The effect of seed ``seed``: kind ``KINDS[seed % 8]`` unless given, parameters uniform in
    their ranges."""
    kind = KINDS[seed % len(KINDS)] if kind is None else kind
    if kind not in KINDS + COVERAGE_KINDS:
        raise ValueError(f"unknown hidden effect {kind!r}; known: {', '.join(KINDS)}")
    rng = _rng(seed, 1)
    return HiddenEffect(
        kind,
        {
            name: float(rng.uniform(low, high))
            for name, (low, high) in EFFECT_RANGES.get(kind, {}).items()
        },
    )


@dataclass(frozen=True)
class HiddenCase:
    """Everything a case's files are written from."""

    seed: int
    law: dict[str, Any]  # the muscle's base law, config form
    effect: HiddenEffect
    specimen: dict[str, float]
    preloads_n: tuple[float, ...]  # in recording order
    #: (preload index, afterload fraction index or None for the isometric twitch) in recording order
    order: tuple[tuple[int, int | None], ...]
    signal: Signal
    sample_rate_hz: float
    noise: dict[str, float]
    density_kg_m3: float
    discretisation: Discretisation = TRUTH_DISCRETISATION

    @property
    def fiber(self) -> Fiber:
        return Fiber(
            self.specimen["length_mm"] * 1e-3,
            self.specimen["radius_mm"] * 1e-3,
            self.discretisation.elements,
            self.density_kg_m3,
        )

    def base_law(self) -> MuscleLaw:
        return law_from_config(self.law, None, f"hidden case {self.seed}")

    def truth(self) -> dict[str, Any]:
        """The case's truth in words and numbers (for reports; never given to the stage)."""
        return {
            "kind": self.effect.kind,
            "parameters": dict(self.effect.parameters),
            "equivalent": self.effect.equivalent(
                self.base_law(), self.fiber, np.array(self.preloads_n)
            ),
            "law": self.law,
        }


def draw_case(
    seed: int, section: Mapping[str, Any], signal_: Signal = FULL_SIGNAL, kind: str | None = None
) -> HiddenCase:
    """The case of ``seed``: its muscle, its effect, the protocol of ``section`` (the ``papillary``
    section of data/truth/truth.yaml: specimen, preloads, sample rate, noise) with ``signal_``."""
    rng = _rng(seed, 2)
    preloads = [float(v) * 1e-3 for v in section["preloads_mn"].values()]
    order = []
    for p in range(len(preloads)):
        order += [(p, None)] + [
            (p, int(k)) for k in rng.permutation(len(signal_.afterload_fractions))
        ]
    return HiddenCase(
        seed=seed,
        law=draw_muscle(seed),
        effect=draw_effect(seed, kind),
        specimen={key: float(value) for key, value in section["specimen"].items()},
        preloads_n=tuple(float(v) for v in rng.permutation(preloads)),
        order=tuple(order),
        signal=signal_,
        sample_rate_hz=float(section["sample_rate_hz"]),
        noise={key: float(value) for key, value in section["noise"].items()},
        density_kg_m3=float(section["density_kg_m3"]),
    )


@dataclass(frozen=True)
class Recording:
    """Noise-free recorded twitches in recording order, on the truth's grid."""

    preload_n: np.ndarray
    afterload_n: np.ndarray
    time_s: np.ndarray
    length_m: np.ndarray
    force_n: np.ndarray


def record_protocol(
    law_of: Callable[[np.ndarray], MuscleLaw],
    record: Callable[[np.ndarray, np.ndarray], np.ndarray],
    fiber: Fiber,
    preloads_n: Sequence[float],
    order: Sequence[tuple[int, int | None]],
    signal_: Signal,
    time_step_s: float,
) -> Recording:
    """The protocol recorded in ``order``: the isometric twitches first give each preload's peak,
    from which the afterloads are set (rounded to 0.1 mN, as written), then every
    twitch is recorded.

    ``law_of(members)`` is the law of the twitches at those places of the recording,
    ``record(time_s, force_n)`` the force the transducer records (rows of twitches)."""

    def run(members: np.ndarray, preload: np.ndarray, afterload: np.ndarray):
        simulation = simulate_twitches(
            law_of(members), fiber, Protocol(preload, afterload, signal_.duration_s, time_step_s)
        )
        return simulation, record(simulation.time_s, simulation.force_n)

    isometric = np.array([k for k, (_, fraction) in enumerate(order) if fraction is None])
    _, iso_force = run(
        isometric,
        np.array([preloads_n[order[k][0]] for k in isometric]),
        np.full(isometric.size, np.inf),
    )
    peak = {order[k][0]: float(iso_force[i].max()) for i, k in enumerate(isometric)}
    preload = np.array([preloads_n[p] for p, _ in order])
    afterload = np.array(
        [
            np.inf
            if f is None
            else np.round(
                (preloads_n[p] + signal_.afterload_fractions[f] * (peak[p] - preloads_n[p])) * 1e4
            )
            / 1e4
            for p, f in order
        ]
    )
    simulation, force = run(np.arange(len(order)), preload, afterload)
    return Recording(preload, afterload, simulation.time_s, simulation.length_m, force)


def simulate_case(case: HiddenCase) -> Recording:
    """The case's noise-free recording (:func:`record_protocol` with the effect's law
    and transducer)."""
    n = len(case.order)
    place = np.arange(n) / max(n - 1, 1)
    gains = np.exp(case.effect.parameters.get("sd", 0.0) * _rng(case.seed, 3).standard_normal(n))
    base = case.base_law()
    return record_protocol(
        lambda members: case.effect.law(base, place[members], gains[members]),
        case.effect.record,
        case.fiber,
        case.preloads_n,
        case.order,
        case.signal,
        case.discretisation.time_step_s,
    )


def write_recording(
    folder: Path,
    recording: Recording,
    specimen: Mapping[str, float],
    noise: Mapping[str, float],
    sample_rate_hz: float,
    rng: np.random.Generator,
    title: str,
) -> list[Path]:
    """Write ``twitches.csv`` (rows in the recording's order) and ``specimen.yaml`` into ``folder``:
    the recording sampled at ``sample_rate_hz`` with Gaussian noise of SDs ``noise``
    (``length_sd_mm``, ``force_sd_mn``) on length and force."""
    every = int(round(1.0 / (sample_rate_hz * float(recording.time_s[1] - recording.time_s[0]))))
    sampled = recording.time_s[::every]
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, yaml_path = folder / "twitches.csv", folder / "specimen.yaml"
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["preload_mn", "afterload_mn", "time_s", "length_mm", "force_mn"])
        for b in range(recording.preload_n.size):
            length = recording.length_m[b, ::every] * 1e3 + rng.normal(
                0.0, noise["length_sd_mm"], sampled.size
            )
            force = recording.force_n[b, ::every] * 1e3 + rng.normal(
                0.0, noise["force_sd_mn"], sampled.size
            )
            after = recording.afterload_n[b]
            after_text = f"{after * 1e3:.1f}" if np.isfinite(after) else ""
            for t, length_mm, force_mn in zip(sampled, length, force, strict=True):
                writer.writerow(
                    [
                        f"{recording.preload_n[b] * 1e3:.1f}",
                        after_text,
                        f"{t:.4f}",
                        f"{length_mm:.5f}",
                        f"{force_mn:.3f}",
                    ]
                )
    with atomic_path(yaml_path) as tmp:
        tmp.write_text(
            f"# Papillary-muscle specimen ({title})\n"
            + yaml.safe_dump({k: float(v) for k, v in specimen.items()}, sort_keys=False)
        )
    return [csv_path, yaml_path]


def write_case(case: HiddenCase, folder: Path) -> list[Path]:
    """Write the case's files into ``folder`` (:func:`write_recording` of :func:`simulate_case`)."""
    return write_recording(
        folder,
        simulate_case(case),
        case.specimen,
        case.noise,
        case.sample_rate_hz,
        _rng(case.seed, 4),
        f"hidden-effect case, seed {case.seed}",
    )
