"""Apex-plane kinematics from the apex marker (Zhu 2014, section 3, eq. 1, Figs 3-4).

The apex marker sits on the rim of the apex plane, at O + (0, r, 0) in the reference
configuration. A rigid rotation of the plane by theta about the long axis and a translation w
along it move the marker by (paper eq. 1)

    u = r sin(theta),    v = r (cos(theta) - 1),    w = w,

with theta > 0 turning the marker from +y towards +x. Given a measured in-plane position
(x, y) of the marker, theta is estimated from both components at once as

    theta = atan2(x - O_x, y - O_y) = atan2(u, r + v),

the angle of the point on the circle closest to the measurement (least squares on the circle),
which is exact for noise-free data and uses u and v symmetrically. The distance of the measured
point from O screens out detections that are not on the rim.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cardiocal.errors import InputError
from cardiocal.motion.cameras import CameraRig
from cardiocal.motion.spline import (
    MAD_TO_SD,
    RobustSplineFit,
    RobustSplineSettings,
    robust_smoothing_spline,
)
from cardiocal.motion.tracks import MarkerTracks, axis_observations


@dataclass(frozen=True)
class FittedSignal:
    """One fitted component (w or theta): every raw point, which were fitted, and the robust spline.

    ``screened`` marks the raw points passed to the spline (for theta, those on the rim).
    """

    raw_time_s: np.ndarray
    raw_value: np.ndarray
    raw_camera: np.ndarray
    screened: np.ndarray
    fit: RobustSplineFit

    @classmethod
    def fitted(
        cls, time_s, value, camera, screened, settings: RobustSplineSettings
    ) -> FittedSignal:
        return cls(
            time_s,
            value,
            camera,
            screened,
            robust_smoothing_spline(time_s[screened], value[screened], settings),
        )

    @property
    def inlier(self) -> np.ndarray:
        """Raw points that were fitted and kept by the robust fit."""
        inlier = np.zeros(self.raw_time_s.size, dtype=bool)
        inlier[self.screened] = self.fit.inlier
        return inlier

    @property
    def weights(self) -> np.ndarray:
        """Final robustness weight of every raw point (0 where screened out)."""
        weights = np.zeros(self.raw_time_s.size)
        weights[self.screened] = self.fit.weights
        return weights


@dataclass(frozen=True)
class ApexMotion:
    """Fitted apex-plane motion on a uniform grid (w in mm, theta in rad) and the data behind it."""

    time_s: np.ndarray
    w_mm: np.ndarray
    theta_rad: np.ndarray
    w_rate_mm_per_s: np.ndarray
    theta_rate_rad_per_s: np.ndarray
    w: FittedSignal
    theta: FittedSignal
    centre_mm: tuple[float, float, float]
    radius_mm: float


def marker_displacement(theta_rad: np.ndarray, radius_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """In-plane displacement (u, v) in mm of a rim point at radius r rotated by theta (eq. 1)."""
    theta_rad = np.asarray(theta_rad, dtype=float)
    return radius_mm * np.sin(theta_rad), radius_mm * (np.cos(theta_rad) - 1.0)


def apex_plane_displacement(
    reference_mm: np.ndarray, centre_mm, w_mm: float, theta_rad: float
) -> np.ndarray:
    """Displacement (n, 3) in mm of apex-plane points: rotation by theta about the long axis through
    the centre O, plus translation w along it — eq. 1 with r the point's distance from O (paper
    section 4.2.3)."""
    relative = np.asarray(reference_mm, dtype=float) - np.asarray(centre_mm, dtype=float)
    cos, sin = np.cos(theta_rad), np.sin(theta_rad)
    rotated_x = cos * relative[:, 0] + sin * relative[:, 1]
    rotated_y = -sin * relative[:, 0] + cos * relative[:, 1]
    displacement = np.zeros_like(relative)
    displacement[:, 0] = rotated_x - relative[:, 0]
    displacement[:, 1] = rotated_y - relative[:, 1]
    displacement[:, 2] = w_mm
    return displacement


#: the fitted motion's grid resolves the cycle in at least this many steps
MIN_GRID_STEPS = 10
#: the apex marker's frames start and end within this share of the cycle of its ends
PLAUSIBLE_SPAN_SLACK = 0.1
#: the apex marker lies within this share of the disk's radius of the rim, and at rest of the plane
PLAUSIBLE_RIM_SHARE = 0.25


def require_grid_resolves_cycle(
    cycle_period_s: float, grid_step_s: float, source: str | None = None
) -> None:
    """One line naming ``motion.grid_step_s`` (in the config ``source``) unless the grid resolves
    the cycle in :data:`MIN_GRID_STEPS` steps at least."""
    if cycle_period_s / grid_step_s < MIN_GRID_STEPS:
        raise InputError(
            source,
            "motion.grid_step_s",
            f"{grid_step_s:g} s resolves the {cycle_period_s:g} s "
            f"cycle in fewer than {MIN_GRID_STEPS} steps",
        )


def theta_observations(
    tracks: MarkerTracks, rig: CameraRig, marker: int, settings: RobustSplineSettings
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """theta (rad) of the apex marker at every frame where both in-plane coordinates were seen.

    Returns (time_s, theta_rad, camera label "x-camera+y-camera", on_rim): ``on_rim`` is False
    where the marker lies off the rim by more than ``outlier_threshold_sd`` robust SDs of the
    radial distance (a mis-detection; such frames are not fitted).
    """
    x_obs = axis_observations(tracks, rig, marker, "x")
    y_obs = axis_observations(tracks, rig, marker, "y")
    common, ix, iy = np.intersect1d(x_obs.time_s, y_obs.time_s, return_indices=True)
    if common.size < 5:
        raise InputError(
            tracks.path, "time_s", f"fewer than 5 frames show both x and y of marker {marker}"
        )
    centre_x, centre_y, _ = rig.apex_plane.centre_mm
    dx = x_obs.position_mm[ix] - centre_x
    dy = y_obs.position_mm[iy] - centre_y
    radial_error = np.hypot(dx, dy) - rig.apex_plane.radius_mm
    if abs(np.median(radial_error)) > PLAUSIBLE_RIM_SHARE * rig.apex_plane.radius_mm:
        raise InputError(
            rig.path,
            "apex_plane",
            f"marker {marker} lies {np.median(np.hypot(dx, dy)):.3g} mm from the "
            "apex-plane centre in the cameras' x-y, the rim is at radius_mm = "
            f"{rig.apex_plane.radius_mm:g}: a camera scale, origin or the centre in another unit?",
        )
    robust_sd = MAD_TO_SD * np.median(np.abs(radial_error - np.median(radial_error)))
    on_rim = np.abs(radial_error - np.median(radial_error)) <= settings.outlier_threshold_sd * max(
        robust_sd, 1e-12
    )
    theta = np.unwrap(np.arctan2(dx, dy))
    label = np.char.add(
        np.char.add(x_obs.camera[ix].astype(str), "+"), y_obs.camera[iy].astype(str)
    )
    return common, theta, label, on_rim


def fit_apex_motion(
    tracks: MarkerTracks,
    rig: CameraRig,
    apex_marker: int = 5,
    w_cameras: list[str] | None = None,
    cycle_period_s: float = 1.0,
    grid_step_s: float = 1e-3,
    settings: RobustSplineSettings = RobustSplineSettings(),
) -> ApexMotion:
    """Fit w(t) and theta(t) of the apex plane with robust GCV smoothing splines (Figs 3-4).

    Checked first, from the physics of the rig: the motion's grid resolves the cycle (at least
    :data:`MIN_GRID_STEPS` steps), the apex marker's frames span the cycle (times in s, not ms),
    it sits on the apex disk's rim and at rest at the apex plane's depth (a camera scale, origin or
    the plane's centre in another unit shows there)."""
    require_grid_resolves_cycle(cycle_period_s, grid_step_s)
    if apex_marker not in tracks.markers():
        raise InputError(
            tracks.path,
            "marker",
            f"apex marker {apex_marker} not found (markers present: {tracks.markers()})",
        )
    if w_cameras is not None:
        missing = [c for c in w_cameras if c not in rig.cameras]
        if missing:
            raise InputError(rig.path, "cameras", f"w camera {missing[0]!r} not defined")
    z_obs = axis_observations(tracks, rig, apex_marker, "z", cameras=w_cameras)
    first, last = float(z_obs.time_s.min()), float(z_obs.time_s.max())
    if (
        last > (1.0 + PLAUSIBLE_SPAN_SLACK) * cycle_period_s
        or last - first < (1.0 - PLAUSIBLE_SPAN_SLACK) * cycle_period_s
    ):
        raise InputError(
            tracks.path,
            "time_s",
            f"the apex marker's frames span {first:g}-{last:g} s, the "
            f"cycle is {cycle_period_s:g} s (motion.cycle_period_s; times in ms?)",
        )
    w_raw = z_obs.position_mm - rig.apex_plane.centre_mm[2]
    at_rest = np.abs(
        np.median(w_raw[z_obs.time_s <= first + PLAUSIBLE_SPAN_SLACK * cycle_period_s])
    )
    if at_rest > PLAUSIBLE_RIM_SHARE * rig.apex_plane.radius_mm:
        raise InputError(
            rig.path,
            "apex_plane",
            f"at rest the apex marker is {at_rest:.3g} mm from the apex plane's depth "
            "along z: a camera scale, origin or the centre in another unit?",
        )
    w_signal = FittedSignal.fitted(
        z_obs.time_s, w_raw, z_obs.camera, np.ones(w_raw.size, dtype=bool), settings
    )
    theta_signal = FittedSignal.fitted(
        *theta_observations(tracks, rig, apex_marker, settings), settings
    )

    n_steps = int(round(cycle_period_s / grid_step_s))
    time_s = np.linspace(0.0, cycle_period_s, n_steps + 1)
    return ApexMotion(
        time_s=time_s,
        w_mm=w_signal.fit.spline(time_s),
        theta_rad=theta_signal.fit.spline(time_s),
        w_rate_mm_per_s=w_signal.fit.spline.derivative()(time_s),
        theta_rate_rad_per_s=theta_signal.fit.spline.derivative()(time_s),
        w=w_signal,
        theta=theta_signal,
        centre_mm=rig.apex_plane.centre_mm,
        radius_mm=rig.apex_plane.radius_mm,
    )
