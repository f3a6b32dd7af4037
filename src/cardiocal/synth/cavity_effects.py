"""Hidden effects for the 0D discrepancy stage, written independently of the stage.

A seeded case is *another ventricle* with *one effect* (or none), recorded by a conductance
catheter and written as ``loop.csv`` and ``subject.yaml`` in the documented format
(data/raw/README.md, section pv). The truth is integrated by the independent event-driven code of
:mod:`cardiocal.synth.cavity_truth` (adaptive Radau, exact valve events, against the stage's
fixed-step BDF2 with piecewise-linear valves), with the effect in a functional form of its own:
nothing here comes from the stage's candidates (:mod:`cardiocal.discrepancy.cavity0d`).

The ventricle (:func:`draw_case`), per seed: the model's muscle law (config ``fiber.law``: the 0D
model takes its muscle from the fibre calibration, whose own hidden-effect tests are the fibre
family's) with sigma0 and the passive law's scale drawn log-uniform within a factor 1.25 of the
config's, each Windkessel resistance and compliance and the atrial pressure level likewise, the
geometry and valves of config ``cavity0d``. The catheter's parallel conductance, its drift and the
first stimulus are drawn; the noise is the shipped phantom's (40 Pa, 0.3 mL).

Effects (:data:`KINDS`; the draw cycles through them, ``KINDS[seed % 5]``):
- ``pericardium`` (the physics of candidate ``pericardial_restraint``): an exponential sac,
  P_ext = k (exp((V - V_f)/V_s) - 1) above V_f (:class:`~cardiocal.synth.cavity_truth.Pericardium`;
  the candidate is quadratic with the config's free volume), V_f at 80-92 % of the clean
  ventricle's end-diastolic volume;
- ``viscous_wall`` (the physics of candidate ``viscous_wall``): a wall drag quadratic in the rate
  of dilatation, c C_t |C_t| (:class:`~cardiocal.synth.cavity_truth.QuadraticWallDrag`; the
  candidate is linear);
- ``mitral_regurgitation`` (the physics of candidate ``mitral_regurgitation``): a regurgitant
  orifice of 4-12 mm^2 through which the closed valve leaks by Bernoulli's law,
  Q = A_eff sqrt(2 (Pv - Pat) / rho) (:class:`~cardiocal.synth.cavity_truth.MitralOrifice`; the
  candidate is linear in Pv - Pat);
and an effect that is *not* a candidate of the stage:
- ``late_atrial_kick``: the atrial contraction comes 30-70 ms later in the beat than the model's
  atrial pressure curve has it (the model scales the curve's level only).

Seeds: :data:`DEVELOPMENT_SEEDS` (0-99) are for developing the generator and the stage;
:data:`EVALUATION_SEEDS` (9500-9539, 8 a kind) are kept for the confusion table of a frozen method.
Seeds 9400-9439 are development seeds too: the stage was tuned on them, so they do not test it
blind.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.muscle.batch import get_parameter, with_parameters
from cardiocal.muscle.config import law_from_config
from cardiocal.reduced.cavity0d import PeriodicPressure, Windkessel, cavity_from_config, run_cavity
from cardiocal.synth.cavity_truth import (
    EventCavity,
    EventLoop,
    MitralOrifice,
    Pericardium,
    QuadraticWallDrag,
    simulate_event_loop,
)
from cardiocal.synth.pv_loop import record, write_recording

KINDS = ("none", "pericardium", "viscous_wall", "mitral_regurgitation", "late_atrial_kick")
#: the hidden kinds whose physics a candidate of the stage has, and that candidate's name
CANDIDATE_KINDS = {
    "pericardium": "pericardial_restraint",
    "viscous_wall": "viscous_wall",
    "mitral_regurgitation": "mitral_regurgitation",
}
OUT_OF_LIST_KINDS = ("late_atrial_kick",)
DEVELOPMENT_SEEDS = range(0, 100)
EVALUATION_SEEDS = range(9500, 9540)

#: factor within which the drawn ventricle's parameters lie either side of the
#: config's (log-uniform)
SPREAD = 1.25
#: the effects' ranges (uniform, or log-uniform for the drag)
PERICARDIUM_FREE_FRACTION = (0.80, 0.92)  # of the clean end-diastolic volume
PERICARDIUM_STIFFNESS_PA = (60.0, 200.0)
PERICARDIUM_SCALE_M3 = (1.0e-5, 2.0e-5)
WALL_DRAG_PA_S2 = (300.0, 1500.0)
REGURGITANT_AREA_M2 = (4.0e-6, 1.2e-5)
ATRIAL_DELAY_S = (0.03, 0.07)
#: the catheter (shipped phantom's noise; drawn offset, drift and first stimulus)
CATHETER = {"sample_rate_hz": 1000.0, "volume_noise_sd_m3": 3.0e-7, "pressure_noise_sd_pa": 40.0}
PARALLEL_CONDUCTANCE_M3 = (5.0e-6, 1.2e-5)
DRIFT_M3_PER_S = (-2.0e-7, 2.0e-7)
FIRST_BEAT_S = (0.05, 0.4)
RECORDED_BEATS = 6.0
#: Radau's relative tolerance of the truth (the shipped phantom's)
TRUTH_RTOL = 1e-6


@dataclass(frozen=True)
class HiddenCavityCase:
    """One seeded case: the truth ventricle, the effect's kind and parameters, the catheter."""

    seed: int
    kind: str
    truth: EventCavity
    effect: dict[str, float]
    catheter: dict[str, float]
    first_beat_s: float
    initial_arterial_pressure_pa: float


def _log_uniform(rng: np.random.Generator, centre: float, factor: float = SPREAD) -> float:
    return float(centre * np.exp(rng.uniform(-np.log(factor), np.log(factor))))


def delayed_atrial_pressure(atrial: PeriodicPressure, delay_s: float) -> PeriodicPressure:
    """The atrial pressure curve with every knot between its ends ``delay_s`` later
    (the kick late)."""
    times = list(atrial.time_s)
    if not 0 < delay_s < times[-1] - times[-2]:
        raise ValueError(
            f"an atrial delay of {delay_s:g} s must be below the "
            f"last interval {times[-1] - times[-2]:g} s"
        )
    return PeriodicPressure(
        (times[0], *(t + delay_s for t in times[1:-1]), times[-1]), atrial.pressure_pa
    )


def draw_case(seed: int, config: Mapping[str, Any], kind: str | None = None) -> HiddenCavityCase:
    """The case of ``seed`` (module docstring); ``kind`` overrides the seed's effect."""
    rng = np.random.default_rng(seed)
    kind = KINDS[seed % len(KINDS)] if kind is None else kind
    if kind not in KINDS:
        raise ValueError(f"unknown hidden kind {kind!r}; known: {KINDS}")
    section = config["cavity0d"]
    law = law_from_config(config["fiber"]["law"], "config", "fiber.law")
    passive_scale = _log_uniform(rng, 1.0)
    law = with_parameters(
        law,
        {
            "crossbridge.sigma0_pa": _log_uniform(rng, float(section["sigma0_pa"])),
            **{
                name: passive_scale * float(get_parameter(law, name))
                for name in ("passive.C0_pa", "passive.C2_pa")
            },
        },
    )
    sphere, valves, windkessel, atrial = cavity_from_config(section, "config")
    windkessel = Windkessel(
        _log_uniform(rng, windkessel.Cp_m3_per_pa),
        _log_uniform(rng, windkessel.Rp_pa_s_m3),
        _log_uniform(rng, windkessel.Cd_m3_per_pa),
        _log_uniform(rng, windkessel.Rd_pa_s_m3),
        windkessel.Pvs_pa,
    )
    level = _log_uniform(rng, 1.0)
    atrial = PeriodicPressure(atrial.time_s, tuple(level * p for p in atrial.pressure_pa))
    catheter = {
        **CATHETER,
        "parallel_conductance_m3": float(rng.uniform(*PARALLEL_CONDUCTANCE_M3)),
        "drift_m3_per_s": float(rng.uniform(*DRIFT_M3_PER_S)),
    }
    first_beat_s = float(rng.uniform(*FIRST_BEAT_S))
    period_s = float(section["period_s"])
    truth = EventCavity(law, sphere, valves, windkessel, atrial, period_s)
    effect: dict[str, float] = {}
    draws = rng.uniform(
        size=3
    )  # drawn for every kind, so that the ventricle of a seed does not depend on its kind
    if kind == "pericardium":
        edv = clean_end_diastolic_volume_m3(truth, section)
        effect = {
            "stiffness_pa": float(np.interp(draws[0], [0, 1], PERICARDIUM_STIFFNESS_PA)),
            "free_volume_m3": float(edv * np.interp(draws[1], [0, 1], PERICARDIUM_FREE_FRACTION)),
            "scale_volume_m3": float(np.interp(draws[2], [0, 1], PERICARDIUM_SCALE_M3)),
        }
        truth = dataclasses.replace(truth, pericardium=Pericardium(**effect))
    elif kind == "viscous_wall":
        low, high = np.log(WALL_DRAG_PA_S2)
        effect = {"coefficient_pa_s2": float(np.exp(low + draws[0] * (high - low)))}
        truth = dataclasses.replace(truth, wall_drag=QuadraticWallDrag(**effect))
    elif kind == "mitral_regurgitation":
        effect = {"area_m2": float(np.interp(draws[0], [0, 1], REGURGITANT_AREA_M2))}
        truth = dataclasses.replace(truth, mitral_orifice=MitralOrifice(**effect))
    elif kind == "late_atrial_kick":
        effect = {"delay_s": float(np.interp(draws[0], [0, 1], ATRIAL_DELAY_S))}
        truth = dataclasses.replace(
            truth, atrial=delayed_atrial_pressure(atrial, effect["delay_s"])
        )
    return HiddenCavityCase(
        seed,
        kind,
        truth,
        effect,
        catheter,
        first_beat_s,
        float(section["initial_arterial_pressure_pa"]),
    )


def clean_end_diastolic_volume_m3(truth: EventCavity, section: Mapping[str, Any]) -> float:
    """The end-diastolic volume of the clean ventricle, which sizes the pericardium (from the
    workflow's forward 0D run: a size, not a form)."""
    model = {
        **section,
        "sigma0_pa": float(truth.law.crossbridge.sigma0_pa),
        "circulation": {
            **section["circulation"],
            **{
                k: getattr(truth.windkessel, k)
                for k in ("Cp_m3_per_pa", "Rp_pa_s_m3", "Cd_m3_per_pa", "Rd_pa_s_m3")
            },
        },
        "atrial_pressure": {
            "time_s": list(truth.atrial.time_s),
            "pressure_pa": list(truth.atrial.pressure_pa),
        },
    }
    return float(run_cavity(model, truth.law).volume_m3.max())


def simulate_case(case: HiddenCavityCase) -> EventLoop:
    """The truth's periodic beat, sampled at the catheter's rate."""
    return simulate_event_loop(
        case.truth,
        case.initial_arterial_pressure_pa,
        1.0 / case.catheter["sample_rate_hz"],
        rtol=TRUTH_RTOL,
    )


def write_case(
    case: HiddenCavityCase, folder: str | Path, beat: EventLoop | None = None
) -> list[Path]:
    """``loop.csv`` and ``subject.yaml`` of ``case`` in ``folder`` (the format of
    data/raw/README.md)."""
    beat = simulate_case(case) if beat is None else beat
    time_s, pressure, volume = record(
        beat, case.catheter, RECORDED_BEATS, case.first_beat_s, case.seed + 21
    )
    subject = {
        "heart_rate_bpm": 60.0 / case.truth.period_s,
        "first_beat_s": case.first_beat_s,
        "parallel_conductance_m3": case.catheter["parallel_conductance_m3"],
    }
    return write_recording(Path(folder), time_s, pressure, volume, subject)
