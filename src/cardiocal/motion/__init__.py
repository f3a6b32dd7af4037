"""Apex-plane motion from camera marker tracks (Zhu 2014, section 3, eq. 1, Figs 3-4).

Pipeline: ``read_cameras`` -> ``read_marker_tracks`` -> ``fit_apex_motion`` ->
``write_apex_motion``; later stages read the result with ``read_apex_motion`` and move the apex
plane with ``apex_plane_displacement``.
"""

from cardiocal.motion.apex import (
    ApexMotion,
    apex_plane_displacement,
    fit_apex_motion,
    marker_displacement,
)
from cardiocal.motion.cameras import ApexPlane, Camera, CameraRig, read_cameras
from cardiocal.motion.spline import RobustSplineSettings, robust_smoothing_spline
from cardiocal.motion.stage import run_fit_apex_motion
from cardiocal.motion.store import ApexMotionTable, read_apex_motion, write_apex_motion
from cardiocal.motion.tracks import MarkerTracks, axis_observations, read_marker_tracks

__all__ = [
    "ApexMotion",
    "ApexMotionTable",
    "ApexPlane",
    "Camera",
    "CameraRig",
    "MarkerTracks",
    "RobustSplineSettings",
    "apex_plane_displacement",
    "axis_observations",
    "fit_apex_motion",
    "marker_displacement",
    "read_apex_motion",
    "read_cameras",
    "read_marker_tracks",
    "robust_smoothing_spline",
    "run_fit_apex_motion",
    "write_apex_motion",
]
