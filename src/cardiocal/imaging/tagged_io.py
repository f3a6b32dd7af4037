"""Readers of the tagged-MRI series and its sector definitions (format: data/raw/README.md).

``tagged/case_<X>.h5``:
    /frames          (time, rows, cols) magnitude images
    /frame_time_s    (time,) strictly increasing, first frame = reference (tags written)
    attrs: pixel_spacing_mm (row, col), origin_mm (c1, c2) of pixel (0, 0),
           slice_origin_mm (3,) and slice_axes (2, 3): phantom position of in-plane (0, 0) and the
           phantom directions of the in-plane axes c1 (columns) and c2 (rows).
``tagged/sectors.yaml``:
    sectors: {<name>: {polygon_mm: [[c1, c2], ...]}}   in-plane slice coordinates
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.imaging.strain import polygon_mask
from cardiocal.imaging.tagged import SliceGrid
from cardiocal.io import open_hdf5, read_attribute, read_yaml, require_file

SECTORS_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "required": ["sectors"],
    "properties": {
        "sectors": {
            "type": "object",
            "minProperties": 1,
            "additionalProperties": {
                "type": "object",
                "required": ["polygon_mm"],
                "additionalProperties": False,
                "properties": {
                    "polygon_mm": {
                        "type": "array",
                        "minItems": 3,
                        "items": {
                            "type": "array",
                            "items": {"type": "number"},
                            "minItems": 2,
                            "maxItems": 2,
                        },
                    }
                },
            },
        }
    },
}


@dataclass(frozen=True)
class TaggedSeries:
    frames: np.ndarray
    frame_time_s: np.ndarray
    grid: SliceGrid
    slice_origin_mm: np.ndarray
    slice_axes: np.ndarray
    path: Path

    def phantom_points_mm(self, in_plane_mm: np.ndarray) -> np.ndarray:
        """Phantom coordinates (3, n) of in-plane points (n, 2) of the slice:
        slice_origin_mm + c1 axis_1 + c2 axis_2."""
        axes = np.asarray(self.slice_axes, dtype=float)
        return (np.asarray(self.slice_origin_mm, dtype=float) + in_plane_mm @ axes).T


def _attr(path: Path, handle: h5py.File, name: str, shape: tuple[int, ...]) -> np.ndarray:
    value = np.asarray(read_attribute(path, handle, name), dtype=float)
    if value.shape != shape:
        raise InputError(path, name, f"expected an array of shape {shape}, got shape {value.shape}")
    if not np.all(np.isfinite(value)):
        raise InputError(path, name, f"not finite: {value.tolist()}")
    return value


def read_tagged_series(path: str | Path) -> TaggedSeries:
    """Read and validate a tagged series (module docstring)."""
    path = require_file(path)
    with open_hdf5(path) as handle:
        for name in ("frames", "frame_time_s"):
            if name not in handle:
                raise InputError(path, name, "missing dataset")
        frames_ds = handle["frames"]
        if frames_ds.ndim != 3:
            raise InputError(
                path,
                "frames",
                f"expected (time, rows, cols), got {frames_ds.ndim} "
                "dimensions (frames of different shapes cannot be stacked)",
            )
        frames = frames_ds[()].astype(np.float64)
        times = handle["frame_time_s"][()].astype(float)
        spacing = _attr(path, handle, "pixel_spacing_mm", (2,))
        origin = _attr(path, handle, "origin_mm", (2,))
        slice_origin = _attr(path, handle, "slice_origin_mm", (3,))
        slice_axes = _attr(path, handle, "slice_axes", (2, 3))
    if np.any(spacing <= 0):
        raise InputError(path, "pixel_spacing_mm", "spacing must be positive")
    gram = slice_axes @ slice_axes.T
    if not np.allclose(gram, np.eye(2), atol=1e-6):
        raise InputError(
            path,
            "slice_axes",
            "the two in-plane axes must be orthonormal, got lengths "
            f"{np.sqrt(np.diag(gram)).round(6).tolist()} and dot product {gram[0, 1]:.3g}",
        )
    if times.shape != (frames.shape[0],):
        raise InputError(path, "frame_time_s", f"{times.size} times for {frames.shape[0]} frames")
    if np.any(np.diff(times) <= 0):
        raise InputError(path, "frame_time_s", "frame times do not increase")
    if not np.all(np.isfinite(frames)):
        raise InputError(path, "frames", "contains NaN or infinite values")
    if frames.shape[0] < 2:
        raise InputError(path, "frames", "need a reference frame and at least one more")
    grid = SliceGrid(frames.shape[1:], tuple(spacing), tuple(origin))
    return TaggedSeries(frames, times, grid, slice_origin, slice_axes, path)


def read_sectors(path: str | Path, grid: SliceGrid) -> dict[str, np.ndarray]:
    """Sector masks (rows, cols) on ``grid``; a sector must lie inside the image and
    cover pixels."""
    document = read_yaml(path, SECTORS_SCHEMA)
    rows, cols = grid.shape
    low = np.array(grid.origin_mm) - 0.5 * np.array([grid.spacing_mm[1], grid.spacing_mm[0]])
    high = low + np.array([cols * grid.spacing_mm[1], rows * grid.spacing_mm[0]])
    masks = {}
    for name, entry in document["sectors"].items():
        polygon = np.asarray(entry["polygon_mm"], dtype=float)
        if np.any(polygon < low) or np.any(polygon > high):
            raise InputError(
                path,
                f"sectors.{name}.polygon_mm",
                "sector outside the image "
                f"({low.round(1).tolist()} to {high.round(1).tolist()} mm)",
            )
        mask = polygon_mask(grid, polygon)
        if not mask.any():
            raise InputError(path, f"sectors.{name}.polygon_mm", "sector covers no pixel centre")
        masks[str(name)] = mask
    return masks
