"""The truth run's files: where they are and how the marker positions are written and read.

Apart from :mod:`cardiocal.synth.truth_run` (which computes them with the FE solver) so that the
marker tracks (:mod:`cardiocal.synth.markers`), which the truth run's motion also comes from, read
them without an import cycle. ``case_<X>_positions.csv``: columns ``time_s, marker, x_mm, y_mm,
z_mm``, every marker's position at every camera frame.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from cardiocal.io import atomic_path, read_csv_columns

#: the shipped truth run, next to data/truth/truth.yaml (``cardiocal synth`` uses the one next to
#: its ``--truth``)
TRUTH_RUN_DIR = Path(__file__).resolve().parents[3] / "data" / "truth" / "truth_run"


def write_positions_csv(path: Path, frames: np.ndarray, positions: dict[int, np.ndarray]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time_s", "marker", "x_mm", "y_mm", "z_mm"])
        for marker, xyz in sorted(positions.items()):
            for time_s, (x, y, z) in zip(frames, xyz, strict=True):
                writer.writerow([f"{time_s:.4f}", marker, f"{x:.5f}", f"{y:.5f}", f"{z:.5f}"])


def read_positions_csv(path: Path) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    columns = read_csv_columns(path, numeric=("time_s", "marker", "x_mm", "y_mm", "z_mm"))
    markers = columns["marker"].astype(int)
    positions = {
        int(m): np.stack([columns[k][markers == m] for k in ("x_mm", "y_mm", "z_mm")], axis=1)
        for m in np.unique(markers)
    }
    first = int(np.unique(markers)[0])
    return columns["time_s"][markers == first], positions
