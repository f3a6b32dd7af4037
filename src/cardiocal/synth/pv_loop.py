"""Digital phantom of a conductance-catheter pressure-volume recording.

Truth: the 0D ventricle of Caruel 2013 (section 2.1) with the muscle of the papillary phantom
(``papillary.law`` of ``data/truth/truth.yaml``: the same animal), its own sigma0, the paper's Fig 4
geometry and a circulation of its own (section ``pv_loop``), *plus* what the workflow's 0D model
lacks: a pericardial sac (:class:`cardiocal.synth.cavity_truth.Pericardium`). It is integrated by
the independent event-driven code of :mod:`cardiocal.synth.cavity_truth` (adaptive Radau, exact
valve events) to its periodic steady state, and its beat repeated over the recording.

The catheter: the volume it reports is the cavity's plus the parallel conductance of the
surrounding tissue, which drifts slowly (the saline calibration ages), plus Gaussian noise on
volume and pressure, sampled at the catheter's rate. ``subject.yaml`` gives the heart rate, the
time of the first beat's stimulus and the parallel conductance at the start of the recording.
Written files: ``pv/loop.csv`` and ``pv/subject.yaml`` (format in data/raw/README.md).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cardiocal.io import atomic_path
from cardiocal.muscle.config import law_from_config
from cardiocal.synth.cavity_truth import (
    EventCavity,
    EventLoop,
    Pericardium,
    event_cavity_from_config,
    simulate_event_loop,
)


def truth_cavity(truth: dict[str, Any]) -> EventCavity:
    """The truth ventricle of ``truth['pv_loop']`` (module docstring)."""
    section = truth["pv_loop"]
    law = law_from_config(truth["papillary"]["law"], "data/truth/truth.yaml", "papillary.law")
    pericardium = Pericardium(
        **{key: float(value) for key, value in section["pericardium"].items()}
    )
    period_s = 60.0 / float(section["heart_rate_bpm"])
    return event_cavity_from_config(section, law, period_s, "data/truth/truth.yaml", pericardium)


def simulate_truth(truth: dict[str, Any]) -> EventLoop:
    """The truth's periodic beat, sampled at the catheter's rate."""
    section = truth["pv_loop"]
    return simulate_event_loop(
        truth_cavity(truth),
        float(section["initial_arterial_pressure_pa"]),
        1.0 / float(section["catheter"]["sample_rate_hz"]),
        rtol=float(section["relative_tolerance"]),
    )


def record(
    beat: EventLoop, catheter: dict[str, Any], recorded_beats: float, first_beat_s: float, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The catheter's recording of the periodic ``beat`` (sampled at the catheter's rate):
    (time_s, pressure_pa, volume_m3) over ``recorded_beats`` beats, the first stimulus at
    ``first_beat_s``, with the drifting parallel conductance and the noise of ``catheter``."""
    period = beat.time_s[-1]
    rate = float(catheter["sample_rate_hz"])
    time_s = np.arange(int(round(recorded_beats * period * rate))) / rate
    index = np.rint(np.mod(time_s - first_beat_s, period) * rate).astype(int) % (
        beat.time_s.size - 1
    )
    rng = np.random.default_rng(seed)
    offset = float(catheter["parallel_conductance_m3"]) + float(catheter["drift_m3_per_s"]) * time_s
    volume = (
        beat.volume_m3[index]
        + offset
        + rng.normal(0.0, float(catheter["volume_noise_sd_m3"]), time_s.size)
    )
    pressure = beat.ventricular_pressure_pa[index] + rng.normal(
        0.0, float(catheter["pressure_noise_sd_pa"]), time_s.size
    )
    return time_s, pressure, volume


def write_recording(
    folder: Path,
    time_s: np.ndarray,
    pressure_pa: np.ndarray,
    volume_m3: np.ndarray,
    subject: dict[str, Any],
) -> list[Path]:
    """``loop.csv`` and ``subject.yaml`` in ``folder`` (format in data/raw/README.md)."""
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, yaml_path = folder / "loop.csv", folder / "subject.yaml"
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["time_s", "pressure_pa", "volume_m3"])
        for t, p, v in zip(time_s, pressure_pa, volume_m3, strict=True):
            writer.writerow([f"{t:.3f}", f"{p:.1f}", f"{v:.6e}"])
    with atomic_path(yaml_path) as tmp:
        tmp.write_text(
            "# Subject of the pressure-volume recording (digital phantom; see data/raw/README.md)\n"
            + yaml.safe_dump(subject, sort_keys=False)
        )
    return [csv_path, yaml_path]


def synthesize(
    truth: dict[str, Any], raw_dir: Path, seed: int, truth_run_dir: Path | None = None
) -> list[Path]:
    section, catheter = truth["pv_loop"], truth["pv_loop"]["catheter"]
    first_beat_s = float(section["first_beat_s"])
    time_s, pressure, volume = record(
        simulate_truth(truth), catheter, float(section["recorded_beats"]), first_beat_s, seed + 21
    )
    subject = {
        "heart_rate_bpm": float(section["heart_rate_bpm"]),
        "first_beat_s": first_beat_s,
        "parallel_conductance_m3": float(catheter["parallel_conductance_m3"]),
    }
    return write_recording(Path(raw_dir) / "pv", time_s, pressure, volume, subject)
