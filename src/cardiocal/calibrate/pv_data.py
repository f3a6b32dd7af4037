"""Reader of a conductance-catheter pressure-volume recording (format:
data/raw/README.md, section pv).

``loop.csv``: columns ``time_s, pressure_pa, volume_m3``, sampled at a constant rate over several
beats of a steady (paced) rhythm; the volume is the catheter's, parallel conductance included.
``subject.yaml``: ``heart_rate_bpm``, ``first_beat_s`` (the time in the recording at which a beat
starts: the pacing stimulus or the ECG's R wave), ``parallel_conductance_m3`` (the catheter's
volume offset from the hypertonic-saline calibration, or ``null`` if not known). Every check
raises a one-line :class:`~cardiocal.errors.InputError`, before any fit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import read_csv_columns, read_yaml, require_non_decreasing

SUBJECT_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "heart_rate_bpm": {"type": "number", "exclusiveMinimum": 0},
        "first_beat_s": {"type": "number"},
        "parallel_conductance_m3": {"type": ["number", "null"], "minimum": 0},
    },
    "required": ["heart_rate_bpm", "first_beat_s", "parallel_conductance_m3"],
}

#: plausible magnitudes (a unit mistake shows as a factor of 1000 or 133): heart rates of mouse to
#: large mammal; a peak ventricular pressure of 2-40 kPa (15-300 mmHg); a ventricular volume of
#: 10 uL (a mouse) to 1 L; the lowest pressure of a beat above -5 kPa
HEART_RATE_BPM = (12.0, 1200.0)
PEAK_PRESSURE_PA = (2e3, 4e4)
VOLUME_M3 = (1e-8, 1e-3)
LOWEST_PRESSURE_PA = -5e3
#: the sampling rate must be constant to this share of its step, and resolve a beat in
#: this many samples
SAMPLING_JITTER = 0.01
MIN_SAMPLES_PER_BEAT = 100
MIN_BEATS = 2


@dataclass(frozen=True)
class PVRecording:
    """A pressure-volume recording in SI units: the catheter's volume (offset included)."""

    time_s: np.ndarray
    pressure_pa: np.ndarray
    volume_m3: np.ndarray
    period_s: float
    first_beat_s: float
    parallel_conductance_m3: float | None
    path: Path

    @property
    def beats(self) -> float:
        return float((self.time_s[-1] - self.time_s[0]) / self.period_s)

    def beat_time_s(self) -> np.ndarray:
        """Each sample's time since the start of its beat, in [0, period)."""
        return np.mod(self.time_s - self.first_beat_s, self.period_s)


def read_pv_loop(loop_csv: str | Path, subject_yaml: str | Path) -> PVRecording:
    """Read and check both files (module docstring)."""
    subject = read_yaml(subject_yaml, SUBJECT_SCHEMA)
    rate = float(subject["heart_rate_bpm"])
    if not HEART_RATE_BPM[0] <= rate <= HEART_RATE_BPM[1]:
        raise InputError(
            subject_yaml,
            "heart_rate_bpm",
            f"{rate:g} beats/min is outside {HEART_RATE_BPM[0]:g}-{HEART_RATE_BPM[1]:g}, "
            "the range of a heart (a period in s or ms?)",
        )
    columns = read_csv_columns(loop_csv, numeric=("time_s", "pressure_pa", "volume_m3"))
    time_s, pressure, volume = columns["time_s"], columns["pressure_pa"], columns["volume_m3"]
    require_non_decreasing(loop_csv, "time_s", time_s, strict=True)
    period = 60.0 / rate
    step = np.diff(time_s)
    if step.size == 0 or np.any(np.abs(step - np.median(step)) > SAMPLING_JITTER * np.median(step)):
        raise InputError(
            loop_csv,
            "time_s",
            f"not sampled at a constant rate (steps {step.min():.4g}-{step.max():.4g} s)",
        )
    if period / np.median(step) < MIN_SAMPLES_PER_BEAT:
        raise InputError(
            loop_csv,
            "time_s",
            f"a sample every {np.median(step):.4g} s resolves the "
            f"{period:.4g} s beat in fewer than {MIN_SAMPLES_PER_BEAT} "
            f"samples (times in ms, or heart_rate_bpm of {subject_yaml} wrong?)",
        )
    span = time_s[-1] - time_s[0] + float(np.median(step))  # each sample stands for one step
    if span < MIN_BEATS * period * (1.0 - SAMPLING_JITTER):
        raise InputError(
            loop_csv,
            "time_s",
            f"{span:.4g} s of recording is fewer than {MIN_BEATS} beats of {period:.4g} s",
        )
    first = float(subject["first_beat_s"])
    if not time_s[0] - period <= first <= time_s[-1]:
        raise InputError(
            subject_yaml,
            "first_beat_s",
            f"{first:g} s is not within the recording ({time_s[0]:g}-{time_s[-1]:g} s)",
        )
    peak, lowest = float(np.max(pressure)), float(np.min(pressure))
    if not PEAK_PRESSURE_PA[0] <= peak <= PEAK_PRESSURE_PA[1]:
        raise InputError(
            loop_csv,
            "pressure_pa",
            f"peak pressure {peak:.4g} Pa is outside "
            f"{PEAK_PRESSURE_PA[0]:g}-{PEAK_PRESSURE_PA[1]:g} Pa, "
            "that of a beating ventricle (mmHg or kPa instead of Pa?)",
        )
    if lowest < LOWEST_PRESSURE_PA:
        raise InputError(
            loop_csv,
            "pressure_pa",
            f"lowest pressure {lowest:.4g} Pa is below {LOWEST_PRESSURE_PA:g} Pa",
        )
    offset = subject["parallel_conductance_m3"]
    if offset is not None and float(offset) > volume.min() - VOLUME_M3[0]:
        raise InputError(
            subject_yaml,
            "parallel_conductance_m3",
            f"{float(offset):.4g} m3 leaves less than {VOLUME_M3[0]:g} m3 of the recording's "
            f"smallest volume, {volume.min():.4g} m3, in the ventricle (mL instead of m3?)",
        )
    corrected = volume - (0.0 if offset is None else float(offset))
    if not (VOLUME_M3[0] <= corrected.min() and corrected.max() <= VOLUME_M3[1]):
        raise InputError(
            loop_csv,
            "volume_m3",
            f"volumes {corrected.min():.4g}-{corrected.max():.4g} m3 (parallel "
            "conductance removed) are outside "
            f"{VOLUME_M3[0]:g}-{VOLUME_M3[1]:g} m3, those of a ventricle (mL or uL instead of m3?)",
        )
    return PVRecording(
        time_s,
        pressure,
        volume,
        period,
        first,
        None if offset is None else float(offset),
        Path(loop_csv),
    )
