"""HDF5 layout of a fitted apex motion (``results/motion/case_<X>.h5``) and its validating reader.

/time_s, /w_mm, /theta_rad, /w_rate_mm_per_s, /theta_rate_rad_per_s   uniform grid
/raw/w/{time_s, w_mm, camera, weight, inlier}                         points used for w
/raw/theta/{time_s, theta_rad, camera, weight, inlier}                points used for theta
/fit (attrs)  w_residual_rms_mm, theta_residual_rms_rad, *_robust_sd, *_outliers, *_points
/meta         provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`

:func:`read_apex_motion` gives the grid the FE drive needs; :func:`read_apex_motion_fit` adds the
camera points and fit statistics the figure and the caption show.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import cast

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import Meta, atomic_hdf5, open_hdf5, put_dataset, read_attribute, read_dataset
from cardiocal.motion.apex import ApexMotion, FittedSignal

LAYOUT = "cardiocal.apex_motion/2"
#: the fitted signals: name -> (raw dataset, units)
SIGNALS = {"w": ("w_mm", "mm"), "theta": ("theta_rad", "rad")}
GRID_DATASETS = {
    "time_s": "s",
    "w_mm": "mm",
    "theta_rad": "rad",
    "w_rate_mm_per_s": "mm/s",
    "theta_rate_rad_per_s": "rad/s",
}


@dataclass(frozen=True)
class ApexMotionTable:
    """The fitted apex motion on its uniform grid, as later stages (the FE drive) read it."""

    time_s: np.ndarray
    w_mm: np.ndarray
    theta_rad: np.ndarray
    w_rate_mm_per_s: np.ndarray
    theta_rate_rad_per_s: np.ndarray
    centre_mm: tuple[float, float, float]
    radius_mm: float

    @classmethod
    def from_motion(cls, motion: ApexMotion) -> ApexMotionTable:
        """The grid of a fitted motion without its raw data: what :func:`read_apex_motion`
        returns for it."""
        return cls(  # type: ignore[misc]  # five grid datasets first
            *(getattr(motion, name) for name in GRID_DATASETS),
            centre_mm=motion.centre_mm,
            radius_mm=motion.radius_mm,
        )

    def at(self, time_s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(w_mm, theta_rad) at arbitrary times by linear interpolation of the 1 ms grid."""
        return np.interp(time_s, self.time_s, self.w_mm), np.interp(
            time_s, self.time_s, self.theta_rad
        )


@dataclass(frozen=True)
class CameraPoints:
    """The camera points of one signal: time (s), value (mm or rad), and whether each was fitted
    with a residual within the outlier threshold; and the fit's residual RMS (same units)."""

    time_s: np.ndarray
    value: np.ndarray
    inlier: np.ndarray
    residual_rms: float


@dataclass(frozen=True)
class ApexMotionFit:
    """The fitted grid with the camera points behind each signal (``points["w"]``,
    ``["theta"]``)."""

    table: ApexMotionTable
    points: dict[str, CameraPoints]


def _write_raw(group: h5py.Group, signal: FittedSignal, value_name: str, units: str) -> None:
    put_dataset(group, "time_s", signal.raw_time_s, "s")
    put_dataset(group, value_name, signal.raw_value, units)
    group.create_dataset("camera", data=signal.raw_camera.astype("S"))
    put_dataset(
        group, "weight", signal.weights, "1", "final Tukey bisquare weight (0: screened out)"
    )
    put_dataset(
        group, "inlier", signal.inlier, "1", "fitted, and residual within the outlier threshold"
    )


def write_apex_motion(path: str | Path, motion: ApexMotion, case: str, meta: Meta) -> None:
    """Write the fitted motion atomically (layout in the module docstring)."""
    with atomic_hdf5(path, meta, LAYOUT) as handle:
        handle.attrs["case"] = case
        handle.attrs["apex_centre_mm"] = motion.centre_mm
        handle.attrs["apex_radius_mm"] = motion.radius_mm
        for name, units in GRID_DATASETS.items():
            put_dataset(handle, name, getattr(motion, name), units)
        _write_raw(handle.create_group("raw/w"), motion.w, "w_mm", "mm")
        _write_raw(handle.create_group("raw/theta"), motion.theta, "theta_rad", "rad")
        fit = handle.create_group("fit")
        for label, signal, units in (("w", motion.w, "mm"), ("theta", motion.theta, "rad")):
            suffix = "mm" if units == "mm" else "rad"
            fit.attrs[f"{label}_residual_rms_{suffix}"] = signal.fit.residual_rms
            fit.attrs[f"{label}_robust_sd_{suffix}"] = signal.fit.robust_sd
            fit.attrs[f"{label}_outliers"] = int((~signal.inlier).sum())
            fit.attrs[f"{label}_points"] = int(signal.inlier.size)


def read_apex_motion(path: str | Path) -> ApexMotionTable:
    """Read the fitted motion grid, checking datasets, units, NaNs and a uniform increasing time."""
    path = Path(path)
    with open_hdf5(path, LAYOUT) as handle:
        return _read_table(path, handle)


def read_apex_motion_fit(path: str | Path) -> ApexMotionFit:
    """Read the grid (as :func:`read_apex_motion`) and each signal's camera points and fit."""
    path = Path(path)
    with open_hdf5(path, LAYOUT) as handle:
        table = _read_table(path, handle)
        points = {}
        for name, (key, units) in SIGNALS.items():
            where = f"raw/{name}"
            if where not in handle:
                raise InputError(path, where, "missing group")
            group = handle[where]
            time_s = read_dataset(path, group, "time_s", "s", (-1,))
            rms = f"{name}_residual_rms_{units}"
            if "fit" not in handle:
                raise InputError(path, "fit", "missing group")
            points[name] = CameraPoints(
                time_s,
                read_dataset(path, group, key, units, time_s.shape),
                read_dataset(path, group, "inlier", "1", time_s.shape).astype(bool),
                float(read_attribute(path, handle["fit"], rms)),
            )
    return ApexMotionFit(table, points)


def _read_table(path: Path, handle: h5py.File) -> ApexMotionTable:
    arrays = {
        name: read_dataset(path, handle, name, units) for name, units in GRID_DATASETS.items()
    }
    centre = cast(
        tuple[float, float, float],
        tuple(float(c) for c in read_attribute(path, handle, "apex_centre_mm")),
    )
    radius = float(read_attribute(path, handle, "apex_radius_mm"))
    if np.any(np.diff(arrays["time_s"]) <= 0):
        raise InputError(path, "time_s", "time does not increase")
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) != 1:
        raise InputError(path, "time_s", f"grid datasets differ in shape: {sorted(shapes)}")
    return ApexMotionTable(**arrays, centre_mm=centre, radius_mm=radius)
