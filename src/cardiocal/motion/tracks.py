"""Marker tracks as the cameras deliver them: one row per camera, frame and marker.

CSV columns ``time_s, camera, marker, x_px, y_px`` (format in data/raw/README.md). A marker may be
missing from a frame. Within one (camera, marker) series the time must strictly increase.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import read_csv_columns
from cardiocal.motion.cameras import AXES, CameraRig

TRACK_COLUMNS = ("time_s", "camera", "marker", "x_px", "y_px")


@dataclass(frozen=True)
class MarkerTracks:
    """Validated marker tracks (one entry per row of the CSV)."""

    path: Path
    time_s: np.ndarray
    camera: np.ndarray  # str
    marker: np.ndarray  # int
    x_px: np.ndarray
    y_px: np.ndarray

    def markers(self) -> list[int]:
        return sorted(set(self.marker.tolist()))


@dataclass(frozen=True)
class AxisObservations:
    """All measurements of one phantom coordinate of one marker, in mm, pooled over cameras."""

    time_s: np.ndarray
    position_mm: np.ndarray
    camera: np.ndarray


def read_marker_tracks(path: str | Path, rig: CameraRig) -> MarkerTracks:
    """Read and validate a marker-track CSV against the camera rig it was recorded with."""
    path = Path(path)
    columns = read_csv_columns(path, numeric=("time_s", "marker", "x_px", "y_px"), text=("camera",))
    unknown = sorted(set(columns["camera"]) - set(rig.cameras))
    if unknown:
        row = int(np.flatnonzero(columns["camera"] == unknown[0])[0]) + 2
        raise InputError(
            path,
            "camera",
            f"unknown camera {unknown[0]!r} at line {row} "
            f"(cameras file has: {', '.join(rig.cameras)})",
        )
    marker = columns["marker"]
    if np.any(marker != np.round(marker)) or np.any(marker < 1):
        row = int(np.flatnonzero((marker != np.round(marker)) | (marker < 1))[0]) + 2
        raise InputError(path, "marker", f"marker ids must be positive integers (line {row})")
    marker = marker.astype(int)
    time_s = columns["time_s"]
    for camera in rig.cameras:
        for marker_id in np.unique(marker):
            rows = np.flatnonzero((columns["camera"] == camera) & (marker == marker_id))
            steps = np.diff(time_s[rows])
            if np.any(steps <= 0):
                bad = rows[int(np.flatnonzero(steps <= 0)[0]) + 1] + 2
                raise InputError(
                    path,
                    "time_s",
                    "time does not increase for camera "
                    f"{camera!r}, marker {marker_id} at line {bad}",
                )
    return MarkerTracks(
        path, time_s, columns["camera"].astype(str), marker, columns["x_px"], columns["y_px"]
    )


def axis_observations(
    tracks: MarkerTracks, rig: CameraRig, marker: int, axis: str, cameras: list[str] | None = None
) -> AxisObservations:
    """Phantom coordinate ``axis`` (mm) of ``marker`` from every camera that shows
    it, time-sorted."""
    if axis not in AXES:
        raise ValueError(f"axis must be one of {AXES}")
    times, values, names = [], [], []
    for camera in rig.cameras_showing(axis):
        if cameras is not None and camera.name not in cameras:
            continue
        rows = (tracks.camera == camera.name) & (tracks.marker == marker)
        image_axis = 0 if camera.axis_of(0) == axis else 1
        pixels = (tracks.x_px, tracks.y_px)[image_axis][rows]
        times.append(tracks.time_s[rows])
        values.append(camera.pixels_to_mm(pixels, image_axis))
        names.append(np.full(rows.sum(), camera.name))
    if not times or sum(t.size for t in times) == 0:
        raise InputError(
            tracks.path, "marker", f"no camera observes axis {axis} of marker {marker}"
        )
    time_s = np.concatenate(times)
    order = np.argsort(time_s, kind="stable")
    return AxisObservations(
        time_s[order], np.concatenate(values)[order], np.concatenate(names)[order]
    )
