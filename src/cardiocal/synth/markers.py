"""Digital phantom of the camera marker tracks (Zhu 2014, section 3, Figs 1(c), 2-4).

Truth: the apex plane moves by a translation w(t) along the long axis and a rotation theta(t)
about it, each a periodic cubic spline through keyframes of a normalised shape, scaled so that
the extreme |w| and theta equal the values the paper reports (|w| = 22 mm; theta = 22.6 deg for
case A, 38.7 deg for case B). The apex marker (5) sits on the rim of the apex plane; its position
is projected into each camera of the rig, with Gaussian pixel noise, a fraction of dropped rows
and a fraction of gross outliers (a mis-detected marker), as a lab's tracking software exports it.

The truth parameters live in ``data/truth/truth.yaml`` (keys ``apex_plane``, ``apex_motion``,
``cameras``); only what a lab would have (the camera calibration and the tracks) goes to
``data/raw/markers/``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.interpolate import CubicSpline

from cardiocal.errors import InputError
from cardiocal.io import atomic_path
from cardiocal.motion.apex import marker_displacement
from cardiocal.motion.cameras import Camera
from cardiocal.synth.truth_run_files import TRUTH_RUN_DIR, read_positions_csv


@dataclass(frozen=True)
class TruthApexMotion:
    """Periodic truth motion of the apex plane: w(t) in mm and theta(t) in rad."""

    w_spline: CubicSpline
    theta_spline: CubicSpline

    @classmethod
    def from_truth(cls, motion: dict[str, Any], case: str) -> TruthApexMotion:
        keyframes = np.asarray(motion["keyframes_t_s"], dtype=float)
        entry = motion["cases"][case]
        w_shape = CubicSpline(keyframes, entry["w_shape"], bc_type="periodic")
        theta_shape = CubicSpline(keyframes, entry["theta_shape"], bc_type="periodic")
        fine = np.linspace(keyframes[0], keyframes[-1], 20001)
        w_extreme = w_shape(fine)[np.argmax(np.abs(w_shape(fine)))]
        theta_extreme = theta_shape(fine)[np.argmax(np.abs(theta_shape(fine)))]
        w_scale = float(entry["w_extreme_mm"]) / w_extreme
        theta_scale = np.deg2rad(float(entry["theta_extreme_deg"])) / theta_extreme
        return cls(
            CubicSpline(keyframes, np.asarray(entry["w_shape"]) * w_scale, bc_type="periodic"),
            CubicSpline(
                keyframes, np.asarray(entry["theta_shape"]) * theta_scale, bc_type="periodic"
            ),
        )

    def w_mm(self, time_s: np.ndarray) -> np.ndarray:
        return self.w_spline(time_s)

    def theta_rad(self, time_s: np.ndarray) -> np.ndarray:
        return self.theta_spline(time_s)

    def apex_marker_position_mm(
        self, time_s: np.ndarray, centre_mm, radius_mm: float
    ) -> np.ndarray:
        """Position (n, 3) of the apex marker, at O + (0, r, 0) in the reference, by eq. 1."""
        u, v = marker_displacement(self.theta_rad(time_s), radius_mm)
        reference = np.asarray(centre_mm, dtype=float) + np.array([0.0, radius_mm, 0.0])
        return reference + np.stack([u, v, self.w_mm(time_s)], axis=1)


def rig_from_truth(cameras: dict[str, Any]) -> dict[str, Camera]:
    return {
        name: Camera(
            name,
            float(c["scale_mm_per_px"]),
            tuple(c["origin_px"]),
            c["image_x_axis"],
            c["image_y_axis"],
        )
        for name, c in cameras["rig"].items()
    }


def render_tracks(
    frame_time_s: np.ndarray,
    marker_positions_mm: dict[int, np.ndarray],
    rig: dict[str, Camera],
    cameras: dict[str, Any],
    rng: np.random.Generator,
) -> list[tuple[float, str, int, float, float]]:
    """Rows (time_s, camera, marker, x_px, y_px) as a tracker exports them: noise, drops, outliers.

    Each camera reports only the markers ``cameras["tracks"][camera]`` lists."""
    rows = []
    noise_px = float(cameras["pixel_noise_px"])
    low_px, high_px = cameras["outlier_offset_px"]
    for frame, time_s in enumerate(frame_time_s):
        for camera in rig.values():
            for marker, positions in sorted(marker_positions_mm.items()):
                if marker not in cameras["tracks"][camera.name]:
                    continue
                pixels = camera.mm_to_pixels(positions[frame]) + rng.normal(0.0, noise_px, 2)
                if rng.random() < float(cameras["outlier_fraction"]):
                    angle = rng.uniform(0, 2 * np.pi)
                    pixels = pixels + rng.uniform(low_px, high_px) * np.array(
                        [np.cos(angle), np.sin(angle)]
                    )
                if rng.random() < float(cameras["drop_fraction"]):
                    continue
                rows.append(
                    (float(time_s), camera.name, marker, float(pixels[0]), float(pixels[1]))
                )
    return rows


def write_tracks_csv(path: Path, rows: list[tuple[float, str, int, float, float]]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time_s", "camera", "marker", "x_px", "y_px"])
        for time_s, camera, marker, x_px, y_px in rows:
            writer.writerow([f"{time_s:.4f}", camera, marker, f"{x_px:.2f}", f"{y_px:.2f}"])


def write_cameras_yaml(path: Path, cameras: dict[str, Any], apex_plane: dict[str, Any]) -> None:
    document = {
        "cameras": {name: dict(c) for name, c in cameras["rig"].items()},
        "apex_plane": {
            "centre_mm": list(apex_plane["centre_mm"]),
            "radius_mm": apex_plane["radius_mm"],
        },
    }
    header = "# Camera calibration of the marker-tracking rig (format: data/raw/README.md).\n"
    with atomic_path(path) as tmp:
        tmp.write_text(header + yaml.safe_dump(document, sort_keys=False))


def frame_times(cameras: dict[str, Any], period_s: float) -> np.ndarray:
    n_frames = int(round(period_s * float(cameras["frame_rate_hz"])))
    return np.arange(n_frames + 1) / float(cameras["frame_rate_hz"])


def case_rows(
    truth: dict[str, Any],
    case: str,
    seed: int,
    index: int,
    surface_markers: dict[int, np.ndarray] | None = None,
) -> list[tuple[float, str, int, float, float]]:
    """Camera rows of one case: the apex marker from the truth motion, plus the surface markers'
    truth-run positions at the frame times (``surface_markers``, {marker: (n_frames, 3)} in mm)."""
    motion, cameras, plane = truth["apex_motion"], truth["cameras"], truth["apex_plane"]
    times = frame_times(cameras, float(motion["period_s"]))
    truth_motion = TruthApexMotion.from_truth(motion, case)
    positions = {
        int(motion["apex_marker"]): truth_motion.apex_marker_position_mm(
            times, plane["centre_mm"], plane["radius_mm"]
        )
    }
    positions.update(surface_markers or {})
    return render_tracks(
        times, positions, rig_from_truth(cameras), cameras, np.random.default_rng([seed, index])
    )


def synthesize(
    truth: dict[str, Any], raw_dir: Path, seed: int, truth_run_dir: Path | None = None
) -> list[Path]:
    """Write ``markers/cameras.yaml`` and ``markers/case_<X>.csv`` for every truth case.

    Markers 1-4 come from the truth run (``<truth_run_dir>/case_<X>_positions.csv``, default the
    shipped one; recomputed by ``cardiocal synth --stage truth_run``): without it the tracks would
    lack them, so a missing file is an error.
    """
    truth_run_dir = TRUTH_RUN_DIR if truth_run_dir is None else Path(truth_run_dir)
    written = [raw_dir / "markers" / "cameras.yaml"]
    write_cameras_yaml(written[0], truth["cameras"], truth["apex_plane"])
    for index, case in enumerate(sorted(truth["apex_motion"]["cases"])):
        positions_csv = truth_run_dir / f"case_{case}_positions.csv"
        if not positions_csv.is_file():
            raise InputError(
                positions_csv,
                None,
                "missing: the truth run of the surface markers "
                "(cardiocal synth --stage truth_run writes it)",
            )
        _, surface = read_positions_csv(positions_csv)
        surface.pop(int(truth["apex_motion"]["apex_marker"]), None)
        path = raw_dir / "markers" / f"case_{case}.csv"
        write_tracks_csv(path, case_rows(truth, case, seed, index, surface))
        written.append(path)
    return written
