"""BSDIR against the truth: the shipped tagged series of case A against the truth run's slice
displacement (tests may read data/truth/), and the tag-fading bias of the correlation metric."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
import yaml

from cardiocal.imaging.registration import BsdirSettings, register_series
from cardiocal.imaging.strain import (
    green_strain_2d,
    long_axis_cylindrical,
    polygon_mask,
    sector_mean,
)
from cardiocal.imaging.tagged import SliceGrid, TagSettings, render_tagged_frame
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
from cardiocal.synth.tagged import truth_on_grid
from cardiocal.synth.truth_run import TRUTH_RUN_DIR

RAW = Path("data/raw/tagged")
# 0, 0.05, ..., 0.4 s: up to the peak of E_zz (at 0.1 s steps the motion between frames exceeds half
# the tag spacing)
PEAK_FRAMES = slice(0, 9)
TARGET_RMSE = 0.02  # issue 20: every sector and component over the cycle


def workflow_settings() -> BsdirSettings:
    """The config's ``strain.bsdir`` settings (three control-grid placements, about 2.5 min)."""
    config = yaml.safe_load(Path("config/config.yaml").read_text())
    return BsdirSettings.from_config(config["strain"]["bsdir"])


@pytest.fixture(scope="module")
def case_a():
    """The whole series registered with the workflow's settings, the truth's in-plane
    displacement on the same pixels and the sector masks (pixels where the truth strain is
    defined)."""
    series = read_tagged_series(RAW / "case_A.h5")
    sectors = read_sectors(RAW / "sectors.yaml", series.grid)
    measured = register_series(series.frames, series.grid, workflow_settings())
    truth = truth_on_grid(
        TRUTH_RUN_DIR / "case_A_slice.h5",
        series.grid,
        series.slice_axes,
        series.slice_origin_mm,
        series.frame_time_s,
    )
    exact = long_axis_cylindrical(green_strain_2d(truth[..., :2], series.grid), series.grid)
    masks = {
        name: mask & np.all(np.isfinite(exact["Err"]), axis=0) for name, mask in sectors.items()
    }
    strain = long_axis_cylindrical(green_strain_2d(measured, series.grid), series.grid)
    return {
        "grid": series.grid,
        "measured": measured[PEAK_FRAMES],
        "truth": truth[PEAK_FRAMES, ..., :2],
        "exact": {c: value[PEAK_FRAMES] for c, value in exact.items()},
        "strain": {c: value[PEAK_FRAMES] for c, value in strain.items()},
        "exact_cycle": exact,
        "strain_cycle": strain,
        "masks": masks,
    }


def test_every_sector_strain_within_the_target_over_the_cycle(case_a):
    """The registration against the truth's in-plane strain: RMSE over the 20 frames of every
    sector mean of E_rr, E_zz and E_rz at most 0.02 (measured: sectors A and B, E_rr 0.012 and
    0.012, E_zz 0.009 and 0.006, E_rz 0.009 and 0.014; frame 0 as every frame's reference under
    Mattes gave E_rr 0.033 in sector B)."""
    for name, mask in case_a["masks"].items():
        for c in ("Err", "Ezz", "Erz"):
            difference = sector_mean(case_a["strain_cycle"][c], mask) - sector_mean(
                case_a["exact_cycle"][c], mask
            )
            assert np.sqrt(np.mean(difference**2)) <= TARGET_RMSE, (name, c)


def test_registration_recovers_the_truth_ezz_in_sector_a(case_a):
    """Measured on the shipped data: sector-A E_zz 0.241 against the truth's 0.225 at 0.4 s (error
    0.016), largest error over 0-0.4 s 0.016 (the FE model's 0.269 differs from the truth by the
    model: fixed base against the truth's elastic one, ``benchmarks/bsdir_truth.py``)."""
    mask = case_a["masks"]["A"]
    measured = sector_mean(case_a["strain"]["Ezz"], mask)
    exact = sector_mean(case_a["exact"]["Ezz"], mask)
    assert exact[-1] > 0.2  # the strain is there to be recovered
    assert abs(measured[-1] - exact[-1]) < 0.02
    assert np.max(np.abs(measured - exact)) < 0.025


def test_radial_strain_has_the_sign_of_the_truth(case_a):
    """The registered E_rr has the sign and the size of the wall's radial compression in both
    sectors at 0.4 s (measured: A -0.087 against the truth's -0.065, B -0.074 against -0.052; a
    sign error would give about +0.07)."""
    for name, mask in case_a["masks"].items():
        measured = sector_mean(case_a["strain"]["Err"][-1], mask)
        exact = sector_mean(case_a["exact"]["Err"][-1], mask)
        assert exact < -0.04, name
        assert measured < 0 and abs(measured - exact) < 0.05, name


def test_displacement_within_a_third_of_a_pixel(case_a):
    """Measured: 0.068 pixel RMSE over the sector pixels and frames 0-0.4 s."""
    wall = np.zeros(case_a["grid"].shape, bool)
    for mask in case_a["masks"].values():
        wall |= mask
    error = np.linalg.norm(case_a["measured"] - case_a["truth"], axis=-1)[:, wall]
    assert np.sqrt(np.mean(error**2)) / case_a["grid"].spacing_mm[0] < 1 / 3
    assert np.abs(case_a["truth"][-1][wall]).max() > 5.0  # mm: large motion, not a trivial zero


TUBE_GRID = SliceGrid((50, 64), (1.4, 1.4), (-44.1, -69.3))
TUBE_SECTORS = [
    [[-24, -40], [-16, -40], [-16, -30], [-24, -30]],
    [[16, -40], [24, -40], [24, -30], [16, -30]],
]


def tube_wall(X: np.ndarray) -> np.ndarray:
    """Long-axis cut of a thick tube: two walls 12 mm thick in water."""
    radius = np.abs(X[:, 0])
    return (radius > 14) & (radius < 26) & (X[:, 1] > -60) & (X[:, 1] < -10)


@cache
def static_wall_frames() -> np.ndarray:
    """The tube's wall at rest imaged at 0, 0.45 and 0.9 s: its tags fade (T1 0.8 s), noise
    0.03."""
    rng = np.random.default_rng(0)
    return np.stack(
        [
            render_tagged_frame(
                TUBE_GRID, t, np.zeros_like, tube_wall, TagSettings(noise_sd=0.03), rng
            )
            for t in (0.0, 0.45, 0.9)
        ]
    )


def static_wall_radial_strain(settings: BsdirSettings, frame: int) -> list[float]:
    """|E_rr| of each tube sector at ``frame`` of the static wall's registered series."""
    displacement = register_series(static_wall_frames(), TUBE_GRID, settings)
    strain = long_axis_cylindrical(green_strain_2d(displacement, TUBE_GRID), TUBE_GRID)
    return [
        abs(sector_mean(strain["Err"][frame], polygon_mask(TUBE_GRID, polygon)))
        for polygon in TUBE_SECTORS
    ]


@pytest.mark.parametrize("metric, low, high", [("correlation", 0.1, np.inf), ("mattes", 0.0, 0.04)])
def test_tag_fading_on_a_static_wall(metric, low, high):
    """A wall that does not move, tags fading (T1 0.8 s) against a constant water signal: the
    correlation metric cannot map tags and water with one linear relation and widens the wall
    (E_rr ~ +0.14 at 0.9 s), Mattes mutual information stays at the noise (|E_rr| < 0.03)."""
    for radial in static_wall_radial_strain(BsdirSettings(metric=metric), frame=-1):
        assert low < radial < high


def test_references_faded_from_the_last_frame_on_a_static_wall():
    """The same static wall under mean squares: against frame 0 the faded tags pull the wall apart
    (|E_rr| above 1 at 0.45 s), against frame 0 faded like each frame (``fading="last_frame"``,
    the last frame back at the reference shape) E_rr stays at the noise (measured 0.0045 and
    -0.0085 at 0.45 s; Mattes gives -0.016 and -0.035 there)."""
    for fading, low, high in (("none", 1.0, np.inf), ("last_frame", 0.0, 0.015)):
        settings = BsdirSettings(metric="mean_squares", fading=fading)
        for radial in static_wall_radial_strain(settings, frame=1):
            assert low < radial < high, fading
