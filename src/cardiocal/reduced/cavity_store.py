"""The 0D ventricle's forward run: ``results/cavity0d/<set>.h5`` (the periodic beat's traces) and
``<set>.json`` (its metrics), written and read by :class:`CavityRecord` alone.

HDF5 layout (every dataset with its ``units``):
    /time_s, /volume_m3, /outflow_m3_s, /aortic_flow_m3_s, /mitral_flow_m3_s,
    /ventricular_pressure_pa, /arterial_pressure_pa, /distal_pressure_pa, /atrial_pressure_pa
                     the last (periodic) beat, one sample a time step
    /phase           1 filling, 2 isovolumic contraction, 3 ejection, 4 isovolumic relaxation
    /cycle_changes   relative change of the state over each beat run
    /meta            provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`
JSON: :meth:`cardiocal.reduced.cavity0d.CavityResult.metrics` (EDV, ESV, stroke volume, EF, peak
and end-diastolic pressure, stroke work, period, beats to the periodic state).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import Meta, atomic_hdf5, open_hdf5, put_dataset, read_json, write_json
from cardiocal.reduced.cavity0d import PHASE_NAMES, CavityResult

#: the store and version written to /meta (checked by the reader)
LAYOUT = "cardiocal.cavity0d_run/2"

#: the beat's traces and their units
TRACES = {
    "time_s": "s",
    "volume_m3": "m^3",
    "outflow_m3_s": "m^3/s",
    "aortic_flow_m3_s": "m^3/s",
    "mitral_flow_m3_s": "m^3/s",
    "ventricular_pressure_pa": "Pa",
    "arterial_pressure_pa": "Pa",
    "distal_pressure_pa": "Pa",
    "atrial_pressure_pa": "Pa",
}
METRICS = (
    "edv_m3",
    "esv_m3",
    "stroke_volume_m3",
    "ejection_fraction",
    "peak_pressure_pa",
    "end_diastolic_pressure_pa",
    "stroke_work_j",
    "period_s",
    "cycles_to_steady_state",
)


@dataclass(frozen=True)
class CavityRecord:
    """One parameter set's periodic beat (``traces``, ``phase``, ``cycle_changes``) and
    its ``metrics``."""

    traces: dict[str, np.ndarray]
    phase: np.ndarray
    cycle_changes: np.ndarray
    metrics: dict[str, Any]

    @classmethod
    def of(cls, result: CavityResult) -> CavityRecord:
        return cls(
            {name: np.asarray(getattr(result, name)) for name in TRACES},
            np.asarray(result.phase),
            np.asarray(result.cycle_changes, dtype=float),
            result.metrics(),
        )

    def write(self, h5_path: str | Path, json_path: str | Path, meta: Meta) -> None:
        """Both files, atomically (layout in the module docstring)."""
        with atomic_hdf5(h5_path, meta, LAYOUT) as handle:
            for name, units in TRACES.items():
                put_dataset(handle, name, self.traces[name], units)
            put_dataset(
                handle,
                "phase",
                self.phase,
                "1",
                "; ".join(f"{k} {v}" for k, v in PHASE_NAMES.items()),
            )
            put_dataset(
                handle,
                "cycle_changes",
                self.cycle_changes,
                "1",
                "relative change of the state over each cycle",
            )
        write_json(json_path, self.metrics, meta)

    @staticmethod
    def read_metrics(json_path: str | Path) -> dict[str, Any]:
        """The JSON alone (the beat's metrics the captions quote), checked for every key of
        :data:`METRICS` and finite values."""
        metrics = read_json(json_path, finite=list(METRICS))
        missing = [key for key in METRICS if key not in metrics]
        if missing:
            raise InputError(json_path, missing[0], "missing (rerun rule simulate_cavity0d)")
        return metrics

    @classmethod
    def read(cls, h5_path: str | Path, json_path: str | Path) -> CavityRecord:
        """Read both files, checking every trace is present, finite and of one length; one-line
        :class:`InputError` naming the file and the dataset or key otherwise."""
        metrics = cls.read_metrics(json_path)
        path = Path(h5_path)
        with open_hdf5(path, LAYOUT) as handle:
            traces = {
                name: _series(path, handle, name) for name in (*TRACES, "phase", "cycle_changes")
            }
        if len({traces[name].size for name in (*TRACES, "phase")}) != 1:
            raise InputError(path, "time_s", "the beat's traces have different lengths")
        phase, changes = traces.pop("phase").astype(np.int8), traces.pop("cycle_changes")
        return cls(traces, phase, changes, {key: metrics[key] for key in METRICS})


def _series(path: Path, handle: h5py.File, name: str) -> np.ndarray:
    if name not in handle:
        raise InputError(path, name, "missing dataset (rerun rule simulate_cavity0d)")
    values = np.asarray(handle[name][()], dtype=float)
    if values.ndim != 1 or not np.all(np.isfinite(values)):
        raise InputError(path, name, "must be a finite 1-D series")
    return values
