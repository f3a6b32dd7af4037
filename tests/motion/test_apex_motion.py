"""Apex-plane motion: eq. 1, the camera model, and recovery of the truth motion from noisy
tracks."""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.motion import (
    RobustSplineSettings,
    apex_plane_displacement,
    fit_apex_motion,
    marker_displacement,
    read_apex_motion,
    read_cameras,
    read_marker_tracks,
    robust_smoothing_spline,
    run_fit_apex_motion,
)
from cardiocal.synth import markers as synth_markers
from cardiocal.synth.markers import TruthApexMotion


def test_rim_point_follows_eq1():
    """A rigid rotation of the apex plane moves the rim point at O + (0, r) by eq. 1."""
    centre = np.array([1.0, -2.0, -70.0])
    radius = 12.0
    theta = np.deg2rad(38.7)
    displacement = apex_plane_displacement(
        centre + np.array([[0.0, radius, 0.0]]), centre, -22.0, theta
    )
    u, v = marker_displacement(theta, radius)
    np.testing.assert_allclose(displacement[0], [u, v, -22.0], atol=1e-12)
    np.testing.assert_allclose([u, v], [radius * np.sin(theta), radius * (np.cos(theta) - 1)])


def test_apex_plane_motion_is_rigid():
    """Distances between apex-plane points are preserved (a rotation plus a translation)."""
    rng = np.random.default_rng(1)
    centre = np.array([0.0, 0.0, -70.0])
    points = centre + np.c_[rng.uniform(-12, 12, (20, 2)), np.zeros(20)]
    moved = points + apex_plane_displacement(points, centre, 5.0, 0.7)
    before = np.linalg.norm(points[:, None] - points[None], axis=-1)
    after = np.linalg.norm(moved[:, None] - moved[None], axis=-1)
    np.testing.assert_allclose(after, before, atol=1e-12)


def test_camera_projection_round_trip(tmp_path, truth):
    synth_markers.write_cameras_yaml(
        tmp_path / "cameras.yaml", truth["cameras"], truth["apex_plane"]
    )
    rig = read_cameras(tmp_path / "cameras.yaml")
    position = np.array([3.0, -4.0, -81.5])
    for camera in rig.cameras.values():
        pixels = camera.mm_to_pixels(position)
        for image_axis in (0, 1):
            axis = "xyz".index(camera.axis_of(image_axis))
            assert camera.pixels_to_mm(pixels[image_axis], image_axis) == pytest.approx(
                position[axis]
            )


def test_robust_spline_rejects_outliers_that_bias_a_plain_fit():
    rng = np.random.default_rng(7)
    t = np.linspace(0, 1, 101)
    truth = np.sin(2 * np.pi * t) * 10
    y = truth + rng.normal(0, 0.1, t.size)
    bad = rng.choice(t.size, 4, replace=False)
    y[bad] += 5.0
    robust = robust_smoothing_spline(t, y)
    plain = robust_smoothing_spline(t, y, settings=RobustSplineSettings(robust_iterations=0))
    rmse_robust = np.sqrt(np.mean((robust.spline(t) - truth) ** 2))
    rmse_plain = np.sqrt(np.mean((plain.spline(t) - truth) ** 2))
    assert set(np.flatnonzero(~robust.inlier)) >= set(bad)
    assert rmse_robust < 0.05 < rmse_plain


@pytest.mark.parametrize("seed", [20140317, 11, 12])
def test_fit_recovers_truth_motion(tmp_path, truth, seed):
    """RMSE against the truth below half the pixel noise (w in mm; theta in rad at the rim)."""
    synth_markers.synthesize(truth, tmp_path, seed)
    rig = read_cameras(tmp_path / "markers" / "cameras.yaml")
    noise_mm = (
        truth["cameras"]["pixel_noise_px"] * truth["cameras"]["rig"]["top"]["scale_mm_per_px"]
    )
    for case in truth["apex_motion"]["cases"]:
        tracks = read_marker_tracks(tmp_path / "markers" / f"case_{case}.csv", rig)
        motion = fit_apex_motion(tracks, rig)
        true = TruthApexMotion.from_truth(truth["apex_motion"], case)
        rmse_w_mm = np.sqrt(np.mean((motion.w_mm - true.w_mm(motion.time_s)) ** 2))
        rmse_theta_rad = np.sqrt(np.mean((motion.theta_rad - true.theta_rad(motion.time_s)) ** 2))
        assert rmse_w_mm < 0.5 * noise_mm, (case, rmse_w_mm)
        assert rmse_theta_rad < 0.5 * noise_mm / rig.apex_plane.radius_mm, (case, rmse_theta_rad)
        # the data really were degraded: rows dropped and outliers flagged
        frames = truth["cameras"]["frame_rate_hz"] * truth["apex_motion"]["period_s"] + 1
        assert len(tracks.time_s) < frames * sum(
            len(m) for m in truth["cameras"]["tracks"].values()
        )
        assert (~motion.w.inlier).sum() + (~motion.theta.inlier).sum() >= 1
        # rates: finite-difference check of the spline derivative
        np.testing.assert_allclose(
            np.gradient(motion.w_mm, motion.time_s)[5:-5],
            motion.w_rate_mm_per_s[5:-5],
            rtol=0,
            atol=0.5,
        )


def test_stage_writes_hdf5_with_units(tmp_path, truth, motion_params):
    synth_markers.synthesize(truth, tmp_path, 3)
    out = tmp_path / "motion" / "case_A.h5"
    run_fit_apex_motion(
        tmp_path / "markers" / "case_A.csv",
        tmp_path / "markers" / "cameras.yaml",
        out,
        "A",
        motion_params,
    )
    table = read_apex_motion(out)
    assert table.time_s[0] == 0.0 and table.time_s[-1] == pytest.approx(1.0)
    assert np.min(table.w_mm) == pytest.approx(-22.0, abs=0.2)
    assert np.rad2deg(np.max(table.theta_rad)) == pytest.approx(22.6, abs=0.5)
    import h5py

    with h5py.File(out) as handle:
        assert handle["w_rate_mm_per_s"].attrs["units"] == "mm/s"
        assert handle["raw/theta/theta_rad"].attrs["units"] == "rad"
        assert handle["meta"].attrs["package_version"]
        assert set(handle["meta/input_sha256"].attrs) == {
            str(tmp_path / "markers" / "case_A.csv"),
            str(tmp_path / "markers" / "cameras.yaml"),
        }


def test_table_of_a_fit_is_what_the_reader_returns(tmp_path, truth):
    """``ApexMotionTable.from_motion`` (the FE drive's view of a fit in memory) equals the table
    read back from the stage's HDF5 file: the same grid, rates, centre and radius."""
    from cardiocal.io import Meta
    from cardiocal.motion.store import GRID_DATASETS, ApexMotionTable, write_apex_motion

    synth_markers.synthesize(truth, tmp_path, 3)
    rig = read_cameras(tmp_path / "markers" / "cameras.yaml")
    motion = fit_apex_motion(read_marker_tracks(tmp_path / "markers" / "case_A.csv", rig), rig)
    write_apex_motion(tmp_path / "case_A.h5", motion, "A", Meta(params={}))
    stored, table = read_apex_motion(tmp_path / "case_A.h5"), ApexMotionTable.from_motion(motion)
    for name in GRID_DATASETS:
        np.testing.assert_array_equal(getattr(table, name), getattr(stored, name), err_msg=name)
    assert (
        table.centre_mm == pytest.approx(stored.centre_mm) and table.radius_mm == stored.radius_mm
    )
