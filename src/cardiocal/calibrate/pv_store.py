"""The PV-loop calibration's results: ``results/cavity0d/pv_calibration.json`` (the summary a reader
quotes) and ``pv_calibration.h5`` (the traces a figure draws), with their validating reader.

HDF5 layout:

    /recording/{time_s, pressure_pa, volume_m3}      the catheter's samples
    /recording/{model_pressure_pa, model_volume_m3}  the fitted model's prediction of them
    /recording/volume_offset_m3                      the fitted catheter offset V_p + drift t
    /beat/{time_s, volume_m3, ventricular_pressure_pa}  the fitted model's periodic beat
    /meta                                            provenance (cardiocal.io.Meta) and
                                                     ``layout`` = :data:`LAYOUT`

JSON: ``parameters`` (value, standard_error, identifiable, note, description per free parameter),
``correlation`` (name -> name -> value), ``fit`` (how it ended,
:func:`cardiocal.calibrate.lsq.fit_ending`), ``noise_sd`` (pressure_pa, volume_m3), ``rmse``
(pressure_pa, volume_m3), ``reduced_chi_square``, ``beat`` (the fitted beat's metrics), ``measured``
(EDV, ESV, peak pressure of the recording, its volumes less the fitted offset), ``recording`` (file,
beats, period_s, first_beat_s), ``sentence``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from cardiocal.calibrate.cavity import PARAMETERS, PVCalibration
from cardiocal.calibrate.pv_data import PVRecording
from cardiocal.errors import InputError
from cardiocal.io import Meta, atomic_hdf5, open_hdf5, put_dataset, read_json, write_json

#: the store and version written to /meta (checked by the reader)
LAYOUT = "cardiocal.pv_calibration/2"

RECORDING = (
    "time_s",
    "pressure_pa",
    "volume_m3",
    "model_pressure_pa",
    "model_volume_m3",
    "volume_offset_m3",
)
BEAT = ("time_s", "volume_m3", "ventricular_pressure_pa")
UNITS = {
    "time_s": "s",
    "pressure_pa": "Pa",
    "model_pressure_pa": "Pa",
    "ventricular_pressure_pa": "Pa",
}


@dataclass(frozen=True)
class PVCalibrationRecord:
    """What the calibration rule writes and the figure and report read."""

    summary: dict[str, Any]
    recording: dict[str, np.ndarray]
    beat: dict[str, np.ndarray]

    @classmethod
    def of(cls, calibration: PVCalibration, recording: PVRecording) -> PVCalibrationRecord:
        values = calibration.values
        offset = (
            values["parallel_conductance_m3"] + values["volume_drift_m3_per_s"] * recording.time_s
        )
        traces = {
            "time_s": recording.time_s,
            "pressure_pa": recording.pressure_pa,
            "volume_m3": recording.volume_m3,
            "model_pressure_pa": calibration.pressure_pa,
            "model_volume_m3": calibration.volume_m3,
            "volume_offset_m3": offset,
        }
        beat = {
            "time_s": calibration.beat.time_s,
            "volume_m3": calibration.beat.volume_m3,
            "ventricular_pressure_pa": calibration.beat.ventricular_pressure_pa,
        }
        return cls(summary_of(calibration, recording, offset), traces, beat)

    def write(self, h5_path: str | Path, json_path: str | Path, meta: Meta) -> None:
        with atomic_hdf5(h5_path, meta, LAYOUT) as handle:
            for name in RECORDING:
                put_dataset(
                    handle, f"recording/{name}", self.recording[name], UNITS.get(name, "m^3")
                )
            for name in BEAT:
                put_dataset(handle, f"beat/{name}", self.beat[name], UNITS.get(name, "m^3"))
        write_json(json_path, self.summary, meta)

    @staticmethod
    def read_summary(json_path: str | Path) -> dict[str, Any]:
        """The JSON alone (what the captions and the 0D discrepancy quote), checked for its keys
        and finite parameters."""
        summary = read_json(json_path, finite=["parameters", "reduced_chi_square"])
        for key in (
            "parameters",
            "fit",
            "noise_sd",
            "rmse",
            "reduced_chi_square",
            "beat",
            "measured",
            "recording",
            "sentence",
        ):
            if key not in summary:
                raise InputError(json_path, key, "missing (rerun rule calibrate_cavity0d)")
        return summary

    @classmethod
    def read(cls, h5_path: str | Path, json_path: str | Path) -> PVCalibrationRecord:
        """Read both files, checking every dataset is present, finite and of one
        length per group."""
        summary = cls.read_summary(json_path)
        path = Path(h5_path)
        with open_hdf5(path, LAYOUT) as handle:
            groups = {
                group: _group(path, handle, group, names)
                for group, names in (("recording", RECORDING), ("beat", BEAT))
            }
        return cls(summary, groups["recording"], groups["beat"])


def _group(
    path: Path, handle: h5py.File, group: str, names: tuple[str, ...]
) -> dict[str, np.ndarray]:
    out = {}
    for name in names:
        key = f"{group}/{name}"
        if key not in handle:
            raise InputError(path, key, "missing dataset (rerun rule calibrate_cavity0d)")
        values = np.asarray(handle[key][()], dtype=float)
        if values.ndim != 1 or not np.all(np.isfinite(values)):
            raise InputError(path, key, "must be a finite 1-D series")
        out[name] = values
    if len({v.size for v in out.values()}) != 1:
        raise InputError(path, group, "series of different lengths")
    return out


def summary_of(
    calibration: PVCalibration, recording: PVRecording, offset_m3: np.ndarray
) -> dict[str, Any]:
    """The JSON summary (module docstring)."""
    fit = calibration.fit
    names = list(fit.names)
    parameters = {
        name: {**entry, "description": PARAMETERS[name]} for name, entry in fit.as_dict().items()
    }
    correlation = {
        a: {b: float(fit.correlation[i, j]) for j, b in enumerate(names)}
        for i, a in enumerate(names)
    }
    corrected = recording.volume_m3 - offset_m3
    rmse = {
        "pressure_pa": float(
            np.sqrt(np.mean((calibration.pressure_pa - recording.pressure_pa) ** 2))
        ),
        "volume_m3": float(np.sqrt(np.mean((calibration.volume_m3 - recording.volume_m3) ** 2))),
    }
    chi2 = calibration.reduced_chi_square(recording)
    beat = calibration.beat.metrics()
    measured = {
        "edv_m3": float(corrected.max()),
        "esv_m3": float(corrected.min()),
        "peak_pressure_pa": float(recording.pressure_pa.max()),
    }
    flagged = [name for name, ok in zip(names, fit.identifiable, strict=True) if not ok]
    sentence = (
        f"The 0D model calibrated on {recording.beats:.1f} beats of "
        f"{recording.path.name}: the fit {fit.ending()['in_words']}; residual RMSE "
        f"{rmse['pressure_pa']:.0f} Pa in pressure and {rmse['volume_m3'] * 1e6:.2f} "
        f"mL in volume against noise SDs of {calibration.pressure_noise_sd_pa:.0f} Pa and "
        f"{calibration.volume_noise_sd_m3 * 1e6:.2f} mL (reduced chi-square {chi2:.2f}"
        + ("; the model misses more than the noise)" if chi2 > 1.5 else ")")
        + (
            f"; not identifiable: {', '.join(flagged)}."
            if flagged
            else "; every parameter identifiable."
        )
    )
    return {
        "parameters": parameters,
        "correlation": correlation,
        "fit": fit.ending(),
        "noise_sd": {
            "pressure_pa": calibration.pressure_noise_sd_pa,
            "volume_m3": calibration.volume_noise_sd_m3,
        },
        "rmse": rmse,
        "reduced_chi_square": chi2,
        "beat": beat,
        "measured": measured,
        "recording": {
            "file": str(recording.path),
            "beats": recording.beats,
            "period_s": recording.period_s,
            "first_beat_s": recording.first_beat_s,
        },
        "sentence": sentence,
    }
