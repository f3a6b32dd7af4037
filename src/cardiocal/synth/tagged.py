"""Digital phantom of the long-axis tagged MRI (Zhu 2014, section 5.2, Figs 8-9).

The truth run's displacement of the wall on the slice (``data/truth/truth_run/case_<X>_slice.h5``)
is interpolated in time (cubic spline over the solver steps) and in the slice (piecewise linear
over the sampled wall points, nearest value outside them), projected on the slice's in-plane axes
(the through-plane motion is what the slice cannot see: tissue leaves and enters the plane), and
rendered frame by frame as SPAMM-tagged magnitude images (:mod:`cardiocal.imaging.tagged`).
Written as ``data/raw/tagged/case_<X>.h5`` with ``tagged/sectors.yaml`` (format in
data/raw/README.md). Cases without a truth-run slice are skipped.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np
import yaml
from scipy.interpolate import CubicSpline, LinearNDInterpolator

from cardiocal.errors import InputError
from cardiocal.imaging.tagged import (
    SliceGrid,
    TagSettings,
    displacement_in_time,
    render_tagged_frame,
)
from cardiocal.io import atomic_hdf5, atomic_path, put_dataset
from cardiocal.synth.phantom import PhantomGeometry
from cardiocal.synth.truth_run import TRUTH_RUN_DIR


def slice_grid(spec: dict[str, Any]) -> SliceGrid:
    pixel = float(spec["image_pixel_mm"])
    c1_low, c1_high = spec["c1_range_mm"]
    c2_low, c2_high = spec["image_c2_range_mm"]
    shape = (int(round((c2_high - c2_low) / pixel)), int(round((c1_high - c1_low) / pixel)))
    return SliceGrid(shape, (pixel, pixel), (c1_low + 0.5 * pixel, c2_low + 0.5 * pixel))


def _slice_samples(slice_h5: Path, axes: np.ndarray, origin: np.ndarray):
    """(time_s, in-plane reference coordinates (n, 2), displacement (time, n, 3) in the slice's
    components (c1, c2, normal)) of the truth run's slice samples."""
    with h5py.File(slice_h5, "r") as handle:
        time_s = handle["time_s"][()]
        reference = handle["reference_mm"][()]
        displacement = handle["displacement_mm"][()].astype(float)
    frame = np.vstack([axes, np.cross(axes[0], axes[1])])
    return time_s, (reference - origin) @ axes.T, np.einsum("tnk,ak->tna", displacement, frame)


def in_plane_displacement(slice_h5: Path, axes: np.ndarray, origin: np.ndarray):
    """u(X, t) in the slice's in-plane coordinates from the truth run's samples
    (:func:`cardiocal.imaging.tagged.displacement_in_time`)."""
    time_s, coordinates, displacement = _slice_samples(slice_h5, axes, origin)
    return displacement_in_time(time_s, coordinates, displacement[..., :2])


def truth_on_grid(
    slice_h5: Path, grid: SliceGrid, axes: np.ndarray, origin: np.ndarray, time_s: np.ndarray
) -> np.ndarray:
    """The truth displacement (time, rows, cols, 3) at the reference pixel centres of ``grid``, in
    the components (c1, c2, normal), piecewise linear over the sampled wall points and NaN off the
    wall (for tests and benchmarks: the workflow never reads the truth)."""
    samples_s, coordinates, displacement = _slice_samples(slice_h5, axes, origin)
    centres = grid.pixel_centres_mm().reshape(-1, 2)
    in_time = CubicSpline(samples_s, displacement, axis=0)(np.asarray(time_s, dtype=float))
    return np.stack(
        [
            LinearNDInterpolator(coordinates, values)(centres).reshape(grid.shape + (3,))
            for values in in_time
        ]
    )


def frame_times_s(spec: dict[str, Any]) -> np.ndarray:
    """The frame times (s) of the tagged series of ``spec`` (``tagged_slice`` of the truth)."""
    return np.arange(spec["frames"]) * float(spec["frame_interval_s"])


def render_series(
    truth: dict[str, Any], case: str, seed: int, truth_run_dir: Path = TRUTH_RUN_DIR
) -> np.ndarray:
    """The tagged magnitude frames (frames, rows, cols; float32, as stored) of ``case``: the truth
    run's slice motion rendered at :func:`frame_times_s`, the noise drawn from the generator
    seeded (``seed``, 100 + the case's index among the truth's sorted cases)."""
    spec = truth["tagged_slice"]
    geometry = PhantomGeometry.from_truth(truth)
    axes = np.asarray(spec["axes"], dtype=float)
    origin = np.asarray(spec["origin_mm"], dtype=float)
    grid = slice_grid(spec)
    settings = TagSettings(**spec["tags"])

    def tissue(points_2d: np.ndarray) -> np.ndarray:
        return geometry.regions(origin + points_2d @ axes)["solid"]

    slice_h5 = Path(truth_run_dir) / f"case_{case}_slice.h5"
    if not slice_h5.is_file():
        raise InputError(
            slice_h5,
            None,
            "missing: the truth run's tagged slice (cardiocal synth --stage truth_run writes it)",
        )
    displacement = in_plane_displacement(slice_h5, axes, origin)
    index = sorted(truth["apex_motion"]["cases"]).index(case)
    rng = np.random.default_rng([seed, 100 + index])
    return np.stack(
        [
            render_tagged_frame(grid, t, displacement(t), tissue, settings, rng)
            for t in frame_times_s(spec)
        ]
    ).astype(np.float32)


def synthesize(
    truth: dict[str, Any], raw_dir: Path, seed: int, truth_run_dir: Path = TRUTH_RUN_DIR
) -> list[Path]:
    spec = truth["tagged_slice"]
    axes = np.asarray(spec["axes"], dtype=float)
    origin = np.asarray(spec["origin_mm"], dtype=float)
    grid = slice_grid(spec)
    frame_times = frame_times_s(spec)
    written = []
    for case in sorted(truth["apex_motion"]["cases"]):
        frames = render_series(truth, case, seed, truth_run_dir)
        path = raw_dir / "tagged" / f"case_{case}.h5"
        with atomic_hdf5(path) as handle:
            dataset = handle.create_dataset("frames", data=frames, compression="gzip")
            dataset.attrs["units"] = "1"
            put_dataset(handle, "frame_time_s", frame_times, "s")
            handle.attrs["pixel_spacing_mm"] = grid.spacing_mm
            handle.attrs["origin_mm"] = grid.origin_mm
            handle.attrs["slice_origin_mm"] = origin
            handle.attrs["slice_axes"] = axes
        written.append(path)
    sectors = raw_dir / "tagged" / "sectors.yaml"
    with atomic_path(sectors) as tmp:
        tmp.write_text(
            "# Sectors near the mid-ventricle "
            "(Zhu 2014 Fig 9), polygons in slice coordinates (mm).\n"
            + yaml.safe_dump({"sectors": spec["sectors"]}, sort_keys=False)
        )
    written.append(sectors)
    return written
