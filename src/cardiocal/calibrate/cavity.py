"""Calibration of the 0D ventricle (Caruel 2013, section 2.1) on a measured pressure-volume loop.

Caruel et al. built the 0D model for "calibration using patient-specific pressure-volume loops",
with the muscle parameters of the 1D calibration except sigma0. This module fits, to a
conductance-catheter recording (:mod:`cardiocal.calibrate.pv_data`), the parameters named in
:data:`PARAMETERS`: sigma0, a scale of the passive law, the four Windkessel resistances and
compliances, the level of the atrial pressure, a pericardial restraint's stiffness and free volume,
and the catheter's volume drift (and its offset, the
parallel conductance, when the subject file gives none). Everything else (geometry, valves, the
muscle's other parameters, the shape of the atrial pressure) is held at the config's values.

Measurement model: the recorded volume is V_rec(t) = V(tau(t)) + V_p + drift t and the pressure
P_rec(t) = Pv(tau(t)), with V, Pv the model's periodic beat, tau(t) = (t - first_beat_s) mod T
the time since the beat's start and T = 60 / heart_rate_bpm; the atrial pressure's times are
scaled to T. The residuals of both series are weighted by their white-noise SD, estimated from
the data (robust second differences, :func:`cardiocal.calibrate.papillary_data.noise_sd`).

The fit is bounded least squares with forward-difference Jacobians
(:func:`cardiocal.calibrate.lsq.fit`): standard errors, correlations and identifiability flags as
in the fibre calibration.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cardiocal.calibrate.lsq import FAILED_RESIDUAL_SDS, FitResult, fit
from cardiocal.calibrate.papillary_data import noise_sd
from cardiocal.calibrate.pv_data import PVRecording
from cardiocal.errors import ConvergenceError, InputError
from cardiocal.muscle.batch import get_parameter, with_parameters
from cardiocal.muscle.laws import MuscleLaw
from cardiocal.reduced.cavity0d import CavityResult, check_cavity_settings, run_cavity

#: the parameters a PV-loop calibration may free, with what each one is
PARAMETERS = {
    "sigma0_pa": "the cross-bridges' active stress scale sigma0 (Pa)",
    "passive_scale": "factor on the passive law's C0_pa and C2_pa (1: the fibre calibration's law)",
    "circulation.Rp_pa_s_m3": "proximal Windkessel resistance (Pa s/m3)",
    "circulation.Cp_m3_per_pa": "proximal Windkessel compliance (m3/Pa)",
    "circulation.Rd_pa_s_m3": "distal Windkessel resistance (Pa s/m3)",
    "circulation.Cd_m3_per_pa": "distal Windkessel compliance (m3/Pa)",
    "atrial_pressure_scale": "factor on the atrial pressure curve "
    "cavity0d.atrial_pressure (1: the config's)",
    "pericardial_restraint.stiffness_pa": "the pericardial restraint's stiffness (Pa; 0: none, "
    "cardiocal.reduced.cavity0d.PericardialRestraint)",
    "pericardial_restraint.free_volume_m3": "the pericardial restraint's free volume (m3)",
    "volume_drift_m3_per_s": "the catheter volume's drift (m3/s)",
    "parallel_conductance_m3": "the catheter volume's offset at t = 0 (m3); "
    "free only when subject.yaml gives none",
}


@dataclass(frozen=True)
class PVCalibrationSettings:
    """From config ``cavity0d.calibration``: free parameters, their bounds, the fit's limits."""

    free: tuple[str, ...]
    bounds: Mapping[str, tuple[float, float]]
    max_iterations: int = 30
    max_relative_se: float = 0.5
    max_abs_correlation: float = 0.99

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> PVCalibrationSettings:
        c = section["calibration"]
        return cls(
            free=tuple(c["free"]),
            bounds={k: (float(v[0]), float(v[1])) for k, v in c["bounds"].items()},
            max_iterations=int(c["max_iterations"]),
            max_relative_se=float(c["max_relative_se"]),
            max_abs_correlation=float(c["max_abs_correlation"]),
        )


def check_pv_calibration_settings(section: Mapping[str, Any], source=None) -> None:
    """Before any work: every free parameter is one of :data:`PARAMETERS`, named once, with bounds
    lower < upper that hold its initial value (:func:`initial_values`). One-line InputError."""
    settings = PVCalibrationSettings.from_config(section)
    key = "cavity0d.calibration"
    unknown = [name for name in (*settings.free, *settings.bounds) if name not in PARAMETERS]
    if unknown:
        raise InputError(
            source,
            key,
            f"{unknown[0]!r} is not a parameter of the PV-loop "
            f"calibration (known: {', '.join(PARAMETERS)})",
        )
    if len(set(settings.free)) != len(settings.free) or not settings.free:
        raise InputError(
            source, f"{key}.free", "expected a non-empty list of distinct parameter names"
        )
    start = initial_values(section, None)
    for name in settings.free:
        if name not in settings.bounds:
            raise InputError(
                source, f"{key}.bounds", f"no bounds for {name!r}, which the calibration frees"
            )
        low, high = settings.bounds[name]
        value = start.get(name, 0.0)
        if not low < high or not low <= value <= high:
            raise InputError(
                source,
                f"{key}.bounds.{name}",
                f"[{low:g}, {high:g}] must be increasing and hold the initial value {value:g}",
            )


def check_cavity_config(config: Mapping[str, Any], source=None) -> None:
    """Before any work: the 0D model's settings
    (:func:`cardiocal.reduced.cavity0d.check_cavity_settings`) and the PV-loop calibration's
    (:func:`check_pv_calibration_settings`). One-line InputError naming the key."""
    check_cavity_settings(dict(config), source)
    check_pv_calibration_settings(config["cavity0d"], source)


def initial_values(section: Mapping[str, Any], recording: PVRecording | None) -> dict[str, float]:
    """The starting value of every parameter: the config's, scales 1, no drift, and the subject's
    parallel conductance (0 if it gives none: :func:`calibrate_pv_loop` then starts from the offset
    that matches the model's smallest volume to the recording's)."""
    values = {
        "sigma0_pa": float(section["sigma0_pa"]),
        "passive_scale": 1.0,
        **{
            f"circulation.{k}": float(section["circulation"][k])
            for k in ("Rp_pa_s_m3", "Cp_m3_per_pa", "Rd_pa_s_m3", "Cd_m3_per_pa")
        },
        "atrial_pressure_scale": 1.0,
        **{
            f"pericardial_restraint.{k}": float(section["pericardial_restraint"][k])
            for k in ("stiffness_pa", "free_volume_m3")
        },
        "volume_drift_m3_per_s": 0.0,
        "parallel_conductance_m3": 0.0,
    }
    if recording is not None and recording.parallel_conductance_m3 is not None:
        values["parallel_conductance_m3"] = recording.parallel_conductance_m3
    return values


def model_beat(
    section: Mapping[str, Any],
    law: MuscleLaw,
    period_s: float,
    values: Mapping[str, float],
    accelerate: bool = False,
) -> CavityResult:
    """The periodic beat of the 0D model at ``values`` (:data:`PARAMETERS`), period ``period_s``
    (``accelerate``: :func:`cardiocal.reduced.cavity0d.simulate_cycles`)."""
    stretch = period_s / float(section["period_s"])
    atrial = section["atrial_pressure"]
    changed = {
        **section,
        "period_s": period_s,
        "sigma0_pa": values["sigma0_pa"],
        **{
            group: {
                **section[group],
                **{
                    key.split(".")[1]: value
                    for key, value in values.items()
                    if key.startswith(f"{group}.")
                },
            }
            for group in ("circulation", "pericardial_restraint")
        },
        "atrial_pressure": {
            "time_s": [t * stretch for t in atrial["time_s"]],
            "pressure_pa": [p * values["atrial_pressure_scale"] for p in atrial["pressure_pa"]],
        },
    }
    scaled = {
        name: values["passive_scale"] * float(get_parameter(law, name))
        for name in ("passive.C0_pa", "passive.C2_pa")
    }
    return run_cavity(changed, with_parameters(law, scaled), accelerate=accelerate)


def predicted(
    beat: CavityResult, recording: PVRecording, values: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray]:
    """The recording as the model at ``values`` predicts it: (pressure_pa, catheter volume_m3)."""
    tau = recording.beat_time_s()
    pressure = np.interp(tau, beat.time_s, beat.ventricular_pressure_pa)
    volume = (
        np.interp(tau, beat.time_s, beat.volume_m3)
        + values["parallel_conductance_m3"]
        + values["volume_drift_m3_per_s"] * recording.time_s
    )
    return pressure, volume


@dataclass(frozen=True)
class PVCalibration:
    """The fit, the data's noise SDs, the fitted beat and its prediction of the recording."""

    fit: FitResult
    values: dict[str, float]
    pressure_noise_sd_pa: float
    volume_noise_sd_m3: float
    beat: CavityResult
    pressure_pa: np.ndarray
    volume_m3: np.ndarray

    def reduced_chi_square(self, recording: PVRecording) -> float:
        r = np.concatenate(
            [
                (self.pressure_pa - recording.pressure_pa) / self.pressure_noise_sd_pa,
                (self.volume_m3 - recording.volume_m3) / self.volume_noise_sd_m3,
            ]
        )
        return float(r @ r / (r.size - len(self.fit.names)))


def calibrate_pv_loop(
    recording: PVRecording,
    section: Mapping[str, Any],
    law: MuscleLaw,
    settings: PVCalibrationSettings,
    source=None,
) -> PVCalibration:
    """Fit the free parameters of ``settings`` to ``recording`` (module docstring)."""
    free = list(settings.free)
    if recording.parallel_conductance_m3 is None and "parallel_conductance_m3" not in free:
        raise InputError(
            source,
            "cavity0d.calibration.free",
            f"the subject file of {recording.path} "
            "gives no parallel_conductance_m3, so the calibration must free it",
        )
    start = initial_values(section, recording)
    if recording.parallel_conductance_m3 is None:
        start["parallel_conductance_m3"] = float(np.min(recording.volume_m3)) - float(
            model_beat(section, law, recording.period_s, start).volume_m3.min()
        )
    p_sd, v_sd = noise_sd(recording.pressure_pa), noise_sd(recording.volume_m3)

    def values_of(x: Sequence[float] | np.ndarray) -> dict[str, float]:
        return {**start, **dict(zip(free, map(float, x), strict=True))}

    def residuals(X: np.ndarray) -> np.ndarray:
        rows = []
        for x in X:
            values = values_of(x)
            try:
                pressure, volume = predicted(
                    model_beat(section, law, recording.period_s, values), recording, values
                )
            except (
                ConvergenceError
            ):  # a trial point without a periodic beat: rejected by the trust region
                rows.append(np.full(2 * recording.time_s.size, FAILED_RESIDUAL_SDS))
                continue
            rows.append(
                np.concatenate(
                    [
                        (pressure - recording.pressure_pa) / p_sd,
                        (volume - recording.volume_m3) / v_sd,
                    ]
                )
            )
        return np.array(rows)

    model_beat(
        section, law, recording.period_s, start
    )  # the start must run: its failure is the config's, with its one-line error
    lower, upper = (np.array([settings.bounds[n][k] for n in free]) for k in (0, 1))
    result = fit(
        residuals,
        free,
        [start[n] for n in free],
        lower,
        upper,
        settings.max_relative_se,
        settings.max_abs_correlation,
        settings.max_iterations,
    )
    values = values_of(result.value)
    beat = model_beat(section, law, recording.period_s, values)
    pressure, volume = predicted(beat, recording, values)
    return PVCalibration(result, values, p_sd, v_sd, beat, pressure, volume)
