"""Markers 1-4 on the phantom surface (Zhu 2014, section 5.1, Figs 1(c) and 5).

A camera records two phantom coordinates of each marker; the third (depth) is unknown. The
markers are small beads embedded just under the surface, so a marker's reference position is
found by casting a ray from the camera side along the depth axis through its rest position (the
first frame) onto the outer surface of the mesh and going ``depth_mm`` inside.

Measured displacement of a marker component: the tracked coordinate minus its reference. The rest
position is known only to within the camera noise, so comparisons remove each series' mean
offset (one nuisance parameter a series, fitted by least squares). Mis-detections are screened
out first, as for the apex marker: points a robust GCV smoothing spline of the series flags as
outliers (:func:`cardiocal.motion.robust_smoothing_spline`) are not compared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from skfem import MeshTet2

from cardiocal.errors import InputError
from cardiocal.motion.cameras import AXES, CameraRig
from cardiocal.motion.spline import RobustSplineSettings, robust_smoothing_spline
from cardiocal.motion.tracks import MarkerTracks, axis_observations

COMPONENT_OF_AXIS = {"x": "u", "y": "v", "z": "w"}


def ray_surface_hit(
    mesh: MeshTet2, boundary: str, origin_mm: np.ndarray, direction: np.ndarray
) -> np.ndarray:
    """First intersection of the ray origin + s d (s > 0) with the straight-sided triangles of a
    boundary (Moller & Trumbore 1997)."""
    facets = mesh.facets[:, mesh.boundaries[boundary]]
    a, b, c = (mesh.p[:, facets[k]].T for k in range(3))
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = origin_mm - a
        bary_u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        bary_v = (q @ d) * inv
        distance = np.einsum("ij,ij->i", e2, q) * inv
        # a triangle parallel to the ray (det = 0) has NaN coordinates and is no hit
        hit = (
            (np.abs(det) > 1e-12)
            & (bary_u >= -1e-9)
            & (bary_v >= -1e-9)
            & (bary_u + bary_v <= 1 + 1e-9)
            & (distance > 0)
        )
    if not hit.any():
        raise InputError(
            None,
            "marker",
            f"the ray from {np.round(origin_mm, 2).tolist()} mm along "
            f"{d.round(3).tolist()} misses the {boundary!r} surface",
        )
    return origin_mm + distance[hit].min() * d


@dataclass(frozen=True)
class MarkerView:
    """How one camera sees the surface markers: its two phantom axes and the depth
    axis towards it."""

    camera: str
    axes: tuple[str, str]
    depth_axis: str  # e.g. "+x": the camera looks from +x towards -x

    @classmethod
    def of(cls, rig: CameraRig, camera: str, depth_axis: str) -> MarkerView:
        cam = rig.cameras[camera]
        axes = (cam.axis_of(0), cam.axis_of(1))
        if depth_axis[1] in axes:
            raise InputError(
                rig.path, f"cameras/{camera}", f"depth axis {depth_axis} is one the camera sees"
            )
        return cls(camera, axes, depth_axis)


@dataclass(frozen=True)
class MeasuredComponent:
    """One tracked displacement component of one marker: raw times and positions (mm)."""

    marker: int
    component: str  # "u", "v" or "w"
    time_s: np.ndarray
    position_mm: np.ndarray

    @property
    def name(self) -> str:
        return f"marker{self.marker}_{self.component}"


@dataclass(frozen=True)
class ScreenedAxis:
    """One tracked coordinate of one marker in one camera (mm), screened by its robust
    smoothing spline."""

    marker: int
    axis: str
    time_s: np.ndarray
    position_mm: np.ndarray
    #: the spline's final Tukey bisquare weight of every frame (0: screened out)
    weight: np.ndarray
    #: the frame was fitted and its residual is within the outlier threshold
    inlier: np.ndarray
    #: the spline at the first frame time: the coordinate's rest position (a single frame may be a
    #: mis-detection, and is noisy)
    rest_mm: float
    #: 1.4826 median |residual| of the spline
    robust_sd_mm: float

    @classmethod
    def fitted(
        cls,
        marker: int,
        axis: str,
        time_s: np.ndarray,
        position_mm: np.ndarray,
        screening: RobustSplineSettings,
    ) -> ScreenedAxis:
        fit = robust_smoothing_spline(time_s, position_mm, screening)
        return cls(
            marker,
            axis,
            time_s,
            position_mm,
            fit.weights,
            fit.inlier,
            float(fit.spline(time_s[0])),
            float(fit.robust_sd),
        )


@dataclass(frozen=True)
class ScreenedMarkers:
    """The surface markers as one camera saw them, every seen coordinate screened: the markers
    stage's result (``results/markers/case_<X>.h5``, :mod:`cardiocal.phantom.marker_store`)."""

    view: MarkerView
    axes: tuple[ScreenedAxis, ...]
    screening: RobustSplineSettings

    @property
    def marker_ids(self) -> tuple[int, ...]:
        return tuple(sorted({s.marker for s in self.axes}))

    def rest_position(self, marker: int) -> dict[str, float]:
        """The marker's two seen coordinates (mm) at rest."""
        return {s.axis: s.rest_mm for s in self.axes if s.marker == marker}

    def components(self) -> list[MeasuredComponent]:
        """The measured components, the spline's outliers left out."""
        return [
            MeasuredComponent(
                s.marker, COMPONENT_OF_AXIS[s.axis], s.time_s[s.inlier], s.position_mm[s.inlier]
            )
            for s in self.axes
        ]


def screen_markers(
    tracks: MarkerTracks,
    rig: CameraRig,
    view: MarkerView,
    markers: list[int],
    screening: RobustSplineSettings = RobustSplineSettings(),
) -> ScreenedMarkers:
    """Every seen coordinate of the markers with its robust smoothing spline, fitted once and
    shared by the rest positions and the screening of the compared points."""
    axes = []
    for marker in markers:
        for axis in view.axes:
            observed = axis_observations(tracks, rig, marker, axis, cameras=[view.camera])
            axes.append(
                ScreenedAxis.fitted(marker, axis, observed.time_s, observed.position_mm, screening)
            )
    return ScreenedMarkers(view, tuple(axes), screening)


def marker_reference(
    mesh: MeshTet2,
    surface: str,
    seen_mm: dict[str, float],
    view: MarkerView,
    depth_mm: float,
    far_mm: float = 1e3,
) -> np.ndarray:
    """Reference position (3,) of a marker embedded ``depth_mm`` under the surface
    (module docstring)."""
    sign = 1.0 if view.depth_axis[0] == "+" else -1.0
    depth_index = AXES.index(view.depth_axis[1])
    origin = np.zeros(3)
    for axis, value in seen_mm.items():
        origin[AXES.index(axis)] = value
    origin[depth_index] = sign * far_mm
    direction = np.zeros(3)
    direction[depth_index] = -sign
    return ray_surface_hit(mesh, surface, origin, direction) + depth_mm * direction


def model_at_frames(
    time_s: np.ndarray, displacement_mm: np.ndarray, frame_time_s: np.ndarray
) -> np.ndarray:
    """Simulated displacement (n_steps,) interpolated to the camera frames by a cubic spline
    (linear interpolation of a 20 ms step would err by ~0.2 mm at the sharp w peak)."""
    return CubicSpline(time_s, displacement_mm)(np.clip(frame_time_s, time_s[0], time_s[-1]))


def offset_free_residual(model_mm: np.ndarray, measured_position_mm: np.ndarray) -> np.ndarray:
    """model - (measured - reference) with the reference fitted: residual minus its mean."""
    residual = model_mm - measured_position_mm
    return residual - residual.mean()
