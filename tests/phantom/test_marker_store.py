"""The markers stage's store (``results/markers/case_<X>.h5``): what is written is what is read,
the config's spline settings decide the screening, and a damaged file is refused naming its
field."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.io import Meta
from cardiocal.motion import RobustSplineSettings
from cardiocal.phantom.marker_store import (
    read_screened_markers,
    screen_raw_markers,
    write_screened_markers,
)
from cardiocal.phantom.stage import PhantomSettings, marker_references

from .test_stage import STAGE_PARAMS


@pytest.fixture(scope="module")
def shipped_case_a(repo_root, config):
    raw = repo_root / config["data_dir"]
    markers = config["phantom_fe"]["markers"]
    spline = RobustSplineSettings.from_config(config["motion"]["spline"])
    return raw / config["cases"]["A"]["markers"], raw / config["motion"]["cameras"], markers, spline


def test_the_store_gives_back_what_was_screened(shipped_case_a, tmp_path):
    tracks, cameras, markers, spline = shipped_case_a
    screened = screen_raw_markers(tracks, cameras, markers, spline)
    write_screened_markers(tmp_path / "m.h5", screened, "A", Meta())
    read = read_screened_markers(tmp_path / "m.h5")
    assert read.view == screened.view and read.screening == screened.screening
    assert read.marker_ids == tuple(sorted(markers["ids"]))
    for written, back in zip(screened.axes, read.axes, strict=True):
        assert (written.marker, written.axis, written.rest_mm, written.robust_sd_mm) == (
            back.marker,
            back.axis,
            back.rest_mm,
            back.robust_sd_mm,
        )
        for name in ("time_s", "position_mm", "weight", "inlier"):
            np.testing.assert_array_equal(getattr(written, name), getattr(back, name))
    # the shipped tracks carry mis-detections, and the screening removes them from the comparison
    assert sum(int((~axis.inlier).sum()) for axis in read.axes) > 0
    assert sum(c.time_s.size for c in read.components()) == sum(
        int(a.inlier.sum()) for a in read.axes
    )


def test_the_spline_settings_of_the_config_decide_the_screening(shipped_case_a):
    """A tighter outlier threshold (``motion.spline.outlier_threshold_sd``) flags more frames, so
    editing the config reaches markers 1-4 and not only the apex marker."""
    tracks, cameras, markers, spline = shipped_case_a
    default = screen_raw_markers(tracks, cameras, markers, spline)
    tight = screen_raw_markers(
        tracks,
        cameras,
        markers,
        RobustSplineSettings(spline.robust_iterations, spline.tukey_c, 2.0),
    )
    outliers = [sum(int((~a.inlier).sum()) for a in s.axes) for s in (default, tight)]
    assert outliers[1] > outliers[0]


def test_a_damaged_store_is_refused_naming_the_field(shipped_case_a, tmp_path):
    tracks, cameras, markers, spline = shipped_case_a
    screened = screen_raw_markers(tracks, cameras, markers, spline)

    def damaged(name: str, damage) -> str:
        path = tmp_path / f"{name}.h5"
        write_screened_markers(path, screened, "A", Meta())
        with h5py.File(path, "r+") as handle:
            damage(handle)
        return path

    def put_nan(handle):
        handle["marker_2/y/position_mm"][3] = np.nan

    with pytest.raises(InputError, match=r"marker_2/y/position_mm: contains NaN"):
        read_screened_markers(damaged("nan", put_nan))
    with pytest.raises(InputError, match=r"marker_3/z/weight: missing dataset"):
        read_screened_markers(
            damaged("weight", lambda handle: handle["marker_3/z"].__delitem__("weight"))
        )
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(InputError, match="not a readable HDF5 file"):
        read_screened_markers(tmp_path / "text.h5")


def test_a_marker_the_stage_did_not_screen_is_refused(shipped_case_a, tube_phantom):
    tracks, cameras, markers, spline = shipped_case_a
    screened = screen_raw_markers(tracks, cameras, {**markers, "ids": [1, 2]}, spline)
    settings = PhantomSettings.from_params(STAGE_PARAMS, apex_marker=5)  # asks for markers 1-3
    with pytest.raises(
        InputError, match=r"phantom_fe.markers.ids: markers \[3\] were not screened"
    ):
        marker_references(tube_phantom, screened, settings)


def test_a_ray_parallel_to_a_facet_hits_the_surface_without_a_warning():
    """A facet whose plane holds the ray (det = 0 in Moller-Trumbore: infinite barycentric
    coordinates of both signs) is no hit, and no NumPy warning reaches the user's log; the facet
    facing the ray is hit where the ray meets it."""
    import types
    import warnings

    from cardiocal.phantom.markers import ray_surface_hit

    p = np.array(
        [
            [0.0, 0.0, 0.0],
            [0.0, 10.0, 0.0],
            [0.0, 0.0, 10.0],
            [5.0, 5.0, 0.0],
            [0.0, 5.0, 3.0],
            [-5.0, 5.0, 5.0],
        ]
    ).T
    facets = np.array(
        [[0, 3], [1, 4], [2, 5]]
    )  # facing the ray (x = 0) and parallel to it (in the plane y = 5)
    surface = types.SimpleNamespace(p=p, facets=facets, boundaries={"epi": np.array([0, 1])})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hit = ray_surface_hit(
            surface, "epi", np.array([100.0, 2.0, 1.0]), np.array([-1.0, 0.0, 0.0])
        )
    np.testing.assert_allclose(hit, [0.0, 2.0, 1.0], atol=1e-12)
