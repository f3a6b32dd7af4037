"""HDF5 layout of the screened surface markers (``results/markers/case_<X>.h5``) and its validating
reader: the markers stage, whose result every later rule that compares with markers 1-4 reads.

    /attrs                       case, camera, seen_axes ("x", "y"), depth_axis ("+z")
    /screening (attrs)           robust_iterations, tukey_c, outlier_threshold_sd
                                 (config ``motion.spline``)
    /marker_<id>/<axis>/         time_s, position_mm, weight, inlier   (one camera frame a row)
    /marker_<id>/<axis> (attrs)  rest_mm (the spline at the first frame), robust_sd_mm
    /meta                        provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`

Each seen coordinate of each marker is fitted once by the robust GCV smoothing spline
(:func:`cardiocal.motion.robust_smoothing_spline`); its outliers are left out of every comparison
and its value at the first frame is the marker's rest position, from which
:func:`cardiocal.phantom.stage.marker_references` casts the marker onto a mesh.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import Meta, atomic_hdf5, open_hdf5, put_dataset, read_attribute, read_dataset
from cardiocal.motion import read_cameras, read_marker_tracks
from cardiocal.motion.spline import RobustSplineSettings
from cardiocal.phantom.markers import MarkerView, ScreenedAxis, ScreenedMarkers, screen_markers

#: the store and version written to /meta (checked by the reader)
LAYOUT = "cardiocal.screened_markers/2"

_SERIES = {"time_s": "s", "position_mm": "mm", "weight": "1", "inlier": "1"}
_SCREENING = ("robust_iterations", "tukey_c", "outlier_threshold_sd")


def screen_raw_markers(
    tracks_csv: str | Path,
    cameras_yaml: str | Path,
    markers: Mapping[str, Any],
    screening: RobustSplineSettings = RobustSplineSettings(),
) -> ScreenedMarkers:
    """Read and validate the raw tracks and cameras and screen the markers ``markers["ids"]`` as the
    camera ``markers["camera"]`` sees them (config ``phantom_fe.markers``; ``screening`` from
    ``motion.spline``)."""
    rig = read_cameras(cameras_yaml)
    tracks = read_marker_tracks(tracks_csv, rig)
    view = MarkerView.of(rig, markers["camera"], markers["depth_axis"])
    return screen_markers(tracks, rig, view, [int(i) for i in markers["ids"]], screening)


def write_screened_markers(
    path: str | Path, screened: ScreenedMarkers, case: str, meta: Meta
) -> None:
    """Write the screened markers atomically (layout in the module docstring)."""
    with atomic_hdf5(path, meta, LAYOUT) as handle:
        handle.attrs["case"] = case
        handle.attrs["camera"] = screened.view.camera
        handle.attrs["seen_axes"] = list(screened.view.axes)
        handle.attrs["depth_axis"] = screened.view.depth_axis
        group = handle.create_group("screening")
        for name in _SCREENING:
            group.attrs[name] = getattr(screened.screening, name)
        for axis in screened.axes:
            series = handle.create_group(f"marker_{axis.marker}/{axis.axis}")
            put_dataset(series, "time_s", axis.time_s, "s")
            put_dataset(
                series, "position_mm", axis.position_mm, "mm", f"the tracked {axis.axis} coordinate"
            )
            put_dataset(
                series, "weight", axis.weight, "1", "final Tukey bisquare weight (0: screened out)"
            )
            put_dataset(
                series,
                "inlier",
                axis.inlier,
                "1",
                "fitted, and residual within the outlier threshold",
            )
            series.attrs["rest_mm"] = axis.rest_mm
            series.attrs["robust_sd_mm"] = axis.robust_sd_mm


def _read_series(path: Path, group: h5py.Group, where: str) -> dict[str, np.ndarray]:
    time_s = read_dataset(path, group, "time_s", "s", (-1,))
    arrays = {
        name: read_dataset(path, group, name, units, time_s.shape, finite=name != "inlier")
        for name, units in _SERIES.items()
    }
    if np.any(np.diff(arrays["time_s"]) < 0):
        raise InputError(path, f"{where}/time_s", "time decreases")
    return arrays


def read_screened_markers(path: str | Path) -> ScreenedMarkers:
    """Read the screened markers, checking every series' datasets, units, shapes and values."""
    path = Path(path)
    handle = open_hdf5(path, LAYOUT)
    with handle:
        camera, seen_axes, depth_axis = (
            read_attribute(path, handle, name) for name in ("camera", "seen_axes", "depth_axis")
        )
        seen = cast(tuple[str, str], tuple(str(a) for a in seen_axes))
        view = MarkerView(str(camera), seen, str(depth_axis))
        if "screening" not in handle or any(
            name not in handle["screening"].attrs for name in _SCREENING
        ):
            raise InputError(
                path, "screening", f"missing group or one of its attributes {_SCREENING}"
            )
        screening = RobustSplineSettings(
            *(handle["screening"].attrs[name].item() for name in _SCREENING)
        )
        axes = []
        markers = sorted(
            (name for name in handle if name.startswith("marker_")),
            key=lambda name: int(name.split("_", 1)[1]),
        )
        if not markers:
            raise InputError(path, "marker_<id>", "no marker group")
        for name in markers:
            for axis in seen:
                where = f"{name}/{axis}"
                if where not in handle:
                    raise InputError(path, where, "missing group")
                group = handle[where]
                arrays = _read_series(path, group, where)
                for attr in ("rest_mm", "robust_sd_mm"):
                    if attr not in group.attrs or not np.isfinite(group.attrs[attr]):
                        raise InputError(path, f"{where}.{attr}", "missing or not finite")
                axes.append(
                    ScreenedAxis(
                        int(name.split("_", 1)[1]),
                        axis,
                        arrays["time_s"],
                        arrays["position_mm"],
                        arrays["weight"],
                        arrays["inlier"].astype(bool),
                        float(group.attrs["rest_mm"]),
                        float(group.attrs["robust_sd_mm"]),
                    )
                )
    return ScreenedMarkers(view, tuple(axes), screening)
