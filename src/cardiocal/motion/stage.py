"""The fit_apex_motion stage as one call: raw files in, validated, fitted, written atomically."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cardiocal.io import Meta
from cardiocal.motion.apex import ApexMotion, fit_apex_motion, require_grid_resolves_cycle
from cardiocal.motion.cameras import read_cameras
from cardiocal.motion.spline import RobustSplineSettings
from cardiocal.motion.store import write_apex_motion
from cardiocal.motion.tracks import read_marker_tracks


def check_motion_settings(config: Mapping[str, Any], source: str | None = None) -> None:
    """Before any job: the motion's grid resolves the cycle
    (:func:`cardiocal.motion.apex.require_grid_resolves_cycle`)."""
    require_grid_resolves_cycle(
        config["motion"]["cycle_period_s"], config["motion"]["grid_step_s"], source
    )


def run_fit_apex_motion(
    tracks_csv: str | Path,
    cameras_yaml: str | Path,
    output_h5: str | Path,
    case: str,
    params: dict[str, Any],
) -> ApexMotion:
    """Read and validate the tracks and cameras, fit the apex motion, write ``output_h5``.

    ``params`` holds the ``motion`` config section (apex_marker, w_cameras, cycle_period_s,
    grid_step_s, spline). Nothing is written if any input is invalid.
    """
    rig = read_cameras(cameras_yaml)
    tracks = read_marker_tracks(tracks_csv, rig)
    settings = RobustSplineSettings.from_config(params["spline"])
    motion = fit_apex_motion(
        tracks,
        rig,
        params["apex_marker"],
        list(params["w_cameras"]),
        params["cycle_period_s"],
        params["grid_step_s"],
        settings,
    )
    write_apex_motion(
        output_h5, motion, case, Meta(params=params, inputs=(str(tracks_csv), str(cameras_yaml)))
    )
    return motion
