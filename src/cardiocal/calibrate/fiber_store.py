"""The fibre calibration's results (Caruel 2013, Fig 3): the one module that writes and reads them.

``results/fiber/calibration.json``, the summary later rules and the report quote:
    parameters, fixed_parameters_identifiability    {name: value, standard_error, units,
                                                     identifiable, note}
    held_fixed        the score tests of the held-fixed parameters
                      (:class:`cardiocal.calibrate.fiber.FixedParameterTest`)
    law               the calibrated law as a config mapping
                      (:func:`cardiocal.muscle.law_from_config`)
    noise_sd, residual_sd_in_noise_units, twitches (RMSE per twitch), hill_curve, stages, specimen
``results/fiber/calibration.h5``, the traces the figure draws:
    /parameters/<name>       value with units; attrs standard_error, identifiable, note
    /correlation, /parameter_names, /probe_correlation, /probe_names
    /twitches/<k>/           time_s, length_{measured,model}_mm, force_{measured,model}_mn,
                             phase_model; attrs preload_mn, afterload_mn (NaN: isometric), label
    /meta                    provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.calibrate.fiber import (
    CalibrationResult,
    hill_curve,
    parameter_units,
    twitch_traces,
)
from cardiocal.calibrate.papillary_data import PapillaryData
from cardiocal.errors import InputError
from cardiocal.io import (
    Meta,
    atomic_hdf5,
    open_hdf5,
    put_dataset,
    read_attribute,
    read_dataset,
    read_json,
    write_json,
)
from cardiocal.reduced.fiber1d import PHASE_NAMES

LAYOUT = "cardiocal.fiber_calibration/2"
#: the keys of calibration.json (module docstring)
SUMMARY_KEYS = (
    "parameters",
    "fixed_parameters_identifiability",
    "held_fixed",
    "law",
    "noise_sd",
    "residual_sd_in_noise_units",
    "twitches",
    "hill_curve",
    "stages",
    "specimen",
)
#: a twitch's traces and their units
TRACES = {
    "time_s": "s",
    "length_measured_mm": "mm",
    "length_model_mm": "mm",
    "force_measured_mn": "mN",
    "force_model_mn": "mN",
    "phase_model": "1",
}


@dataclass(frozen=True)
class TwitchTrace:
    """One twitch, measured and modelled, on the data times; ``afterload_mn`` NaN if isometric."""

    preload_mn: float
    afterload_mn: float
    label: str
    traces: Mapping[str, np.ndarray]

    @property
    def isometric(self) -> bool:
        return bool(np.isnan(self.afterload_mn))


@dataclass(frozen=True)
class FiberCalibrationRecord:
    """What rule ``calibrate_fiber`` writes and the figures, the report and the 0D rules read."""

    summary: Mapping[str, Any]
    correlation: np.ndarray
    parameter_names: tuple[str, ...]
    probe_correlation: np.ndarray
    probe_names: tuple[str, ...]
    twitches: tuple[TwitchTrace, ...]

    @classmethod
    def of(cls, result: CalibrationResult, data: PapillaryData) -> FiberCalibrationRecord:
        """The record of a calibration on its data (summary, correlations, every twitch)."""
        from cardiocal.muscle.config import law_to_config

        joint, probe = result.joint, result.probe
        traces = twitch_traces(result)
        assert result.residuals is not None

        def rms(a: np.ndarray, b: np.ndarray) -> float:
            return float(np.sqrt(np.mean((a - b) ** 2)))

        rmse = [
            {
                "preload_mn": round(twitch.preload_n * 1e3, 6),
                "afterload_mn": None if twitch.isometric else round(twitch.afterload_n * 1e3, 6),
                "length_rmse_mm": rms(trace["length_model_m"], trace["length_measured_m"]) * 1e3,
                "force_rmse_mn": rms(trace["force_model_n"], trace["force_measured_n"]) * 1e3,
            }
            for twitch, trace in zip(data.twitches, traces, strict=True)
        ]

        def described(fit, k: int, name: str) -> dict[str, Any]:
            return {
                "value": float(fit.value[k]),
                "standard_error": float(fit.standard_error[k]),
                "units": parameter_units(name),
                "identifiable": bool(fit.identifiable[k]),
                "note": fit.reasons[k],
            }

        summary = {
            "parameters": {name: described(joint, k, name) for k, name in enumerate(joint.names)},
            "fixed_parameters_identifiability": {
                name: described(probe, k, name)
                for k, name in enumerate(probe.names)
                if name not in joint.names
            },
            "held_fixed": [test.as_dict() for test in result.held_fixed],
            "law": law_to_config(result.law),
            "noise_sd": {
                "length_mm": result.residuals.length_sd * 1e3,
                "force_mn": result.residuals.force_sd * 1e3,
            },
            "residual_sd_in_noise_units": joint.residual_sd,
            "twitches": rmse,
            "hill_curve": {
                "measured": hill_curve(data),
                "model": hill_curve(data, [t["length_model_m"] for t in traces]),
            },
            "stages": result.stages,
            "specimen": {
                "length_mm": data.length_m * 1e3,
                "radius_mm": data.radius_m * 1e3,
                "area_mm2": np.pi * data.radius_m**2 * 1e6,
            },
        }
        twitches = tuple(
            TwitchTrace(
                twitch.preload_n * 1e3,
                np.nan if twitch.isometric else twitch.afterload_n * 1e3,
                twitch.label,
                {
                    "time_s": trace["time_s"],
                    "length_measured_mm": trace["length_measured_m"] * 1e3,
                    "length_model_mm": trace["length_model_m"] * 1e3,
                    "force_measured_mn": trace["force_measured_n"] * 1e3,
                    "force_model_mn": trace["force_model_n"] * 1e3,
                    "phase_model": trace["phase_model"],
                },
            )
            for twitch, trace in zip(data.twitches, traces, strict=True)
        )
        return cls(
            summary,
            joint.correlation,
            tuple(joint.names),
            probe.correlation,
            tuple(probe.names),
            twitches,
        )

    def write(self, h5_path: str | Path, json_path: str | Path, meta: Meta) -> None:
        """Both files, atomically (layout in the module docstring)."""
        with atomic_hdf5(h5_path, meta, LAYOUT) as handle:
            group = handle.create_group("parameters")
            for name, parameter in self.summary["parameters"].items():
                item = put_dataset(group, name, parameter["value"], parameter["units"])
                for key in ("standard_error", "identifiable", "note"):
                    item.attrs[key] = parameter[key]
            put_dataset(
                handle,
                "correlation",
                self.correlation,
                "1",
                "correlation matrix of the joint parameters (order: parameter_names)",
            )
            handle.create_dataset("parameter_names", data=np.array(self.parameter_names, "S"))
            put_dataset(
                handle,
                "probe_correlation",
                self.probe_correlation,
                "1",
                "correlations of joint + probe parameters (order: probe_names)",
            )
            handle.create_dataset("probe_names", data=np.array(self.probe_names, "S"))
            for k, twitch in enumerate(self.twitches):
                g = handle.create_group(f"twitches/{k:02d}")
                g.attrs["preload_mn"] = twitch.preload_mn
                g.attrs["afterload_mn"] = twitch.afterload_mn
                g.attrs["label"] = twitch.label
                for name, units in TRACES.items():
                    put_dataset(g, name, twitch.traces[name], units)
                g["phase_model"].attrs["description"] = "; ".join(
                    f"{k} {v}" for k, v in PHASE_NAMES.items()
                )
        write_json(json_path, self.summary, meta)

    @classmethod
    def read(cls, h5_path: str | Path, json_path: str | Path) -> FiberCalibrationRecord:
        """Both files, checked: the summary's keys, every twitch's traces (units, one length)."""
        summary = read_calibration_summary(json_path)
        path = Path(h5_path)
        with open_hdf5(path, LAYOUT) as handle:
            for name in ("parameter_names", "probe_names"):
                if name not in handle:
                    raise InputError(path, name, "missing dataset")
            names = tuple(n.decode() for n in handle["parameter_names"][()])
            probe_names = tuple(n.decode() for n in handle["probe_names"][()])
            correlation = read_dataset(path, handle, "correlation", "1", (len(names),) * 2)
            probe_correlation = read_dataset(
                path, handle, "probe_correlation", "1", (len(probe_names),) * 2
            )
            if "twitches" not in handle or not len(handle["twitches"]):
                raise InputError(path, "twitches", "missing group, or no twitch in it")
            twitches = []
            for _, group in sorted(handle["twitches"].items()):
                preload_mn, afterload_mn, label = (
                    read_attribute(path, group, attr)
                    for attr in ("preload_mn", "afterload_mn", "label")
                )
                time_s = read_dataset(path, group, "time_s", "s", (-1,))
                traces = {
                    name: read_dataset(path, group, name, units, time_s.shape)
                    for name, units in TRACES.items()
                }
                twitches.append(
                    TwitchTrace(float(preload_mn), float(afterload_mn), str(label), traces)
                )
        return cls(summary, correlation, names, probe_correlation, probe_names, tuple(twitches))


def read_calibration_summary(json_path: str | Path) -> dict[str, Any]:
    """``calibration.json``, checked for its keys and for a law of finite numbers."""
    summary = read_json(json_path, finite=["law"])
    missing = [key for key in SUMMARY_KEYS if key not in summary]
    if missing:
        raise InputError(json_path, missing[0], "missing (rerun rule calibrate_fiber)")
    return summary


def read_calibrated_law(json_path: str | Path):
    """The calibrated law of ``calibration.json`` as a :class:`cardiocal.muscle.MuscleLaw` (its
    errors name the file and the key under ``law``)."""
    from cardiocal.muscle.config import law_from_config

    return law_from_config(read_calibration_summary(json_path)["law"], json_path, "law")
